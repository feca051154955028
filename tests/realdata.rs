//! Real photos nobody on this project made (../shared/realdata, see its README): the detector
//! must find what their sources say is there. Prints found/expected and corner errors per image.
//! This is the project's one real-data suite: it runs where the data is (CI always has it) and
//! says in one loud line where it is not.

use artuga::formats::image::read_gray;
use artuga::model::dictionary::Dictionary;
use artuga::sensing::detect::{DetectorConfig, detect};
use std::path::PathBuf;

/// The project's real photos and scans: `$ARTUGA_REALDATA`, or `../shared/realdata` beside
/// the checkout (where the project's machines and CI keep `shared/`). They are other people's
/// data, never copied into the repository: where they are absent (a clone on its own), every
/// test of this suite returns at once and the suite says so in one loud line on stderr, past
/// the harness's capture; the rest of the tests do not need them.
fn realdata() -> Option<PathBuf> {
    static SAID: std::sync::Once = std::sync::Once::new();
    let dir = std::env::var_os("ARTUGA_REALDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/realdata"));
    if dir.join("README.md").is_file() {
        return Some(dir);
    }
    SAID.call_once(|| {
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "REAL DATA ABSENT: the real-data suite (tests/realdata.rs) did NOT run: no {} (set ARTUGA_REALDATA or put ../shared/realdata beside the repo)",
            dir.display()
        );
    });
    None
}

fn dictionary(name: &str, folder: &std::path::Path) -> std::sync::Arc<Dictionary> {
    if let Some(d) = artuga::model::dictionary::builtin(name) {
        return d;
    }
    let text = std::fs::read_to_string(folder.join(name)).unwrap();
    std::sync::Arc::new(artuga::model::dictionary::format::parse_any(name, &text).unwrap())
}

/// How one image went.
struct Score {
    found: usize,
    expected: usize,
    /// Worst and mean corner distance to the source's corners (px).
    worst: f64,
    mean: f64,
    /// Mean offset of our corners from the source's, along the ray from the marker's centre
    /// (px; positive = outward).
    radial: f64,
    /// Worst corner distance once that mean radial offset is taken out (px).
    worst_residual: f64,
    /// Ids found that the source does not list.
    extra: Vec<usize>,
}

fn score(
    image: &str,
    folder: &std::path::Path,
    dict: &Dictionary,
    expected: &[(usize, [[f64; 2]; 4])],
) -> Score {
    let gray = read_gray(&folder.join(image)).unwrap();
    let found = detect(&gray, dict, &DetectorConfig::default());
    let mut used = vec![false; found.len()];
    let mut pairs = Vec::new();
    for (id, corners) in expected {
        let best = found
            .iter()
            .enumerate()
            .filter(|(i, d)| d.id == *id && !used[*i])
            .map(|(i, d)| {
                let err = (0..4)
                    .map(|k| {
                        ((d.corners[k].x - corners[k][0]).powi(2)
                            + (d.corners[k].y - corners[k][1]).powi(2))
                        .sqrt()
                    })
                    .fold(0.0, f64::max);
                (i, err)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, _)) = best {
            used[i] = true;
            pairs.push((found[i].corners, *corners));
        }
    }
    let mut errors = Vec::new();
    let mut radial = Vec::new();
    for (ours, theirs) in &pairs {
        let cx = theirs.iter().map(|p| p[0]).sum::<f64>() / 4.0;
        let cy = theirs.iter().map(|p| p[1]).sum::<f64>() / 4.0;
        for k in 0..4 {
            let (ex, ey) = (ours[k].x - theirs[k][0], ours[k].y - theirs[k][1]);
            let (rx, ry) = (theirs[k][0] - cx, theirs[k][1] - cy);
            let rn = (rx * rx + ry * ry).sqrt();
            errors.push((ex, ey, rx / rn, ry / rn));
            radial.push((ex * rx + ey * ry) / rn);
        }
    }
    let mean_radial = if radial.is_empty() {
        0.0
    } else {
        radial.iter().sum::<f64>() / radial.len() as f64
    };
    let norm = |e: &(f64, f64, f64, f64)| (e.0 * e.0 + e.1 * e.1).sqrt();
    let residual = |e: &(f64, f64, f64, f64)| {
        ((e.0 - mean_radial * e.2).powi(2) + (e.1 - mean_radial * e.3).powi(2)).sqrt()
    };
    Score {
        found: pairs.len(),
        expected: expected.len(),
        worst: errors.iter().map(norm).fold(0.0, f64::max),
        mean: if errors.is_empty() {
            0.0
        } else {
            errors.iter().map(norm).sum::<f64>() / errors.len() as f64
        },
        radial: mean_radial,
        worst_residual: errors.iter().map(residual).fold(0.0, f64::max),
        extra: found
            .iter()
            .enumerate()
            .filter(|(i, _)| !used[*i])
            .map(|(_, d)| d.id)
            .collect(),
    }
}

fn report(image: &str, s: &Score) {
    println!(
        "{image}: found {}/{}, corner error worst {:.2} px, mean {:.2} px; mean radial offset {:+.2} px, worst residual {:.2} px; unexpected ids {:?}",
        s.found, s.expected, s.worst, s.mean, s.radial, s.worst_residual, s.extra
    );
}

fn expected_markers(v: &serde_json::Value) -> Vec<(usize, [[f64; 2]; 4])> {
    v["markers"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|m| {
                    let c = m["corners"].as_array().unwrap();
                    let p = |k: usize| [c[k][0].as_f64().unwrap(), c[k][1].as_f64().unwrap()];
                    (m["id"].as_u64().unwrap() as usize, [p(0), p(1), p(2), p(3)])
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The tutorial's corners are OpenCV's *unrefined* output, rounded to integers: corners of the
/// thresholded contour, which lie about half a pixel inside the gray-level edge (OpenCV 5.1's own
/// CORNER_REFINE_SUBPIX moves them outward by 0.19–0.30 px on these photos; our edge-line
/// corners lie 0.48–0.68 px outward). So the test asserts (1) every expected marker found, no
/// other; (2) our corners lie outward of the source's by a mean of 0–1 px, as that bias
/// predicts; (3) once the mean radial offset is removed, every corner is within OpenCV's own
/// tolerance of ±1 px plus the 0.5 px rounding of the source's values.
#[test]
fn opencv_tutorial_photos_give_the_expected_markers() {
    let Some(data) = realdata() else {
        return;
    };
    let folder = data.join("opencv_contrib_aruco");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("groundtruth.json")).unwrap())
            .unwrap();
    let mut failures = Vec::new();
    for (image, v) in truth.as_object().unwrap() {
        if image.starts_with('_') || v["markers"].is_null() {
            continue;
        }
        let dict = dictionary(v["dict"].as_str().unwrap(), &folder);
        let s = score(image, &folder, &dict, &expected_markers(v));
        report(image, &s);
        if s.found != s.expected
            || !s.extra.is_empty()
            || !(0.0..=1.0).contains(&s.radial)
            || s.worst_residual > 1.5
        {
            failures.push(image.clone());
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

#[test]
fn the_diamond_photo_gives_its_twelve_markers() {
    let Some(data) = realdata() else {
        return;
    };
    let folder = data.join("opencv_contrib_aruco");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("groundtruth.json")).unwrap())
            .unwrap();
    let v = &truth["diamondmarkers.png"];
    let dict = dictionary(v["dict"].as_str().unwrap(), &folder);
    let mut expected: Vec<usize> = v["expected_id_multiset"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i.as_u64().unwrap() as usize)
        .collect();
    expected.sort();
    let gray = read_gray(&folder.join("diamondmarkers.png")).unwrap();
    let mut ids: Vec<usize> = detect(&gray, &dict, &DetectorConfig::default())
        .iter()
        .map(|d| d.id)
        .collect();
    ids.sort();
    println!(
        "diamondmarkers.png: found {:?}, expected {:?}",
        ids, expected
    );
    assert_eq!(ids, expected);
}

#[test]
fn ubiquity_photos_give_their_markers_with_subpixel_corners() {
    let Some(data) = realdata() else {
        return;
    };
    let folder = data.join("ubiquity_fiducials");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("groundtruth.json")).unwrap())
            .unwrap();
    let dict = dictionary("5x5_1000", &folder);
    let mut failures = Vec::new();
    for image in ["tag_01_d7_14cm.png", "tag_245-246_d7_14cm.png"] {
        let expected = expected_markers(&truth[image]);
        let s = score(image, &folder, &dict, &expected);
        report(image, &s);
        // The source's corners are OpenCV's sub-pixel output; ±1 px is agreement (README).
        if s.found != s.expected || s.worst > 1.0 || !s.extra.is_empty() {
            failures.push(image);
        }
    }
    let gray = read_gray(&folder.join("403.jpg")).unwrap();
    let ids: Vec<usize> = detect(&gray, &dict, &DetectorConfig::default())
        .iter()
        .map(|d| d.id)
        .collect();
    println!("403.jpg: found {ids:?}, expected [403]");
    if ids != vec![403] {
        failures.push("403.jpg");
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// The numbers of an OpenCV FileStorage matrix's `data: [ … ]`.
fn opencv_matrix_data(text: &str) -> Vec<f64> {
    let start = text.find("data:").expect("a data key") + 5;
    let open = text[start..].find('[').expect("[") + start + 1;
    let close = text[open..].find(']').expect("]") + open;
    text[open..close]
        .split(',')
        .map(|s| s.trim().parse::<f64>().expect("a number"))
        .collect()
}

/// The nine printed boards of OpenCV's calibration test data: every grid is found, in OpenCV's
/// order, and the centres agree with the published ones (OpenCV's own output) within 0.5 px
/// RMS (the bound: two blob-centre estimators on 640 × 480 photos of ~15 px discs).
#[test]
fn the_nine_real_boards_are_found_in_opencvs_order() {
    let Some(data) = realdata() else {
        return;
    };
    let dir = data.join("cloudcv_acircles");
    let sizes = [
        (7, 13),
        (7, 13),
        (7, 13),
        (5, 5),
        (5, 5),
        (5, 5),
        (3, 9),
        (3, 9),
        (3, 9),
    ];
    let mut worst: f64 = 0.0;
    for (k, &(cols, rows)) in sizes.iter().enumerate() {
        let n = k + 1;
        let image =
            artuga::formats::image::read_gray(&dir.join(format!("acircles{n}.png"))).unwrap();
        let truth_text =
            std::fs::read_to_string(dir.join(format!("gt_opencv/acircles_corners{n}.dat")))
                .unwrap();
        let truth = opencv_matrix_data(&truth_text);
        let board =
            artuga::designs::board::CircleBoard::new(cols, rows, 20.0, 10.0, 5.0, false).unwrap();
        let found = artuga::estimation::board_detect::detect_board(
            &image,
            &board,
            &artuga::estimation::board_detect::BoardDetectorConfig::default(),
        );
        let Some(found) = found else {
            panic!("acircles{n}.png: grid {cols}x{rows} not found");
        };
        assert_eq!(found.centres.len(), cols * rows);
        let mut sum = 0.0;
        let mut max: f64 = 0.0;
        for (c, t) in found.centres.iter().zip(truth.chunks(2)) {
            let d2 = (c.x - t[0]).powi(2) + (c.y - t[1]).powi(2);
            sum += d2;
            max = max.max(d2.sqrt());
        }
        let rms = (sum / found.centres.len() as f64).sqrt();
        println!(
            "acircles{n}.png {cols}x{rows}: found {}/{}, RMS {rms:.3} px, max {max:.3} px vs OpenCV",
            found.centres.len(),
            cols * rows
        );
        worst = worst.max(rms);
        assert!(
            rms < 0.5,
            "acircles{n}.png: RMS {rms:.3} px from OpenCV's centres"
        );
    }
    println!("worst RMS {worst:.3} px");
}

/// The real LWIR frames of a heated checkerboard (`vimslab_thermal_checkerboard/5003`: 10 × 7
/// squares of 23.1 mm, 16-bit, hot squares white, hot centre): found with no preprocessing on
/// every frame where OpenCV's reference (`peer_ref_opencv_chessboard.json`, OpenCV after a
/// manual high-pass and inversion) found it, in the same order, each board a plane's image,
/// and a thermal camera calibrated from them. The sub-pixel comparison with OpenCV's own
/// pipeline is `tests/interop/test_checkerboard.py`'s.
#[test]
fn the_real_thermal_checkerboards_are_found_without_preprocessing() {
    use artuga::designs::board::{Board, Checkerboard};
    use artuga::estimation::calibrate::homography::fit_homography;
    use nalgebra::Point2;
    let Some(data) = realdata() else {
        return;
    };
    let dir = data.join("vimslab_thermal_checkerboard");
    let peer: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("peer_ref_opencv_chessboard.json")).unwrap(),
    )
    .unwrap();
    let board = Checkerboard::new(10, 7, 23.1, 20.0).unwrap();
    let plane: Vec<Point2<f64>> = board
        .corners_target_m()
        .iter()
        .map(|p| Point2::new(p.x, p.y))
        .collect();
    let (mut found, mut views, mut size) = (0, Vec::new(), (0, 0));
    let names = peer.as_object().unwrap();
    for (name, reference) in names {
        let image = read_gray(&dir.join(name)).unwrap();
        size = (image.width, image.height);
        let detection = artuga::estimation::checker_detect::detect_checkerboard(&image, &board);
        let reference: Option<Vec<Point2<f64>>> = reference.get("corners").map(|c| {
            c.as_array()
                .unwrap()
                .iter()
                .map(|p| Point2::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
                .collect()
        });
        let Some(detection) = detection else {
            println!(
                "{name}: not found (OpenCV's reference: {})",
                reference.is_some()
            );
            assert!(
                reference.is_none(),
                "{name}: OpenCV found the board, we did not"
            );
            continue;
        };
        found += 1;
        let corners = detection.corners;
        // Black-hot (the same frame inverted): the same corners, in the order that puts the
        // printed colours on the inverted squares, OpenCV's order reversed for this board.
        let mut inverted = image.clone();
        inverted.data.iter_mut().for_each(|v| *v = 255 - *v);
        let black_hot = artuga::estimation::checker_detect::detect_checkerboard(&inverted, &board)
            .unwrap_or_else(|| panic!("{name}: found white-hot, not black-hot"));
        let apart = black_hot
            .corners
            .iter()
            .rev()
            .zip(&corners)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(
            apart < 0.01,
            "{name}: black-hot corners {apart:.3} px from white-hot's"
        );
        assert_eq!(corners.len(), board.count());
        // The board is flat and the lens close to a pinhole over it: the corners fit the
        // board's homography to a fraction of a pixel (our 7 frames: 0.30 to 0.39 px RMS;
        // OpenCV's reference corners fit theirs at 0.9 to 1.4 px), where a corner taken from
        // the clutter beside the board or a lattice off by a row is several px off.
        let h = fit_homography(&plane, &corners).unwrap();
        let residuals: Vec<f64> = plane
            .iter()
            .zip(&corners)
            .map(|(p, c)| {
                let q = h * p.to_homogeneous();
                (Point2::new(q.x / q.z, q.y / q.z) - c).norm()
            })
            .collect();
        let rms = (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len() as f64).sqrt();
        let worst = residuals.iter().copied().fold(0.0, f64::max);
        // OpenCV's order: every corner within 9 px, about a third of a square (25 px here), of
        // the reference's corner of the same index; a board read in another order is at least
        // a square off. (The worst reference corners are 5-6 px from ours, and as far off
        // their own board's homography.)
        let order = reference.as_ref().map(|r| {
            r.iter()
                .zip(&corners)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max)
        });
        println!(
            "{name}: 54 corners, homography RMS {rms:.3} px (worst {worst:.3}); largest distance to OpenCV's same-index corner {}",
            order.map_or("(OpenCV: not found)".to_string(), |d| format!("{d:.2} px"))
        );
        assert!(
            rms < 0.5 && worst < 1.5,
            "{name}: RMS {rms:.3}, worst {worst:.3} px off the board's homography"
        );
        if let Some(d) = order {
            assert!(
                d < 9.0,
                "{name}: {d:.2} px from OpenCV's corner of the same index"
            );
        }
        views.push(corners);
    }
    println!(
        "found on {found} of {} real thermal frames (OpenCV's reference after a manual high-pass: 6)",
        names.len()
    );
    assert!(found >= 6);
    let calibration = artuga::estimation::calibrate::calibrate_board(
        &Board::Checker(board),
        &views,
        size.0,
        size.1,
        artuga::estimation::calibrate::Model::PinholeK5,
    )
    .unwrap();
    let c = &calibration.camera;
    let sd = &calibration.std_dev;
    println!(
        "thermal calibration from {} real views: RMS {:.3} px; fx {:.1} ± {:.1}, fy {:.1} ± {:.1}, cx {:.1} ± {:.1}, cy {:.1} ± {:.1} px, distortion {:?}",
        calibration.views.len(),
        calibration.rms_px,
        c.fx,
        sd[0],
        c.fy,
        sd[1],
        c.cx,
        sd[2],
        c.cy,
        sd[3],
        c.distortion
    );
    // Corners that fit their homographies to 0.3-0.4 px give a reprojection RMS no larger.
    assert!(calibration.rms_px < 0.5, "RMS {}", calibration.rms_px);
}

/// OpenCV's ArUco tutorial camera files: one without an image size (it takes the image's), one
/// with it (a different image size is refused).
#[test]
fn reads_opencv_tutorial_camera_files() {
    let Some(data) = realdata() else {
        return;
    };
    let folder = data.join("opencv_contrib_aruco");
    let params = &std::fs::read_to_string(folder.join("tutorial_camera_params.yml")).unwrap();
    let e = artuga::formats::camera_file::parse("tutorial_camera_params.yml", params).unwrap_err();
    assert_eq!(
        e.to_string(),
        "tutorial_camera_params.yml: missing key 'image_width'; the image size in pixels (image_width, image_height)"
    );
    let c = artuga::formats::camera_file::parse_for_image(
        "tutorial_camera_params.yml",
        params,
        640,
        480,
    )
    .unwrap();
    assert_eq!((c.width, c.height), (640, 480));
    assert_eq!(
        (c.fx, c.fy, c.cx, c.cy),
        (628.158, 628.156, 324.099, 260.908)
    );
    assert_eq!(
        c.distortion,
        [0.0995485, -0.206384, 0.00754589, 0.00336531, 0.0]
    );

    let charuco_text =
        &std::fs::read_to_string(folder.join("tutorial_camera_charuco.yml")).unwrap();
    let c =
        artuga::formats::camera_file::parse("tutorial_camera_charuco.yml", charuco_text).unwrap();
    // The file's digits, as OpenCV wrote them.
    #[allow(clippy::excessive_precision)]
    let charuco = artuga::model::camera::Camera::new(
        640,
        480,
        452.51072219637672,
        456.76707935146891,
        317.70297317353277,
        277.75155919135995,
        [
            0.12136925618707872,
            -1.0854664722560681,
            0.00011786843796668460,
            -0.00046240686046485508,
            2.9542589406810080,
        ],
    )
    .unwrap();
    assert_eq!(c, charuco);
    let e = artuga::formats::camera_file::parse_for_image(
        "tutorial_camera_charuco.yml",
        charuco_text,
        1280,
        960,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("line 4: image_width/image_height: the camera was calibrated at 640x480 px"),
        "{e}"
    );
}

/// OpenCV's ArUco tutorial dictionary YAML (35 codes of 6 × 6 bits) loads as a dictionary.
#[test]
fn the_opencv_yaml_of_the_tutorial_loads_as_a_dictionary() {
    let Some(data) = realdata() else {
        return;
    };
    let path = data.join("opencv_contrib_aruco/tutorial_dict.yml");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(["dict", "show", &path.display().to_string(), "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["bits"], 6);
    assert_eq!(v["codes"].as_array().unwrap().len(), 35);
    assert_eq!(v["codes"][0], "101011111011111001001001101100000000");
}

/// Reads `truth.json`-style entries (`image`, `dict`, `ids`) and detects each image with
/// `border` cells of black border: (image, found ids, expected ids).
fn id_sets(
    folder: &std::path::Path,
    list: &str,
    border: usize,
) -> Vec<(String, Vec<usize>, Vec<usize>)> {
    let entries: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join(list)).unwrap()).unwrap();
    let mut config = DetectorConfig::default();
    config.decode.border_cells = border;
    entries
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            let image = e["image"].as_str().unwrap().to_string();
            let dict = e["dict"].as_str().unwrap();
            let expected: Vec<usize> = e["ids"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap() as usize)
                .collect();
            let gray = read_gray(&folder.join(&image)).unwrap();
            let found: Vec<usize> = detect(&gray, &dictionary(dict, folder), &config)
                .iter()
                .map(|d| d.id)
                .collect();
            (image, found, expected)
        })
        .collect()
}

/// Every listed id found once, no other id, per image.
fn assert_ids(results: &[(String, Vec<usize>, Vec<usize>)]) {
    let mut failures = Vec::new();
    for (image, found, expected) in results {
        let mut sorted = found.clone();
        sorted.sort_unstable();
        let mut wanted = expected.clone();
        wanted.sort_unstable();
        let hits = wanted.iter().filter(|id| sorted.contains(id)).count();
        let wrong: Vec<usize> = sorted
            .iter()
            .copied()
            .filter(|id| !wanted.contains(id))
            .collect();
        println!(
            "{image}: found {hits}/{}, wrong ids {wrong:?}",
            wanted.len()
        );
        if sorted != wanted {
            failures.push(format!("{image}: found {sorted:?}, expected {wanted:?}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Kalibr AprilGrids (EuRoC, TUM-VI 16-bit fisheye frames, an iPhone photo of a monitor): the
/// black corner squares touch every tag's border. OpenCV 5.1 reads 66 + 1 + 0 + 0 of the 174
/// tags and AprilTag 3 none; the source's own detector asserts all of them (66 / 36 / 36 / 36),
/// and so does this test: every tag, once, and no other id, with the default border (the
/// decoder also reads a border one cell wider than asked: Kalibr's two cells).
#[test]
fn every_tag_of_the_real_aprilgrids_is_found() {
    let Some(root) = realdata() else { return };
    assert_ids(&id_sets(&root.join("aprilgrid_rs"), "truth.json", 1));
}

/// The same real AprilGrid frames read as Kalibr grids (`detect_aprilgrid`): every tag the
/// source counts, ids 0..N−1, and each tag's corners on Kalibr's grid points — checked
/// locally, so that it holds through the fisheye lenses and without the grids' printed sizes:
/// the gap from a tag to its right-hand neighbour (id + 1) runs along the tag's own bottom
/// edge (bottom-left → bottom-right) and the gap to the tag above (id + tagCols) along its
/// left edge (bottom-left → top-left), each about a tagSpacing (0.3) of the tag's side. A
/// rotated tag, a mirrored or transposed id order, or corners in another order fail it. The
/// grids: 6 × 6 for EuRoC and TUM-VI (36 tags; their published targets are 6 × 6 tags of
/// 88 mm, spacing 0.3), 11 columns × 6 rows on the iPhone photo (66, counted on the photo).
/// The EuRoC frame is also fitted through EuRoC's published cam0 calibration (MAV dataset
/// `cam0/sensor.yaml`: fu 458.654, fv 457.296, cu 367.215, cv 248.375, radial-tangential
/// −0.28340811, 0.07395907, 0.00019359, 1.76187114e-05), its RMS printed. (A calibration of
/// our own needs three views of one camera; these are four frames of three cameras.)
#[test]
fn the_real_aprilgrids_read_as_kalibr_grids() {
    use artuga::designs::board::AprilGrid;
    use artuga::estimation::aprilgrid_detect::detect_aprilgrid;
    let Some(root) = realdata() else { return };
    let folder = root.join("aprilgrid_rs");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("truth.json")).unwrap()).unwrap();
    let mut failures = Vec::new();
    for (image, cols, rows) in [
        ("EuRoC.png", 6, 6),
        ("TUM_VI.png", 6, 6),
        ("r45.png", 6, 6),
        ("iphone.png", 11, 6),
    ] {
        let entry = truth
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["image"] == image)
            .unwrap();
        let expected = entry["count"].as_u64().unwrap() as usize;
        let board = AprilGrid::new(cols, rows, 88.0, 0.3, 0.0).unwrap();
        assert_eq!(
            board.count(),
            expected,
            "{image}: the grid holds the source's count"
        );
        let gray = read_gray(&folder.join(image)).unwrap();
        let Some(found) = detect_aprilgrid(&gray, &board) else {
            failures.push(format!("{image}: no view"));
            continue;
        };
        let ids: Vec<usize> = found.tags.iter().map(|t| t.id).collect();
        let (mut worst_cos, mut ratios) = (1.0f64, Vec::new());
        let corners = |id: usize| found.tags.iter().find(|t| t.id == id).map(|t| t.corners);
        for t in &found.tags {
            let [bl, br, _, tl] = t.corners;
            let right = (t.id % cols + 1 < cols)
                .then(|| corners(t.id + 1))
                .flatten();
            let up = (t.id + cols < board.count())
                .then(|| corners(t.id + cols))
                .flatten();
            // (edge of this tag, gap to the neighbour's matching corner)
            let mut pairs = Vec::new();
            if let Some(n) = right {
                pairs.push((br - bl, n[0] - br));
            }
            if let Some(n) = up {
                pairs.push((tl - bl, n[0] - tl));
            }
            for (edge, gap) in pairs {
                worst_cos = worst_cos.min(edge.dot(&gap) / (edge.norm() * gap.norm()));
                ratios.push(gap.norm() / edge.norm());
            }
        }
        let (lo, hi) = ratios
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &r| (a.min(r), b.max(r)));
        println!(
            "{image}: {}/{expected} tags as a {cols}x{rows} grid, neighbour gaps along the tag edges (worst cos {worst_cos:.3}), gap/side {lo:.3} … {hi:.3}",
            ids.len()
        );
        if ids != (0..expected).collect::<Vec<_>>() {
            failures.push(format!("{image}: ids {ids:?}"));
        }
        // Along the edge within 11° (fisheye curvature over one gap is a few degrees; a wrong
        // numbering or corner order turns the gap by 90° or 180°), and a gap of 0.3 ± 0.06 of
        // the side (perspective and the lens stretch a tag against its neighbour's gap by a
        // few per cent; a wrong order gives 1 + 2 · 0.3 or more). Measured: cos ≥ 0.999,
        // 0.283 … 0.339.
        if worst_cos < 0.98 || lo < 0.24 || hi > 0.36 {
            failures.push(format!(
                "{image}: neighbours off the grid (cos {worst_cos:.3}, gap/side {lo:.3} … {hi:.3})"
            ));
        }
        if image == "EuRoC.png" {
            let camera = artuga::model::camera::Camera {
                width: 752,
                height: 480,
                fx: 458.654,
                fy: 457.296,
                cx: 367.215,
                cy: 248.375,
                distortion: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05, 0.0],
            };
            let object = board.object_points_m();
            let (o, p): (Vec<_>, Vec<_>) = found
                .tags
                .iter()
                .flat_map(|t| t.point_ids.iter().zip(t.corners))
                .map(|(&i, c)| (object[i], c))
                .unzip();
            let (pose, rms) =
                artuga::estimation::calibrate::extrinsic::planar_pose(&camera, &o, &p).unwrap();
            let t = pose.0.translation.vector;
            println!(
                "EuRoC.png through EuRoC's cam0 calibration: {} corners, RMS {rms:.3} px, board origin at ({:.3}, {:.3}, {:.3}) m",
                o.len(),
                t.x,
                t.y,
                t.z
            );
            // A published calibration and Kalibr's layout: a wrong corner order is tens of
            // pixels off (52 px before the half turn was found); the detector's corners on a
            // 752 x 480 frame through another program's calibration, within a pixel
            // (measured 0.27 px; 0.42 px before the tag corners were refined as X-junctions).
            if rms > 1.0 {
                failures.push(format!("EuRoC.png: RMS {rms} px through cam0"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Webcam photos of 4x4_1000 markers on a desk, some on grid paper (a false-positive trap:
/// OpenCV with that project's parameters reports ids that are not there), and one hand-held
/// far / mid / near: every listed id, no other.
#[test]
fn the_desk_photos_give_their_ids_and_the_grid_paper_none() {
    let Some(root) = realdata() else { return };
    assert_ids(&id_sets(
        &root.join("kerbaljeb_ece499"),
        "groundtruth.json",
        1,
    ));
}

/// Issue 15: the two real 64-ring factory scans (`pjlab_lidar/`, 113 k points, no ArTuga in
/// them: road signs, reflective tape and hole boards) give no marker, with or without an id,
/// for every built-in dictionary and every marker side from 10 to 50 cm. Before issue 15 the
/// detector reported 633 markers over these 440 runs. Also prints the detection time per
/// frame (the bench, `benches/lidar.rs`, is where the time is measured).
#[test]
fn real_lidar_scans_without_a_marker_give_no_marker() {
    use artuga::sensing::lidar::{LidarConfig, LidarDetector};
    let Some(dir) = realdata() else {
        return;
    };
    let mut reported = Vec::new();
    let mut runs = 0;
    for name in ["factory_1.pcd", "factory_10.pcd"] {
        let cloud = artuga::formats::cloud::read(&dir.join("pjlab_lidar").join(name)).unwrap();
        // A full frame: the test is about real scenes, not a crop.
        assert!(cloud.returns().count() > 100_000, "{name}");
        let mut slowest: f64 = 0.0;
        for dictionary in artuga::model::dictionary::builtin_all() {
            for side_cm in [10, 15, 20, 22, 25, 30, 35, 40, 45, 50] {
                let config = LidarConfig {
                    side_m: f64::from(side_cm) / 100.0,
                    ..LidarConfig::default()
                };
                let detector = LidarDetector::new(&dictionary, config).unwrap();
                let start = std::time::Instant::now();
                let found = detector.detect(&cloud).unwrap();
                slowest = slowest.max(start.elapsed().as_secs_f64() * 1e3);
                runs += 1;
                for d in found {
                    reported.push(format!(
                        "{name} {} {side_cm} cm: id {:?} at {:?} confidence {:.2}",
                        dictionary.name(),
                        d.id,
                        d.centre,
                        d.confidence
                    ));
                }
            }
        }
        println!("{name}: slowest detection {slowest:.1} ms (a test run, not the bench)");
    }
    assert_eq!(runs, 440);
    assert!(reported.is_empty(), "{}", reported.join("\n"));
}

/// `lidar detect --sensor` on the real negatives: the factory frames' 64-ring head is not
/// named by their source (OpenCalib) and is none of the catalogue's, so every model of the
/// catalogue is tried: with each, no marker for the two dictionaries that gave the most false
/// markers before issue 15 (4x4_50 and aruco_original) at every side from 10 to 50 cm. (The
/// issue's two Ouster OS1-64 lab frames are not in the real-data folder: not tested here.)
#[test]
fn real_lidar_scans_without_a_marker_give_no_marker_with_any_sensor_model() {
    use artuga::model::lidar_sensors::{NAMES, sensor};
    use artuga::sensing::lidar::{LidarConfig, LidarDetector};
    let Some(dir) = realdata() else {
        return;
    };
    let mut reported = Vec::new();
    let mut runs = 0;
    for name in ["factory_1.pcd", "factory_10.pcd"] {
        let cloud = artuga::formats::cloud::read(&dir.join("pjlab_lidar").join(name)).unwrap();
        assert!(cloud.returns().count() > 100_000, "{name}");
        for model in NAMES {
            for dict in ["4x4_50", "aruco_original"] {
                let dictionary = artuga::model::dictionary::builtin(dict).unwrap();
                for side_cm in [10, 15, 20, 22, 25, 30, 35, 40, 45, 50] {
                    let config = LidarConfig {
                        side_m: f64::from(side_cm) / 100.0,
                        sensor: Some(sensor(model, 1024).unwrap()),
                        ..LidarConfig::default()
                    };
                    let found = LidarDetector::new(&dictionary, config)
                        .unwrap()
                        .detect(&cloud)
                        .unwrap();
                    runs += 1;
                    for d in found {
                        reported.push(format!(
                            "{name} --sensor {model} {dict} {side_cm} cm: id {:?} at {:?}",
                            d.id, d.centre
                        ));
                    }
                }
            }
        }
    }
    println!("{runs} runs, {} markers reported", reported.len());
    assert_eq!(runs, 640);
    assert!(reported.is_empty(), "{}", reported.join("\n"));
}

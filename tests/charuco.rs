//! The ChArUco board: rendered through distorted cameras at known poses, its corners found
//! with the right ids against the render's truth, partial views kept, and the camera
//! calibrated back from the views; the printed PNG read back at its printed places; bad flags
//! refused.

use artuga::designs::board::charuco::CharucoTarget;
use artuga::designs::board::{Board, Charuco};
use artuga::estimation::calibrate::{Model, calibrate_board, calibration_poses};
use artuga::estimation::charuco_detect::detect_charuco;
use artuga::model::camera::Camera;
use artuga::simulation::render::{Renderer, VisualScene};
use nalgebra::Point2;

/// 6 x 8 squares of 40 mm (240 x 320 mm, about the circle board's size, so the calibration
/// poses made for it keep most of the board in the image) with 30 mm 4x4_50 markers: a
/// marker cell is 5 mm, about 6 px at the poses' 1 m through the visual preset.
fn board() -> Charuco {
    Charuco::new(6, 8, 40.0, 30.0, "4x4_50", false, 10.0).unwrap()
}

/// `preset` with a principal point off the centre, fy ≠ fx and barrel distortion (the other
/// boards' calibration tests' camera, for either preset).
fn distorted(preset: Camera) -> Camera {
    Camera {
        cx: preset.cx + 7.3,
        cy: preset.cy - 4.1,
        fy: preset.fy * 1.002,
        distortion: [-0.12, 0.08, 0.0008, -0.0005, 0.0],
        ..preset
    }
}

/// One view: the detected corners (every ChArUco corner, NaN where not found; empty when the
/// view did not count) and the true projections of all corners.
type View = (Vec<Point2<f64>>, Vec<Option<Point2<f64>>>);

/// Per calibration pose (depths times `scale`), its view through `truth`, with noise of
/// `noise` gray levels.
fn views(truth: Camera, scale: f64, noise: f64) -> Vec<View> {
    let renderer = Renderer::new(truth).unwrap();
    let b = board();
    let target = CharucoTarget::new(b.clone());
    let scene = VisualScene {
        noise_sigma: noise,
        ..VisualScene::default()
    };
    calibration_poses(18, scale)
        .iter()
        .enumerate()
        .map(|(k, pose)| {
            let (image, _) = renderer.visual(&target, pose, &scene, k as u64).unwrap();
            let d = detect_charuco(&image, &b);
            let found = if d.is_view(&b) {
                d.points(&b)
            } else {
                Vec::new()
            };
            let expected = b
                .corners_target_m()
                .iter()
                .map(|p| truth.project(&pose.transform_point(p)))
                .collect();
            (found, expected)
        })
        .collect()
}

/// (views counted, corners found, worst and RMS corner error in px).
fn corner_errors(v: &[View]) -> (usize, usize, f64, f64) {
    let (mut worst, mut sum, mut n, mut counted) = (0.0f64, 0.0, 0, 0);
    for (found, truth) in v.iter().filter(|(f, _)| !f.is_empty()) {
        counted += 1;
        for (p, q) in found.iter().zip(truth) {
            if p.x.is_finite() {
                let d = (p - q.expect("a found corner projects")).norm();
                worst = worst.max(d);
                sum += d * d;
                n += 1;
            }
        }
    }
    (counted, n, worst, (sum / n.max(1) as f64).sqrt())
}

#[test]
fn rendered_corners_are_found_with_their_ids() {
    for (noise, limit_max, limit_rms) in [(0.0, 0.2, 0.04), (1.0, 0.25, 0.05)] {
        let v = views(distorted(Camera::visual_preset()), 1.0, noise);
        let (counted, n, worst, rms) = corner_errors(&v);
        let full = v
            .iter()
            .filter(|(f, _)| !f.is_empty() && f.iter().all(|p| p.x.is_finite()))
            .count();
        println!(
            "noise {noise}: {counted}/18 views ({full} with all 35 corners), {n} corners, error max {worst:.4} px, RMS {rms:.4} px"
        );
        assert!(counted >= 16, "noise {noise}: {counted} views of 18");
        assert!(full >= 12, "noise {noise}: {full} full views of 18");
        // A corner under the wrong id is a square (≥ 30 px here) away. The limits are the
        // checkerboard's refinement (the same code) on the rendered saddles under perspective
        // and lens distortion, in windows kept off the markers (radius 0.7 × the distance to
        // the nearest marker corner, 6-9 px here, where the checkerboard's reach 15 px):
        // measured 0.150 px at worst, RMS 0.031 px noise-free, 0.154 px and 0.032 px with
        // σ = 1 gray level of noise.
        assert!(
            worst < limit_max && rms < limit_rms,
            "noise {noise}: max {worst}, RMS {rms}"
        );
    }
}

/// Calibrates from the views and checks the tolerances; prints the figures.
fn recovered(truth: Camera, scale: f64, name: &str) {
    let v: Vec<Vec<Point2<f64>>> = views(truth, scale, 1.0)
        .into_iter()
        .map(|(f, _)| f)
        .collect();
    let partial = v
        .iter()
        .filter(|f| f.iter().any(|p| !p.x.is_finite()))
        .count();
    let got = calibrate_board(
        &Board::Charuco(board()),
        &v,
        truth.width,
        truth.height,
        Model::PinholeK5,
    )
    .unwrap();
    let c = &got.camera;
    println!(
        "{name}: fx {:.3} ({:.3}, {:+.4} %), fy {:.3} ({:.3}, {:+.4} %), cx {:.3} ({:.3}), cy {:.3} ({:.3}), k1 {:.5} ({:.5}), RMS {:.4} px, {} views ({partial} partial)",
        c.fx,
        truth.fx,
        100.0 * (c.fx / truth.fx - 1.0),
        c.fy,
        truth.fy,
        100.0 * (c.fy / truth.fy - 1.0),
        c.cx,
        truth.cx,
        c.cy,
        truth.cy,
        c.distortion[0],
        truth.distortion[0],
        got.rms_px,
        got.views.len()
    );
    // The tolerances.
    assert!((c.fx / truth.fx - 1.0).abs() < 0.002, "{name}: fx");
    assert!((c.fy / truth.fy - 1.0).abs() < 0.002, "{name}: fy");
    assert!((c.cx - truth.cx).abs() < 1.0, "{name}: cx");
    assert!((c.cy - truth.cy).abs() < 1.0, "{name}: cy");
    assert!(
        (c.distortion[0] - truth.distortion[0]).abs() < 0.01,
        "{name}: k1"
    );
    // σ = 1 gray level of noise on the saddle refinement: well under a fifth of a pixel.
    assert!(got.rms_px < 0.2, "{name}: RMS {}", got.rms_px);
}

#[test]
fn a_visual_camera_is_recovered_from_rendered_charuco_boards() {
    recovered(distorted(Camera::visual_preset()), 1.0, "visual preset");
}

#[test]
fn a_thermal_camera_is_recovered_from_rendered_charuco_boards() {
    // The 640 x 512 preset sees the board from 0.6 of the visual poses' depths, so that its
    // markers keep about the visual camera's pixels per cell.
    recovered(distorted(Camera::thermal_preset()), 0.6, "thermal preset");
}

#[test]
fn a_view_with_part_of_the_board_keeps_the_corners_it_sees() {
    // At 0.45 of the poses' depths the 640 x 512 image cuts the board in some views.
    let v = views(distorted(Camera::thermal_preset()), 0.45, 0.0);
    let partial: Vec<usize> = v
        .iter()
        .filter(|(f, _)| !f.is_empty())
        .map(|(f, _)| f.iter().filter(|p| p.x.is_finite()).count())
        .filter(|&n| n < 35)
        .collect();
    println!("views with part of the board: corners found {partial:?}");
    assert!(!partial.is_empty(), "the scene does test partial views");
    let (_, _, worst, _) = corner_errors(&v);
    // The ids are right (a wrong one is a square, ≥ 20 px, away) and the corners as good as
    // in full views.
    assert!(worst < 0.25, "a corner {worst} px from the truth");
}

#[test]
fn a_hidden_marker_drops_the_corners_it_touches_as_opencv_does() {
    // OpenCV's minMarkers = 2: a corner needs both its markers. Marker 0 of this board lies
    // in square (1, 0) and touches corners 0 and 1.
    let b = board();
    let truth = Camera::visual_preset();
    let renderer = Renderer::new(truth).unwrap();
    let pose = &calibration_poses(18, 1.0)[0];
    let scene = VisualScene::default();
    let (mut image, _) = renderer
        .visual(&CharucoTarget::new(b.clone()), pose, &scene, 0)
        .unwrap();
    let all = detect_charuco(&image, &b);
    assert_eq!(all.corner_ids, (0..35).collect::<Vec<_>>());
    let m0 = &all.markers[0];
    assert_eq!(m0.id, 0);
    let (x0, x1) = m0
        .corners
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), p| (a.min(p.x), b.max(p.x)));
    let (y0, y1) = m0
        .corners
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), p| (a.min(p.y), b.max(p.y)));
    for y in (y0 + 2.0) as usize..(y1 - 2.0) as usize {
        for x in (x0 + 2.0) as usize..(x1 - 2.0) as usize {
            image.data[y * image.width as usize + x] = 255;
        }
    }
    let hidden = detect_charuco(&image, &b);
    assert!(hidden.markers.iter().all(|m| m.id != 0));
    assert_eq!(hidden.corner_ids, (2..35).collect::<Vec<_>>());
    let one = artuga::estimation::charuco_detect::detect_charuco_with(
        &image,
        &b,
        &artuga::estimation::charuco_detect::CharucoConfig { min_markers: 1 },
    );
    assert_eq!(one.corner_ids, (0..35).collect::<Vec<_>>());
}

/// Runs the binary; (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_charuco_boards_are_refused_naming_the_flag_and_nothing_is_written() {
    let dir = std::env::temp_dir().join(format!("artuga-charuco-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("b");
    let out = out.to_str().unwrap();
    for (flags, field, allowed) in [
        (&["--marker", "40mm"][..], "marker:", "marker < the square"),
        (&["--marker", "45mm"][..], "marker:", "marker < the square"),
        (
            &["--squares", "12x10", "--dict", "4x4_50"][..],
            "dict:",
            "at least 60 codes",
        ),
        (&["--dict", "6x6_nope"][..], "dict:", "6x6_250"),
        (&["--squares", "1x5"][..], "squares:", "2..=128"),
        (&["--squares", "5"][..], "squares:", "COLSxROWS"),
        (&["--square", "0.5mm"][..], "square:", "1 mm to 10 m"),
        (&["--tags", "6x6"][..], "tags:", "aprilgrid"),
    ] {
        let mut args = vec!["make", "board", "--pattern", "charuco", "--out", out];
        args.extend_from_slice(flags);
        let (code, _, stderr) = run(&args);
        assert_eq!(code, 2, "{flags:?}: {stderr}");
        assert_eq!(
            stderr.trim().lines().count(),
            1,
            "{flags:?}: one line: {stderr}"
        );
        assert!(
            stderr.contains(field) && stderr.contains(allowed),
            "{flags:?}: {stderr}"
        );
        assert!(!dir.join("b").exists(), "{flags:?}: nothing written");
    }
    // The ChArUco board's flags are refused for the other patterns.
    for flags in [
        &["--marker", "20mm"][..],
        &["--legacy"][..],
        &["--dict", "6x6_250"][..],
    ] {
        let mut args = vec!["make", "board", "--pattern", "aprilgrid", "--out", out];
        args.extend_from_slice(flags);
        let (code, _, stderr) = run(&args);
        assert_eq!(code, 2, "{flags:?}");
        assert!(stderr.contains("charuco"), "{flags:?}: {stderr}");
        assert!(!dir.join("b").exists(), "{flags:?}: nothing written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_printed_png_is_read_back_at_its_printed_places() {
    let dir = std::env::temp_dir().join(format!("artuga-charuco-png-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let (code, _, stderr) = run(&[
        "make",
        "board",
        "--pattern",
        "charuco",
        "--squares",
        "5x7",
        "--square",
        "40mm",
        "--marker",
        "20mm",
        "--dict",
        "6x6_250",
        "--dpi",
        "100",
        "--out",
        d,
    ]);
    assert_eq!(code, 0, "{stderr}");
    let board = match artuga::designs::board::description::parse_board(
        "board.json",
        &std::fs::read_to_string(dir.join("board.json")).unwrap(),
    )
    .unwrap()
    {
        Board::Charuco(b) => b,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        board,
        Charuco::new(5, 7, 40.0, 20.0, "6x6_250", false, 20.0).unwrap()
    );
    assert!(
        !dir.join("kalibr_target.yaml").exists(),
        "Kalibr has no ChArUco target"
    );
    let image = artuga::formats::image::read_gray(&dir.join("charuco-5x7.png")).unwrap();
    let found = detect_charuco(&image, &board);
    assert_eq!(found.corner_ids, (0..24).collect::<Vec<_>>());
    assert_eq!(
        found.markers.iter().map(|m| m.id).collect::<Vec<_>>(),
        (0..17).collect::<Vec<_>>()
    );
    // At 100 dpi a mm is 100/25.4 px; object point (x, y) (y down, origin at the squares'
    // top-left) lies at (margin + x, margin + y) mm from the image's top-left, minus half a
    // pixel (pixel centres).
    let px = 100.0 / 25.4;
    let object = board.object_points_m();
    let mut worst = 0.0f64;
    for (&id, p) in found.corner_ids.iter().zip(&found.corners) {
        let x = (20.0 + object[id].x * 1000.0) * px - 0.5;
        let y = (20.0 + object[id].y * 1000.0) * px - 0.5;
        worst = worst.max((p.x - x).abs()).max((p.y - y).abs());
    }
    println!("printed PNG at 100 dpi: worst corner offset {worst:.3} px");
    // The PNG's edges are drawn at the raster's resolution (157.48 px a square): within
    // 0.3 px, as the checkerboard's printed PNG (measured 0.159 px); a wrong id is a square
    // away.
    assert!(worst < 0.3, "worst {worst}");
    let (code, stdout, stderr) = run(&[
        "detect-board",
        &format!("{d}/charuco-5x7.png"),
        "--board",
        &format!("{d}/board.json"),
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let entry = &report[0];
    assert_eq!(entry["pattern"], "charuco");
    assert_eq!(entry["found"], true);
    assert_eq!(entry["charuco_ids"].as_array().unwrap().len(), 24);
    assert_eq!(entry["markers"].as_array().unwrap().len(), 17);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn noise_and_flat_images_give_no_corners() {
    let b = board();
    let mut state = 12345u64;
    let data: Vec<u8> = (0..640 * 480)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 56) as u8
        })
        .collect();
    let noise = artuga::model::image::Gray8 {
        width: 640,
        height: 480,
        data,
    };
    assert!(detect_charuco(&noise, &b).corner_ids.is_empty());
    let tiny = artuga::model::image::Gray8 {
        width: 3,
        height: 2,
        data: vec![0; 6],
    };
    assert!(detect_charuco(&tiny, &b).corner_ids.is_empty());
}

//! The AprilGrid: rendered through distorted cameras at known poses, its tags found with
//! their corners on the right grid points against the render's truth, and the camera
//! calibrated back from the (partial) views; the printed PNG read back at its printed
//! positions; bad flags refused.

use artuga::designs::board::aprilgrid::AprilGridTarget;
use artuga::designs::board::{AprilGrid, Board};
use artuga::estimation::aprilgrid_detect::{detect_aprilgrid, grid_tags};
use artuga::estimation::calibrate::{Model, calibrate_board, calibration_poses};
use artuga::model::camera::Camera;
use artuga::simulation::render::{Renderer, VisualScene};
use nalgebra::Point2;

/// 6 x 6 tags of 40 mm, Kalibr's spacing 0.3: 324 mm across with the outer squares, about the
/// circle board's size, so the calibration poses (made for it) keep most tags in the image.
fn board() -> AprilGrid {
    AprilGrid::new(6, 6, 40.0, 0.3, 10.0).unwrap()
}

/// `preset` with a principal point off the centre, fy ≠ fx and barrel distortion (the
/// checkerboard's and the circle board's calibration tests' camera, for either preset).
fn distorted(preset: Camera) -> Camera {
    Camera {
        cx: preset.cx + 7.3,
        cy: preset.cy - 4.1,
        fy: preset.fy * 1.002,
        distortion: [-0.12, 0.08, 0.0008, -0.0005, 0.0],
        ..preset
    }
}

/// One view: the detected points (every grid point, NaN where not seen; empty when the view
/// did not count) and the true projections of all grid points.
type View = (Vec<Point2<f64>>, Vec<Option<Point2<f64>>>);

/// Per calibration pose (depths times `scale`), its view through `truth`, with noise of
/// `noise` gray levels.
fn views(truth: Camera, scale: f64, noise: f64) -> Vec<View> {
    let renderer = Renderer::new(truth).unwrap();
    let b = board();
    let target = AprilGridTarget::new(b.clone());
    let scene = VisualScene {
        noise_sigma: noise,
        ..VisualScene::default()
    };
    calibration_poses(18, scale)
        .iter()
        .enumerate()
        .map(|(k, pose)| {
            let (image, _) = renderer.visual(&target, pose, &scene, k as u64).unwrap();
            let found = detect_aprilgrid(&image, &b)
                .map(|d| d.points(&b))
                .unwrap_or_default();
            let expected = b
                .points_target_m()
                .iter()
                .map(|p| truth.project(&pose.transform_point(p)))
                .collect();
            (found, expected)
        })
        .collect()
}

/// (views counted, points seen, worst and RMS corner error in px).
fn corner_errors(v: &[View]) -> (usize, usize, f64, f64) {
    let (mut worst, mut sum, mut n, mut counted) = (0.0f64, 0.0, 0, 0);
    for (found, truth) in v.iter().filter(|(f, _)| !f.is_empty()) {
        counted += 1;
        for (p, q) in found.iter().zip(truth) {
            if p.x.is_finite() {
                let d = (p - q.expect("a seen point projects")).norm();
                worst = worst.max(d);
                sum += d * d;
                n += 1;
            }
        }
    }
    (counted, n, worst, (sum / n.max(1) as f64).sqrt())
}

#[test]
fn rendered_tags_land_on_their_grid_points() {
    for (noise, limit_max, limit_rms) in [(0.0, 0.3, 0.1), (1.0, 0.4, 0.15)] {
        let v = views(distorted(Camera::visual_preset()), 1.0, noise);
        let (counted, n, worst, rms) = corner_errors(&v);
        println!(
            "noise {noise}: {counted}/18 views, {n} points ({:.1} tags a view), corner error max {worst:.4} px, RMS {rms:.4} px",
            n as f64 / 4.0 / counted as f64
        );
        assert!(counted >= 16, "noise {noise}: {counted} views of 18");
        // A tag on the wrong grid points is off by a tag or a gap (≥ 20 px here); the limits
        // are the edge fit's under perspective and lens distortion (the touching-tags test
        // bounds clean renders at 0.5 px), plus σ = 1 gray level of noise.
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
        &Board::AprilGrid(board()),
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
    // σ = 1 gray level of noise on the edge fit: well under a fifth of a pixel.
    assert!(got.rms_px < 0.2, "{name}: RMS {}", got.rms_px);
}

#[test]
fn a_visual_camera_is_recovered_from_rendered_aprilgrids() {
    recovered(distorted(Camera::visual_preset()), 1.0, "visual preset");
}

#[test]
fn a_thermal_camera_is_recovered_from_rendered_aprilgrids() {
    // The 640 x 512 preset sees the board from 0.6 of the visual poses' depths, so that its
    // tags keep about the visual camera's pixels per cell (5 px at 1 m there).
    recovered(distorted(Camera::thermal_preset()), 0.6, "thermal preset");
}

#[test]
fn a_view_with_a_tag_cut_off_keeps_the_others() {
    // The calibration poses put the board partly out of the 640 x 512 image at 0.45 of their
    // depths: some views keep a part of the grid only.
    let v = views(distorted(Camera::thermal_preset()), 0.45, 0.0);
    let partial: Vec<usize> = v
        .iter()
        .filter(|(f, _)| !f.is_empty())
        .map(|(f, _)| f.iter().filter(|p| p.x.is_finite()).count() / 4)
        .filter(|&tags| tags < 36)
        .collect();
    println!("views with part of the grid: tags seen {partial:?}");
    assert!(!partial.is_empty(), "the scene does test partial views");
    let (_, _, worst, _) = corner_errors(&v);
    assert!(worst < 0.5, "a corner {worst} px from the truth");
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
fn bad_aprilgrids_are_refused_naming_the_flag_and_nothing_is_written() {
    let dir = std::env::temp_dir().join(format!("artuga-aprilgrid-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("b");
    let out = out.to_str().unwrap();
    for (flags, field, allowed) in [
        (&["--spacing", "0"][..], "spacing:", "0 < spacing < 1"),
        (&["--spacing", "1"][..], "spacing:", "0 < spacing < 1"),
        (&["--spacing", "1.5"][..], "spacing:", "0 < spacing < 1"),
        (&["--spacing", "-0.3"][..], "spacing:", "0 < spacing < 1"),
        (&["--spacing", "30mm"][..], "spacing:", "0 < spacing < 1"),
        (&["--tags", "0x3"][..], "tags:", "1..=64"),
        (&["--tags", "6"][..], "tags:", "COLSxROWS"),
        (&["--tags", "25x24"][..], "tags:", "587"),
        (&["--tag", "0mm"][..], "tag:", "positive"),
        (&["--tag", "0.5mm"][..], "tag:", "1 mm to 10 m"),
        (&["--squares", "10x7"][..], "squares:", "checkerboard"),
    ] {
        let mut args = vec!["make", "board", "--pattern", "aprilgrid", "--out", out];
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
    // The AprilGrid's flags are refused for the other patterns.
    let (code, _, stderr) = run(&["make", "board", "--tags", "6x6", "--out", out]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("tags:") && stderr.contains("aprilgrid"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_printed_png_is_read_back_at_its_printed_places() {
    let dir = std::env::temp_dir().join(format!("artuga-aprilgrid-png-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let (code, _, stderr) = run(&[
        "make",
        "board",
        "--pattern",
        "aprilgrid",
        "--tags",
        "4x3",
        "--tag",
        "30mm",
        "--spacing",
        "0.25",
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
        Board::AprilGrid(b) => b,
        other => panic!("{other:?}"),
    };
    assert_eq!(board, AprilGrid::new(4, 3, 30.0, 0.25, 20.0).unwrap());
    let kalibr = std::fs::read_to_string(dir.join("kalibr_target.yaml")).unwrap();
    for line in [
        "target_type: 'aprilgrid'",
        "tagCols: 4",
        "tagRows: 3",
        "tagSize: 0.03",
        "tagSpacing: 0.25",
    ] {
        assert!(kalibr.lines().any(|l| l == line), "{line} in {kalibr}");
    }
    let image = artuga::formats::image::read_gray(&dir.join("aprilgrid-4x3.png")).unwrap();
    let tags = grid_tags(&image, &board);
    let ids: Vec<usize> = tags.iter().map(|t| t.id).collect();
    assert_eq!(ids, (0..12).collect::<Vec<_>>());
    // At 100 dpi a mm is 100/25.4 px. Grid point (x, y) of the board frame (y up, origin at
    // tag 0's bottom-left) lies at (margin + gap + x, height - margin - gap - y) mm from the
    // image's top-left, minus half a pixel (pixel centres).
    let px = 100.0 / 25.4;
    let (_, h) = board.extent_mm();
    let o = 20.0 + board.gap_mm();
    let object = board.object_points_m();
    let mut worst = 0.0f64;
    for t in &tags {
        for (&i, p) in t.point_ids.iter().zip(&t.corners) {
            let x = (o + object[i].x * 1000.0) * px - 0.5;
            let y = (h - o - object[i].y * 1000.0) * px - 0.5;
            worst = worst.max((p.x - x).abs()).max((p.y - y).abs());
            // The PNG's edges are drawn at the raster's resolution (a tag's 118 px side is
            // not a whole number of pixels) and the corner is where two fitted edges meet:
            // within 0.4 px; a corner on the wrong grid point is a tag or a gap away.
            assert!(
                (p.x - x).abs() < 0.4 && (p.y - y).abs() < 0.4,
                "tag {} point {i}: {p} vs ({x}, {y})",
                t.id
            );
        }
    }
    println!("printed PNG at 100 dpi: worst corner offset {worst:.3} px");
    let (code, stdout, stderr) = run(&[
        "detect-board",
        &format!("{d}/aprilgrid-4x3.png"),
        "--board",
        &format!("{d}/board.json"),
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let entry = &report[0];
    assert_eq!(entry["pattern"], "aprilgrid");
    assert_eq!(entry["found"], true);
    assert_eq!(entry["min_tags"], 5);
    assert_eq!(entry["tags"].as_array().unwrap().len(), 12);
    assert_eq!(
        entry["tags"][5]["point_ids"],
        serde_json::json!([18, 19, 27, 26])
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn calibrate_reads_aprilgrid_views_from_files() {
    let dir = std::env::temp_dir().join(format!("artuga-aprilgrid-cal-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_str().unwrap();
    let (code, _, stderr) = run(&[
        "make",
        "board",
        "--pattern",
        "aprilgrid",
        "--tags",
        "6x6",
        "--tag",
        "40mm",
        "--spacing",
        "0.3",
        "--margin",
        "10mm",
        "--format",
        "svg",
        "--out",
        &format!("{d}/board"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let truth = distorted(Camera::visual_preset());
    let renderer = Renderer::new(truth).unwrap();
    let target = AprilGridTarget::new(board());
    let scene = VisualScene {
        noise_sigma: 1.0,
        ..VisualScene::default()
    };
    let mut args: Vec<String> = vec!["calibrate".into()];
    for (k, pose) in calibration_poses(18, 1.0).iter().enumerate() {
        let (image, _) = renderer.visual(&target, pose, &scene, k as u64).unwrap();
        let path = dir.join(format!("view{k:02}.png"));
        std::fs::write(&path, image.to_png()).unwrap();
        args.push(path.display().to_string());
    }
    args.extend([
        "--board".into(),
        format!("{d}/board/board.json"),
        "--out".into(),
        format!("{d}/cam.yaml"),
        "--json".into(),
    ]);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let fx = report["camera"]["fx"].as_f64().unwrap();
    let cx = report["camera"]["cx"].as_f64().unwrap();
    assert_eq!(report["board"]["pattern"], "aprilgrid");
    assert_eq!(report["board"]["cols"], 12);
    assert!(report["views"].as_array().unwrap().len() >= 16);
    assert!(
        (fx / truth.fx - 1.0).abs() < 0.002,
        "fx {fx} vs {}",
        truth.fx
    );
    assert!((cx - truth.cx).abs() < 1.0, "cx {cx} vs {}", truth.cx);
    assert!(dir.join("cam.ros.yaml").exists() && dir.join("cam.coverage.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn noise_and_flat_images_give_no_grid() {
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
    assert!(detect_aprilgrid(&noise, &b).is_none());
    let flat = artuga::model::image::Gray8 {
        width: 64,
        height: 48,
        data: vec![128; 64 * 48],
    };
    assert!(grid_tags(&flat, &b).is_empty());
    let tiny = artuga::model::image::Gray8 {
        width: 3,
        height: 2,
        data: vec![0; 6],
    };
    assert!(grid_tags(&tiny, &b).is_empty());
}

//! The checkerboard: rendered through a distorted camera at known poses, its inner corners
//! found in OpenCV's order against the render's truth, and the camera calibrated back.

use artuga::designs::board::checker::CheckerTarget;
use artuga::designs::board::{Board, Checkerboard};
use artuga::estimation::calibrate::{Model, calibrate_board, calibration_poses};
use artuga::estimation::checker_detect::detect_checkerboard;
use artuga::model::camera::Camera;
use artuga::simulation::render::{Renderer, VisualScene};
use nalgebra::Point2;

fn board() -> Checkerboard {
    Checkerboard::new(10, 7, 30.0, 20.0).unwrap()
}

/// A distorted camera of the visual preset's size and field of view (the circle board's
/// calibration test's).
fn camera() -> Camera {
    let preset = Camera::visual_preset();
    Camera {
        cx: preset.cx + 7.3,
        cy: preset.cy - 4.1,
        fy: preset.fy * 1.002,
        distortion: [-0.12, 0.08, 0.0008, -0.0005, 0.0],
        ..preset
    }
}

/// One view: the detected corners (empty when not found) and the true ones.
type View = (Vec<Point2<f64>>, Vec<Option<Point2<f64>>>);

/// Per pose, its view.
fn views(noise: f64) -> Vec<View> {
    let truth = camera();
    let renderer = Renderer::new(truth).unwrap();
    let b = board();
    let target = CheckerTarget { board: b.clone() };
    let scene = VisualScene {
        noise_sigma: noise,
        ..VisualScene::default()
    };
    calibration_poses(18, 1.0)
        .iter()
        .enumerate()
        .map(|(k, pose)| {
            let (image, _) = renderer.visual(&target, pose, &scene, k as u64).unwrap();
            let found = detect_checkerboard(&image, &b)
                .map(|d| d.corners)
                .unwrap_or_default();
            let expected = b
                .corners_target_m()
                .iter()
                .map(|p| truth.project(&pose.transform_point(p)))
                .collect();
            (found, expected)
        })
        .collect()
}

#[test]
fn rendered_corners_are_found_in_order_within_a_fifth_of_a_pixel() {
    for (noise, limit_max, limit_rms) in [(0.0, 0.15, 0.03), (1.0, 0.25, 0.06)] {
        let v = views(noise);
        let found = v.iter().filter(|(f, _)| !f.is_empty()).count();
        assert!(
            found >= 16,
            "noise {noise}: board found in {found} of 18 renders"
        );
        let (mut worst, mut sum, mut n) = (0.0f64, 0.0, 0);
        for (f, e) in v.iter().filter(|(f, _)| !f.is_empty()) {
            assert_eq!(f.len(), 54);
            for (p, q) in f.iter().zip(e) {
                let d = (p - q.expect("inside the image")).norm();
                worst = worst.max(d);
                sum += d * d;
                n += 1;
            }
        }
        let rms = (sum / n as f64).sqrt();
        println!(
            "noise {noise}: {found}/18 found, corner error max {worst:.4} px, RMS {rms:.4} px"
        );
        // A wrong order or a corner on the wrong junction is off by a whole square (~30+ px);
        // the limits are the sub-pixel estimator's: the renderer's supersampled edges are
        // exact, and the error left is the window's asymmetry under perspective and lens
        // distortion (noise-free), plus noise of σ = 1 gray level on a 200-level edge.
        assert!(
            worst < limit_max && rms < limit_rms,
            "noise {noise}: max {worst}, RMS {rms}"
        );
    }
}

#[test]
fn a_camera_is_recovered_from_rendered_checkerboards() {
    let truth = camera();
    let v: Vec<Vec<Point2<f64>>> = views(1.0).into_iter().map(|(f, _)| f).collect();
    let got = calibrate_board(
        &Board::Checker(board()),
        &v,
        truth.width,
        truth.height,
        Model::PinholeK5,
    )
    .unwrap();
    let c = &got.camera;
    println!(
        "fx {:.3} ({:.3}), fy {:.3} ({:.3}), cx {:.3} ({:.3}), cy {:.3} ({:.3}), k1 {:.5} ({:.5}), RMS {:.4} px, {} views",
        c.fx,
        truth.fx,
        c.fy,
        truth.fy,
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
    assert!((c.fx / truth.fx - 1.0).abs() < 0.002, "fx");
    assert!((c.fy / truth.fy - 1.0).abs() < 0.002, "fy");
    assert!((c.cx - truth.cx).abs() < 1.0, "cx");
    assert!((c.cy - truth.cy).abs() < 1.0, "cy");
    assert!((c.distortion[0] - truth.distortion[0]).abs() < 0.01, "k1");
    assert!(got.rms_px < 0.15, "RMS {}", got.rms_px);
}

/// Runs the binary; (exit code, stderr).
fn run(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_checkerboards_are_refused_naming_the_flag_and_nothing_is_written() {
    let dir = std::env::temp_dir().join(format!("artuga-checker-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("b");
    let out = out.to_str().unwrap();
    for (flags, field) in [
        (&["--squares", "10x1"][..], "squares:"),
        (&["--squares", "9x7"][..], "squares:"),
        (&["--squares", "ten"][..], "squares:"),
        (&["--square", "0mm"][..], "square:"),
        (&["--square", "-3mm"][..], "square:"),
        // The heated kit's flags and rules.
        (&["--tape-inset", "1mm"][..], "tape-inset:"),
        (&["--tape", "--tape-inset", "20mm"][..], "tape-inset:"),
        (&["--bed", "200x150mm"][..], "bed:"),
        (&["--sheet", "100x100mm"][..], "sheet:"),
        (
            &["--square", "0.5mm", "--min-feature", "1mm"][..],
            "square:",
        ),
        (&["--fit", "10mm"][..], "fit:"),
        (&["--camera-netd", "5"][..], "camera-netd:"),
    ] {
        let mut args = vec!["make", "board", "--pattern", "checkerboard", "--out", out];
        args.extend_from_slice(flags);
        let (code, stderr) = run(&args);
        assert_eq!(code, 2, "{flags:?}: {stderr}");
        assert_eq!(
            stderr.trim().lines().count(),
            1,
            "{flags:?}: one line: {stderr}"
        );
        assert!(stderr.contains(field), "{flags:?}: {stderr}");
        assert!(!dir.join("b").exists(), "{flags:?}: nothing written");
    }
    let (code, stderr) = run(&["make", "board", "--pattern", "chess", "--out", out]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("pattern:") && stderr.contains("checkerboard"),
        "{stderr}"
    );
    let (code, stderr) = run(&["make", "board", "--squares", "10x7", "--out", out]);
    assert_eq!(code, 2);
    assert!(stderr.contains("squares:"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_printed_png_is_read_back_in_order() {
    let dir = std::env::temp_dir().join(format!("artuga-checker-png-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let (code, stderr) = run(&[
        "make",
        "board",
        "--pattern",
        "checkerboard",
        "--squares",
        "7x4",
        "--square",
        "15mm",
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
        Board::Checker(b) => b,
        other => panic!("{other:?}"),
    };
    assert_eq!(board, Checkerboard::new(7, 4, 15.0, 20.0).unwrap());
    let image = artuga::formats::image::read_gray(&dir.join("checkerboard-7x4.png")).unwrap();
    let found = detect_checkerboard(&image, &board).expect("found");
    // At 100 dpi a mm is 100/25.4 px; corner (i, j) of the board frame lies at margin +
    // (j + 1, i + 1) squares from the top-left, minus half a pixel (pixel centres).
    let px = 100.0 / 25.4;
    for (k, p) in found.corners.iter().enumerate() {
        let (i, j) = ((k / 6) as f64, (k % 6) as f64);
        let x = (20.0 + (j + 1.0) * 15.0) * px - 0.5;
        let y = (20.0 + (i + 1.0) * 15.0) * px - 0.5;
        // The PNG's edges are drawn at the raster's resolution: within 0.3 px.
        assert!(
            (p.x - x).abs() < 0.3 && (p.y - y).abs() < 0.3,
            "corner {k}: {p} vs ({x}, {y})"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn calibrate_reads_checkerboard_views_from_files() {
    let dir = std::env::temp_dir().join(format!("artuga-checker-cal-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_str().unwrap();
    let (code, stderr) = run(&[
        "make",
        "board",
        "--pattern",
        "checkerboard",
        "--squares",
        "10x7",
        "--square",
        "30mm",
        "--format",
        "svg",
        "--out",
        &format!("{d}/board"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let truth = camera();
    let renderer = Renderer::new(truth).unwrap();
    let target = CheckerTarget { board: board() };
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
    assert_eq!(report["board"]["pattern"], "checkerboard");
    assert_eq!(report["board"]["cols"], 9);
    assert_eq!(report["views"].as_array().unwrap().len(), 18);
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
fn noise_and_flat_images_give_no_board_quickly() {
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
    let start = std::time::Instant::now();
    assert!(detect_checkerboard(&noise, &b).is_none());
    let flat = artuga::model::image::Gray8 {
        width: 64,
        height: 48,
        data: vec![128; 64 * 48],
    };
    assert!(detect_checkerboard(&flat, &b).is_none());
    let tiny = artuga::model::image::Gray8 {
        width: 3,
        height: 2,
        data: vec![0; 6],
    };
    assert!(detect_checkerboard(&tiny, &b).is_none());
    println!("noise, flat and tiny images: {:?}", start.elapsed());
    // Uniform noise has saddles everywhere: the candidate bound keeps it short.
    assert!(start.elapsed().as_secs_f64() < 2.0, "{:?}", start.elapsed());
}

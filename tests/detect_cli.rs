//! `artuga detect` as a user runs it: JSON schema, drawings, and bad input (one line per file,
//! exit 2 only when every file failed).

use std::path::Path;
use std::process::Command;

fn artuga(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// A printed marker rendered by `make marker` (a 4x4_50 id 7 PNG at 150 dpi).
fn marker_png(dir: &Path) -> String {
    let out = artuga(
        dir,
        &[
            "make", "marker", "--dict", "4x4_50", "--id", "7", "--size", "40mm", "--format", "png",
            "--dpi", "150", "--out", "m",
        ],
    );
    assert!(out.status.success());
    "m/marker-4x4_50-7.png".to_string()
}

#[test]
fn json_output_follows_the_schema_with_poses() {
    let dir = tempfile::tempdir().unwrap();
    let png = marker_png(dir.path());
    // An OpenCV camera file without an image size (as OpenCV's ArUco tutorial writes them):
    // it takes the image's.
    let camera = dir.path().join("camera.yml");
    std::fs::write(
        &camera,
        "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 600., 0., 157., 0., 600., 157., 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n",
    )
    .unwrap();
    let camera = camera.display().to_string();
    let out = artuga(
        dir.path(),
        &[
            "detect", &png, "--dict", "4x4_50", "--camera", &camera, "--length", "4cm", "--json",
            "--draw", "drawn",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let images = v.as_array().unwrap();
    assert_eq!(images.len(), 1);
    let image = &images[0];
    assert_eq!(image["image"], png);
    assert!(image["width"].as_u64().unwrap() > 0 && image["time_ms"].as_f64().unwrap() >= 0.0);
    let d = &image["detections"][0];
    assert_eq!(d["id"], 7);
    assert_eq!(d["corners"].as_array().unwrap().len(), 4);
    assert_eq!(d["hamming"], 0);
    for key in ["rvec", "tvec", "reprojection_error_px", "alternative"] {
        assert!(!d["pose"][key].is_null(), "pose.{key}");
    }
    assert_eq!(d["pose"]["tvec"].as_array().unwrap().len(), 3);
    assert!(
        dir.path()
            .join("drawn/marker-4x4_50-7.detections.png")
            .is_file()
    );
}

#[test]
fn unreadable_files_are_reported_and_the_rest_still_detected() {
    let dir = tempfile::tempdir().unwrap();
    let png = marker_png(dir.path());
    std::fs::write(dir.path().join("notes.png"), b"this is not an image").unwrap();
    let bytes = std::fs::read(dir.path().join(&png)).unwrap();
    std::fs::write(dir.path().join("cut.png"), &bytes[..bytes.len() / 3]).unwrap();
    let out = artuga(
        dir.path(),
        &[
            "detect",
            "notes.png",
            &png,
            "cut.png",
            "missing.png",
            "--dict",
            "4x4_50",
            "--json",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(0),
        "some images were read: {stderr}"
    );
    assert_eq!(
        stderr.lines().filter(|l| l.starts_with("error:")).count(),
        3,
        "{stderr}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 4);
    assert_eq!(v[1]["detections"][0]["id"], 7);
    assert!(v[0]["error"].is_string());
    // Every file failing is exit 2.
    let all_bad = artuga(
        dir.path(),
        &["detect", "notes.png", "cut.png", "--dict", "4x4_50"],
    );
    assert_eq!(all_bad.status.code(), Some(2));
}

#[test]
fn tiny_and_huge_images_are_refused_without_allocating() {
    let dir = tempfile::tempdir().unwrap();
    // A 1×1 PGM and a PGM whose header claims 30000 × 30000 pixels (900 Mpx).
    std::fs::write(dir.path().join("one.pgm"), b"P5\n1 1\n255\n\x80").unwrap();
    std::fs::write(
        dir.path().join("huge.pgm"),
        b"P5\n30000 30000\n255\n\x00\x00",
    )
    .unwrap();
    std::fs::write(dir.path().join("zero.pgm"), b"P5\n0 0\n255\n").unwrap();
    for name in ["one.pgm", "huge.pgm", "zero.pgm"] {
        let out = artuga(dir.path(), &["detect", name, "--dict", "4x4_50"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        // One image: its own error is the whole message (a summary follows only a batch).
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{name}: one line: {stderr}"
        );
        assert!(stderr.contains(name), "{stderr}");
    }
}

#[test]
fn bad_cameras_lengths_and_dictionaries_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let png = marker_png(dir.path());
    std::fs::write(
        dir.path().join("nan.yml"),
        "%YAML:1.0\nimage_width: 236\nimage_height: 236\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ .nan, 0., 118., 0., 500., 118., 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("neg.yml"),
        "%YAML:1.0\nimage_width: 236\nimage_height: 236\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ -500., 0., 118., 0., 500., 118., 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n",
    )
    .unwrap();
    for args in [
        vec![
            "detect",
            png.as_str(),
            "--dict",
            "4x4_50",
            "--camera",
            "nan.yml",
            "--length",
            "0.04",
        ],
        vec![
            "detect",
            png.as_str(),
            "--dict",
            "4x4_50",
            "--camera",
            "neg.yml",
            "--length",
            "0.04",
        ],
        vec![
            "detect",
            png.as_str(),
            "--dict",
            "4x4_50",
            "--camera",
            "nan.yml",
        ],
        vec![
            "detect",
            png.as_str(),
            "--dict",
            "4x4_50",
            "--camera",
            "neg.yml",
            "--length",
            "-1",
        ],
        vec!["detect", png.as_str(), "--dict", "9x9_50"],
    ] {
        let out = artuga(dir.path(), &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    }
}

#[test]
fn render_writes_an_image_and_its_truth_that_detect_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = artuga(
        dir.path(),
        &[
            "render",
            "--dict",
            "6x6_250",
            "--id",
            "17",
            "--distance",
            "1.5",
            "--yaw",
            "30",
            "--tilt",
            "-20",
            "--noise",
            "2",
            "--out",
            "v.png",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("v.truth.json")).unwrap()).unwrap();
    let det = artuga(
        dir.path(),
        &["detect", "v.png", "--dict", "6x6_250", "--json"],
    );
    let v: serde_json::Value = serde_json::from_slice(&det.stdout).unwrap();
    assert_eq!(v[0]["detections"][0]["id"], 17);
    for k in 0..4 {
        for a in 0..2 {
            let got = v[0]["detections"][0]["corners"][k][a].as_f64().unwrap();
            let want = truth["corners_px"][0][k][a].as_f64().unwrap();
            // Clean-ish render (noise σ 2): the 0.5 px corner bound.
            assert!((got - want).abs() < 0.5, "corner {k}: {got} vs {want}");
        }
    }
    // A kit manifest renders as the ArTuga stack in the thermal camera.
    assert!(
        artuga(
            dir.path(),
            &["make", "artuga", "--format", "svg", "--out", "kit"]
        )
        .status
        .success()
    );
    let thermal = artuga(
        dir.path(),
        &[
            "render",
            "--design",
            "kit/manifest.json",
            "--kit",
            "--modality",
            "thermal",
            "--distance",
            "2",
            "--out",
            "t.png",
        ],
    );
    assert!(
        thermal.status.success(),
        "{}",
        String::from_utf8_lossy(&thermal.stderr)
    );
    let det = artuga(
        dir.path(),
        &["detect", "t.png", "--dict", "4x4_50", "--json"],
    );
    let v: serde_json::Value = serde_json::from_slice(&det.stdout).unwrap();
    assert_eq!(v[0]["detections"][0]["id"], 0);
    // Bad input: one line, exit 2, nothing written.
    for args in [
        vec!["render", "--distance", "0", "--out", "bad.png"],
        vec![
            "render",
            "--distance",
            "1",
            "--modality",
            "sonar",
            "--out",
            "bad.png",
        ],
        vec![
            "render",
            "--distance",
            "1",
            "--dict",
            "8x8_9",
            "--out",
            "bad.png",
        ],
    ] {
        let out = artuga(dir.path(), &args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert_eq!(
            String::from_utf8_lossy(&out.stderr)
                .trim_end()
                .lines()
                .count(),
            1,
            "{args:?}"
        );
        assert!(!dir.path().join("bad.png").exists());
    }
}

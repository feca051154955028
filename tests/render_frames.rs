//! #21 item 6: one pose convention for every render. The camera and the LiDAR renders given the
//! same flags see the design at the same place relative to a rig whose camera and LiDAR sit
//! together and look the same way, so marker-mode `calibrate-extrinsic` on those renders finds
//! that rig: the LiDAR at the camera (no offset), camera z along the sensor's forward x, camera
//! x along its −y, camera y along its −z. (With the old ground-frame --x/--y the LiDAR came out
//! metres away, silently.)

use std::path::Path;
use std::process::Command;

fn artuga(dir: &Path, args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_artuga"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "artuga {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_same_flags_put_the_design_at_the_same_place_for_the_camera_and_the_lidar() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    artuga(d, &["camera", "preset", "visual", "--out", "cam.yaml"]);
    let (mut images, mut scans) = (Vec::new(), Vec::new());
    for (k, (x, y)) in [(0.0, 0.0), (0.3, 0.1), (-0.25, 0.2), (0.1, -0.3)]
        .iter()
        .enumerate()
    {
        let (x, y) = (x.to_string(), y.to_string());
        let (image, scan) = (format!("v{k}.png"), format!("l{k}.pcd"));
        let pose = ["--distance", "2", "--x", &x, "--y", &y];
        artuga(
            d,
            &[&["render", "visual", "--kit", "--out", &image][..], &pose].concat(),
        );
        artuga(
            d,
            &[&["render", "lidar", "--kit", "--out", &scan][..], &pose].concat(),
        );
        images.push(image);
        scans.push(scan);
    }
    let detect = |args: Vec<&str>, out: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_artuga"))
            .current_dir(d)
            .args(&args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::write(d.join(out), o.stdout).unwrap();
    };
    let mut args = vec!["detect"];
    args.extend(images.iter().map(String::as_str));
    args.extend([
        "--dict", "4x4_50", "--camera", "cam.yaml", "--length", "0.22", "--json",
    ]);
    detect(args, "visual.json");
    let mut args = vec!["lidar", "detect"];
    args.extend(scans.iter().map(String::as_str));
    args.extend(["--dict", "4x4_50", "--length", "0.22", "--json"]);
    detect(args, "lidar.json");
    artuga(
        d,
        &[
            "calibrate-extrinsic",
            "--visual",
            "visual.json",
            "--lidar",
            "lidar.json",
            "--out",
            "rig.json",
        ],
    );
    let rig: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("rig.json")).unwrap()).unwrap();
    let m = &rig["sensors"]["lidar"]["ref_from_sensor"];
    let at = |r: usize, c: usize| m[r][c].as_f64().unwrap();
    // X_camera = M X_lidar: the camera's x is the sensor's −y, its y the sensor's −z, its z the
    // sensor's x.
    let expected = [[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]];
    let mut worst: f64 = 0.0;
    for (r, row) in expected.iter().enumerate() {
        for (c, e) in row.iter().enumerate() {
            worst = worst.max((at(r, c) - e).abs());
        }
    }
    let offset = (at(0, 3).powi(2) + at(1, 3).powi(2) + at(2, 3).powi(2)).sqrt();
    println!(
        "rotation entries within {worst:.4} of the rig's, offset {:.1} mm",
        offset * 1000.0
    );
    // Bounds: the LiDAR's centres at 2 m scatter by millimetres (centre RMS 3 mm over the four
    // positions), which a 4-position fit turns into about a degree and a centimetre; a wrong
    // convention is off by a whole axis (an entry by 1) or by metres.
    assert!(worst < 0.03, "rotation entries off by {worst}");
    assert!(offset < 0.03, "the LiDAR {:.3} m from the camera", offset);
}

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

/// M_{sensor,design} of the flags, written out here from the help's convention rather than
/// taken from the renderer: the design at (x, y, distance) in the mounted camera's frame,
/// facing it (its y up = the camera's −y, its z towards the camera), turned by tilt about its
/// x, yaw about its y and roll about its z; camera z = the sensor's x, camera x = its −y,
/// camera y = its −z.
fn sensor_from_design(
    (x, y, distance): (f64, f64, f64),
    (tilt, yaw, roll): (f64, f64, f64),
) -> nalgebra::Isometry3<f64> {
    use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
    let sensor_from_camera = Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    let facing =
        Rotation3::from_matrix_unchecked(Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)));
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), roll.to_radians())
        * Rotation3::from_axis_angle(&Vector3::y_axis(), yaw.to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), tilt.to_radians());
    let camera_from_design = Isometry3::from_parts(
        Translation3::new(x, y, distance),
        UnitQuaternion::from_rotation_matrix(&(facing * turn)),
    );
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_rotation_matrix(&sensor_from_camera),
    ) * camera_from_design
}

fn cloud(path: &Path) -> Vec<artuga::formats::cloud::CloudPoint> {
    artuga::formats::cloud::read(path)
        .unwrap()
        .points
        .into_iter()
        .filter(|p| p.is_return())
        .collect()
}

/// #21 (a): `render lidar` of the array from its manifest. Every retroreflective return of the
/// scan (reflectivity above 101: film, not halo or diffuse) lies on the film of one of the
/// array's markers as `array.json` places them, seen through the flags' pose; the top marker
/// and most slope markers are hit; and at a near-nadir pose `lidar detect` finds the top
/// marker (id 0, 280 mm) where the pose puts it.
#[test]
fn the_array_scanned_by_the_lidar_shows_its_film_where_the_pose_puts_it() {
    use nalgebra::Point3;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    artuga(d, &["make", "array", "--out", "arr"]);
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("arr/array.json")).unwrap()).unwrap();
    // Per marker: id, corners in g, and the film's half side (the border plus one cell of
    // quiet zone: a 4x4 code is 6 cells across the border).
    let markers: Vec<(u64, Vec<Point3<f64>>, f64)> = table["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            let corners = m["corners_g_m"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| {
                    Point3::new(
                        c[0].as_f64().unwrap(),
                        c[1].as_f64().unwrap(),
                        c[2].as_f64().unwrap(),
                    )
                })
                .collect();
            let side = m["side_m"].as_f64().unwrap();
            (m["id"].as_u64().unwrap(), corners, side / 2.0 + side / 6.0)
        })
        .collect();
    let cases = [
        ((0.1, 0.05, 1.5), (0.0, 0.0, 0.0)),
        ((0.25, -0.1, 1.6), (25.0, 20.0, 30.0)),
    ];
    for (k, (at, turn)) in cases.iter().enumerate() {
        let scan = format!("array{k}.pcd");
        let flags: Vec<String> = [
            "--x",
            &at.0.to_string(),
            "--y",
            &at.1.to_string(),
            "--distance",
            &at.2.to_string(),
            "--tilt",
            &turn.0.to_string(),
            "--yaw",
            &turn.1.to_string(),
            "--roll",
            &turn.2.to_string(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut args = vec![
            "render",
            "lidar",
            "--design",
            "arr/manifest.json",
            "--kind",
            "array",
            "--out",
            &scan,
        ];
        args.extend(flags.iter().map(String::as_str));
        artuga(d, &args);
        let g_from_sensor = sensor_from_design(*at, *turn).inverse();
        let mut hits = vec![0usize; markers.len()];
        let mut stray = 0;
        let film: Vec<_> = cloud(&d.join(&scan))
            .into_iter()
            .filter(|p| p.reflectivity > 101)
            .collect();
        for p in &film {
            let [x, y, z] = p.position.map(f64::from);
            let g = g_from_sensor * Point3::new(x, y, z);
            // On a marker's plane (range noise: 1.5 cm at high signal, +5 mm bias) and inside
            // its film (plus the noise seen obliquely on the slopes).
            let on = markers.iter().position(|(_, c, half)| {
                let centre =
                    Point3::from((c[0].coords + c[1].coords + c[2].coords + c[3].coords) / 4.0);
                let ex = (c[1] - c[0]).normalize();
                let ey = (c[0] - c[3]).normalize();
                let n = ex.cross(&ey);
                let v = g - centre;
                v.dot(&n).abs() < 0.06
                    && v.dot(&ex).abs() < half + 0.05
                    && v.dot(&ey).abs() < half + 0.05
            });
            match on {
                Some(i) => hits[i] += 1,
                None => stray += 1,
            }
        }
        println!(
            "pose {k}: {} film returns, per marker {hits:?}, {stray} off the film",
            film.len()
        );
        assert_eq!(stray, 0, "pose {k}: film returns off every marker");
        assert!(hits[0] > 400, "pose {k}: top marker {}", hits[0]);
        // From above, the slopes turned towards the sensor show their film; those turned away
        // (60-70 degrees from the beams) return too little.
        let slopes = hits[1..].iter().filter(|&&h| h >= 2).count();
        assert!(
            slopes >= 3,
            "pose {k}: {slopes} slope markers hit ({hits:?})"
        );
    }
    // The detector on the near-nadir scan: id 0 where the pose puts the top marker's centre
    // (the film reads 5 mm long, and the fitted face is the film's).
    let out = Command::new(env!("CARGO_BIN_EXE_artuga"))
        .current_dir(d)
        .args([
            "lidar",
            "detect",
            "array0.pcd",
            "--dict",
            "4x4_50",
            "--length",
            "0.28",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let found: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let detections = found[0]["detections"].as_array().unwrap();
    assert_eq!(detections.len(), 1, "{found}");
    assert_eq!(detections[0]["id"], 0);
    let want = sensor_from_design(cases[0].0, cases[0].1) * Point3::new(0.0, 0.0, 0.126);
    let got = &detections[0]["centre"];
    let got = Point3::new(
        got[0].as_f64().unwrap(),
        got[1].as_f64().unwrap(),
        got[2].as_f64().unwrap(),
    );
    println!(
        "top marker found {:.1} mm from where the pose puts it",
        (got - want).norm() * 1000.0
    );
    assert!(
        (got - want).norm() < 0.015,
        "found at {got}, expected {want}"
    );
}

/// #21 (a): `render lidar --kind board` scans the board as built (black aluminium discs in
/// white cork, no film): the returns on its face are dark on the discs and light between them,
/// at the circle positions of `board.json` seen through the flags' pose.
#[test]
fn the_board_scanned_by_the_lidar_shows_its_discs_where_the_pose_puts_them() {
    use nalgebra::Point3;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    artuga(d, &["make", "board", "--out", "b"]);
    let board: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("b/board.json")).unwrap()).unwrap();
    let points: Vec<(f64, f64)> = board["object_points_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect();
    // The design frame is centred on the board (x right, y up as printed); the board frame
    // starts at circle (0, 0), y down.
    let cx = points.iter().map(|p| p.0).fold(f64::MIN, f64::max) / 2.0;
    let cy = points.iter().map(|p| p.1).fold(f64::MIN, f64::max) / 2.0;
    let discs: Vec<(f64, f64)> = points.iter().map(|p| (p.0 - cx, cy - p.1)).collect();
    let radius = board["diameter_m"].as_f64().unwrap() / 2.0;
    let (at, turn) = ((-0.05, 0.08, 1.2), (15.0, -10.0, 20.0));
    artuga(
        d,
        &[
            "render",
            "lidar",
            "--design",
            "b/manifest.json",
            "--out",
            "board.pcd",
            "--x",
            "-0.05",
            "--y",
            "0.08",
            "--distance",
            "1.2",
            "--tilt",
            "15",
            "--yaw",
            "-10",
            "--roll",
            "20",
            "--columns",
            "2048",
        ],
    );
    let design_from_sensor = sensor_from_design(at, turn).inverse();
    // Returns on black aluminium are weak, so their range noise is centimetres: take each
    // return back to the board's plane along its line of sight (from the lidar frame's
    // origin, 36.18 mm above the sensor frame's), as the detector does with dark cork.
    let eye = design_from_sensor * Point3::new(0.0, 0.0, 0.03618);
    let (mut dark, mut light, mut wrong) = (0, 0, 0);
    for p in cloud(&d.join("board.pcd")) {
        let [x, y, z] = p.position.map(f64::from);
        let q = design_from_sensor * Point3::new(x, y, z);
        if q.z.abs() > 0.5 {
            continue;
        }
        let q = eye + (q - eye) * (eye.z / (eye.z - q.z));
        if q.x.abs() > cx + 0.02 || q.y.abs() > cy + 0.02 {
            continue;
        }
        let nearest = discs
            .iter()
            .map(|(u, v)| ((q.x - u).powi(2) + (q.y - v).powi(2)).sqrt())
            .fold(f64::MAX, f64::min);
        // Judge only returns well inside or well outside a disc.
        if nearest < radius * 0.6 {
            if p.reflectivity <= 10 {
                dark += 1
            } else {
                wrong += 1
            }
        } else if nearest > radius + 0.005 {
            if p.reflectivity >= 30 {
                light += 1
            } else {
                wrong += 1
            }
        }
    }
    println!("board: {dark} dark returns on discs, {light} light between them, {wrong} wrong");
    assert!(dark >= 20, "{dark} dark returns inside the discs");
    assert!(light >= 500, "{light} light returns on the cork");
    assert_eq!(wrong, 0);
}

/// A CSV cloud needs no --encoding (it is always text), and the PCD and PLY ones default to
/// binary.
#[test]
fn render_lidar_writes_each_cloud_format_with_its_default_encoding() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for name in ["s.csv", "s.pcd", "s.ply"] {
        artuga(
            d,
            &["render", "lidar", "--kit", "--distance", "2", "--out", name],
        );
        let cloud = artuga::formats::cloud::read(&d.join(name)).unwrap();
        let returns = cloud.points.iter().filter(|p| p.is_return()).count();
        assert!(returns > 20000, "{name}: {returns} returns");
    }
    let header = |name: &str| {
        let bytes = std::fs::read(d.join(name)).unwrap();
        String::from_utf8_lossy(&bytes[..300]).into_owned()
    };
    assert!(header("s.pcd").contains("DATA binary"));
    assert!(header("s.ply").contains("format binary_little_endian"));
    // The header row is the first line (#17): CSV readers take the first line as the header.
    assert!(header("s.csv").starts_with("x,y,z,intensity,"));
}

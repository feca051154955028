//! The LiDAR detector (`artuga::sensing::lidar`) on scans of the as-built ArTuga simulated by
//! `render::lidar` (Ouster OS1-64, 1024 columns, noise, quantisation, film bias and halo):
//! ids, centres and poses against the simulator's truth; false positives; the CLI.

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::formats::cloud::{CloudPoint, Fields, PointCloud};
use artuga::model::dictionary::builtin;
use artuga::model::target::{Surface, Target};
use artuga::sensing::lidar::{LidarConfig, LidarDetection, LidarDetector, LidarError};
use artuga::simulation::render::KitTarget;
use artuga::simulation::render::lidar::{
    KIT_FACE_HEIGHT_M, LidarFrame, LidarModel, LidarScene, LidarTarget, artuga_on_ground,
    kit_scan_down, looking_down, simulate,
};
use nalgebra::{Isometry3, Point2, Translation3, UnitQuaternion, Vector3};
use std::path::Path;
use std::process::Command;

/// Face height of the stack above the ground (m).
const HEIGHT: f64 = KIT_FACE_HEIGHT_M;

fn kit(id: usize) -> Kit {
    Kit::new(&ArtugaParams {
        id,
        ..ArtugaParams::default()
    })
    .unwrap()
}

fn bed(kit: &Kit) -> (f64, f64) {
    (kit.stack.bed_mm.0 / 1000.0, kit.stack.bed_mm.1 / 1000.0)
}

fn detector() -> LidarDetector {
    LidarDetector::new(&builtin("4x4_50").unwrap(), LidarConfig::default()).unwrap()
}

/// TriOPS looking straight down from `altitude` at the marker lying on the ground at (x, y),
/// turned `yaw_deg`.
fn scan_down(id: usize, altitude: f64, x: f64, y: f64, yaw_deg: f64, seed: u64) -> LidarFrame {
    let placement = (x, y, yaw_deg.to_radians());
    kit_scan_down(
        &kit(id),
        &LidarModel::os1_64(1024),
        altitude,
        placement,
        seed,
    )
    .unwrap()
}

/// Errors of a detection against the frame's truth: (centre mm, paper's centre mm, rotation
/// degrees when a pose is given, normal degrees).
fn errors(d: &LidarDetection, frame: &LidarFrame) -> (f64, f64, Option<f64>, f64) {
    let truth = &frame.truth.markers[0];
    let t = truth.sensor_from_marker.translation.vector;
    let normal = truth.sensor_from_marker.rotation * Vector3::z();
    (
        (d.centre.coords - t).norm() * 1e3,
        (d.centre_extremes.coords - t).norm() * 1e3,
        d.sensor_from_marker.map(|p| {
            p.rotation
                .angle_to(&truth.sensor_from_marker.rotation)
                .to_degrees()
        }),
        d.normal.angle(&normal).to_degrees(),
    )
}

#[test]
fn ids_centres_and_poses_from_one_to_three_metres() {
    let det = detector();
    let mut worst = [(0.0f64, 0.0f64, 0.0f64); 3];
    let mut read_at_3m = 0;
    println!(
        "altitude id | id | centre mm | paper's centre mm | rotation deg | normal deg | points"
    );
    for (a, altitude) in [1.0, 2.0, 3.0].into_iter().enumerate() {
        for (n, id) in [0usize, 7, 23, 49].into_iter().enumerate() {
            // Off the nadir by up to 25 cm, turned by 0-75°.
            let (x, y) = (0.08 * n as f64 - 0.1, 0.25 - 0.1 * n as f64);
            let frame = scan_down(id, altitude, x, y, 25.0 * n as f64, 10 + n as u64);
            let found = det.detect(&frame.cloud).unwrap();
            assert_eq!(found.len(), 1, "id {id} at {altitude} m: {found:?}");
            let d = &found[0];
            let (centre, paper, rotation, normal) = errors(d, &frame);
            // 1 and 2 m: the id is read. 3 m: one beam row per 37 mm cell (36 mm apart), and
            // the id is read only when the rows fall well inside the cells; the marker is still
            // found and placed, and a read id is never a wrong one.
            if altitude < 2.5 {
                assert_eq!(
                    d.id,
                    Some(id),
                    "id {id} at {altitude} m: {d:?} {:?}",
                    errors(d, &frame)
                );
            } else {
                assert!(
                    d.id.is_none() || d.id == Some(id),
                    "id {id} at {altitude} m: {d:?}"
                );
                read_at_3m += usize::from(d.id.is_some());
            }
            println!(
                "{altitude} m {id:2} | {} | {centre:6.1} | {paper:6.1} | {} | {normal:5.2} | {}",
                d.id.map_or("not read".to_string(), |i| format!("read {i}")),
                rotation.map_or("-".to_string(), |r| format!("{r:5.2}")),
                d.points_on_marker
            );
            worst[a].0 = worst[a].0.max(centre);
            worst[a].1 = worst[a].1.max(paper);
            if d.id.is_some() {
                worst[a].2 = worst[a]
                    .2
                    .max(rotation.expect("a decoded marker has a pose"));
            }
        }
    }
    println!("ids read at 3 m: {read_at_3m} of 4");
    println!("worst per altitude (centre mm, paper's mm, rotation deg): {worst:?}");
    // The bar: the centre within 2 cm at 1 m.
    assert!(worst[0].0 < 20.0, "{worst:?}");
    // Measured (see the printed table): the square fit keeps the centre within a few mm to
    // 3 m; 2 and 3 cm leave margin for other seeds while still failing a fit that slips a cell.
    assert!(worst[1].0 < 20.0 && worst[2].0 < 30.0, "{worst:?}");
    // The in-plane rotation comes from the square's edges: within 3° to 3 m (measured well
    // under that); a quarter-turn mistake would be 90°.
    assert!(worst.iter().all(|w| w.2 < 3.0), "{worst:?}");
}

#[test]
fn at_five_and_a_half_metres_the_marker_is_found_but_its_id_is_not_readable() {
    // The paper's Fig. 12: at 5.5 m the LiDAR detects the marker but cannot read its ID.
    let det = detector();
    for (id, seed) in [(0usize, 1u64), (7, 2), (23, 3)] {
        let frame = scan_down(id, 5.5, 0.05, -0.05, 10.0 * seed as f64, seed);
        let found = det.detect(&frame.cloud).unwrap();
        assert_eq!(found.len(), 1, "id {id}: {found:?}");
        let d = &found[0];
        assert_eq!(
            d.id, None,
            "id {id}: the code should not be readable at 5.5 m"
        );
        let (centre, paper, _, normal) = errors(d, &frame);
        println!(
            "5.5 m id {id}: centre {centre:.1} mm, paper's centre {paper:.1} mm, normal {normal:.2}°, {} points",
            d.points_on_marker
        );
        // ~4 beams cross the marker 66 mm apart: the centre is still found to a fraction of
        // a beam spacing.
        assert!(centre < 50.0, "id {id}: centre error {centre:.1} mm");
    }
}

/// A uniformly retroreflective square panel (a road sign), 30 cm.
struct Panel;

impl Target for Panel {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        (x_m.abs() <= 0.15 && y_m.abs() <= 0.15).then_some(Surface::Tape)
    }
    fn ids(&self) -> Vec<usize> {
        Vec::new()
    }
    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        Vec::new()
    }
}

#[test]
fn ground_and_a_uniform_retroreflector_are_not_markers() {
    let det = detector();
    for (altitude, seed) in [(1.0, 1u64), (2.0, 2), (5.0, 3)] {
        let ground = LidarScene {
            targets: vec![],
            occluders: vec![],
            ground_albedo: Some(0.3),
        };
        let frame = simulate(
            &LidarModel::os1_64(1024),
            &ground,
            &looking_down(0.0, 0.0, altitude),
            seed,
        )
        .unwrap();
        let found = det.detect(&frame.cloud).unwrap();
        assert!(found.is_empty(), "ground at {altitude} m: {found:?}");
        let panel = LidarScene {
            targets: vec![LidarTarget {
                target: &Panel,
                world_from_target: Isometry3::translation(0.1, 0.0, HEIGHT),
                half_extent_m: [0.15, 0.15],
                depth_m: HEIGHT,
                slab_albedo: 0.1,
                white_is_retroreflective: false,
            }],
            occluders: vec![],
            ground_albedo: Some(0.3),
        };
        let frame = simulate(
            &LidarModel::os1_64(1024),
            &panel,
            &looking_down(0.0, 0.0, altitude),
            seed,
        )
        .unwrap();
        let found = det.detect(&frame.cloud).unwrap();
        assert!(found.is_empty(), "panel at {altitude} m: {found:?}");
    }
}

/// Ids over random placements (position within ±0.3 m of the nadir, any yaw, every 7th id) at
/// 2.5–4 m: how the read rate falls as the beam rows thin out to one per cell, and that a
/// read id is never a wrong one.
#[test]
fn ids_over_random_poses_by_altitude() {
    let det = detector();
    let poses = 40;
    println!("altitude | found | id read | wrong");
    let mut rates = Vec::new();
    for altitude in [2.5, 3.0, 3.5, 4.0] {
        let (mut found, mut read, mut wrong) = (0, 0, 0);
        for k in 0..poses {
            // A fixed quasi-random sequence (Weyl), the same on every run.
            let u = |i: u64| ((k * 2_654_435_761 + i * 40_503) % 1000) as f64 / 1000.0;
            let id = (k as usize * 7) % 50;
            let (x, y, yaw) = (0.6 * u(1) - 0.3, 0.6 * u(2) - 0.3, 90.0 * u(3));
            let frame = scan_down(id, altitude, x, y, yaw, 100 + k);
            let d = det.detect(&frame.cloud).unwrap();
            if let Some(d) = d.first() {
                found += 1;
                read += usize::from(d.id == Some(id));
                wrong += usize::from(d.id.is_some_and(|i| i != id));
            }
        }
        println!("{altitude} m | {found}/{poses} | {read} | {wrong}");
        assert_eq!(
            found, poses,
            "the marker is found in every pose at {altitude} m"
        );
        assert_eq!(wrong, 0, "no wrong id at {altitude} m");
        rates.push(read as f64 / poses as f64);
    }
    // The bar: the right id to 3 m. Measured 40/40 at 2.5 and 3 m; 95 % allows for a
    // pose whose beam rows fall on the cell edges (the fixed-pose test above has one).
    assert!(rates[0] >= 0.95 && rates[1] >= 0.95, "{rates:?}");
    // Soft decision reads most poses at 3.5 m (measured 25/40; 29 before bits went uncorrected
    // where rows are over 3/4 cell apart): more than half, or it has stopped working.
    assert!(rates[2] > 0.5, "{rates:?}");
}

#[test]
fn tilted_markers_are_read_with_their_pose() {
    let det = detector();
    for (id, tilt_deg, axis) in [(3usize, 30.0f64, 0), (11, 45.0, 1), (30, 55.0, 0)] {
        let k = kit(id);
        let target = KitTarget::new(&k);
        let axis = if axis == 0 {
            Vector3::x_axis()
        } else {
            Vector3::y_axis()
        };
        let tilt = UnitQuaternion::from_axis_angle(&axis, tilt_deg.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4);
        let scene = LidarScene {
            targets: vec![LidarTarget {
                world_from_target: Isometry3::from_parts(Translation3::new(0.1, 0.05, 0.3), tilt),
                ..artuga_on_ground(&target, bed(&k), 0.012, 0.0, 0.0, 0.0)
            }],
            occluders: vec![],
            ground_albedo: Some(0.3),
        };
        let frame = simulate(
            &LidarModel::os1_64(1024),
            &scene,
            &looking_down(0.0, 0.0, 2.0),
            id as u64,
        )
        .unwrap();
        let found = det.detect(&frame.cloud).unwrap();
        assert_eq!(found.len(), 1, "id {id} tilted {tilt_deg}°: {found:?}");
        let d = &found[0];
        assert_eq!(d.id, Some(id), "tilted {tilt_deg}°");
        let (centre, paper, rotation, normal) = errors(d, &frame);
        let rotation = rotation.unwrap();
        println!(
            "id {id} tilted {tilt_deg}° at 1.7 m: centre {centre:.1} mm, paper's {paper:.1} mm, rotation {rotation:.2}°, normal {normal:.2}°"
        );
        // Tilted away the marker's returns thin out along the tilt; measured well inside these.
        assert!(
            centre < 20.0 && rotation < 3.0,
            "id {id} tilted {tilt_deg}°"
        );
    }
}

#[test]
fn unorganised_clouds_without_rings_work_alike() {
    let frame = scan_down(5, 1.5, 0.1, 0.0, 40.0, 9);
    let points: Vec<CloudPoint> = frame
        .cloud
        .points
        .iter()
        .filter(|p| p.is_return())
        .map(|p| CloudPoint::new(p.position[0], p.position[1], p.position[2], p.intensity))
        .collect();
    let cloud = PointCloud::unorganised(points, Fields::default());
    let det = detector();
    let a = det.detect(&frame.cloud).unwrap();
    let b = det.detect(&cloud).unwrap();
    assert_eq!(a.len(), 1);
    assert_eq!(b.len(), 1);
    assert_eq!(b[0].id, Some(5));
    // The same returns in another order: the same marker to rounding (RANSAC draws differ).
    assert!((a[0].centre - b[0].centre).norm() < 2e-3);
}

/// Issue 15: both no-return conventions of real files — NaN (PCL) and (0, 0, 0) with
/// intensity 0 (Ouster's range 0) — organised or not, give the same detection: a no-return is
/// never a return at the sensor's origin.
#[test]
fn nan_and_zero_no_returns_are_alike() {
    let frame = scan_down(5, 1.5, 0.1, 0.0, 40.0, 9);
    let det = detector();
    let a = det.detect(&frame.cloud).unwrap();
    let mut zeros = frame.cloud.clone();
    let mut replaced = 0;
    for p in &mut zeros.points {
        if !p.is_return() {
            *p = CloudPoint::new(0.0, 0.0, 0.0, 0.0);
            replaced += 1;
        }
    }
    // The frame looks down: half the sweep sees the sky.
    assert!(replaced > 10_000, "{replaced}");
    let b = det.detect(&zeros).unwrap();
    let unorganised = PointCloud::unorganised(zeros.points.clone(), Fields::default());
    let c = det.detect(&unorganised).unwrap();
    assert_eq!(zeros.returns().count(), frame.cloud.returns().count());
    for found in [&b, &c] {
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].id, Some(5));
        // The same returns: the same marker (RANSAC draws the same indices only organised).
        assert!((a[0].centre - found[0].centre).norm() < 2e-3);
    }
}

#[test]
fn bad_clouds_and_settings_are_errors() {
    let det = detector();
    let zero = PointCloud::unorganised(
        vec![CloudPoint::new(1.0, 0.0, 0.0, 0.0); 10],
        Fields::default(),
    );
    assert_eq!(det.detect(&zero), Err(LidarError::ZeroIntensity));
    let nan = PointCloud::unorganised(
        vec![CloudPoint::new(f32::NAN, 0.0, 0.0, 5.0)],
        Fields::default(),
    );
    assert!(matches!(det.detect(&nan), Err(LidarError::Cloud(_))));
    let empty = PointCloud::unorganised(vec![], Fields::default());
    assert!(matches!(det.detect(&empty), Err(LidarError::Cloud(_))));
    for side in [0.0, -0.2, f64::NAN] {
        let e = LidarDetector::new(
            &builtin("4x4_50").unwrap(),
            LidarConfig {
                side_m: side,
                ..LidarConfig::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("length: "), "{e}");
    }
}

// ---- the CLI ----

fn artuga(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// An ASCII PCD of the cloud (x y z intensity; organised clouds keep their grid, NaN for no
/// return).
fn write_pcd(path: &Path, cloud: &PointCloud) {
    let mut s = format!(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH {}\nHEIGHT {}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA ascii\n",
        cloud.width,
        cloud.height,
        cloud.points.len()
    );
    for p in &cloud.points {
        let [x, y, z] = p.position;
        s += &format!("{x} {y} {z} {}\n", p.intensity);
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn cli_reports_the_marker_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let frame = scan_down(7, 1.0, 0.05, 0.1, 20.0, 4);
    write_pcd(&dir.path().join("scan.pcd"), &frame.cloud);
    let out = artuga(
        dir.path(),
        &[
            "lidar", "detect", "scan.pcd", "--dict", "4x4_50", "--length", "22cm", "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let c = &v[0];
    assert_eq!(c["cloud"], "scan.pcd");
    assert_eq!(c["points"], frame.cloud.returns().count());
    assert!(c["time_ms"].as_f64().unwrap() >= 0.0);
    let d = &c["detections"][0];
    assert_eq!(d["id"], 7);
    let truth = frame.truth.markers[0].sensor_from_marker;
    let centre: Vec<f64> = serde_json::from_value(d["centre"].clone()).unwrap();
    let t = truth.translation.vector;
    // Within the 2 cm at 1 m (the PCD's decimal floats are exact to f32 rounding).
    assert!((Vector3::new(centre[0], centre[1], centre[2]) - t).norm() < 0.02);
    let pose: Vec<Vec<f64>> = serde_json::from_value(d["pose"].clone()).unwrap();
    assert_eq!(pose.len(), 4);
    assert_eq!(pose[3], vec![0.0, 0.0, 0.0, 1.0]);
    assert!((pose[0][3] - centre[0]).abs() < 1e-12);
    for key in ["normal", "centre_extremes"] {
        assert_eq!(d[key].as_array().unwrap().len(), 3, "{key}");
    }
    assert!(d["points_on_marker"].as_u64().unwrap() > 100);
    // The human table names the id.
    let out = artuga(dir.path(), &["lidar", "detect", "scan.pcd"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("id 7 centre"));
}

#[test]
fn cli_bad_input_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    write_pcd(
        &dir.path().join("empty.pcd"),
        &PointCloud::unorganised(vec![], Fields::default()),
    );
    write_pcd(
        &dir.path().join("zero.pcd"),
        &PointCloud::unorganised(
            (0..50)
                .map(|i| CloudPoint::new(1.0, i as f32 * 0.01, 0.0, 0.0))
                .collect(),
            Fields::default(),
        ),
    );
    let cases: [(&[&str], &str); 5] = [
        (&["lidar", "detect", "empty.pcd"], "no points with a return"),
        (&["lidar", "detect", "zero.pcd"], "every intensity is 0"),
        (&["lidar", "detect", "zero.pcd", "--length", "-1"], "length"),
        (
            &["lidar", "detect", "zero.pcd", "--length", "big"],
            "length",
        ),
        (&["lidar", "detect", "missing.pcd"], "missing.pcd"),
    ];
    for (args, expected) in cases {
        let out = artuga(dir.path(), args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    // Several clouds: the bad ones are reported, the good one still searched.
    let frame = scan_down(0, 1.2, 0.0, 0.0, 0.0, 1);
    write_pcd(&dir.path().join("good.pcd"), &frame.cloud);
    let out = artuga(
        dir.path(),
        &["lidar", "detect", "zero.pcd", "good.pcd", "--json"],
    );
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        v[0]["error"]
            .as_str()
            .unwrap()
            .contains("every intensity is 0")
    );
    assert_eq!(v[1]["detections"][0]["id"], 0);
}

//! Issue 15, "the sensors people fly": every model of `render lidar --sensor`
//! (`artuga::simulation::render::lidar_sensors`) scans the as-built kit and the detector finds
//! it, never with a wrong id; each sensor writes its driver's intensity convention; clouds whose
//! return strength is only a `reflectivity` field (Livox's `CustomMsg` points) are read. With
//! the same models in the detector (`lidar detect --sensor`, `LidarConfig::sensor`): the kits
//! and read ranges hold, a scan sparser than its sensor gives is rejected, bad models and flags
//! are refused.

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::formats::cloud::{self, CloudFormat, Encoding};
use artuga::model::camera::CameraFromTarget;
use artuga::model::dictionary::builtin;
use artuga::sensing::lidar::{LidarConfig, LidarDetector};
use artuga::simulation::render::KitTarget;
use artuga::simulation::render::lidar::{
    IntensityScale, KIT_FACE_HEIGHT_M, LidarFrame, LidarModel, scan_resting, sensor_from_camera,
};
use artuga::simulation::render::lidar_sensors::{NAMES, sensor};
use nalgebra::{Isometry3, Point3, UnitQuaternion};

fn kit(id: usize) -> Kit {
    Kit::new(&ArtugaParams {
        id,
        ..ArtugaParams::default()
    })
    .unwrap()
}

/// M_{camera,kit} of the kit flat on the ground `distance` below the sensor, `offset` off the
/// nadir, turned `roll_deg` in its plane (`render lidar`'s pose convention).
fn pose(distance: f64, offset: (f64, f64), roll_deg: f64) -> Isometry3<f64> {
    CameraFromTarget::frontal(offset.0, offset.1, distance)
        .rotated_in_target(UnitQuaternion::from_euler_angles(
            0.0,
            0.0,
            roll_deg.to_radians(),
        ))
        .0
}

/// Whether the kit's quiet zone (its bright outline, 293 mm) is wholly in the field of view,
/// a beam spacing (or 1°) inside its edges.
fn wholly_in_view(model: &LidarModel, pose: &Isometry3<f64>) -> bool {
    let h = 0.22 * 8.0 / 6.0 / 2.0;
    let margin = model.beam_spacing_deg().max(1.0);
    [(-h, -h), (-h, h), (h, -h), (h, h)].iter().all(|&(x, y)| {
        model.in_view(
            &(sensor_from_camera() * pose * Point3::new(x, y, 0.0)),
            margin,
        )
    })
}

/// The kit scanned at `pose`.
fn scan_at(model: &LidarModel, kit: &Kit, pose: &Isometry3<f64>, seed: u64) -> LidarFrame {
    let target = KitTarget::new(kit);
    let half = [kit.stack.bed_mm.0 / 2000.0, kit.stack.bed_mm.1 / 2000.0];
    scan_resting(model, &target, (half, KIT_FACE_HEIGHT_M), pose, 0.3, seed)
        .unwrap()
        .0
}

/// The kit flat on the ground `distance` below the sensor, `offset` off the nadir, turned
/// `roll_deg` in its plane.
fn scan(
    model: &LidarModel,
    kit: &Kit,
    distance: f64,
    offset: (f64, f64),
    roll_deg: f64,
    seed: u64,
) -> LidarFrame {
    scan_at(model, kit, &pose(distance, offset, roll_deg), seed)
}

#[test]
fn every_sensor_model_validates_and_its_scan_of_the_kit_is_found() {
    let detector = LidarDetector::new(&builtin("4x4_50").unwrap(), LidarConfig::default()).unwrap();
    let mut failures = Vec::new();
    println!("sensor | found at 1 m | id read | wrong");
    for name in NAMES {
        let model = sensor(name, 1024).unwrap();
        model.validate().unwrap();
        let (mut found, mut read, mut wrong) = (0, 0, 0);
        for k in 0..6u64 {
            let id = (k as usize * 11) % 50;
            let kit = kit(id);
            // Up to 10 cm off the nadir, halved while the kit is not wholly in view (the
            // OS2's ±11.25° fan sees ±20 cm at 1 m: its outline alone spans ±15 cm).
            let mut offset = (0.04 * k as f64 - 0.1, 0.1 - 0.03 * k as f64);
            while !wholly_in_view(&model, &pose(1.0, offset, 0.0)) && offset.0.abs() > 1e-3 {
                offset = (offset.0 / 2.0, offset.1 / 2.0);
            }
            let frame = scan(&model, &kit, 1.0, offset, 17.0 * k as f64, 40 + k);
            let centre = frame.truth.markers[0].centre_m();
            let d = detector.detect(&frame.cloud).unwrap();
            if let Some(d) = d.iter().find(|d| (d.centre - centre).norm() < 0.11) {
                found += 1;
                read += usize::from(d.id == Some(id));
                wrong += usize::from(d.id.is_some_and(|i| i != id));
            }
        }
        println!("{name} | {found}/6 | {read} | {wrong}");
        // At 1 m every model's beams fall at most ~2 cells apart on the 37 mm cells (the
        // sparsest, the VLP-16's 2 deg and the OS0-32's 2.9 deg, 35 and 51 mm): found in every
        // pose, and a read id is the right one.
        if found != 6 || wrong != 0 {
            failures.push(format!("{name}: found {found}/6, wrong {wrong}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn each_sensor_writes_its_drivers_intensity_convention() {
    let kit = kit(0);
    for name in NAMES {
        let model = sensor(name, 1024).unwrap();
        let frame = scan(&model, &kit, 1.5, (0.0, 0.0), 0.0, 7);
        let (mut tape, mut diffuse) = (Vec::new(), Vec::new());
        for (p, t) in frame.cloud.points.iter().zip(&frame.truth.points) {
            if !p.is_return() {
                continue;
            }
            if t.retro && !t.halo {
                tape.push(p.intensity);
            } else if !t.retro {
                diffuse.push(p.intensity);
            }
        }
        assert!(!tape.is_empty() && !diffuse.is_empty(), "{name}");
        let median = |v: &mut Vec<f32>| {
            v.sort_by(f32::total_cmp);
            v[v.len() / 2]
        };
        let (t, d) = (median(&mut tape), median(&mut diffuse));
        let max = diffuse.iter().copied().fold(0.0, f32::max);
        match model.intensity {
            IntensityScale::OusterSignal => {
                // Tape saturates (6000 counts); ground and cork stay in 0-1000.
                assert!(t > 5000.0 && d < 1000.0, "{name}: tape {t}, diffuse {d}");
                assert!(frame.cloud.fields.reflectivity && frame.cloud.fields.ring);
            }
            IntensityScale::Reflectivity { diffuse_max } => {
                // Diffuse within 0..=diffuse_max (noise can lift a value a few percent above:
                // the bound allows 10 %), film above it, everything at most 255.
                let all_max = frame
                    .cloud
                    .points
                    .iter()
                    .map(|p| p.intensity)
                    .fold(0.0, f32::max);
                assert!(all_max <= 255.0, "{name}: {all_max}");
                assert!(t > diffuse_max as f32, "{name}: tape {t}");
                assert!(
                    max <= 1.1 * diffuse_max as f32,
                    "{name}: diffuse up to {max}"
                );
                assert!(!frame.cloud.fields.reflectivity, "{name}");
            }
        }
        let organised = frame.cloud.height > 1;
        assert_eq!(organised, frame.cloud.fields.ring, "{name}");
        if !organised {
            // Livox's drivers write returns only.
            assert!(frame.cloud.points.iter().all(|p| p.is_return()), "{name}");
        }
    }
}

#[test]
fn a_cloud_with_only_a_reflectivity_field_is_read_with_it_as_the_return_strength() {
    let dir = tempfile::tempdir().unwrap();
    let model = sensor("avia", 1024).unwrap();
    let kit = kit(9);
    let frame = scan(&model, &kit, 1.2, (0.05, 0.0), 30.0, 3);
    // The Livox CustomMsg layout: x, y, z, reflectivity, tag, line.
    let mut text = String::from("x,y,z,reflectivity,tag,line\n");
    for p in &frame.cloud.points {
        text.push_str(&format!(
            "{},{},{},{},0,0\n",
            p.position[0], p.position[1], p.position[2], p.intensity
        ));
    }
    let path = dir.path().join("livox.csv");
    std::fs::write(&path, text).unwrap();
    let read = cloud::read(&path).unwrap();
    assert_eq!(read.points.len(), frame.cloud.points.len());
    assert!(!read.fields.reflectivity);
    assert_eq!(read.points[10].intensity, frame.cloud.points[10].intensity);
    let detector = LidarDetector::new(&builtin("4x4_50").unwrap(), LidarConfig::default()).unwrap();
    let found = detector.detect(&read).unwrap();
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].id, Some(9));
    // The same through PCD and PLY (binary), which keep the simulator's own field names.
    for ext in ["pcd", "ply"] {
        let p = dir.path().join(format!("scan.{ext}"));
        let bytes = cloud::to_bytes(
            &frame.cloud,
            CloudFormat::of_path(&p).unwrap(),
            Encoding::Binary,
        )
        .unwrap();
        std::fs::write(&p, bytes).unwrap();
        let back = cloud::read(&p).unwrap();
        assert_eq!(back.points.len(), frame.cloud.points.len(), "{ext}");
    }
}

#[test]
fn unknown_sensors_and_bad_flags_are_one_line_errors_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_artuga");
    for (args, field) in [
        (vec!["--sensor", "hdl-64e"], "sensor"),
        (vec!["--sensor", "vlp-16", "--columns", "1024"], "columns"),
        (
            vec!["--sensor", "avia", "--half-fov-deg", "20"],
            "half-fov-deg",
        ),
        (vec!["--sensor", "mid-360", "--rate-hz", "20"], "rate-hz"),
    ] {
        let out = std::process::Command::new(bin)
            .current_dir(dir.path())
            .args([
                "render",
                "lidar",
                "--kit",
                "--distance",
                "1",
                "--out",
                "s.pcd",
            ])
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains(field) && err.contains("allowed"),
            "{args:?}: {err}"
        );
    }
}

/// The README table's last range at which at least half the ids are read, per sensor (with
/// and without `--sensor`: `cargo run --release --example lidar_sensor_table 40 [--sensor]`),
/// and the first range after it at which the table reads none but finds the kit (`None`: it
/// finds none there either, or reads some at every range).
const READ_TO: [(&str, f64, Option<f64>); 16] = [
    ("os0-32", 0.0, Some(1.0)),
    ("os0-64", 1.5, Some(2.0)),
    ("os0-128", 3.0, Some(4.0)),
    ("os1-32", 1.5, Some(2.0)),
    ("os1-64", 3.0, Some(4.0)),
    ("os1-128", 5.5, None),
    ("os2-32", 3.0, Some(4.0)),
    ("os2-64", 5.5, None),
    ("os2-128", 5.5, Some(10.0)),
    ("vlp-16", 1.0, Some(1.5)),
    ("vlp-32c", 2.0, Some(5.5)),
    ("hdl-32e", 1.5, Some(2.0)),
    ("pandar-xt32", 1.5, Some(3.0)),
    ("pandar-qt64", 1.0, Some(2.0)),
    ("avia", 2.0, Some(3.0)),
    ("mid-360", 1.0, Some(2.0)),
];

/// `lidar detect --sensor`: with each scan's own model the detector finds exactly the kits it
/// finds without one (the expected-returns rule rejects no marker the sensor made), reads no
/// id it does not read without one and never a wrong one, reads an id only where the model
/// says the rows resolve the cells, still reads ids at the README's "id read to" range, and
/// says "not readable" at the first range where the table reads none.
#[test]
fn with_its_sensor_model_the_detector_keeps_every_kit_and_the_read_ranges() {
    let dictionary = builtin("4x4_50").unwrap();
    let plain = LidarDetector::new(&dictionary, LidarConfig::default()).unwrap();
    assert_eq!(READ_TO.map(|r| r.0), NAMES);
    let mut failures = Vec::new();
    println!("sensor | range | found | read | model readable | least share of expected");
    for (name, read_to, none_at) in READ_TO {
        let model = sensor(name, 1024).unwrap();
        let with = LidarDetector::new(
            &dictionary,
            LidarConfig {
                sensor: Some(model.clone()),
                ..LidarConfig::default()
            },
        )
        .unwrap();
        let mut ranges = vec![1.0, read_to];
        ranges.extend(none_at);
        ranges.retain(|&r| r > 0.0);
        ranges.dedup();
        for range in ranges {
            let (mut found, mut read, mut readable, mut least) = (0, 0, 0, f64::INFINITY);
            for k in 0..3u64 {
                let id = (k as usize * 17 + 3) % 50;
                let kit = kit(id);
                let mut offset = (0.05 - 0.05 * k as f64, 0.03 * k as f64 - 0.03);
                while !wholly_in_view(&model, &pose(range, offset, 0.0)) && offset.0.abs() > 1e-3 {
                    offset = (offset.0 / 2.0, offset.1 / 2.0);
                }
                let frame = scan(&model, &kit, range, offset, 29.0 * k as f64, 90 + k);
                let centre = frame.truth.markers[0].centre_m();
                let near =
                    |d: &&artuga::sensing::lidar::LidarDetection| (d.centre - centre).norm() < 0.11;
                let a = plain.detect(&frame.cloud).unwrap();
                let b = with.detect(&frame.cloud).unwrap();
                let (a, b) = (a.iter().find(near), b.iter().find(near));
                if a.is_some() != b.is_some() {
                    failures.push(format!(
                        "{name} at {range} m pose {k}: found without the model {}, with {}",
                        a.is_some(),
                        b.is_some()
                    ));
                }
                let Some(b) = b else { continue };
                found += 1;
                let e = b.evidence.sensor.expect("the sensor's evidence");
                least = least.min(b.evidence.returns as f64 / e.expected_returns as f64);
                readable += usize::from(e.id_readable);
                read += usize::from(b.id == Some(id));
                if b.id.is_some_and(|i| i != id)
                    || (b.id.is_some() && !e.id_readable)
                    || (b.id.is_some() && a.and_then(|a| a.id).is_none())
                {
                    failures.push(format!(
                        "{name} at {range} m pose {k}: id {:?} (true {id}, without the model {:?}), model readable {}",
                        b.id,
                        a.and_then(|a| a.id),
                        e.id_readable
                    ));
                }
            }
            println!("{name} | {range} | {found}/3 | {read} | {readable} | {least:.2}");
            if range == read_to && read == 0 {
                failures.push(format!("{name}: no id read at {range} m, the read range"));
            }
            if Some(range) == none_at && (read > 0 || (found > 0 && readable == found)) {
                failures.push(format!(
                    "{name} at {range} m: {read} ids read, the model says readable in {readable} of {found}"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A scan sparser than its sensor can give: an OS1-128 scan of the kit at 1.5 m with every
/// other row and every other column turned into no-returns (an OS1-64's density at 512
/// columns) is still found without a model (its density alone reads as a marker's), and with
/// `--sensor os1-128` it holds a quarter of the returns the sensor gives a marker there, below
/// MIN_EXPECTED_SHARE: rejected. The whole scan is found with the model.
#[test]
fn a_candidate_with_far_fewer_returns_than_its_sensor_gives_is_rejected() {
    use artuga::sensing::lidar::MIN_EXPECTED_SHARE;
    let model = sensor("os1-128", 1024).unwrap();
    let kit = kit(21);
    let frame = scan(&model, &kit, 1.5, (0.03, -0.02), 10.0, 5);
    let centre = frame.truth.markers[0].centre_m();
    let mut sparse = frame.cloud.clone();
    assert_eq!((sparse.height, sparse.width), (128, 1024));
    for (i, p) in sparse.points.iter_mut().enumerate() {
        let (row, column) = (i / 1024, i % 1024);
        if row % 2 == 1 || column % 2 == 1 {
            *p = artuga::formats::cloud::CloudPoint::no_return(p.ring);
        }
    }
    let dictionary = builtin("4x4_50").unwrap();
    let plain = LidarDetector::new(&dictionary, LidarConfig::default()).unwrap();
    let with = LidarDetector::new(
        &dictionary,
        LidarConfig {
            sensor: Some(model),
            ..LidarConfig::default()
        },
    )
    .unwrap();
    let at_kit = |found: Vec<artuga::sensing::lidar::LidarDetection>| {
        found
            .into_iter()
            .find(|d| (d.centre - centre).norm() < 0.11)
    };
    let whole = at_kit(with.detect(&frame.cloud).unwrap()).expect("the whole scan is found");
    let e = whole.evidence.sensor.unwrap();
    assert!(
        whole.evidence.returns as f64 >= 0.9 * e.expected_returns as f64,
        "{} of {}",
        whole.evidence.returns,
        e.expected_returns
    );
    let thin = at_kit(plain.detect(&sparse).unwrap()).expect("found without the model");
    // A quarter of the whole scan's returns, within the cells' edges.
    let share = thin.evidence.returns as f64 / e.expected_returns as f64;
    assert!((0.2..0.3).contains(&share), "{share}");
    assert!(share < MIN_EXPECTED_SHARE);
    assert!(
        at_kit(with.detect(&sparse).unwrap()).is_none(),
        "the sensor cannot have given so few returns there"
    );
}

#[test]
fn lidar_detect_sensor_flags_are_one_line_errors_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_artuga");
    let render = std::process::Command::new(bin)
        .current_dir(dir.path())
        .args([
            "render",
            "lidar",
            "--kit",
            "--distance",
            "1.5",
            "--out",
            "s.pcd",
        ])
        .output()
        .unwrap();
    assert!(render.status.success());
    for (args, field) in [
        (vec!["--sensor", "hdl-64e"], "sensor"),
        (vec!["--sensor", "vlp-16", "--columns", "1024"], "columns"),
        (vec!["--sensor", "os1-64", "--columns", "1000"], "columns"),
        (vec!["--columns", "1024"], "columns"),
    ] {
        let out = std::process::Command::new(bin)
            .current_dir(dir.path())
            .args(["lidar", "detect", "s.pcd"])
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains(field) && err.contains("allowed"),
            "{args:?}: {err}"
        );
    }
    // The allowed names are the catalogue's.
    let out = std::process::Command::new(bin)
        .current_dir(dir.path())
        .args(["lidar", "detect", "s.pcd", "--sensor", "nope"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(NAMES.iter().all(|n| err.contains(n)), "{err}");
    // With the scan's sensor the report carries the model's evidence.
    let out = std::process::Command::new(bin)
        .current_dir(dir.path())
        .args(["lidar", "detect", "s.pcd", "--sensor", "os1-64", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &v[0]["detections"][0]["sensor"];
    assert!(s["expected_returns"].as_u64().unwrap() > 100, "{s}");
    assert_eq!(s["id_readable"], true, "{s}");
    assert!(
        s["id_readable_reason"]
            .as_str()
            .unwrap()
            .starts_with("readable at 1."),
        "{s}"
    );
}

/// A model the detector cannot cast rays with is refused by name, never a panic later.
#[test]
fn a_sensor_model_without_a_ray_per_beam_is_refused_naming_the_sensor() {
    use artuga::sensing::lidar::LidarError;
    let dictionary = builtin("4x4_50").unwrap();
    let mut broken = sensor("os1-64", 1024).unwrap();
    broken.azimuths_deg.pop();
    let mut no_columns = sensor("vlp-16", 1024).unwrap();
    no_columns.columns = 0;
    let mut nan_range = sensor("avia", 1024).unwrap();
    nan_range.max_range_m = f64::NAN;
    for model in [broken, no_columns, nan_range] {
        let name = model.name.clone();
        let config = LidarConfig {
            sensor: Some(model),
            ..LidarConfig::default()
        };
        match LidarDetector::new(&dictionary, config) {
            Err(LidarError::Invalid { field, .. }) => assert_eq!(field, "sensor", "{name}"),
            other => panic!("{name}: {other:?}"),
        }
    }
}

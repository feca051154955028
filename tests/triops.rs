//! TriOPS in simulation: extrinsics between the three sensors from marker observations, and
//! smoke runs of the cage (Table 1) and altitude (Fig. 14) experiments.

use artuga::estimation::calibrate::rigid::{Observed, fit_transform};
use artuga::simulation::experiment::triops::{
    AltitudeConfig, CageConfig, Lighting, Placement, Rig, Simulator, altitude, cage, cage_markdown,
};
use nalgebra::Isometry3;

fn placements() -> Vec<Placement> {
    // A 3 × 3 floor grid at two heights, yaws spread: the marker centres span a volume.
    let mut out = Vec::new();
    for (k, altitude_m) in [1.0, 1.4].into_iter().enumerate() {
        for i in 0..3 {
            for j in 0..3 {
                out.push(Placement {
                    x_m: -0.15 + 0.15 * i as f64,
                    y_m: -0.1 + 0.1 * j as f64,
                    yaw: 0.7 * (i * 3 + j + k) as f64,
                    altitude_m,
                    lighting: Lighting::Day,
                });
            }
        }
    }
    out
}

fn angle_deg(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    a.rotation.angle_to(&b.rotation).to_degrees()
}

#[test]
fn extrinsics_between_the_three_sensors_round_trip() {
    let sim = Simulator::new(Rig::triops()).unwrap();
    let rig = sim.rig().clone();
    let obs: Vec<_> = placements()
        .iter()
        .enumerate()
        .map(|(i, p)| sim.observe(p, 100 + i as u64).unwrap())
        .collect();
    let observed = |k: usize, o: &artuga::simulation::experiment::triops::Observation| {
        o.readings[k].map(|r| {
            // Back into the sensor's own frame, as the sensor reports it.
            let m = rig.rig_from_sensor(k).inverse();
            match r.sensor_from_marker {
                Some(pose) => Observed::Pose(pose),
                None => Observed::Centre(m * r.position_rig),
            }
        })
    };
    let mut failures = Vec::new();
    for (k, name) in [(1usize, "thermal"), (2, "lidar")] {
        // Pairs (sensor k's view, the visual camera's view): M_{visual,k} = M_{rig,k}.
        let pairs: Vec<(Observed, Observed)> = obs
            .iter()
            .filter_map(|o| Some((observed(k, o)?, observed(0, o)?)))
            .collect();
        assert!(pairs.len() >= 15, "{name}: {} pairs", pairs.len());
        let fit = fit_transform(&pairs, 0.22).unwrap();
        let truth = rig.rig_from_sensor(k);
        // Each sensor's mean position bias (rig frame) over the positions both saw: the
        // thermal camera's blurred edges and the LiDAR's film range bias (+5 mm by the model)
        // shift its estimates; a calibration from the sensors' own estimates absorbs the
        // difference, M = T(b_visual − b_k) · M_true. The 2 mm / 0.2° bound applies to
        // what the solver adds beyond that; the raw offset is printed.
        let bias = |j: usize| {
            let seen: Vec<_> = obs
                .iter()
                .filter(|o| o.readings[0].is_some() && o.readings[k].is_some())
                .map(|o| o.readings[j].unwrap().position_rig - o.truth_rig)
                .collect();
            seen.iter().fold(nalgebra::Vector3::zeros(), |a, b| a + b) / seen.len() as f64
        };
        let expected = truth.translation.vector + bias(0) - bias(k);
        let raw = (fit.b_from_a.translation.vector - truth.translation.vector).norm();
        let dt = (fit.b_from_a.translation.vector - expected).norm();
        let dr = angle_deg(&fit.b_from_a, &truth);
        eprintln!(
            "{name}: raw offset {raw:.5} m, after the sensors' biases {dt:.5} m, {dr:.4} deg, rms {:.4} m, bias {:?}",
            fit.rms_m,
            (bias(0) - bias(k)).as_slice()
        );
        if !(dt < 0.002 && dr < 0.2) {
            failures.push(format!("{name}: {dt:.4} m, {dr:.3}°"));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// The calibration itself, on sensors without systematic bias: each sensor reports the true
/// M_{sensor,marker} of 200 placements with random errors of the paper's measured spread
/// (Table 1 standard deviations, taken as the per-axis σ: visual 0.4 mm across / 1.3 mm in
/// height, thermal 0.7 / 1.7, LiDAR 4.7 / 1.7; orientation σ 0.3° for the cameras and 1° for
/// the LiDAR, about what `tests/lidar.rs` measures). The raw transforms must land within the
/// issue's 2 mm / 0.2°: what the solver gets from unbiased data, with no correction.
///
/// The number of placements sets the precision: the translation error is mostly the rotation
/// error times the ~1.25 m lever from the sensor to the markers. Measured over seeds 1–6: 40
/// placements give 0.7–2.3 mm (thermal) and 1.8–4.1 mm, 0.12–0.22° (LiDAR); 100 give up to
/// 1.9 / 3.3 mm; 200 give 0.3–1.0 mm and 0.4–1.7 mm, under 0.09°. The paper's cage collected
/// more than 400 positions.
#[test]
fn extrinsics_from_unbiased_noisy_sensors_round_trip_within_2_mm() {
    use rand_chacha::ChaCha8Rng;
    use rand_core::{Rng, SeedableRng};
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut normal = move || {
        // Box–Muller on two 53-bit uniforms in (0, 1).
        let mut u = || ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let rig = Rig::triops();
    // (σ across, σ along the vertical, σ of orientation in degrees) per sensor.
    let noise: [(f64, f64, f64); 3] = [
        (0.0004, 0.0013, 0.3),
        (0.0007, 0.0017, 0.3),
        (0.0047, 0.0017, 1.0),
    ];
    let mut placements = Vec::new();
    for k in 0..200u64 {
        let u = |i: u64| ((k * 2_654_435_761u64 + i * 40_503) % 1000) as f64 / 1000.0;
        placements.push(Isometry3::from_parts(
            nalgebra::Translation3::new(0.6 * u(1) - 0.3, 0.4 * u(2) - 0.2, -(1.0 + 0.5 * u(3))),
            nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::TAU * u(4)),
        ));
    }
    let mut observe = |sensor: usize, rig_from_marker: &Isometry3<f64>| {
        let (across, vertical, deg) = noise[sensor];
        let rig_from_sensor = rig.rig_from_sensor(sensor);
        // Errors in the rig frame (x, y across, z vertical), then into the sensor's frame.
        let dt = nalgebra::Vector3::new(across * normal(), across * normal(), vertical * normal());
        let axis = nalgebra::Vector3::new(normal(), normal(), normal());
        let dr = nalgebra::UnitQuaternion::from_scaled_axis(
            axis.normalize() * deg.to_radians() * normal(),
        );
        let noisy = Isometry3::from_parts(
            nalgebra::Translation3::from(rig_from_marker.translation.vector + dt),
            dr * rig_from_marker.rotation,
        );
        Observed::Pose(rig_from_sensor.inverse() * noisy)
    };
    let observations: Vec<[Observed; 3]> = placements
        .iter()
        .map(|m| [observe(0, m), observe(1, m), observe(2, m)])
        .collect();
    for (k, name) in [(1usize, "thermal"), (2, "lidar")] {
        let pairs: Vec<(Observed, Observed)> = observations.iter().map(|o| (o[k], o[0])).collect();
        let fit = fit_transform(&pairs, 0.22).unwrap();
        // M_{visual,k} = M_{rig,visual}⁻¹ M_{rig,k}.
        let truth = rig.rig_from_sensor(0).inverse() * rig.rig_from_sensor(k);
        let dt = (fit.b_from_a.translation.vector - truth.translation.vector).norm();
        let dr = angle_deg(&fit.b_from_a, &truth);
        eprintln!(
            "{name}, unbiased: {dt:.5} m, {dr:.4} deg, rms {:.4} m",
            fit.rms_m
        );
        assert!(dt < 0.002 && dr < 0.2, "{name}: {dt:.4} m, {dr:.3}°");
    }
}

#[test]
fn the_cage_runs_and_every_sensor_finds_the_marker() {
    let config = CageConfig {
        samples: 6,
        ..CageConfig::default()
    };
    let r = cage(&config, &mut |_, _| {}).unwrap();
    assert_eq!(r.samples, 6);
    assert_eq!(r.detected, [6, 6, 6], "visual, thermal, LiDAR detections");
    assert_eq!(r.false_positives, 0);
    let row = |name: &str| r.rows.iter().find(|x| x.name == name).unwrap();
    // At 1 m the visual camera (380 px marker) is sub-centimetre; the LiDAR's centre is within
    // the 2 cm.
    assert!(row("visual").xy.max < 0.01, "{:?}", row("visual").xy);
    assert!(row("lidar").xy.max < 0.02, "{:?}", row("lidar").xy);
    // Eq. 3 weights per axis sum to 1.
    let (sx, sz) = r
        .weights_eq3
        .iter()
        .fold((0.0, 0.0), |(a, b), w| (a + w.0, b + w.1));
    assert!((sx - 1.0).abs() < 1e-9 && (sz - 1.0).abs() < 1e-9);
    let md = cage_markdown(&r, &config);
    assert!(
        md.contains("| paper: lidar | 76.3 | 29.1 | 69.4 | 24.7 | 4.7 | 1.7 |"),
        "{md}"
    );
}

#[test]
fn altitude_shows_the_close_range_drop_the_unreadable_lidar_id_and_the_lighting_cases() {
    let config = AltitudeConfig {
        altitudes_m: vec![0.3, 2.0, 5.5],
        samples_per_altitude: 3,
        lateral_fraction: 0.05,
        lighting_altitudes_m: vec![1.5],
        lighting_samples: 2,
        seed: 3,
        // Every error term on: the paper's shape holds on a UAV in flight.
        budget: artuga::simulation::budget::ErrorBudget::default(),
    };
    let r = altitude(&config, &mut |_, _| {}).unwrap();
    let at = |a: f64| r.rows.iter().find(|x| x.altitude_m == a).unwrap();
    // 0.3 m: the 22 cm marker overfills the visual camera's 0.25 × 0.19 m view, and the LiDAR's
    // minimum range is 0.8 m.
    assert_eq!(at(0.3).detected[0], 0);
    assert_eq!(at(0.3).detected[2], 0);
    // 2 m: everything reads the id.
    assert_eq!(at(2.0).id_read, [3, 3, 3]);
    // 5.5 m: the LiDAR finds the marker but cannot read it (the paper's Fig. 12).
    assert_eq!(at(5.5).detected[2], 3);
    assert_eq!(at(5.5).id_read[2], 0);
    assert_eq!(at(5.5).id_read[0], 3);
    for row in &r.lighting {
        // Dark and glare: the visual camera fails, thermal and LiDAR read the id.
        assert_eq!(row.detected[0], 0, "{:?}", row.lighting);
        assert_eq!(row.id_read[1], row.samples, "{:?}", row.lighting);
        assert_eq!(row.id_read[2], row.samples, "{:?}", row.lighting);
    }
    assert!(
        r.rows
            .iter()
            .chain(&r.lighting)
            .all(|x| x.false_positives == 0)
    );
}

/// `artuga calibrate-extrinsic --visual … --lidar …` on hand-made reports: a camera report
/// (rvec/tvec poses) and a LiDAR report (4 × 4 poses, one centre-only entry, one entry without
/// the marker) related by a known transform.
#[test]
fn calibrate_extrinsic_reads_marker_reports_and_recovers_the_transform() {
    use nalgebra::{Point3, Translation3, UnitQuaternion};
    let dir = tempfile::tempdir().unwrap();
    let lidar_from_visual = Isometry3::from_parts(
        Translation3::new(0.1, -0.05, 0.02),
        UnitQuaternion::from_euler_angles(0.2, -0.1, 1.3),
    );
    let mut visual = Vec::new();
    let mut lidar = Vec::new();
    for i in 0..6 {
        let f = i as f64;
        let m = Isometry3::from_parts(
            Translation3::new(-0.2 + 0.08 * f, 0.1 * (f * 1.7).sin(), 1.0 + 0.05 * f),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.1 * f, 0.5 * f),
        );
        let r = m.rotation.scaled_axis();
        let t = m.translation.vector;
        visual.push(
            serde_json::json!({"image": format!("{i}.png"), "detections": [
            {"id": 0, "pose": {"rvec": [r.x, r.y, r.z], "tvec": [t.x, t.y, t.z]}}]}),
        );
        let l = lidar_from_visual * m;
        let h = l.to_homogeneous();
        let c = Point3::from(l.translation.vector);
        lidar.push(match i {
            4 => serde_json::json!({"cloud": "4.pcd", "detections": []}),
            5 => serde_json::json!({"cloud": "5.pcd", "detections": [
                {"id": null, "centre": [c.x, c.y, c.z], "pose": null}]}),
            _ => serde_json::json!({"cloud": format!("{i}.pcd"), "detections": [
                {"id": 0, "centre": [c.x, c.y, c.z],
                 "pose": (0..4).flat_map(|r| (0..4).map(move |k| h[(r, k)])).collect::<Vec<_>>()}]}),
        });
    }
    let (v, l) = (
        dir.path().join("visual.json"),
        dir.path().join("lidar.json"),
    );
    std::fs::write(&v, serde_json::to_string(&visual).unwrap()).unwrap();
    std::fs::write(&l, serde_json::to_string(&lidar).unwrap()).unwrap();
    let out = dir.path().join("extrinsics.json");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(["calibrate-extrinsic", "--visual"])
        .arg(&v)
        .arg("--lidar")
        .arg(&l)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(report["reference"], "visual");
    let lidar_entry = &report["sensors"]["lidar"];
    // 5 positions seen by both (entry 4 has no marker); exact data, so only rounding remains.
    assert_eq!(lidar_entry["positions"], 5);
    let m = &lidar_entry["ref_from_sensor"];
    let want = lidar_from_visual.inverse().to_homogeneous();
    for r in 0..4 {
        for c in 0..4 {
            let got = m[r][c].as_f64().unwrap();
            assert!(
                (got - want[(r, c)]).abs() < 1e-9,
                "[{r}][{c}] {got} vs {}",
                want[(r, c)]
            );
        }
    }
    assert!(lidar_entry["rms_m"].as_f64().unwrap() < 1e-9);
    // One report only: a one-line error naming the flag, exit 2, nothing written.
    let bad_out = dir.path().join("none.json");
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(["calibrate-extrinsic", "--visual"])
        .arg(&v)
        .arg("--out")
        .arg(&bad_out)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("visual"), "{err}");
    assert!(!bad_out.exists());
}

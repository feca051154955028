//! The error budget's LiDAR term (issue #19): the beam's footprint and the film's blooming
//! widen the tape's bright region in the cloud, more at range; the paper's centroid of
//! extremes under it; the sweep's points captured from a moving rig grow the LiDAR's error
//! with the speed; with the term off the cloud is the exact render's, byte for byte.

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::formats::cloud::PointCloud;
use artuga::model::dictionary::builtin;
use artuga::sensing::lidar::{LidarConfig, LidarDetector};
use artuga::simulation::budget::{ErrorBudget, LidarBeam, Motion};
use artuga::simulation::experiment::triops::{Lighting, Placement, Rig, Simulator};
use artuga::simulation::render::lidar::{
    LidarFrame, LidarModel, LidarScene, ScanEffects, kit_scan_down, kit_scan_down_with,
    looking_down, simulate, simulate_with,
};

/// The default kit lying under an OS1-64 looking down from `altitude`, scanned with
/// `effects`.
fn scan(altitude: f64, effects: &ScanEffects, seed: u64) -> LidarFrame {
    let kit = Kit::new(&ArtugaParams::default()).unwrap();
    let model = LidarModel::os1_64(1024);
    kit_scan_down_with(&kit, &model, altitude, PLACED, effects, seed).unwrap()
}

/// Where the kit lies: (x m, y m, yaw rad).
const PLACED: (f64, f64, f64) = (0.03, -0.02, 0.3);

/// The term's footprint and blooming, without motion.
fn beam() -> ScanEffects<'static> {
    ScanEffects {
        footprint_rays: LidarBeam::default().footprint_rays,
        blooming: true,
        motion: None,
    }
}

/// Returns in the retroreflective range (the Ouster's calibrated reflectivity above 100).
fn bright(cloud: &PointCloud) -> usize {
    cloud
        .points
        .iter()
        .filter(|p| p.is_return() && p.reflectivity > 100)
        .count()
}

/// Every field of every point, bit for bit (no-return points hold NaN positions).
fn bits(cloud: &PointCloud) -> Vec<([u32; 3], u32, u16, u16)> {
    cloud
        .points
        .iter()
        .map(|p| {
            (
                p.position.map(f32::to_bits),
                p.intensity.to_bits(),
                p.ring,
                p.reflectivity,
            )
        })
        .collect()
}

#[test]
fn with_the_term_off_the_cloud_is_the_exact_render() {
    let kit = Kit::new(&ArtugaParams::default()).unwrap();
    let exact = kit_scan_down(&kit, &LidarModel::os1_64(1024), 1.5, PLACED, 5).unwrap();
    let off = scan(1.5, &ScanEffects::default(), 5);
    assert_eq!(bits(&off.cloud), bits(&exact.cloud));
    assert_eq!(off.truth, exact.truth);
    // Through the experiment: every term but the LiDAR's leaves the LiDAR's cloud as exact.
    let placement = Placement {
        x_m: 0.05,
        y_m: -0.03,
        yaw: 0.4,
        altitude_m: 1.0,
        lighting: Lighting::Day,
    };
    let cloud = |budget: &ErrorBudget| {
        Simulator::for_kit(Rig::triops(), &ArtugaParams::default(), budget)
            .unwrap()
            .render(&placement, 9, [false, false, true])
            .unwrap()
            .cloud
            .unwrap()
    };
    let none = bits(&cloud(&ErrorBudget::none()));
    assert_eq!(
        bits(&cloud(&ErrorBudget::parse("reference").unwrap())),
        none
    );
    assert_ne!(bits(&cloud(&ErrorBudget::parse("lidar").unwrap())), none);
    // And the plain renderer is the effects-free one.
    let direct = simulate(
        &LidarModel::os1_64(1024),
        &LidarScene::default(),
        &looking_down(0.0, 0.0, 1.0),
        1,
    )
    .unwrap();
    let with = simulate_with(
        &LidarModel::os1_64(1024),
        &LidarScene::default(),
        &looking_down(0.0, 0.0, 1.0),
        &ScanEffects::default(),
        1,
    )
    .unwrap();
    assert_eq!(bits(&direct.cloud), bits(&with.cloud));
}

#[test]
fn the_footprint_and_blooming_widen_the_bright_region_more_at_range() {
    // Against the same sensor without its footprint (the beam's axis alone, no halo), the
    // footprint's mixed pixels at the tape's edges and the saturated film's ghosts in the
    // adjacent measurements add bright returns; the footprint grows with range (10 mm + 3.1
    // mrad × r), so the share added grows too.
    let axis = LidarModel {
        halo_probability: 0.0,
        ..LidarModel::os1_64(1024)
    };
    let mut shares = Vec::new();
    for altitude in [1.0, 3.0] {
        let kit = Kit::new(&ArtugaParams::default()).unwrap();
        let sharp = kit_scan_down(&kit, &axis, altitude, PLACED, 5).unwrap();
        let footprint_only = scan(
            altitude,
            &ScanEffects {
                blooming: false,
                ..beam()
            },
            5,
        );
        let blooming = scan(altitude, &beam(), 5);
        let (a, f, b) = (
            bright(&sharp.cloud),
            bright(&footprint_only.cloud),
            bright(&blooming.cloud),
        );
        println!(
            "{altitude} m: bright returns: beam axis {a}, footprint {f}, footprint + blooming {b}"
        );
        assert!(f > a, "footprint {f} <= axis {a} at {altitude} m");
        assert!(b > f, "blooming {b} <= footprint {f} at {altitude} m");
        shares.push(b as f64 / a as f64);
    }
    assert!(shares[1] > shares[0], "{shares:?}");
}

/// Mean xOy error (m, in the LiDAR's frame: its y and z are horizontal when it looks down) of
/// the LiDAR's centre by the paper's centroid of extremes and by the square fit, over seeded
/// placements at `altitude`, rendering the LiDAR alone.
fn lidar_errors(budget: &ErrorBudget, altitude: f64, n: u64) -> (f64, f64) {
    let sim = Simulator::for_kit(Rig::triops(), &ArtugaParams::default(), budget).unwrap();
    let detector = LidarDetector::new(&builtin("4x4_50").unwrap(), LidarConfig::default()).unwrap();
    let (mut extremes, mut fit, mut count) = (0.0, 0.0, 0usize);
    for i in 0..n {
        let p = Placement {
            x_m: 0.15 * ((i as f64) * 1.7).sin(),
            y_m: 0.1 * ((i as f64) * 2.3).cos(),
            yaw: 0.9 * i as f64,
            altitude_m: altitude,
            lighting: Lighting::Day,
        };
        let frames = sim.render(&p, 60 + i, [false, false, true]).unwrap();
        let truth = frames.truth_sensor_from_marker[2].translation.vector;
        let found = detector.detect(frames.cloud.as_ref().unwrap()).unwrap();
        let Some(d) = found
            .iter()
            .find(|d| (d.centre.coords - truth).norm() < 0.1)
        else {
            continue;
        };
        let xy = |c: &nalgebra::Point3<f64>| (c.y - truth.y).hypot(c.z - truth.z);
        extremes += xy(&d.centre_extremes);
        fit += xy(&d.centre);
        count += 1;
    }
    assert!(
        count * 2 > n as usize,
        "{count} of {n} detected at {altitude} m"
    );
    (extremes / count as f64, fit / count as f64)
}

#[test]
fn the_beam_term_grows_the_centroid_of_extremes_error_which_grows_with_range() {
    let exact = ErrorBudget::none();
    let lidar = ErrorBudget::parse("lidar").unwrap();
    let mut rows = Vec::new();
    for altitude in [1.0, 3.0] {
        let (e0, f0) = lidar_errors(&exact, altitude, 8);
        let (e1, f1) = lidar_errors(&lidar, altitude, 8);
        println!(
            "{altitude} m: centroid of extremes {:.1} -> {:.1} mm, square fit {:.1} -> {:.1} mm",
            1e3 * e0,
            1e3 * e1,
            1e3 * f0,
            1e3 * f1
        );
        rows.push((e0, e1, f0, f1));
    }
    // The extremes are single returns: their error grows with the sampling's spacing, which
    // grows with range; the footprint's mixed edges and the ghosts scatter them further.
    assert!(rows[1].1 > rows[0].1, "{rows:?}");
    for (e0, e1, _, _) in &rows {
        assert!(e1 > e0, "{rows:?}");
    }
}

/// Mean xOy error (m) of the LiDAR's square fit with the motion term at `speed` (no jitter,
/// no capture offsets: only the sweep's own duration moves the points) and the LiDAR term
/// with or without `sweep_motion`.
fn moving_error(speed: f64, sweep_motion: bool) -> f64 {
    let budget = ErrorBudget {
        motion: Some(Motion {
            speed_m_s: speed,
            jitter_rad: 0.0,
            jitter_rate_rad_s: 0.0,
            sync_offset_s: [0.0, 0.0],
            ..Motion::default()
        }),
        lidar: Some(LidarBeam {
            sweep_motion,
            ..LidarBeam::default()
        }),
        ..ErrorBudget::none()
    };
    lidar_errors(&budget, 1.0, 8).1
}

#[test]
fn motion_within_the_sweep_grows_the_lidar_error_with_speed() {
    // At 1 m the marker spans ~36 of 1024 columns, 3.5 ms of the 100 ms sweep, and lies up to
    // 0.15 m (25 columns, 2.4 ms) off the nadir: at 5 m/s the points move by ~1 cm.
    let slow = moving_error(0.5, true);
    let fast = moving_error(5.0, true);
    let fast_deskewed = moving_error(5.0, false);
    println!(
        "square-fit xOy: 0.5 m/s {:.1} mm, 5 m/s {:.1} mm, 5 m/s without the sweep's motion {:.1} mm",
        1e3 * slow,
        1e3 * fast,
        1e3 * fast_deskewed
    );
    assert!(fast > 2.0 * slow, "{fast} vs {slow}");
    assert!(fast > 2.0 * fast_deskewed, "{fast} vs {fast_deskewed}");
}

//! The error budget's terms each move the simulated error the way their physics says, in
//! seeded runs (issue #19): more calibration views, a smaller intrinsic error; a longer
//! exposure at the same speed, a larger visual xOy error; the thermal optics and the motion
//! lose the thermal camera at altitude; outdoors, the sun warms the ground around the kit; the
//! exact simulation is what it was.

use artuga::designs::artuga::ArtugaParams;
use artuga::simulation::budget::{ErrorBudget, Intrinsics, Motion, Outdoors};
use artuga::simulation::experiment::triops::{Lighting, Placement, Rig, Simulator};

fn simulator(budget: &ErrorBudget) -> Simulator {
    Simulator::for_kit(Rig::triops(), &ArtugaParams::default(), budget).unwrap()
}

/// Placements 1 m below the rig (the cage), spread over the floor grid.
fn cage_placements(n: usize) -> Vec<Placement> {
    (0..n)
        .map(|i| {
            let f = i as f64 / n as f64;
            Placement {
                x_m: -0.15 + 0.3 * f,
                y_m: 0.08 * (6.0 * f).sin(),
                yaw: 2.0 * f,
                altitude_m: 1.0,
                lighting: Lighting::Day,
            }
        })
        .collect()
}

/// The visual camera's focal length error (relative) and the mean visual z error it causes
/// against the exact simulation's estimate of the same frames (m), over `seeds` calibrations of
/// `views` views each.
fn calibration_effect(views: usize, seeds: std::ops::Range<u64>) -> (f64, f64) {
    let exact = simulator(&ErrorBudget::none());
    let placements = cage_placements(3);
    let (mut focal, mut dz, mut n) = (0.0, 0.0, 0usize);
    for seed in seeds {
        let budget = ErrorBudget {
            intrinsics: Some(Intrinsics {
                views,
                ..Intrinsics::default()
            }),
            ..ErrorBudget::none()
        }
        .seeded(seed);
        let sim = simulator(&budget);
        let truth = Rig::triops().visual;
        focal += (sim.estimated_rig().visual.fx / truth.fx - 1.0).abs();
        for (i, p) in placements.iter().enumerate() {
            let a = exact.observe(p, 100 + i as u64).unwrap().readings[0].unwrap();
            let b = sim.observe(p, 100 + i as u64).unwrap().readings[0].unwrap();
            dz += (a.position_rig.z - b.position_rig.z).abs();
            n += 1;
        }
    }
    let seeds_n = (n / placements.len()) as f64;
    (focal / seeds_n, dz / n as f64)
}

#[test]
fn more_calibration_views_shrink_the_camera_z_error() {
    // 6 views against 24: Zhang's estimate's standard error falls as 1/sqrt(views), so 4x the
    // views halves it; over 5 calibrations the mean must fall (a sampling margin of the
    // 5-draw mean's spread is left by asking only for a fall, not for the full halving).
    let (f6, z6) = calibration_effect(6, 1..6);
    let (f24, z24) = calibration_effect(24, 1..6);
    println!(
        "visual fx error {:.4} % (6 views) vs {:.4} % (24); z error from calibration {:.3} mm vs {:.3} mm",
        100.0 * f6,
        100.0 * f24,
        1000.0 * z6,
        1000.0 * z24
    );
    assert!(f24 < f6, "focal error {f24} (24 views) >= {f6} (6 views)");
    assert!(z24 < z6, "z error {z24} (24 views) >= {z6} (6 views)");
}

/// Mean visual xOy error (m) against the truth over seeded samples at 2 m, with only the
/// motion term on, at `exposure_s` (speed 1 m/s, no jitter, no sync offsets).
fn visual_xy_error(exposure_s: f64) -> f64 {
    let budget = ErrorBudget {
        motion: Some(Motion {
            speed_m_s: 1.0,
            exposure_s,
            jitter_rad: 0.0,
            jitter_rate_rad_s: 0.0,
            sync_offset_s: [0.0, 0.0],
            ..Motion::default()
        }),
        ..ErrorBudget::none()
    };
    let sim = simulator(&budget);
    let errors: Vec<f64> = (0..6)
        .filter_map(|i| {
            let p = Placement {
                x_m: 0.05 * i as f64 - 0.1,
                y_m: 0.02,
                yaw: 0.7 * i as f64,
                altitude_m: 2.0,
                lighting: Lighting::Day,
            };
            let o = sim.observe(&p, 7 + i).unwrap();
            o.readings[0].map(|r| {
                let d = r.position_rig - o.truth_rig;
                d.x.hypot(d.y)
            })
        })
        .collect();
    assert_eq!(errors.len(), 6, "visual detections at {exposure_s} s");
    errors.iter().sum::<f64>() / errors.len() as f64
}

#[test]
fn a_longer_exposure_at_the_same_speed_grows_the_visual_xy_error() {
    // The frame is stamped at the exposure's start, so the image shows the rig v·T/2 later:
    // 1 mm at 2 ms, 10 mm at 20 ms (at 1 m/s); the blur adds its own scatter.
    let short = visual_xy_error(0.002);
    let long = visual_xy_error(0.020);
    println!(
        "visual xOy error at 1 m/s: {:.2} mm (2 ms), {:.2} mm (20 ms)",
        1000.0 * short,
        1000.0 * long
    );
    assert!(long > 3.0 * short, "{long} vs {short}");
    // Within 30 % of the half-exposure lag (the blur's scatter and PnP's own error are ~1 mm).
    assert!((long - 0.010).abs() < 0.003, "{long}");
}

#[test]
fn the_thermal_optics_and_motion_lose_the_thermal_camera_at_altitude() {
    // At 11 m (a 22 cm marker's cells are 2.3 px on the thermal camera) the exact simulation
    // reads every sample; the Boson's point spread and NETD with the UAV's motion lose some.
    let rate = |budget: &ErrorBudget| {
        let sim = simulator(budget);
        (0..6)
            .filter(|&i| {
                let p = Placement {
                    x_m: 0.3 * (i as f64 - 2.5) / 2.5,
                    y_m: 0.2,
                    yaw: 0.9 * i as f64,
                    altitude_m: 11.0,
                    lighting: Lighting::Day,
                };
                sim.observe(&p, 40 + i).unwrap().readings[1].is_some()
            })
            .count()
    };
    let exact = rate(&ErrorBudget::none());
    let budget = rate(&ErrorBudget::parse("thermal,motion").unwrap());
    println!(
        "thermal detections at 11 m: exact {exact} of 6, with optics and motion {budget} of 6"
    );
    assert_eq!(exact, 6);
    assert!(budget < exact, "{budget}");
}

#[test]
fn the_exact_simulation_has_no_error_terms() {
    let sim = simulator(&ErrorBudget::none());
    assert_eq!(sim.estimated_rig().visual, Rig::triops().visual);
    let p = cage_placements(1)[0];
    let o = sim.observe(&p, 3).unwrap();
    assert_eq!(o.reference_rig, o.truth_rig);
    // Still: observing twice with the same seed gives the same readings.
    assert_eq!(sim.observe(&p, 3).unwrap(), o);
}

#[test]
fn the_budget_parses_its_terms_and_refuses_others() {
    assert_eq!(ErrorBudget::parse("all").unwrap(), ErrorBudget::default());
    assert_eq!(ErrorBudget::parse("none").unwrap(), ErrorBudget::none());
    let b = ErrorBudget::parse("intrinsics, reference").unwrap();
    assert_eq!(b.terms(), "intrinsics,reference");
    assert_eq!(
        ErrorBudget::default().stationary().terms(),
        "intrinsics,extrinsics,reference,thermal,lidar"
    );
    assert_eq!(
        ErrorBudget::parse("motion,outdoors").unwrap().terms(),
        "motion,outdoors"
    );
    let e = ErrorBudget::parse("intrinsics,wind")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("budget: 'wind' is not a term"), "{e}");
    // Out-of-range magnitudes: the simulator refuses the budget, naming the field.
    let refusal = |budget: ErrorBudget| {
        Simulator::for_kit(Rig::triops(), &ArtugaParams::default(), &budget)
            .err()
            .unwrap()
            .to_string()
    };
    let e = refusal(ErrorBudget {
        outdoors: Some(Outdoors {
            wind_m_s: 12.0,
            ..Outdoors::default()
        }),
        ..ErrorBudget::none()
    });
    assert!(e.starts_with("budget.outdoors.wind"), "{e}");
    let e = refusal(ErrorBudget {
        intrinsics: Some(Intrinsics {
            views: 2,
            ..Intrinsics::default()
        }),
        ..ErrorBudget::none()
    });
    assert!(e.starts_with("budget.intrinsics.views"), "{e}");
}

/// The median level of an 8-bit thermal frame (the ground, which fills most of it).
fn median_level(image: &artuga::simulation::render::ThermalImage) -> u8 {
    let artuga::simulation::render::ThermalImage::Display(gray) = image else {
        panic!("the simulator renders 8-bit gray thermal frames");
    };
    let mut v = gray.data.clone();
    v.sort_unstable();
    v[v.len() / 2]
}

#[test]
fn outdoors_the_sun_warms_the_ground_around_the_kit_and_the_dark_does_not() {
    let at = |lighting| Placement {
        x_m: 0.1,
        y_m: -0.05,
        yaw: 0.3,
        altitude_m: 2.0,
        lighting,
    };
    let thermal = |budget: &ErrorBudget, lighting| {
        simulator(budget)
            .render(&at(lighting), 5, [false, true, false])
            .unwrap()
            .thermal
            .unwrap()
    };
    // Without the term the lighting does not reach the thermal frame.
    let motion = ErrorBudget::parse("motion").unwrap();
    assert_eq!(
        thermal(&motion, Lighting::Dark),
        thermal(&motion, Lighting::SunGlare)
    );
    // With it, 900 W/m² puts the ground at 38 °C against 20 °C in the dark: in the frame's
    // display range (the scene's temperatures) the ground reads 61 rather than 12.
    let outdoors = ErrorBudget::parse("motion,outdoors").unwrap();
    let (dark, sun) = (
        median_level(&thermal(&outdoors, Lighting::Dark)),
        median_level(&thermal(&outdoors, Lighting::SunGlare)),
    );
    assert!(
        sun > dark + 30,
        "ground level {sun} in the sun, {dark} in the dark"
    );
}

/// The array experiment's reference (the array paper's 10 mm per measured position and the
/// array turned by hand to each azimuth, σ 0.5°): its error is the measurement's at the
/// array's origin and grows with the camera's horizontal distance from g's z axis as a turn
/// does, r σ_ψ. Over 4 000 seeded positions the RMS error is the model's within 5 % (the RMS
/// of 4 000 draws scatters by about 1 / sqrt(2 × 4000), 1.1 %, per component).
#[test]
fn the_array_reference_errs_by_its_measurement_and_by_the_turn_at_the_cameras_distance() {
    use artuga::simulation::budget::ArrayReference;
    use nalgebra::Point3;
    let r = ArrayReference::default();
    let rms = |truth: Point3<f64>| {
        let n = 4000;
        let sum: f64 = (0..n)
            .map(|k| (r.measure(&truth, k) - truth).norm_squared())
            .sum();
        (sum / n as f64).sqrt()
    };
    let s = r.position_sigma_m;
    let expect =
        |horizontal_m: f64| (3.0 * s * s + (horizontal_m * r.azimuth_sigma_rad).powi(2)).sqrt();
    // Above the origin (a turn about z moves nothing), 1 m and 2.5 m out.
    for (truth, horizontal) in [
        (Point3::new(0.0, 0.0, 1.0), 0.0),
        (Point3::new(0.6, 0.8, 0.5), 1.0),
        (Point3::new(0.0, 2.5, 1.0), 2.5),
    ] {
        let (got, want) = (rms(truth), expect(horizontal));
        assert!(
            (got / want - 1.0).abs() < 0.05,
            "at {truth:?}: RMS {:.2} mm, the model's {:.2} mm",
            got * 1e3,
            want * 1e3
        );
    }
    // 10 mm RMS where the turn moves nothing: the paper's figure.
    assert!((expect(0.0) - 0.010).abs() < 1e-9);
}

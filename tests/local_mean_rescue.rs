//! The detector's local-mean rescue (issue #14): a frame the tile threshold reads nothing in is
//! searched again against its local mean. A sunlit thermal kit (black cork border warmed
//! between the ground and the hot tape ring, so it reads grey) is read by it, where the tile
//! threshold alone classes the border light; and on frames without a marker it reads no wrong
//! id.

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::resolve;
use artuga::model::heat::Conditions;
use artuga::model::image::Gray8;
use artuga::sensing::detect::{DetectorConfig, Trace, detect_traced};
use artuga::simulation::render::{KitTarget, Renderer, ThermalImage, ThermalScene};
use nalgebra::UnitQuaternion;

/// Whether the trace shows the rescue ran (it runs only when the first search read nothing).
fn rescued(trace: &Trace) -> bool {
    trace
        .stages
        .iter()
        .any(|(name, _)| *name == "local-mean rescue")
}

#[test]
fn a_sunlit_thermal_kit_at_5_m_is_read_by_the_local_mean_rescue() {
    // The bench's sunlit case (`benches/thermal_reach.py --sun 900`): 900 W/m² with 2 m/s of
    // wind, the Boson 640 preset, point spread σ 1 px, NETD 0.04 K; cells of 5 px at 5 m.
    let kit = Kit::new(&ArtugaParams::default()).unwrap();
    let target = KitTarget::new(&kit);
    let conditions = Conditions {
        wind_m_s: 2.0,
        sun_w_m2: 900.0,
        heated_s: None,
    };
    let scene = ThermalScene {
        blur_sigma_px: 1.0,
        netd_k: 0.04,
        ..ThermalScene::for_kit_in(&target, 20.0, &conditions)
    };
    // The cork reads far warmer than the ground, the tape warmer still: three levels.
    assert!(scene.ambient_c < scene.cold_c && scene.cold_c < scene.hot_c);
    let renderer = Renderer::new(Camera::thermal_preset()).unwrap();
    let dict = resolve("4x4_50").unwrap();
    let config = DetectorConfig::default();
    let poses = [
        (0.10, -0.05, 33.0, 5.0),
        (-0.20, 0.15, 101.0, -7.0),
        (0.30, 0.25, 250.0, 3.0),
        (0.0, -0.30, 318.0, -9.0),
    ];
    for (k, &(x, y, roll_deg, tilt_deg)) in poses.iter().enumerate() {
        let pose = CameraFromTarget::frontal(x, y, 5.0).rotated_in_target(
            UnitQuaternion::from_euler_angles(
                f64::to_radians(tilt_deg),
                0.0,
                f64::to_radians(roll_deg),
            ),
        );
        let (image, truth) = renderer
            .thermal(&target, &pose, &scene, k as u64 + 1)
            .unwrap();
        let ThermalImage::Display(gray) = image else {
            panic!("8-bit gray output expected")
        };
        let mut trace = Trace::default();
        let found = detect_traced(gray.view(), &dict, &config, Some(&mut trace));
        assert!(
            rescued(&trace),
            "pose {k}: the tile threshold alone read it, so this frame does not test the rescue"
        );
        assert_eq!(found.len(), 1, "pose {k}: {found:?}");
        assert_eq!(found[0].id, truth.ids[0], "pose {k}");
        for (c, t) in found[0].corners.iter().zip(&truth.corners_px[0]) {
            assert!((c - t).norm() < 1.0, "pose {k}: corner {c} vs {t}");
        }
    }
}

/// A seeded frame without a marker: ground of one level, rectangles of random levels (some a
/// grey square in a light ring, the sunlit kit's three levels, some a dark square with a light
/// middle), noise of σ `noise` gray levels.
fn empty_frame(seed: u64, noise: f64) -> Gray8 {
    let (w, h) = (640usize, 512usize);
    let mut state = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 33) as f64 / (1u64 << 31) as f64
    };
    let ground = 30.0 + 100.0 * next();
    let mut level = vec![ground; w * h];
    let fill = |level: &mut Vec<f64>, x0: f64, y0: f64, side: f64, v: f64| {
        let (x0, y0) = (x0 as usize, y0 as usize);
        for y in y0..(y0 + side as usize).min(h) {
            for x in x0..(x0 + side as usize).min(w) {
                level[y * w + x] = v;
            }
        }
    };
    for _ in 0..30 {
        let side = 12.0 + 60.0 * next();
        let (x0, y0) = (next() * (w as f64 - side), next() * (h as f64 - side));
        let kind = next();
        fill(&mut level, x0, y0, side, 120.0 + 130.0 * next());
        let inner = side * (0.5 + 0.3 * next());
        let off = (side - inner) / 2.0;
        if kind < 0.4 {
            // A grey square in a light ring.
            fill(&mut level, x0 + off, y0 + off, inner, 150.0 + 40.0 * next());
        } else if kind < 0.7 {
            // A dark square with a light middle.
            fill(&mut level, x0 + off, y0 + off, inner, 20.0 + 60.0 * next());
            let middle = inner * 0.4;
            let o = off + (inner - middle) / 2.0;
            fill(&mut level, x0 + o, y0 + o, middle, 200.0 + 50.0 * next());
        }
    }
    let data = level
        .iter()
        .map(|&v| {
            // Box–Muller noise.
            let (u1, u2) = (next().max(1e-12), next());
            let n = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            (v + noise * n).round().clamp(0.0, 255.0) as u8
        })
        .collect();
    Gray8 {
        width: w as u32,
        height: h as u32,
        data,
    }
}

#[test]
fn the_rescue_reads_no_id_on_seeded_frames_without_a_marker() {
    let config = DetectorConfig::default();
    let mut rescues = 0;
    for name in ["4x4_50", "aruco_original", "apriltag_36h11"] {
        let dict = resolve(name).unwrap();
        for seed in 0..12u64 {
            let noise = [1.0, 3.0, 6.0][seed as usize % 3];
            let frame = empty_frame(seed, noise);
            let mut trace = Trace::default();
            let found = detect_traced(frame.view(), &dict, &config, Some(&mut trace));
            assert!(found.is_empty(), "{name}, seed {seed}: {found:?}");
            rescues += usize::from(rescued(&trace));
        }
    }
    // Every frame read nothing at first, so every one was searched again.
    assert_eq!(rescues, 36);
}

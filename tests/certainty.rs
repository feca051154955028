//! Certainty before an id is reported (#14, item 4): weak dictionaries rendered where a cell is
//! only 3–5 px, blurred and noisy, over thousands of seeded scenes. A misread cell can turn such
//! a code into another valid one; the decoder's per-cell margins, erasures and the
//! errors-and-erasures bound must refuse those readings, so no scene gives a wrong id.

use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::builtin;
use artuga::model::marker::Marker;
use artuga::sensing::detect::{DetectorConfig, detect};
use artuga::simulation::render::{Renderer, VisualScene};
use nalgebra::{UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;

/// A uniform draw in `lo..hi`.
fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    use rand_core::Rng as _;
    lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// Scenes per dictionary.
const SCENES: usize = 1500;

fn sweep(dict_name: &str, seed: u64) -> (usize, usize, Vec<String>) {
    let dict = builtin(dict_name).unwrap();
    let camera = Camera::from_hfov(128, 128, 40.0).unwrap();
    let focal = camera.fx;
    let renderer = Renderer::new(camera).unwrap();
    let cells = dict.bits() + 2;
    let side_m = 0.1;
    let config = DetectorConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut found, mut wrong) = (0, Vec::new());
    for scene_index in 0..SCENES {
        use rand_core::Rng as _;
        let id = (rng.next_u64() % dict.len() as u64) as usize;
        let marker = Marker::new(dict.clone(), id, side_m * 1000.0, 1, 1).unwrap();
        let cell_px = uniform(&mut rng, 3.0, 5.0);
        let z = focal * side_m / (cells as f64 * cell_px);
        let tilt = uniform(&mut rng, 0.0, 40.0).to_radians();
        let azimuth = uniform(&mut rng, 0.0, std::f64::consts::TAU);
        let spin = uniform(&mut rng, 0.0, std::f64::consts::TAU);
        let axis = Vector3::new(azimuth.cos(), azimuth.sin(), 0.0);
        let rotation = UnitQuaternion::from_scaled_axis(axis * tilt)
            * UnitQuaternion::from_scaled_axis(Vector3::z() * spin);
        let pose = CameraFromTarget::frontal(
            uniform(&mut rng, -0.1, 0.1) * z,
            uniform(&mut rng, -0.1, 0.1) * z,
            z,
        )
        .rotated_in_target(rotation);
        let scene = VisualScene {
            blur_sigma_px: uniform(&mut rng, 0.5, 1.5),
            noise_sigma: uniform(&mut rng, 1.0, 6.0),
            illumination: uniform(&mut rng, 0.5, 1.2),
            ..VisualScene::default()
        };
        let (image, _) = renderer
            .visual(&marker, &pose, &scene, seed + scene_index as u64)
            .unwrap();
        for d in detect(&image, &dict, &config) {
            if d.id == id {
                found += 1;
            } else {
                wrong.push(format!(
                    "scene {scene_index}: id {id} at {cell_px:.2} px per cell read as {} (hamming {}, margin {:.3}, erasures {})",
                    d.id, d.hamming, d.margin, d.erasures
                ));
            }
        }
    }
    (found, SCENES, wrong)
}

#[test]
fn weak_dictionaries_at_three_to_five_px_per_cell_give_no_wrong_id() {
    let mut failures = Vec::new();
    for (k, name) in ["aruco_original", "4x4_1000", "4x4_50"].iter().enumerate() {
        let (found, scenes, wrong) = sweep(name, 1000 * (k as u64 + 1));
        println!(
            "{name}: read {found} of {scenes} scenes at 3–5 px per cell, {} wrong",
            wrong.len()
        );
        failures.extend(wrong);
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

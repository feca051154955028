//! Small markers in noisy frames (#14, item 2). A frame whose noise σ passes
//! `DetectorConfig::pre_blur_noise_sigma` is thresholded through a 3 × 3 blur, which smears a
//! marker of 2–3 px cells into a blob without its light cells (or into the clutter beside it);
//! when such a frame reads nothing, its small components are searched again on the sharp image
//! (`DetectorConfig::sharp_cell_px`). Seeded renders of small tags in noisy thermal frames, read
//! with and without that search.

mod common;

use artuga::model::camera::Camera;
use artuga::model::dictionary::builtin;
use artuga::sensing::detect::{DetectorConfig, detect};
use artuga::simulation::render::{Renderer, VisualScene};
use common::{SeededMarker, seeded_marker, uniform};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;

/// Scenes of the sweep.
const SCENES: usize = 200;

/// (read with the sharp search, read without it, wrong ids, worst corner px) over the sweep.
fn sweep(dict_name: &str, seed: u64) -> (usize, usize, Vec<String>, f64) {
    let dict = builtin(dict_name).unwrap();
    let camera = Camera::thermal_preset();
    let focal = camera.fx;
    let renderer = Renderer::new(camera).unwrap();
    let with = DetectorConfig::default();
    let without = DetectorConfig {
        sharp_cell_px: 0.0,
        ..DetectorConfig::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut read_with, mut read_without, mut wrong, mut worst) = (0, 0, Vec::new(), 0.0f64);
    for scene_index in 0..SCENES {
        let SeededMarker {
            id, marker, pose, ..
        } = seeded_marker(&mut rng, &dict, focal, (2.0, 3.5), 0.3);
        let scene = VisualScene {
            blur_sigma_px: uniform(&mut rng, 0.3, 1.0),
            noise_sigma: uniform(&mut rng, 5.0, 8.0),
            illumination: uniform(&mut rng, 0.7, 1.2),
            ..VisualScene::default()
        };
        let (image, truth) = renderer
            .visual(&marker, &pose, &scene, seed + scene_index as u64)
            .unwrap();
        for (config, count) in [(&with, &mut read_with), (&without, &mut read_without)] {
            for d in detect(&image, &dict, config) {
                if d.id == id {
                    *count += 1;
                    for (ours, truth) in d.corners.iter().zip(&truth.corners_px[0]) {
                        worst = worst.max((ours - truth).norm());
                    }
                } else {
                    wrong.push(format!("scene {scene_index}: id {id} read as {}", d.id));
                }
            }
        }
    }
    (read_with, read_without, wrong, worst)
}

#[test]
fn small_tags_in_noisy_frames_are_read_on_the_sharp_image() {
    // Measured when this test was written (2–3.5 px per cell, noise σ 5–8, blur σ 0.3–1 px):
    // apriltag_36h11 194 of 200 with the sharp search and 183 without, 4x4_50 187 and 177;
    // worst corner 0.82 px, no wrong id. The bounds are those figures: the renders are seeded.
    for (k, (name, at_least)) in [("apriltag_36h11", 194), ("4x4_50", 187)]
        .into_iter()
        .enumerate()
    {
        let (with, without, wrong, worst) = sweep(name, 7000 + k as u64);
        println!(
            "{name}: {with} of {SCENES} read with the sharp search, {without} without; worst \
             corner {worst:.2} px; wrong {wrong:?}"
        );
        assert!(wrong.is_empty(), "{name}: wrong ids {wrong:?}");
        // The bound for a wrong reading.
        assert!(
            worst <= 3.0,
            "{name}: a corner {worst:.2} px from the truth"
        );
        assert!(with >= at_least, "{name}: {with} of {SCENES} read");
        assert!(
            with >= without + 8,
            "{name}: the sharp search adds {} readings: the sweep does not test it",
            with - without.min(with)
        );
    }
}

//! Small, blurred markers read by their cells' levels with corrections (#14, items 2 and 4).
//! On a marker of about 3 px cells blurred by σ 1.4–2 px a cell carries as much of its
//! neighbours' light as its own, and one threshold over the cells can meet another code within
//! the correctable distance. Where such a reading needed corrections and the reading through
//! the blur is certain of another code, the decoder keeps the latter.
//!
//! **A gap this test shows, not closed:** the target is no wrong id, and in this regime (harder
//! than `tests/certainty.rs`'s 3–5 px cells under blur σ 0.5–1.5 px) 4x4_50 still gives 3 wrong
//! readings in 2 000 scenes (9 without the check), each a code one or two bits from the truth
//! read with three cells erased. The bound below is that measured figure, so that the check
//! cannot be lost unnoticed; it is to come down to 0.

mod common;

use artuga::model::camera::Camera;
use artuga::model::dictionary::builtin;
use artuga::sensing::detect::{DetectorConfig, detect};
use artuga::simulation::render::{Renderer, VisualScene};
use common::{SeededMarker, seeded_marker, uniform};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;

/// Scenes of the sweep.
const SCENES: usize = 2000;

#[test]
fn small_blurred_markers_read_with_corrections_are_checked_through_their_blur() {
    let dict = builtin("4x4_50").unwrap();
    let camera = Camera::thermal_preset();
    let focal = camera.fx;
    let renderer = Renderer::new(camera).unwrap();
    let config = DetectorConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(91);
    let (mut found, mut wrong, mut worst) = (0, Vec::new(), 0.0f64);
    for scene_index in 0..SCENES {
        let SeededMarker {
            id, marker, pose, ..
        } = seeded_marker(&mut rng, &dict, focal, (2.5, 3.5), 0.3);
        let scene = VisualScene {
            blur_sigma_px: uniform(&mut rng, 1.4, 2.0),
            noise_sigma: uniform(&mut rng, 1.0, 3.0),
            illumination: uniform(&mut rng, 0.7, 1.2),
            ..VisualScene::default()
        };
        let (image, truth) = renderer
            .visual(&marker, &pose, &scene, 500 + scene_index as u64)
            .unwrap();
        for d in detect(&image, &dict, &config) {
            if d.id == id {
                found += 1;
                for (ours, truth) in d.corners.iter().zip(&truth.corners_px[0]) {
                    worst = worst.max((ours - truth).norm());
                }
            } else {
                wrong.push(format!(
                    "scene {scene_index}: id {id} read as {} (hamming {}, erasures {}, margin {:.3})",
                    d.id, d.hamming, d.erasures, d.margin
                ));
            }
        }
    }
    println!("{found} of {SCENES} read, worst corner {worst:.2} px, wrong {wrong:#?}");
    // Measured when this test was written: 804 read, worst corner 2.58 px, 3 wrong (802 and 9
    // without the check). The corner bound is the 3 px.
    assert!(found >= 804, "{found} of {SCENES} read");
    assert!(worst <= 3.0, "a corner {worst:.2} px from the truth");
    assert!(wrong.len() <= 3, "{} wrong ids: {wrong:#?}", wrong.len());
}

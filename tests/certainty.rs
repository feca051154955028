//! Certainty before an id is reported (#14, item 4): weak dictionaries rendered where a cell is
//! only 3–5 px, blurred and noisy, over thousands of seeded scenes. A misread cell can turn such
//! a code into another valid one; the decoder's per-cell margins, erasures and the
//! errors-and-erasures bound must refuse those readings, so no scene gives a wrong id. And a
//! marker under glare is reported with its corners within the 3 px, or not at all.

mod common;

use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::builtin;
use artuga::model::marker::Marker;
use artuga::sensing::detect::{DetectorConfig, detect};
use artuga::simulation::render::{Renderer, VisualScene};
use common::{SeededMarker, seeded_marker, uniform};
use nalgebra::{UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;

/// Scenes per dictionary.
const SCENES: usize = 1500;

fn sweep(dict_name: &str, seed: u64) -> (usize, usize, Vec<String>) {
    let dict = builtin(dict_name).unwrap();
    let camera = Camera::from_hfov(128, 128, 40.0).unwrap();
    let focal = camera.fx;
    let renderer = Renderer::new(camera).unwrap();
    let config = DetectorConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut found, mut wrong) = (0, Vec::new());
    for scene_index in 0..SCENES {
        let SeededMarker {
            id,
            marker,
            cell_px,
            pose,
        } = seeded_marker(&mut rng, &dict, focal, (3.0, 5.0), 0.1);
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

/// A marker of 5x5_100 seen from 1 m by a 640 × 512 camera (about 80 px a side) in bright
/// light, blurred by σ 1.3 px, with a glare blob of `peak` (fraction of full scale) and σ
/// `sigma` sides centred `out` sides outside the middle of side `side` (or none): the image
/// and the truth corners.
fn glared(
    side: Option<usize>,
    peak: f64,
    out: f64,
    sigma: f64,
) -> (artuga::model::image::Gray8, [nalgebra::Point2<f64>; 4]) {
    use artuga::simulation::render::Glare;
    let dict = builtin("5x5_100").unwrap();
    let marker = Marker::new(dict, 40, 120.0, 1, 1).unwrap();
    let renderer = Renderer::new(Camera::from_hfov(640, 512, 50.0).unwrap()).unwrap();
    let pose = CameraFromTarget::frontal(0.0, 0.0, 1.0)
        .rotated_in_target(UnitQuaternion::from_scaled_axis(Vector3::z() * 0.3));
    let plain = VisualScene {
        blur_sigma_px: 1.3,
        noise_sigma: 1.5,
        illumination: 1.4,
        background_reflectance: 0.7,
        ..VisualScene::default()
    };
    let (_, truth) = renderer.visual(&marker, &pose, &plain, 7).unwrap();
    let c = truth.corners_px[0];
    let glare = side.map(|k| {
        let (a, b) = (c[k], c[(k + 1) % 4]);
        let centre = nalgebra::center(&c[0], &c[2]);
        let middle = nalgebra::center(&a, &b);
        let length = (b - a).norm();
        let away = (middle - centre).normalize() * out * length;
        Glare {
            peak,
            sigma_px: sigma * length,
            centre_px: Some([middle.x + away.x, middle.y + away.y]),
        }
    });
    let scene = VisualScene { glare, ..plain };
    let (image, truth) = renderer.visual(&marker, &pose, &scene, 7).unwrap();
    (image, truth.corners_px[0])
}

#[test]
fn a_marker_under_glare_is_reported_with_corners_within_3_px_or_not_at_all() {
    let dict = builtin("5x5_100").unwrap();
    let config = DetectorConfig::default();
    // The worst corner's distance from the truth (px) of the marker's detection, if any.
    let worst = |image: &artuga::model::image::Gray8, truth: &[nalgebra::Point2<f64>; 4]| {
        let found = detect(image, &dict, &config);
        assert!(found.iter().all(|d| d.id == 40), "{found:?}");
        found.first().map(|d| {
            d.corners
                .iter()
                .zip(truth)
                .map(|(p, t)| (p - t).norm())
                .fold(0.0, f64::max)
        })
    };
    let (image, truth) = glared(None, 0.0, 0.0, 1.0);
    // Bright light clips the paper's white at 255, which moves the edges' midway crossings
    // inwards (measured 0.57 px here; the bench's clipped-white scenes show ~0.84).
    let clean = worst(&image, &truth).expect("the marker without glare");
    assert!(clean < 1.0, "clean: worst corner {clean:.2} px");
    // Glare beside each side, near to far, narrow to wide, up to clipping the white far and
    // wide. Where it clips a side's edge profiles the refinement cannot fit that side, and a
    // detection whose corners would then be the candidate's is not reported. Measured: without
    // that rule 82 of the 144 frames were read, 16 of them with a corner 3.0-5.0 px off; with
    // it 32 are read, the worst corner 1.32 px off.
    let (mut reported, mut frames) = (Vec::new(), 0);
    for out in [0.2, 0.4, 0.6, 0.8] {
        for sigma in [0.3, 0.5, 0.7] {
            for peak in [1.0, 1.3, 1.6] {
                for side in 0..4 {
                    frames += 1;
                    let (image, truth) = glared(Some(side), peak, out, sigma);
                    if let Some(e) = worst(&image, &truth) {
                        reported.push((out, sigma, peak, side, e));
                    }
                }
            }
        }
    }
    let far: Vec<_> = reported.iter().filter(|r| r.4 > 3.0).collect();
    println!(
        "{} of {frames} glared frames read; worst corner {:.2} px",
        reported.len(),
        reported.iter().map(|r| r.4).fold(0.0, f64::max)
    );
    assert!(far.is_empty(), "corners more than 3 px off: {far:?}");
    assert!(reported.len() >= 32, "only {} read", reported.len());
}

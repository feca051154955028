//! Markers whose corners touch other dark squares (#14, item 1): a Kalibr AprilGrid (black
//! squares at every tag corner) and an ArUco chessboard (markers meeting at their corners),
//! rendered through the project's renderer. A detector that needs a white gap around each marker
//! sees one dark component and finds nothing; ours cuts it at its pinches.

use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::sensing::detect::{Detection, DetectorConfig, detect};
use artuga::simulation::render::{RenderTruth, Renderer, VisualScene};
use nalgebra::{UnitQuaternion, Vector3};

use artuga::simulation::render::touching::TouchingGrid as Grid;

/// Poses: frontal, tilted about the target's x and y axes, and turned in its plane.
fn poses(distance_m: f64) -> Vec<(&'static str, CameraFromTarget)> {
    let turn =
        |axis: Vector3<f64>, deg: f64| UnitQuaternion::from_scaled_axis(axis * deg.to_radians());
    let base = CameraFromTarget::frontal(0.0, 0.0, distance_m);
    vec![
        ("frontal", base),
        (
            "tilted 35° about x",
            base.rotated_in_target(turn(Vector3::x(), 35.0)),
        ),
        (
            "tilted 30° about y",
            base.rotated_in_target(turn(Vector3::y(), -30.0)),
        ),
        (
            "turned 20° in plane",
            base.rotated_in_target(turn(Vector3::z(), 20.0)),
        ),
    ]
}

/// The truth's markers not found, the ids found that are not in the truth, and the worst corner
/// error (px) of those found.
fn scored(found: &[Detection], truth: &RenderTruth) -> (Vec<usize>, Vec<usize>, f64) {
    let mut worst = 0.0f64;
    let mut missing = Vec::new();
    for (id, corners) in truth.ids.iter().zip(&truth.corners_px) {
        match found.iter().find(|d| d.id == *id) {
            Some(d) => {
                for (ours, truth) in d.corners.iter().zip(corners) {
                    worst = worst.max((ours - truth).norm());
                }
            }
            None => missing.push(*id),
        }
    }
    let wrong = found
        .iter()
        .map(|d| d.id)
        .filter(|id| !truth.ids.contains(id))
        .collect();
    (missing, wrong, worst)
}

/// Every marker found with the right id and each corner within `tolerance_px` of the truth.
fn every_marker_found(grid: &Grid, border: usize, distance_m: f64, tolerance_px: f64) {
    let renderer = Renderer::new(Camera::visual_preset()).unwrap();
    let dict = grid.tags[0].0.dictionary().clone();
    let mut config = DetectorConfig::default();
    config.decode.border_cells = border;
    for (name, pose) in poses(distance_m) {
        let (image, truth) = renderer
            .visual(grid, &pose, &VisualScene::default(), 7)
            .unwrap();
        let found = detect(&image, &dict, &config);
        let (missing, wrong, worst) = scored(&found, &truth);
        println!(
            "{name} at {distance_m} m: found {}/{}, worst corner {worst:.3} px, wrong ids {wrong:?}",
            truth.ids.len() - missing.len(),
            truth.ids.len()
        );
        assert!(missing.is_empty(), "{name}: missing {missing:?}");
        assert!(wrong.is_empty(), "{name}: wrong ids {wrong:?}");
        assert_eq!(
            found.len(),
            truth.ids.len(),
            "{name}: one detection per marker"
        );
        assert!(
            worst <= tolerance_px,
            "{name}: a corner {worst:.3} px from the truth"
        );
        // The same detector without the cutting at pinches misses markers here: the scene
        // does test it.
        let mut unsplit = config.clone();
        unsplit.quads.max_pinch_px = 0;
        let without = detect(&image, &dict, &unsplit).len();
        assert!(
            without < truth.ids.len(),
            "{name}: found {without} without cutting at pinches"
        );
    }
}

/// The bound for clean renders: corners within 0.5 px.
const CLEAN_TOLERANCE_PX: f64 = 0.5;

#[test]
fn every_tag_of_a_rendered_aprilgrid_is_found() {
    // Kalibr's default 6 × 6 grid of 88 mm tags, spacing 0.3 (0.77 m across with its outer
    // squares): the whole grid in the 1440 × 1080 preset from 1.4 m, about 110 px per tag
    // (11 px per cell) there and 64 px (6.4 px per cell) at 2.4 m.
    let grid = Grid::aprilgrid(6, 0.088, 0.3);
    every_marker_found(&grid, 2, 1.4, CLEAN_TOLERANCE_PX);
    every_marker_found(&grid, 2, 2.4, CLEAN_TOLERANCE_PX);
}

#[test]
fn every_marker_of_a_rendered_aruco_chessboard_is_found() {
    // 7 × 5 squares of 60 mm, 18 markers meeting at their corners.
    let grid = Grid::aruco_chessboard(7, 5, 0.06);
    every_marker_found(&grid, 1, 0.8, CLEAN_TOLERANCE_PX);
    every_marker_found(&grid, 1, 1.6, CLEAN_TOLERANCE_PX);
}

#[test]
fn a_dark_noisy_aprilgrid_is_read_though_its_tags_stay_joined_to_their_corner_squares() {
    // Seen by the thermal preset in the dark, as the bench's `board_0002` is (illumination 0.17,
    // sensor noise σ 7.3 gray levels against a contrast of about 30, blur σ 1.1 px, 34 px per
    // tag: 3.4 px per cell). The noise makes the necks that join a tag to its corner squares
    // wider than the one erosion the pinches are cut at, so tags come out of the cut with
    // corner squares still on them; such a piece is fitted by its four sides
    // (`quads::fit_sides`).
    let grid = Grid::aprilgrid(6, 0.088, 0.3);
    let camera = Camera::thermal_preset();
    let renderer = Renderer::new(camera).unwrap();
    let dict = grid.tags[0].0.dictionary().clone();
    let turn =
        |axis: Vector3<f64>, deg: f64| UnitQuaternion::from_scaled_axis(axis * deg.to_radians());
    let base = CameraFromTarget::frontal(0.0, 0.0, camera.fx * 0.088 / 34.0);
    let poses = [
        ("turned 40°", turn(Vector3::z(), 40.0)),
        (
            "turned 50°, tilted 39° about x",
            turn(Vector3::z(), 50.0) * turn(Vector3::x(), 39.0),
        ),
        (
            "turned 35°, tilted 30° about y",
            turn(Vector3::z(), 35.0) * turn(Vector3::y(), 30.0),
        ),
    ];
    let scene = VisualScene {
        illumination: 0.17,
        background_reflectance: 0.64,
        blur_sigma_px: 1.1,
        noise_sigma: 7.3,
        ..VisualScene::default()
    };
    let mut config = DetectorConfig::default();
    config.decode.border_cells = 2;
    let (mut hits, mut total) = (0, 0);
    for (k, (name, rotation)) in poses.iter().enumerate() {
        let pose = base.rotated_in_target(*rotation);
        let (image, truth) = renderer
            .visual(&grid, &pose, &scene, 20 + k as u64)
            .unwrap();
        let found = detect(&image, &dict, &config);
        let (missing, wrong, worst) = scored(&found, &truth);
        let read = truth.ids.len() - missing.len();
        println!(
            "{name}: {read}/{} read, worst corner {worst:.2} px, wrong ids {wrong:?}",
            truth.ids.len()
        );
        assert!(wrong.is_empty(), "{name}: wrong ids {wrong:?}");
        // The bound for a wrong reading is a corner 3 px off.
        assert!(
            worst <= 3.0,
            "{name}: a corner {worst:.2} px from the truth"
        );
        hits += read;
        total += truth.ids.len();
    }
    // Measured when this test was written (the renders are seeded): 82 of 108 with the pieces
    // fitted by their sides, 63 of 108 without (on the bench's `board_0002`: 22 of 36 against
    // 10). The bound sits 2 tags under the measured figure, far above what the cut alone reads.
    println!("all poses: {hits}/{total}");
    assert!(hits >= 80, "{hits} of {total} read");
}

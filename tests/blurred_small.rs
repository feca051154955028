//! Small markers through a blurred lens (#14, item 2): a Kalibr AprilGrid seen by the thermal
//! preset (640 × 512) at about 2.7 px per cell, blurred by σ 1.9 px, as the bench's thermal
//! boards are. There a cell's own samples carry more of its neighbours' light than its own and
//! no threshold over them reads the code; the decoder reads such candidates by fitting every
//! code of the dictionary through a blur model (`sensing::detect::deblur`). The same scenes with
//! that reading switched off show what it adds.

use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::sensing::detect::{DetectorConfig, detect};
use artuga::simulation::render::touching::TouchingGrid as Grid;
use artuga::simulation::render::{Renderer, VisualScene};
use nalgebra::{UnitQuaternion, Vector3};

/// Tags found, wrong ids and the worst corner error (px) of one render.
fn read(
    grid: &Grid,
    pose: &CameraFromTarget,
    scene: &VisualScene,
    config: &DetectorConfig,
) -> (usize, usize, Vec<usize>, f64) {
    let renderer = Renderer::new(Camera::thermal_preset()).unwrap();
    let dict = grid.tags[0].0.dictionary().clone();
    let (image, truth) = renderer.visual(grid, pose, scene, 11).unwrap();
    let found = detect(&image, &dict, config);
    let mut worst = 0.0f64;
    let mut hits = 0;
    for (id, corners) in truth.ids.iter().zip(&truth.corners_px) {
        if let Some(d) = found.iter().find(|d| d.id == *id) {
            hits += 1;
            for (ours, truth) in d.corners.iter().zip(corners) {
                worst = worst.max((ours - truth).norm());
            }
        }
    }
    let wrong = found
        .iter()
        .map(|d| d.id)
        .filter(|id| !truth.ids.contains(id))
        .collect();
    (hits, truth.ids.len(), wrong, worst)
}

#[test]
fn a_blurred_aprilgrid_at_under_3_px_per_cell_is_read_through_its_blur() {
    // Kalibr's 6 × 6 grid of 88 mm tags (10 cells with the two-cell border) at 2.7 px per
    // cell: 27 px per tag for the preset's 686 px focal length.
    let grid = Grid::aprilgrid(6, 0.088, 0.3);
    let camera = Camera::thermal_preset();
    let z = camera.fx * 0.088 / 27.0;
    let turn =
        |axis: Vector3<f64>, deg: f64| UnitQuaternion::from_scaled_axis(axis * deg.to_radians());
    let base = CameraFromTarget::frontal(0.0, 0.0, z);
    let poses = [
        ("frontal", base),
        (
            "tilted 20° about y",
            base.rotated_in_target(turn(Vector3::y(), 20.0)),
        ),
        (
            "turned 15° in plane",
            base.rotated_in_target(turn(Vector3::z(), 15.0)),
        ),
    ];
    let scene = VisualScene {
        blur_sigma_px: 1.9,
        noise_sigma: 3.0,
        ..VisualScene::default()
    };
    let mut config = DetectorConfig::default();
    config.decode.border_cells = 2;
    let mut plain = config.clone();
    plain.decode.blur_max_cell_px = 0.0;
    let (mut with, mut without, mut total) = (0, 0, 0);
    for (name, pose) in &poses {
        let (hits, n, wrong, worst) = read(&grid, pose, &scene, &config);
        let (plain_hits, _, plain_wrong, _) = read(&grid, pose, &scene, &plain);
        println!(
            "{name}: {hits}/{n} read through the blur (worst corner {worst:.2} px, wrong ids \
             {wrong:?}), {plain_hits}/{n} by the cells' own levels"
        );
        assert!(
            wrong.is_empty() && plain_wrong.is_empty(),
            "{name}: wrong ids"
        );
        // The bound for a wrong reading is a corner 3 px off; these tags are 27 px.
        assert!(
            worst <= 3.0,
            "{name}: a corner {worst:.2} px from the truth"
        );
        with += hits;
        without += plain_hits;
        total += n;
    }
    // Measured when this test was written: 104 of 108 read through the blur (worst corner
    // 0.60 px), 1 without it (the bench's four thermal boards at 2.5-2.7 px per cell and blur
    // σ 1.1-1.95 px: 14 of 144 without, 114 with). The bound is the 0.95 for AprilGrids.
    println!("all poses: {with}/{total} through the blur, {without}/{total} without");
    assert!(
        with as f64 >= 0.95 * total as f64,
        "{with} of {total} read through the blur"
    );
    assert!(
        without * 2 < total,
        "{without} of {total} read without the blur model: the scene does not test it"
    );
}

//! Issue 15, the tilt regression: `render lidar --tilt 10` of the ArTuga kit gave no marker.
//! The cause was the scene, not the detector's side check: the render put the ground 20 mm
//! below the face centre whatever the tilt, so a tilted kit sank into the ground and the
//! lower cell of its quiet zone (and bed) was buried (0.147 m × sin 10° = 25 mm); the bright
//! outline then measured 254–259 mm against the 293 mm frame and the side check rightly
//! rejected it. `render lidar` now rests the design on the ground at its lowest corner
//! (`scan_resting`). Here, over a seeded sweep of tilt × yaw × roll × range × offset, the
//! propped kit is found in every scene and never read as a wrong id; and the old, sunk scene
//! (a marker cut by the ground, a partial occlusion) never gives a wrong id either.

mod common;

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::model::camera::CameraFromTarget;
use artuga::model::dictionary::builtin;
use artuga::sensing::lidar::{LidarConfig, LidarDetector};
use artuga::simulation::render::KitTarget;
use artuga::simulation::render::lidar::{
    KIT_FACE_HEIGHT_M, LidarModel, LidarScene, LidarTarget, looking_down, scan_resting,
    sensor_from_camera, simulate,
};
use common::uniform;
use nalgebra::{Isometry3, Point3, UnitQuaternion};
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;

fn kit(id: usize) -> Kit {
    Kit::new(&ArtugaParams {
        id,
        ..ArtugaParams::default()
    })
    .unwrap()
}

/// The pose convention of `render lidar`: --x, --y, --distance, --tilt, --yaw, --roll.
fn camera_from_kit(
    x: f64,
    y: f64,
    distance: f64,
    tilt: f64,
    yaw: f64,
    roll: f64,
) -> Isometry3<f64> {
    CameraFromTarget::frontal(x, y, distance)
        .rotated_in_target(UnitQuaternion::from_euler_angles(
            tilt.to_radians(),
            yaw.to_radians(),
            roll.to_radians(),
        ))
        .0
}

/// The ArTuga's bright outline side: 220 mm over 6 cells, plus a quiet-zone cell each side.
const OUTER_M: f64 = 0.22 * 8.0 / 6.0;

/// Whether every outer corner of the quiet zone of a kit at M_{camera,kit} = `pose` lies
/// within the model's beam elevations, a beam spacing inside the outermost.
fn in_view(model: &LidarModel, pose: &Isometry3<f64>) -> bool {
    let (top, bottom) = model
        .altitudes_deg
        .iter()
        .fold((f64::MIN, f64::MAX), |(t, b), &a| (t.max(a), b.min(a)));
    let spacing = (top - bottom) / (model.altitudes_deg.len() - 1) as f64;
    let sensor_from_kit = sensor_from_camera() * pose;
    let h = OUTER_M / 2.0;
    [(-h, -h), (-h, h), (h, -h), (h, h)].iter().all(|&(x, y)| {
        let p = sensor_from_kit * Point3::new(x, y, 0.0);
        let elevation = p.z.atan2(p.x.hypot(p.y)).to_degrees();
        elevation < top - spacing && elevation > bottom + spacing
    })
}

/// One scene's outcome: found (within half a side of the truth), the id read.
struct Outcome {
    found: bool,
    id: Option<usize>,
    reported: usize,
}

fn detect(
    detector: &LidarDetector,
    frame: &artuga::simulation::render::lidar::LidarFrame,
) -> Outcome {
    let truth = &frame.truth.markers[0];
    let centre = truth.sensor_from_marker.translation.vector;
    let found = detector.detect(&frame.cloud).unwrap();
    let near = found
        .iter()
        .find(|d| (d.centre.coords - centre).norm() < 0.11);
    Outcome {
        found: near.is_some(),
        id: near.and_then(|d| d.id),
        reported: found.len(),
    }
}

#[test]
fn tilted_kits_resting_on_the_ground_are_found_and_never_misread() {
    const SCENES: usize = 700;
    let detector = LidarDetector::new(&builtin("4x4_50").unwrap(), LidarConfig::default()).unwrap();
    let model = LidarModel::os1_64(1024);
    let mut rng = ChaCha8Rng::seed_from_u64(1510);
    // The ranges of tests/lidar.rs: 1–3 m (ids read), 3.5 and 4 m (soft decision).
    let ranges = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0];
    let mut rows = vec![(0usize, 0usize, 0usize, 0usize); ranges.len()];
    let mut failures = Vec::new();
    let kits: Vec<(usize, Kit)> = (0..50).step_by(7).map(|id| (id, kit(id))).collect();
    let mut out_of_view = 0;
    for scene in 0..SCENES {
        let r = scene % ranges.len();
        let distance = ranges[r];
        let (id, kit) = &kits[scene % kits.len()];
        let target = KitTarget::new(kit);
        let half = [kit.stack.bed_mm.0 / 2000.0, kit.stack.bed_mm.1 / 2000.0];
        // Tilt 0–30° about the marker's x, yaw ±30° about its y (together up to 41° off
        // the line of sight), any turn in its plane, up to 25 cm off the nadir.
        // Drawn again while the quiet zone's outer corners are not all within the beams'
        // fan (less a beam's spacing): at 1 m an offset of 25 cm across the fan puts its edge
        // at 20°, the OS1-64's last beams, and a marker cut by the field of view is not one
        // the detector should report.
        let (tilt, yaw, roll, x, y, pose) = loop {
            let tilt = uniform(&mut rng, 0.0, 30.0);
            let yaw = uniform(&mut rng, -30.0, 30.0);
            let roll = uniform(&mut rng, 0.0, 360.0);
            let (x, y) = (
                uniform(&mut rng, -0.25, 0.25),
                uniform(&mut rng, -0.25, 0.25),
            );
            let pose = camera_from_kit(x, y, distance, tilt, yaw, roll);
            if in_view(&model, &pose) {
                break (tilt, yaw, roll, x, y, pose);
            }
            out_of_view += 1;
        };
        let (frame, _) = scan_resting(
            &model,
            &target,
            (half, KIT_FACE_HEIGHT_M),
            &pose,
            0.3,
            1000 + scene as u64,
        )
        .unwrap();
        let o = detect(&detector, &frame);
        let row = &mut rows[r];
        row.0 += 1;
        row.1 += usize::from(o.found);
        row.2 += usize::from(o.id == Some(*id));
        let wrong = o.id.is_some_and(|i| i != *id);
        row.3 += usize::from(wrong);
        if !o.found || wrong || o.reported != 1 {
            failures.push(format!(
                "scene {scene}: id {id} at {distance} m, tilt {tilt}°, yaw {yaw}°, roll {roll}°, ({x}, {y}): found {}, read {:?}, {} reported",
                o.found, o.id, o.reported
            ));
        }
    }
    println!("{SCENES} scenes ({out_of_view} poses drawn again: the marker left the beams' fan)");
    println!("range m | scenes | found | id read | wrong id");
    for (r, row) in ranges.iter().zip(&rows) {
        println!("{r} | {} | {} | {} | {}", row.0, row.1, row.2, row.3);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Ids up to 2 m: the flat kit's are all read there (tests/lidar.rs); tilted up to 41°
    // the rows thin out by up to 1/cos 41° = 1.3, still under a cell at 2 m.
    for (r, row) in ranges.iter().zip(&rows).take(3) {
        assert_eq!(row.2, row.0, "every id read at {r} m");
    }
}

/// The scene the render made before: the ground through the face centre's height less the
/// kit's depth whatever the tilt, so the low side of a tilted kit is buried. Whatever the
/// detector makes of a marker cut short, it must not read a wrong id.
#[test]
fn a_kit_cut_by_the_ground_is_never_misread() {
    let detector = LidarDetector::new(&builtin("4x4_50").unwrap(), LidarConfig::default()).unwrap();
    let model = LidarModel::os1_64(1024);
    let mut rng = ChaCha8Rng::seed_from_u64(1511);
    let (mut scenes, mut found, mut read, mut wrong) = (0, 0, 0, Vec::new());
    for scene in 0..120usize {
        let id = (scene * 7) % 50;
        let kit = kit(id);
        let target = KitTarget::new(&kit);
        let half = [kit.stack.bed_mm.0 / 2000.0, kit.stack.bed_mm.1 / 2000.0];
        let distance = [1.0, 2.0, 3.0][scene % 3];
        let tilt = uniform(&mut rng, 8.0, 40.0);
        let roll = uniform(&mut rng, 0.0, 360.0);
        let pose = camera_from_kit(0.0, 0.0, distance, tilt, 0.0, roll);
        let world_from_sensor = looking_down(0.0, 0.0, KIT_FACE_HEIGHT_M + distance);
        let scene_ = LidarScene {
            targets: vec![LidarTarget {
                target: &target,
                world_from_target: world_from_sensor * sensor_from_camera() * pose,
                half_extent_m: half,
                depth_m: KIT_FACE_HEIGHT_M,
                slab_albedo: 0.1,
                white_is_retroreflective: false,
            }],
            occluders: vec![],
            ground_albedo: Some(0.3),
        };
        let frame = simulate(&model, &scene_, &world_from_sensor, 2000 + scene as u64).unwrap();
        let o = detect(&detector, &frame);
        scenes += 1;
        found += usize::from(o.found);
        read += usize::from(o.id == Some(id));
        if o.id.is_some_and(|i| i != id) {
            wrong.push(format!(
                "scene {scene}: id {id} read {:?} at {distance} m tilt {tilt:.1}°",
                o.id
            ));
        }
    }
    println!(
        "sunk kits: {scenes} scenes, found {found}, read {read}, wrong {}",
        wrong.len()
    );
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

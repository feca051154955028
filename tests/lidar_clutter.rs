//! Issue 15, item 2: the LiDAR detector among retroreflective clutter. Simulated TriOPS scans
//! (`render::lidar`, Ouster OS1-64 1024 × 10, noise, halo) of the as-built ArTuga on the ground
//! below the sensor, with one to three distractors at 3–10 m range beside it: a road-sign disc,
//! a strip of tape, a tape-covered square of the wrong size, a tape frame of the wrong size
//! (the quiet zone's shape, another side) and a person in a hi-vis vest. The marker must be
//! found and read, and no distractor reported, over a seeded sweep of 1 000 scenes.

mod common;

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::model::dictionary::builtin;
use artuga::model::target::{Surface, Target};
use artuga::sensing::lidar::{LidarConfig, LidarDetector};
use artuga::simulation::render::KitTarget;
use artuga::simulation::render::lidar::{
    KIT_FACE_HEIGHT_M, LidarModel, LidarScene, LidarTarget, artuga_on_ground, looking_down,
    simulate,
};
use common::uniform;
use nalgebra::{Isometry3, Matrix3, Point2, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// The ArTuga's bright outline side: 220 mm over 6 cells, plus a quiet-zone cell each side.
const OUTER_M: f64 = 0.22 * 8.0 / 6.0;

/// A retroreflective distractor on its plate (the plate, where `surface` is `None`, is the
/// target's diffuse slab).
#[derive(Debug, Clone, Copy)]
enum Distractor {
    /// A road sign: a tape disc of this radius on a square plate.
    Disc { radius_m: f64 },
    /// A strip of tape.
    Strip {
        half_width_m: f64,
        half_length_m: f64,
    },
    /// A square wholly covered with tape.
    Square { half_m: f64 },
    /// A tape frame (the marker's quiet-zone shape) of another side, one of its cells wide.
    Frame { half_m: f64, width_m: f64 },
    /// A hi-vis vest on a torso 0.5 × 0.7 m: fluorescent fabric with two 5 cm tape hoops round
    /// the belly and two braces over the shoulders.
    Vest,
}

impl Distractor {
    fn half_extent(&self) -> [f64; 2] {
        match *self {
            Distractor::Disc { radius_m } => [radius_m, radius_m],
            Distractor::Strip {
                half_width_m,
                half_length_m,
            } => [half_length_m, half_width_m],
            Distractor::Square { half_m } | Distractor::Frame { half_m, .. } => [half_m, half_m],
            Distractor::Vest => [0.25, 0.35],
        }
    }

    fn name(&self) -> &'static str {
        match self {
            Distractor::Disc { .. } => "disc",
            Distractor::Strip { .. } => "strip",
            Distractor::Square { .. } => "square",
            Distractor::Frame { .. } => "frame",
            Distractor::Vest => "vest",
        }
    }
}

impl Target for Distractor {
    fn surface(&self, x: f64, y: f64) -> Option<Surface> {
        let tape = match *self {
            Distractor::Disc { radius_m } => x.hypot(y) <= radius_m,
            Distractor::Strip {
                half_width_m,
                half_length_m,
            } => x.abs() <= half_length_m && y.abs() <= half_width_m,
            Distractor::Square { half_m } => x.abs() <= half_m && y.abs() <= half_m,
            Distractor::Frame { half_m, width_m } => {
                let m = x.abs().max(y.abs());
                m <= half_m && m >= half_m - width_m
            }
            Distractor::Vest => {
                let hoop = |c: f64| (y - c).abs() <= 0.025;
                let brace = |c: f64| (x - c).abs() <= 0.025 && y >= 0.0;
                if hoop(-0.2) || hoop(-0.05) || brace(-0.12) || brace(0.12) {
                    true
                } else {
                    // Fluorescent yellow fabric: a bright diffuse surface.
                    return Some(Surface::Grey(0.8));
                }
            }
        };
        tape.then_some(Surface::Tape)
    }

    fn ids(&self) -> Vec<usize> {
        Vec::new()
    }

    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        Vec::new()
    }
}

/// A side factor away from the marker's: 0.4–0.75 or 1.35–2.5 of it.
fn wrong_size(rng: &mut ChaCha8Rng) -> f64 {
    if rng.next_u64().is_multiple_of(2) {
        uniform(rng, 0.4, 0.75)
    } else {
        uniform(rng, 1.35, 2.5)
    }
}

fn random_distractor(rng: &mut ChaCha8Rng) -> Distractor {
    match rng.next_u64() % 5 {
        // Sign discs of 20–80 cm, the marker's outline (29 cm) among them.
        0 => Distractor::Disc {
            radius_m: uniform(rng, 0.1, 0.4),
        },
        1 => Distractor::Strip {
            half_width_m: uniform(rng, 0.0125, 0.05),
            half_length_m: uniform(rng, 0.15, 0.75),
        },
        2 => Distractor::Square {
            half_m: 0.5 * OUTER_M * wrong_size(rng),
        },
        3 => {
            let f = wrong_size(rng);
            Distractor::Frame {
                half_m: 0.5 * OUTER_M * f,
                width_m: OUTER_M / 8.0 * f,
            }
        }
        _ => Distractor::Vest,
    }
}

/// M_{world,target} of a distractor at `range_m` from the sensor (at height `altitude_m`
/// above the world origin), beside the marker along the sweep (world ±y), either standing
/// facing the sensor (signs on posts, people) or lying on the ground (tape on the floor).
fn placement(
    rng: &mut ChaCha8Rng,
    d: &Distractor,
    altitude_m: f64,
    range_m: f64,
) -> Isometry3<f64> {
    let standing = matches!(d, Distractor::Vest) || rng.next_u64().is_multiple_of(2);
    let centre_z = if standing {
        if matches!(d, Distractor::Vest) {
            1.2
        } else {
            uniform(rng, 0.5, 2.0)
        }
    } else {
        0.005
    };
    let dz = altitude_m - centre_z;
    let horizontal = (range_m * range_m - dz * dz).max(1.0).sqrt();
    let side = if rng.next_u64().is_multiple_of(2) {
        1.0
    } else {
        -1.0
    };
    // The beams fan ±21° along world x: keep the distractor within half of it.
    let x = uniform(rng, -0.2, 0.2) * horizontal;
    let y = side * (horizontal * horizontal - x * x).max(0.0).sqrt();
    let spin = uniform(rng, 0.0, std::f64::consts::TAU);
    let rotation = if standing {
        // Face (target z) horizontal towards the sensor, target y up, then a turn in-plane.
        let z = Vector3::new(-x, -y, 0.0).normalize();
        let xa = Vector3::z().cross(&z).normalize();
        let ya = z.cross(&xa);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[xa, ya, z]));
        let turn = if matches!(d, Distractor::Vest) {
            0.0
        } else {
            spin
        };
        UnitQuaternion::from_rotation_matrix(&r)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn)
    } else {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spin)
    };
    Isometry3::from_parts(Translation3::new(x, y, centre_z), rotation)
}

#[test]
fn the_marker_is_read_and_no_distractor_reported_over_1000_scenes() {
    const SCENES: u64 = 1000;
    let dictionary = builtin("4x4_50").unwrap();
    let detector = LidarDetector::new(&dictionary, LidarConfig::default()).unwrap();
    let model = LidarModel::os1_64(1024);
    // Seed 15; ARTUGA_CLUTTER_SEED runs another sweep (seeds 16 and 17 also gave 0 reported).
    let seed = std::env::var("ARTUGA_CLUTTER_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(15u64);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut found, mut read, mut distractors_placed) = (0, 0, 0);
    let mut reported: Vec<String> = Vec::new();
    let mut missed: Vec<String> = Vec::new();
    let mut kinds = std::collections::BTreeMap::<&str, usize>::new();
    let kits: Vec<Kit> = (0..50)
        .step_by(7)
        .map(|id| {
            Kit::new(&ArtugaParams {
                id,
                ..ArtugaParams::default()
            })
            .unwrap()
        })
        .collect();
    for scene_index in 0..SCENES {
        let kit = &kits[scene_index as usize % kits.len()];
        let kit_target = KitTarget::new(kit);
        let bed = (kit.stack.bed_mm.0 / 1000.0, kit.stack.bed_mm.1 / 1000.0);
        // The marker where it is read (tests/lidar.rs: every id read up to 3 m).
        let altitude = uniform(&mut rng, 1.5, 2.5);
        let (mx, my) = (uniform(&mut rng, -0.3, 0.3), uniform(&mut rng, -0.3, 0.3));
        let yaw = uniform(&mut rng, 0.0, std::f64::consts::TAU);
        let count = 1 + (rng.next_u64() % 3) as usize;
        let chosen: Vec<Distractor> = (0..count).map(|_| random_distractor(&mut rng)).collect();
        let poses: Vec<Isometry3<f64>> = chosen
            .iter()
            .map(|d| {
                let range = uniform(&mut rng, 3.0, 10.0);
                placement(&mut rng, d, altitude, range)
            })
            .collect();
        let mut targets = vec![artuga_on_ground(
            &kit_target,
            bed,
            KIT_FACE_HEIGHT_M,
            mx,
            my,
            yaw,
        )];
        for (d, pose) in chosen.iter().zip(&poses) {
            *kinds.entry(d.name()).or_default() += 1;
            targets.push(LidarTarget {
                target: d,
                world_from_target: *pose,
                half_extent_m: d.half_extent(),
                depth_m: 0.01,
                slab_albedo: 0.2,
                white_is_retroreflective: false,
            });
        }
        distractors_placed += count;
        let scene = LidarScene {
            targets,
            occluders: vec![],
            ground_albedo: Some(0.3),
        };
        let frame = simulate(
            &model,
            &scene,
            &looking_down(0.0, 0.0, altitude),
            seed.wrapping_mul(1_000_003) ^ scene_index,
        )
        .unwrap();
        let truth = &frame.truth.markers[0];
        let centre = truth.sensor_from_marker.translation.vector;
        let detections = detector.detect(&frame.cloud).unwrap();
        let mut marker_seen = false;
        for d in &detections {
            // Half a side from the truth: the marker (its centre errors are millimetres).
            if (d.centre.coords - centre).norm() < 0.11 {
                marker_seen = true;
                found += 1;
                read += usize::from(d.id == Some(truth.id));
            } else {
                reported.push(format!(
                    "scene {scene_index}: {:?} at {:?} (id {:?}) among {chosen:?}",
                    d.evidence, d.centre, d.id
                ));
            }
        }
        if !marker_seen {
            missed.push(format!(
                "scene {scene_index}: altitude {altitude:.2} m, distractors {chosen:?}"
            ));
        }
    }
    println!(
        "{SCENES} scenes, {distractors_placed} distractors {kinds:?}: marker found {found}, read {read}, distractors reported {}",
        reported.len()
    );
    assert!(distractors_placed >= 1000);
    assert!(reported.is_empty(), "{}", reported.join("\n"));
    assert!(missed.is_empty(), "{}", missed.join("\n"));
    assert_eq!(read, SCENES as usize, "every id read at 1.5–2.5 m");
}

//! The README's table of the LiDAR detector per sensor model: detection and id rates by range
//! of the as-built ArTuga kit lying flat below each `render lidar --sensor` model (looking
//! down), over seeded random poses (up to 15 cm off the nadir, any turn in the plane) with
//! the kit wholly in the field of view, and the last range at which at least half the ids
//! are read.
//!
//! `cargo run --release --example lidar_sensor_table [POSES] [--sensor]` (default 20 poses per
//! cell). With `--sensor` the detector is given each scan's model (`lidar detect --sensor`),
//! and the smallest share of the model's expected returns a found marker held is printed per
//! sensor on stderr.

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::model::camera::CameraFromTarget;
use artuga::model::dictionary::builtin;
use artuga::sensing::lidar::{LidarConfig, LidarDetector};
use artuga::simulation::render::KitTarget;
use artuga::simulation::render::lidar::{KIT_FACE_HEIGHT_M, scan_resting, sensor_from_camera};
use artuga::simulation::render::lidar_sensors::{NAMES, sensor};
use nalgebra::{Point3, UnitQuaternion};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

const RANGES: [f64; 8] = [1.0, 1.5, 2.0, 3.0, 4.0, 5.5, 7.0, 10.0];

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn main() {
    let poses: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let with_sensor = std::env::args().any(|a| a == "--sensor");
    let kits: Vec<(usize, Kit)> = (0..50)
        .step_by(7)
        .map(|id| {
            (
                id,
                Kit::new(&ArtugaParams {
                    id,
                    ..ArtugaParams::default()
                })
                .unwrap(),
            )
        })
        .collect();
    print!("| sensor |");
    for r in RANGES {
        print!(" {r} m |");
    }
    println!(" id read to |");
    print!("|---|");
    for _ in RANGES {
        print!("---|");
    }
    println!("---|");
    let mut wrong_total = 0;
    for name in NAMES {
        let model = sensor(name, 1024).unwrap();
        let config = LidarConfig {
            sensor: with_sensor.then(|| model.clone()),
            ..LidarConfig::default()
        };
        let detector = LidarDetector::new(&builtin("4x4_50").unwrap(), config).unwrap();
        let mut least_share = f64::INFINITY;
        let mut rng = ChaCha8Rng::seed_from_u64(1515);
        let margin = model.beam_spacing_deg().max(1.0);
        let h = 0.22 * 8.0 / 6.0 / 2.0;
        let mut cells = Vec::new();
        let mut readable_to = None;
        for (ri, &range) in RANGES.iter().enumerate() {
            let (mut seen, mut found, mut read, mut wrong) = (0, 0, 0, 0);
            for k in 0..poses {
                let (id, kit) = &kits[k % kits.len()];
                let target = KitTarget::new(kit);
                let half = [kit.stack.bed_mm.0 / 2000.0, kit.stack.bed_mm.1 / 2000.0];
                let mut tries = 0;
                let pose = loop {
                    let (x, y) = (
                        uniform(&mut rng, -0.15, 0.15),
                        uniform(&mut rng, -0.15, 0.15),
                    );
                    let roll = uniform(&mut rng, 0.0, 360.0);
                    let scale = 0.5f64.powi(tries / 4);
                    let pose = CameraFromTarget::frontal(x * scale, y * scale, range)
                        .rotated_in_target(UnitQuaternion::from_euler_angles(
                            0.0,
                            0.0,
                            roll.to_radians(),
                        ))
                        .0;
                    let inside = [(-h, -h), (-h, h), (h, -h), (h, h)].iter().all(|&(a, b)| {
                        model.in_view(
                            &(sensor_from_camera() * pose * Point3::new(a, b, 0.0)),
                            margin,
                        )
                    });
                    tries += 1;
                    if inside || tries > 40 {
                        break inside.then_some(pose);
                    }
                };
                let Some(pose) = pose else { continue };
                seen += 1;
                let seed = 7919 * ri as u64 + k as u64;
                let (frame, _) =
                    scan_resting(&model, &target, (half, KIT_FACE_HEIGHT_M), &pose, 0.3, seed)
                        .unwrap();
                let centre = frame.truth.markers[0].centre_m();
                let found_here = detector.detect(&frame.cloud).unwrap();
                if let Some(d) = found_here
                    .iter()
                    .find(|d| (d.centre - centre).norm() < 0.11)
                {
                    found += 1;
                    if let Some(e) = d.evidence.sensor {
                        least_share = least_share
                            .min(d.evidence.returns as f64 / e.expected_returns.max(1) as f64);
                    }
                    read += usize::from(d.id == Some(*id));
                    wrong += usize::from(d.id.is_some_and(|i| i != *id));
                    if d.id.is_some_and(|i| i != *id) {
                        eprintln!(
                            "wrong id: {name} at {range} m, id {id} read as {:?} (hamming {:?})",
                            d.id, d.hamming
                        );
                    }
                }
            }
            wrong_total += wrong;
            if seen > 0 && 2 * read >= seen {
                readable_to = Some(range);
            }
            cells.push(if seen == 0 {
                "out of view".to_string()
            } else {
                let pct = |n: usize| (100.0 * n as f64 / seen as f64).round();
                let w = if wrong > 0 {
                    format!(", {wrong} wrong")
                } else {
                    String::new()
                };
                format!("{:.0} / {:.0}{w}", pct(found), pct(read))
            });
        }
        if with_sensor {
            eprintln!("{name}: least share of the expected returns held {least_share:.3}");
        }
        print!("| {} |", model.name);
        for c in &cells {
            print!(" {c} |");
        }
        println!(
            " {} |",
            readable_to.map_or("-".to_string(), |r| format!("{r} m"))
        );
    }
    println!(
        "\nfound % / id read % per range ({poses} poses a cell); wrong ids in all: {wrong_total}"
    );
}

//! A seeded fuzzer for the LiDAR detector: `LidarDetector::detect` must return detections or
//! an error for any cloud, never panic. The readers' fuzzer (`fuzz_cloud.rs`) covers the bytes;
//! this one covers the geometry the detector sees.
//!
//! `cargo run --release --example fuzz_lidar -- SECONDS [SEED]`
//!
//! Starting clouds: simulated OS1-64 512-column scans of the ArTuga at 1–6 m (organised, with
//! no-return points), a uniformly bright panel and bare ground. Each iteration takes one,
//! applies 1–4 mutations — intensities scaled, zeroed, saturated or randomised; blocks of
//! points moved, collapsed onto one point, onto one line or one plane; bright points scattered
//! or stacked; coordinates scaled to 1e-6 or 1e6 m; returns turned into no-returns; the cloud
//! cropped to a few points or made unorganised — and runs the detector, default settings, a
//! fixed `min_intensity`, and with the OS1-64 and Avia sensor models, under `catch_unwind`. Prints iterations, detections and errors, and
//! exits 1 after a panic (its seed and iteration are printed to replay it).

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::formats::cloud::{CloudPoint, PointCloud};
use artuga::model::dictionary::builtin;
use artuga::sensing::lidar::{LidarConfig, LidarDetector};
use artuga::simulation::render::lidar::{LidarModel, kit_scan_down};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

fn corpus() -> Vec<PointCloud> {
    let kit = Kit::new(&ArtugaParams::default()).expect("the default kit builds");
    let mut out = Vec::new();
    for (k, altitude) in [1.0, 2.0, 3.5, 6.0].into_iter().enumerate() {
        let placement = (0.05, -0.1, 0.4 * k as f64);
        let frame = kit_scan_down(
            &kit,
            &LidarModel::os1_64(512),
            altitude,
            placement,
            k as u64,
        )
        .expect("the scene simulates");
        out.push(frame.cloud);
    }
    // A bright panel (every return saturated) and bare ground.
    let mut panel = out[0].clone();
    for p in panel.points.iter_mut().filter(|p| p.is_return()) {
        p.intensity = 6000.0;
    }
    out.push(panel);
    let mut ground = out[1].clone();
    for p in ground.points.iter_mut().filter(|p| p.is_return()) {
        p.intensity = 300.0;
    }
    out.push(ground);
    out
}

fn mutate(rng: &mut ChaCha8Rng, cloud: &mut PointCloud) {
    let n = cloud.points.len();
    if n == 0 {
        return;
    }
    let pick = |rng: &mut ChaCha8Rng| rng.next_u32() as usize % n;
    let block = |rng: &mut ChaCha8Rng| {
        let a = pick(rng);
        let len = 1 + rng.next_u32() as usize % 2000;
        a..(a + len).min(n)
    };
    match rng.next_u32() % 12 {
        0 => {
            let s = [0.0, 1e-3, 0.5, 2.0, 1e6][rng.next_u32() as usize % 5];
            cloud.points.iter_mut().for_each(|p| p.intensity *= s);
        }
        1 => {
            for i in block(rng) {
                cloud.points[i].intensity = (uniform(rng) * 7000.0) as f32;
            }
        }
        2 => {
            let (d, r) = (uniform(rng) - 0.5, block(rng));
            for i in r {
                cloud.points[i].position[2] += d as f32;
            }
        }
        3 => {
            // Collapse a block onto one point.
            let r = block(rng);
            let at = cloud.points[r.start].position;
            for i in r {
                if cloud.points[i].is_return() {
                    cloud.points[i].position = at;
                    cloud.points[i].intensity = 6000.0;
                }
            }
        }
        4 => {
            // Onto one line.
            let r = block(rng);
            for (k, i) in r.enumerate() {
                if cloud.points[i].is_return() {
                    cloud.points[i].position = [0.001 * k as f32, 0.0, 1.0];
                    cloud.points[i].intensity = 6000.0;
                }
            }
        }
        5 => {
            // Bright points scattered in a cube around the nadir.
            for i in block(rng) {
                let q = [uniform(rng) - 0.5, uniform(rng) - 0.5, -1.0 - uniform(rng)];
                cloud.points[i] = CloudPoint {
                    position: q.map(|v| v as f32),
                    intensity: 6000.0,
                    ..cloud.points[i]
                };
            }
        }
        6 => {
            let s = [1e-6f32, 1e-3, 10.0, 1e6][rng.next_u32() as usize % 4];
            for p in cloud.points.iter_mut().filter(|p| p.is_return()) {
                p.position = p.position.map(|v| v * s);
            }
        }
        7 => {
            for i in block(rng) {
                cloud.points[i] = CloudPoint::no_return(cloud.points[i].ring);
            }
        }
        8 => {
            // A few points only, unorganised.
            let keep: Vec<CloudPoint> = cloud
                .points
                .iter()
                .filter(|p| p.is_return())
                .take(1 + rng.next_u32() as usize % 40)
                .copied()
                .collect();
            *cloud = PointCloud::unorganised(keep, cloud.fields);
        }
        9 => {
            let keep: Vec<CloudPoint> = cloud
                .points
                .iter()
                .filter(|p| p.is_return())
                .copied()
                .collect();
            *cloud = PointCloud::unorganised(keep, cloud.fields);
        }
        10 => {
            // Bright points on one plane through the sensor's origin (grazing rays).
            for i in block(rng) {
                let (a, b) = (uniform(rng) * 4.0 - 2.0, uniform(rng) * 4.0 - 2.0);
                cloud.points[i].position = [a as f32, b as f32, 0.0];
                cloud.points[i].intensity = 6000.0;
            }
        }
        _ => {
            let i = pick(rng);
            cloud.points[i].intensity = f32::MAX;
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: fuzz_lidar SECONDS [SEED]";
    let seconds: u64 = args.get(1).and_then(|s| s.parse().ok()).expect(usage);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let corpus = corpus();
    let dictionary = builtin("4x4_50").expect("4x4_50 is built in");
    let detectors = [
        LidarDetector::new(&dictionary, LidarConfig::default()).expect("default settings"),
        LidarDetector::new(
            &dictionary,
            LidarConfig {
                min_intensity: Some(1000.0),
                ..LidarConfig::default()
            },
        )
        .expect("valid settings"),
        // With a sensor model (`--sensor`): its rays are cast at every candidate.
        LidarDetector::new(
            &dictionary,
            LidarConfig {
                sensor: artuga::model::lidar_sensors::sensor("os1-64", 512),
                ..LidarConfig::default()
            },
        )
        .expect("valid settings"),
        LidarDetector::new(
            &dictionary,
            LidarConfig {
                sensor: artuga::model::lidar_sensors::sensor("avia", 512),
                ..LidarConfig::default()
            },
        )
        .expect("valid settings"),
    ];
    std::panic::set_hook(Box::new(|_| {}));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let start = Instant::now();
    let (mut iterations, mut detections, mut errors) = (0u64, 0u64, 0u64);
    while start.elapsed() < Duration::from_secs(seconds) {
        let mut cloud = corpus[rng.next_u32() as usize % corpus.len()].clone();
        for _ in 0..1 + rng.next_u32() % 4 {
            mutate(&mut rng, &mut cloud);
        }
        let detector = &detectors[rng.next_u32() as usize % detectors.len()];
        match catch_unwind(AssertUnwindSafe(|| detector.detect(&cloud))) {
            Ok(Ok(found)) => detections += found.len() as u64,
            Ok(Err(_)) => errors += 1,
            Err(_) => {
                println!("PANIC at iteration {iterations} (seed {seed})");
                std::process::exit(1);
            }
        }
        iterations += 1;
    }
    println!(
        "{iterations} clouds in {seconds} s: {detections} detections, {errors} errors, 0 panics"
    );
}

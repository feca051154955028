//! The LiDAR detector, single-threaded, on full frames. Target (issues 7 and 15): ≥ 200
//! frames/s, i.e. ≤ 5 ms per frame.
//! - Simulated: an Ouster OS1-64 1024 × 10 frame (64 × 1024 = 65 536 points) with one ArTuga
//!   (22 cm, 4x4_50) on the ground below the sensor, 1–3 m.
//! - Real: the two 113 k-point 64-ring factory scans of `../shared/realdata/pjlab_lidar/`
//!   (or `$ARTUGA_REALDATA/pjlab_lidar/`), which hold no marker, at the default 22 cm and at
//!   10 cm (the smallest side the real-negative test covers, with the most candidates). Where
//!   the real data are absent the bench says so in one loud line and runs the simulated
//!   frames only.
//! - The same frames with `--sensor` (`LidarConfig::sensor`: the OS1-64 for the simulated
//!   frames, and for the real ones too, whose 64-ring head is none of the catalogue's): the
//!   cost of casting the model's rays at each candidate.

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::model::dictionary::builtin;
use artuga::sensing::lidar::{LidarConfig, LidarDetector};
use artuga::simulation::render::lidar::{LidarModel, kit_scan_down};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::PathBuf;

fn simulated(c: &mut Criterion) {
    let kit = Kit::new(&ArtugaParams {
        id: 7,
        ..ArtugaParams::default()
    })
    .unwrap();
    let detector = LidarDetector::new(&builtin("4x4_50").unwrap(), LidarConfig::default()).unwrap();
    let mut group = c.benchmark_group("lidar_detect");
    // The marker on the ground below the sensor (TriOPS looking down), the rest of the frame
    // ground (half the sweep) and sky (no returns); 1 m, 2 m and 3 m above it.
    for altitude in [1.0, 2.0, 3.0] {
        let frame = kit_scan_down(
            &kit,
            &LidarModel::os1_64(1024),
            altitude,
            (0.1, -0.05, 0.3),
            1,
        )
        .unwrap();
        assert_eq!(frame.cloud.points.len(), 65_536);
        let found = detector.detect(&frame.cloud).unwrap();
        assert_eq!(
            found.len(),
            1,
            "the bench frame must hold one detectable marker"
        );
        group.bench_function(format!("os1_64_1024_marker_at_{altitude}m"), |b| {
            b.iter(|| black_box(detector.detect(black_box(&frame.cloud)).unwrap()))
        });
        let with_sensor = with_os1_64(LidarConfig::default());
        let found = with_sensor.detect(&frame.cloud).unwrap();
        assert_eq!(found.len(), 1, "found with the sensor model too");
        group.bench_function(format!("os1_64_1024_marker_at_{altitude}m_sensor"), |b| {
            b.iter(|| black_box(with_sensor.detect(black_box(&frame.cloud)).unwrap()))
        });
    }
    group.finish();
}

/// A 4x4_50 detector with `config` and the OS1-64 model (`--sensor os1-64`).
fn with_os1_64(config: LidarConfig) -> LidarDetector {
    let sensor = artuga::model::lidar_sensors::sensor("os1-64", 1024);
    LidarDetector::new(
        &builtin("4x4_50").unwrap(),
        LidarConfig { sensor, ..config },
    )
    .unwrap()
}

/// The real-data folder, as `tests/realdata.rs` finds it.
fn realdata() -> Option<PathBuf> {
    let dir = std::env::var_os("ARTUGA_REALDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/realdata"));
    if dir.join("pjlab_lidar").is_dir() {
        return Some(dir);
    }
    eprintln!(
        "REAL DATA ABSENT: the real-frame LiDAR benches did NOT run: no {} (set ARTUGA_REALDATA or put ../shared/realdata beside the repo)",
        dir.join("pjlab_lidar").display()
    );
    None
}

fn real(c: &mut Criterion) {
    let Some(dir) = realdata() else {
        return;
    };
    let mut group = c.benchmark_group("lidar_detect_real");
    for name in ["factory_1", "factory_10"] {
        let cloud =
            artuga::formats::cloud::read(&dir.join("pjlab_lidar").join(format!("{name}.pcd")))
                .unwrap();
        assert!(cloud.points.len() > 100_000, "a full 64-ring frame");
        for side_m in [0.22, 0.1] {
            let config = LidarConfig {
                side_m,
                ..LidarConfig::default()
            };
            let detector = LidarDetector::new(&builtin("4x4_50").unwrap(), config).unwrap();
            assert!(
                detector.detect(&cloud).unwrap().is_empty(),
                "{name} holds no marker"
            );
            group.bench_function(format!("{name}_113k_side_{side_m}m"), |b| {
                b.iter(|| black_box(detector.detect(black_box(&cloud)).unwrap()))
            });
            let with_sensor = with_os1_64(LidarConfig {
                side_m,
                ..LidarConfig::default()
            });
            assert!(with_sensor.detect(&cloud).unwrap().is_empty());
            group.bench_function(format!("{name}_113k_side_{side_m}m_sensor"), |b| {
                b.iter(|| black_box(with_sensor.detect(black_box(&cloud)).unwrap()))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, simulated, real);
criterion_main!(benches);

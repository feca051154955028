//! The LiDAR detector on a simulated Ouster OS1-64 1024 × 10 frame (64 × 1024 = 65 536 points)
//! with one ArTuga (22 cm, 4x4_50) in view, single-threaded. Target (issue 7): ≥ 200 frames/s,
//! i.e. ≤ 5 ms per frame.

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::model::dictionary::builtin;
use artuga::sensing::lidar::{LidarConfig, LidarDetector};
use artuga::simulation::render::lidar::{LidarModel, kit_scan_down};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn frames(c: &mut Criterion) {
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
    }
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);

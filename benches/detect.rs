//! Criterion bench of the detector, whole and per stage, on rendered frames of the paper's two
//! cameras: `cargo bench --bench detect` (about a minute on 2 cores).
//!
//! Each camera has two frames, rendered once at start: a 22 cm 4x4_50 marker at 3 m, tilted 30°,
//! with blur σ 1 px and noise σ 4 on a cluttered background (60 shapes), and the same marker on a
//! uniform background (`whole_uniform`, detection as a whole only). `whole` times [`detect`] on
//! the cluttered frame; each stage (`threshold`, `quads`, `decode`, `refine`, `reconcile`) is the time the
//! same pipeline's [`Trace`] records for it, summed over criterion's iterations (`iter_custom`),
//! so there is no second copy of the pipeline. The comparison with OpenCV is
//! `benches/compare_opencv.py`.

use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::builtin;
use artuga::model::marker::Marker;
use artuga::sensing::detect::{DetectorConfig, Trace, detect, detect_traced};
use artuga::simulation::render::Renderer;
use artuga::simulation::render::visual::VisualScene;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::UnitQuaternion;
use std::hint::black_box;
use std::time::Duration;

const STAGES: [&str; 5] = ["threshold", "quads", "decode", "refine", "reconcile"];

fn frame(camera: Camera, clutter: u32) -> artuga::model::image::Gray8 {
    let marker = Marker::new(builtin("4x4_50").expect("built-in"), 7, 220.0, 1, 1).expect("marker");
    let pose = CameraFromTarget::frontal(0.3, -0.2, 3.0).rotated_in_target(
        UnitQuaternion::from_euler_angles(30f64.to_radians(), 10f64.to_radians(), 0.4),
    );
    let scene = VisualScene {
        clutter,
        blur_sigma_px: 1.0,
        noise_sigma: 4.0,
        ..VisualScene::default()
    };
    let (image, truth) = Renderer::new(camera)
        .expect("preset")
        .visual(&marker, &pose, &scene, 11)
        .expect("render");
    assert!(truth.visible[0], "the bench marker is in view");
    image
}

fn bench(c: &mut Criterion) {
    let dictionary = builtin("4x4_50").expect("built-in");
    let config = DetectorConfig::default();
    for (name, camera) in [
        ("visual_1440x1080", Camera::visual_preset()),
        ("thermal_640x512", Camera::thermal_preset()),
    ] {
        let image = frame(camera, 60);
        let uniform = frame(camera, 0);
        for frame in [&image, &uniform] {
            let found = detect(frame, &dictionary, &config);
            assert_eq!(
                found.iter().map(|d| d.id).collect::<Vec<_>>(),
                vec![7],
                "{name}: the bench frame is detected"
            );
        }
        let mut group = c.benchmark_group(name);
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(2));
        group.bench_function("whole", |b| {
            b.iter(|| detect(black_box(&image), &dictionary, &config))
        });
        group.bench_function("whole_uniform", |b| {
            b.iter(|| detect(black_box(&uniform), &dictionary, &config))
        });
        for stage in STAGES {
            group.bench_function(stage, |b| {
                b.iter_custom(|iters| {
                    let mut total = 0.0;
                    for _ in 0..iters {
                        let mut trace = Trace::default();
                        black_box(detect_traced(
                            black_box(image.view()),
                            &dictionary,
                            &config,
                            Some(&mut trace),
                        ));
                        total += trace
                            .stages
                            .iter()
                            .filter(|(n, _)| *n == stage)
                            .map(|(_, ms)| ms)
                            .sum::<f64>();
                    }
                    Duration::from_secs_f64(total / 1e3)
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

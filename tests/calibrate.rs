//! Calibration round trips: the circle board rendered through known cameras (with distortion)
//! at known poses, detected, and calibrated back.

use artuga::designs::board::{Board, BoardTarget, CircleBoard};
use artuga::estimation::board_detect::{BoardDetectorConfig, detect_board};
use artuga::estimation::calibrate::extrinsic::calibrate_extrinsic;
use artuga::estimation::calibrate::{Model, calibrate};
use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::simulation::render::{Renderer, ThermalScene, VisualScene};
use nalgebra::{Isometry3, Point2, Translation3, UnitQuaternion, Vector3};

fn board() -> CircleBoard {
    CircleBoard::new(4, 11, 30.0, 12.0, 20.0, false).unwrap()
}

/// A distorted camera of the preset's size and field of view.
fn distorted(preset: Camera, k: [f64; 5]) -> Camera {
    Camera {
        cx: preset.cx + 7.3,
        cy: preset.cy - 4.1,
        fy: preset.fy * 1.002,
        distortion: k,
        ..preset
    }
}

fn poses(scale: f64) -> Vec<CameraFromTarget> {
    artuga::estimation::calibrate::calibration_poses(18, scale)
}

fn views(images: &[artuga::model::image::Gray8], b: &CircleBoard) -> Vec<Vec<Point2<f64>>> {
    images
        .iter()
        .map(|img| {
            detect_board(img, b, &BoardDetectorConfig::default())
                .map(|d| d.centres)
                .unwrap_or_default()
        })
        .collect()
}

fn check(truth: &Camera, got: &artuga::estimation::calibrate::Calibration, what: &str) {
    let c = &got.camera;
    println!(
        "{what}: fx {:.3} (truth {:.3}), fy {:.3} ({:.3}), cx {:.3} ({:.3}), cy {:.3} ({:.3}), k1 {:.5} ({:.5}), RMS {:.4} px, {} views",
        c.fx,
        truth.fx,
        c.fy,
        truth.fy,
        c.cx,
        truth.cx,
        c.cy,
        truth.cy,
        c.distortion[0],
        truth.distortion[0],
        got.rms_px,
        got.views.len()
    );
    // The tolerances.
    assert!((c.fx / truth.fx - 1.0).abs() < 0.002, "{what}: fx");
    assert!((c.fy / truth.fy - 1.0).abs() < 0.002, "{what}: fy");
    assert!((c.cx - truth.cx).abs() < 1.0, "{what}: cx");
    assert!((c.cy - truth.cy).abs() < 1.0, "{what}: cy");
    assert!(
        (c.distortion[0] - truth.distortion[0]).abs() < 0.01,
        "{what}: k1"
    );
    assert!(got.rms_px < 0.15, "{what}: RMS {}", got.rms_px);
}

#[test]
fn a_visual_camera_is_recovered_from_rendered_boards() {
    let truth = distorted(Camera::visual_preset(), [-0.12, 0.08, 0.0008, -0.0005, 0.0]);
    let renderer = Renderer::new(truth).unwrap();
    let b = board();
    let target = BoardTarget {
        board: b.clone(),
        as_built: false,
    };
    let scene = VisualScene {
        noise_sigma: 1.0,
        ..VisualScene::default()
    };
    let images: Vec<_> = poses(1.0)
        .iter()
        .enumerate()
        .map(|(k, p)| renderer.visual(&target, p, &scene, k as u64).unwrap().0)
        .collect();
    let v = views(&images, &b);
    let found = v.iter().filter(|v| !v.is_empty()).count();
    assert!(found >= 15, "board found in {found} of {} renders", v.len());
    let got = calibrate(&b, &v, truth.width, truth.height, Model::PinholeK5).unwrap();
    check(&truth, &got, "visual 1440x1080");
}

#[test]
fn a_thermal_camera_is_recovered_from_the_heated_board() {
    let truth = distorted(Camera::thermal_preset(), [-0.2, 0.1, 0.0, 0.0, 0.0]);
    let renderer = Renderer::new(truth).unwrap();
    let b = board();
    let target = BoardTarget {
        board: b.clone(),
        as_built: true,
    };
    // Heat spread of 6 mm cork (σ = 2.4 mm, ~1.5-2 px here) and NETD 0.2 K (~1 DN).
    let scene = ThermalScene {
        netd_k: 0.2,
        ..ThermalScene::default()
    };
    assert!(scene.heat_spread * scene.cork_thickness_mm > 2.0);
    let images: Vec<_> = poses(1.0)
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let (img, _) = renderer.thermal(&target, p, &scene, k as u64).unwrap();
            match img {
                artuga::simulation::render::ThermalImage::Display(g) => g,
                other => panic!("8-bit display expected, got {other:?}"),
            }
        })
        .collect();
    let v = views(&images, &b);
    let found = v.iter().filter(|v| !v.is_empty()).count();
    assert!(
        found >= 15,
        "board found in {found} of {} thermal renders",
        v.len()
    );
    let got = calibrate(&b, &v, truth.width, truth.height, Model::PinholeK5).unwrap();
    check(&truth, &got, "thermal 640x512");
}

#[test]
fn the_transform_between_two_cameras_is_recovered() {
    let a = distorted(Camera::visual_preset(), [-0.1, 0.05, 0.0, 0.0, 0.0]);
    let b_cam = distorted(Camera::thermal_preset(), [-0.2, 0.1, 0.0, 0.0, 0.0]);
    // Thermal camera 6 cm to the right of the visual one, turned 1.5° and 0.8°.
    let b_from_a = Isometry3::from_parts(
        Translation3::new(-0.06, 0.004, 0.002),
        UnitQuaternion::from_euler_angles(
            0.8f64.to_radians(),
            -1.5f64.to_radians(),
            0.3f64.to_radians(),
        ),
    );
    let b = board();
    let printed = BoardTarget {
        board: b.clone(),
        as_built: true,
    };
    let (ra, rb) = (Renderer::new(a).unwrap(), Renderer::new(b_cam).unwrap());
    let scene_a = VisualScene {
        noise_sigma: 1.0,
        ..VisualScene::default()
    };
    let scene_b = ThermalScene {
        netd_k: 0.2,
        ..ThermalScene::default()
    };
    let (mut va, mut vb) = (Vec::new(), Vec::new());
    for (k, pose) in poses(1.2).iter().take(8).enumerate() {
        let ia = ra.visual(&printed, pose, &scene_a, k as u64).unwrap().0;
        let pb = CameraFromTarget(b_from_a * pose.0);
        let artuga::simulation::render::ThermalImage::Display(ib) =
            rb.thermal(&printed, &pb, &scene_b, k as u64).unwrap().0
        else {
            panic!("8-bit expected")
        };
        let cfg = BoardDetectorConfig::default();
        va.push(
            detect_board(&ia, &b, &cfg)
                .map(|d| d.centres)
                .unwrap_or_default(),
        );
        vb.push(
            detect_board(&ib, &b, &cfg)
                .map(|d| d.centres)
                .unwrap_or_default(),
        );
    }
    let e = calibrate_extrinsic(&Board::Circles(b.clone()), &a, &va, &b_cam, &vb).unwrap();
    let dt = (e.b_from_a.translation.vector - b_from_a.translation.vector).norm();
    let da = (e.b_from_a.rotation.inverse() * b_from_a.rotation)
        .angle()
        .to_degrees();
    println!(
        "extrinsic: {} pairs, translation error {:.3} mm, rotation error {:.4}°, RMS {:.3} px",
        e.pairs.len(),
        dt * 1000.0,
        da,
        e.rms_px
    );
    assert!(e.pairs.len() >= 6, "pairs used: {:?}", e.pairs);
    // The tolerances: 1 mm and 0.1°.
    assert!(dt < 0.001, "translation off by {:.3} mm", dt * 1000.0);
    assert!(da < 0.1, "rotation off by {da:.4}°");
}

#[test]
fn fronto_parallel_views_are_refused() {
    let truth = Camera::visual_preset();
    let renderer = Renderer::new(truth).unwrap();
    let b = board();
    let target = BoardTarget {
        board: b.clone(),
        as_built: false,
    };
    let scene = VisualScene::default();
    let images: Vec<_> = [0.9, 1.0, 1.1, 1.2]
        .iter()
        .enumerate()
        .map(|(k, &z)| {
            let pose = CameraFromTarget::frontal(0.02 * k as f64, 0.0, z);
            renderer.visual(&target, &pose, &scene, k as u64).unwrap().0
        })
        .collect();
    let v = views(&images, &b);
    assert!(v.iter().all(|v| !v.is_empty()));
    let e = calibrate(&b, &v, truth.width, truth.height, Model::PinholeK5).unwrap_err();
    let text = e.to_string();
    println!("{text}");
    assert!(
        text.contains("degenerate") || text.contains("do not determine"),
        "{text}"
    );
    let few = calibrate(&b, &v[..2], truth.width, truth.height, Model::PinholeK5).unwrap_err();
    assert!(few.to_string().contains("at least 3"), "{few}");
}

/// Centres after the perspective correction are the images of the circles' centres.
#[test]
fn corrected_centres_are_the_projected_centres() {
    let camera = Camera::visual_preset();
    let renderer = Renderer::new(camera).unwrap();
    let b = board();
    let target = BoardTarget {
        board: b.clone(),
        as_built: false,
    };
    let pose = CameraFromTarget::frontal(0.0, 0.0, 0.7)
        .rotated_in_target(UnitQuaternion::from_euler_angles(0.7, 0.3, 0.1));
    let (img, _) = renderer
        .visual(&target, &pose, &VisualScene::default(), 1)
        .unwrap();
    let found = detect_board(&img, &b, &BoardDetectorConfig::default()).expect("board");
    let truth: Vec<Point2<f64>> = target
        .centres_m()
        .iter()
        .map(|c| camera.project(&pose.transform_point(c)).unwrap())
        .collect();
    let (pose_est, _) =
        artuga::estimation::calibrate::extrinsic::board_pose(&camera, &b, &found.centres).unwrap();
    let bias = artuga::estimation::board_detect::perspective_bias(&b, &|p| {
        camera.project(&pose_est.transform_point(&nalgebra::Point3::new(p.x, p.y, 0.0)))
    });
    let rms = |pts: &[Point2<f64>]| {
        (pts.iter()
            .zip(&truth)
            .map(|(a, t)| (a - t).norm_squared())
            .sum::<f64>()
            / truth.len() as f64)
            .sqrt()
    };
    let corrected: Vec<Point2<f64>> = found
        .centres
        .iter()
        .zip(&bias)
        .map(|(c, d)| c - d)
        .collect();
    let max_bias = bias.iter().map(|d| d.norm()).fold(0.0, f64::max);
    println!(
        "raw RMS {:.4} px, corrected RMS {:.4} px, largest bias {:.4} px",
        rms(&found.centres),
        rms(&corrected),
        max_bias
    );
    // At 40° tilt and 0.7 m the bias reaches a few tenths of a pixel; the correction must
    // remove most of it: corrected within 0.05 px RMS (the clean render's edge accuracy).
    assert!(max_bias > 0.05, "the scene should show a bias to correct");
    assert!(rms(&corrected) < 0.05 && rms(&corrected) < rms(&found.centres) / 2.0);
    let _ = Vector3::<f64>::zeros();
}

//! Writes rendered views of the default circle board for the interop suite
//! (`tests/interop/test_board.py`): `cargo run --release --example board_samples -- OUT`.
//!
//! `OUT/board.json`; `OUT/visual/view_NN.png` (printed board, visual preset with distortion,
//! noise σ = 1) and `OUT/thermal/view_NN.png` (the board as built, thermal preset with
//! distortion, heat spread of 6 mm cork, NETD 0.2 K, white-hot), 18 views each at
//! [`artuga::estimation::calibrate::calibration_poses`]; `OUT/{visual,thermal}/camera.yaml` (the true
//! cameras, OpenCV YAML) and `OUT/truth.json` (the true cameras and every view's projected
//! circle centres). `OUT/stereo/{visual,thermal}_NN.png`: 8 simultaneous pairs of the board as
//! built seen by both cameras, the thermal one at `stereo.b_from_a` in `truth.json` from the
//! visual one.

use artuga::designs::board::{BoardTarget, CircleBoard};
use artuga::estimation::calibrate::calibration_poses;
use artuga::model::camera::Camera;
use artuga::simulation::render::{Renderer, ThermalImage, ThermalScene, VisualScene};
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::args().nth(1).expect("usage: board_samples OUT"));
    let board = CircleBoard::new(4, 11, 30.0, 12.0, 20.0, false).expect("board");
    std::fs::create_dir_all(&out).expect("out folder");
    std::fs::write(
        out.join("board.json"),
        artuga::designs::board::description::to_json(&board),
    )
    .expect("write");
    let visual = Camera {
        cx: 726.8,
        cy: 535.4,
        distortion: [-0.12, 0.08, 0.0008, -0.0005, 0.0],
        ..Camera::visual_preset()
    };
    let thermal = Camera {
        cx: 326.8,
        cy: 251.4,
        distortion: [-0.2, 0.1, 0.0, 0.0, 0.0],
        ..Camera::thermal_preset()
    };
    let mut truth = serde_json::Map::new();
    for (name, camera, as_built) in [("visual", visual, false), ("thermal", thermal, true)] {
        let dir = out.join(name);
        std::fs::create_dir_all(&dir).expect("folder");
        std::fs::write(
            dir.join("camera.yaml"),
            artuga::formats::camera_file::to_opencv_yaml(&camera),
        )
        .expect("write");
        let renderer = Renderer::new(camera).expect("camera");
        let target = BoardTarget {
            board: board.clone(),
            as_built,
        };
        let mut views = Vec::new();
        for (k, pose) in calibration_poses(18, 1.0).iter().enumerate() {
            let image = if as_built {
                let scene = ThermalScene {
                    netd_k: 0.2,
                    ..ThermalScene::default()
                };
                match renderer
                    .thermal(&target, pose, &scene, k as u64)
                    .expect("render")
                    .0
                {
                    ThermalImage::Display(g) => g,
                    _ => unreachable!("the default thermal output is 8-bit"),
                }
            } else {
                let scene = VisualScene {
                    noise_sigma: 1.0,
                    ..VisualScene::default()
                };
                renderer
                    .visual(&target, pose, &scene, k as u64)
                    .expect("render")
                    .0
            };
            std::fs::write(dir.join(format!("view_{k:02}.png")), image.to_png()).expect("write");
            let centres: Vec<[f64; 2]> = target
                .centres_m()
                .iter()
                .filter_map(|c| camera.project(&pose.transform_point(c)))
                .map(|p| [p.x, p.y])
                .collect();
            views.push(
                serde_json::json!({"file": format!("{name}/view_{k:02}.png"), "centres": centres}),
            );
        }
        truth.insert(
            name.to_string(),
            serde_json::json!({
                "camera": {"fx": camera.fx, "fy": camera.fy, "cx": camera.cx, "cy": camera.cy,
                           "distortion": camera.distortion, "width": camera.width, "height": camera.height},
                "views": views,
            }),
        );
    }
    // Stereo pairs: the thermal camera 6 cm right of the visual one, turned by about 1.5°.
    let b_from_a = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(-0.06, 0.004, 0.002),
        nalgebra::UnitQuaternion::from_euler_angles(
            0.8f64.to_radians(),
            -1.5f64.to_radians(),
            0.3f64.to_radians(),
        ),
    );
    let stereo = out.join("stereo");
    std::fs::create_dir_all(&stereo).expect("folder");
    let built = BoardTarget {
        board: board.clone(),
        as_built: true,
    };
    let (ra, rb) = (
        Renderer::new(visual).expect("camera"),
        Renderer::new(thermal).expect("camera"),
    );
    for (k, pose) in calibration_poses(8, 1.2).iter().enumerate() {
        let scene = VisualScene {
            noise_sigma: 1.0,
            ..VisualScene::default()
        };
        let ia = ra.visual(&built, pose, &scene, k as u64).expect("render").0;
        let pb = artuga::model::camera::CameraFromTarget(b_from_a * pose.0);
        let thermal_scene = ThermalScene {
            netd_k: 0.2,
            ..ThermalScene::default()
        };
        let ib = match rb
            .thermal(&built, &pb, &thermal_scene, k as u64)
            .expect("render")
            .0
        {
            ThermalImage::Display(g) => g,
            _ => unreachable!("the default thermal output is 8-bit"),
        };
        std::fs::write(stereo.join(format!("visual_{k:02}.png")), ia.to_png()).expect("write");
        std::fs::write(stereo.join(format!("thermal_{k:02}.png")), ib.to_png()).expect("write");
    }
    let r = b_from_a.rotation.scaled_axis();
    let t = b_from_a.translation.vector;
    truth.insert(
        "stereo".to_string(),
        serde_json::json!({"b_from_a": {"rvec": [r.x, r.y, r.z], "tvec": [t.x, t.y, t.z]}, "pairs": 8}),
    );
    std::fs::write(
        out.join("truth.json"),
        serde_json::to_vec_pretty(&truth).expect("JSON"),
    )
    .expect("write");
}

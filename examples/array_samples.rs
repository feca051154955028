//! Writes renders of the default spatial array for the interop suite
//! (`tests/interop/test_array.py`): `cargo run --release --example array_samples -- OUT`.
//!
//! `OUT/array.json`, `OUT/markermap.yml` with `OUT/markermap_dictionary.txt`, `OUT/opencv_board.json` (the default array's pose
//! table), `OUT/camera.yaml` (the visual preset), `OUT/view_NN.png` (6 views at 1-1.5 m, noise
//! σ = 1) and `OUT/truth.json` (each view's camera position in g, metres).

use artuga::designs::array::visibility::viewpoint;
use artuga::designs::array::{ArraySpec, MarkerArray, look_at, pose_table as files};
use artuga::model::camera::Camera;
use artuga::simulation::render::{Renderer, VisualScene};
use nalgebra::Point3;
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::args().nth(1).expect("usage: array_samples OUT"));
    std::fs::create_dir_all(&out).expect("out folder");
    let array = MarkerArray::new(&ArraySpec::default()).expect("the default array");
    std::fs::write(out.join("array.json"), files::to_json(&array)).expect("write");
    std::fs::write(out.join("markermap.yml"), files::to_markermap(&array)).expect("write");
    if let Some(bytes) = files::to_aruco_dictionary(&array) {
        std::fs::write(out.join(files::ARUCO_DICTIONARY_FILE), bytes).expect("write");
    }
    std::fs::write(
        out.join("opencv_board.json"),
        files::to_opencv_board(&array),
    )
    .expect("write");
    let camera = Camera::visual_preset();
    std::fs::write(
        out.join("camera.yaml"),
        artuga::formats::camera_file::to_opencv_yaml(&camera),
    )
    .expect("write");
    let renderer = Renderer::new(camera).expect("camera");
    let scene = VisualScene {
        noise_sigma: 1.0,
        ..VisualScene::default()
    };
    let target = Point3::new(0.0, 0.0, 0.06);
    let mut truth = Vec::new();
    for (k, (r, elevation, azimuth)) in [
        (1.0, 40.0, 10.0),
        (1.0, 60.0, 75.0),
        (1.2, 30.0, 140.0),
        (1.2, 50.0, 200.0),
        (1.5, 45.0, 260.0),
        (1.5, 70.0, 320.0),
    ]
    .into_iter()
    .enumerate()
    {
        let position = viewpoint(r, elevation, azimuth) + target.coords;
        let c_from_g = look_at(&position, &target);
        let planes = array.placed(&c_from_g, &|_, _| 1.0);
        let (image, _) = renderer
            .visual_planes(&planes, &scene, k as u64)
            .expect("render");
        let name = format!("view_{k:02}.png");
        std::fs::write(out.join(&name), image.to_png()).expect("write");
        truth.push(serde_json::json!({"file": name, "distance_m": r, "camera_position": [position.x, position.y, position.z]}));
    }
    std::fs::write(
        out.join("truth.json"),
        serde_json::to_vec_pretty(&truth).expect("JSON"),
    )
    .expect("write");
}

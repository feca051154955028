//! Writes synthetic renders with their ground truth for the interop suite
//! (`tests/interop/test_render.py`), where OpenCV's ArUco detector reads them:
//!
//! - `visual-*.png`: clean renders (no blur, no noise) of 220 mm markers of `4x4_50`,
//!   `6x6_250` and `apriltag_36h11` at 0.5–3 m and tilts up to 50°, seen by the paper's visual
//!   camera, its thermal camera (as a visual camera of that geometry) and a distorted 1280 × 960
//!   camera (the ROS aruco_detect test camera);
//! - `thermal-*.png`: 8-bit thermal renders (white-hot and black-hot) of the ArTuga kit
//!   (`4x4_50`, 6 mm cork on a 90 °C bed) seen by the thermal camera;
//! - `camera-<name>.yml` / `camera-<name>.yaml`: each camera in OpenCV and ROS YAML;
//! - `truth.json`: `{"cameras": {name: {...}}, "samples": [{"file", "camera", "kind", "dict",
//!   "id", "palette", "distance_m", "tilt_deg", "ids", "corners_px", "visible", "rvec", "tvec"}]}`.
//!
//! Usage: `cargo run --release --example render_samples -- <folder>` (the folder is created),
//! or `… -- --time` to print render timings (median of 9 runs) instead.

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::builtin;
use artuga::model::marker::Marker;
use artuga::output::write_atomic;
use artuga::simulation::render::{
    KitTarget, Palette, Renderer, ThermalImage, ThermalScene, VisualScene,
};
use nalgebra::UnitQuaternion;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The ROS aruco_detect test camera (`../shared/realdata/ubiquity_fiducials/groundtruth.json`,
/// as tests/data/ubiquity_camera.yml).
fn distorted() -> Camera {
    artuga::formats::camera_file::parse(
        "ubiquity_camera.yml",
        include_str!("../tests/data/ubiquity_camera.yml"),
    )
    .expect("the test camera file parses")
}

/// Least distance (px) from the quiet zone's outer corners to the image border.
const MARGIN_PX: f64 = 12.0;

const DISTANCES_M: [f64; 4] = [0.5, 1.0, 2.0, 3.0];
/// (about the target's x, about its y, in-plane) in degrees; the first three reach 50°.
const TILTS_DEG: [(f64, f64, f64); 4] = [
    (0.0, 0.0, 0.0),
    (30.0, 0.0, 17.0),
    (0.0, 50.0, -40.0),
    (-35.0, 35.0, 110.0),
];

/// A pose at `distance` (or, when the quiet zone cannot be in view there, the least distance
/// in 5 % steps where it can) with `tilt`, shifted sideways by a deterministic fraction of the
/// field of view while every corner of the quiet zone stays `MARGIN_PX` inside the image.
/// Returns the pose and its distance.
fn pose(
    camera: &Camera,
    extent_m: f64,
    distance: f64,
    tilt: (f64, f64, f64),
    index: usize,
) -> (CameraFromTarget, f64) {
    let rotation = UnitQuaternion::from_euler_angles(
        tilt.0.to_radians(),
        tilt.1.to_radians(),
        tilt.2.to_radians(),
    );
    // Golden-ratio offsets in [−1, 1], scaled down until the quiet zone is in view.
    let fx = ((index as f64 * 0.618_034) % 1.0) * 2.0 - 1.0;
    let fy = ((index as f64 * 0.381_966 + 0.5) % 1.0) * 2.0 - 1.0;
    let h = extent_m / 2.0;
    let in_view = |candidate: &CameraFromTarget| {
        [(-h, h), (h, h), (h, -h), (-h, -h)].iter().all(|&(x, y)| {
            camera
                .project(&candidate.transform_point(&nalgebra::Point3::new(x, y, 0.0)))
                .is_some_and(|p| {
                    p.x >= MARGIN_PX - 0.5
                        && p.y >= MARGIN_PX - 0.5
                        && p.x <= f64::from(camera.width) - 0.5 - MARGIN_PX
                        && p.y <= f64::from(camera.height) - 0.5 - MARGIN_PX
                })
        })
    };
    let mut z = distance;
    for _ in 0..40 {
        let half_w = z * f64::from(camera.width) / (2.0 * camera.fx);
        let half_h = z * f64::from(camera.height) / (2.0 * camera.fy);
        let at = |scale: f64| {
            CameraFromTarget::frontal(fx * scale * half_w, fy * scale * half_h, z)
                .rotated_in_target(rotation)
        };
        if let Some(found) = (0..=6)
            .map(|step| at(0.6 - 0.1 * f64::from(step)))
            .find(in_view)
        {
            return (found, z);
        }
        z *= 1.05;
    }
    (
        CameraFromTarget::frontal(0.0, 0.0, z).rotated_in_target(rotation),
        z,
    )
}

fn camera_json(c: &Camera) -> serde_json::Value {
    json!({"width": c.width, "height": c.height, "fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy,
           "distortion": c.distortion})
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), String> {
    write_atomic(&dir.join(name), bytes).map_err(|e| e.to_string())
}

fn samples(dir: &Path) -> Result<(), String> {
    let cameras = [
        ("visual", Camera::visual_preset()),
        ("thermal", Camera::thermal_preset()),
        ("distorted", distorted()),
    ];
    let mut records = Vec::new();
    let mut camera_records = serde_json::Map::new();
    let mut index = 0usize;
    for (name, camera) in cameras {
        write(
            dir,
            &format!("camera-{name}.yml"),
            artuga::formats::camera_file::to_opencv_yaml(&camera).as_bytes(),
        )?;
        write(
            dir,
            &format!("camera-{name}.yaml"),
            artuga::formats::camera_file::to_ros_yaml(&camera, name).as_bytes(),
        )?;
        camera_records.insert(name.to_string(), camera_json(&camera));
        let renderer = Renderer::new(camera).map_err(|e| e.to_string())?;
        for (dict, ids) in [
            ("4x4_50", [0usize, 23, 49]),
            ("6x6_250", [1, 117, 249]),
            ("apriltag_36h11", [0, 300, 586]),
        ] {
            let dictionary = builtin(dict).ok_or_else(|| format!("no dictionary {dict}"))?;
            for distance in DISTANCES_M {
                for tilt in TILTS_DEG {
                    let id = ids[index % 3];
                    let marker = Marker::new(dictionary.clone(), id, 220.0, 1, 1)
                        .map_err(|e| e.to_string())?;
                    let (pose, distance) =
                        pose(&camera, marker.extent_mm() / 1000.0, distance, tilt, index);
                    let (image, truth) = renderer
                        .visual(&marker, &pose, &VisualScene::default(), index as u64)
                        .map_err(|e| e.to_string())?;
                    let file = format!("visual-{name}-{dict}-{index:03}.png");
                    write(dir, &file, &image.to_png())?;
                    let mut record = truth.to_json();
                    let extra = json!({"file": file, "camera": name, "kind": "visual", "dict": dict,
                        "id": id, "palette": null, "distance_m": distance,
                        "tilt_deg": [tilt.0, tilt.1, tilt.2]});
                    merge(&mut record, extra);
                    records.push(record);
                    index += 1;
                }
            }
        }
    }
    // Thermal renders of the ArTuga kit.
    let camera = Camera::thermal_preset();
    let renderer = Renderer::new(camera).map_err(|e| e.to_string())?;
    for id in [0usize, 7, 33] {
        let params = ArtugaParams {
            id,
            ..ArtugaParams::default()
        };
        let kit = Kit::new(&params).map_err(|e| e.to_string())?;
        let target = KitTarget::new(&kit);
        let extent = kit.plate.size_mm.0 / 1000.0;
        for distance in DISTANCES_M {
            for tilt in TILTS_DEG {
                let (pose, distance) = pose(&camera, extent, distance, tilt, index);
                for palette in [Palette::WhiteHot, Palette::BlackHot] {
                    let scene = ThermalScene {
                        palette,
                        ..ThermalScene::for_kit(&target, 20.0)
                    };
                    let (image, truth) = renderer
                        .thermal(&target, &pose, &scene, index as u64)
                        .map_err(|e| e.to_string())?;
                    let ThermalImage::Display(image) = image else {
                        return Err("8-bit output expected".into());
                    };
                    let word = palette.name();
                    let file = format!("thermal-{word}-{index:03}.png");
                    write(dir, &file, &image.to_png())?;
                    let mut record = truth.to_json();
                    merge(
                        &mut record,
                        json!({"file": file, "camera": "thermal", "kind": "thermal", "dict": "4x4_50",
                            "id": id, "palette": word, "distance_m": distance,
                            "tilt_deg": [tilt.0, tilt.1, tilt.2]}),
                    );
                    records.push(record);
                }
                index += 1;
            }
        }
    }
    let all = json!({"cameras": camera_records, "samples": records});
    let mut bytes = serde_json::to_vec_pretty(&all).map_err(|e| e.to_string())?;
    bytes.push(b'\n');
    write(dir, "truth.json", &bytes)
}

fn merge(record: &mut serde_json::Value, extra: serde_json::Value) {
    if let (Some(a), serde_json::Value::Object(b)) = (record.as_object_mut(), extra) {
        a.extend(b);
    }
}

fn median_ms(mut run: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..9)
        .map(|_| {
            let start = Instant::now();
            run();
            start.elapsed().as_secs_f64() * 1000.0
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn time() -> Result<(), String> {
    let marker = Marker::new(builtin("4x4_50").ok_or("4x4_50")?, 7, 220.0, 1, 1)
        .map_err(|e| e.to_string())?;
    let tilt = UnitQuaternion::from_euler_angles(0.5, 0.3, 0.2);
    let scene = VisualScene::default();
    for (name, camera) in [
        ("visual preset", Camera::visual_preset()),
        ("distorted 1280x960", distorted()),
    ] {
        let build = median_ms(|| {
            let _ = Renderer::new(camera);
        });
        let renderer = Renderer::new(camera).map_err(|e| e.to_string())?;
        for distance in [0.5, 1.0, 3.0] {
            let pose = CameraFromTarget::frontal(0.0, 0.0, distance).rotated_in_target(tilt);
            for k in [4u32, 8] {
                let scene = VisualScene {
                    supersampling: k,
                    ..scene.clone()
                };
                let ms = median_ms(|| {
                    let _ = renderer.visual(&marker, &pose, &scene, 0);
                });
                println!(
                    "{name} ({}x{}): lens lookup {build:.1} ms; marker at {distance} m, {k}x{k} samples: {ms:.1} ms per frame",
                    camera.width, camera.height
                );
            }
        }
        let pose = CameraFromTarget::frontal(0.0, 0.0, 3.0).rotated_in_target(tilt);
        let ms = median_ms(|| {
            let _ = renderer.coverage_image(
                &marker,
                &pose,
                4,
                &|s| scene.reflectance(s),
                artuga::simulation::render::Background::Constant(0.5),
            );
        });
        println!("{name}: coverage image alone, marker at 3 m, 4x4 samples: {ms:.1} ms");
        let pose = CameraFromTarget::frontal(0.0, 0.0, 1.0).rotated_in_target(tilt);
        let noisy = VisualScene {
            clutter: 40,
            glare: Some(artuga::simulation::render::Glare::default()),
            blur_sigma_px: 1.0,
            noise_sigma: 3.0,
            shot_noise: 0.05,
            ..VisualScene::default()
        };
        let ms = median_ms(|| {
            let _ = renderer.visual(&marker, &pose, &noisy, 0);
        });
        println!("{name}: 1 m with clutter 40, glare, blur 1 px, noise: {ms:.1} ms per frame");
    }
    let kit = Kit::new(&ArtugaParams::default()).map_err(|e| e.to_string())?;
    let target = KitTarget::new(&kit);
    let renderer = Renderer::new(Camera::thermal_preset()).map_err(|e| e.to_string())?;
    let pose = CameraFromTarget::frontal(0.0, 0.0, 1.0).rotated_in_target(tilt);
    let scene = ThermalScene::for_kit(&target, 20.0);
    let ms = median_ms(|| {
        let _ = renderer.thermal(&target, &pose, &scene, 0);
    });
    println!("thermal preset: ArTuga kit at 1 m, 4x4 samples, heat blur: {ms:.1} ms per frame");
    let visual = Renderer::new(Camera::visual_preset()).map_err(|e| e.to_string())?;
    let ms = median_ms(|| {
        let _ = visual.visual(&target, &pose, &VisualScene::default(), 0);
    });
    println!("visual preset: ArTuga kit at 1 m, 4x4 samples: {ms:.1} ms per frame");
    Ok(())
}

fn main() -> ExitCode {
    let Some(arg) = std::env::args().nth(1) else {
        eprintln!("usage: render_samples <folder> | --time");
        return ExitCode::from(2);
    };
    let result = if arg == "--time" {
        time()
    } else {
        samples(&PathBuf::from(arg))
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("render_samples: {e}");
            ExitCode::FAILURE
        }
    }
}

//! Writes the benchmark scene set of `benches/compare_opencv.py` (issue 4, "Numbers it must
//! reach"): `cargo run --release --example bench_scenes -- DIR [--count N] [--empty M]
//! [--seed S] [--extra]`.
//!
//! `N` scenes (default 360) show one 22 cm printed marker, `M` scenes (default 60) none. Every
//! scene draws its parameters from its own seeded stream (`ChaCha8Rng::seed_from_u64(S)` with
//! stream = scene number), so the set is byte-identical for the same `S` (default 4) whatever the
//! number of threads.
//!
//! **Marker scenes.** Scene i uses the visual preset (1440 × 1080, 45° HFOV) when i is even and
//! the thermal preset's geometry (640 × 512, 50° HFOV) when odd — both through the *visual*
//! scene model (a printed marker; the thermal scene model is exercised by the round-trip tests);
//! the dictionary cycles through [`DICTIONARIES`] so both cameras see all six; the id is uniform
//! in the dictionary. Range (camera centre to marker centre) log-uniform in 0.5–10 m; tilt of
//! the marker's normal from the view ray uniform in 0–60° about a random in-plane axis;
//! in-plane rotation uniform in 0–360°; the centre at a random pixel such that the whole design
//! (its one-cell quiet zone included) lies ≥ 3 px inside the image (range raised by 10 % when
//! no position fits). Illumination: dark (0.15–0.4, 25 %), normal (0.6–1.0, 50 %) or bright
//! (1.1–1.5, 25 %); clutter (20–80 shapes) on half; glare on 20 % (peak 0.8–2.0 of full scale,
//! σ 40–250 px at 1440 wide, centred within a marker side of the marker on half of them); blur
//! σ 0–2 px; read noise σ 1–8 DN; 4 × 4 supersampling.
//!
//! **Pose subset.** Every 10th marker scene (`"pose_set": true`) is the pose condition:
//! visual preset, range exactly 1 m, blur σ ≤ 1, noise σ ≤ 4, normal illumination, no glare,
//! clutter on half.
//!
//! **Empty scenes.** Clutter (20–120 shapes) on 80 %, glare on 40 %, the same light, blur and
//! noise ranges; each is assigned a dictionary (cycling) so the per-dictionary runs see them.
//!
//! **Output.** `DIR/scene_NNNN.png`, `DIR/empty_NNNN.png`, `DIR/visual.yaml` and
//! `DIR/thermal.yaml` (the presets in OpenCV's layout) and `DIR/truth.json`: one array of
//! `{"file", "camera", "width", "height", "dict", "id", "corners_px", "side_px",
//! "mean_side_px", "pose_set", "rvec", "tvec", "params"}` where `corners_px` is OpenCV's order
//! (top-left, top-right, bottom-right, bottom-left as printed; pixel centres at integers),
//! `side_px` the shortest projected side, `rvec`/`tvec` M_{camera,marker} (metres) and `params`
//! every drawn parameter. `id`, `corners_px`, `side_px`, `rvec`, `tvec` are null on empty scenes.
//!
//! **Extra set** (`--extra`, issue #14; into `DIR/extra`, the main set untouched): 120 scenes of
//! one weak-dictionary marker (`aruco_original` and `4x4_1000` in turn, mean side 15–30 px, tilt
//! 0–45°) and 40 boards (a Kalibr AprilGrid and an ArUco chessboard in turn,
//! [`artuga::simulation::render::touching`]); each truth entry lists `"markers"` (id, corners,
//! sides; those wholly in the image), its `"family"` and `"border"`. Scored by
//! `benches/compare_extra.py`.

use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::builtin;
use artuga::model::marker::Marker;
use artuga::model::target::{Surface, Target};
use artuga::simulation::render::Renderer;
use artuga::simulation::render::visual::{Glare, VisualScene};
use nalgebra::{Point2, Unit, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The six dictionaries of the scene set.
const DICTIONARIES: [&str; 6] = [
    "4x4_50",
    "5x5_100",
    "6x6_250",
    "7x7_1000",
    "apriltag_36h11",
    "aruco_original",
];

/// The marker's side (outer edge of the black border), mm.
const MARKER_SIDE_MM: f64 = 220.0;

/// Corners must lie this far inside the image (px).
const MARGIN_PX: f64 = 3.0;

/// Nothing: the target of the empty scenes.
struct NoTarget;

impl Target for NoTarget {
    fn surface(&self, _x_m: f64, _y_m: f64) -> Option<Surface> {
        None
    }
    fn uniform(&self, _: f64, _: f64, _: f64, _: f64) -> Option<Option<Surface>> {
        Some(None)
    }
    fn ids(&self) -> Vec<usize> {
        Vec::new()
    }
    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        Vec::new()
    }
}

/// The scene's random numbers.
struct Draw(ChaCha8Rng);

impl Draw {
    fn new(seed: u64, stream: u64) -> Draw {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Draw(rng)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// One camera of the set.
struct Cam {
    name: &'static str,
    camera: Camera,
    renderer: Renderer,
}

/// The light, clutter, glare, blur and noise of a scene (shared by marker and empty scenes).
fn scene_model(
    draw: &mut Draw,
    camera: &Camera,
    clutter_chance: f64,
    clutter_max: u32,
    glare_chance: f64,
    marker_centre: Option<(Point2<f64>, f64)>,
) -> (VisualScene, Value) {
    let (light, illumination) = match draw.unit() {
        u if u < 0.25 => ("dark", draw.range(0.15, 0.4)),
        u if u < 0.75 => ("normal", draw.range(0.6, 1.0)),
        _ => ("bright", draw.range(1.1, 1.5)),
    };
    let clutter = if draw.chance(clutter_chance) {
        20 + draw.below((clutter_max - 19) as usize) as u32
    } else {
        0
    };
    let background_reflectance = draw.range(0.3, 0.7);
    let glare = draw.chance(glare_chance).then(|| {
        let scale = f64::from(camera.width) / 1440.0;
        let peak = draw.range(0.8, 2.0);
        let sigma_px = draw.range(40.0, 250.0) * scale;
        let (w, h) = (f64::from(camera.width), f64::from(camera.height));
        let centre = match marker_centre {
            Some((c, side)) if draw.chance(0.5) => {
                [c.x + draw.range(-side, side), c.y + draw.range(-side, side)]
            }
            _ => [draw.range(0.0, w), draw.range(0.0, h)],
        };
        Glare {
            peak,
            sigma_px,
            centre_px: Some(centre),
        }
    });
    let blur_sigma_px = draw.range(0.0, 2.0);
    let noise_sigma = draw.range(1.0, 8.0);
    let scene = VisualScene {
        illumination,
        clutter,
        background_reflectance,
        glare,
        blur_sigma_px,
        noise_sigma,
        ..VisualScene::default()
    };
    let params = json!({
        "light": light,
        "illumination": illumination,
        "clutter": clutter,
        "background_reflectance": background_reflectance,
        "glare": glare.map(|g| json!({"peak": g.peak, "sigma_px": g.sigma_px, "centre_px": g.centre_px})),
        "blur_sigma_px": blur_sigma_px,
        "noise_sigma": noise_sigma,
    });
    (scene, params)
}

/// The pose: the marker's centre on the ray of pixel `at`, `range_m` from the camera, turned by
/// `rotation` in its own frame.
fn pose_at(
    camera: &Camera,
    at: Point2<f64>,
    range_m: f64,
    rotation: UnitQuaternion<f64>,
) -> CameraFromTarget {
    let n = camera.pixel_to_normalized(at);
    let ray = Vector3::new(n.x, n.y, 1.0).normalize() * range_m;
    CameraFromTarget::frontal(ray.x, ray.y, ray.z).rotated_in_target(rotation)
}

fn sides(c: &[Point2<f64>; 4]) -> [f64; 4] {
    [0, 1, 2, 3].map(|k| (c[(k + 1) % 4] - c[k]).norm())
}

/// The corners of the marker's whole design (quiet zone included) in the image.
fn extent_px(camera: &Camera, marker: &Marker, pose: &CameraFromTarget) -> [Point2<f64>; 4] {
    let h = marker.extent_mm() / 2000.0;
    [(-h, h), (h, h), (h, -h), (-h, -h)].map(|(x, y)| {
        camera
            .project(&pose.transform_point(&nalgebra::Point3::new(x, y, 0.0)))
            .unwrap_or(Point2::new(f64::NAN, f64::NAN))
    })
}

fn fits(camera: &Camera, c: &[Point2<f64>; 4]) -> bool {
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    c.iter().all(|p| {
        p.x.is_finite()
            && p.y.is_finite()
            && p.x >= MARGIN_PX
            && p.y >= MARGIN_PX
            && p.x <= w - 1.0 - MARGIN_PX
            && p.y <= h - 1.0 - MARGIN_PX
    })
}

/// A position for a target at `range_m` turned by `rotation`: up to 100 random pixels for its
/// centre's ray, until `in_view` accepts the pose; then the range is raised by 10 % and again,
/// 20 times at most. With `keep_range` the range stays and the centre goes to the principal
/// point instead.
fn place(
    draw: &mut Draw,
    camera: &Camera,
    range_m: &mut f64,
    rotation: UnitQuaternion<f64>,
    keep_range: bool,
    in_view: impl Fn(&CameraFromTarget) -> bool,
) -> (Point2<f64>, CameraFromTarget) {
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    for _ in 0..20 {
        for _ in 0..100 {
            let at = Point2::new(draw.range(0.0, w - 1.0), draw.range(0.0, h - 1.0));
            let pose = pose_at(camera, at, *range_m, rotation);
            if in_view(&pose) {
                return (at, pose);
            }
        }
        if keep_range {
            // The pose condition keeps its 1 m: centre the marker in the image instead.
            let at = Point2::new(camera.cx, camera.cy);
            return (at, pose_at(camera, at, *range_m, rotation));
        }
        *range_m *= 1.1;
    }
    panic!("no position in view")
}

/// A random orientation: tilted by `tilt_deg` about an in-plane axis at `tilt_axis_deg`, after
/// `roll_deg` in the plane.
fn orientation(tilt_deg: f64, tilt_axis_deg: f64, roll_deg: f64) -> UnitQuaternion<f64> {
    let axis = Unit::new_normalize(Vector3::new(
        tilt_axis_deg.to_radians().cos(),
        tilt_axis_deg.to_radians().sin(),
        0.0,
    ));
    UnitQuaternion::from_axis_angle(&axis, tilt_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll_deg.to_radians())
}

/// Renders marker scene `index`: its PNG bytes and truth entry.
fn marker_scene(index: usize, seed: u64, cams: &[Cam; 2]) -> (String, Vec<u8>, Value) {
    let mut draw = Draw::new(seed, index as u64);
    let cam = &cams[index % 2];
    let pose_set = index.is_multiple_of(10);
    let dict_name = DICTIONARIES[(index / 2) % DICTIONARIES.len()];
    let dictionary = builtin(dict_name).expect("built-in dictionary");
    let id = draw.below(dictionary.len());
    let marker = Marker::new(dictionary, id, MARKER_SIDE_MM, 1, 1).expect("marker");
    let mut range_m = if pose_set {
        1.0
    } else {
        (0.5f64.ln() + draw.unit() * (10.0f64.ln() - 0.5f64.ln())).exp()
    };
    let tilt_deg = draw.range(0.0, 60.0);
    let tilt_axis_deg = draw.range(0.0, 360.0);
    let roll_deg = draw.range(0.0, 360.0);
    let rotation = orientation(tilt_deg, tilt_axis_deg, roll_deg);
    let camera = &cam.camera;
    let (at, pose) = place(
        &mut draw,
        camera,
        &mut range_m,
        rotation,
        pose_set,
        |pose| {
            let truth = artuga::simulation::render::truth(camera, &marker, pose);
            truth.visible[0] && fits(camera, &extent_px(camera, &marker, pose))
        },
    );
    let truth = artuga::simulation::render::truth(camera, &marker, &pose);
    let corners = truth.corners_px[0];
    let side = sides(&corners);
    let min_side = side.iter().cloned().fold(f64::MAX, f64::min);
    let mean_side = side.iter().sum::<f64>() / 4.0;
    let centre = Point2::from(
        corners
            .iter()
            .fold(nalgebra::Vector2::zeros(), |a, p| a + p.coords)
            / 4.0,
    );
    let (mut scene, mut params) = if pose_set {
        let blur_sigma_px = draw.range(0.0, 1.0);
        let noise_sigma = draw.range(1.0, 4.0);
        let illumination = draw.range(0.6, 1.0);
        let clutter = if draw.chance(0.5) {
            20 + draw.below(61) as u32
        } else {
            0
        };
        let background_reflectance = draw.range(0.3, 0.7);
        let scene = VisualScene {
            illumination,
            clutter,
            background_reflectance,
            blur_sigma_px,
            noise_sigma,
            ..VisualScene::default()
        };
        let params = json!({
            "light": "normal",
            "illumination": illumination,
            "clutter": clutter,
            "background_reflectance": background_reflectance,
            "glare": null,
            "blur_sigma_px": blur_sigma_px,
            "noise_sigma": noise_sigma,
        });
        (scene, params)
    } else {
        scene_model(&mut draw, camera, 0.5, 80, 0.2, Some((centre, mean_side)))
    };
    scene.supersampling = 4;
    params["range_m"] = json!(range_m);
    params["tilt_deg"] = json!(tilt_deg);
    params["tilt_axis_deg"] = json!(tilt_axis_deg);
    params["roll_deg"] = json!(roll_deg);
    params["centre_ray_px"] = json!([at.x, at.y]);
    params["supersampling"] = json!(scene.supersampling);
    let render_seed = seed.wrapping_mul(1_000_003).wrapping_add(index as u64);
    params["render_seed"] = json!(render_seed);
    let (image, truth) = cam
        .renderer
        .visual(&marker, &pose, &scene, render_seed)
        .expect("render");
    let file = format!("scene_{index:04}.png");
    let v = |a: Vector3<f64>| [a.x, a.y, a.z];
    let entry = json!({
        "file": file,
        "camera": cam.name,
        "width": camera.width,
        "height": camera.height,
        "dict": dict_name,
        "id": id,
        "corners_px": corners.map(|p| [p.x, p.y]),
        "side_px": min_side,
        "mean_side_px": mean_side,
        "pose_set": pose_set,
        "rvec": v(truth.camera_from_target.rvec()),
        "tvec": v(truth.camera_from_target.tvec()),
        "params": params,
    });
    (file, image.to_png(), entry)
}

/// Renders empty scene `index` (its own streams, after the marker scenes').
fn empty_scene(index: usize, seed: u64, cams: &[Cam; 2]) -> (String, Vec<u8>, Value) {
    let mut draw = Draw::new(seed, (1 << 32) + index as u64);
    let cam = &cams[index % 2];
    let dict_name = DICTIONARIES[(index / 2) % DICTIONARIES.len()];
    let (scene, mut params) = scene_model(&mut draw, &cam.camera, 0.8, 120, 0.4, None);
    let render_seed = seed
        .wrapping_mul(1_000_003)
        .wrapping_add((1 << 32) + index as u64);
    params["render_seed"] = json!(render_seed);
    let pose = CameraFromTarget::frontal(0.0, 0.0, 1.0);
    let (image, _) = cam
        .renderer
        .visual(&NoTarget, &pose, &scene, render_seed)
        .expect("render");
    let file = format!("empty_{index:04}.png");
    let entry = json!({
        "file": file,
        "camera": cam.name,
        "width": cam.camera.width,
        "height": cam.camera.height,
        "dict": dict_name,
        "id": null,
        "corners_px": null,
        "side_px": null,
        "mean_side_px": null,
        "pose_set": false,
        "rvec": null,
        "tvec": null,
        "params": params,
    });
    (file, image.to_png(), entry)
}

/// The markers of a rendered multi-marker scene, as truth entries: id, corners (OpenCV's order),
/// shortest and mean side; only the markers wholly in the image.
fn marker_entries(truth: &artuga::simulation::render::RenderTruth) -> Vec<Value> {
    truth
        .ids
        .iter()
        .zip(&truth.corners_px)
        .zip(&truth.visible)
        .filter(|(_, visible)| **visible)
        .map(|((id, corners), _)| {
            let side = sides(corners);
            json!({
                "id": id,
                "corners_px": corners.map(|p| [p.x, p.y]),
                "side_px": side.iter().cloned().fold(f64::MAX, f64::min),
                "mean_side_px": side.iter().sum::<f64>() / 4.0,
            })
        })
        .collect()
}

/// Scenes of the extra set (`--extra`): weak-dictionary markers and boards.
const EXTRA_WEAK: usize = 120;
/// See [`EXTRA_WEAK`].
const EXTRA_BOARDS: usize = 40;

/// The weak dictionaries' small markers: `aruco_original` and `4x4_1000` in turn.
const WEAK_DICTIONARIES: [&str; 2] = ["aruco_original", "4x4_1000"];

/// Renders weak-dictionary scene `index` of the extra set: one marker whose shortest side is
/// drawn uniform in 15–30 px (the range set from the camera's focal length, then raised until
/// the design fits), tilt 0–45°, and the main set's light, clutter, glare, blur and noise.
fn weak_scene(index: usize, seed: u64, cams: &[Cam; 2]) -> (String, Vec<u8>, Value) {
    let mut draw = Draw::new(seed, (2 << 32) + index as u64);
    let cam = &cams[(index / 2) % 2];
    let dict_name = WEAK_DICTIONARIES[index % 2];
    let dictionary = builtin(dict_name).expect("built-in dictionary");
    let id = draw.below(dictionary.len());
    let marker = Marker::new(dictionary, id, MARKER_SIDE_MM, 1, 1).expect("marker");
    let camera = &cam.camera;
    let wanted_side_px = draw.range(15.0, 30.0);
    let mut range_m = camera.fx * MARKER_SIDE_MM / 1000.0 / wanted_side_px;
    let (tilt_deg, tilt_axis_deg, roll_deg) = (
        draw.range(0.0, 45.0),
        draw.range(0.0, 360.0),
        draw.range(0.0, 360.0),
    );
    let rotation = orientation(tilt_deg, tilt_axis_deg, roll_deg);
    let (_, pose) = place(&mut draw, camera, &mut range_m, rotation, false, |pose| {
        let truth = artuga::simulation::render::truth(camera, &marker, pose);
        truth.visible[0] && fits(camera, &extent_px(camera, &marker, pose))
    });
    let truth = artuga::simulation::render::truth(camera, &marker, &pose);
    let corners = truth.corners_px[0];
    let mean_side = sides(&corners).iter().sum::<f64>() / 4.0;
    let centre = Point2::from(
        corners
            .iter()
            .fold(nalgebra::Vector2::zeros(), |a, p| a + p.coords)
            / 4.0,
    );
    let (mut scene, mut params) =
        scene_model(&mut draw, camera, 0.5, 80, 0.2, Some((centre, mean_side)));
    scene.supersampling = 4;
    let render_seed = seed
        .wrapping_mul(1_000_003)
        .wrapping_add((2 << 32) + index as u64);
    params["range_m"] = json!(range_m);
    params["tilt_deg"] = json!(tilt_deg);
    params["render_seed"] = json!(render_seed);
    let (image, truth) = cam
        .renderer
        .visual(&marker, &pose, &scene, render_seed)
        .expect("render");
    let file = format!("weak_{index:04}.png");
    let entry = json!({
        "file": file, "family": "weak", "camera": cam.name, "width": camera.width,
        "height": camera.height, "dict": dict_name, "border": 1,
        "markers": marker_entries(&truth), "params": params,
    });
    (file, image.to_png(), entry)
}

/// Renders board scene `index` of the extra set: in turn a Kalibr AprilGrid (6 × 6 tag36h11 of
/// 88 mm, spacing 0.3, two-cell borders) and an ArUco chessboard (7 × 5 squares of 60 mm,
/// 4x4_50), spanning 35–90 % of the image width, tilt 0–40°, any in-plane turn; the main set's
/// light, glare, blur and noise, clutter behind the board on a third.
fn board_scene(index: usize, seed: u64, cams: &[Cam; 2]) -> (String, Vec<u8>, Value) {
    use artuga::simulation::render::touching::TouchingGrid;
    let mut draw = Draw::new(seed, (3 << 32) + index as u64);
    let cam = &cams[(index / 2) % 2];
    let (kind, grid, dict_name, border) = if index.is_multiple_of(2) {
        (
            "aprilgrid",
            TouchingGrid::aprilgrid(6, 0.088, 0.3),
            "apriltag_36h11",
            2,
        )
    } else {
        (
            "aruco_chessboard",
            TouchingGrid::aruco_chessboard(7, 5, 0.06),
            "4x4_50",
            1,
        )
    };
    let camera = &cam.camera;
    let [x0, y0, x1, y1] = grid.paper;
    let span = draw.range(0.35, 0.9);
    let mut range_m = camera.fx * (x1 - x0) / (span * f64::from(camera.width));
    let (tilt_deg, tilt_axis_deg, roll_deg) = (
        draw.range(0.0, 40.0),
        draw.range(0.0, 360.0),
        draw.range(0.0, 360.0),
    );
    let rotation = orientation(tilt_deg, tilt_axis_deg, roll_deg);
    let paper = [(x0, y1), (x1, y1), (x1, y0), (x0, y0)];
    let (_, pose) = place(&mut draw, camera, &mut range_m, rotation, false, |pose| {
        let c = paper.map(|(x, y)| {
            camera
                .project(&pose.transform_point(&nalgebra::Point3::new(x, y, 0.0)))
                .unwrap_or(Point2::new(f64::NAN, f64::NAN))
        });
        fits(camera, &c)
    });
    let (mut scene, mut params) = scene_model(&mut draw, camera, 0.33, 40, 0.2, None);
    scene.supersampling = 4;
    let render_seed = seed
        .wrapping_mul(1_000_003)
        .wrapping_add((3 << 32) + index as u64);
    params["kind"] = json!(kind);
    params["range_m"] = json!(range_m);
    params["tilt_deg"] = json!(tilt_deg);
    params["render_seed"] = json!(render_seed);
    let (image, truth) = cam
        .renderer
        .visual(&grid, &pose, &scene, render_seed)
        .expect("render");
    let file = format!("board_{index:04}.png");
    let entry = json!({
        "file": file, "family": kind, "camera": cam.name, "width": camera.width,
        "height": camera.height, "dict": dict_name, "border": border,
        "markers": marker_entries(&truth), "params": params,
    });
    (file, image.to_png(), entry)
}

struct Args {
    dir: PathBuf,
    count: usize,
    empty: usize,
    seed: u64,
    extra: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut args = std::env::args().skip(1);
    let mut dir = None;
    let (mut count, mut empty, mut seed, mut extra) = (360, 60, 4, false);
    while let Some(a) = args.next() {
        let mut number = |name: &str| -> Result<u64, String> {
            args.next()
                .and_then(|v| v.parse().ok())
                .ok_or(format!("{name} needs a whole number"))
        };
        match a.as_str() {
            "--count" => count = number("--count")? as usize,
            "--empty" => empty = number("--empty")? as usize,
            "--seed" => seed = number("--seed")?,
            "--extra" => extra = true,
            _ if a.starts_with("--") => return Err(format!("unknown option {a}")),
            _ if dir.is_none() => dir = Some(PathBuf::from(a)),
            _ => return Err(format!("unexpected argument {a}")),
        }
    }
    Ok(Args {
        dir: dir.ok_or("the output directory is required")?,
        count,
        empty,
        seed,
        extra,
    })
}

fn write(path: &Path, bytes: &[u8]) {
    if let Err(e) = std::fs::write(path, bytes) {
        eprintln!("error: {}: {e}", path.display());
        std::process::exit(1);
    }
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!(
                "error: {e}\nusage: bench_scenes DIR [--count N (360)] [--empty M (60)] [--seed S (4)] [--extra]"
            );
            std::process::exit(2);
        }
    };
    if let Err(e) = std::fs::create_dir_all(&args.dir) {
        eprintln!("error: {}: {e}", args.dir.display());
        std::process::exit(1);
    }
    let cam = |name, camera: Camera| Cam {
        name,
        camera,
        renderer: Renderer::new(camera).expect("preset camera"),
    };
    let cams = [
        cam("visual", Camera::visual_preset()),
        cam("thermal", Camera::thermal_preset()),
    ];
    for c in &cams {
        write(
            &args.dir.join(format!("{}.yaml", c.name)),
            artuga::formats::camera_file::to_opencv_yaml(&c.camera).as_bytes(),
        );
    }
    // With --extra: the weak-dictionary and board scenes instead, into DIR/extra.
    type Scene = fn(usize, u64, &[Cam; 2]) -> (String, Vec<u8>, Value);
    let (dir, jobs): (PathBuf, Vec<(Scene, usize)>) = if args.extra {
        let families: [(Scene, usize); 2] = [(weak_scene, EXTRA_WEAK), (board_scene, EXTRA_BOARDS)];
        let jobs = families
            .iter()
            .flat_map(|&(f, n)| (0..n).map(move |i| (f, i)))
            .collect();
        (args.dir.join("extra"), jobs)
    } else {
        let jobs = (0..args.count)
            .map(|i| (marker_scene as Scene, i))
            .chain((0..args.empty).map(|i| (empty_scene as Scene, i)))
            .collect();
        (args.dir.clone(), jobs)
    };
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: {}: {e}", dir.display());
        std::process::exit(1);
    }
    let total = jobs.len();
    let next = AtomicUsize::new(0);
    let entries: Mutex<Vec<Option<Value>>> = Mutex::new(vec![None; total]);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let started = std::time::Instant::now();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= total {
                        break;
                    }
                    let (scene, i) = jobs[k];
                    let (file, png, entry) = scene(i, args.seed, &cams);
                    write(&dir.join(&file), &png);
                    entries.lock().expect("no panic while locked")[k] = Some(entry);
                }
            });
        }
    });
    let entries: Vec<Value> = entries
        .into_inner()
        .expect("no panic while locked")
        .into_iter()
        .map(|e| e.expect("every scene rendered"))
        .collect();
    let text = serde_json::to_string_pretty(&entries).expect("JSON");
    write(&dir.join("truth.json"), text.as_bytes());
    if args.extra {
        println!(
            "{EXTRA_WEAK} weak-dictionary and {EXTRA_BOARDS} board scenes in {} ({:.1} s)",
            dir.display(),
            started.elapsed().as_secs_f64()
        );
        return;
    }
    println!(
        "{} marker scenes and {} empty scenes in {} ({:.1} s)",
        args.count,
        args.empty,
        args.dir.display(),
        started.elapsed().as_secs_f64()
    );
}

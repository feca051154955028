//! The synthetic camera against independent computations: ground-truth corners are the
//! camera's projection of the pose; rendered intensities follow the scene's reflectances and
//! temperatures; edge pixels carry their area coverage; renders are seeded and deterministic.

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::builtin;
use artuga::model::heat::{COUNTS_PER_KELVIN, apparent_c, cork_surface_c};
use artuga::model::marker::Marker;
use artuga::model::target::{Surface, Target};
use artuga::simulation::render::{
    Background, Glare, KitTarget, Palette, RenderError, Renderer, ThermalImage, ThermalOutput,
    ThermalScene, VisualScene,
};
use nalgebra::{Point2, Point3, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn marker(dict: &str, id: usize) -> Marker {
    Marker::new(builtin(dict).unwrap(), id, 220.0, 1, 1).unwrap()
}

/// The ROS aruco_detect test camera (realistic distortion), from
/// `../shared/realdata/ubiquity_fiducials/groundtruth.json` (tests/data/ubiquity_camera.yml).
fn distorted_camera() -> Camera {
    artuga::formats::camera_file::parse(
        "ubiquity_camera.yml",
        include_str!("data/ubiquity_camera.yml"),
    )
    .unwrap()
}

fn tilted(distance: f64, about_x_deg: f64, about_y_deg: f64) -> CameraFromTarget {
    CameraFromTarget::frontal(0.02, -0.01, distance).rotated_in_target(
        UnitQuaternion::from_euler_angles(about_x_deg.to_radians(), about_y_deg.to_radians(), 0.3),
    )
}

/// Where the ray of pixel `px` meets the target plane, in target coordinates (metres), computed
/// independently of the renderer's lens lookup.
fn pixel_on_target(
    camera: &Camera,
    pose: &CameraFromTarget,
    px: Point2<f64>,
) -> Option<Point2<f64>> {
    let n = camera.pixel_to_normalized(px);
    let inverse = pose.0.inverse();
    let origin = inverse.transform_point(&Point3::origin());
    let direction = inverse.transform_vector(&Vector3::new(n.x, n.y, 1.0));
    if direction.z.abs() < 1e-12 {
        return None;
    }
    let s = -origin.z / direction.z;
    (s > 0.0).then(|| Point2::new(origin.x + s * direction.x, origin.y + s * direction.y))
}

#[test]
fn ground_truth_corners_are_the_projected_pose() {
    let m = marker("4x4_50", 7);
    for (camera, pose) in [
        (
            Camera::visual_preset(),
            CameraFromTarget::frontal(0.0, 0.0, 1.0),
        ),
        (Camera::visual_preset(), tilted(1.5, 40.0, -20.0)),
        (Camera::thermal_preset(), tilted(2.0, -30.0, 45.0)),
        (distorted_camera(), tilted(0.8, 25.0, 30.0)),
    ] {
        let renderer = Renderer::new(camera).unwrap();
        let (image, truth) = renderer
            .visual(&m, &pose, &VisualScene::default(), 1)
            .unwrap();
        assert_eq!((image.width, image.height), (camera.width, camera.height));
        assert_eq!(truth.ids, vec![7]);
        assert_eq!(truth.visible, vec![true]);
        assert_eq!(truth.camera_from_target, pose);
        for (k, c) in m.corners_mm().iter().enumerate() {
            let p = pose.transform_point(&Point3::new(c.x / 1000.0, c.y / 1000.0, 0.0));
            assert_eq!(truth.corners_px[0][k], camera.project(&p).unwrap());
        }
    }
    // Frontal and upright: OpenCV's order runs clockwise in the image from the top-left.
    let camera = Camera::visual_preset();
    let (_, t) = Renderer::new(camera)
        .unwrap()
        .visual(
            &m,
            &CameraFromTarget::frontal(0.0, 0.0, 1.0),
            &VisualScene::default(),
            0,
        )
        .unwrap();
    let c = t.corners_px[0];
    let half = 0.11 * camera.fx;
    assert!((c[0] - Point2::new(camera.cx - half, camera.cy - half)).norm() < 1e-9);
    assert!((c[2] - Point2::new(camera.cx + half, camera.cy + half)).norm() < 1e-9);
    assert!(c[1].x > c[0].x && c[3].y > c[0].y);
}

/// Per class (black cells, white cells and quiet zone, background), the mean of the pixels
/// whose whole footprint is well inside one class.
fn class_means(camera: &Camera, pose: &CameraFromTarget, m: &Marker, image: &[u8]) -> [f64; 3] {
    let mut sums = [(0.0, 0usize); 3];
    let cell = m.cell_mm() / 1000.0;
    let half = m.extent_mm() / 2000.0;
    for v in (0..camera.height).step_by(5) {
        for u in (0..camera.width).step_by(5) {
            let px = Point2::new(f64::from(u), f64::from(v));
            // The footprint of a 5 × 5 px neighbourhood on the plane.
            let around: Option<Vec<Point2<f64>>> = [
                (-2.5, -2.5),
                (2.5, -2.5),
                (2.5, 2.5),
                (-2.5, 2.5),
                (0.0, 0.0),
            ]
            .iter()
            .map(|(du, dv)| pixel_on_target(camera, pose, px + nalgebra::Vector2::new(*du, *dv)))
            .collect();
            let Some(around) = around else { continue };
            let classes: Vec<usize> = around
                .iter()
                .map(|p| match m.surface(p.x, p.y) {
                    Some(Surface::InkBlack) => 0,
                    Some(_) => 1,
                    None => 2,
                })
                .collect();
            let cells: Vec<(i64, i64)> = around
                .iter()
                .map(|p| {
                    (
                        ((p.x + half) / cell).floor() as i64,
                        ((half - p.y) / cell).floor() as i64,
                    )
                })
                .collect();
            let one_cell = cells.iter().all(|c| *c == cells[0]);
            let outside = classes.iter().all(|&c| c == 2);
            if classes.iter().all(|&c| c == classes[0]) && (one_cell || outside) {
                let s = &mut sums[classes[0]];
                s.0 += f64::from(image[(v * camera.width + u) as usize]);
                s.1 += 1;
            }
        }
    }
    sums.map(|(s, n)| {
        assert!(n > 20, "too few pixels in a class");
        s / n as f64
    })
}

#[test]
fn intensities_follow_the_reflectances_inside_and_outside_the_border() {
    let m = marker("6x6_250", 17);
    for (camera, pose, illumination) in [
        (
            Camera::visual_preset(),
            CameraFromTarget::frontal(0.0, 0.0, 1.2),
            1.0,
        ),
        (Camera::visual_preset(), tilted(1.0, 45.0, 10.0), 1.0),
        (distorted_camera(), tilted(1.5, -20.0, 35.0), 0.3),
    ] {
        let scene = VisualScene {
            illumination,
            ..VisualScene::default()
        };
        let (image, _) = Renderer::new(camera)
            .unwrap()
            .visual(&m, &pose, &scene, 0)
            .unwrap();
        let [black, white, background] = class_means(&camera, &pose, &m, &image.data);
        let dn = |r: f64| 255.0 * illumination * r;
        assert!(
            (black - dn(0.1)).abs() <= 0.51,
            "black {black} vs {}",
            dn(0.1)
        );
        assert!(
            (white - dn(0.9)).abs() <= 0.51,
            "white {white} vs {}",
            dn(0.9)
        );
        assert!(
            (background - dn(0.5)).abs() <= 0.51,
            "background {background}"
        );
    }
}

/// A half-plane target: white where (x, y)·normal > offset, black elsewhere, 10 m wide.
struct HalfPlane {
    normal: (f64, f64),
    offset: f64,
}

impl Target for HalfPlane {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        if x_m.abs() > 5.0 || y_m.abs() > 5.0 {
            return None;
        }
        Some(if x_m * self.normal.0 + y_m * self.normal.1 > self.offset {
            Surface::PaperWhite
        } else {
            Surface::InkBlack
        })
    }
    fn uniform(&self, x0_m: f64, y0_m: f64, x1_m: f64, y1_m: f64) -> Option<Option<Surface>> {
        // A box is one colour when all its corners are on one side of the edge.
        let sides: Vec<bool> = [(x0_m, y0_m), (x1_m, y0_m), (x1_m, y1_m), (x0_m, y1_m)]
            .iter()
            .map(|(x, y)| self.surface(*x, *y) == Some(Surface::PaperWhite))
            .collect();
        let inside = [x0_m, x1_m, y0_m, y1_m].iter().all(|v| v.abs() <= 5.0);
        (inside && sides.iter().all(|&s| s == sides[0])).then(|| self.surface(x0_m, y0_m))
    }
    fn ids(&self) -> Vec<usize> {
        Vec::new()
    }
    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        Vec::new()
    }
}

/// Exact area of the rectangle [x0, x1] × [y0, y1] where a·x + b·y > c (clipping by the
/// half-plane, then the shoelace formula).
fn exact_area(rect: [f64; 4], a: f64, b: f64, c: f64) -> f64 {
    let [x0, y0, x1, y1] = rect;
    let corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
    let side = |p: (f64, f64)| a * p.0 + b * p.1 - c;
    let mut clipped = Vec::new();
    for i in 0..4 {
        let (p, q) = (corners[i], corners[(i + 1) % 4]);
        let (fp, fq) = (side(p), side(q));
        if fp > 0.0 {
            clipped.push(p);
        }
        if (fp > 0.0) != (fq > 0.0) {
            let t = fp / (fp - fq);
            clipped.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    let n = clipped.len();
    (0..n)
        .map(|i| {
            let (p, q) = (clipped[i], clipped[(i + 1) % n]);
            p.0 * q.1 - q.0 * p.1
        })
        .sum::<f64>()
        .abs()
        / 2.0
}

/// Coverage errors of k × k supersampling against exact areas, for straight edges at 72 angles
/// (0.37° + 5° steps) × 15 offsets through a 41 × 41 px frontal view (1 px = 1 mm):
/// (max and RMS per-pixel error, max |edge displacement| in px, max |displacement| for
/// axis-aligned edges). The displacement is the whole image's coverage error divided by the
/// edge's length: how far the rendered edge sits from the true one on average.
fn coverage_errors(k: u32) -> (f64, f64, f64, f64) {
    let camera = Camera::new(41, 41, 1000.0, 1000.0, 20.0, 20.0, [0.0; 5]).unwrap();
    let renderer = Renderer::new(camera).unwrap();
    let pose = CameraFromTarget::frontal(0.0, 0.0, 1.0);
    let (mut worst, mut sum, mut n, mut shift, mut shift_axis) = (0.0f64, 0.0, 0, 0.0f64, 0.0f64);
    let mut run = |angle: f64, offset_px: f64, axis: bool| {
        let normal = (angle.cos(), angle.sin());
        let target = HalfPlane {
            normal,
            offset: offset_px / 1000.0,
        };
        let values = renderer
            .coverage_image(
                &target,
                &pose,
                k,
                &|s| if s == Surface::PaperWhite { 1.0 } else { 0.0 },
                Background::Constant(0.0),
            )
            .unwrap();
        // Target (x, y) is pixel (20 + 1000 x, 20 − 1000 y): in pixel offsets from the centre
        // the white side is a·du − b·dv > offset.
        let (a, b) = (normal.0, -normal.1);
        for (index, got) in values.iter().enumerate() {
            let (du, dv) = ((index % 41) as f64 - 20.0, (index / 41) as f64 - 20.0);
            // Pixels farther than half a diagonal from the edge are entirely on one side.
            let distance = a * du + b * dv - offset_px;
            let exact = if distance.abs() > 0.71 {
                if distance > 0.0 { 1.0 } else { 0.0 }
            } else {
                exact_area([du - 0.5, dv - 0.5, du + 0.5, dv + 0.5], a, b, offset_px)
            };
            if exact > 0.0 && exact < 1.0 || (got - exact).abs() > 1e-12 {
                worst = worst.max((got - exact).abs());
                sum += (got - exact).powi(2);
                n += 1;
            }
        }
        let total: f64 = values.iter().sum();
        let exact_total = exact_area([-20.5, -20.5, 20.5, 20.5], a, b, offset_px);
        // The edge's length inside the image: the area's derivative along the normal.
        let length = (exact_area([-20.5, -20.5, 20.5, 20.5], a, b, offset_px - 1e-4)
            - exact_area([-20.5, -20.5, 20.5, 20.5], a, b, offset_px + 1e-4))
            / 2e-4;
        let displacement = ((total - exact_total) / length).abs();
        if axis {
            shift_axis = shift_axis.max(displacement);
        } else {
            shift = shift.max(displacement);
        }
    };
    for angle_step in 0..72 {
        for offset_step in 0..15 {
            let angle = (angle_step as f64 * 5.0 + 0.37).to_radians();
            run(angle, -0.7 + 0.1 * offset_step as f64, false);
        }
    }
    for quarter in 0..4 {
        for offset_step in 0..16 {
            let angle = f64::from(quarter) * std::f64::consts::FRAC_PI_2;
            run(angle, -0.5 + offset_step as f64 / 15.0, true);
        }
    }
    (worst, (sum / f64::from(n)).sqrt(), shift, shift_axis)
}

#[test]
fn a_half_covered_pixel_has_half_the_contrast() {
    // The edge through the pixel centre, axis-aligned: exactly half the samples.
    let camera = Camera::new(21, 21, 1000.0, 1000.0, 10.0, 10.0, [0.0; 5]).unwrap();
    let target = HalfPlane {
        normal: (1.0, 0.0),
        offset: 0.0,
    };
    let pose = CameraFromTarget::frontal(0.0, 0.0, 1.0);
    let (image, _) = Renderer::new(camera)
        .unwrap()
        .visual(&target, &pose, &VisualScene::default(), 0)
        .unwrap();
    let row = &image.data[10 * 21..11 * 21];
    assert_eq!(row[9], 26); // 0.1 × 255 = 25.5
    assert_eq!(row[10], 128); // (25.5 + 229.5) / 2
    assert_eq!(row[11], 230); // 0.9 × 255 = 229.5
    // Every angle and offset: the coverage estimate against the exact area. Point sampling
    // cannot do much better per pixel (the half-plane discrepancy of 16 points is ~0.1), but
    // the edge as a whole sits where it should: axis-aligned edges to 1/(2k²) px (the k²
    // distinct offsets of the rotated-grid pattern), other edges far better.
    for (k, max, rms, shift, shift_axis) in [
        (4, 0.15, 0.033, 0.02, 1.0 / 32.0),
        (8, 0.07, 0.013, 0.01, 1.0 / 128.0),
    ] {
        let (w, r, s, sa) = coverage_errors(k);
        println!(
            "coverage error, {k}x{k} samples: per pixel max {w:.4} rms {r:.4}; edge displacement max {s:.4} px, axis-aligned max {sa:.4} px"
        );
        assert!(w <= max && r <= rms, "{k}x{k}: max {w} rms {r}");
        assert!(
            s <= shift && sa <= shift_axis + 1e-9,
            "{k}x{k}: displacement {s}, axis-aligned {sa}"
        );
    }
}

#[test]
fn same_seed_same_bytes_other_seed_other_noise() {
    let m = marker("apriltag_36h11", 5);
    let camera = Camera::thermal_preset();
    let renderer = Renderer::new(camera).unwrap();
    let pose = tilted(1.0, 20.0, 10.0);
    let scene = VisualScene {
        clutter: 30,
        glare: Some(Glare::default()),
        blur_sigma_px: 0.8,
        noise_sigma: 3.0,
        shot_noise: 0.05,
        illumination: 0.7,
        ..VisualScene::default()
    };
    let (a, _) = renderer.visual(&m, &pose, &scene, 42).unwrap();
    let (b, _) = renderer.visual(&m, &pose, &scene, 42).unwrap();
    assert_eq!(a.to_png(), b.to_png());
    let (c, _) = renderer.visual(&m, &pose, &scene, 43).unwrap();
    let differing = a.data.iter().zip(&c.data).filter(|(x, y)| x != y).count();
    assert!(
        differing > a.data.len() / 2,
        "only {differing} pixels differ"
    );
    // Noise of the requested size: the clean render differs from the noisy one by about σ.
    let clean_scene = VisualScene {
        noise_sigma: 3.0,
        shot_noise: 0.0,
        clutter: 0,
        glare: None,
        blur_sigma_px: 0.0,
        illumination: 1.0,
        ..VisualScene::default()
    };
    let (noisy, _) = renderer.visual(&m, &pose, &clean_scene, 1).unwrap();
    let (clean, _) = renderer
        .visual(&m, &pose, &VisualScene::default(), 1)
        .unwrap();
    let n = noisy.data.len() as f64;
    let var = noisy
        .data
        .iter()
        .zip(&clean.data)
        .map(|(x, y)| (f64::from(*x) - f64::from(*y)).powi(2))
        .sum::<f64>()
        / n;
    assert!((var.sqrt() - 3.0).abs() < 0.1, "noise σ {}", var.sqrt());
}

#[test]
fn glare_saturates_and_dark_scenes_are_dark() {
    let m = marker("4x4_50", 0);
    let camera = Camera::thermal_preset();
    let renderer = Renderer::new(camera).unwrap();
    let pose = CameraFromTarget::frontal(0.0, 0.0, 1.0);
    let glare = VisualScene {
        glare: Some(Glare {
            centre_px: Some([100.0, 100.0]),
            ..Glare::default()
        }),
        ..VisualScene::default()
    };
    let (image, _) = renderer.visual(&m, &pose, &glare, 0).unwrap();
    assert_eq!(image.data[100 * 640 + 100], 255);
    let dark = VisualScene {
        illumination: 0.1,
        ..VisualScene::default()
    };
    let (image, _) = renderer.visual(&m, &pose, &dark, 0).unwrap();
    assert!(
        image.data.iter().all(|&v| v <= 23),
        "max {:?}",
        image.data.iter().max()
    );
}

fn kit() -> Kit {
    Kit::new(&ArtugaParams::default()).unwrap()
}

#[test]
fn thermal_radiometric_output_reads_the_scene_temperatures() {
    let kit = KitTarget::new(&kit());
    let scene = ThermalScene {
        output: ThermalOutput::Radiometric16,
        ..ThermalScene::for_kit(&kit, 20.0)
    };
    let camera = Camera::thermal_preset();
    let pose = CameraFromTarget::frontal(0.0, 0.0, 0.6);
    let (image, truth) = Renderer::new(camera)
        .unwrap()
        .thermal(&kit, &pose, &scene, 3)
        .unwrap();
    let ThermalImage::Radiometric(image) = image else {
        panic!("16-bit output expected");
    };
    let at =
        |u: f64, v: f64| image.data[(v.round() as u32 * image.width + u.round() as u32) as usize];
    let kelvin = |c: f64| ((c + 273.15) * COUNTS_PER_KELVIN).round() as u16;
    // The corner of the image is ambient air, exactly.
    assert_eq!(at(0.0, 0.0), kelvin(20.0));
    let (min, max) = (
        *image.data.iter().min().unwrap(),
        *image.data.iter().max().unwrap(),
    );
    assert_eq!(min, kelvin(20.0));
    // The tape as read (the hottest surface) is the scene's hot temperature.
    assert!(
        max <= kelvin(scene.hot_c) && max >= kelvin(scene.hot_c - 0.5),
        "max {max}"
    );
    // The centre of the top-left border cell is cork, well inside it the blur has not reached.
    let c = truth.corners_px[0];
    let cell = (c[1].x - c[0].x) / 6.0;
    let cork = at(c[0].x + cell / 2.0, c[0].y + cell / 2.0);
    let expected = kelvin(scene.cold_c);
    assert!(cork.abs_diff(expected) <= 30, "cork {cork} vs {expected}");
    // The cork's surface rise of SENSORS.md (45.0 °C), read through its paint's emissivity.
    assert!((scene.cold_c - apparent_c(cork_surface_c(90.0, 20.0, 6.0), 20.0, 0.95)).abs() < 1e-9);
    // Mid quiet zone: taped aluminium, a little below the bed (tape drop and emissivity).
    let tape = at(c[0].x - cell / 2.0, (c[0].y + c[3].y) / 2.0);
    assert!(tape.abs_diff(kelvin(scene.hot_c)) <= 30, "tape {tape}");
}

#[test]
fn black_hot_is_white_hot_inverted() {
    let kit = KitTarget::new(&kit());
    let camera = Camera::thermal_preset();
    let renderer = Renderer::new(camera).unwrap();
    let pose = tilted(1.2, 30.0, -15.0);
    let white = ThermalScene {
        netd_k: 0.05,
        ..ThermalScene::for_kit(&kit, 15.0)
    };
    let black = ThermalScene {
        palette: Palette::BlackHot,
        ..white.clone()
    };
    let (ThermalImage::Display(w), tw) = renderer.thermal(&kit, &pose, &white, 9).unwrap() else {
        panic!("8-bit expected");
    };
    let (ThermalImage::Display(b), tb) = renderer.thermal(&kit, &pose, &black, 9).unwrap() else {
        panic!("8-bit expected");
    };
    assert_eq!(tw, tb);
    assert!(
        w.data
            .iter()
            .zip(&b.data)
            .all(|(x, y)| u16::from(*x) + u16::from(*y) == 255)
    );
    // White-hot: the plate is brighter than the ambient background.
    assert!(w.data[(tw.corners_px[0][0].y as u32 * 640 + 320) as usize] > w.data[0]);
    let one = ThermalImage::Display(w.clone()).to_png();
    assert_eq!(one, ThermalImage::Display(w).to_png());
}

#[test]
fn kit_in_the_visual_camera_shows_tape_cork_and_bare_aluminium() {
    let kit = kit();
    let target = KitTarget::new(&kit);
    let camera = Camera::visual_preset();
    let pose = CameraFromTarget::frontal(0.0, 0.0, 0.5);
    let (image, truth) = Renderer::new(camera)
        .unwrap()
        .visual(&target, &pose, &VisualScene::default(), 0)
        .unwrap();
    let mut counts = std::collections::BTreeMap::new();
    for v in &image.data {
        *counts.entry(*v).or_insert(0usize) += 1;
    }
    // White tape 230, black cork 26, background 128, bare aluminium (0.6) 153 in the tape inset.
    for level in [230u8, 26, 128, 153] {
        assert!(
            counts.get(&level).copied().unwrap_or(0) > 500,
            "level {level}: {counts:?}"
        );
    }
    assert_eq!(truth.ids, vec![kit.marker.as_ref().unwrap().id()]);
}

#[test]
fn targets_behind_or_seen_from_the_back_are_not_drawn() {
    let m = marker("4x4_50", 1);
    let camera = Camera::thermal_preset();
    let renderer = Renderer::new(camera).unwrap();
    let back = CameraFromTarget::frontal(0.0, 0.0, 1.0).rotated_in_target(
        UnitQuaternion::from_euler_angles(0.0, std::f64::consts::PI, 0.0),
    );
    let behind = CameraFromTarget::frontal(0.0, 0.0, -1.0);
    for pose in [back, behind] {
        let (image, truth) = renderer
            .visual(&m, &pose, &VisualScene::default(), 0)
            .unwrap();
        assert!(image.data.iter().all(|&v| v == 128));
        assert_eq!(truth.visible, vec![false]);
    }
}

#[test]
fn absurd_configs_are_refused() {
    let huge = Camera::new(20_000, 10_000, 1e4, 1e4, 1e4, 5e3, [0.0; 5]).unwrap();
    assert!(matches!(
        Renderer::new(huge),
        Err(RenderError::TooLarge {
            width: 20_000,
            height: 10_000
        })
    ));
    let m = marker("4x4_50", 1);
    let renderer = Renderer::new(Camera::new(8, 8, 8.0, 8.0, 3.5, 3.5, [0.0; 5]).unwrap()).unwrap();
    let pose = CameraFromTarget::frontal(0.0, 0.0, 1.0);
    for (scene, field) in [
        (
            VisualScene {
                supersampling: 0,
                ..VisualScene::default()
            },
            "supersampling",
        ),
        (
            VisualScene {
                supersampling: 17,
                ..VisualScene::default()
            },
            "supersampling",
        ),
        (
            VisualScene {
                blur_sigma_px: -0.5,
                ..VisualScene::default()
            },
            "blur-sigma-px",
        ),
        (
            VisualScene {
                noise_sigma: -1.0,
                ..VisualScene::default()
            },
            "noise-sigma",
        ),
    ] {
        let e = renderer.visual(&m, &pose, &scene, 0).unwrap_err();
        assert!(e.to_string().starts_with(field), "{e}");
    }
    let bad = ThermalScene {
        heat_spread: -1.0,
        ..ThermalScene::default()
    };
    assert!(renderer.thermal(&m, &pose, &bad, 0).is_err());
    let mut camera = Camera::thermal_preset();
    camera.fx = f64::NAN;
    assert!(
        Renderer::new(camera)
            .unwrap_err()
            .to_string()
            .starts_with("fx: NaN")
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn any_pose_renders_without_panic_and_truth_is_the_projection(
        rx in -3.2f64..3.2, ry in -3.2f64..3.2, rz in -3.2f64..3.2,
        tx in -2.0f64..2.0, ty in -2.0f64..2.0, tz in -1.0f64..6.0, seed in 0u64..1000,
    ) {
        let m = marker("4x4_50", 2);
        let camera = Camera::new(96, 72, 90.0, 90.0, 47.5, 35.5, [0.05, -0.02, 0.001, 0.0, 0.0]).unwrap();
        let pose = CameraFromTarget::from_rvec_tvec(Vector3::new(rx, ry, rz), Vector3::new(tx, ty, tz));
        let scene = VisualScene { noise_sigma: 2.0, clutter: 5, ..VisualScene::default() };
        let (image, truth) = Renderer::new(camera).unwrap().visual(&m, &pose, &scene, seed).unwrap();
        prop_assert_eq!(image.data.len(), 96 * 72);
        for (k, c) in m.corners_mm().iter().enumerate() {
            let p = pose.transform_point(&Point3::new(c.x / 1000.0, c.y / 1000.0, 0.0));
            match camera.project(&p) {
                Some(px) => prop_assert_eq!(truth.corners_px[0][k], px),
                None => prop_assert!(truth.corners_px[0][k].x.is_nan() && !truth.visible[0]),
            }
        }
    }
}

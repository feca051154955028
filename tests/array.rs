//! The spatial array: pose-table consistency with the body model, and the trackers on renders
//! of the default array.

use artuga::designs::array::pose_table::{MapMarker, parse_map, to_json};
use artuga::designs::array::visibility::viewpoint;
use artuga::designs::array::{ArraySpec, MarkerArray, body, look_at};
use artuga::estimation::track::{Method, TrackConfig, track};
use artuga::model::camera::Camera;
use artuga::sensing::detect::{DetectorConfig, detect};
use artuga::simulation::render::{Renderer, VisualScene};
use nalgebra::{Isometry3, Point3};

fn array() -> MarkerArray {
    MarkerArray::new(&ArraySpec::default()).unwrap()
}

fn map(a: &MarkerArray) -> Vec<MapMarker> {
    parse_map("array.json", &String::from_utf8(to_json(a)).unwrap())
        .unwrap()
        .0
}

/// The paper's camera: 752 × 480, 64° horizontal field of view.
fn camera() -> Camera {
    Camera::from_hfov(752, 480, 64.0).unwrap()
}

#[test]
fn corners_from_the_pose_table_lie_on_the_body_faces() {
    use parry3d::query::PointQuery;
    let a = array();
    let mesh = body::body_mesh(&a);
    let vertices = mesh
        .vertices
        .iter()
        .map(|p| parry3d::math::Point::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    let trimesh = parry3d::shape::TriMesh::new(vertices, mesh.triangles.clone()).unwrap();
    let identity = parry3d::math::Isometry::identity();
    let mut worst: f64 = 0.0;
    for m in &a.markers {
        let inverse = m.marker_from_g() * m.g_from_marker;
        assert!((inverse.to_homogeneous() - nalgebra::Matrix4::identity()).norm() < 1e-12);
        // The marker is the plate's outer face: one plate thickness out from its body face.
        for c in m.plate_corners_g().iter().chain(m.corners_g().iter()) {
            let on_face = (c.coords * 1000.0) - m.normal() * a.plate_thickness_mm;
            let q = parry3d::math::Point::new(on_face.x as f32, on_face.y as f32, on_face.z as f32);
            let d = f64::from(trimesh.distance_to_point(&identity, &q, false));
            worst = worst.max(d);
        }
    }
    println!("largest corner-to-face distance {worst:.5} mm");
    // f32 geometry of parry3d at 250 mm: ~3e-5 mm resolution; the bound is 0.01 mm.
    assert!(worst < 0.01, "{worst} mm");
}

fn views() -> Vec<(Point3<f64>, Isometry3<f64>)> {
    let target = Point3::new(0.0, 0.0, 0.06);
    (0..20)
        .map(|k| {
            let elevation = [30.0, 45.0, 60.0, 75.0][k % 4];
            let azimuth = 18.0 * k as f64 + 5.0;
            let c = viewpoint(1.0, elevation, azimuth) + target.coords;
            (c, look_at(&c, &target))
        })
        .collect()
}

/// Renders the 20 views with `cam` (noise σ = 1 DN), tracks with both methods; returns the
/// worst position error of each (m; the average method's over the images that pass its sanity
/// check), the markers per image and the number of images the sanity check rejected.
fn round_trip(cam: Camera) -> (f64, f64, f64, usize) {
    let a = array();
    let m = map(&a);
    let renderer = Renderer::new(cam).unwrap();
    let dictionary = artuga::model::dictionary::builtin("4x4_50").unwrap();
    let scene = VisualScene {
        noise_sigma: 1.0,
        ..VisualScene::default()
    };
    let (mut worst_joint, mut worst_average): (f64, f64) = (0.0, 0.0);
    let mut markers_seen = 0;
    let mut rejected = 0;
    for (k, (position, c_from_g)) in views().iter().enumerate() {
        let planes = a.placed(c_from_g, &|_, _| 1.0);
        let (image, _) = renderer.visual_planes(&planes, &scene, k as u64).unwrap();
        let found = detect(&image, &dictionary, &DetectorConfig::default());
        assert!(!found.is_empty(), "view {k}: no marker found");
        markers_seen += found.len();
        for (method, worst) in [
            (Method::Joint, &mut worst_joint),
            (Method::Average, &mut worst_average),
        ] {
            let config = TrackConfig {
                method,
                ..TrackConfig::default()
            };
            let r = track(&found, &m, &cam, &config).expect("a pose");
            if r.failed_sanity {
                rejected += 1;
                continue;
            }
            *worst = worst.max((r.camera_position() - position).norm());
        }
    }
    (
        worst_joint,
        worst_average,
        markers_seen as f64 / 20.0,
        rejected,
    )
}

#[test]
fn both_trackers_recover_the_camera_at_one_metre() {
    let (joint, average, per_image, rejected) = round_trip(Camera::visual_preset());
    println!(
        "visual preset, 20 views at 1 m: {per_image:.2} markers per image; worst error joint {:.2} mm, average {:.2} mm; {rejected} rejected by the sanity check",
        joint * 1000.0,
        average * 1000.0
    );
    // The bound: 5 mm at 1 m, both methods, on every view.
    assert_eq!(rejected, 0);
    assert!(joint < 0.005 && average < 0.005);
}

#[test]
fn the_joint_tracker_meets_the_bound_with_the_papers_camera() {
    let (joint, average, per_image, rejected) = round_trip(camera());
    // Reported, not bounded: the paper's averaging of single-marker poses, whose error at this
    // resolution is dominated by the 77 and 90 mm markers (~45 px sides), and whose sanity check
    // rejects a view when one of them takes its mirrored pose.
    println!(
        "752x480 64 deg, 20 views at 1 m: {per_image:.2} markers per image; worst error joint {:.2} mm, average {:.2} mm; {rejected} rejected by the sanity check",
        joint * 1000.0,
        average * 1000.0
    );
    assert!(joint < 0.005);
}

#[test]
fn a_corrupted_marker_fails_the_sanity_check_and_is_dropped_by_the_joint_method() {
    let a = array();
    let m = map(&a);
    let cam = camera();
    let renderer = Renderer::new(cam).unwrap();
    let dictionary = artuga::model::dictionary::builtin("4x4_50").unwrap();
    let (position, c_from_g) = views()[2];
    let planes = a.placed(&c_from_g, &|_, _| 1.0);
    let (image, _) = renderer
        .visual_planes(&planes, &VisualScene::default(), 9)
        .unwrap();
    let mut found = detect(&image, &dictionary, &DetectorConfig::default());
    assert!(found.len() >= 3, "{} markers", found.len());
    // Corrupt one marker: its corners read one place round (its pose turns by 90°).
    found[0].corners.rotate_left(1);
    let average = track(
        &found,
        &m,
        &cam,
        &TrackConfig {
            method: Method::Average,
            ..TrackConfig::default()
        },
    )
    .unwrap();
    assert!(
        average.failed_sanity,
        "the corrupted frame passed the 15 % check"
    );
    let joint = track(&found, &m, &cam, &TrackConfig::default()).unwrap();
    assert!(
        joint.rejected.iter().any(|(id, _)| *id == found[0].id),
        "{:?}",
        joint.rejected
    );
    let error = (joint.camera_position() - position).norm();
    assert!(error < 0.005, "joint off by {:.1} mm", error * 1000.0);
}

/// The paper's experiment, two images per position (162 renders; the full run has 100): the
/// issue's targets on the joint method, an estimate in group (h), and the paper's qualitative
/// behaviour for the average method (its error grows with distance), which the joint method beats at 2.5 m.
#[test]
fn the_array_experiment_meets_its_targets() {
    use artuga::simulation::experiment::{ArrayExperiment, array};
    // The trackers' own accuracy: without the error budget (whose calibration and reference
    // errors would add a few mm to every figure, see docs/experiment-array.md).
    let config = ArrayExperiment {
        images: 2,
        budget: artuga::simulation::budget::ErrorBudget::none(),
        ..ArrayExperiment::default()
    };
    let results = array(&config, &mut |_, _| {}).unwrap();
    assert_eq!(results.len(), 9);
    let median = |r: f64, joint: bool| {
        let mut e: Vec<f64> = results
            .iter()
            .filter(|g| g.distance_m == r && g.label != "h")
            .flat_map(|g| {
                if joint {
                    g.joint.errors_m.clone()
                } else {
                    g.average.errors_m.clone()
                }
            })
            .collect();
        e.sort_by(f64::total_cmp);
        e[e.len() / 2]
    };
    let (j1, j25) = (median(1.0, true), median(2.5, true));
    let (a1, a15, a25) = (median(1.0, false), median(1.5, false), median(2.5, false));
    println!(
        "joint median {:.1} / {:.1} mm at 1 / 2.5 m; average {:.1} / {:.1} / {:.1} mm at 1 / 1.5 / 2.5 m",
        j1 * 1e3,
        j25 * 1e3,
        a1 * 1e3,
        a15 * 1e3,
        a25 * 1e3
    );
    assert!(j1 <= 0.005 && j25 <= 0.020);
    let h = results.iter().find(|g| g.label == "h").unwrap();
    assert!(!h.joint.errors_m.is_empty(), "no estimate in group (h)");
    assert!(
        a1 < a15 && a15 < a25,
        "average error should grow with distance"
    );
    assert!(a25 > j25);
}

/// Fills the part of `image` inside the convex polygon `poly` (clockwise or not) with `value`.
fn cover(image: &mut artuga::model::image::Gray8, poly: &[nalgebra::Point2<f64>], value: u8) {
    let w = image.width as usize;
    let inside = |x: f64, y: f64| {
        let signs: Vec<f64> = (0..poly.len())
            .map(|k| {
                let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
                (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x)
            })
            .collect();
        signs.iter().all(|&s| s >= 0.0) || signs.iter().all(|&s| s <= 0.0)
    };
    for (i, v) in image.data.iter_mut().enumerate() {
        if inside((i % w) as f64, (i / w) as f64) {
            *v = value;
        }
    }
}

/// #14: a marker half covered (by a dark hand, or a light card) must not move the array's
/// pose: every view of the visual preset at 1 m, the largest marker covered from one side to
/// its middle. The covered marker is either not reported or reported with every corner within
/// 3 px of the truth (a wrong reading otherwise), and the tracker (the default, joint, method)
/// stays within 1 mm of the truth (the bound). The paper's average of single-marker
/// poses is printed, not bounded (measured: 0.45 mm worst; 2.04 mm before the detector
/// refused quads with a corner under 25°, whose single poses disagreed on views 6 and 7).
#[test]
fn a_half_covered_marker_does_not_move_the_pose() {
    let a = array();
    let m = map(&a);
    let cam = Camera::visual_preset();
    let renderer = Renderer::new(cam).unwrap();
    let dictionary = artuga::model::dictionary::builtin("4x4_50").unwrap();
    let scene = VisualScene {
        noise_sigma: 1.0,
        ..VisualScene::default()
    };
    let mut worst: [f64; 2] = [0.0; 2];
    for (k, (position, c_from_g)) in views().iter().enumerate() {
        let planes = a.placed(c_from_g, &|_, _| 1.0);
        let (image, truths) = renderer.visual_planes(&planes, &scene, k as u64).unwrap();
        // The largest marker in view.
        let area =
            |c: &[nalgebra::Point2<f64>; 4]| 0.5 * ((c[2] - c[0]).perp(&(c[3] - c[1]))).abs();
        let Some(corners) = truths
            .iter()
            .filter(|t| t.visible.first() == Some(&true))
            .map(|t| t.corners_px[0])
            .max_by(|a, b| area(a).total_cmp(&area(b)))
        else {
            continue;
        };
        for (shade, value) in [("dark", 20u8), ("light", 230u8)] {
            let mut covered = image.clone();
            // From its top side down to the middle of its left and right sides, and a little
            // beyond the marker so the occluder is bigger than the half.
            let centre = corners
                .iter()
                .fold(nalgebra::Vector2::zeros(), |s, c| s + c.coords)
                / 4.0;
            let out = |p: nalgebra::Point2<f64>| p + (p.coords - centre) * 0.3;
            let half = [
                out(corners[0]),
                out(corners[1]),
                nalgebra::Point2::from((corners[1].coords + corners[2].coords) / 2.0),
                nalgebra::Point2::from((corners[3].coords + corners[0].coords) / 2.0),
            ];
            cover(&mut covered, &half, value);
            let found = detect(&covered, &dictionary, &DetectorConfig::default());
            let covered_id = truths
                .iter()
                .find(|t| t.corners_px[0] == corners)
                .map(|t| t.ids[0]);
            for d in found.iter().filter(|d| Some(d.id) == covered_id) {
                let off = d
                    .corners
                    .iter()
                    .zip(&corners)
                    .map(|(a, b)| (a - b).norm())
                    .fold(0.0, f64::max);
                assert!(
                    off < 3.0,
                    "view {k}, {shade} cover: the covered marker reported {off:.1} px off"
                );
            }
            for (n, method) in [Method::Joint, Method::Average].into_iter().enumerate() {
                let config = TrackConfig {
                    method,
                    ..TrackConfig::default()
                };
                let r = track(&found, &m, &cam, &config).expect("a pose");
                let error = (r.camera_position() - position).norm();
                worst[n] = worst[n].max(error);
            }
        }
    }
    println!(
        "half-covered marker, 20 views x 2 covers: worst error joint {:.2} mm, average {:.2} mm",
        worst[0] * 1000.0,
        worst[1] * 1000.0
    );
    assert!(
        worst[0] < 0.001,
        "joint tracker {:.2} mm off",
        worst[0] * 1000.0
    );
}

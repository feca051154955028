//! Round trips through the renderer: markers rendered at a grid of distances × yaws × tilts by
//! both of the paper's cameras are detected back with the right id and corners; the ArTuga stack
//! is read in a thermal render; poses are recovered with the paper's accuracy targets.

use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::builtin;
use artuga::model::marker::Marker;
use artuga::sensing::detect::{DetectorConfig, detect};
use artuga::sensing::pose::estimate_square;
use artuga::simulation::render::Renderer;
use artuga::simulation::render::thermal::ThermalScene;
use artuga::simulation::render::visual::VisualScene;
use nalgebra::{UnitQuaternion, Vector3};

fn pose(distance_m: f64, yaw_deg: f64, tilt_deg: f64) -> CameraFromTarget {
    CameraFromTarget::frontal(0.0, 0.0, distance_m).rotated_in_target(
        UnitQuaternion::from_euler_angles(tilt_deg.to_radians(), yaw_deg.to_radians(), 0.0),
    )
}

fn max_corner_error(found: &[nalgebra::Point2<f64>; 4], truth: &[nalgebra::Point2<f64>; 4]) -> f64 {
    (0..4)
        .map(|k| (found[k] - truth[k]).norm())
        .fold(0.0, f64::max)
}

#[test]
fn clean_renders_are_detected_with_corners_within_half_a_pixel() {
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for (camera, name) in [
        (Camera::visual_preset(), "visual"),
        (Camera::thermal_preset(), "thermal"),
    ] {
        let renderer = Renderer::new(camera).unwrap();
        for (dict, id) in [("4x4_50", 7), ("6x6_250", 111), ("apriltag_36h11", 42)] {
            let marker = Marker::new(builtin(dict).unwrap(), id, 220.0, 1, 1).unwrap();
            for distance in [0.7, 1.5, 3.0, 6.0] {
                for yaw in [0.0, 35.0, 55.0] {
                    for tilt in [0.0, 30.0] {
                        let p = pose(distance, yaw, tilt);
                        let (image, truth) = renderer
                            .visual(&marker, &p, &VisualScene::default(), 1)
                            .unwrap();
                        if !truth.visible[0] {
                            continue;
                        }
                        let side = (0..4)
                            .map(|k| {
                                (truth.corners_px[0][(k + 1) % 4] - truth.corners_px[0][k]).norm()
                            })
                            .fold(f64::MAX, f64::min);
                        let found = detect(
                            &image,
                            &marker.dictionary().clone(),
                            &DetectorConfig::default(),
                        );
                        if side < 25.0 {
                            // Below the 25 px bound only "no wrong id" is required.
                            assert!(
                                found.iter().all(|d| d.id == id),
                                "{name} {dict} {distance} m: {found:?}"
                            );
                            continue;
                        }
                        assert_eq!(
                            found.len(),
                            1,
                            "{name} {dict} d {distance} yaw {yaw} tilt {tilt} (side {side:.0} px)"
                        );
                        assert_eq!(found[0].id, id);
                        let err = max_corner_error(&found[0].corners, &truth.corners_px[0]);
                        // The bound on clean renders.
                        assert!(
                            err < 0.5,
                            "{name} {dict} d {distance} yaw {yaw} tilt {tilt}: corner error {err:.3} px"
                        );
                        worst = worst.max(err);
                        checked += 1;
                    }
                }
            }
        }
    }
    println!("{checked} clean renders, worst corner error {worst:.3} px");
    assert!(checked > 40);
}

#[test]
fn the_artuga_stack_is_read_in_a_thermal_render() {
    use artuga::designs::artuga::{ArtugaParams, Kit};
    use artuga::simulation::render::{KitTarget, thermal::ThermalImage};
    let renderer = Renderer::new(Camera::thermal_preset()).unwrap();
    for id in [0, 7, 23, 49] {
        let kit = Kit::new(&ArtugaParams {
            id,
            ..ArtugaParams::default()
        })
        .unwrap();
        let target = KitTarget::new(&kit);
        let scene = ThermalScene::for_kit(&target, 20.0);
        for distance in [1.0, 2.5] {
            let (image, truth) = renderer
                .thermal(&target, &pose(distance, 20.0, 15.0), &scene, 3)
                .unwrap();
            let ThermalImage::Display(gray) = image else {
                panic!("8-bit display output expected")
            };
            let found = detect(
                &gray,
                &builtin("4x4_50").unwrap(),
                &DetectorConfig::default(),
            );
            assert_eq!(
                found.iter().map(|d| d.id).collect::<Vec<_>>(),
                vec![id],
                "id {id} at {distance} m"
            );
            let err = max_corner_error(&found[0].corners, &truth.corners_px[0]);
            // Heat diffusion blurs the edges symmetrically; 1 px allows for the thermal blur.
            assert!(
                err < 1.0,
                "id {id} at {distance} m: corner error {err:.2} px"
            );
        }
    }
}

#[test]
fn the_pose_at_one_metre_meets_the_papers_visual_accuracy() {
    // 22 cm marker at 1 m, visual preset, blur σ 1 px, noise σ 4: median position error must be
    // ≤ 2 mm across (x, y) and ≤ 5 mm in depth (the ArTuga paper's Table 1 has 5.6 and 66 mm).
    let camera = Camera::visual_preset();
    let renderer = Renderer::new(camera).unwrap();
    let marker = Marker::new(builtin("4x4_50").unwrap(), 3, 220.0, 1, 1).unwrap();
    let scene = VisualScene {
        blur_sigma_px: 1.0,
        noise_sigma: 4.0,
        ..VisualScene::default()
    };
    let mut lateral = Vec::new();
    let mut depth = Vec::new();
    for (k, (yaw, tilt)) in [
        (0.0, 0.0),
        (20.0, 10.0),
        (-30.0, 25.0),
        (40.0, -20.0),
        (10.0, 40.0),
        (-15.0, -35.0),
    ]
    .iter()
    .enumerate()
    {
        let truth_pose = CameraFromTarget::frontal(0.05 * k as f64 - 0.1, 0.03, 1.0)
            .rotated_in_target(UnitQuaternion::from_euler_angles(
                f64::to_radians(*tilt),
                f64::to_radians(*yaw),
                0.3,
            ));
        let (image, _) = renderer
            .visual(&marker, &truth_pose, &scene, k as u64)
            .unwrap();
        let found = detect(
            &image,
            &builtin("4x4_50").unwrap(),
            &DetectorConfig::default(),
        );
        assert_eq!(found.len(), 1);
        let est = estimate_square(&camera, &found[0].corners, 0.22).unwrap();
        let e: Vector3<f64> = est.best.camera_from_marker.tvec() - truth_pose.tvec();
        lateral.push((e.x * e.x + e.y * e.y).sqrt());
        depth.push(e.z.abs());
        assert!(
            est.best
                .camera_from_marker
                .0
                .rotation
                .angle_to(&truth_pose.0.rotation)
                < 0.05,
            "the chosen solution is the true one"
        );
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (l, d) = (median(&mut lateral), median(&mut depth));
    println!(
        "pose at 1 m: median lateral error {:.2} mm, depth {:.2} mm",
        l * 1e3,
        d * 1e3
    );
    assert!(l <= 0.002 && d <= 0.005, "lateral {l} m, depth {d} m");
}

#[test]
fn at_a_frontal_view_the_mirrored_solution_is_the_alternative_not_the_choice() {
    let camera = Camera::visual_preset();
    let renderer = Renderer::new(camera).unwrap();
    let marker = Marker::new(builtin("6x6_250").unwrap(), 9, 220.0, 1, 1).unwrap();
    let truth_pose = pose(2.0, 3.0, 2.0);
    let (image, _) = renderer
        .visual(&marker, &truth_pose, &VisualScene::default(), 0)
        .unwrap();
    let found = detect(
        &image,
        &builtin("6x6_250").unwrap(),
        &DetectorConfig::default(),
    );
    let est = estimate_square(&camera, &found[0].corners, 0.22).unwrap();
    assert!(
        est.alternative.is_some(),
        "both planar solutions are reported"
    );
    assert!(
        est.best
            .camera_from_marker
            .0
            .rotation
            .angle_to(&truth_pose.0.rotation)
            < 0.05
    );
    println!("frontal at 2 m: ambiguity ratio {:.3}", est.ambiguity);
}

#[test]
fn a_strongly_foreshortened_marker_whose_longest_side_exceeds_its_diagonal_is_found() {
    // Bench scene 22 (`bench_scenes` seed 4), a clean miss OpenCV read: aruco_original id 115 at
    // 0.51 m tilted 58°, 368 px shortest side. Its top side (920 px) is longer than the diagonal
    // (906 px), so the boundary point farthest from the first corner found was an *adjacent*
    // corner and the quad fit split the outline along a side instead of the diagonal.
    let camera = Camera::visual_preset();
    let renderer = Renderer::new(camera).unwrap();
    let dictionary = builtin("aruco_original").unwrap();
    let marker = Marker::new(dictionary.clone(), 115, 220.0, 1, 1).unwrap();
    // The scene's drawn parameters, as `examples/bench_scenes.rs` turns them into a pose.
    let (range_m, tilt_deg, tilt_axis_deg, roll_deg): (f64, f64, f64, f64) = (
        0.5081763061207417,
        57.77196507207164,
        323.81808837293596,
        229.56385203813062,
    );
    let at = nalgebra::Point2::new(649.6768088408487, 702.9559529276536);
    let axis = nalgebra::Unit::new_normalize(Vector3::new(
        tilt_axis_deg.to_radians().cos(),
        tilt_axis_deg.to_radians().sin(),
        0.0,
    ));
    let rotation = UnitQuaternion::from_axis_angle(&axis, tilt_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll_deg.to_radians());
    let n = camera.pixel_to_normalized(at);
    let ray = Vector3::new(n.x, n.y, 1.0).normalize() * range_m;
    let p = CameraFromTarget::frontal(ray.x, ray.y, ray.z).rotated_in_target(rotation);
    let scene = VisualScene {
        illumination: 0.6535002068529616,
        background_reflectance: 0.6541216310958566,
        blur_sigma_px: 0.8764049850913205,
        noise_sigma: 4.143904825823179,
        supersampling: 4,
        ..VisualScene::default()
    };
    let (image, truth) = renderer.visual(&marker, &p, &scene, 4_000_034).unwrap();
    let found = detect(&image, &dictionary, &DetectorConfig::default());
    assert_eq!(found.iter().map(|d| d.id).collect::<Vec<_>>(), vec![115]);
    let err = max_corner_error(&found[0].corners, &truth.corners_px[0]);
    println!("scene 22: corner error {err:.3} px");
    // The bound on clean renders.
    assert!(err < 0.5, "corner error {err:.3} px");
}

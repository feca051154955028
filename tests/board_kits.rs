//! The grid boards' heated multimodal kits (`make board --pattern checkerboard|aprilgrid` with
//! dxf or stl): the pieces are the printed board, cork where it is black and aluminium where it
//! is white, and they tile the plate. (ezdxf, trimesh and OpenCV read the files in
//! `tests/interop/test_board_kits.py`.)

use artuga::designs::artuga::pieces::{Material, Plate};
use artuga::designs::artuga::{Kit, Stack, StackInput};
use artuga::designs::board::{AprilGrid, Checkerboard};
use artuga::model::geometry::Point;

fn stack(plate: &Plate, tape: bool) -> Stack {
    Stack::build(
        &StackInput {
            kerf_cork: &None,
            kerf_aluminium: &None,
            fit: "0mm",
            tape: tape.then_some(("0.5mm", "0.2mm", "100mm")),
            cork_thickness: "6mm",
            aluminium_thickness: "6mm",
            bed: "1000x1000mm",
            bed_temperature: 90.0,
            ambient_temperature: 20.0,
            camera_netd: 0.04,
            sheet: "1000x1000mm",
            min_feature: "1mm",
            enlarge: "--square",
        },
        plate.cell_mm,
    )
    .unwrap()
}

/// The material of the kit at a point of the plate frame (mm), if one piece holds it.
fn material_at(kit: &Kit, p: Point) -> Vec<Material> {
    [Material::Aluminium, Material::Cork]
        .into_iter()
        .flat_map(|m| {
            kit.layer(m)
                .pieces
                .iter()
                .filter(move |piece| {
                    artuga::designs::artuga::pieces::region_contains(&piece.region, p)
                })
                .map(move |_| m)
        })
        .collect()
}

#[test]
fn a_checkerboards_cork_is_its_black_squares_and_the_pieces_tile_the_plate() {
    let board = Checkerboard::new(9, 6, 30.0, 20.0).unwrap();
    let plate = Plate::from_drawing(&board.drawing(), "Checkerboard", "board", "square").unwrap();
    let kit = Kit::of_plate(stack(&plate, false), plate).unwrap();
    // Every black square is a cork piece of its own (they meet only at corners, where the
    // aluminium bridges them); the white squares and the margin are one aluminium piece.
    assert_eq!(kit.layer(Material::Cork).pieces.len(), 27);
    assert_eq!(kit.layer(Material::Aluminium).pieces.len(), 1);
    assert!(kit.layer(Material::Tape).pieces.is_empty());
    let (w, h) = board.extent_mm();
    let area: f64 = kit
        .layers
        .iter()
        .flat_map(|l| &l.pieces)
        .map(|p| p.region.area())
        .sum();
    // The pieces share their vertices exactly: the tiling's area is the plate's to rounding.
    assert!((area - w * h).abs() < 1e-6 * w * h, "{area} vs {}", w * h);
    // At every square's centre, one piece of the right material (plate frame: y up, origin at
    // the plate's centre; square (c, r) of the drawing from its top-left).
    for r in 0..6 {
        for c in 0..9 {
            let p = Point::new(
                20.0 + (c as f64 + 0.5) * 30.0 - w / 2.0,
                h / 2.0 - 20.0 - (r as f64 + 0.5) * 30.0,
            );
            let want = if board.is_black(c, r) {
                Material::Cork
            } else {
                Material::Aluminium
            };
            assert_eq!(material_at(&kit, p), vec![want], "square ({c}, {r})");
        }
    }
    assert!(
        kit.findings.is_empty(),
        "no design-rule findings: {:?}",
        kit.findings
    );
}

#[test]
fn an_aprilgrids_kit_has_its_tags_cells_and_corner_squares() {
    let board = AprilGrid::new(3, 2, 80.0, 0.3, 20.0).unwrap();
    let plate = Plate::from_drawing(&board.drawing(), "AprilGrid", "board", "tag").unwrap();
    // The plate's smallest feature is a tag cell: Kalibr's tag36h11 black square is 6 data
    // cells and a two-cell border each side, 80 mm / 10 = 8 mm (the gap between tags is 24 mm).
    assert!((plate.cell_mm - 8.0).abs() < 1e-9, "{}", plate.cell_mm);
    let kit = Kit::of_plate(stack(&plate, true), plate).unwrap();
    // The corner squares (4 x 3) are cork pieces of their own, beside each tag's border.
    let squares = kit
        .layer(Material::Cork)
        .pieces
        .iter()
        .filter(|p| (p.region.area() - 24.0 * 24.0).abs() < 4.0 * 0.3 * 0.3 * 4.0)
        .count();
    assert_eq!(squares, 4 * 3);
    assert!(!kit.layer(Material::Tape).pieces.is_empty());
    let (w, h) = board.extent_mm();
    let area: f64 = [Material::Aluminium, Material::Cork]
        .iter()
        .flat_map(|m| &kit.layer(*m).pieces)
        .map(|p| p.region.area())
        .sum();
    assert!((area - w * h).abs() < 1e-6 * w * h, "{area} vs {}", w * h);
}

/// Runs the binary; (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_checkerboard_kit_rendered_from_its_manifest_is_read_back_in_both_cameras() {
    let dir = std::env::temp_dir().join(format!("artuga-board-kit-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let kit = dir.join("kit");
    let kit_s = kit.to_str().unwrap();
    let (code, _, err) = run(&[
        "make",
        "board",
        "--pattern",
        "checkerboard",
        "--squares",
        "9x6",
        "--square",
        "30mm",
        "--format",
        "dxf",
        "--out",
        kit_s,
    ]);
    assert_eq!(code, 0, "{err}");
    let manifest = kit.join("manifest.json");
    let board = kit.join("board.json");
    for modality in ["visual", "thermal"] {
        let png = dir.join(format!("{modality}.png"));
        let (code, _, err) = run(&[
            "render",
            modality,
            "--design",
            manifest.to_str().unwrap(),
            "--distance",
            "0.6",
            "--tilt",
            "20",
            "--out",
            png.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{modality}: {err}");
        let (code, out, err) = run(&[
            "detect-board",
            png.to_str().unwrap(),
            "--board",
            board.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(code, 0, "{modality}: {err}");
        let found: serde_json::Value = serde_json::from_str(&out).unwrap();
        let truth: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(png.with_extension("truth.json")).unwrap(),
        )
        .unwrap();
        let corners = found[0]["corners"].as_array().unwrap();
        let expected = truth["points_px"].as_array().unwrap();
        assert_eq!(corners.len(), 40, "{modality}");
        let worst = corners
            .iter()
            .zip(expected)
            .map(|(a, b)| {
                let (a, b) = (a.as_array().unwrap(), b.as_array().unwrap());
                (a[0].as_f64().unwrap() - b[0].as_f64().unwrap())
                    .hypot(a[1].as_f64().unwrap() - b[1].as_f64().unwrap())
            })
            .fold(0.0, f64::max);
        // The default scenes (visual: the print; thermal: the kit as built, white-hot, on its
        // bed): the corners land within 0.2 px of the projected object points (measured 0.05 px
        // visual, 0.03 px thermal).
        assert!(worst < 0.2, "{modality}: worst corner {worst} px");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// M_{thermal,visual} recovered from simultaneous views of a grid board's heated kit: the
/// visual camera sees the kit as built (white aluminium, black cork), the thermal camera the
/// same plate white-hot.
fn extrinsic_recovered(params: &artuga::designs::board::make::BoardParams, scale: f64) {
    use artuga::designs::board::make::BoardParams;
    use artuga::estimation::calibrate::{
        calibration_poses, extrinsic::calibrate_extrinsic, views_of,
    };
    use artuga::model::camera::{Camera, CameraFromTarget};
    use artuga::simulation::render::{
        KitTarget, Renderer, ThermalImage, ThermalScene, VisualScene,
    };
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    let board = match params.pattern.as_str() {
        "checkerboard" => artuga::designs::board::Board::Checker(params.checkerboard().unwrap()),
        _ => artuga::designs::board::Board::AprilGrid(params.aprilgrid().unwrap()),
    };
    let kit = BoardParams::grid_kit(params).unwrap();
    let target = KitTarget::new(&kit);
    let (a, b) = (Camera::visual_preset(), Camera::thermal_preset());
    // The thermal camera 6 cm to the right of the visual one, turned 1.5° and 0.8°.
    let b_from_a = Isometry3::from_parts(
        Translation3::new(-0.06, 0.004, 0.002),
        UnitQuaternion::from_euler_angles(
            0.8f64.to_radians(),
            -1.5f64.to_radians(),
            0.3f64.to_radians(),
        ),
    );
    let (ra, rb) = (Renderer::new(a).unwrap(), Renderer::new(b).unwrap());
    let scene_a = VisualScene {
        noise_sigma: 1.0,
        ..VisualScene::default()
    };
    let scene_b = ThermalScene {
        netd_k: 0.05,
        ..ThermalScene::for_stack(&kit.stack, kit.stack.ambient_c)
    };
    let (mut ia, mut ib) = (Vec::new(), Vec::new());
    for (k, pose) in calibration_poses(8, scale).iter().enumerate() {
        let name = format!("view{k}");
        ia.push((
            name.clone(),
            Ok(ra.visual(&target, pose, &scene_a, k as u64).unwrap().0),
        ));
        let pb = CameraFromTarget(b_from_a * pose.0);
        let ThermalImage::Display(image) = rb.thermal(&target, &pb, &scene_b, k as u64).unwrap().0
        else {
            panic!("8-bit expected")
        };
        ib.push((name, Ok(image)));
    }
    let (va, _) = views_of(&board, ia, |_| {}).unwrap();
    let (vb, _) = views_of(&board, ib, |_| {}).unwrap();
    let e = calibrate_extrinsic(&board, &a, &va, &b, &vb).unwrap();
    let dt = (e.b_from_a.translation.vector - b_from_a.translation.vector).norm();
    let da = (e.b_from_a.rotation.inverse() * b_from_a.rotation)
        .angle()
        .to_degrees();
    println!(
        "{}: {} pairs, translation error {:.3} mm, rotation error {:.4}°, RMS {:.3} px",
        params.pattern,
        e.pairs.len(),
        dt * 1000.0,
        da,
        e.rms_px
    );
    assert!(e.pairs.len() >= 5, "pairs used: {:?}", e.pairs);
    // The circle board's tolerances (tests/calibrate.rs): 1 mm and 0.1°.
    assert!(dt < 0.001, "translation off by {:.3} mm", dt * 1000.0);
    assert!(da < 0.1, "rotation off by {da:.4}°");
}

#[test]
fn a_checkerboard_kit_calibrates_the_visual_to_thermal_extrinsic() {
    let params = artuga::designs::board::make::BoardParams {
        pattern: "checkerboard".into(),
        squares: Some("9x6".into()),
        square: Some("30mm".into()),
        ..Default::default()
    };
    extrinsic_recovered(&params, 1.0);
}

#[test]
fn an_aprilgrid_kit_calibrates_the_visual_to_thermal_extrinsic() {
    let params = artuga::designs::board::make::BoardParams {
        pattern: "aprilgrid".into(),
        tags: Some("4x3".into()),
        tag: Some("80mm".into()),
        ..Default::default()
    };
    extrinsic_recovered(&params, 1.0);
}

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

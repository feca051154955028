//! Writes small DXF and STL samples for the interop suite (`tests/interop/test_dxf_stl.py`),
//! where ezdxf and trimesh read them:
//!
//! - `sample.dxf`: on `CUT` a 100 × 60 mm plate with a 20 × 10 mm hole and a circle of radius
//!   5 mm at (80, 30); on `SCORE` a line; on `ENGRAVE` a text;
//! - `sample.stl`: that plate with its hole extruded 6 mm;
//! - `cube.stl`: a 10 mm cube.
//!
//! Usage: `cargo run --release --example export_samples -- <folder>` (the folder is created).

use artuga::model::geometry::{Point, Region};
use artuga::output::drawing::{Drawing, Item, Role, Tone};
use artuga::output::export::{dxf::to_dxf, stl::to_stl};
use artuga::output::solid::{cuboid, extrude};
use artuga::output::write_atomic;
use std::path::PathBuf;
use std::process::ExitCode;

/// The 100 × 60 mm plate with a 20 × 10 mm hole (clockwise) at (10, 10)–(30, 20).
fn plate() -> Region {
    let mut plate = Region::rectangle(0.0, 0.0, 100.0, 60.0);
    plate.holes.push(vec![
        Point::new(10.0, 10.0),
        Point::new(10.0, 20.0),
        Point::new(30.0, 20.0),
        Point::new(30.0, 10.0),
    ]);
    plate
}

fn drawing() -> Drawing {
    let mut drawing = Drawing::new(110.0, 80.0, "artuga DXF sample");
    let cut = drawing.layer("plate", Role::Cut);
    cut.items.push(Item::Region {
        region: plate(),
        fill: Tone::Black,
    });
    cut.items.push(Item::Circle {
        centre: Point::new(80.0, 30.0),
        radius_mm: 5.0,
        fill: Tone::Black,
    });
    drawing.layer("fold", Role::Score).items.push(Item::Line {
        points: vec![Point::new(0.0, 65.0), Point::new(100.0, 65.0)],
        closed: false,
        width_mm: 0.0,
        dash_mm: None,
    });
    drawing.layer("mark", Role::Engrave).items.push(Item::Text {
        at: Point::new(5.0, 70.0),
        size_mm: 5.0,
        text: "ARTUGA".to_string(),
    });
    drawing
}

fn main() -> ExitCode {
    let Some(folder) = std::env::args_os().nth(1).map(PathBuf::from) else {
        eprintln!("usage: export_samples <folder>: the folder to write the samples into");
        return ExitCode::from(2);
    };
    if let Err(error) = std::fs::create_dir_all(&folder) {
        eprintln!("cannot create {}: {error}", folder.display());
        return ExitCode::from(1);
    }
    let files = [
        ("sample.dxf", to_dxf(&drawing())),
        ("sample.stl", to_stl(&extrude(&plate(), 0.0, 6.0), "sample")),
        (
            "cube.stl",
            to_stl(&cuboid(0.0, 0.0, 0.0, 10.0, 10.0, 10.0), "cube"),
        ),
    ];
    for (name, bytes) in files {
        if let Err(error) = write_atomic(&folder.join(name), &bytes) {
            eprintln!("{error}");
            return ExitCode::from(1);
        }
    }
    ExitCode::SUCCESS
}

//! `artuga make array`: the spatial marker array — pose table (JSON, CSV, YAML, ArUco
//! MarkerMap, OpenCV Board), body and plate models, per-face film cut files and prints, and
//! the visibility analysis.

use crate::designs::Made;
use crate::designs::array::visibility::{analyse, plot};
use crate::designs::array::{ArraySpec, MarkerArray, body, pose_table as files};
use crate::error::Error;
use crate::model::units::format_mm;
use crate::output::artifact::{Artifact, Content};
use crate::output::drawing::{Drawing, Item, Role, Tone};
use crate::output::print::{PageSpec, print_page};
use crate::output::{FileRole, Format};

/// The formats an array can be written in.
pub const ARRAY_FORMATS: [&str; 4] = ["svg", "pdf", "dxf", "stl"];

/// The material of the film cut files.
const FILM: &str = "retroreflective film";

/// Distances (m) of the visibility plot: the paper's.
pub const VISIBILITY_DISTANCES_M: [f64; 3] = [1.0, 1.5, 2.5];
/// Elevations (degrees) of the visibility analysis.
pub const VISIBILITY_ELEVATIONS_DEG: [f64; 9] =
    [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0];

/// The retroreflective film of one marker: the white areas (cells and quiet zone) as cut paths
/// for a vinyl plotter, with the id and face engraved beside them.
fn film_drawing(m: &crate::designs::array::ArrayMarker) -> Drawing {
    let e = m.marker.extent_mm();
    let margin = 8.0;
    let mut d = Drawing::new(
        e + 2.0 * margin,
        e + 2.0 * margin,
        &format!("film {} {}", m.face, m.marker.title()),
    );
    d.description = format!(
        "Retroreflective film for face {}: {} (cut the outlines, weed the black areas, apply to the plate).",
        m.face,
        m.marker.description()
    );
    d.layer("cut", Role::Cut).items = m
        .marker
        .white_regions()
        .into_iter()
        .map(|r| Item::Region {
            region: r.translated(e / 2.0 + margin, e / 2.0 + margin),
            fill: Tone::White,
        })
        .collect();
    d.layer("engrave", Role::Engrave).items.push(Item::Text {
        at: crate::model::geometry::Point::new(margin, 2.0),
        size_mm: 3.0,
        text: format!(
            "{} {} id {}",
            m.face,
            m.marker.dictionary().name(),
            m.marker.id()
        ),
    });
    d
}

/// Builds the array's artifacts, or fails on bad input or when a marker is never visible.
pub fn make(spec: &ArraySpec) -> Result<Made, Error> {
    let formats = spec.format.resolve(&ARRAY_FORMATS)?;
    let page = PageSpec::parse(&spec.page)?;
    if !(spec.max_entrance.is_finite() && spec.max_entrance > 0.0 && spec.max_entrance < 90.0) {
        return Err(Error::invalid(
            "max-entrance",
            format!(
                "{}° is out of range; allowed 0 < angle < 90°",
                spec.max_entrance
            ),
        ));
    }
    if !(spec.min_elevation.is_finite() && (0.0..=90.0).contains(&spec.min_elevation)) {
        return Err(Error::invalid(
            "min-elevation",
            format!("{}° is out of range; allowed 0..=90°", spec.min_elevation),
        ));
    }
    let array = MarkerArray::new(spec)?;
    let azimuths: Vec<f64> = (0..36).map(|k| 10.0 * k as f64).collect();
    let map = analyse(
        &array,
        &VISIBILITY_DISTANCES_M,
        &VISIBILITY_ELEVATIONS_DEG,
        &azimuths,
        spec.max_entrance,
    )
    .ok_or_else(|| {
        Error::invalid(
            "marker",
            "the body could not be built for the visibility analysis",
        )
    })?;
    if let Some(i) = map.seen_by.iter().position(|&n| n == 0) {
        let m = &array.markers[i];
        return Err(Error::invalid(
            format!("marker[{i}] (id {})", m.marker.id()),
            format!(
                "design rule never-visible: no viewpoint (r 1-2.5 m, elevation 10-90°, every 10° of azimuth) sees all four corners within {}° of its normal",
                spec.max_entrance
            ),
        ));
    }
    let has = |f: &str| formats.iter().any(|x| x == f);
    let mut out: Vec<Artifact> = [
        ("array.json", files::to_json(&array), Format::Json),
        ("array.csv", files::to_csv(&array), Format::Txt),
        ("array.yaml", files::to_yaml(&array), Format::Yaml),
        ("markermap.yml", files::to_markermap(&array), Format::Yaml),
        (
            "opencv_board.json",
            files::to_opencv_board(&array),
            Format::Json,
        ),
    ]
    .into_iter()
    .chain(
        [
            files::to_aruco_dictionary(&array)
                .map(|bytes| (files::ARUCO_DICTIONARY_FILE, bytes, Format::Txt)),
            files::to_apriltag_bundle(&array)
                .map(|bytes| ("apriltag_bundle.yaml", bytes, Format::Yaml)),
            Some((
                "fiducial_map.txt",
                files::to_fiducial_map(&array),
                Format::Txt,
            )),
        ]
        .into_iter()
        .flatten(),
    )
    .map(|(path, bytes, format)| {
        Artifact::new(path, Content::Bytes { bytes, format }, FileRole::Table).units("m")
    })
    .collect();
    let stl = |mesh, name: &str| Content::Stl {
        mesh,
        name: name.to_string(),
    };
    if has("stl") {
        let body_mesh = body::body_mesh(&array);
        let mut assembly = body_mesh.clone();
        out.push(Artifact::new(
            "body.stl",
            stl(body_mesh, "body"),
            FileRole::Model,
        ));
        for (i, m) in array.markers.iter().enumerate() {
            let plate = body::plate_mesh(&array, i);
            assembly.append(&plate);
            let name = format!("plate-{}-id{}.stl", m.face, m.marker.id());
            out.push(Artifact::new(
                name.clone(),
                stl(plate, &name),
                FileRole::Model,
            ));
        }
        out.push(Artifact::new(
            "assembly.stl",
            stl(assembly, "assembly"),
            FileRole::Model,
        ));
    }
    for m in &array.markers {
        let stem = format!("{}-id{}", m.face, m.marker.id());
        let film = film_drawing(m);
        if has("svg") {
            out.push(
                Artifact::new(
                    format!("film-{stem}.svg"),
                    Content::Svg(film.clone()),
                    FileRole::Cut,
                )
                .material(FILM),
            );
        }
        if has("dxf") {
            out.push(
                Artifact::new(
                    format!("film-{stem}.dxf"),
                    Content::Dxf(film),
                    FileRole::Cut,
                )
                .material(FILM),
            );
        }
        if has("pdf") || has("svg") {
            let caption = vec![
                format!(
                    "artuga array face {}: {} (marker side {} mm)",
                    m.face,
                    m.marker.title(),
                    format_mm(m.marker.side_mm())
                ),
                format!(
                    "azimuth {}°, tilt {}°. Print at 100 %: the black print goes over the film.",
                    m.azimuth_deg, m.tilt_deg
                ),
            ];
            let sheet = print_page(&crate::designs::marker::drawing(&m.marker), &caption, &page)?;
            if has("pdf") {
                out.push(Artifact::new(
                    format!("print-{stem}.pdf"),
                    Content::Pdf {
                        title: sheet.title.clone(),
                        pages: vec![sheet.clone()],
                    },
                    FileRole::Print,
                ));
            }
            if has("svg") {
                out.push(Artifact::new(
                    format!("print-{stem}.svg"),
                    Content::Svg(sheet),
                    FileRole::Print,
                ));
            }
        }
    }
    let visibility = serde_json::json!({
        "max_entrance_deg": map.max_entrance_deg,
        "distances_m": map.distances_m,
        "elevations_deg": map.elevations_deg,
        "azimuths_deg": map.azimuths_deg,
        "counts": map.counts,
        "viewpoints_seeing_each_marker": array.markers.iter().zip(&map.seen_by).map(|(m, n)| serde_json::json!({"id": m.marker.id(), "face": m.face, "viewpoints": n})).collect::<Vec<_>>(),
        "min_elevation_deg": spec.min_elevation,
        "minimum_visible_at_or_above_min_elevation": map.minimum_above(spec.min_elevation),
    });
    out.push(
        Artifact::new(
            "visibility.json",
            Content::json(&visibility),
            FileRole::Report,
        )
        .units("m, degrees"),
    );
    out.push(Artifact::new(
        "visibility.svg",
        Content::Svg(plot(&map)),
        FileRole::Report,
    ));
    let entry = serde_json::json!({
        "kind": "array",
        "folder": ".",
        "parameters": {
            "envelope_mm": [array.footprint_mm.0, array.footprint_mm.1, array.height_mm],
            "plate_thickness_mm": array.plate_thickness_mm,
            "quiet_zone_cells": spec.quiet_zone,
            "frames": files::FRAMES,
            "markers": array.markers.iter().map(|m| {
                let c = m.centre();
                serde_json::json!({"id": m.marker.id(), "dictionary": m.marker.dictionary().name(), "side_mm": m.marker.side_mm(),
                    "face": m.face, "azimuth_deg": m.azimuth_deg, "tilt_deg": m.tilt_deg,
                    "position_mm": [c.x * 1000.0, c.y * 1000.0, c.z * 1000.0], "placed_automatically": m.placed})
            }).collect::<Vec<_>>(),
            "min_elevation_deg": spec.min_elevation,
            "minimum_visible_at_or_above_min_elevation": map.minimum_above(spec.min_elevation),
            "formats": formats,
        },
    });
    Ok(Made {
        artifacts: out,
        designs: vec![entry],
    })
}

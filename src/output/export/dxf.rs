//! DXF writer (the `dxf` crate): AutoCAD R2000 (`AC1015`) ASCII DXF for laser, waterjet and
//! plotter software.
//!
//! Units are stated twice, because LightBurn, LibreCAD and Fusion each guess differently
//! without them: `$INSUNITS = 4` (millimetres) and `$MEASUREMENT = 1` (metric). Coordinates are
//! the drawing's own (mm, origin lower-left, y up — DXF's convention, so nothing is flipped).
//!
//! One DXF layer per operation, whatever the drawing's layers are called:
//!
//! | drawing role | DXF layer | colour (ACI) |
//! |---|---|---|
//! | `Cut` | `CUT` | 1 (red) |
//! | `Score` | `SCORE` | 5 (blue) |
//! | `Engrave`, `Label` | `ENGRAVE` | 7 (white/black) |
//! | `Print` | `PRINT` | 7 |
//!
//! Only the layers used are declared, plus layer `0`, which the `dxf` crate always adds (DXF
//! requires it). Entities take their colour from their layer. Items become:
//! a region → one closed `LWPOLYLINE` per ring (flag 70 = 1), **holes before the outer ring**,
//! because lasers cut in file order and a part must not drop out before its holes are cut;
//! a circle → `CIRCLE`; a line → `LWPOLYLINE` (closed as given, constant width 0, dashes not
//! kept); a text → `TEXT` on `ENGRAVE` (height = font size, insertion point = baseline start).
//! Rings of fewer than 3 points, lines of fewer than 2 and circles of non-positive radius
//! cannot be drawn and are left out.
//!
//! Determinism: the `dxf` crate stamps new drawings with the current time (`$TDCREATE`,
//! `$TDUCREATE`, `$TDUPDATE`, `$TDUUPDATE`) and random v4 GUIDs (`$FINGERPRINTGUID`,
//! `$VERSIONGUID`). Here the dates are fixed at 2000-01-01 00:00 and the GUIDs are derived from
//! the file's content (a hash of the file written with nil GUIDs), so the same drawing always
//! gives the same bytes, in any time zone. The dates are set by reading a fixed header through
//! the crate's own reader: it stores a date as an offset from 1900-01-01 in the local time zone,
//! and writing inverts that exactly.

use crate::model::geometry::Point;
use crate::output::drawing::{Drawing, Item, Role};
use dxf::entities::{Circle, Entity, EntityType, LwPolyline, Text};
use dxf::enums::{AcadVersion, DrawingUnits, Units};
use dxf::tables::Layer;
use dxf::{Color, LwPolylineVertex};

/// The fixed date written as creation and update time: 2000-01-01 00:00, as DXF's Julian day.
const FIXED_JULIAN_DATE: f64 = 2_451_544.5;

/// What the template header holds so that [`FIXED_JULIAN_DATE`] is written: the `dxf` crate's
/// reader truncates to whole seconds and then adds one (its "leap second" quirk), so the
/// template holds the target less half a second; truncation lands one second early and the
/// added second restores it (a test checks the written value).
const TEMPLATE_JULIAN_DATE: f64 = FIXED_JULIAN_DATE - 0.5 / 86_400.0;

/// The DXF layer of a role.
fn dxf_layer(role: Role) -> &'static str {
    match role {
        Role::Cut => "CUT",
        Role::Score => "SCORE",
        Role::Engrave | Role::Label => "ENGRAVE",
        Role::Print => "PRINT",
    }
}

/// The AutoCAD colour index of one of our layers: red for cuts, blue for scores, 7 (white on
/// dark backgrounds, black on paper) otherwise.
fn colour(layer: &str) -> u8 {
    match layer {
        "CUT" => 1,
        "SCORE" => 5,
        _ => 7,
    }
}

/// Group 370's "by layer" line weight (the crate's default, 0, would mean 0.00 mm).
const LINEWEIGHT_BY_LAYER: i16 = -1;

/// The layer every text goes on.
const TEXT_LAYER: &str = "ENGRAVE";

/// Serialises a drawing as AutoCAD R2000 ASCII DXF (see the module doc for the mapping).
///
/// ```
/// use artuga::output::drawing::{Drawing, Item, Role, Tone};
/// use artuga::model::geometry::Region;
/// let mut drawing = Drawing::new(100.0, 60.0, "plate");
/// drawing.layer("outline", Role::Cut).items.push(Item::Region {
///     region: Region::rectangle(0.0, 0.0, 100.0, 60.0),
///     fill: Tone::Black,
/// });
/// let dxf = artuga::output::export::dxf::to_dxf(&drawing);
/// let text = String::from_utf8(dxf).unwrap();
/// assert!(text.contains("$ACADVER\r\n  1\r\nAC1015"));
/// assert!(text.contains("LWPOLYLINE"));
/// ```
pub fn to_dxf(drawing: &Drawing) -> Vec<u8> {
    let mut document = build(drawing);
    set_fixed_header(&mut document, &guid(0, 0), &guid(0, 0));
    let first = save(&document);
    // Content-derived GUIDs: a hash of the file as written with nil GUIDs.
    let fingerprint = guid(fnv1a(&first, 0), fnv1a(&first, 1));
    let version = guid(fnv1a(&first, 2), fnv1a(&first, 3));
    set_fixed_header(&mut document, &fingerprint, &version);
    save(&document)
}

/// The `dxf` drawing of `drawing`: header units and version, layers, entities.
fn build(drawing: &Drawing) -> dxf::Drawing {
    let mut document = dxf::Drawing::new();
    document.header.version = AcadVersion::R2000;
    document.header.default_drawing_units = Units::Millimeters;
    document.header.drawing_units = DrawingUnits::Metric;
    // Limits (model and paper space): the page, grown to hold whatever is drawn outside it, so
    // a plotter (LibreCAD's dxf2pdf prints the paper-space limits) prints 1:1 on a page that
    // holds the drawing; the crate's defaults are AutoCAD's imperial 12 × 9.
    let (limit_low, limit_high) = limits(drawing);
    document.header.minimum_drawing_limits = point(&limit_low);
    document.header.maximum_drawing_limits = point(&limit_high);
    document.header.paperspace_minimum_drawing_limits = point(&limit_low);
    document.header.paperspace_maximum_drawing_limits = point(&limit_high);
    // The scale LibreCAD prints at ($PSVPSCALE): the crate's default, 0, makes dxf2pdf draw
    // the whole drawing as one dot; 1 is 1:1.
    document.header.viewport_view_scale_factor = 1.0;
    if let Some((low, high)) = extents(drawing) {
        document.header.minimum_drawing_extents = point(&low);
        document.header.maximum_drawing_extents = point(&high);
    }

    let all: Vec<Entity> = drawing
        .layers
        .iter()
        .flat_map(|layer| layer.items.iter().map(|item| (item, layer.role)))
        .flat_map(|(item, role)| entities(item, role))
        .collect();
    // Declare the used layers with their colours before adding the entities, which would
    // otherwise declare them in the default colour (the crate sorts the table by name).
    let mut declared: Vec<String> = Vec::new();
    for entity in &all {
        let name = &entity.common.layer;
        if !declared.contains(name) {
            declared.push(name.clone());
            document.add_layer(Layer {
                name: name.clone(),
                color: Color::from_index(colour(name)),
                ..Default::default()
            });
        }
    }
    for entity in all {
        document.add_entity(entity);
    }
    document
}

/// The entities of one item on a layer of `role` (none if it cannot be drawn).
fn entities(item: &Item, role: Role) -> Vec<Entity> {
    let on_layer = |specific: EntityType, layer: &str| {
        let mut entity = Entity::new(specific);
        entity.common.layer = layer.to_string();
        entity.common.lineweight_enum_value = LINEWEIGHT_BY_LAYER;
        entity
    };
    let layer = dxf_layer(role);
    match item {
        Item::Region { region, .. } => region
            .holes
            .iter()
            .chain(std::iter::once(&region.outer))
            .filter(|ring| ring.len() >= 3)
            .map(|ring| on_layer(EntityType::LwPolyline(polyline(ring, true)), layer))
            .collect(),
        Item::Circle {
            centre, radius_mm, ..
        } if radius_mm.is_finite() && *radius_mm > 0.0 => vec![on_layer(
            EntityType::Circle(Circle::new(point(centre), *radius_mm)),
            layer,
        )],
        Item::Circle { .. } => Vec::new(),
        Item::Line { points, closed, .. } if points.len() >= 2 => vec![on_layer(
            EntityType::LwPolyline(polyline(points, *closed)),
            layer,
        )],
        Item::Line { .. } => Vec::new(),
        Item::Text { at, size_mm, text } => vec![on_layer(
            EntityType::Text(Text {
                location: point(at),
                text_height: *size_mm,
                value: text.clone(),
                ..Default::default()
            }),
            TEXT_LAYER,
        )],
    }
}

/// A lightweight polyline through `points` (constant width 0), closed (flag 70 = 1) or open.
fn polyline(points: &[Point], closed: bool) -> LwPolyline {
    let mut polyline = LwPolyline {
        constant_width: 0.0,
        vertices: points
            .iter()
            .map(|p| LwPolylineVertex {
                x: p.x + 0.0,
                y: p.y + 0.0,
                ..Default::default()
            })
            .collect(),
        ..Default::default()
    };
    polyline.set_is_closed(closed);
    polyline
}

/// A DXF point in the plane z = 0 (`+ 0.0` turns −0 into 0 so it prints as `0.0`).
fn point(p: &Point) -> dxf::Point {
    dxf::Point::new(p.x + 0.0, p.y + 0.0, 0.0)
}

/// The drawing limits: from (0, 0) to the page's width × height (mm), grown to the extents of
/// what is drawn; a page size that is not finite and positive counts as 0.
fn limits(drawing: &Drawing) -> (Point, Point) {
    let size = |v: f64| if v.is_finite() && v > 0.0 { v } else { 0.0 };
    let (mut low, mut high) = (
        Point::new(0.0, 0.0),
        Point::new(size(drawing.width_mm), size(drawing.height_mm)),
    );
    if let Some((a, b)) = extents(drawing) {
        low = Point::new(low.x.min(a.x), low.y.min(a.y));
        high = Point::new(high.x.max(b.x), high.y.max(b.y));
    }
    (low, high)
}

/// The bounding box of everything drawn (texts by their insertion point), if anything is.
fn extents(drawing: &Drawing) -> Option<(Point, Point)> {
    let mut points: Vec<Point> = Vec::new();
    for item in drawing.layers.iter().flat_map(|l| &l.items) {
        match item {
            Item::Region { region, .. } => points.extend(&region.outer),
            Item::Circle {
                centre, radius_mm, ..
            } if *radius_mm > 0.0 => {
                points.push(Point::new(centre.x - radius_mm, centre.y - radius_mm));
                points.push(Point::new(centre.x + radius_mm, centre.y + radius_mm));
            }
            Item::Circle { .. } => {}
            Item::Line { points: line, .. } => points.extend(line),
            Item::Text { at, .. } => points.push(*at),
        }
    }
    let finite: Vec<&Point> = points
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    let first = finite.first()?;
    let (mut low, mut high) = (**first, **first);
    for p in finite {
        low = Point::new(low.x.min(p.x), low.y.min(p.y));
        high = Point::new(high.x.max(p.x), high.y.max(p.y));
    }
    Some((low, high))
}

/// Sets the creation/update dates to [`FIXED_JULIAN_DATE`] and the two GUIDs, by reading a
/// header with those values through the crate's reader (see the module doc).
fn set_fixed_header(document: &mut dxf::Drawing, fingerprint: &str, version: &str) {
    let mut text = String::from("  0\r\nSECTION\r\n  2\r\nHEADER\r\n");
    for name in ["$TDCREATE", "$TDUCREATE", "$TDUPDATE", "$TDUUPDATE"] {
        text.push_str(&format!(
            "  9\r\n{name}\r\n 40\r\n{TEMPLATE_JULIAN_DATE:.12}\r\n"
        ));
    }
    text.push_str(&format!(
        "  9\r\n$FINGERPRINTGUID\r\n  2\r\n{fingerprint}\r\n"
    ));
    text.push_str(&format!("  9\r\n$VERSIONGUID\r\n  2\r\n{version}\r\n"));
    text.push_str("  0\r\nENDSEC\r\n  0\r\nEOF\r\n");
    // The template is a constant shape, tested to load; should it ever fail, the crate's
    // defaults stay (a valid file, only not reproducible).
    if let Ok(template) = dxf::Drawing::load(&mut text.as_bytes()) {
        let fixed = template.header;
        let header = &mut document.header;
        header.creation_date = fixed.creation_date;
        header.creation_date_universal = fixed.creation_date_universal;
        header.update_date = fixed.update_date;
        header.update_date_universal = fixed.update_date_universal;
        header.fingerprint_guid = fixed.fingerprint_guid;
        header.version_guid = fixed.version_guid;
    }
}

/// Writes the drawing as ASCII DXF into memory, with handles on the table heads.
fn save(document: &dxf::Drawing) -> Vec<u8> {
    let mut bytes = Vec::new();
    // Only I/O can fail here, and writing into a Vec cannot (no thumbnail is set).
    let saved = document.save(&mut bytes);
    debug_assert!(saved.is_ok(), "writing DXF into memory cannot fail");
    with_table_handles(&bytes).unwrap_or(bytes)
}

/// The file with a handle (group 5) and owner 0 (group 330) added to every table head.
///
/// R2000 gives every object a handle, table heads included; the `dxf` crate 0.6 writes its
/// table heads without one (its generator leaves this as a to-do), and ezdxf's audit then
/// "fixes" seven tables in every file. The handles are taken from `$HANDSEED` (the next free
/// handle, greater than every handle the crate wrote), which is then moved past them. `None`
/// when the file does not have the shape the crate writes (then it is kept as written).
fn with_table_handles(bytes: &[u8]) -> Option<Vec<u8>> {
    const SEED: &str = "  9\r\n$HANDSEED\r\n  5\r\n";
    const HEAD: &str = "  0\r\nTABLE\r\n  2\r\n";
    let text = std::str::from_utf8(bytes).ok()?;
    let seed_at = text.find(SEED)? + SEED.len();
    let seed_len = text[seed_at..].find("\r\n")?;
    let mut next = u64::from_str_radix(&text[seed_at..seed_at + seed_len], 16).ok()?;
    let mut out = String::with_capacity(text.len() + 256);
    let mut rest = &text[seed_at + seed_len..];
    out.push_str(&text[..seed_at]);
    // The new seed is known only at the end: mark its place.
    let seed_slot = out.len();
    while let Some(at) = rest.find(HEAD) {
        let name_start = at + HEAD.len();
        let name_end = name_start + rest[name_start..].find("\r\n")? + 2;
        out.push_str(&rest[..name_end]);
        out.push_str(&format!("  5\r\n{next:X}\r\n330\r\n0\r\n"));
        next += 1;
        rest = &rest[name_end..];
    }
    out.push_str(rest);
    out.insert_str(seed_slot, &format!("{next:X}"));
    Some(out.into_bytes())
}

/// A 64-bit FNV-1a hash of `bytes`, seeded so that several independent words can be drawn.
fn fnv1a(bytes: &[u8], seed: u64) -> u64 {
    let start = 0xcbf2_9ce4_8422_2325_u64 ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    bytes.iter().fold(start, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A GUID in braces from two 64-bit words; non-nil GUIDs are marked as RFC 9562 version 8
/// (custom) with the RFC variant.
fn guid(high: u64, low: u64) -> String {
    let (mut high, mut low) = (high, low);
    if high != 0 || low != 0 {
        high = (high & !0xf000) | 0x8000;
        low = (low & !(0b11 << 62)) | (0b10 << 62);
    }
    format!(
        "{{{:08X}-{:04X}-{:04X}-{:04X}-{:012X}}}",
        high >> 32,
        (high >> 16) & 0xffff,
        high & 0xffff,
        low >> 48,
        low & 0xffff_ffff_ffff
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Region;
    use crate::output::drawing::Tone;

    fn sample() -> Drawing {
        let mut drawing = Drawing::new(120.0, 80.0, "sample");
        let mut plate = Region::rectangle(0.0, 0.0, 100.0, 60.0);
        plate.holes.push(vec![
            Point::new(10.0, 10.0),
            Point::new(10.0, 20.0),
            Point::new(30.0, 20.0),
            Point::new(30.0, 10.0),
        ]);
        let cut = drawing.layer("plate", Role::Cut);
        cut.items.push(Item::Region {
            region: plate,
            fill: Tone::Black,
        });
        cut.items.push(Item::Circle {
            centre: Point::new(80.0, 30.0),
            radius_mm: 5.0,
            fill: Tone::Black,
        });
        drawing.layer("fold", Role::Score).items.push(Item::Line {
            points: vec![Point::new(0.0, 70.0), Point::new(100.0, 70.0)],
            closed: false,
            width_mm: 0.0,
            dash_mm: Some(2.0),
        });
        drawing
            .layer("caption", Role::Label)
            .items
            .push(Item::Text {
                at: Point::new(5.0, 75.0),
                size_mm: 3.5,
                text: "artuga 1/3".to_string(),
            });
        drawing
    }

    fn read(bytes: &[u8]) -> dxf::Drawing {
        dxf::Drawing::load(&mut std::io::Cursor::new(bytes)).expect("the dxf crate reads it")
    }

    fn polylines(document: &dxf::Drawing) -> Vec<(String, &LwPolyline)> {
        document
            .entities()
            .filter_map(|e| match &e.specific {
                EntityType::LwPolyline(p) => Some((e.common.layer.clone(), p)),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn round_trip_keeps_units_version_layers_and_coordinates() {
        let drawing = sample();
        let document = read(&to_dxf(&drawing));
        assert_eq!(document.header.version, AcadVersion::R2000);
        assert_eq!(document.header.default_drawing_units, Units::Millimeters);
        assert_eq!(document.header.drawing_units, DrawingUnits::Metric);

        let mut layers: Vec<(String, Option<u8>)> = document
            .layers()
            .map(|l| (l.name.clone(), l.color.index()))
            .collect();
        layers.sort();
        assert_eq!(
            layers,
            vec![
                ("0".to_string(), Some(7)),
                ("CUT".to_string(), Some(1)),
                ("ENGRAVE".to_string(), Some(7)),
                ("SCORE".to_string(), Some(5)),
            ]
        );

        let lines = polylines(&document);
        assert_eq!(lines.len(), 3, "hole, outer, score line");
        let Item::Region { region, .. } = &drawing.layers[0].items[0] else {
            unreachable!("the sample's first item is a region")
        };
        let expected = [
            ("CUT", &region.holes[0], true),
            ("CUT", &region.outer, true),
        ];
        for ((layer, line), (want_layer, ring, closed)) in lines.iter().zip(expected) {
            assert_eq!(layer, want_layer);
            assert_eq!(line.is_closed(), closed);
            assert_eq!(line.constant_width, 0.0);
            assert_eq!(line.vertices.len(), ring.len());
            for (v, p) in line.vertices.iter().zip(ring) {
                assert!((v.x - p.x).abs() < 1e-9 && (v.y - p.y).abs() < 1e-9);
            }
        }
        let (layer, score) = &lines[2];
        assert_eq!(layer, "SCORE");
        assert!(!score.is_closed());
        assert_eq!((score.vertices[1].x, score.vertices[1].y), (100.0, 70.0));

        let circles: Vec<&Circle> = document
            .entities()
            .filter_map(|e| match &e.specific {
                EntityType::Circle(c) if e.common.layer == "CUT" => Some(c),
                _ => None,
            })
            .collect();
        assert_eq!(circles.len(), 1);
        assert_eq!(
            (circles[0].center.x, circles[0].center.y, circles[0].radius),
            (80.0, 30.0, 5.0)
        );
        let texts: Vec<&Text> = document
            .entities()
            .filter_map(|e| match &e.specific {
                EntityType::Text(t) if e.common.layer == "ENGRAVE" => Some(t),
                _ => None,
            })
            .collect();
        assert_eq!(texts.len(), 1);
        assert_eq!(texts[0].value, "artuga 1/3");
        assert_eq!(texts[0].text_height, 3.5);
        assert_eq!((texts[0].location.x, texts[0].location.y), (5.0, 75.0));
        assert!(document.entities().all(|e| e.common.color.is_by_layer()));
    }

    #[test]
    fn the_header_states_r2000_millimetres_and_metric() {
        let text = String::from_utf8(to_dxf(&sample())).expect("ASCII DXF");
        assert!(
            text.contains("  9\r\n$ACADVER\r\n  1\r\nAC1015\r\n"),
            "{text:.400}"
        );
        assert!(text.contains("  9\r\n$INSUNITS\r\n 70\r\n     4\r\n"));
        assert!(text.contains("  9\r\n$MEASUREMENT\r\n 70\r\n     1\r\n"));
        assert!(text.contains("  9\r\n$TDCREATE\r\n 40\r\n2451544.5\r\n"));
        assert!(text.contains("  9\r\n$TDUUPDATE\r\n 40\r\n2451544.5\r\n"));
    }

    #[test]
    fn limits_follow_the_page_in_millimetres_in_model_and_paper_space() {
        let document = read(&to_dxf(&sample()));
        let h = &document.header;
        for (p, want) in [
            (&h.minimum_drawing_limits, (0.0, 0.0)),
            (&h.maximum_drawing_limits, (120.0, 80.0)),
            (&h.paperspace_minimum_drawing_limits, (0.0, 0.0)),
            (&h.paperspace_maximum_drawing_limits, (120.0, 80.0)),
            (&h.minimum_drawing_extents, (0.0, 0.0)),
            (&h.maximum_drawing_extents, (100.0, 75.0)),
        ] {
            assert_eq!((p.x, p.y), want);
        }
        assert_eq!(h.viewport_view_scale_factor, 1.0, "$PSVPSCALE: 1:1");
        // Something drawn beyond the page grows the limits to hold it.
        let mut wide = sample();
        wide.layers[0].items.push(Item::Circle {
            centre: Point::new(130.0, 40.0),
            radius_mm: 5.0,
            fill: Tone::Black,
        });
        let h = read(&to_dxf(&wide)).header;
        assert_eq!(h.paperspace_maximum_drawing_limits.x, 135.0);
    }

    #[test]
    fn every_table_head_has_its_own_handle_below_the_seed() {
        let text = String::from_utf8(to_dxf(&sample())).unwrap();
        let lines: Vec<&str> = text.split("\r\n").collect();
        let mut handles = Vec::new();
        let mut tables = 0;
        for (i, w) in lines.windows(6).enumerate() {
            if w[0] == "  0" && w[1] == "TABLE" {
                tables += 1;
                assert_eq!((w[4], w[5]), ("  5", lines[i + 5]), "{}", w[3]);
            }
            if w[0] == "  5" && lines[i.saturating_sub(1)] != "$HANDSEED" {
                handles.push(u64::from_str_radix(w[1], 16).expect("hex handle"));
            }
        }
        assert!(
            tables >= 7,
            "the crate writes at least seven tables: {tables}"
        );
        let seed_at = lines.iter().position(|l| *l == "$HANDSEED").unwrap();
        let seed = u64::from_str_radix(lines[seed_at + 2], 16).unwrap();
        let mut unique = handles.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), handles.len(), "handles are unique");
        assert!(handles.iter().all(|&h| h < seed), "{handles:?} vs {seed:X}");
        // The crate still reads it.
        assert_eq!(read(text.as_bytes()).entities().count(), 5);
    }

    #[test]
    fn the_same_drawing_gives_byte_identical_files() {
        let first = to_dxf(&sample());
        std::thread::sleep(std::time::Duration::from_millis(1100));
        assert_eq!(first, to_dxf(&sample()));
        let document = read(&first);
        assert_ne!(
            document.header.fingerprint_guid,
            document.header.version_guid
        );
        assert!(!document.header.fingerprint_guid.is_nil());
        let mut other = sample();
        other.layers[0].items.pop();
        assert_ne!(
            read(&to_dxf(&other)).header.fingerprint_guid,
            document.header.fingerprint_guid,
            "GUIDs follow the content"
        );
    }

    #[test]
    fn only_used_layers_are_declared_and_print_has_its_own() {
        let mut drawing = Drawing::new(10.0, 10.0, "print");
        drawing.layer("art", Role::Print).items.push(Item::Region {
            region: Region::rectangle(1.0, 1.0, 2.0, 2.0),
            fill: Tone::Black,
        });
        drawing.layer("empty", Role::Cut);
        drawing
            .layer("degenerate", Role::Score)
            .items
            .push(Item::Line {
                points: vec![Point::new(1.0, 1.0)],
                closed: false,
                width_mm: 0.0,
                dash_mm: None,
            });
        let document = read(&to_dxf(&drawing));
        let mut names: Vec<String> = document.layers().map(|l| l.name.clone()).collect();
        names.sort();
        assert_eq!(names, ["0", "PRINT"]);
        assert_eq!(document.entities().count(), 1);
    }

    #[test]
    fn odd_input_never_panics() {
        let mut drawing = Drawing::new(f64::NAN, -1.0, "odd");
        let layer = drawing.layer("x", Role::Engrave);
        layer.items.push(Item::Text {
            at: Point::new(0.0, 0.0),
            size_mm: 2.0,
            text: "line\nbreak é ✓".to_string(),
        });
        layer.items.push(Item::Circle {
            centre: Point::new(f64::INFINITY, 0.0),
            radius_mm: -1.0,
            fill: Tone::White,
        });
        layer.items.push(Item::Region {
            region: Region {
                outer: vec![Point::new(0.0, 0.0)],
                holes: vec![vec![]],
            },
            fill: Tone::White,
        });
        let document = read(&to_dxf(&drawing));
        assert_eq!(document.entities().count(), 1, "only the text");
        assert!(to_dxf(&Drawing::new(1.0, 1.0, "empty")).len() > 100);
    }
}

//! `artuga make marker`: the print artifacts (SVG, PDF, PNG) of one marker.

use super::{Made, check_dpi, default_dict, default_dpi, one};
use crate::error::Error;
use crate::model::dictionary::resolve as resolve_dictionary;
use crate::model::geometry::Region;
use crate::model::marker::Marker;
use crate::model::units::{format_mm, parse_length_mm};
use crate::output::FileRole;
use crate::output::artifact::{Artifact, Content, FormatList, Raster};
use crate::output::drawing::{Drawing, Item, Role, Tone};
use crate::output::print::{PageSpec, print_page};

printed_design! {
    /// Parameters of one printed marker: the keys of a `design = "marker"` template and, with the
    /// `cli` feature, the flags of `artuga make marker` (the same names, kebab-case). A key left out
    /// takes its serde default, which `artuga make marker --help` shows (the default marker is the
    /// ArTuga paper's: 4x4_50 id 0, 220 mm).
    pub struct MarkerParams for "marker" {
        head {
            /// Marker id.
            #[serde(default)]
            #[cfg_attr(feature = "cli", arg(long))]
            pub id: usize,
        }
        size: " Outer edge of the black border with a unit: mm, cm, m, in.",
        quiet_zone: " White quiet zone around the border, in cells.",
        middle {}
        format: " Formats, comma-separated: svg, pdf, png.",
        page: " PDF page: auto (the smallest A-size that holds it; beyond A0, fit), A4, A3, A2, A1, A0, Letter, WxHmm, fit.",
        dpi: " PNG resolution in dots per inch.",
        tail {}
    }
}

fn default_size() -> String {
    "220mm".to_string()
}
/// `auto`: the smallest A-size page that holds the marker, its crop marks and caption (A2 for
/// the default 220 mm marker), so every default combination makes a PDF.
fn default_page() -> String {
    "auto".to_string()
}
fn default_formats() -> FormatList {
    FormatList::Text("svg,pdf,png".to_string())
}

/// The formats a marker can be written in.
pub const MARKER_FORMATS: [&str; 3] = ["svg", "pdf", "png"];

impl MarkerParams {
    /// Builds the marker these parameters describe.
    pub fn marker(&self) -> Result<Marker, Error> {
        let dictionary = resolve_dictionary(&self.dict)?;
        let side_mm = parse_length_mm("size", &self.size)?;
        Ok(Marker::new(
            dictionary,
            self.id,
            side_mm,
            self.border,
            self.quiet_zone,
        )?)
    }
}

/// The printable artwork: a white square of the full extent with the black areas on top,
/// with the drawing's lower-left corner at the quiet zone's lower-left corner.
pub fn drawing(marker: &Marker) -> Drawing {
    let e = marker.extent_mm();
    let mut drawing = Drawing::new(e, e, &marker.title());
    drawing.description = marker.description();
    let layer = drawing.layer("marker", Role::Print);
    layer.items.push(Item::Region {
        region: Region::rectangle(0.0, 0.0, e, e),
        fill: Tone::White,
    });
    layer
        .items
        .extend(marker.black_regions().into_iter().map(|r| Item::Region {
            region: r.translated(e / 2.0, e / 2.0),
            fill: Tone::Black,
        }));
    drawing
}

/// The caption lines printed under a marker.
pub fn caption(marker: &Marker) -> Vec<String> {
    vec![
        format!(
            "artuga marker: dictionary {}, id {}, marker side {} mm (outer edge of the black border)",
            marker.dictionary().name(),
            marker.id(),
            format_mm(marker.side_mm())
        ),
        format!(
            "cell {} mm, border {} cell(s), quiet zone {} cell(s). Print at 100 % / actual size (no fit to page).",
            format_mm(marker.cell_mm()),
            marker.border_cells(),
            marker.quiet_zone_cells()
        ),
    ]
}

/// The manifest entry of a marker design.
pub fn design_entry(marker: &Marker, kind: &str, extra: serde_json::Value) -> serde_json::Value {
    let mut parameters = serde_json::json!({
        "dictionary": marker.dictionary().name(),
        "bits": marker.dictionary().bits(),
        "id": marker.id(),
        "side_mm": marker.side_mm(),
        "cell_mm": marker.cell_mm(),
        "border_cells": marker.border_cells(),
        "quiet_zone_cells": marker.quiet_zone_cells(),
        "extent_mm": marker.extent_mm(),
        "corner_order": "top-left, top-right, bottom-right, bottom-left",
        "frame": "marker centre origin, x right, y up, z out of the face; mm",
    });
    if let (Some(p), serde_json::Value::Object(e)) = (parameters.as_object_mut(), extra) {
        p.extend(e);
    }
    serde_json::json!({"kind": kind, "folder": ".", "parameters": parameters})
}

/// Builds the print artifacts of one marker: `marker-<dict>-<id>.{svg,pdf,png}`.
pub fn make(params: &MarkerParams) -> Result<Made, Error> {
    let marker = params.marker()?;
    let formats = params.format.resolve(&MARKER_FORMATS)?;
    let page = PageSpec::parse(&params.page)?;
    let dpi = check_dpi(params.dpi)?;
    let stem = format!(
        "marker-{}-{}",
        crate::output::file_name_part(marker.dictionary().name()),
        marker.id()
    );
    let design = drawing(&marker);
    let mut artifacts = Vec::new();
    for format in &formats {
        let content = match format.as_str() {
            "svg" => Content::Svg(design.clone()),
            "pdf" => Content::Pdf {
                title: design.title.clone(),
                pages: vec![print_page(&design, &caption(&marker), &page)?],
            },
            _ => Content::Png(Raster::new(design.clone(), dpi)?),
        };
        artifacts.push(Artifact::new(
            format!("{stem}.{format}"),
            content,
            FileRole::Print,
        ));
    }
    let entry = design_entry(
        &marker,
        "marker",
        serde_json::json!({"page": params.page, "dpi": dpi, "formats": formats}),
    );
    Ok(Made {
        artifacts,
        designs: vec![entry],
    })
}

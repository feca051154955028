//! `artuga make sheet`: many markers on 1:1 pages with cut guides, each captioned with its id.

use super::{Made, check_dpi, default_dict, default_dpi, default_page, one};
use crate::error::Error;
use crate::model::dictionary::resolve as resolve_dictionary;
use crate::model::marker::Marker;
use crate::model::units::{format_mm, parse_length_mm};
use crate::output::FileRole;
use crate::output::artifact::{Artifact, Content, FormatList, Raster};
use crate::output::print::{PageSpec, sheet_pages};

printed_design! {
    /// Parameters of a sheet of markers: the keys of a `design = "sheet"` template and, with the
    /// `cli` feature, the flags of `artuga make sheet` (the same names, kebab-case). A key left out
    /// takes its serde default, which `artuga make sheet --help` shows.
    pub struct SheetParams for "sheet" {
        head {
            /// Ids, ranges and lists: 0-11 or 0,3,5-9.
            #[serde(default = "default_ids")]
            #[cfg_attr(feature = "cli", arg(long))]
            pub ids: String,
        }
        size: " Outer edge of each marker's black border with a unit: mm, cm, m, in.",
        quiet_zone: " White quiet zone around each border, in cells.",
        middle {}
        format: " Formats, comma-separated: pdf (all pages in one file), svg and png (one file per page).",
        page: " Page: A4, A3, A2, A1, A0, Letter, WxHmm, auto (A4, or the smallest A-size that holds one marker; beyond A0, fit) or fit (one marker per page).",
        dpi: " PNG resolution in dots per inch.",
        tail {}
    }
}

fn default_ids() -> String {
    "0-11".to_string()
}
fn default_size() -> String {
    "50mm".to_string()
}
fn default_formats() -> FormatList {
    FormatList::Text("pdf,svg".to_string())
}

/// Parses `0-11`, `0,3,5-9` into ids in the order given (repeats dropped).
pub fn parse_ids(text: &str) -> Result<Vec<usize>, Error> {
    let bad = |part: &str| {
        Error::invalid(
            "ids",
            format!("'{part}' is not an id or a range; write ids like 0-11 or 0,3,5-9"),
        )
    };
    let mut ids = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (part, part),
        };
        let a: usize = a.parse().map_err(|_| bad(part))?;
        let b: usize = b.parse().map_err(|_| bad(part))?;
        if b < a {
            return Err(bad(part));
        }
        if ids.len() + (b - a) > 100_000 {
            return Err(Error::invalid(
                "ids",
                "more than 100000 ids; a sheet takes at most 100000",
            ));
        }
        ids.extend((a..=b).filter(|id| seen.insert(*id)));
    }
    if ids.is_empty() {
        return Err(bad(text));
    }
    Ok(ids)
}

/// The formats a sheet can be written in.
pub const SHEET_FORMATS: [&str; 3] = ["pdf", "svg", "png"];

/// Builds `sheet-<dict>.pdf` (all pages) and `sheet-<dict>-p<N>.{svg,png}`.
pub fn make(params: &SheetParams) -> Result<Made, Error> {
    let dictionary = resolve_dictionary(&params.dict)?;
    let side_mm = parse_length_mm("size", &params.size)?;
    let ids = parse_ids(&params.ids)?;
    let formats = params.format.resolve(&SHEET_FORMATS)?;
    let page = PageSpec::parse(&params.page)?;
    let dpi = check_dpi(params.dpi)?;
    let markers = ids
        .iter()
        .map(|&id| {
            Marker::new(
                dictionary.clone(),
                id,
                side_mm,
                params.border,
                params.quiet_zone,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let designs: Vec<_> = markers
        .iter()
        .map(|m| {
            (
                crate::designs::marker::drawing(m),
                format!(
                    "{} id {}  ({} mm)",
                    dictionary.name(),
                    m.id(),
                    format_mm(m.side_mm())
                ),
            )
        })
        .collect();
    // Three short lines, so that the footer stays on an A4 page (one line ran off it).
    let footer = vec![
        format!(
            "artuga sheet: dictionary {}, marker side {} mm, cell {} mm",
            dictionary.name(),
            format_mm(side_mm),
            format_mm(markers[0].cell_mm())
        ),
        "(the marker side is the outer edge of the black border).".to_string(),
        "Print at 100 % / actual size; cut along the dashed lines.".to_string(),
    ];
    let pages = sheet_pages(&designs, &footer, &page)?;
    let stem = format!("sheet-{}", crate::output::file_name_part(dictionary.name()));
    let mut artifacts = Vec::new();
    for format in &formats {
        match format.as_str() {
            "pdf" => artifacts.push(Artifact::new(
                format!("{stem}.pdf"),
                Content::Pdf {
                    title: stem.clone(),
                    pages: pages.clone(),
                },
                FileRole::Print,
            )),
            "svg" => {
                for (i, p) in pages.iter().enumerate() {
                    artifacts.push(Artifact::new(
                        format!("{stem}-p{}.svg", i + 1),
                        Content::Svg(p.clone()),
                        FileRole::Print,
                    ));
                }
            }
            _ => {
                for (i, p) in pages.iter().enumerate() {
                    artifacts.push(Artifact::new(
                        format!("{stem}-p{}.png", i + 1),
                        Content::Png(Raster::new(p.clone(), dpi)?),
                        FileRole::Print,
                    ));
                }
            }
        }
    }
    let entry = serde_json::json!({
        "kind": "sheet",
        "folder": ".",
        "parameters": {
            "dictionary": dictionary.name(),
            "ids": ids,
            "side_mm": side_mm,
            "border_cells": params.border,
            "quiet_zone_cells": params.quiet_zone,
            "page": params.page,
            "pages": pages.len(),
            "dpi": dpi,
            "formats": formats,
        }
    });
    Ok(Made {
        artifacts,
        designs: vec![entry],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn id_lists_and_ranges_parse_in_order() {
        assert_eq!(parse_ids("0-3").unwrap(), vec![0, 1, 2, 3]);
        assert_eq!(parse_ids("5, 1-2,5").unwrap(), vec![5, 1, 2]);
        assert!(parse_ids("3-1").is_err());
        assert!(parse_ids("a").is_err());
        assert!(parse_ids("").is_err());
    }

    #[test]
    fn six_50mm_markers_fit_one_a4_page_and_twelve_need_two() {
        // 50 mm + a 1-cell quiet zone is 66.7 mm; with cut-guide padding, A4 takes 2 x 3.
        let pages = |ids: &str| {
            let made = make(&SheetParams {
                ids: ids.into(),
                ..SheetParams::default()
            })
            .unwrap();
            made.designs[0]["parameters"]["pages"].as_u64().unwrap()
        };
        assert_eq!(pages("0-5"), 1);
        assert_eq!(pages("0-11"), 2);
        assert_eq!(pages("0-30"), 6);
    }
}

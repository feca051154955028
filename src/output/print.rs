//! Print layout: pages, 1:1 placement, crop marks, the scale-check bar and captions.
//!
//! Turns a design [`Drawing`] into page drawings for PDF: the design centred at true size, crop
//! marks just outside its corners, and below it a 100 mm scale bar and a caption. Sheets tile
//! several designs on as many pages as needed with dashed cut guides between them.

use crate::model::geometry::Point;
use crate::model::units::format_mm;
use crate::output::drawing::{Drawing, Item, Role};
use thiserror::Error;

/// Distance from the page edge that is kept free (mm): most printers cannot print closer.
pub const PAGE_MARGIN_MM: f64 = 6.0;
/// Gap between the design and its crop marks (mm).
pub const CROP_GAP_MM: f64 = 2.0;
/// Length of a crop mark (mm).
pub const CROP_LENGTH_MM: f64 = 5.0;
/// Length of the scale-check bar (mm).
pub const SCALE_BAR_MM: f64 = 100.0;
/// Caption font size (mm).
pub const CAPTION_SIZE_MM: f64 = 3.0;
/// Line pitch of the caption (mm).
pub const CAPTION_PITCH_MM: f64 = 4.5;

/// Named paper sizes (portrait, mm).
pub const PAPER_SIZES: [(&str, f64, f64); 6] = [
    ("A4", 210.0, 297.0),
    ("A3", 297.0, 420.0),
    ("A2", 420.0, 594.0),
    ("A1", 594.0, 841.0),
    ("A0", 841.0, 1189.0),
    ("Letter", 215.9, 279.4),
];

/// Why a page cannot hold the design.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PrintError {
    /// The page name or size is not understood.
    #[error(
        "page: '{text}' is not a page; allowed A4, A3, A2, A1, A0, Letter, WxHmm (e.g. 300x400mm), auto or fit"
    )]
    UnknownPage {
        /// The text as given.
        text: String,
    },
    /// The page is larger than a PDF page may be.
    #[error(
        "page: {width} x {height} mm is larger than a PDF page may be ({max} mm per side); choose a smaller design or page"
    )]
    TooLarge {
        /// Width (mm, formatted).
        width: String,
        /// Height (mm, formatted).
        height: String,
        /// The limit (mm).
        max: f64,
    },
    /// The page is too small.
    #[error(
        "page: {page} ({page_w} x {page_h} mm) is too small; the design with its margins, crop marks and caption needs {need_w} x {need_h} mm; choose a larger page, auto or fit"
    )]
    TooSmall {
        /// Page name.
        page: String,
        /// Page width (mm, formatted).
        page_w: String,
        /// Page height (mm, formatted).
        page_h: String,
        /// Needed width (mm, formatted).
        need_w: String,
        /// Needed height (mm, formatted).
        need_h: String,
    },
}

/// The largest page side PDF allows: 14 400 pt = 200 in (ISO 32000-1, Annex C).
pub const MAX_PAGE_MM: f64 = 5080.0;

/// Which page to print on.
#[derive(Debug, Clone, PartialEq)]
pub enum PageSpec {
    /// A fixed page (named or custom), portrait as given.
    Size {
        /// Name for messages (`A4`, `300x400mm`).
        name: String,
        /// Width (mm).
        width_mm: f64,
        /// Height (mm).
        height_mm: f64,
    },
    /// The smallest of A4, A3, A2, A1, A0 that holds the design; beyond A0, a page exactly as
    /// large as it needs ([`PageSpec::Fit`]).
    Auto,
    /// A custom page exactly as large as the design, its marks and caption need.
    Fit,
}

impl PageSpec {
    /// Parses `A4` … `A0`, `Letter` (any case), `WxH` with a unit (`300x400mm`), `auto`, `fit`.
    pub fn parse(text: &str) -> Result<PageSpec, PrintError> {
        let t = text.trim();
        let unknown = || PrintError::UnknownPage {
            text: text.to_string(),
        };
        match t.to_ascii_lowercase().as_str() {
            "auto" => return Ok(PageSpec::Auto),
            "fit" => return Ok(PageSpec::Fit),
            _ => {}
        }
        if let Some((name, w, h)) = PAPER_SIZES
            .iter()
            .find(|(n, _, _)| n.eq_ignore_ascii_case(t))
        {
            return Ok(PageSpec::Size {
                name: name.to_string(),
                width_mm: *w,
                height_mm: *h,
            });
        }
        let (width_mm, height_mm) =
            crate::model::units::parse_size_mm("page", t).map_err(|_| unknown())?;
        Ok(PageSpec::Size {
            name: format!("{}x{}mm", format_mm(width_mm), format_mm(height_mm)),
            width_mm,
            height_mm,
        })
    }

    /// The page that holds content of `need_w × need_h` mm, or why none does.
    pub fn resolve(&self, need_w: f64, need_h: f64) -> Result<(String, f64, f64), PrintError> {
        let fits = |w: f64, h: f64| w + 1e-9 >= need_w && h + 1e-9 >= need_h;
        let too_small = |name: &str, w: f64, h: f64| PrintError::TooSmall {
            page: name.to_string(),
            page_w: format_mm(w),
            page_h: format_mm(h),
            need_w: format_mm(need_w),
            need_h: format_mm(need_h),
        };
        let resolved = self.resolve_unchecked(need_w, need_h, fits, too_small)?;
        if resolved.1 > MAX_PAGE_MM || resolved.2 > MAX_PAGE_MM {
            return Err(PrintError::TooLarge {
                width: format_mm(resolved.1),
                height: format_mm(resolved.2),
                max: MAX_PAGE_MM,
            });
        }
        Ok(resolved)
    }

    fn resolve_unchecked(
        &self,
        need_w: f64,
        need_h: f64,
        fits: impl Fn(f64, f64) -> bool,
        too_small: impl Fn(&str, f64, f64) -> PrintError,
    ) -> Result<(String, f64, f64), PrintError> {
        match self {
            PageSpec::Size {
                name,
                width_mm,
                height_mm,
            } => {
                if fits(*width_mm, *height_mm) {
                    Ok((name.clone(), *width_mm, *height_mm))
                } else {
                    Err(too_small(name, *width_mm, *height_mm))
                }
            }
            PageSpec::Auto => Ok(PAPER_SIZES[..5]
                .iter()
                .find(|(_, w, h)| fits(*w, *h))
                .map(|(n, w, h)| (n.to_string(), *w, *h))
                .unwrap_or_else(|| ("fit".to_string(), need_w, need_h))),
            PageSpec::Fit => Ok(("fit".to_string(), need_w, need_h)),
        }
    }
}

/// Height of the caption block under the design: gap, scale bar with labels, caption lines.
fn caption_height(lines: usize) -> f64 {
    4.0 + 8.0 + lines as f64 * CAPTION_PITCH_MM
}

/// Draws the scale bar and caption with the top of the block at (`x`, `top`).
fn caption_block(layer: &mut Vec<Item>, x: f64, top: f64, lines: &[String]) {
    let bar_y = top - 4.0 - 3.0;
    let line = |points: Vec<Point>, width_mm: f64| Item::Line {
        points,
        closed: false,
        width_mm,
        dash_mm: None,
    };
    layer.push(line(
        vec![Point::new(x, bar_y), Point::new(x + SCALE_BAR_MM, bar_y)],
        0.3,
    ));
    for k in 0..=10 {
        let tx = x + k as f64 * SCALE_BAR_MM / 10.0;
        let tick = if k % 5 == 0 { 3.0 } else { 1.5 };
        layer.push(line(
            vec![Point::new(tx, bar_y), Point::new(tx, bar_y + tick)],
            0.2,
        ));
    }
    let text = |at: Point, text: &str| Item::Text {
        at,
        size_mm: CAPTION_SIZE_MM,
        text: text.to_string(),
    };
    layer.push(text(
        Point::new(x + SCALE_BAR_MM + 3.0, bar_y),
        "100 mm scale check",
    ));
    layer.push(text(Point::new(x, bar_y - 4.5), "0"));
    layer.push(text(Point::new(x + SCALE_BAR_MM - 3.0, bar_y - 4.5), "100"));
    for (i, l) in lines.iter().enumerate() {
        layer.push(text(
            Point::new(x, bar_y - 4.5 - (i + 1) as f64 * CAPTION_PITCH_MM),
            l,
        ));
    }
}

/// Crop marks just outside the rectangle (x, y, w, h).
fn crop_marks(items: &mut Vec<Item>, x: f64, y: f64, w: f64, h: f64) {
    let (g, l) = (CROP_GAP_MM, CROP_LENGTH_MM);
    for (cx, cy, sx, sy) in [
        (x, y, -1.0, -1.0),
        (x + w, y, 1.0, -1.0),
        (x + w, y + h, 1.0, 1.0),
        (x, y + h, -1.0, 1.0),
    ] {
        for (dx, dy) in [(sx, 0.0), (0.0, sy)] {
            items.push(Item::Line {
                points: vec![
                    Point::new(cx + dx * g, cy + dy * g),
                    Point::new(cx + dx * (g + l), cy + dy * (g + l)),
                ],
                closed: false,
                width_mm: 0.15,
                dash_mm: None,
            });
        }
    }
}

/// One page with `design` at 1:1, crop marks, the scale bar and `caption` lines.
///
/// The design is centred horizontally; design and caption together are centred vertically.
pub fn print_page(
    design: &Drawing,
    caption: &[String],
    page: &PageSpec,
) -> Result<Drawing, PrintError> {
    let frame = CROP_GAP_MM + CROP_LENGTH_MM;
    let caption_w = SCALE_BAR_MM + 40.0;
    let block_w = (design.width_mm + 2.0 * frame).max(caption_w);
    let block_h = design.height_mm + 2.0 * frame + caption_height(caption.len());
    let (_, page_w, page_h) = page.resolve(
        block_w + 2.0 * PAGE_MARGIN_MM,
        block_h + 2.0 * PAGE_MARGIN_MM,
    )?;
    let mut out = Drawing::new(page_w, page_h, &design.title);
    out.description = design.description.clone();
    let x = (page_w - design.width_mm) / 2.0;
    let block_top = (page_h + block_h) / 2.0;
    let y = block_top - frame - design.height_mm;
    out.place(design, x, y);
    let mut marks = Vec::new();
    crop_marks(&mut marks, x, y, design.width_mm, design.height_mm);
    let caption_x = (page_w - block_w) / 2.0 + (block_w - caption_w).max(0.0) / 2.0;
    caption_block(
        &mut marks,
        caption_x.max(PAGE_MARGIN_MM),
        y - frame,
        caption,
    );
    out.layers.push(crate::output::drawing::Layer {
        name: "marks".to_string(),
        role: Role::Label,
        items: marks,
    });
    Ok(out)
}

/// Tiles designs (all the same size) with a caption under each on as many pages as needed,
/// with dashed cut guides between tiles and the scale bar and `footer` on every page.
pub fn sheet_pages(
    designs: &[(Drawing, String)],
    footer: &[String],
    page: &PageSpec,
) -> Result<Vec<Drawing>, PrintError> {
    let Some((first, _)) = designs.first() else {
        return Ok(Vec::new());
    };
    let pad = 4.0;
    let label_h = 5.0;
    let tile_w = first.width_mm + 2.0 * pad;
    let tile_h = first.height_mm + label_h + 2.0 * pad;
    let footer_h = caption_height(footer.len());
    let need_w = tile_w.max(SCALE_BAR_MM + 40.0) + 2.0 * PAGE_MARGIN_MM;
    let need_h = tile_h + footer_h + 2.0 * PAGE_MARGIN_MM;
    // A sheet's auto: A4, or the smallest page that holds one marker when A4 does not.
    let page = match page {
        PageSpec::Auto => {
            let a4 = PageSpec::parse("A4").expect("A4 is a page");
            if a4.resolve(need_w, need_h).is_ok() {
                a4
            } else {
                PageSpec::Auto
            }
        }
        other => other.clone(),
    };
    let (_, page_w, page_h) = page.resolve(need_w, need_h)?;
    let cols = (((page_w - 2.0 * PAGE_MARGIN_MM) / tile_w).floor() as usize).max(1);
    let rows = (((page_h - 2.0 * PAGE_MARGIN_MM - footer_h) / tile_h).floor() as usize).max(1);
    let per_page = if matches!(page, PageSpec::Fit) {
        1
    } else {
        cols * rows
    };
    let cols = if per_page == 1 { 1 } else { cols };
    let grid_w = cols as f64 * tile_w;
    let left = (page_w - grid_w) / 2.0;
    let top = page_h - PAGE_MARGIN_MM;
    let mut pages = Vec::new();
    for (page_index, chunk) in designs.chunks(per_page).enumerate() {
        let mut out = Drawing::new(
            page_w,
            page_h,
            &format!("{} (page {})", first.title, page_index + 1),
        );
        let mut marks = Vec::new();
        for (k, (design, label)) in chunk.iter().enumerate() {
            let (r, c) = (k / cols, k % cols);
            let tile_left = left + c as f64 * tile_w;
            let tile_top = top - r as f64 * tile_h;
            out.place(design, tile_left + pad, tile_top - pad - design.height_mm);
            marks.push(Item::Text {
                at: Point::new(
                    tile_left + pad,
                    tile_top - pad - design.height_mm - label_h + 1.0,
                ),
                size_mm: CAPTION_SIZE_MM,
                text: label.clone(),
            });
        }
        let used_rows = chunk.len().div_ceil(cols);
        let guide = |a: Point, b: Point| Item::Line {
            points: vec![a, b],
            closed: false,
            width_mm: 0.1,
            dash_mm: Some(2.0),
        };
        let bottom = top - used_rows as f64 * tile_h;
        for c in 0..=cols {
            let gx = left + c as f64 * tile_w;
            marks.push(guide(Point::new(gx, top), Point::new(gx, bottom)));
        }
        for r in 0..=used_rows {
            let gy = top - r as f64 * tile_h;
            marks.push(guide(Point::new(left, gy), Point::new(left + grid_w, gy)));
        }
        caption_block(&mut marks, left.max(PAGE_MARGIN_MM), bottom, footer);
        out.layers.push(crate::output::drawing::Layer {
            name: "marks".to_string(),
            role: Role::Label,
            items: marks,
        });
        pages.push(out);
    }
    Ok(pages)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pages_parse_by_name_size_and_mode() {
        assert_eq!(
            PageSpec::parse("a4").unwrap(),
            PageSpec::Size {
                name: "A4".into(),
                width_mm: 210.0,
                height_mm: 297.0
            }
        );
        match PageSpec::parse("300x400mm").unwrap() {
            PageSpec::Size {
                width_mm,
                height_mm,
                ..
            } => assert_eq!((width_mm, height_mm), (300.0, 400.0)),
            other => panic!("{other:?}"),
        }
        match PageSpec::parse("30cmx40cm").unwrap() {
            PageSpec::Size {
                width_mm,
                height_mm,
                ..
            } => assert_eq!((width_mm, height_mm), (300.0, 400.0)),
            other => panic!("{other:?}"),
        }
        assert_eq!(PageSpec::parse("fit").unwrap(), PageSpec::Fit);
        assert!(PageSpec::parse("B5").is_err());
        assert!(PageSpec::parse("300x400").is_err());
    }

    #[test]
    fn a_design_too_wide_for_a4_is_refused_and_auto_picks_a_larger_sheet() {
        let design = Drawing::new(293.3, 293.3, "big");
        let error =
            print_page(&design, &["x".to_string()], &PageSpec::parse("A4").unwrap()).unwrap_err();
        assert!(
            error
                .to_string()
                .starts_with("page: A4 (210 x 297 mm) is too small"),
            "{error}"
        );
        let page = print_page(&design, &["x".to_string()], &PageSpec::Auto).unwrap();
        assert_eq!((page.width_mm, page.height_mm), (420.0, 594.0));
        // Beyond A0, auto is a page as large as the design needs.
        let huge = Drawing::new(1200.0, 1200.0, "huge");
        let page = print_page(&huge, &["x".to_string()], &PageSpec::Auto).unwrap();
        assert!(
            page.width_mm > 1200.0 && page.width_mm < 1300.0,
            "{}",
            page.width_mm
        );
    }

    #[test]
    fn the_design_keeps_its_size_on_the_page() {
        let mut design = Drawing::new(50.0, 50.0, "m");
        design.layer("art", Role::Print).items.push(Item::Region {
            region: crate::model::geometry::Region::rectangle(0.0, 0.0, 50.0, 50.0),
            fill: crate::output::drawing::Tone::Black,
        });
        let page = print_page(&design, &[], &PageSpec::parse("A4").unwrap()).unwrap();
        let Item::Region { region, .. } = &page.layers[0].items[0] else {
            panic!()
        };
        let xs: Vec<f64> = region.outer.iter().map(|p| p.x).collect();
        let width = xs.iter().cloned().fold(f64::MIN, f64::max)
            - xs.iter().cloned().fold(f64::MAX, f64::min);
        assert!((width - 50.0).abs() < 1e-9);
        assert!(
            (xs.iter().cloned().fold(f64::MAX, f64::min) - 80.0).abs() < 1e-9,
            "centred on 210 mm"
        );
    }
}

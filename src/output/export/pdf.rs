//! PDF writer (printpdf): true 1:1 vector pages, one [`Drawing`] per page, sized in mm.
//!
//! Fills are DeviceGray; cut outlines red, score blue, hairlines 0.01 mm. Text uses the
//! standard Helvetica that every viewer has. The output is deterministic: dates are the epoch
//! and the trailer `/ID` is derived from the content instead of printpdf's counter.

use crate::model::geometry::Point as MmPoint;
use crate::output::drawing::{Drawing, Item, Role, Tone};
use printpdf::{
    BuiltinFont, Color, Greyscale, Line, LineDashPattern, LinePoint, Mm, Op, PaintMode,
    PdfDocument, PdfFontHandle, PdfPage, PdfSaveOptions, Point, Polygon, PolygonRing, Pt, Rgb,
    TextItem, WindingOrder,
};

/// Hairline width (mm).
const HAIRLINE_MM: f64 = 0.01;

fn pt(p: &MmPoint) -> Point {
    Point::new(Mm(p.x as f32), Mm(p.y as f32))
}

fn ring(points: &[MmPoint]) -> PolygonRing {
    PolygonRing {
        points: points
            .iter()
            .map(|p| LinePoint {
                p: pt(p),
                bezier: false,
            })
            .collect(),
    }
}

/// The ring of a circle as four cubic Bézier arcs (κ = 0.5523, error < 0.03 % of the radius).
fn circle_ring(centre: &MmPoint, r: f64) -> PolygonRing {
    const KAPPA: f64 = 0.552_284_749_831;
    let k = KAPPA * r;
    let (cx, cy) = (centre.x, centre.y);
    let p = |x: f64, y: f64, bezier: bool| LinePoint {
        p: pt(&MmPoint::new(x, y)),
        bezier,
    };
    PolygonRing {
        points: vec![
            p(cx + r, cy, false),
            p(cx + r, cy + k, true),
            p(cx + k, cy + r, true),
            p(cx, cy + r, false),
            p(cx - k, cy + r, true),
            p(cx - r, cy + k, true),
            p(cx - r, cy, false),
            p(cx - r, cy - k, true),
            p(cx - k, cy - r, true),
            p(cx, cy - r, false),
            p(cx + k, cy - r, true),
            p(cx + r, cy - k, true),
        ],
    }
}

fn grey(level: f32) -> Color {
    Color::Greyscale(Greyscale {
        percent: level,
        icc_profile: None,
    })
}

fn stroke_colour(role: Role) -> Color {
    let rgb = |r, g, b| {
        Color::Rgb(Rgb {
            r,
            g,
            b,
            icc_profile: None,
        })
    };
    match role {
        Role::Cut => rgb(1.0, 0.0, 0.0),
        Role::Score => rgb(0.0, 0.0, 1.0),
        Role::Print | Role::Engrave | Role::Label => grey(0.0),
    }
}

fn tone(t: Tone) -> Color {
    grey(f32::from(t.level()) / 255.0)
}

fn page_ops(drawing: &Drawing) -> Vec<Op> {
    let mut ops = Vec::new();
    for layer in &drawing.layers {
        let outline = matches!(layer.role, Role::Cut | Role::Score);
        ops.push(Op::SaveGraphicsState);
        ops.push(Op::SetOutlineColor {
            col: stroke_colour(layer.role),
        });
        ops.push(Op::SetOutlineThickness {
            pt: Mm(HAIRLINE_MM as f32).into_pt(),
        });
        for item in &layer.items {
            let polygon = |rings: Vec<PolygonRing>| Polygon {
                rings,
                mode: if outline {
                    PaintMode::Stroke
                } else {
                    PaintMode::Fill
                },
                winding_order: WindingOrder::EvenOdd,
            };
            match item {
                Item::Region { region, fill } => {
                    let mut rings: Vec<PolygonRing> =
                        region.holes.iter().map(|h| ring(h)).collect();
                    rings.push(ring(&region.outer));
                    if !outline {
                        ops.push(Op::SetFillColor { col: tone(*fill) });
                    }
                    ops.push(Op::DrawPolygon {
                        polygon: polygon(rings),
                    });
                }
                Item::Circle {
                    centre,
                    radius_mm,
                    fill,
                } => {
                    if !outline {
                        ops.push(Op::SetFillColor { col: tone(*fill) });
                    }
                    ops.push(Op::DrawPolygon {
                        polygon: polygon(vec![circle_ring(centre, *radius_mm)]),
                    });
                }
                Item::Line {
                    points,
                    closed,
                    width_mm,
                    dash_mm,
                } => {
                    let width = if *width_mm > 0.0 {
                        *width_mm
                    } else {
                        HAIRLINE_MM
                    };
                    ops.push(Op::SetOutlineThickness {
                        pt: Mm(width as f32).into_pt(),
                    });
                    if let Some(dash) = dash_mm {
                        let d = Mm(*dash as f32).into_pt().0;
                        ops.push(Op::SetLineDashPattern {
                            dash: LineDashPattern::new(0.0, &[d, d]),
                        });
                    }
                    ops.push(Op::DrawLine {
                        line: Line {
                            points: ring(points).points,
                            is_closed: *closed,
                        },
                    });
                    if dash_mm.is_some() {
                        ops.push(Op::SetLineDashPattern {
                            dash: LineDashPattern::solid(),
                        });
                    }
                    ops.push(Op::SetOutlineThickness {
                        pt: Mm(HAIRLINE_MM as f32).into_pt(),
                    });
                }
                Item::Text { at, size_mm, text } => {
                    ops.extend([
                        Op::StartTextSection,
                        Op::SetTextCursor { pos: pt(at) },
                        Op::SetFont {
                            font: PdfFontHandle::Builtin(BuiltinFont::Helvetica),
                            size: Pt(Mm(*size_mm as f32).into_pt().0),
                        },
                        Op::SetFillColor { col: grey(0.0) },
                        Op::ShowText {
                            items: vec![TextItem::Text(text.clone())],
                        },
                        Op::EndTextSection,
                    ]);
                }
            }
        }
        ops.push(Op::RestoreGraphicsState);
    }
    ops
}

/// A 64-bit FNV-1a hash, for a content-derived document id.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Serialises pages (one drawing each, page size = drawing size) into a PDF.
pub fn to_pdf(title: &str, pages: &[Drawing]) -> Vec<u8> {
    let mut document = PdfDocument::new(title);
    document.metadata.info.producer = "artuga".to_string();
    document.metadata.info.creator = "artuga".to_string();
    let pdf_pages = pages
        .iter()
        .map(|d| PdfPage::new(Mm(d.width_mm as f32), Mm(d.height_mm as f32), page_ops(d)))
        .collect();
    document.with_pages(pdf_pages);
    let options = PdfSaveOptions::default();
    let mut warnings = Vec::new();
    let mut lo = document.to_lopdf_document(&options, &mut warnings);
    // printpdf draws the trailer /ID from a process-wide counter; make it content-derived.
    let mut identity = title.as_bytes().to_vec();
    for d in pages {
        identity.extend_from_slice(format!("{:?}", d.layers).as_bytes());
    }
    let id = format!("{:016x}{:016x}", fnv1a(&identity), fnv1a(title.as_bytes()));
    lo.trailer.set(
        "ID",
        lopdf::Object::Array(vec![
            lopdf::Object::String(id.clone().into_bytes(), lopdf::StringFormat::Literal),
            lopdf::Object::String(id.into_bytes(), lopdf::StringFormat::Literal),
        ]),
    );
    // printpdf writes an empty /GTS_PDFXVersion, which makes checkers take the file for a
    // broken PDF/X (these are plain PDFs), epoch dates (the files carry no date, so that they
    // are reproducible) and empty strings: drop them all.
    if let Ok(info) = lo.trailer.get(b"Info").and_then(|o| o.as_reference())
        && let Ok(dict) = lo.get_object_mut(info).and_then(|o| o.as_dict_mut())
    {
        for key in [
            &b"GTS_PDFXVersion"[..],
            b"CreationDate",
            b"ModDate",
            b"Trapped",
        ] {
            dict.remove(key);
        }
        let empty: Vec<Vec<u8>> = dict
            .iter()
            .filter(|(_, v)| matches!(v, lopdf::Object::String(s, _) if s.is_empty()))
            .map(|(k, _)| k.clone())
            .collect();
        for key in empty {
            dict.remove(&key);
        }
    }
    lo.compress();
    let mut bytes = Vec::new();
    // Writing into a Vec cannot fail.
    let _ = lo.save_to(&mut bytes);
    bytes
}

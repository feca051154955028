//! PNG writer (tiny-skia): rasterises a [`Drawing`] at a chosen resolution, anti-aliased,
//! 8-bit grayscale with the resolution stored in the `pHYs` chunk so that it prints at size.
//!
//! Text items are not rasterised (tiny-skia has no text); the PDF and SVG carry captions.

use crate::model::geometry::Point;
use crate::output::drawing::{Drawing, Item, Role, Tone};
use thiserror::Error;
use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Stroke, StrokeDash, Transform};

/// Why a PNG could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PngError {
    /// The resolution gives an image too small or too large.
    #[error("dpi: {dpi} gives a {width}x{height} px image; allowed 1..=30000 px per side")]
    Size {
        /// Requested resolution.
        dpi: f64,
        /// Resulting width (px).
        width: u64,
        /// Resulting height (px).
        height: u64,
    },
}

/// Largest image side (px).
const MAX_SIDE_PX: u64 = 30_000;

/// Image size in pixels of a drawing at `dpi`: each side rounded to the nearest pixel.
pub fn pixel_size(drawing: &Drawing, dpi: f64) -> (u64, u64) {
    let px = |mm: f64| (mm * dpi / 25.4).round().max(0.0) as u64;
    (px(drawing.width_mm), px(drawing.height_mm))
}

fn tone_paint(tone: Tone) -> Paint<'static> {
    let mut paint = Paint::default();
    let v = tone.level();
    paint.set_color_rgba8(v, v, v, 255);
    paint.anti_alias = true;
    paint
}

fn stroke_paint(role: Role) -> Paint<'static> {
    let mut paint = Paint::default();
    match role {
        Role::Cut => paint.set_color_rgba8(255, 0, 0, 255),
        Role::Score => paint.set_color_rgba8(0, 0, 255, 255),
        _ => paint.set_color_rgba8(0, 0, 0, 255),
    }
    paint.anti_alias = true;
    paint
}

fn add_ring(builder: &mut PathBuilder, ring: &[Point]) {
    for (i, p) in ring.iter().enumerate() {
        if i == 0 {
            builder.move_to(p.x as f32, p.y as f32);
        } else {
            builder.line_to(p.x as f32, p.y as f32);
        }
    }
    builder.close();
}

/// The image size of a drawing at `dpi` (see [`pixel_size`]), or why it cannot be rasterised:
/// a resolution that is not positive, or a side of 0 or more than 30000 px.
pub fn check_size(drawing: &Drawing, dpi: f64) -> Result<(u64, u64), PngError> {
    let (width, height) = pixel_size(drawing, dpi);
    if !(dpi.is_finite() && dpi > 0.0)
        || width == 0
        || height == 0
        || width > MAX_SIDE_PX
        || height > MAX_SIDE_PX
    {
        return Err(PngError::Size { dpi, width, height });
    }
    Ok((width, height))
}

/// Most bytes of RGBA pixels held at once: a larger image is rasterised in bands of rows, each
/// streamed into the PNG encoder, so the memory a raster takes is bounded by this and not by
/// its pixel count (a 30000 x 30000 px sheet would otherwise take 3.6 GB).
const BAND_BYTES: u64 = 64 << 20;

/// One thing to paint: its path in mm and how.
struct Mark {
    path: tiny_skia::Path,
    /// Filled with this paint, or stroked with this paint and stroke.
    paint: Paint<'static>,
    stroke: Option<Stroke>,
}

/// The drawing's items as paths and paints, in painting order (text is skipped).
fn marks(drawing: &Drawing, dpi: f64) -> Vec<Mark> {
    let mut marks = Vec::new();
    for layer in &drawing.layers {
        let outline = matches!(layer.role, Role::Cut | Role::Score);
        for item in &layer.items {
            let mut builder = PathBuilder::new();
            let (fill, stroke_width, dash) = match item {
                Item::Region { region, fill } => {
                    add_ring(&mut builder, &region.outer);
                    for hole in &region.holes {
                        add_ring(&mut builder, hole);
                    }
                    (Some(*fill), 0.0, None)
                }
                Item::Circle {
                    centre,
                    radius_mm,
                    fill,
                } => {
                    builder.push_circle(centre.x as f32, centre.y as f32, *radius_mm as f32);
                    (Some(*fill), 0.0, None)
                }
                Item::Line {
                    points,
                    closed,
                    width_mm,
                    dash_mm,
                } => {
                    for (i, p) in points.iter().enumerate() {
                        if i == 0 {
                            builder.move_to(p.x as f32, p.y as f32);
                        } else {
                            builder.line_to(p.x as f32, p.y as f32);
                        }
                    }
                    if *closed {
                        builder.close();
                    }
                    (None, *width_mm, *dash_mm)
                }
                Item::Text { .. } => continue,
            };
            let Some(path) = builder.finish() else {
                continue;
            };
            match fill {
                Some(tone) if !outline => marks.push(Mark {
                    path,
                    paint: tone_paint(tone),
                    stroke: None,
                }),
                _ => {
                    // At least one pixel wide so hairlines stay visible on screen.
                    let min_mm = 25.4 / dpi;
                    let mut stroke = Stroke {
                        width: stroke_width.max(min_mm) as f32,
                        ..Stroke::default()
                    };
                    if let Some(d) = dash {
                        stroke.dash = StrokeDash::new(vec![d as f32, d as f32], 0.0);
                    }
                    marks.push(Mark {
                        path,
                        paint: stroke_paint(layer.role),
                        stroke: Some(stroke),
                    });
                }
            }
        }
    }
    marks
}

/// Rasterises a drawing on a white background at `dpi` into PNG bytes (8-bit gray + pHYs, or
/// RGB when it has cut or score lines, which are drawn in colour), band by band of at most
/// [`BAND_BYTES`] of pixels.
pub fn to_png(drawing: &Drawing, dpi: f64) -> Result<Vec<u8>, PngError> {
    let (width, height) = check_size(drawing, dpi)?;
    let band_rows = (BAND_BYTES / (4 * width)).clamp(1, height);
    let mut pixmap =
        Pixmap::new(width as u32, band_rows as u32).ok_or(PngError::Size { dpi, width, height })?;
    let scale = (dpi / 25.4) as f32;
    // mm, y up → pixels, y down; the design centred, so the rounding of the image size to
    // whole pixels takes the same slack from opposite sides.
    let tx = (width as f32 - drawing.width_mm as f32 * scale) / 2.0;
    let ty = (height as f32 + drawing.height_mm as f32 * scale) / 2.0;
    let marks = marks(drawing, dpi);
    // Only cut and score lines have colour (red, blue); everything else is a gray level.
    let coloured = marks.iter().any(|m| match &m.paint.shader {
        tiny_skia::Shader::SolidColor(c) => c.red() != c.green() || c.green() != c.blue(),
        _ => false,
    });
    let (colour_type, channels) = if coloured {
        (png::ColorType::Rgb, 3)
    } else {
        (png::ColorType::Grayscale, 1)
    };
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width as u32, height as u32);
        encoder.set_color(colour_type);
        encoder.set_depth(png::BitDepth::Eight);
        let dots_per_metre = (dpi / 0.0254).round() as u32;
        encoder.set_pixel_dims(Some(png::PixelDimensions {
            xppu: dots_per_metre,
            yppu: dots_per_metre,
            unit: png::Unit::Meter,
        }));
        // Encoding into memory cannot fail for a checked size and these settings.
        let mut writer = encoder.write_header().expect("png header");
        let mut stream = writer.stream_writer().expect("png stream");
        let mut row = Vec::with_capacity(width as usize * channels);
        let mut y0 = 0;
        while y0 < height {
            let rows = band_rows.min(height - y0);
            if rows < band_rows {
                pixmap = Pixmap::new(width as u32, rows as u32).ok_or(PngError::Size {
                    dpi,
                    width,
                    height,
                })?;
            }
            pixmap.fill(tiny_skia::Color::WHITE);
            let transform = Transform::from_row(scale, 0.0, 0.0, -scale, tx, ty - y0 as f32);
            for mark in &marks {
                match &mark.stroke {
                    None => pixmap.fill_path(
                        &mark.path,
                        &mark.paint,
                        FillRule::EvenOdd,
                        transform,
                        None,
                    ),
                    Some(stroke) => {
                        pixmap.stroke_path(&mark.path, &mark.paint, stroke, transform, None)
                    }
                }
            }
            for line in pixmap.data().chunks_exact(4 * width as usize) {
                row.clear();
                if coloured {
                    row.extend(line.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]));
                } else {
                    row.extend(line.chunks_exact(4).map(|p| p[0]));
                }
                std::io::Write::write_all(&mut stream, &row).expect("png data");
            }
            y0 += rows;
        }
        stream.finish().expect("png end");
    }
    Ok(bytes)
}

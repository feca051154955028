//! Temperatures of a detected marker in a radiometric thermal frame: the median over the
//! marker's white cells (hot: taped aluminium on an ArTuga) and over its black cells (cold:
//! painted cork, the border included), and their difference, the thermal contrast.
//!
//! Each cell is read as the mean of a 3 × 3 grid of bilinear samples over its middle half (as
//! the decoder reads cells), so the heat-diffusion blur at the cells' edges does not enter;
//! the median over the cells of a colour ignores a cell spoilt by a reflection or a dead pixel.

use super::Detection;
use super::decode::{apply, square_to_quad};
use super::stats::median;
use crate::formats::radiometric::RadiometricScale;
use crate::model::dictionary::Dictionary;
use crate::model::image::Gray16;
use serde::Serialize;

/// A marker's temperatures as read (°C; the camera's emissivity setting applies).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MarkerTemperatures {
    /// Median of the hotter colour's cells (°C): the white cells of a hot-is-white marker.
    pub hot_c: f64,
    /// Median of the colder colour's cells (°C).
    pub cold_c: f64,
    /// `hot_c − cold_c` (K).
    pub contrast_k: f64,
    /// Cells read of the hotter colour.
    pub hot_cells: usize,
    /// Cells read of the colder colour.
    pub cold_cells: usize,
}

fn bilinear(img: &Gray16, x: f64, y: f64) -> f64 {
    let (w, h) = (img.width as i64, img.height as i64);
    let (fx, fy) = (x.floor(), y.floor());
    let (ax, ay) = (x - fx, y - fy);
    let c = |v: f64, n: i64| (v as i64).clamp(0, n - 1) as usize;
    let (x0, x1) = (c(fx, w), c(fx + 1.0, w));
    let (y0, y1) = (c(fy, h), c(fy + 1.0, h));
    let p = |xx: usize, yy: usize| f64::from(img.data[yy * img.width as usize + xx]);
    let top = p(x0, y0) * (1.0 - ax) + p(x1, y0) * ax;
    let bottom = p(x0, y1) * (1.0 - ax) + p(x1, y1) * ax;
    top * (1.0 - ay) + bottom * ay
}

/// The temperatures of `detection` (found in the 8-bit view of `counts`) read from the
/// radiometric frame `counts` through `scale`; `border_cells` as the detector was configured.
/// `None` when the frame is smaller than 2 × 2, the corners are degenerate, or the id is not
/// in `dictionary`.
pub fn marker_temperatures(
    counts: &Gray16,
    scale: &RadiometricScale,
    detection: &Detection,
    dictionary: &Dictionary,
    border_cells: usize,
) -> Option<MarkerTemperatures> {
    if counts.width < 2
        || counts.height < 2
        || counts.data.len() != counts.width as usize * counts.height as usize
    {
        return None;
    }
    let code = dictionary.code(detection.id)?;
    let h = square_to_quad(&detection.corners)?;
    let bits = dictionary.bits();
    let n = bits + 2 * border_cells;
    let (mut white, mut black) = (Vec::new(), Vec::new());
    for row in 0..n {
        for col in 0..n {
            let mut sum = 0.0;
            for i in [-1.0, 0.0, 1.0] {
                for j in [-1.0, 0.0, 1.0] {
                    let u = (col as f64 + 0.5 + 0.25 * j) / n as f64;
                    let v = (row as f64 + 0.5 + 0.25 * i) / n as f64;
                    let p = apply(&h, u, v);
                    if !(p.x.is_finite() && p.y.is_finite()) {
                        return None;
                    }
                    sum += bilinear(counts, p.x, p.y);
                }
            }
            let celsius = scale.celsius(sum / 9.0);
            if code.square_cell(bits, border_cells, row, col) {
                white.push(celsius);
            } else {
                black.push(celsius);
            }
        }
    }
    let (nw, nb) = (white.len(), black.len());
    let (w, b) = (median(&mut white)?, median(&mut black)?);
    let ((hot_c, hot_cells), (cold_c, cold_cells)) = if w >= b {
        ((w, nw), (b, nb))
    } else {
        ((b, nb), (w, nw))
    };
    Some(MarkerTemperatures {
        hot_c,
        cold_c,
        contrast_k: hot_c - cold_c,
        hot_cells,
        cold_cells,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    #[test]
    fn cells_are_read_by_colour_from_a_synthetic_frame() {
        // A 4x4_50 id 0 marker drawn cell by cell at 10 px per cell: white 360.00 K (86.85 °C),
        // black 317.00 K (43.85 °C) in 0.01 K counts.
        let dict = crate::model::dictionary::builtin("4x4_50").unwrap();
        let code = dict.code(0).unwrap();
        let (w, h) = (100u32, 100u32);
        let mut data = vec![29315u16; (w * h) as usize];
        for row in 0..6 {
            for col in 0..6 {
                let white = (1..5).contains(&row)
                    && (1..5).contains(&col)
                    && code.cell(4, row - 1, col - 1);
                for y in 0..10 {
                    for x in 0..10 {
                        data[(20 + row * 10 + y) * 100 + 20 + col * 10 + x] =
                            if white { 36000 } else { 31700 };
                    }
                }
            }
        }
        let counts = Gray16 {
            width: w,
            height: h,
            data,
        };
        // Corners at the outer edges of the 60 px marker (pixel centres at integers).
        let d = Detection {
            id: 0,
            corners: [
                Point2::new(19.5, 19.5),
                Point2::new(79.5, 19.5),
                Point2::new(79.5, 79.5),
                Point2::new(19.5, 79.5),
            ],
            hamming: 0,
            confidence: 1.0,
            margin: 0.5,
            erasures: 0,
            edge_residual_px: None,
            inverted: false,
        };
        let scale = RadiometricScale::parse("artuga").unwrap();
        let t = marker_temperatures(&counts, &scale, &d, &dict, 1).unwrap();
        assert!((t.hot_c - 86.85).abs() < 1e-9, "{t:?}");
        assert!((t.cold_c - 43.85).abs() < 1e-9, "{t:?}");
        let whites = (0..16).filter(|k| code.cell(4, k / 4, k % 4)).count();
        assert_eq!((t.hot_cells, t.cold_cells), (whites, 36 - whites));
    }
}

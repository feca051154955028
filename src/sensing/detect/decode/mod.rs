//! Stage 3: decoding a candidate.
//!
//! The homography from the marker's unit square to the candidate's corners gives every cell's
//! centre; each cell is read as the mean of a 3 × 3 grid of bilinear samples over its middle
//! half. The cell values and a ring of samples just outside the border (the quiet zone) are split
//! by Otsu's threshold (Otsu, "A threshold selection method from gray-level histograms", IEEE
//! SMC 1979), so the threshold is the marker's own, whatever the light. The border must be dark
//! (up to `max_border_errors` of its cells); the data cells are looked up in the dictionary in
//! all four rotations with error correction. A candidate whose middle is one level (a filled
//! square) is refused first, by 49 samples ([`varies_inside`]). Where the cells' own levels
//! read nothing and the cells are small (a blurred lens over 2–6 px cells), every code is
//! fitted to the cells through a blur model instead ([`deblur`]).

pub mod deblur;

use crate::model::dictionary::{Code, Dictionary, Lookup};
use crate::model::image::GrayRef;
use nalgebra::{Matrix3, Point2, SMatrix, SVector};

/// A homography (3 × 3, image = H · unit square point).
pub type Homography = Matrix3<f64>;

/// The homography mapping the unit square's corners (0,0), (1,0), (1,1), (0,1) onto `corners`
/// (in that order), or `None` when they are degenerate.
pub fn square_to_quad(corners: &[Point2<f64>; 4]) -> Option<Homography> {
    let src = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    let mut b = SVector::<f64, 8>::zeros();
    for (k, ((x, y), p)) in src.iter().zip(corners).enumerate() {
        let (u, v) = (p.x, p.y);
        a.set_row(
            2 * k,
            &nalgebra::RowSVector::<f64, 8>::from_row_slice(&[
                *x,
                *y,
                1.0,
                0.0,
                0.0,
                0.0,
                -u * x,
                -u * y,
            ]),
        );
        a.set_row(
            2 * k + 1,
            &nalgebra::RowSVector::<f64, 8>::from_row_slice(&[
                0.0,
                0.0,
                0.0,
                *x,
                *y,
                1.0,
                -v * x,
                -v * y,
            ]),
        );
        b[2 * k] = u;
        b[2 * k + 1] = v;
    }
    let h = a.lu().solve(&b)?;
    Some(Matrix3::new(
        h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0,
    ))
}

/// Applies a homography to a point.
#[inline]
pub fn apply(h: &Homography, x: f64, y: f64) -> Point2<f64> {
    let w = h[(2, 0)] * x + h[(2, 1)] * y + h[(2, 2)];
    Point2::new(
        (h[(0, 0)] * x + h[(0, 1)] * y + h[(0, 2)]) / w,
        (h[(1, 0)] * x + h[(1, 1)] * y + h[(1, 2)]) / w,
    )
}

/// Otsu's threshold of a set of values (between the two classes' means).
pub fn otsu(values: &[f64]) -> f64 {
    let mut sorted: Vec<f64> = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n < 2 {
        return sorted.first().copied().unwrap_or(127.0);
    }
    let total: f64 = sorted.iter().sum();
    let mut best = (f64::MIN, 0.5 * (sorted[0] + sorted[n - 1]));
    let mut left = 0.0;
    for k in 1..n {
        left += sorted[k - 1];
        let (w0, w1) = (k as f64, (n - k) as f64);
        let (m0, m1) = (left / w0, (total - left) / w1);
        let between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if between > best.0 {
            best = (between, 0.5 * (sorted[k - 1] + sorted[k]));
        }
    }
    best.1
}

/// The mean length of a quad's four sides (px).
pub fn mean_side(corners: &[Point2<f64>; 4]) -> f64 {
    (0..4)
        .map(|k| (corners[(k + 1) % 4] - corners[k]).norm())
        .sum::<f64>()
        / 4.0
}

/// `corners` turned to start at corner `k`: a code read `k` quarter turns from the printed
/// marker has the printed top-left corner at our corner `k`.
fn turned(corners: &[Point2<f64>; 4], k: usize) -> [Point2<f64>; 4] {
    [
        corners[k % 4],
        corners[(k + 1) % 4],
        corners[(k + 2) % 4],
        corners[(k + 3) % 4],
    ]
}

/// A decoded candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// The id.
    pub id: usize,
    /// Corners in OpenCV's order (top-left, top-right, bottom-right, bottom-left of the marker
    /// as printed).
    pub corners: [Point2<f64>; 4],
    /// Bits corrected.
    pub hamming: u32,
    /// 0..1: the weakest cell's distance from the threshold, relative to the marker's contrast.
    pub confidence: f64,
    /// Mean dark (border) and light (quiet zone) levels, for edge refinement.
    pub levels: (f64, f64),
    /// The weakest data cell's distance from the threshold, as a fraction of the contrast
    /// (light − dark); about 0.5 for a sharp, clean marker.
    pub margin: f64,
    /// The marker's border width in cells as read (the asked one, or one more).
    pub border_cells: usize,
    /// Data cells read too close to the threshold to count, treated as erasures.
    pub erasures: u32,
    /// The blur σ (px) the reading was made through ([`deblur`]); 0 for a reading of
    /// the cells' own levels.
    pub blur_px: f64,
}

/// Settings of the decoder.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodeSettings {
    /// Border width in cells (as printed; OpenCV's default 1).
    pub border_cells: usize,
    /// Largest share of border cells that may read light.
    pub max_border_error_rate: f64,
    /// Bits corrected: this fraction of the dictionary's ⌊(d−1)/2⌋, rounded down.
    pub error_correction_rate: f64,
    /// Smallest difference between the dark and light levels (gray levels).
    pub min_contrast: f64,
    /// A data cell closer to the threshold than this fraction of the contrast is an erasure
    /// (also one closer than three times its noise: the image's noise σ over the 3 of the 9
    /// samples that are independent).
    pub min_cell_margin: f64,
    /// Largest cell (px) read through its blur when its own levels read nothing
    /// ([`deblur`]).
    pub blur_max_cell_px: f64,
    /// Smallest cell (px) read through its blur: under it a quad is clutter or a marker's
    /// piece (on the real AprilGrid photos, four of the six fits were of 1.5-1.9 px cells and
    /// none read), and the issue asks for 2.5 px.
    pub blur_min_cell_px: f64,
    /// A reading through the blur: the largest residual of the best code above the free fit's,
    /// in noise variances per data cell (the free fit's χ² has about one per cell).
    pub blur_max_misfit: f64,
    /// A reading through the blur: the least margin (noise variances of residual) by which every
    /// other code must fit worse; half of it is the log-likelihood ratio of the reading to the
    /// runner-up.
    pub blur_min_separation: f64,
}

impl Default for DecodeSettings {
    fn default() -> DecodeSettings {
        DecodeSettings {
            border_cells: 1,
            max_border_error_rate: 0.35,
            error_correction_rate: 0.6,
            min_contrast: 15.0,
            min_cell_margin: 0.1,
            blur_max_cell_px: 6.0,
            blur_min_cell_px: 2.0,
            blur_max_misfit: 3.0,
            blur_min_separation: 60.0,
        }
    }
}

/// Reads a candidate (corners clockwise on screen) against a dictionary; `noise_sigma` is the
/// image's noise σ in gray levels (0 when unknown).
///
/// Each data cell's margin is its distance from the threshold as a fraction of the contrast;
/// cells under [`DecodeSettings::min_cell_margin`] (or within three noise σ of the threshold)
/// are erasures, and the code is accepted only under the errors-and-erasures bound
/// ([`Lookup::decode_with_erasures`]).
pub fn decode(
    image: GrayRef<'_>,
    corners: &[Point2<f64>; 4],
    dictionary: &Dictionary,
    lookup: &Lookup,
    settings: &DecodeSettings,
    noise_sigma: f64,
) -> Option<Decoded> {
    // A candidate whose middle is one level (a filled square: a chessboard's, an AprilGrid's
    // corner square, a blot) holds no code: 49 samples refuse it before the hundreds of its
    // cells in both border widths.
    if !varies_inside(image, corners, settings.min_contrast) {
        return None;
    }
    // A marker's black border may be wider than asked (Kalibr prints its AprilGrid tags with
    // two cells): read with the asked border, then with one cell more, where every border cell
    // must then read dark (a marker of the asked border read that way would need a whole ring
    // of its data cells dark, and a weak dictionary's codes can otherwise meet another code).
    let b = settings.border_cells;
    read_cells(
        image,
        corners,
        dictionary,
        lookup,
        settings,
        noise_sigma,
        (b, settings.max_border_error_rate),
    )
    .or_else(|| {
        read_cells(
            image,
            corners,
            dictionary,
            lookup,
            settings,
            noise_sigma,
            (b + 1, 0.0),
        )
    })
    .or_else(|| read_blurred(image, corners, dictionary, lookup, settings, b))
}

/// The reading of a small candidate through its blur ([`deblur`]), tried when the cells'
/// own levels read nothing: only for cells of [`DecodeSettings::blur_min_cell_px`] to
/// [`DecodeSettings::blur_max_cell_px`],
/// and accepted only when the best code explains the cells within
/// [`DecodeSettings::blur_max_misfit`] noise variances per data cell of the free fit and every
/// other code of the dictionary, in any turn, fits worse by at least
/// [`DecodeSettings::blur_min_separation`] noise variances.
fn read_blurred(
    image: GrayRef<'_>,
    corners: &[Point2<f64>; 4],
    dictionary: &Dictionary,
    lookup: &Lookup,
    settings: &DecodeSettings,
    b: usize,
) -> Option<Decoded> {
    let bits = dictionary.bits();
    let cell_px = mean_side(corners) / (bits + 2 * b) as f64;
    if cell_px > settings.blur_max_cell_px || cell_px < settings.blur_min_cell_px {
        return None;
    }
    let r = deblur::read(
        image,
        corners,
        bits,
        b,
        settings.min_contrast,
        lookup.rotated_codes(),
    )?;
    if r.misfit > settings.blur_max_misfit * (bits * bits) as f64
        || r.separation < settings.blur_min_separation
    {
        return None;
    }
    // No cell is read on its own, so none is corrected or erased; the margin is half the
    // share of its own light a lone cell keeps through the blur (0.5 without blur, as a sharp
    // cell's margin), so that a reading through a heavy blur weighs less downstream.
    let margin = 0.5 * r.lone_cell_share;
    Some(Decoded {
        id: r.index / 4,
        corners: turned(corners, r.index % 4),
        hamming: 0,
        confidence: (2.0 * margin).clamp(0.0, 1.0),
        levels: r.levels,
        margin,
        border_cells: b,
        erasures: 0,
        blur_px: r.sigma_px,
    })
}

/// [`decode`] with a border of exactly `b` cells, of which at most `max_border_error_rate`
/// may read light.
fn read_cells(
    image: GrayRef<'_>,
    corners: &[Point2<f64>; 4],
    dictionary: &Dictionary,
    lookup: &Lookup,
    settings: &DecodeSettings,
    noise_sigma: f64,
    (b, max_border_error_rate): (usize, f64),
) -> Option<Decoded> {
    let h = square_to_quad(corners)?;
    let bits = dictionary.bits();
    let n = bits + 2 * b;
    let cell = 1.0 / n as f64;
    // A cell's value: the mean of 3 × 3 samples spread over its middle.
    let cell_value = |r: usize, c: usize| {
        let mut sum = 0.0;
        for sy in 0..3 {
            for sx in 0..3 {
                let u = (c as f64 + 0.25 + 0.25 * sx as f64) * cell;
                let v = (r as f64 + 0.25 + 0.25 * sy as f64) * cell;
                let p = apply(&h, u, v);
                sum += image.sample(p.x, p.y);
            }
        }
        sum / 9.0
    };
    let is_border = |r: usize, c: usize| r < b || c < b || r >= n - b || c >= n - b;
    // The border cells first (row by row), then the quiet zone: with them the contrast test
    // can refuse a candidate before its data cells are sampled.
    let mut values = vec![0.0; n * n];
    let mut border = Vec::with_capacity(4 * b * n);
    for r in 0..n {
        for c in 0..n {
            if is_border(r, c) {
                let v = cell_value(r, c);
                values[r * n + c] = v;
                border.push(v);
            }
        }
    }
    // Quiet zone: a ring half a cell outside the border.
    let mut outside = Vec::with_capacity(4 * n);
    for k in 0..n {
        let t = (k as f64 + 0.5) * cell;
        for (u, v) in [
            (t, -0.5 * cell),
            (t, 1.0 + 0.5 * cell),
            (-0.5 * cell, t),
            (1.0 + 0.5 * cell, t),
        ] {
            let p = apply(&h, u, v);
            if p.x >= 0.0
                && p.y >= 0.0
                && p.x <= image.width as f64 - 1.0
                && p.y <= image.height as f64 - 1.0
            {
                outside.push(image.sample(p.x, p.y));
            }
        }
    }
    let dark = mean(&border);
    if !outside.is_empty() && mean(&outside) - dark < settings.min_contrast {
        return None;
    }
    for r in b..n - b {
        for c in b..n - b {
            values[r * n + c] = cell_value(r, c);
        }
    }
    let mut all = values.clone();
    all.extend_from_slice(&outside);
    let threshold = otsu(&all);
    let light = if outside.is_empty() {
        let inner: Vec<f64> = values.iter().copied().filter(|&v| v > threshold).collect();
        if inner.is_empty() {
            return None;
        }
        mean(&inner)
    } else {
        mean(&outside)
    };
    if light - dark < settings.min_contrast {
        return None;
    }
    let border_errors = border.iter().filter(|&&v| v > threshold).count();
    if border_errors as f64 > max_border_error_rate * border.len() as f64 {
        return None;
    }
    let contrast = light - dark;
    let uncertain = settings.min_cell_margin.max(noise_sigma / contrast);
    let mut cells = Vec::with_capacity(bits * bits);
    let mut erased = Vec::with_capacity(bits * bits);
    let mut weakest = f64::MAX;
    for r in b..b + bits {
        for c in b..b + bits {
            let v = values[r * n + c];
            let margin = (v - threshold).abs() / contrast;
            cells.push(v > threshold);
            erased.push(margin < uncertain);
            weakest = weakest.min(margin);
        }
    }
    let max_errors =
        (f64::from(dictionary.correctable_bits()) * settings.error_correction_rate).floor() as u32;
    let erasures = erased.iter().filter(|&&e| e).count() as u32;
    let found = lookup.decode_with_erasures(
        Code::from_cells(&cells),
        Code::from_cells(&erased),
        max_errors,
    )?;
    Some(Decoded {
        id: found.id,
        corners: turned(corners, found.quarter_turns),
        hamming: found.hamming,
        confidence: (2.0 * weakest).clamp(0.0, 1.0),
        levels: (dark, light),
        margin: weakest,
        border_cells: b,
        erasures,
        blur_px: 0.0,
    })
}

/// Whether the middle of the quad `corners` (the inner 60 % of its unit square, 7 × 7 samples)
/// holds levels at least `min_contrast` apart: a marker's data cells are dark and light, a
/// filled dark square (an AprilGrid's corner square, a blot) is one level.
pub fn varies_inside(image: GrayRef<'_>, corners: &[Point2<f64>; 4], min_contrast: f64) -> bool {
    let Some(h) = square_to_quad(corners) else {
        return false;
    };
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for sy in 0..7 {
        for sx in 0..7 {
            let p = apply(&h, 0.2 + 0.1 * sx as f64, 0.2 + 0.1 * sy as f64);
            let v = image.sample(p.x, p.y);
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    hi - lo >= min_contrast
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_homography_maps_the_unit_square_onto_the_quad() {
        let q = [
            Point2::new(10.0, 10.0),
            Point2::new(50.0, 12.0),
            Point2::new(48.0, 55.0),
            Point2::new(8.0, 50.0),
        ];
        let h = square_to_quad(&q).unwrap();
        for (p, (x, y)) in q
            .iter()
            .zip([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
        {
            assert!((apply(&h, x, y) - p).norm() < 1e-9);
        }
    }

    #[test]
    fn a_filled_square_does_not_vary_inside_and_a_marker_does() {
        let mut image = crate::model::image::Gray8::filled(40, 40, 200);
        for y in 10..30 {
            for x in 10..30 {
                image.data[y * 40 + x] = 30;
            }
        }
        let q = [
            Point2::new(10.0, 10.0),
            Point2::new(29.0, 10.0),
            Point2::new(29.0, 29.0),
            Point2::new(10.0, 29.0),
        ];
        assert!(!varies_inside(image.view(), &q, 20.0), "one dark level");
        for y in 16..22 {
            for x in 16..22 {
                image.data[y * 40 + x] = 200;
            }
        }
        assert!(varies_inside(image.view(), &q, 20.0), "a light cell inside");
    }

    #[test]
    fn otsu_splits_two_clusters() {
        let t = otsu(&[10.0, 12.0, 11.0, 200.0, 210.0, 190.0]);
        assert!(t > 12.0 && t < 190.0);
    }
}

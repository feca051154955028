//! Stage 3: decoding a candidate.
//!
//! The homography from the marker's unit square to the candidate's corners gives every cell's
//! centre; each cell is read as the mean of a 3 × 3 grid of bilinear samples over its middle
//! half. The cell values and a ring of samples just outside the border (the quiet zone) are split
//! by Otsu's threshold (Otsu, "A threshold selection method from gray-level histograms", IEEE
//! SMC 1979), so the threshold is the marker's own, whatever the light. The border must be dark
//! (up to `max_border_errors` of its cells); the data cells are looked up in the dictionary in
//! all four rotations with error correction. A candidate whose middle is one level (a filled
//! square) is refused first, by 49 samples ([`varies_inside`]). Where one threshold reads
//! nothing (with the border as given, and one cell wider), the cells are read against dark and
//! light levels fitted across the marker (glare or a lamp low on one side), and where that
//! reads nothing either and the cells are small (a blurred lens over 2–6 px cells), every code
//! is fitted to the cells through a blur model ([`deblur`]).

pub mod deblur;

use crate::model::dictionary::{Code, Dictionary, Lookup};
use crate::model::image::GrayRef;
use nalgebra::{Matrix3, Point2, SMatrix, SVector};

use super::stats::{CLIPPED, mean, median};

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

/// The 3 × 3 bilinear samples over the middle half of each cell of an `n`-cell grid on a
/// candidate (rows and columns from −1 to `n`, the ring around the marker included).
///
/// A sample's point is [`apply`]'s, summed from the homography's term of its column and the
/// term of its row, each taken once per grid instead of once per sample (the same products
/// added in the same order: the same point to the bit).
pub(super) struct CellSamples {
    /// Per sample column (3 per cell, from column −1): h₀₀u, h₁₀u, h₂₀u.
    columns: Vec<[f64; 3]>,
    /// Per sample row (3 per cell, from row −1): h₀₁v, h₁₁v, h₂₁v.
    rows: Vec<[f64; 3]>,
    /// The homography's constant terms h₀₂, h₁₂, h₂₂.
    constant: [f64; 3],
}

impl CellSamples {
    /// The samples of an `n`-cell grid under `h` (the unit square onto the candidate).
    pub(super) fn new(h: &Homography, n: usize) -> CellSamples {
        let cell = 1.0 / n as f64;
        // Sample k (0, 1, 2) of cell t lies at (t + 0.25 + 0.25 k) / n across the marker.
        let at = |i: usize| ((i / 3) as f64 - 1.0 + 0.25 + 0.25 * (i % 3) as f64) * cell;
        let terms = |j: usize| -> Vec<[f64; 3]> {
            (0..3 * (n + 2))
                .map(|i| {
                    let t = at(i);
                    [h[(0, j)] * t, h[(1, j)] * t, h[(2, j)] * t]
                })
                .collect()
        };
        CellSamples {
            columns: terms(0),
            rows: terms(1),
            constant: [h[(0, 2)], h[(1, 2)], h[(2, 2)]],
        }
    }

    /// Sample (`sy`, `sx`) of cell (`r`, `c`): its point in the image.
    #[inline]
    fn point(&self, r: i64, c: i64, sy: usize, sx: usize) -> (f64, f64) {
        let u = &self.columns[(3 * (c + 1)) as usize + sx];
        let v = &self.rows[(3 * (r + 1)) as usize + sy];
        let w = u[2] + v[2] + self.constant[2];
        (
            (u[0] + v[0] + self.constant[0]) / w,
            (u[1] + v[1] + self.constant[1]) / w,
        )
    }

    /// The mean of cell (`r`, `c`)'s samples, or `None` when `keep` refuses one of their
    /// points.
    #[inline]
    fn mean_if(
        &self,
        image: GrayRef<'_>,
        r: i64,
        c: i64,
        keep: impl Fn(f64, f64) -> bool,
    ) -> Option<f64> {
        let mut sum = 0.0;
        for sy in 0..3 {
            for sx in 0..3 {
                let (x, y) = self.point(r, c, sy, sx);
                if !keep(x, y) {
                    return None;
                }
                sum += image.sample(x, y);
            }
        }
        Some(sum / 9.0)
    }

    /// The mean of cell (`r`, `c`)'s samples (clamped to the image's border where they leave
    /// it).
    #[inline]
    pub(super) fn mean(&self, image: GrayRef<'_>, r: i64, c: i64) -> f64 {
        // Every point is kept, so there is always a mean.
        self.mean_if(image, r, c, |_, _| true).unwrap_or(0.0)
    }

    /// The mean of cell (`r`, `c`)'s samples, or `None` when one leaves the image.
    #[inline]
    pub(super) fn mean_within(&self, image: GrayRef<'_>, r: i64, c: i64) -> Option<f64> {
        let (wf, hf) = (f64::from(image.width) - 1.0, f64::from(image.height) - 1.0);
        self.mean_if(image, r, c, |x, y| {
            !(x < 0.0 || y < 0.0 || x > wf || y > hf)
        })
    }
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
    /// Dark (border) and light (quiet zone) levels, for edge refinement: their means, or
    /// their medians where glare skews them ([`SKEWED_LEVEL`]).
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
    /// Whether the cells were read against dark and light levels fitted across the marker
    /// (glare or a steep gradient of light, [`decode`]'s third reading); `levels` are then
    /// those at its middle.
    pub shaded: bool,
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
    let bits = dictionary.bits();
    let reading = |max_border_error_rate| Reading {
        corners,
        dictionary,
        lookup,
        settings,
        noise_sigma,
        max_border_error_rate,
    };
    let rate = settings.max_border_error_rate;
    let first = sample(image, corners, bits, b, settings.min_contrast);
    let by_levels = first
        .as_ref()
        .and_then(|s| reading(rate).by_threshold(s))
        .or_else(|| {
            let wider = sample(image, corners, bits, b + 1, settings.min_contrast)?;
            reading(0.0).by_threshold(&wider)
        })
        .or_else(|| first.as_ref().and_then(|s| reading(rate).shaded(s)));
    match by_levels {
        // A reading of small cells that needed corrections (bits corrected or cells erased):
        // where the reading through the blur is certain and reads another code, that reading
        // is the one kept. A cell of 2-6 px under a blur of about a cell carries its
        // neighbours' light, and one threshold over such cells can meet another code within
        // the correctable distance (measured: 4x4_50 markers of 2.5-3.5 px cells under blur σ
        // 1.4-2 px, `tests/blurred_reread.rs`: 9 such wrong readings in 2 000 scenes, 3 with
        // this check; one of them read through the blur as its own id with a separation of
        // 79 noise variances). Where the two agree the levels' reading is kept, whose levels
        // place the edges (through the blur's levels three corners moved by up to 0.9 px).
        Some(d) if d.hamming > 0 || d.erasures > 0 => {
            match read_blurred(image, corners, dictionary, lookup, settings, d.border_cells) {
                Some(blurred) if blurred.id != d.id || blurred.corners[0] != d.corners[0] => {
                    Some(blurred)
                }
                _ => Some(d),
            }
        }
        Some(d) => Some(d),
        None => read_blurred(image, corners, dictionary, lookup, settings, b),
    }
}

/// The reading of a small candidate through its blur ([`deblur`]), tried when the cells'
/// own levels read nothing: only for cells of [`DecodeSettings::blur_min_cell_px`] to
/// [`DecodeSettings::blur_max_cell_px`],
/// and accepted only when the best code explains the cells within
/// [`DecodeSettings::blur_max_misfit`] noise variances per data cell of the free fit and every
/// other code of the dictionary, in any turn, fits worse by at least
/// [`DecodeSettings::blur_min_separation`] noise variances. `b`: the border's cells.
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
        shaded: false,
    })
}

/// Where glare clips a part of a marker's quiet zone, a dark or light level whose median lies
/// farther than this fraction of the marker's contrast from its mean is skewed by it: its
/// median is reported as the level the corners are refined against. Measured on the bench:
/// with 0.1 and 0.2 three markers under glare were read and no other detection moved; with 0.3
/// `scene_0201` was read with a corner 3.6 px off.
pub const SKEWED_LEVEL: f64 = 0.1;

/// A candidate's cells sampled for a border of `b` cells: every cell's value (row by row, `n`
/// cells a side), the border cells again as (row, column, value), gathered once for the
/// readings that use them, and the quiet zone's samples, each with where it lies (`u`, `v`
/// across the marker from −1 to 1).
struct Sampled {
    n: usize,
    b: usize,
    values: Vec<f64>,
    border: Vec<(usize, usize, f64)>,
    outside: Vec<(f64, f64, f64)>,
}

impl Sampled {
    /// Where the middle of cell (`r`, `c`) lies, −1 to 1 across the marker.
    fn at(&self, r: usize, c: usize) -> (f64, f64) {
        let half = self.n as f64 / 2.0;
        (
            (c as f64 + 0.5 - half) / half,
            (r as f64 + 0.5 - half) / half,
        )
    }

    fn is_border(&self, r: usize, c: usize) -> bool {
        let (n, b) = (self.n, self.b);
        r < b || c < b || r >= n - b || c >= n - b
    }

    /// The border cells' values.
    fn border_values(&self) -> Vec<f64> {
        self.border.iter().map(|&(_, _, v)| v).collect()
    }
}

/// Samples a candidate for a border of `b` cells, or `None` when its quiet zone is not lighter
/// than its border by `min_contrast` (its data cells are then not sampled).
fn sample(
    image: GrayRef<'_>,
    corners: &[Point2<f64>; 4],
    bits: usize,
    b: usize,
    min_contrast: f64,
) -> Option<Sampled> {
    let h = square_to_quad(corners)?;
    let n = bits + 2 * b;
    let cell = 1.0 / n as f64;
    // A cell's value: the mean of 3 × 3 samples spread over its middle.
    let samples = CellSamples::new(&h, n);
    let cell_value = |r: usize, c: usize| samples.mean(image, r as i64, c as i64);
    let mut sampled = Sampled {
        n,
        b,
        values: vec![0.0; n * n],
        border: Vec::with_capacity(4 * b * (n - b)),
        outside: Vec::with_capacity(4 * n),
    };
    // The border cells first (row by row), then the quiet zone: with them the contrast test
    // can refuse a candidate before its data cells are sampled.
    for r in 0..n {
        for c in 0..n {
            if sampled.is_border(r, c) {
                let value = cell_value(r, c);
                sampled.values[r * n + c] = value;
                sampled.border.push((r, c, value));
            }
        }
    }
    // Quiet zone: a ring half a cell outside the border.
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
                sampled
                    .outside
                    .push((2.0 * u - 1.0, 2.0 * v - 1.0, image.sample(p.x, p.y)));
            }
        }
    }
    let dark = mean(&sampled.border_values());
    let outside: Vec<f64> = sampled.outside.iter().map(|o| o.2).collect();
    if !outside.is_empty() && mean(&outside) - dark < min_contrast {
        return None;
    }
    for r in b..n - b {
        for c in b..n - b {
            sampled.values[r * n + c] = cell_value(r, c);
        }
    }
    Some(sampled)
}

/// What a reading of sampled cells needs besides the samples: a border of which at most
/// `max_border_error_rate` may read light.
struct Reading<'a> {
    corners: &'a [Point2<f64>; 4],
    dictionary: &'a Dictionary,
    lookup: &'a Lookup,
    settings: &'a DecodeSettings,
    noise_sigma: f64,
    max_border_error_rate: f64,
}

impl Reading<'_> {
    /// One threshold (Otsu's, over the cells and the quiet zone) for the whole marker.
    fn by_threshold(&self, s: &Sampled) -> Option<Decoded> {
        let (n, b) = (s.n, s.b);
        let border = s.border_values();
        let outside: Vec<f64> = s.outside.iter().map(|o| o.2).collect();
        let dark = mean(&border);
        let mut all = s.values.clone();
        all.extend_from_slice(&outside);
        let threshold = otsu(&all);
        let light = if outside.is_empty() {
            let inner: Vec<f64> = s
                .values
                .iter()
                .copied()
                .filter(|&v| v > threshold)
                .collect();
            if inner.is_empty() {
                return None;
            }
            mean(&inner)
        } else {
            mean(&outside)
        };
        if light - dark < self.settings.min_contrast {
            return None;
        }
        let border_errors = border.iter().filter(|&&v| v > threshold).count();
        if border_errors as f64 > self.max_border_error_rate * border.len() as f64 {
            return None;
        }
        let contrast = light - dark;
        let bits = self.dictionary.bits();
        let cells: Vec<(f64, f64)> = (b..b + bits)
            .flat_map(|r| (b..b + bits).map(move |c| (r, c)))
            .map(|(r, c)| ((s.values[r * n + c] - threshold) / contrast, contrast))
            .collect();
        // The levels the corners are refined against. Where glare clips a part of the quiet
        // zone, a level whose median lies far from its mean is skewed by the glare, and the
        // median is the level of the rest (measured: on `scene_0201` glare on one corner lifted
        // the border's mean from about 25 to 75, and the sides away from it were placed 2 px
        // outwards). Without glare the mean is kept: on a sunlit thermal kit's border (22
        // levels of contrast, no clipped sample) the median lay 0.19 of it below the mean, and
        // refined against it the corners landed up to 1.2 px off, against 0.1 px.
        let glare = outside.iter().any(|&v| v >= CLIPPED);
        let robust = |values: &[f64], mean: f64| {
            let median = median(&mut values.to_vec()).unwrap_or(mean);
            if (median - mean).abs() > SKEWED_LEVEL * contrast {
                median
            } else {
                mean
            }
        };
        let levels = if glare {
            (robust(&border, dark), robust(&outside, light))
        } else {
            (dark, light)
        };
        self.looked_up(&cells, b, levels, false)
    }

    /// The light and dark levels fitted across the marker (a quadratic in its plane each: the
    /// dark to the border cells, the light to the quiet zone), for a marker under glare or a
    /// steep gradient of light, where no one threshold splits its cells; each cell is read
    /// against the middle of the two levels where it lies. A cell where they are closer than
    /// the smallest contrast is erased. The fits must hold: the border cells within a quarter
    /// of the contrast of theirs, and no cell may be erased.
    fn shaded(&self, s: &Sampled) -> Option<Decoded> {
        let (n, b) = (s.n, s.b);
        let border: Vec<((f64, f64), f64)> =
            s.border.iter().map(|&(r, c, v)| (s.at(r, c), v)).collect();
        let outside: Vec<((f64, f64), f64)> = s
            .outside
            .iter()
            .map(|&(u, v, value)| ((u, v), value))
            .collect();
        let dark = fit_quadratic(&border)?;
        let light = fit_quadratic(&outside)?;
        let level = |q: &[f64; 6], (u, v): (f64, f64)| {
            q[0] + q[1] * u + q[2] * v + q[3] * u * u + q[4] * u * v + q[5] * v * v
        };
        let min_contrast = self.settings.min_contrast;
        let mut border_errors = 0;
        let mut spread = 0.0;
        for &(at, value) in &border {
            let (d, l) = (level(&dark, at), level(&light, at));
            if value > 0.5 * (d + l) {
                border_errors += 1;
            }
            spread += (value - d) * (value - d);
        }
        if border_errors as f64 > self.max_border_error_rate * border.len() as f64 {
            return None;
        }
        let bits = self.dictionary.bits();
        let mut contrasts = Vec::with_capacity(bits * bits);
        let cells: Vec<(f64, f64)> = (b..b + bits)
            .flat_map(|r| (b..b + bits).map(move |c| (r, c)))
            .map(|(r, c)| {
                let at = s.at(r, c);
                let (d, l) = (level(&dark, at), level(&light, at));
                let contrast = l - d;
                contrasts.push(contrast);
                if contrast < min_contrast {
                    (0.0, min_contrast)
                } else {
                    ((s.values[r * n + c] - 0.5 * (d + l)) / contrast, contrast)
                }
            })
            .collect();
        contrasts.sort_by(f64::total_cmp);
        let typical = contrasts[contrasts.len() / 2];
        if typical < min_contrast || (spread / border.len() as f64).sqrt() > 0.25 * typical {
            return None;
        }
        let at_middle = |q: &[f64; 6]| q[0];
        // Levels fitted across the marker fit more than a marker: every cell must clear its
        // threshold by the margin (no erasure). Measured: with erasures allowed, a frame of the
        // rescue's seeded clutter without a marker read a 4x4_50 id, its two erased cells
        // mismatched.
        self.looked_up(&cells, b, (at_middle(&dark), at_middle(&light)), true)
            .filter(|d| d.erasures == 0)
    }

    /// The dictionary's reading of the data cells, each given as its offset from its threshold
    /// relative to its contrast, and that contrast: cells nearer their threshold than the
    /// margin (or than the noise) are erasures, and the id is the unique code within the
    /// correctable distance with them counted. `levels` and `shaded` are reported.
    fn looked_up(
        &self,
        cells: &[(f64, f64)],
        b: usize,
        levels: (f64, f64),
        shaded: bool,
    ) -> Option<Decoded> {
        let settings = self.settings;
        let mut bits = Vec::with_capacity(cells.len());
        let mut erased = Vec::with_capacity(cells.len());
        let mut weakest = f64::MAX;
        for &(offset, contrast) in cells {
            let uncertain = settings.min_cell_margin.max(self.noise_sigma / contrast);
            let margin = offset.abs();
            bits.push(offset > 0.0);
            erased.push(margin < uncertain);
            weakest = weakest.min(margin);
        }
        let max_errors = (f64::from(self.dictionary.correctable_bits())
            * settings.error_correction_rate)
            .floor() as u32;
        let erasures = erased.iter().filter(|&&e| e).count() as u32;
        let found = self.lookup.decode_with_erasures(
            Code::from_cells(&bits),
            Code::from_cells(&erased),
            max_errors,
        )?;
        Some(Decoded {
            id: found.id,
            corners: turned(self.corners, found.quarter_turns),
            hamming: found.hamming,
            confidence: (2.0 * weakest).clamp(0.0, 1.0),
            levels,
            margin: weakest,
            border_cells: b,
            erasures,
            blur_px: 0.0,
            shaded,
        })
    }
}

/// The least-squares quadratic `q₀ + q₁u + q₂v + q₃u² + q₄uv + q₅v²` through `points`
/// ((u, v), value), or `None` when they do not fix one (fewer than 12, or degenerate).
fn fit_quadratic(points: &[((f64, f64), f64)]) -> Option<[f64; 6]> {
    if points.len() < 12 {
        return None;
    }
    let mut normal = SMatrix::<f64, 6, 6>::zeros();
    let mut rhs = SVector::<f64, 6>::zeros();
    for &((u, v), value) in points {
        let phi = SVector::<f64, 6>::from([1.0, u, v, u * u, u * v, v * v]);
        normal += phi * phi.transpose();
        rhs += phi * value;
    }
    let q = normal.cholesky()?.solve(&rhs);
    Some([q[0], q[1], q[2], q[3], q[4], q[5]])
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::dictionary::{Code, builtin};
    use crate::model::image::Gray8;

    /// A marker of `bits` × `bits` cells `code` (row-major, first cell the highest bit, 1 =
    /// light) in a border of `border` cells on a light ground, `cell_px` per cell from (20, 20),
    /// 8 × 8 samples per pixel, blurred by σ `sigma_px`, dark 40 and light 200: the image and its
    /// corners.
    pub(super) fn render(
        code: u64,
        bits: usize,
        border: usize,
        cell_px: f64,
        sigma_px: f64,
    ) -> (Gray8, [Point2<f64>; 4]) {
        let n = bits + 2 * border;
        let size = (40.0 + n as f64 * cell_px).ceil() as usize;
        let light_at = |x: f64, y: f64| {
            let (c, r) = ((x - 20.0) / cell_px, (y - 20.0) / cell_px);
            if c < 0.0 || r < 0.0 || c >= n as f64 || r >= n as f64 {
                return true;
            }
            let (r, c) = (r as usize, c as usize);
            if r < border || c < border || r >= n - border || c >= n - border {
                return false;
            }
            let j = (r - border) * bits + (c - border);
            code >> (bits * bits - 1 - j) & 1 == 1
        };
        let mut values = vec![0.0; size * size];
        for y in 0..size {
            for x in 0..size {
                let mut light = 0;
                for sy in 0..8 {
                    for sx in 0..8 {
                        // Pixel (x, y) covers x − ½ .. x + ½.
                        let px = x as f64 - 0.5 + (sx as f64 + 0.5) / 8.0;
                        let py = y as f64 - 0.5 + (sy as f64 + 0.5) / 8.0;
                        light += usize::from(light_at(px, py));
                    }
                }
                values[y * size + x] = 40.0 + 160.0 * light as f64 / 64.0;
            }
        }
        crate::model::image::gaussian_blur(&mut values, size, size, sigma_px, 4.0);
        let mut image = Gray8::filled(size as u32, size as u32, 0);
        for (p, v) in image.data.iter_mut().zip(&values) {
            *p = v.round().clamp(0.0, 255.0) as u8;
        }
        let side = n as f64 * cell_px;
        // The corners of the marker's outer edge (pixel (x, y) is centred on x, y).
        let (a, b) = (20.0, 20.0 + side);
        let corners = [
            Point2::new(a, a),
            Point2::new(b, a),
            Point2::new(b, b),
            Point2::new(a, b),
        ];
        (image, corners)
    }

    /// `image` lit unevenly: each pixel scaled by a light falling from 1 at x = 20 to 0.2 at
    /// x = 92 (the 6 × 6 markers of 12 px below span 20-92), as a lamp low on one side lights
    /// a marker.
    fn lit_from_the_left(mut image: Gray8) -> Gray8 {
        let w = image.width as usize;
        for (i, p) in image.data.iter_mut().enumerate() {
            let t = (((i % w) as f64 - 20.0) / 72.0).clamp(0.0, 1.0);
            *p = (f64::from(*p) * (1.0 - 0.8 * t)).round() as u8;
        }
        image
    }

    /// `count` patterns of `bits` cells (a fixed xorshift sequence) at least `distance` bits from
    /// every code of `dict` in every turn.
    pub(super) fn no_code_patterns(
        dict: &Dictionary,
        bits: u32,
        distance: u32,
        count: usize,
    ) -> Vec<u64> {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut out = Vec::with_capacity(count);
        while out.len() < count {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let pattern = state & ((1u64 << bits) - 1);
            let nearest = dict
                .lookup()
                .rotated_codes()
                .iter()
                .map(|&c| Code(c).hamming(Code(pattern)))
                .min()
                .unwrap_or(0);
            if nearest >= distance {
                out.push(pattern);
            }
        }
        out
    }

    #[test]
    fn a_marker_lit_steeply_from_one_side_is_read_against_levels_fitted_across_it() {
        let dict = builtin("4x4_50").unwrap();
        let settings = DecodeSettings::default();
        let code = dict.code(7).unwrap().0;
        // 6 × 6 cells of 12 px from (20, 20), dark 40 and light 200 lit from 1 down to 0.2:
        // the light cells on the dim side (40-60) read darker than the dark ones on the bright
        // side (30-40 and up).
        let (image, corners) = render(code, 4, 1, 12.0, 0.8);
        let image = lit_from_the_left(image);
        let d = decode(image.view(), &corners, &dict, dict.lookup(), &settings, 1.0).expect("read");
        assert_eq!(d.id, 7);
        assert_eq!(d.corners[0], corners[0], "read unturned");
        assert!(
            d.shaded,
            "read by one threshold: the glare does not test the fitted levels"
        );
        assert_eq!((d.hamming, d.erasures), (0, 0));
    }

    #[test]
    fn glare_on_one_corner_does_not_move_the_levels_the_corners_are_refined_against() {
        let dict = builtin("4x4_50").unwrap();
        let settings = DecodeSettings::default();
        let code = dict.code(7).unwrap().0;
        // Dark 40, light 200, the 6 × 6 cells of 12 px from (20, 20); glare of 200 levels
        // (σ 15 px) on the top-left corner lifts the border cells there and clips the quiet
        // zone around it.
        let (mut image, corners) = render(code, 4, 1, 12.0, 0.8);
        let w = image.width as usize;
        for (i, p) in image.data.iter_mut().enumerate() {
            let (x, y) = ((i % w) as f64 - 20.0, (i / w) as f64 - 20.0);
            let glare = 200.0 * (-(x * x + y * y) / (2.0 * 15.0 * 15.0)).exp();
            *p = (f64::from(*p) + glare).round().min(255.0) as u8;
        }
        let d = decode(image.view(), &corners, &dict, dict.lookup(), &settings, 1.0).expect("read");
        assert_eq!((d.id, d.shaded), (7, false));
        // Within a tenth of the contrast of the marker's own levels (the border's mean is lifted
        // by an eighth of it: measured 60.3 against 40, which fails this).
        let (dark, light) = d.levels;
        assert!(
            (dark - 40.0).abs() < 16.0 && (light - 200.0).abs() < 16.0,
            "levels {dark:.1} and {light:.1}"
        );
    }

    #[test]
    fn a_pattern_that_is_no_code_is_not_read_when_lit_steeply_from_one_side() {
        let dict = builtin("4x4_50").unwrap();
        let settings = DecodeSettings::default();
        // Patterns at least 3 bits from every code in every turn (the reading corrects at most
        // 60 % of the dictionary's correctable bits, with erasures counted).
        for pattern in no_code_patterns(&dict, 16, 3, 20) {
            let (image, corners) = render(pattern, 4, 1, 12.0, 0.8);
            let image = lit_from_the_left(image);
            let d = decode(image.view(), &corners, &dict, dict.lookup(), &settings, 1.0);
            assert!(
                d.is_none(),
                "pattern {pattern:016b} read as {:?}",
                d.map(|d| d.id)
            );
        }
    }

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
    fn a_cells_samples_lie_where_the_homography_puts_them_to_the_bit() {
        // A perspective quad (all eight terms of the homography non-zero), a 10-cell grid.
        let q = [
            Point2::new(13.3, 11.7),
            Point2::new(61.9, 17.2),
            Point2::new(55.4, 70.1),
            Point2::new(9.8, 58.6),
        ];
        let h = square_to_quad(&q).unwrap();
        let n = 10;
        let samples = CellSamples::new(&h, n);
        let cell = 1.0 / n as f64;
        for r in -1..=n as i64 {
            for c in -1..=n as i64 {
                for sy in 0..3 {
                    for sx in 0..3 {
                        let u = (c as f64 + 0.25 + 0.25 * sx as f64) * cell;
                        let v = (r as f64 + 0.25 + 0.25 * sy as f64) * cell;
                        let p = apply(&h, u, v);
                        assert_eq!(samples.point(r, c, sy, sx), (p.x, p.y), "cell {r}, {c}");
                    }
                }
            }
        }
        // The means: of samples inside the image, and none for a cell that leaves it.
        let mut image = crate::model::image::Gray8::filled(64, 64, 0);
        for (i, v) in image.data.iter_mut().enumerate() {
            *v = (i * 37 % 251) as u8;
        }
        let view = image.view();
        let by_hand = |r: i64, c: i64| {
            let mut sum = 0.0;
            for sy in 0..3 {
                for sx in 0..3 {
                    let (x, y) = samples.point(r, c, sy, sx);
                    sum += view.sample(x, y);
                }
            }
            sum / 9.0
        };
        assert_eq!(samples.mean(view, 4, 5), by_hand(4, 5));
        assert_eq!(samples.mean_within(view, 4, 5), Some(by_hand(4, 5)));
        // Cell (10, 10), the ring's corner past the quad's corner at (55.4, 70.1), lies below
        // the image's last row (y = 63).
        assert_eq!(samples.mean_within(view, 10, 10), None);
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

//! The marker detector: image → ids, sub-pixel corners (and, with a camera, poses).
//!
//! One spine, one file per stage, as AprilTag's and OpenCV's detectors are built:
//! [`threshold`] → [`quads`] → [`decode`] (→ what held no marker cut at its pinches, [`quads::Pinches`], and decoded) → [`refine`] → [`reconcile`]. [`detect`] runs them in
//! that order; a [`Trace`] records each stage's time (no second copy of the pipeline).
//!
//! **Conventions.** Pixel coordinates are OpenCV's (integer = pixel centre, x right, y down).
//! Corners are in OpenCV's order: top-left, top-right, bottom-right, bottom-left of the marker
//! as printed.

pub mod decode;
pub mod quads;
pub mod radiometric;
pub mod reconcile;
pub mod refine;
pub mod report;
pub mod threshold;

use crate::model::dictionary::Dictionary;
use crate::model::image::Gray8;
use nalgebra::Point2;
use std::time::Instant;

/// Detector settings, each with its default.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectorConfig {
    /// Threshold tile size (px). Default 4.
    pub tile_px: usize,
    /// Smallest local contrast for a pixel to be classified (gray levels). Default 20.
    pub min_threshold_contrast: u8,
    /// Blur the threshold's input with a 3 × 3 box when the image's noise σ (Immerkær's
    /// estimate) exceeds this many gray levels; small markers need the sharp image, noisy ones
    /// the smoothed. Default 3.5.
    pub pre_blur_noise_sigma: f64,
    /// Candidate limits.
    pub quads: quads::QuadLimits,
    /// Decoder settings.
    pub decode: decode::DecodeSettings,
    /// Also look for inverted markers (light border on dark). Default false.
    pub inverted: bool,
    /// Refine corners to sub-pixel edges. Default true.
    pub refine: bool,
}

impl Default for DetectorConfig {
    fn default() -> DetectorConfig {
        DetectorConfig {
            tile_px: 4,
            min_threshold_contrast: 20,
            pre_blur_noise_sigma: 3.5,
            quads: quads::QuadLimits::default(),
            decode: decode::DecodeSettings::default(),
            inverted: false,
            refine: true,
        }
    }
}

/// One detected marker.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// Its id in the dictionary.
    pub id: usize,
    /// Corners in OpenCV's order (px).
    pub corners: [Point2<f64>; 4],
    /// Bits corrected.
    pub hamming: u32,
    /// 0..1 confidence of the weakest cell (twice its [`Detection::margin`], at most 1).
    pub confidence: f64,
    /// The weakest data cell's distance from the marker's threshold, as a fraction of its
    /// contrast (about 0.5 on a sharp, clean marker).
    pub margin: f64,
    /// Data cells read too close to the threshold to count (erasures in the decoding).
    pub erasures: u32,
    /// RMS distance (px) of the sampled edge points from the fitted sides; `None` when the
    /// corners were not refined.
    pub edge_residual_px: Option<f64>,
    /// Whether it was found as an inverted marker.
    pub inverted: bool,
}

impl Detection {
    /// Mean of the corners.
    pub fn centre(&self) -> Point2<f64> {
        Point2::from(
            self.corners
                .iter()
                .fold(nalgebra::Vector2::zeros(), |a, c| a + c.coords)
                / 4.0,
        )
    }

    /// Mean side length (px).
    pub fn side_px(&self) -> f64 {
        (0..4)
            .map(|k| (self.corners[(k + 1) % 4] - self.corners[k]).norm())
            .sum::<f64>()
            / 4.0
    }
}

/// Time spent per stage (ms) and counts, for benchmarks and `--trace`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// (stage, milliseconds).
    pub stages: Vec<(&'static str, f64)>,
    /// Candidates found by the quad stage.
    pub candidates: usize,
}

/// The image noise σ in gray levels, by Immerkær's Laplacian-difference estimator ("Fast noise
/// variance estimation", CVIU 64(2), 1996), on every 2nd pixel of every 8th row.
pub fn noise_sigma(image: crate::model::image::GrayRef<'_>) -> f64 {
    let (w, h) = (image.width as usize, image.height as usize);
    if w < 3 || h < 3 {
        return 0.0;
    }
    let mut sum = 0u64;
    let mut count = 0u64;
    for y in (1..h - 1).step_by(8) {
        let rows = &image.data[(y - 1) * w..(y + 2) * w];
        let (up, rest) = rows.split_at(w);
        let (mid, down) = rest.split_at(w);
        // The Laplacian difference at every 2nd pixel (x = 1, 3, …): computed at every pixel
        // of the row with the odd ones weighted 0, a loop without gathers that vectorises.
        let n = w - 2;
        let (a0, a1, a2) = (&up[..n], &up[1..n + 1], &up[2..n + 2]);
        let (b0, b1, b2) = (&mid[..n], &mid[1..n + 1], &mid[2..n + 2]);
        let (c0, c1, c2) = (&down[..n], &down[1..n + 1], &down[2..n + 2]);
        // |v| ≤ 16 · 255 fits i16, so eight lanes at a time.
        let mut row_sum = 0u32;
        for k in 0..n {
            let p = |r: &[u8]| i16::from(r[k]);
            let v = p(a0) - 2 * p(a1) + p(a2) - 2 * p(b0) + 4 * p(b1) - 2 * p(b2) + p(c0)
                - 2 * p(c1)
                + p(c2);
            row_sum += u32::from(v.unsigned_abs() * u16::from(k % 2 == 0));
        }
        sum += u64::from(row_sum);
        count += (w - 2).div_ceil(2) as u64;
    }
    (std::f64::consts::FRAC_PI_2).sqrt() * sum as f64 / (6.0 * count.max(1) as f64)
}

/// A 3 × 3 box blur (edges replicated), used only to steady the threshold.
pub fn box3(image: crate::model::image::GrayRef<'_>) -> Gray8 {
    let (w, h) = (image.width as usize, image.height as usize);
    if w < 2 || h < 1 {
        return image.to_gray8();
    }
    // Row sums of three (edges replicated), then column sums of three row sums: whole-row
    // loops without per-pixel index arithmetic, so they vectorise.
    let mut horizontal = vec![0u16; w * h];
    for (row, out) in image
        .data
        .chunks_exact(w)
        .zip(horizontal.chunks_exact_mut(w))
    {
        out[0] = 2 * u16::from(row[0]) + u16::from(row[1]);
        out[w - 1] = 2 * u16::from(row[w - 1]) + u16::from(row[w - 2]);
        for (o, t) in out[1..w - 1].iter_mut().zip(row.windows(3)) {
            *o = u16::from(t[0]) + u16::from(t[1]) + u16::from(t[2]);
        }
    }
    let mut data = vec![0u8; w * h];
    for (y, out) in data.chunks_exact_mut(w).enumerate() {
        let (up, down) = (y.saturating_sub(1), (y + 1).min(h - 1));
        let row = |r: usize| &horizontal[r * w..(r + 1) * w];
        for (((o, &a), &b), &c) in out.iter_mut().zip(row(up)).zip(row(y)).zip(row(down)) {
            *o = ((a + b + c + 4) / 9) as u8;
        }
    }
    Gray8 {
        width: image.width,
        height: image.height,
        data,
    }
}

/// Finds the markers of `dictionary` in `image`.
pub fn detect<'a>(
    image: impl Into<crate::model::image::GrayRef<'a>>,
    dictionary: &Dictionary,
    config: &DetectorConfig,
) -> Vec<Detection> {
    detect_traced(image.into(), dictionary, config, None)
}

/// [`detect`], recording stage times into `trace` when given.
pub fn detect_traced(
    image: crate::model::image::GrayRef<'_>,
    dictionary: &Dictionary,
    config: &DetectorConfig,
    mut trace: Option<&mut Trace>,
) -> Vec<Detection> {
    if image.width < 8
        || image.height < 8
        || image.data.len() != image.width as usize * image.height as usize
    {
        return Vec::new();
    }
    let lookup = dictionary.lookup();
    let mut found = Vec::new();
    let passes: &[bool] = if config.inverted {
        &[false, true]
    } else {
        &[false]
    };
    for &inverted in passes {
        let flipped;
        let view = if inverted {
            flipped = image.inverted();
            flipped.view()
        } else {
            image
        };
        let mut clock = Instant::now();
        let mut lap = |name: &'static str, trace: &mut Option<&mut Trace>| {
            if let Some(t) = trace.as_deref_mut() {
                t.stages.push((name, clock.elapsed().as_secs_f64() * 1e3));
            }
            clock = Instant::now();
        };
        let sigma = noise_sigma(view);
        let smoothed;
        let input = if sigma > config.pre_blur_noise_sigma {
            smoothed = box3(view);
            smoothed.view()
        } else {
            view
        };
        let binary = threshold::threshold(input, config.tile_px, config.min_threshold_contrast);
        lap("threshold", &mut trace);
        let min_side = config.quads.min_side_px;
        let min_pixels = (4.0 * min_side * 0.5) as usize;
        let max_len =
            (config.quads.max_perimeter_rate * image.width.max(image.height) as f64 * 2.0) as usize;
        let components = quads::labelled_components(&binary, min_pixels);
        // Candidates with the component each came from.
        let mut candidates = Vec::new();
        for (index, component) in components.list.iter().enumerate() {
            // A quad with sides of at least `min_side` spans at least min_side / √2 along x or
            // y: smaller components are not traced.
            let [x0, y0, x1, y1] = component.bounds;
            let extent = f64::from((x1 - x0 + 1).max(y1 - y0 + 1));
            if extent >= min_side * std::f64::consts::FRAC_1_SQRT_2
                && let Some(boundary) = quads::trace(
                    &binary,
                    component.start,
                    quads::boundary_limit(component.bounds, max_len),
                )
                && let Some(q) =
                    quads::fit_quad(&boundary, &config.quads, (binary.width, binary.height))
            {
                candidates.push((index, q));
            }
        }
        if let Some(t) = trace.as_deref_mut() {
            t.candidates += candidates.len();
        }
        lap("quads", &mut trace);
        let read_at = |corners: &[nalgebra::Point2<f64>; 4]| {
            decode::decode(view, corners, dictionary, &lookup, &config.decode, sigma)
        };
        let read_one = |q: &quads::Quad| read_at(&q.corners);
        let mut decoded = Vec::new();
        let mut read = vec![false; components.list.len()];
        for (index, q) in &candidates {
            if let Some(d) = read_one(q) {
                read[*index] = true;
                decoded.push(d);
            }
        }
        lap("decode", &mut trace);
        // Components that held no marker may be markers joined to their neighbours at the
        // corners: cut them at their pinches and read the pieces.
        let mut pieces = 0;
        for (component, _) in components.list.iter().zip(&read).filter(|(c, read)| {
            // Big enough to hold a marker and something joined to it.
            let [x0, y0, x1, y1] = c.bounds;
            let extent = (x1 - x0 + 1).max(y1 - y0 + 1);
            !**read && c.pixels >= 2 * min_pixels && f64::from(extent) >= 2.0 * min_side
        }) {
            let size = (binary.width, binary.height);
            let mut pinches =
                quads::Pinches::new(&components, component, &config.quads, min_pixels, size);
            for _ in 0..config.quads.max_pinch_px {
                let quads = pinches.next_level();
                pieces += quads.len();
                decoded.extend(quads.iter().filter_map(read_one));
                if pinches.is_empty() {
                    break;
                }
            }
        }
        if let Some(t) = trace.as_deref_mut() {
            t.candidates += pieces;
        }
        lap("split", &mut trace);
        for d in decoded {
            let (refined, d) = if config.refine {
                let cells = dictionary.bits() + 2 * d.border_cells;
                let refined = refine::refine(view, &d.corners, d.levels, cells);
                // A marker whose sides show no edge to fit is not certain enough to report:
                // its corners would be the candidate's, pixels off.
                if refined.edge_residual_px.is_none() {
                    continue;
                }
                // Read again where the refined corners put the cells: the candidate's corners
                // can be a pixel off, a third of a cell on a small marker. A reading that
                // changes (another id or turn) is not certain; the second reading's margins
                // are the ones reported.
                let again = match read_at(&refined.corners) {
                    Some(again) if again.id == d.id && again.corners[0] == refined.corners[0] => {
                        again
                    }
                    _ => continue,
                };
                // A corner washed out (glare clipping the light around it) has no edges to
                // place it by: its refined place can be pixels off.
                if refine::corner_contrast(view, &again.corners, again.levels, cells)
                    < refine::MIN_CORNER_CONTRAST
                {
                    continue;
                }
                (refined, again)
            } else {
                let unrefined = refine::Refined {
                    corners: d.corners,
                    edge_residual_px: None,
                };
                (unrefined, d)
            };
            found.push(Detection {
                id: d.id,
                corners: refined.corners,
                hamming: d.hamming,
                confidence: d.confidence,
                margin: d.margin,
                erasures: d.erasures,
                edge_residual_px: refined.edge_residual_px,
                inverted,
            });
        }
        lap("refine", &mut trace);
    }
    let clock = Instant::now();
    let out = reconcile::reconcile(found);
    if let Some(t) = trace {
        t.stages
            .push(("reconcile", clock.elapsed().as_secs_f64() * 1e3));
    }
    out
}

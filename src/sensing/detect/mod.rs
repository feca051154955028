//! The marker detector: image → ids, sub-pixel corners (and, with a camera, poses).
//!
//! One spine, one file per stage, as AprilTag's and OpenCV's detectors are built:
//! [`threshold`] → [`quads`] → [`decode`] (→ what held no marker cut at its pinches, [`quads::Pinches`], and decoded) → [`refine`] → [`reconcile`]. [`detect`] runs them in
//! that order; a [`Trace`] records each stage's time (no second copy of the pipeline).
//! A frame that reads nothing is searched once more by the same stages against its local mean
//! ([`threshold::threshold_local_mean`]: a grey border between darker ground and a lighter
//! ring, as a sunlit thermal kit shows), on the image decimated by [`RESCUE_DECIMATE`], only
//! its components the tiles class light in part ([`RESCUE_LIGHT_PART`]), with the regions of
//! its small unread candidates at full resolution. Before that, a frame blurred for its
//! threshold (a noisy one) that read nothing has its small components searched on the sharp
//! image ([`DetectorConfig::sharp_cell_px`]).
//!
//! **Conventions.** Pixel coordinates are OpenCV's (integer = pixel centre, x right, y down).
//! Corners are in OpenCV's order: top-left, top-right, bottom-right, bottom-left of the marker
//! as printed.

pub mod decimate;
pub mod decode;
pub mod quads;
pub mod radiometric;
pub mod reconcile;
pub mod refine;
pub mod report;
pub mod stats;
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
    /// A frame blurred for its threshold (see `pre_blur_noise_sigma`) that read nothing is
    /// searched again on its sharp image for markers whose cells are at most this many pixels,
    /// which the blur smears into each other or into clutter beside them; only components such
    /// a marker could make are traced, and none is cut at its pinches. 0 never searches
    /// again. Default 4.
    pub sharp_cell_px: f64,
    /// Candidate limits.
    pub quads: quads::QuadLimits,
    /// Decoder settings.
    pub decode: decode::DecodeSettings,
    /// Also look for inverted markers (light border on dark). Default false.
    pub inverted: bool,
    /// Refine corners to sub-pixel edges. Default true.
    pub refine: bool,
    /// Search candidates on the image decimated by this factor (each `n × n` block averaged,
    /// AprilTag 3's `quad_decimate`), then decode and refine them at full resolution; regions
    /// where a candidate was left unread are searched again at full resolution, so markers
    /// too small for the decimated image are kept. `None` (the default) decimates by 2 when
    /// the image's larger side is at least [`AUTO_DECIMATE_PX`], else not at all; `Some(1)`
    /// never decimates.
    pub quad_decimate: Option<usize>,
}

/// A decimated candidate whose cells would be under this many full-resolution pixels, and
/// that read nothing, has its region searched again at full resolution.
pub const COARSE_CELL_PX: f64 = 6.0;

/// The search of [`DetectorConfig::sharp_cell_px`] classifies only pixels whose tiles span
/// this many noise σ, so flat areas stay unclassified: the noise of a 12 × 12 tile window (144
/// pixels) spans about 5σ. At the usual contrast the sharp threshold of a noisy frame is mostly
/// noise: labelling it took 3–6 ms on the bench's 640 × 512 frames at σ 3.7–7.9, against
/// 0.03–0.4 ms at 8σ, which read the same markers as 6σ and 10σ.
pub const SHARP_CONTRAST_SIGMAS: f64 = 8.0;

/// The image size (larger side, px) from which [`DetectorConfig::quad_decimate`]'s default
/// decimates by 2.
pub const AUTO_DECIMATE_PX: u32 = 1280;

/// The window (px) of the local-mean threshold a frame that read nothing is searched again
/// with: OpenCV's middle adaptive-threshold window (3 to 23 in steps of 10).
pub const RESCUE_WINDOW_PX: usize = 13;

/// How far below its local mean a pixel must lie to be dark in that search (gray levels):
/// OpenCV's `adaptiveThreshConstant`.
pub const RESCUE_OFFSET: u8 = 7;

/// The decimation of that search (its candidates' regions are searched again at full
/// resolution, as [`DetectorConfig::quad_decimate`]'s): a quarter of the pixels to threshold
/// and label on the frames without a marker, which are the ones it runs on.
pub const RESCUE_DECIMATE: usize = 2;

/// That search traces (and cuts at pinches) only the decimated image's dark components of
/// which at least one pixel in this many is light to the tiles' threshold: the others were
/// searched already. Measured on `benches/thermal_reach.py`: 4, 8 and 16 gave the same sunlit
/// reach; 4 lost two lab frames at 7–7.5 m that 8, 16 and 64 read; 8 traces the fewest of those.
pub const RESCUE_LIGHT_PART: usize = 8;

impl DetectorConfig {
    /// The decimation used for a `width × height` image (1: none).
    pub fn decimation(&self, width: u32, height: u32) -> usize {
        let factor = match self.quad_decimate {
            Some(f) => f.max(1),
            None if width.max(height) >= AUTO_DECIMATE_PX => 2,
            None => 1,
        };
        // The decimated image must still be one the detector searches.
        if (width.min(height) as usize) / factor < 8 {
            1
        } else {
            factor
        }
    }
}

impl Default for DetectorConfig {
    fn default() -> DetectorConfig {
        DetectorConfig {
            tile_px: 4,
            min_threshold_contrast: 20,
            pre_blur_noise_sigma: 3.5,
            sharp_cell_px: 4.0,
            quads: quads::QuadLimits::default(),
            decode: decode::DecodeSettings::default(),
            inverted: false,
            refine: true,
            quad_decimate: None,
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
        decode::mean_side(&self.corners)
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
    // The Laplacian difference at every 2nd pixel (x = 1, 3, …): each row's second difference
    // along x first (|v| ≤ 4 · 255 and the combination ≤ 16 · 255 fit i16), then the three
    // rows combined and the odd pixels weighted 0 by a mask: loops over whole rows without
    // index arithmetic, which vectorise.
    let n = w - 2;
    let mask: Vec<u16> = (0..n)
        .map(|k| if k % 2 == 0 { u16::MAX } else { 0 })
        .collect();
    let mut across = [vec![0i16; n], vec![0i16; n], vec![0i16; n]];
    for y in (1..h - 1).step_by(8) {
        for (r, out) in across.iter_mut().enumerate() {
            let row = &image.data[(y - 1 + r) * w..(y + r) * w];
            for (((o, &a), &b), &c) in out.iter_mut().zip(row).zip(&row[1..]).zip(&row[2..]) {
                *o = i16::from(a) - 2 * i16::from(b) + i16::from(c);
            }
        }
        let [up, mid, down] = &across;
        let row_sum: u32 = up
            .iter()
            .zip(mid)
            .zip(down)
            .zip(&mask)
            .map(|(((&u, &m), &d), &keep)| u32::from((u - 2 * m + d).unsigned_abs() & keep))
            .sum();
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

/// Where a search image's pixels lie in the full image: full = origin + factor · p +
/// (factor − 1) / 2 (a decimated pixel's centre is its block's).
#[derive(Debug, Clone, Copy)]
struct Scale {
    factor: f64,
    origin: (f64, f64),
}

impl Scale {
    fn full(&self, corners: &[Point2<f64>; 4]) -> [Point2<f64>; 4] {
        let half = (self.factor - 1.0) / 2.0;
        corners.map(|c| {
            Point2::new(
                self.origin.0 + self.factor * c.x + half,
                self.origin.1 + self.factor * c.y + half,
            )
        })
    }

    /// The candidate limits in the search image's pixels.
    fn limits(&self, limits: &quads::QuadLimits) -> quads::QuadLimits {
        quads::QuadLimits {
            min_side_px: limits.min_side_px / self.factor,
            min_border_distance_px: limits.min_border_distance_px / self.factor,
            ..limits.clone()
        }
    }
}

/// A quad's bounding box (x0, y0, x1, y1).
fn bounds(corners: &[Point2<f64>; 4]) -> [f64; 4] {
    let (xs, ys) = (corners.map(|c| c.x), corners.map(|c| c.y));
    let lo = |v: [f64; 4]| v.into_iter().fold(f64::INFINITY, f64::min);
    let hi = |v: [f64; 4]| v.into_iter().fold(f64::NEG_INFINITY, f64::max);
    [lo(xs), lo(ys), hi(xs), hi(ys)]
}

/// Which threshold a candidate search of the frame uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Search {
    /// The tiles' (blurred first on a noisy image).
    Tiles,
    /// Against the local mean: the rescue of a frame that read nothing.
    LocalMean,
    /// The tiles' on the sharp image of a noisy frame that read nothing, for its small
    /// components only ([`DetectorConfig::sharp_cell_px`]).
    Sharp,
}

/// How one candidate search thresholds its image and which components it searches.
#[derive(Debug, Clone, Copy)]
struct Pass {
    /// Blur the threshold's input with [`box3`] (a noisy image's).
    pre_blur: bool,
    /// Threshold against the local mean of this window (px) instead of the tiles.
    local_mean: Option<usize>,
    /// Trace only the components of at most this extent (px), and cut none at its pinches.
    max_extent_px: Option<f64>,
    /// The smallest local contrast for a pixel to be classified (gray levels).
    min_contrast: u8,
}

/// The candidate search of one image (the frame, its decimation or a region of it): threshold,
/// components, quads, and what held no marker cut at its pinches; each candidate is read by
/// `read_at` at full resolution (corners mapped by `scale`) and what it reads appended to
/// `decoded`; `pass` says how it thresholds and which components it traces and cuts. Returns
/// the full-resolution bounding boxes (x0, y0, x1, y1) of the candidates
/// that read nothing and that `coarse` (given their full-resolution corners) says may be
/// markers too coarse for this image to read.
#[allow(clippy::too_many_arguments)]
fn search_at(
    image: crate::model::image::GrayRef<'_>,
    pass: Pass,
    scale: Scale,
    coarse: &dyn Fn(&[Point2<f64>; 4]) -> bool,
    config: &DetectorConfig,
    read_at: &dyn Fn(&[Point2<f64>; 4]) -> Option<decode::Decoded>,
    decoded: &mut Vec<decode::Decoded>,
    trace: &mut Option<&mut Trace>,
) -> Vec<[f64; 4]> {
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, trace: &mut Option<&mut Trace>| {
        if let Some(t) = trace.as_deref_mut() {
            t.stages.push((name, clock.elapsed().as_secs_f64() * 1e3));
        }
        clock = Instant::now();
    };
    let smoothed;
    let input = if pass.pre_blur {
        smoothed = box3(image);
        smoothed.view()
    } else {
        image
    };
    let contrast = pass.min_contrast;
    let extrema = threshold::tile_extrema(input, config.tile_px);
    let binary = match pass.local_mean {
        Some(window) => {
            threshold::threshold_local_mean_by(input, &extrema, window, RESCUE_OFFSET, contrast)
        }
        None => threshold::threshold_by(input, &extrema, contrast),
    };
    lap("threshold", trace);
    let limits = scale.limits(&config.quads);
    let min_side = limits.min_side_px;
    let min_pixels = (4.0 * min_side * 0.5) as usize;
    let max_len = (limits.max_perimeter_rate * image.width.max(image.height) as f64 * 2.0) as usize;
    let components = quads::labelled_components(&binary, min_pixels);
    // Against the local mean on a decimated image, only the components the tiles class light
    // in part are new: one the tiles class dark throughout was searched already (and the
    // clutter of a frame without a marker is mostly such), so it is neither traced nor cut
    // again. Regions at full resolution are searched whole: they are few and small, and there
    // a marker's border is light to the tiles in a smaller part (measured: the sunlit kit's
    // reach fell from 5 m to 3.5 m with the filter there too).
    let new = match pass.local_mean {
        Some(_) if scale.factor > 1.0 => {
            let tiles = threshold::threshold_by(input, &extrema, contrast);
            components
                .list
                .iter()
                .map(|c| {
                    let light: usize = components
                        .runs(c)
                        .iter()
                        .map(|&(y, x0, x1)| {
                            let row = y as usize * tiles.width;
                            let dark = &tiles.data[row + x0 as usize..row + x1 as usize];
                            dark.len() - dark.iter().map(|&v| usize::from(v)).sum::<usize>()
                        })
                        .sum();
                    light * RESCUE_LIGHT_PART >= c.pixels
                })
                .collect()
        }
        _ => vec![true; components.list.len()],
    };
    // Candidates with the component each came from.
    let mut candidates = Vec::new();
    for (index, component) in components.list.iter().enumerate() {
        if !new[index] {
            continue;
        }
        // A quad with sides of at least `min_side` spans at least min_side / √2 along x or
        // y: smaller components are not traced.
        let [x0, y0, x1, y1] = component.bounds;
        let extent = f64::from((x1 - x0 + 1).max(y1 - y0 + 1));
        if extent >= min_side * std::f64::consts::FRAC_1_SQRT_2
            && pass.max_extent_px.is_none_or(|m| extent <= m)
            && let Some(boundary) = quads::trace(
                &binary,
                component.start,
                quads::boundary_limit(component.bounds, max_len),
            )
            && let Some(q) = quads::fit_quad(&boundary, &limits, (binary.width, binary.height))
        {
            candidates.push((index, q));
        }
    }
    if let Some(t) = trace.as_deref_mut() {
        t.candidates += candidates.len();
    }
    lap("quads", trace);
    let mut unread = Vec::new();
    let mut read_one = |q: &quads::Quad| {
        let corners = scale.full(&q.corners);
        let d = read_at(&corners);
        if d.is_none() && coarse(&corners) {
            unread.push(bounds(&corners));
        }
        d
    };
    let mut read = vec![false; components.list.len()];
    for (index, q) in &candidates {
        if let Some(d) = read_one(q) {
            read[*index] = true;
            decoded.push(d);
        }
    }
    lap("decode", trace);
    // Components that held no marker may be markers joined to their neighbours at the
    // corners: cut them at their pinches and read the pieces.
    let mut pieces = 0;
    for (_, component) in components.list.iter().enumerate().filter(|&(i, c)| {
        // Big enough to hold a marker and something joined to it.
        let [x0, y0, x1, y1] = c.bounds;
        let extent = (x1 - x0 + 1).max(y1 - y0 + 1);
        pass.max_extent_px.is_none()
            && new[i]
            && !read[i]
            && c.pixels >= 2 * min_pixels
            && f64::from(extent) >= 2.0 * min_side
            // A component without a hole holds no marker (`quads::holes`).
            && quads::holes(components.runs(c)) > 0
    }) {
        let size = (binary.width, binary.height);
        let mut pinches = quads::Pinches::new(&components, component, &limits, min_pixels, size);
        for _ in 0..config.quads.max_pinch_px {
            let quads = pinches.next_level();
            pieces += quads.len();
            decoded.extend(quads.iter().filter_map(&mut read_one));
            if pinches.is_empty() {
                break;
            }
        }
    }
    if let Some(t) = trace.as_deref_mut() {
        t.candidates += pieces;
    }
    lap("split", trace);
    unread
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
        let sigma = noise_sigma(view);
        let read_at = |corners: &[nalgebra::Point2<f64>; 4]| {
            decode::decode(view, corners, dictionary, lookup, &config.decode, sigma)
        };
        // A reading refined and checked: the detection, or `None` when it is not certain.
        let accept = |d: decode::Decoded| -> Option<Detection> {
            let (refined, d) = if config.refine {
                let cells = dictionary.bits() + 2 * d.border_cells;
                let refined = refine::refine(view, &d.corners, d.levels, cells, d.shaded);
                // Only a marker whose four sides were fitted is certain enough to report (a
                // refinement that fits them also gives the edge residual). Where a side shows
                // no edge, or glare clipped it and the candidate's side stood in, the corners
                // are the candidate's, pixels off: on the bench's renders those 6 of 1 323
                // readings had corners 1.2-3.6 px from the truth (two past 3 px), where the
                // other readings' median is 0.05 px; no reading of the real photos needed one.
                if refined.sides_fitted < 4 {
                    return None;
                }
                // Read again where the refined corners put the cells: the candidate's corners
                // can be a pixel off, a third of a cell on a small marker. A reading that
                // changes (another id or turn) is not certain; the second reading's margins
                // are the ones reported.
                let again = read_at(&refined.corners)
                    .filter(|a| a.id == d.id && a.corners[0] == refined.corners[0])?;
                // A reading against levels fitted across the marker must read as cleanly
                // again (measured: on the rescue's seeded clutter without a marker, a piece
                // read so was read again by one threshold with two cells erased and mismatched).
                if d.shaded && (again.erasures > 0 || again.hamming > 0) {
                    return None;
                }
                // A corner washed out (glare clipping the light around it) has no edges to
                // place it by: its refined place can be pixels off. A reading through the blur
                // has been checked on every cell of its border and quiet zone by its fit, and
                // there the blur itself (and an AprilGrid's corner squares half a cell away)
                // takes this test's contrast down: on the bench's blurred AprilGrids a clean
                // corner kept 0.1-0.4 of it. (The second reading, at the refined corners, may
                // read the cells' own levels where the first needed the blur.) A corner of
                // lower contrast is still kept where the cells' own edges place every corner within
                // refine::MAX_INNER_EDGE_CORNER_ERROR_PX of where it was fitted.
                if d.blur_px == 0.0
                    && again.blur_px == 0.0
                    && refine::corner_contrast(view, &again.corners, again.levels, cells)
                        < refine::MIN_CORNER_CONTRAST
                {
                    let errors = dictionary.code(d.id).map(|code| {
                        refine::inner_edge_corner_errors(
                            view,
                            &again.corners,
                            code,
                            dictionary.bits(),
                            again.border_cells,
                            again.levels.1 - again.levels.0,
                        )
                    });
                    let placed = errors.is_some_and(|corners| {
                        corners.iter().all(|error| {
                            error.is_some_and(|e| e <= refine::MAX_INNER_EDGE_CORNER_ERROR_PX)
                        })
                    });
                    if !placed {
                        return None;
                    }
                }
                (refined, again)
            } else {
                let unrefined = refine::Refined {
                    corners: d.corners,
                    edge_residual_px: None,
                    sides_fitted: 0,
                };
                (unrefined, d)
            };
            Some(Detection {
                id: d.id,
                corners: refined.corners,
                hamming: d.hamming,
                confidence: d.confidence,
                margin: d.margin,
                erasures: d.erasures,
                edge_residual_px: refined.edge_residual_px,
                inverted,
            })
        };
        let lap = |name: &'static str, clock: Instant, trace: &mut Option<&mut Trace>| {
            if let Some(t) = trace.as_deref_mut() {
                t.stages.push((name, clock.elapsed().as_secs_f64() * 1e3));
            }
        };
        // The candidate search of the frame: decimated by `factor` (then the regions of its
        // unread small candidates at full resolution) or at full resolution, by the threshold
        // `kind` says. `small`: the frame decimated by `factor` and its noise σ (None when
        // `factor` is 1).
        let search = |factor: usize,
                      small: Option<&(Gray8, f64)>,
                      kind: Search,
                      found: &mut Vec<Detection>,
                      trace: &mut Option<&mut Trace>| {
            // The pass over an image of noise σ decimated by `f`.
            let pass = |image_sigma: f64, f: usize| match kind {
                Search::Tiles | Search::LocalMean => Pass {
                    pre_blur: image_sigma > config.pre_blur_noise_sigma,
                    // The local mean's window in the image's pixels (odd).
                    local_mean: (kind == Search::LocalMean).then_some((RESCUE_WINDOW_PX / f) | 1),
                    max_extent_px: None,
                    min_contrast: config.min_threshold_contrast,
                },
                Search::Sharp => {
                    let cells = dictionary.bits() + 2 * (config.decode.border_cells + 1);
                    Pass {
                        pre_blur: false,
                        local_mean: None,
                        max_extent_px: Some(
                            config.sharp_cell_px * cells as f64 * std::f64::consts::SQRT_2,
                        ),
                        min_contrast: (SHARP_CONTRAST_SIGMAS * image_sigma)
                            .clamp(f64::from(config.min_threshold_contrast), 255.0)
                            as u8,
                    }
                }
            };
            let mut decoded = Vec::new();
            if let Some((small, small_sigma)) = small {
                // The candidates of the decimated image, read, refined and checked at full
                // resolution; where a candidate too small for the decimated image's corners
                // read nothing certain, that region searched again at full resolution.
                let scale = Scale {
                    factor: factor as f64,
                    origin: (0.0, 0.0),
                };
                // A candidate whose cells are under COARSE_CELL_PX at full resolution (with
                // the wider border the decoder also tries) may be a marker the decimated
                // corners cannot read.
                let cells = dictionary.bits() + 2 * (config.decode.border_cells + 1);
                let coarse_px = COARSE_CELL_PX * cells as f64;
                // ... and whose middle is not one level (the corner squares of an AprilGrid).
                let coarse = |c: &[Point2<f64>; 4]| {
                    decode::mean_side(c) < coarse_px
                        && decode::varies_inside(view, c, config.decode.min_contrast)
                };
                let mut unread = search_at(
                    small.view(),
                    pass(*small_sigma, factor),
                    scale,
                    &coarse,
                    config,
                    &read_at,
                    &mut decoded,
                    trace,
                );
                let clock = Instant::now();
                let before = found.len();
                // A reading of coarse cells is left to the full-resolution search of its
                // region: refined from the decimated corners (half a pixel further inside, a
                // pixel or so off) small markers' corners land 0.1-0.2 px farther from the
                // truth than from a full-resolution candidate's (the weak-dictionary renders,
                // measured).
                let mut deferred = false;
                for d in decoded.drain(..) {
                    if decode::mean_side(&d.corners) < coarse_px {
                        unread.push(bounds(&d.corners));
                        deferred = true;
                        continue;
                    }
                    let corners = d.corners;
                    match accept(d) {
                        Some(detection) => found.push(detection),
                        None if coarse(&corners) => unread.push(bounds(&corners)),
                        None => {}
                    }
                }
                lap("refine", clock, trace);
                let clock = Instant::now();
                // Nothing read at all (a frame of one small marker the decimated image shows
                // no quad of, or none): the whole frame at full resolution. Not in the
                // rescue, which would cost a full-resolution local mean on every frame
                // without a marker.
                if found.len() == before && !deferred && kind != Search::LocalMean {
                    unread = vec![[0.0, 0.0, f64::from(view.width), f64::from(view.height)]];
                }
                let size = (view.width, view.height);
                for [x0, y0, x1, y1] in decimate::regions(&unread, size, config.tile_px) {
                    let crop = decimate::cropped(view, [x0, y0, x1, y1]);
                    let here = Scale {
                        factor: 1.0,
                        origin: (f64::from(x0), f64::from(y0)),
                    };
                    // The region's pre-blur decision is the whole image's.
                    search_at(
                        crop.view(),
                        pass(sigma, 1),
                        here,
                        &|_| false,
                        config,
                        &read_at,
                        &mut decoded,
                        &mut None,
                    );
                }
                found.extend(decoded.into_iter().filter_map(accept));
                lap("full-resolution regions", clock, trace);
            } else {
                let full = Scale {
                    factor: 1.0,
                    origin: (0.0, 0.0),
                };
                search_at(
                    view,
                    pass(sigma, 1),
                    full,
                    &|_| false,
                    config,
                    &read_at,
                    &mut decoded,
                    trace,
                );
                let clock = Instant::now();
                found.extend(decoded.into_iter().filter_map(accept));
                lap("refine", clock, trace);
            }
        };
        // The frame decimated by `factor` and its noise σ: the decimated image's own noise
        // decides its pre-blur (averaging lowers it).
        let decimated = |factor: usize| {
            (factor > 1).then(|| {
                let small = decimate::decimated(view, factor);
                let small_sigma = noise_sigma(small.view());
                (small, small_sigma)
            })
        };
        let factor = config.decimation(view.width, view.height);
        let small = decimated(factor);
        search(
            factor,
            small.as_ref(),
            Search::Tiles,
            &mut found,
            &mut trace,
        );
        // A noisy frame (blurred for the threshold) that read nothing: its small components
        // searched again on the sharp image (`DetectorConfig::sharp_cell_px`). On the sharp
        // threshold of a noisy frame the large ragged components are many and hold nothing,
        // so they are neither traced nor cut.
        if found.is_empty() && sigma > config.pre_blur_noise_sigma && config.sharp_cell_px > 0.0 {
            let clock = Instant::now();
            search(1, None, Search::Sharp, &mut found, &mut None);
            lap("sharp retry", clock, &mut trace);
        }
        // Nothing read yet (in this pass or an earlier one): the frame again against its local
        // mean (a grey border between darker ground and a lighter ring, as a sunlit thermal
        // kit shows, which the tiles' extremes class light); decimated by RESCUE_DECIMATE,
        // with the regions of its small unread candidates at full resolution.
        if found.is_empty() {
            let rescue = if (view.width.min(view.height) as usize) / RESCUE_DECIMATE < 8 {
                1
            } else {
                RESCUE_DECIMATE
            };
            let clock = Instant::now();
            // The first search's decimation when it is the same (a large frame's).
            let own;
            let small = if rescue == factor {
                small.as_ref()
            } else {
                own = decimated(rescue);
                own.as_ref()
            };
            search(rescue, small, Search::LocalMean, &mut found, &mut trace);
            lap("local-mean rescue", clock, &mut trace);
        }
    }
    let clock = Instant::now();
    let out = reconcile::reconcile(found);
    if let Some(t) = trace {
        t.stages
            .push(("reconcile", clock.elapsed().as_secs_f64() * 1e3));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Immerkær's estimate written out pixel by pixel, as its paper gives it.
    fn noise_sigma_by_pixel(image: &Gray8) -> f64 {
        let (w, h) = (image.width as usize, image.height as usize);
        let p = |x: usize, y: usize| i64::from(image.data[y * w + x]);
        let (mut sum, mut count) = (0i64, 0i64);
        for y in (1..h - 1).step_by(8) {
            for x in (1..w - 1).step_by(2) {
                let v = p(x - 1, y - 1) - 2 * p(x, y - 1) + p(x + 1, y - 1) - 2 * p(x - 1, y)
                    + 4 * p(x, y)
                    - 2 * p(x + 1, y)
                    + p(x - 1, y + 1)
                    - 2 * p(x, y + 1)
                    + p(x + 1, y + 1);
                sum += v.abs();
                count += 1;
            }
        }
        (std::f64::consts::FRAC_PI_2).sqrt() * sum as f64 / (6.0 * count as f64)
    }

    #[test]
    fn the_noise_estimate_is_immerkaers_and_finds_a_known_sigma() {
        let mut noise = crate::simulation::render::Gaussian::new(99, 0);
        for (w, h, sigma) in [
            (640u32, 512u32, 3.0),
            (37, 29, 6.0),
            (3, 3, 1.0),
            (1440, 9, 2.0),
        ] {
            // About a mid-grey level that the noise never clips.
            let data = (0..w * h)
                .map(|_| (128.0 + sigma * noise.sample()).round().clamp(0.0, 255.0) as u8)
                .collect();
            let image = Gray8 {
                width: w,
                height: h,
                data,
            };
            let estimate = noise_sigma(image.view());
            assert_eq!(estimate, noise_sigma_by_pixel(&image), "{w} x {h}");
            if w * h > 100_000 {
                // 20 000 samples of |v|: the estimate's relative standard error is about 0.5 %
                // (|v|'s spread is 0.75 of its mean), so 3 % is six standard errors; rounding
                // to whole grey levels adds 1/12 level² to σ² = 9, under 0.5 % of σ.
                assert!(
                    (estimate / sigma - 1.0).abs() < 0.03,
                    "{estimate} for {sigma}"
                );
            }
        }
    }
}

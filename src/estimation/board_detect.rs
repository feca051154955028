//! Finding the circle board in an image: blobs → grid → sub-pixel centres in OpenCV's order.
//!
//! 1. **Blobs.** The image is thresholded locally: per tile, the mean of the dilated tile
//!    minimum and maximum ([`crate::sensing::detect::threshold::tile_extrema`]) where the contrast is
//!    enough, and the nearest such tile's threshold where it is not, so the inside of a large
//!    disc is classified as well as its rim. Dark 8-connected components (run-length
//!    labelling, [`crate::sensing::detect::quads::label_runs`]) become blobs through their moments: the
//!    area must fill 75–125 % of the moment ellipse, the ellipse be at most 8:1, the blob clear
//!    of the image border. There is no fixed area window (OpenCV's default is 25–5000 px²): a
//!    blob needs [`BoardDetectorConfig::min_area_px`] pixels and at most 1/(2·count) of the
//!    image. Both polarities are tried (dark discs on a light board: print, visual; light
//!    discs on a darker board: the as-built board in a white-hot thermal image).
//! 2. **Grid.** The asymmetric grid is a square lattice turned 45°: every circle's four nearest
//!    neighbours are its diagonal ones. From a seed blob whose four nearest neighbours form two
//!    opposite pairs, the lattice grows breadth-first: each labelled blob predicts its
//!    neighbours' positions from its own lattice vectors (local, so perspective and distortion
//!    are followed), and the nearest blob of similar size within 30 % of a step is taken. The
//!    labelled set is then matched against the `cols × rows` pattern in the 8 orientations of
//!    the lattice; the pattern must be filled exactly once, and of the two mirror labelings
//!    the one OpenCV returns is kept (see [`super`]).
//! 3. **Centres.** Each blob's centre is the intensity-weighted centroid over its ellipse
//!    enlarged 1.6×, the weight rising linearly from the local background level (median of a
//!    ring just outside) to the disc's level (mean of its inner half): the centre of the imaged
//!    disc's area, unbiased by the threshold and by symmetric blur (heat diffusion, defocus).
//!    Two passes, the second centred on the first's result.
//! 4. **Perspective bias** ([`perspective_bias`]): the centre of the imaged ellipse is not the
//!    image of the circle's centre; once a projection is known (a homography fitted to the
//!    centres, or a calibrated camera and pose), the difference is computed from the projected
//!    circle outline and subtracted.

use crate::designs::board::CircleBoard;
use crate::model::image::Gray8;
use crate::sensing::detect::quads::label_runs;
use crate::sensing::detect::threshold::{Binary, tile_extrema};
use nalgebra::{Matrix2, Point2, Vector2};
use std::collections::VecDeque;

/// Settings of the board detector.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardDetectorConfig {
    /// Smallest blob (px²). Default 8.
    pub min_area_px: usize,
    /// Smallest local contrast (gray levels) for a tile to set its own threshold. Default 20.
    pub min_contrast: u8,
    /// Try dark discs on a light board. Default true.
    pub dark_discs: bool,
    /// Try light discs on a dark board. Default true.
    pub light_discs: bool,
}

impl Default for BoardDetectorConfig {
    fn default() -> BoardDetectorConfig {
        BoardDetectorConfig {
            min_area_px: 8,
            min_contrast: 20,
            dark_discs: true,
            light_discs: true,
        }
    }
}

/// A blob: a candidate circle image.
#[derive(Debug, Clone, PartialEq)]
pub struct Blob {
    /// Sub-pixel centre (px, OpenCV's convention).
    pub centre: Point2<f64>,
    /// Thresholded area (px²).
    pub area_px: f64,
    /// Second central moments of the thresholded blob.
    pub covariance: Matrix2<f64>,
}

/// The board found in an image.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardDetection {
    /// Circle centres (px) in OpenCV's order, index row·cols + col.
    pub centres: Vec<Point2<f64>>,
    /// Blob areas (px²), same order.
    pub areas_px: Vec<f64>,
    /// True when the discs were darker than the board.
    pub dark_discs: bool,
}

/// Finds the board's grid in `image`, or `None`.
pub fn detect_board<'a>(
    image: impl Into<crate::model::image::GrayRef<'a>>,
    board: &CircleBoard,
    config: &BoardDetectorConfig,
) -> Option<BoardDetection> {
    find(image.into(), board, config)
}

/// [`detect_board`] on the borrowed image.
fn find(
    image: crate::model::image::GrayRef<'_>,
    board: &CircleBoard,
    config: &BoardDetectorConfig,
) -> Option<BoardDetection> {
    if image.width < 8 || image.height < 8 {
        return None;
    }
    let steady = if crate::sensing::detect::noise_sigma(image) > 3.0 {
        crate::sensing::detect::box3(image)
    } else {
        image.to_gray8()
    };
    let mut polarities = Vec::new();
    if config.dark_discs {
        polarities.push(true);
    }
    if config.light_discs {
        polarities.push(false);
    }
    for dark in polarities {
        let view = if dark {
            steady.clone()
        } else {
            steady.inverted()
        };
        let original = if dark {
            image.to_gray8()
        } else {
            image.inverted()
        };
        let blobs = blobs(&view, board.count(), config);
        if blobs.len() < board.count() {
            continue;
        }
        if let Some(order) = find_grid(&blobs, board) {
            let centres = order
                .iter()
                .map(|&i| refine_centre(&original, &blobs[i]))
                .collect();
            return Some(BoardDetection {
                centres,
                areas_px: order.iter().map(|&i| blobs[i].area_px).collect(),
                dark_discs: dark,
            });
        }
    }
    None
}

/// Global threshold levels tried besides the local one.
const GLOBAL_LEVELS: usize = 8;

/// The dark blobs of `image` (dark discs on light): the blobs of the local threshold and of
/// `GLOBAL_LEVELS` global thresholds between the 5th and 95th percentiles, grouped by
/// position; each group is represented by its member of median area, so a disc merged with a
/// dark neighbour at one level is taken from the levels where it stands alone.
pub fn blobs(image: &Gray8, count: usize, config: &BoardDetectorConfig) -> Vec<Blob> {
    let mut candidates = blobs_of(
        &propagated_threshold(image, config.min_contrast),
        count,
        config,
    );
    let mut histogram = [0usize; 256];
    for &v in &image.data {
        histogram[v as usize] += 1;
    }
    let percentile = |q: f64| {
        let target = (q * image.data.len() as f64) as usize;
        let mut seen = 0;
        for (v, &n) in histogram.iter().enumerate() {
            seen += n;
            if seen > target {
                return v as f64;
            }
        }
        255.0
    };
    let (lo, hi) = (percentile(0.05), percentile(0.95));
    if hi - lo >= f64::from(config.min_contrast) {
        for k in 0..GLOBAL_LEVELS {
            let t = lo + (hi - lo) * (k as f64 + 0.5) / GLOBAL_LEVELS as f64;
            let data = image
                .data
                .iter()
                .map(|&v| u8::from(f64::from(v) <= t))
                .collect();
            let binary = Binary {
                width: image.width as usize,
                height: image.height as usize,
                data,
            };
            candidates.extend(blobs_of(&binary, count, config));
        }
    }
    group(candidates)
        .into_iter()
        .filter(|b| is_isolated(image, b, config.min_contrast))
        .collect()
}

/// Groups candidates whose centres lie within half the smaller one's radius; one per group,
/// the member of median area.
fn group(mut candidates: Vec<Blob>) -> Vec<Blob> {
    candidates.sort_by(|a, b| a.centre.x.total_cmp(&b.centre.x));
    let radius = |b: &Blob| (b.area_px / std::f64::consts::PI).sqrt();
    let mut taken = vec![false; candidates.len()];
    let mut out = Vec::new();
    for i in 0..candidates.len() {
        if taken[i] {
            continue;
        }
        taken[i] = true;
        let mut members = vec![i];
        let reach = radius(&candidates[i]);
        for j in i + 1..candidates.len() {
            if candidates[j].centre.x - candidates[i].centre.x > reach {
                break;
            }
            let near = 0.5 * radius(&candidates[i]).min(radius(&candidates[j]));
            if !taken[j] && (candidates[j].centre - candidates[i].centre).norm() < near {
                taken[j] = true;
                members.push(j);
            }
        }
        members.sort_by(|&a, &b| candidates[a].area_px.total_cmp(&candidates[b].area_px));
        out.push(candidates[members[members.len() / 2]].clone());
    }
    out
}

/// The blobs of one binary image that pass the shape tests.
fn blobs_of(binary: &Binary, count: usize, config: &BoardDetectorConfig) -> Vec<Blob> {
    let (w, h) = (binary.width, binary.height);
    let (runs, roots) = label_runs(binary);
    #[derive(Clone, Copy, Default)]
    struct Moments {
        n: f64,
        sx: f64,
        sy: f64,
        sxx: f64,
        sxy: f64,
        syy: f64,
        border: bool,
    }
    let mut m = vec![Moments::default(); runs.len()];
    let s1 = |k: f64| k * (k + 1.0) / 2.0;
    let s2 = |k: f64| k * (k + 1.0) * (2.0 * k + 1.0) / 6.0;
    for (&(y, x0, x1), &root) in runs.iter().zip(&roots) {
        let e = &mut m[root as usize];
        let (y, a, b) = (f64::from(y), f64::from(x0), f64::from(x1));
        let n = b - a;
        let sx = s1(b - 1.0) - s1(a - 1.0);
        e.n += n;
        e.sx += sx;
        e.sy += n * y;
        e.sxx += s2(b - 1.0) - s2(a - 1.0);
        e.sxy += sx * y;
        e.syy += n * y * y;
        if x0 == 0 || x1 as usize == w || y == 0.0 || y as usize + 1 == h {
            e.border = true;
        }
    }
    let max_area = (w * h) as f64 / (2.0 * count.max(1) as f64);
    let mut out = Vec::new();
    for (i, e) in m.iter().enumerate() {
        if roots[i] as usize != i || e.border || e.n < config.min_area_px as f64 || e.n > max_area {
            continue;
        }
        let (cx, cy) = (e.sx / e.n, e.sy / e.n);
        // Central moments of the pixel squares (each pixel adds 1/12 of variance per axis).
        let cxx = e.sxx / e.n - cx * cx + 1.0 / 12.0;
        let cyy = e.syy / e.n - cy * cy + 1.0 / 12.0;
        let cxy = e.sxy / e.n - cx * cy;
        let cov = Matrix2::new(cxx, cxy, cxy, cyy);
        let det = cxx * cyy - cxy * cxy;
        if det <= 0.0 {
            continue;
        }
        // A uniform ellipse of semi-axes a, b has variances a²/4, b²/4: area π·a·b = 4π√det.
        let fill = e.n / (4.0 * std::f64::consts::PI * det.sqrt());
        let tr = cxx + cyy;
        let disc = ((tr * tr / 4.0) - det).max(0.0).sqrt();
        let (l1, l2) = (tr / 2.0 + disc, tr / 2.0 - disc);
        if !(0.75..=1.25).contains(&fill) || l2 <= 0.0 || l1 / l2 > 64.0 {
            continue;
        }
        out.push(Blob {
            centre: Point2::new(cx, cy),
            area_px: e.n,
            covariance: cov,
        });
    }
    out
}

/// The image thresholded per tile, low-contrast tiles taking the nearest tile's threshold.
fn propagated_threshold(image: &Gray8, min_contrast: u8) -> Binary {
    let (w, h) = (image.width as usize, image.height as usize);
    let tile = (w.min(h) / 48).clamp(4, 64);
    let ex = tile_extrema(image.view(), tile);
    let (tw, th) = (ex.tiles_x, ex.tiles_y);
    let mut limit = vec![-1i16; tw * th];
    let mut queue = VecDeque::new();
    for (i, (l, (&lo, &hi))) in limit.iter_mut().zip(ex.min.iter().zip(&ex.max)).enumerate() {
        if hi - lo >= min_contrast {
            *l = ((u16::from(lo) + u16::from(hi)) / 2) as i16;
            queue.push_back(i);
        }
    }
    let mut seen: Vec<bool> = limit.iter().map(|&l| l >= 0).collect();
    while let Some(i) = queue.pop_front() {
        let (tx, ty) = (i % tw, i / tw);
        let mut push = |j: usize| {
            if !seen[j] {
                seen[j] = true;
                limit[j] = limit[i];
                queue.push_back(j);
            }
        };
        if tx > 0 {
            push(i - 1);
        }
        if tx + 1 < tw {
            push(i + 1);
        }
        if ty > 0 {
            push(i - tw);
        }
        if ty + 1 < th {
            push(i + tw);
        }
    }
    let mut data = vec![0u8; w * h];
    for y in 0..h {
        let row = &image.data[y * w..(y + 1) * w];
        let out = &mut data[y * w..(y + 1) * w];
        let ty = y / tile;
        for (x, (b, &v)) in out.iter_mut().zip(row).enumerate() {
            *b = u8::from(i16::from(v) <= limit[ty * tw + x / tile]);
        }
    }
    Binary {
        width: w,
        height: h,
        data,
    }
}

/// Mahalanobis reach of the centroid window: the blob's ellipse enlarged 1.6× (its rim sits at
/// Mahalanobis distance 2).
const REACH: f64 = 3.2;
/// Inner edge of the background ring (Mahalanobis distance).
const RING: f64 = 2.6;

/// The pixels around a blob: the mean of its inner half, the sorted values of the ring just
/// outside it, and every pixel within [`REACH`] as (x, y, value).
struct Surroundings {
    inner: f64,
    ring: Vec<f64>,
    pixels: Vec<(f64, f64, f64)>,
}

fn surroundings(image: &Gray8, blob: &Blob, centre: Point2<f64>) -> Option<Surroundings> {
    let inverse = blob.covariance.try_inverse()?;
    let (w, h) = (image.width as i64, image.height as i64);
    let rx = REACH * blob.covariance[(0, 0)].sqrt();
    let ry = REACH * blob.covariance[(1, 1)].sqrt();
    let (x0, x1) = (
        ((centre.x - rx).floor() as i64).max(0),
        ((centre.x + rx).ceil() as i64).min(w - 1),
    );
    let (y0, y1) = (
        ((centre.y - ry).floor() as i64).max(0),
        ((centre.y + ry).ceil() as i64).min(h - 1),
    );
    let mut inner = (0.0, 0.0);
    let mut ring = Vec::new();
    let mut pixels = Vec::new();
    for y in y0..=y1 {
        for x in x0..=x1 {
            let d = Vector2::new(x as f64 - centre.x, y as f64 - centre.y);
            let m2 = d.dot(&(inverse * d));
            if m2 > REACH * REACH {
                continue;
            }
            let v = f64::from(image.data[(y * w + x) as usize]);
            if m2 <= 1.0 {
                inner.0 += v;
                inner.1 += 1.0;
            } else if m2 >= RING * RING {
                ring.push(v);
            }
            pixels.push((x as f64, y as f64, v));
        }
    }
    if inner.1 == 0.0 || ring.is_empty() {
        return None;
    }
    ring.sort_by(f64::total_cmp);
    Some(Surroundings {
        inner: inner.0 / inner.1,
        ring,
        pixels,
    })
}

/// Whether a blob is a dark spot lighter all round: even the ring's darkest tenth stands
/// above the blob's inside by half the ring's median contrast. A corner or strip of a dark
/// region (a board's edge against a light background) has dark ring pixels and fails.
fn is_isolated(image: &Gray8, blob: &Blob, min_contrast: u8) -> bool {
    let Some(s) = surroundings(image, blob, blob.centre) else {
        return false;
    };
    let median = s.ring[s.ring.len() / 2];
    let low = s.ring[s.ring.len() / 10];
    let contrast = median - s.inner;
    contrast >= f64::from(min_contrast) / 2.0 && low - s.inner >= 0.5 * contrast
}

/// The intensity-weighted centroid of a dark blob (see the module doc).
pub fn refine_centre(image: &Gray8, blob: &Blob) -> Point2<f64> {
    let mut centre = blob.centre;
    for _ in 0..2 {
        let Some(s) = surroundings(image, blob, centre) else {
            return centre;
        };
        let (fg, bg) = (s.inner, s.ring[s.ring.len() / 2]);
        if bg - fg < 1.0 {
            return centre;
        }
        let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for (x, y, v) in s.pixels {
            let weight = ((bg - v) / (bg - fg)).clamp(0.0, 1.0);
            sw += weight;
            sx += weight * x;
            sy += weight * y;
        }
        if sw <= 0.0 {
            return centre;
        }
        centre = Point2::new(sx / sw, sy / sw);
    }
    centre
}

/// Lattice coordinates (p, q) of a blob: position ≈ origin + p·u + q·v.
type Cell = (i32, i32);

/// The blob indices of the board's circles in OpenCV's order, or `None`.
pub fn find_grid(blobs: &[Blob], board: &CircleBoard) -> Option<Vec<usize>> {
    let n = blobs.len();
    if n < board.count() {
        return None;
    }
    let neighbours: Vec<Vec<usize>> = (0..n).map(|i| nearest(blobs, i, 6)).collect();
    // Seeds: most central first (the middle of the board has the most regular neighbourhood).
    let mut seeds: Vec<usize> = (0..n).collect();
    let mean = blobs
        .iter()
        .fold(Vector2::zeros(), |a, b| a + b.centre.coords)
        / n as f64;
    seeds.sort_by(|&a, &b| {
        let da = (blobs[a].centre.coords - mean).norm_squared();
        let db = (blobs[b].centre.coords - mean).norm_squared();
        da.total_cmp(&db)
    });
    let mut tried = vec![false; n];
    for &seed in seeds.iter().take(64) {
        if tried[seed] {
            continue;
        }
        let Some((u, v)) = seed_basis(blobs, seed, &neighbours[seed]) else {
            continue;
        };
        let cells = grow(blobs, seed, u, v);
        for &(i, _) in &cells {
            tried[i] = true;
        }
        if cells.len() < board.count() {
            continue;
        }
        if let Some(order) = match_pattern(blobs, &cells, board) {
            return Some(order);
        }
    }
    None
}

/// The `k` nearest other blobs of blob `i`, nearest first.
fn nearest(blobs: &[Blob], i: usize, k: usize) -> Vec<usize> {
    let c = blobs[i].centre;
    let mut d: Vec<(f64, usize)> = blobs
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != i)
        .map(|(j, b)| ((b.centre - c).norm_squared(), j))
        .collect();
    let k = k.min(d.len());
    if k == 0 {
        return Vec::new();
    }
    d.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
    d.truncate(k);
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    d.into_iter().map(|(_, j)| j).collect()
}

fn similar_size(a: &Blob, b: &Blob) -> bool {
    let r = a.area_px / b.area_px;
    (0.33..=3.0).contains(&r)
}

/// Two lattice vectors at `seed` from its four nearest neighbours, when they form two opposite
/// pairs of similar length.
fn seed_basis(blobs: &[Blob], seed: usize, near: &[usize]) -> Option<(Vector2<f64>, Vector2<f64>)> {
    if near.len() < 4 {
        return None;
    }
    let c = blobs[seed].centre;
    let vecs: Vec<Vector2<f64>> = near[..4].iter().map(|&j| blobs[j].centre - c).collect();
    if near[..4]
        .iter()
        .any(|&j| !similar_size(&blobs[j], &blobs[seed]))
    {
        return None;
    }
    let lengths: Vec<f64> = vecs.iter().map(|v| v.norm()).collect();
    let (lo, hi) = lengths
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &l| (a.min(l), b.max(l)));
    if hi > 2.0 * lo {
        return None;
    }
    // The vector most opposite to vecs[0] is its pair; the other two form the second pair.
    let opposite = |a: &Vector2<f64>, b: &Vector2<f64>| a.dot(b) / (a.norm() * b.norm());
    let pair0 = (1..4)
        .min_by(|&a, &b| opposite(&vecs[0], &vecs[a]).total_cmp(&opposite(&vecs[0], &vecs[b])))?;
    let others: Vec<usize> = (1..4).filter(|&k| k != pair0).collect();
    if opposite(&vecs[0], &vecs[pair0]) > -0.8
        || opposite(&vecs[others[0]], &vecs[others[1]]) > -0.8
    {
        return None;
    }
    let u = (vecs[0] - vecs[pair0]) / 2.0;
    let v = (vecs[others[0]] - vecs[others[1]]) / 2.0;
    // Not parallel: the two pairs must span the plane.
    let cross = u.x * v.y - u.y * v.x;
    if cross.abs() < 0.3 * u.norm() * v.norm() {
        return None;
    }
    Some((u, v))
}

/// Breadth-first lattice growth from `seed` with lattice vectors `u`, `v`: (blob, cell) pairs.
fn grow(blobs: &[Blob], seed: usize, u: Vector2<f64>, v: Vector2<f64>) -> Vec<(usize, Cell)> {
    use std::collections::HashMap;
    let mut cell_of: HashMap<Cell, usize> = HashMap::new();
    let mut blob_cell: HashMap<usize, Cell> = HashMap::new();
    // Per labelled blob, its local lattice vectors.
    let mut basis: HashMap<usize, (Vector2<f64>, Vector2<f64>)> = HashMap::new();
    cell_of.insert((0, 0), seed);
    blob_cell.insert(seed, (0, 0));
    basis.insert(seed, (u, v));
    let mut queue = VecDeque::from([seed]);
    let steps: [(i32, i32); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];
    while let Some(i) = queue.pop_front() {
        let (bu, bv) = basis[&i];
        let (p, q) = blob_cell[&i];
        let here = blobs[i].centre;
        for (dp, dq) in steps {
            let cell = (p + dp, q + dq);
            if cell_of.contains_key(&cell) {
                continue;
            }
            let step = bu * f64::from(dp) + bv * f64::from(dq);
            let predicted = here + step;
            let tolerance = 0.3 * step.norm();
            let best = blobs
                .iter()
                .enumerate()
                .filter(|(j, b)| {
                    !blob_cell.contains_key(j)
                        && (b.centre - predicted).norm() < tolerance
                        && similar_size(b, &blobs[i])
                })
                .min_by(|a, b| {
                    (a.1.centre - predicted)
                        .norm()
                        .total_cmp(&(b.1.centre - predicted).norm())
                });
            let Some((j, b)) = best else {
                continue;
            };
            // The new blob's vectors: the measured step along this axis, the parent's other.
            let measured = (b.centre - here) * f64::from(dp + dq);
            let (nu, nv) = if dp != 0 {
                (measured, bv)
            } else {
                (bu, measured)
            };
            cell_of.insert(cell, j);
            blob_cell.insert(j, cell);
            basis.insert(j, (nu, nv));
            queue.push_back(j);
        }
    }
    let mut out: Vec<(usize, Cell)> = blob_cell.into_iter().collect();
    out.sort();
    out
}

/// The 8 symmetries of the square lattice, acting on board-axis coordinates (a, b).
const SYMMETRIES: [[i32; 4]; 8] = [
    [1, 0, 0, 1],
    [0, -1, 1, 0],
    [-1, 0, 0, -1],
    [0, 1, -1, 0],
    [1, 0, 0, -1],
    [-1, 0, 0, 1],
    [0, 1, 1, 0],
    [0, -1, -1, 0],
];

/// Matches the labelled lattice against the board's pattern: blob indices in OpenCV's order.
fn match_pattern(
    blobs: &[Blob],
    cells: &[(usize, Cell)],
    board: &CircleBoard,
) -> Option<Vec<usize>> {
    use std::collections::HashMap;
    let (cols, rows) = (board.cols() as i32, board.rows() as i32);
    let mut found: Vec<Vec<usize>> = Vec::new();
    for m in SYMMETRIES {
        // Board axes: a = p + q (x / s), b = p − q (y / s), then the symmetry.
        let pts: Vec<(usize, i32, i32)> = cells
            .iter()
            .map(|&(i, (p, q))| {
                let (a, b) = (p + q, p - q);
                (i, m[0] * a + m[1] * b, m[2] * a + m[3] * b)
            })
            .collect();
        let at: HashMap<(i32, i32), usize> = pts.iter().map(|&(i, x, y)| ((x, y), i)).collect();
        let (xmin, xmax) = pts.iter().fold((i32::MAX, i32::MIN), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
        let (ymin, ymax) = pts.iter().fold((i32::MAX, i32::MIN), |(lo, hi), p| {
            (lo.min(p.2), hi.max(p.2))
        });
        for y0 in ymin..=ymax - (rows - 1) {
            for x0 in xmin..=xmax - (2 * cols - 1) {
                let mut order = Vec::with_capacity(board.count());
                'fill: for i in 0..rows {
                    for j in 0..cols {
                        match at.get(&(x0 + 2 * j + i % 2, y0 + i)) {
                            Some(&k) => order.push(k),
                            None => break 'fill,
                        }
                    }
                }
                if order.len() == board.count() && handedness(blobs, &order, board) > 0.0 {
                    found.push(order);
                }
            }
        }
    }
    // The same labeling can be reached through different symmetries only if it is identical;
    // anything else is an ambiguity (a larger grid than the pattern).
    found.sort();
    found.dedup();
    (found.len() == 1).then(|| found.remove(0))
}

/// OpenCV's handedness on the image: (p(0,1) − p(0,0)) × (p(2,0) − p(0,0)) with y down.
fn handedness(blobs: &[Blob], order: &[usize], board: &CircleBoard) -> f64 {
    let p = |k: usize| blobs[order[k]].centre;
    let a = p(1) - p(0);
    let b = p(2 * board.cols()) - p(0);
    a.x * b.y - a.y * b.x
}

/// The perspective bias of each circle's imaged centre: the centroid of the projected disc
/// minus the projection of the circle's centre, given `project` (board-frame metres → px).
/// Subtract it from measured centroids to get the images of the centres.
pub fn perspective_bias(
    board: &CircleBoard,
    project: &dyn Fn(Point2<f64>) -> Option<Point2<f64>>,
) -> Vec<Vector2<f64>> {
    const SIDES: usize = 90;
    let r = board.diameter_mm() / 2000.0;
    board
        .object_points_m()
        .iter()
        .map(|c| {
            let centre = Point2::new(c.x, c.y);
            let Some(image_centre) = project(centre) else {
                return Vector2::zeros();
            };
            let outline: Option<Vec<Point2<f64>>> = (0..SIDES)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / SIDES as f64;
                    project(Point2::new(c.x + r * t.cos(), c.y + r * t.sin()))
                })
                .collect();
            match outline.and_then(|o| polygon_centroid(&o)) {
                Some(centroid) => centroid - image_centre,
                None => Vector2::zeros(),
            }
        })
        .collect()
}

/// The area centroid of a simple polygon, or `None` when degenerate.
fn polygon_centroid(points: &[Point2<f64>]) -> Option<Point2<f64>> {
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    let o = points[0];
    for k in 0..points.len() {
        let p = points[k] - o;
        let q = points[(k + 1) % points.len()] - o;
        let cross = p.x * q.y - q.x * p.y;
        a += cross;
        cx += (p.x + q.x) * cross;
        cy += (p.y + q.y) * cross;
    }
    if a.abs() < 1e-12 {
        return None;
    }
    Some(Point2::new(o.x + cx / (3.0 * a), o.y + cy / (3.0 * a)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_centroid() {
        let sq = [
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 2.0),
            Point2::new(0.0, 2.0),
        ];
        let c = polygon_centroid(&sq).unwrap();
        assert!((c.x - 1.0).abs() < 1e-12 && (c.y - 1.0).abs() < 1e-12);
    }

    #[test]
    fn no_bias_without_perspective() {
        let board = CircleBoard::new(4, 11, 30.0, 15.0, 10.0, false).unwrap();
        let bias = perspective_bias(&board, &|p| Some(Point2::new(3000.0 * p.x, 3000.0 * p.y)));
        assert!(bias.iter().all(|b| b.norm() < 1e-9));
    }
}

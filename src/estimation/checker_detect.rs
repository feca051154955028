//! Finding a checkerboard in an image: saddle points → lattice → sub-pixel inner corners in
//! OpenCV's order.
//!
//! 1. **Saddles.** The image is smoothed (Gaussian, σ = 1.5 px, then 3 px if the board is not
//!    found) and its Hessian computed; an inner corner, where two black and two white squares
//!    meet, is a saddle: det H < 0. Local maxima of −det H (7 × 7 neighbourhood, above 2 % of
//!    the image's strongest) are candidates, kept when a ring around them reads as an
//!    X-junction: exactly four light/dark changes and opposite sides alike.
//! 2. **Lattice.** From a seed whose four nearest candidates form two opposite pairs, the
//!    square lattice grows breadth-first, each corner predicting its neighbours from its own
//!    lattice vectors (local, so perspective and distortion are followed) and taking the
//!    nearest candidate within 30 % of a step. Clutter beside the board (a tape line, the
//!    ridges of a heated bed) can carry the lattice past the board's edge, and a weak corner
//!    can be missing from it: of the lattice's windows of the board's size, (cols − 1) ×
//!    (rows − 1) inner corners, the one with the fewest missing corners (at most a tenth),
//!    then the strongest mean saddle, is taken, and each missing corner is predicted from its
//!    lattice neighbours, refined as in step 4 and kept only if it reads as an X-junction
//!    there. At most the 4·n + 200 strongest candidates (n inner corners), 40 seeds and
//!    lattices of 3·n corners are tried, so the search stays short on clutter.
//! 3. **Order** ([`crate::designs::board::checker`]): of the window's labelings, the one seen
//!    from the front (+x turned to +y clockwise on the image) whose squares have the printed
//!    colours (square (col j + 1, row i + 1), between corners (i, j) and (i + 1, j + 1), black
//!    when i + j is odd): `findChessboardCornersSB`'s order.
//! 4. **Sub-pixel** (as OpenCV's `cornerSubPix`, Förstner's operator): each corner q is moved
//!    to the least-squares point where every gradient g(x) in a Gaussian-weighted window is
//!    orthogonal to x − q, solved iteratively until it moves less than 0.001 px.
//!
//! **Thermal frames.** A heated board seen by an LWIR camera has a hot centre and soft,
//! low-contrast squares (a few hundredths of the frame's 16-bit range; see the real frames of
//! `realdata/vimslab_thermal_checkerboard`, which OpenCV reads only after a manual high-pass).
//! When the image as given yields no board, the same steps run again on its local contrast,
//! (I − G₁₅ ∗ I) / √(G₁₅ ∗ (I − G₁₅ ∗ I)²), G₁₅ a Gaussian of σ = 15 px, about half a square
//! of those frames: the uneven heating is taken out and every region stretched to its own
//! range, so no manual preprocessing is needed, and the polarity (white- or black-hot) is the
//! order rule's to settle.

use crate::designs::board::Checkerboard;
use crate::model::image::{GrayRef, gaussian_blur};
use nalgebra::{Matrix2, Point2, Vector2};
use std::collections::{HashMap, VecDeque};

/// The checkerboard found in an image.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckerDetection {
    /// The inner corners (px, OpenCV's convention) in OpenCV's order, index
    /// i·(cols − 1) + j.
    pub corners: Vec<Point2<f64>>,
}

/// A float image.
struct Plane {
    width: usize,
    height: usize,
    data: Vec<f32>,
}

impl Plane {
    fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }
    /// Bilinear sample, clamped to the image.
    fn sample(&self, x: f64, y: f64) -> f64 {
        let x = x.clamp(0.0, (self.width - 1) as f64);
        let y = y.clamp(0.0, (self.height - 1) as f64);
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = (x - x0 as f64, y - y0 as f64);
        let a = f64::from(self.at(x0, y0)) * (1.0 - fx) + f64::from(self.at(x1, y0)) * fx;
        let b = f64::from(self.at(x0, y1)) * (1.0 - fx) + f64::from(self.at(x1, y1)) * fx;
        a * (1.0 - fy) + b * fy
    }
}

/// Gaussian blur of standard deviation `sigma` (px), kernel radius ⌈3σ⌉, edges replicated.
fn gaussian(image: &Plane, sigma: f64) -> Plane {
    let mut data = image.data.clone();
    gaussian_blur(&mut data, image.width, image.height, sigma, 3.0);
    Plane {
        width: image.width,
        height: image.height,
        data,
    }
}

/// The mean of each `f` × `f` block (the last ones partial), a plane ⌈w / f⌉ × ⌈h / f⌉.
fn shrink(image: &Plane, f: usize) -> Plane {
    let (w, h) = (image.width.div_ceil(f), image.height.div_ceil(f));
    let mut sum = vec![0f32; w * h];
    let mut count = vec![0f32; w * h];
    for y in 0..image.height {
        for x in 0..image.width {
            sum[(y / f) * w + x / f] += image.at(x, y);
            count[(y / f) * w + x / f] += 1.0;
        }
    }
    Plane {
        width: w,
        height: h,
        data: sum.iter().zip(&count).map(|(s, c)| s / c).collect(),
    }
}

/// A candidate inner corner.
#[derive(Debug, Clone, Copy)]
struct Saddle {
    at: Point2<f64>,
    strength: f32,
}

/// Saddle candidates of the smoothed image.
fn saddles(smooth: &Plane, sigma: f64) -> Vec<Saddle> {
    let (w, h) = (smooth.width, smooth.height);
    let mut response = vec![0f32; w * h];
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let c = smooth.at(x, y);
            let xx = smooth.at(x + 1, y) - 2.0 * c + smooth.at(x - 1, y);
            let yy = smooth.at(x, y + 1) - 2.0 * c + smooth.at(x, y - 1);
            let xy = (smooth.at(x + 1, y + 1) - smooth.at(x - 1, y + 1) - smooth.at(x + 1, y - 1)
                + smooth.at(x - 1, y - 1))
                / 4.0;
            response[y * w + x] = (xy * xy - xx * yy).max(0.0);
        }
    }
    let strongest = response.iter().copied().fold(0f32, f32::max);
    if strongest <= 0.0 {
        return Vec::new();
    }
    let floor = 0.02 * strongest;
    let ring = ring(sigma);
    let margin = (ring.ceil() as usize + 1).max(3);
    let mut out = Vec::new();
    for y in margin..h.saturating_sub(margin) {
        for x in margin..w.saturating_sub(margin) {
            let r = response[y * w + x];
            if r < floor {
                continue;
            }
            let mut is_max = true;
            'n: for dy in -3isize..=3 {
                for dx in -3isize..=3 {
                    let (nx, ny) = ((x as isize + dx) as usize, (y as isize + dy) as usize);
                    if nx >= w || ny >= h || (dx, dy) == (0, 0) {
                        continue;
                    }
                    let q = response[ny * w + nx];
                    // Ties go to the first in raster order.
                    if q > r || (q == r && (dy, dx) < (0, 0)) {
                        is_max = false;
                        break 'n;
                    }
                }
            }
            if is_max && is_x_junction(smooth, x as f64, y as f64, ring) {
                out.push(Saddle {
                    at: Point2::new(x as f64, y as f64),
                    strength: r,
                });
            }
        }
    }
    out
}

/// Whether a ring of radius `r` around (x, y) reads as two dark and two light sectors, the
/// opposite sides alike.
fn is_x_junction(smooth: &Plane, x: f64, y: f64, r: f64) -> bool {
    const N: usize = 32;
    let values: Vec<f64> = (0..N)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / N as f64;
            smooth.sample(x + r * a.cos(), y + r * a.sin())
        })
        .collect();
    let (lo, hi) = values
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if hi - lo < 10.0 {
        return false;
    }
    let mid = (lo + hi) / 2.0;
    let dark: Vec<bool> = values.iter().map(|&v| v < mid).collect();
    let changes = (0..N).filter(|&k| dark[k] != dark[(k + 1) % N]).count();
    let alike = (0..N / 2).filter(|&k| dark[k] == dark[k + N / 2]).count();
    changes == 4 && alike * 10 >= N / 2 * 8
}

/// Labelled lattice: (a, b) lattice coordinates → candidate index.
type Lattice = HashMap<(i32, i32), usize>;

/// Grows the lattice from `seed`; `None` when the seed's neighbourhood is not a lattice or
/// the lattice grows beyond `limit` corners.
fn grow(points: &[Point2<f64>], seed: usize, limit: usize) -> Option<Lattice> {
    let p = points[seed];
    let mut near: Vec<(f64, usize)> = points
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != seed)
        .map(|(i, q)| ((q - p).norm(), i))
        .collect();
    if near.len() < 4 {
        return None;
    }
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    let four: Vec<Vector2<f64>> = near[..4].iter().map(|&(_, i)| points[i] - p).collect();
    if near[3].0 > 1.6 * near[0].0 {
        return None;
    }
    // Two opposite pairs.
    let u = four[0];
    let opposite = (1..4).min_by(|&a, &b| (four[a] + u).norm().total_cmp(&(four[b] + u).norm()))?;
    if (four[opposite] + u).norm() > 0.3 * u.norm() {
        return None;
    }
    let rest: Vec<usize> = (1..4).filter(|&k| k != opposite).collect();
    let v = four[rest[0]];
    if (four[rest[1]] + v).norm() > 0.3 * v.norm() {
        return None;
    }
    let sin = (u.x * v.y - u.y * v.x).abs() / (u.norm() * v.norm());
    if sin < 0.5 {
        return None;
    }
    let mut lattice: Lattice = HashMap::new();
    let mut taken: HashMap<usize, (i32, i32)> = HashMap::new();
    let mut vectors: HashMap<(i32, i32), (Vector2<f64>, Vector2<f64>)> = HashMap::new();
    lattice.insert((0, 0), seed);
    taken.insert(seed, (0, 0));
    vectors.insert((0, 0), (u, v));
    let mut queue = VecDeque::from([(0, 0)]);
    while let Some((a, b)) = queue.pop_front() {
        let here = points[lattice[&(a, b)]];
        let (u, v) = vectors[&(a, b)];
        for (da, db, step) in [(1, 0, u), (-1, 0, -u), (0, 1, v), (0, -1, -v)] {
            let key = (a + da, b + db);
            if lattice.contains_key(&key) {
                continue;
            }
            let predicted = here + step;
            let reach = 0.3 * step.norm();
            let best = points
                .iter()
                .enumerate()
                .map(|(i, q)| ((q - predicted).norm(), i))
                .filter(|&(d, _)| d < reach)
                .min_by(|x, y| x.0.total_cmp(&y.0));
            let Some((_, i)) = best else { continue };
            if taken.contains_key(&i) {
                continue;
            }
            let q = points[i];
            let found = q - here;
            let (nu, nv) = if da != 0 {
                (found * f64::from(da), v)
            } else {
                (u, found * f64::from(db))
            };
            lattice.insert(key, i);
            if lattice.len() > limit {
                return None;
            }
            taken.insert(i, key);
            vectors.insert(key, (nu, nv));
            queue.push_back(key);
        }
    }
    Some(lattice)
}

/// The lattice, if it is exactly the board's inner corners, in OpenCV's order (indices into
/// `points`), by the orientation rule of the module doc.
fn order(
    lattice: &Lattice,
    points: &[Point2<f64>],
    board: &Checkerboard,
    image: &Plane,
) -> Option<Vec<usize>> {
    let (iw, ih) = board.inner();
    if lattice.len() != iw * ih {
        return None;
    }
    let (amin, amax) = lattice.keys().fold((i32::MAX, i32::MIN), |(lo, hi), k| {
        (lo.min(k.0), hi.max(k.0))
    });
    let (bmin, bmax) = lattice.keys().fold((i32::MAX, i32::MIN), |(lo, hi), k| {
        (lo.min(k.1), hi.max(k.1))
    });
    let (na, nb) = ((amax - amin + 1) as usize, (bmax - bmin + 1) as usize);
    let mut best: Option<(f64, Vec<usize>)> = None;
    // A labeling maps (row i, column j) to lattice (a, b): columns along a or along b, each
    // axis either way.
    for columns_along_a in [true, false] {
        let (ncol, nrow) = if columns_along_a { (na, nb) } else { (nb, na) };
        if (ncol, nrow) != (iw, ih) {
            continue;
        }
        for flip_col in [false, true] {
            for flip_row in [false, true] {
                let at = |i: usize, j: usize| -> Option<usize> {
                    let j = if flip_col { iw - 1 - j } else { j } as i32;
                    let i = if flip_row { ih - 1 - i } else { i } as i32;
                    let key = if columns_along_a {
                        (amin + j, bmin + i)
                    } else {
                        (amin + i, bmin + j)
                    };
                    lattice.get(&key).copied()
                };
                let mut idx = Vec::with_capacity(iw * ih);
                for i in 0..ih {
                    for j in 0..iw {
                        idx.push(at(i, j)?);
                    }
                }
                let p = |i: usize, j: usize| points[idx[i * iw + j]];
                // Seen from the front: +x turned to +y clockwise on the image (y down).
                let dx = p(0, iw - 1) - p(0, 0);
                let dy = p(ih - 1, 0) - p(0, 0);
                if dx.x * dy.y - dx.y * dy.x <= 0.0 {
                    continue;
                }
                // The printed colours: the squares predicted black darker than the white ones.
                let (mut black, mut white) = (0.0, 0.0);
                for i in 0..ih - 1 {
                    for j in 0..iw - 1 {
                        let c = (p(i, j).coords
                            + p(i, j + 1).coords
                            + p(i + 1, j).coords
                            + p(i + 1, j + 1).coords)
                            / 4.0;
                        let v = image.sample(c.x, c.y);
                        if !(i + j).is_multiple_of(2) {
                            black += v;
                        } else {
                            white += v;
                        }
                    }
                }
                let score = white - black;
                if best.as_ref().is_none_or(|(s, _)| score > *s) {
                    best = Some((score, idx));
                }
            }
        }
    }
    best.filter(|(s, _)| *s > 0.0).map(|(_, idx)| idx)
}

/// Förstner / `cornerSubPix` refinement of one corner with a Gaussian window of half-size
/// `half` px.
fn refine(image: &Plane, start: Point2<f64>, half: f64) -> Point2<f64> {
    let (w, h) = (image.width as isize, image.height as isize);
    let mut q = start;
    let sigma = half / 2.0;
    let r = half.ceil() as isize;
    for _ in 0..30 {
        let (cx, cy) = (q.x.round() as isize, q.y.round() as isize);
        let mut a = Matrix2::zeros();
        let mut b = Vector2::zeros();
        for y in (cy - r).max(1)..=(cy + r).min(h - 2) {
            for x in (cx - r).max(1)..=(cx + r).min(w - 2) {
                let (xu, yu) = (x as usize, y as usize);
                let gx = f64::from(image.at(xu + 1, yu) - image.at(xu - 1, yu)) / 2.0;
                let gy = f64::from(image.at(xu, yu + 1) - image.at(xu, yu - 1)) / 2.0;
                let d2 = (x as f64 - q.x).powi(2) + (y as f64 - q.y).powi(2);
                if d2 > half * half {
                    continue;
                }
                let wgt = (-d2 / (2.0 * sigma * sigma)).exp();
                let g = Vector2::new(gx, gy);
                let gg = g * g.transpose() * wgt;
                a += gg;
                b += gg * Vector2::new(x as f64, y as f64);
            }
        }
        let Some(inv) = a.try_inverse() else { break };
        let next = inv * b;
        let moved = (next - q.coords).norm();
        if !next.x.is_finite() || (next - start.coords).norm() > half {
            return start;
        }
        q = Point2::from(next);
        if moved < 1e-3 {
            break;
        }
    }
    q
}

/// The ring radius (px) of the X-junction test at smoothing `sigma`.
fn ring(sigma: f64) -> f64 {
    2.5 * sigma + 2.0
}

/// The window of the board's size, (cols − 1) × (rows − 1) either way round, in `lattice`
/// with the fewest missing corners (at most a tenth of them), then the strongest mean saddle:
/// its corners keyed from (0, 0), and the keys it misses.
fn window(
    lattice: &Lattice,
    strength: &[f32],
    board: &Checkerboard,
) -> Option<(Lattice, Vec<(i32, i32)>)> {
    let (iw, ih) = board.inner();
    let n = iw * ih;
    let (amin, amax) = lattice.keys().fold((i32::MAX, i32::MIN), |(lo, hi), k| {
        (lo.min(k.0), hi.max(k.0))
    });
    let (bmin, bmax) = lattice.keys().fold((i32::MAX, i32::MIN), |(lo, hi), k| {
        (lo.min(k.1), hi.max(k.1))
    });
    let mut best: Option<(usize, f64, i32, i32, i32, i32)> = None;
    for (wa, wb) in [(iw as i32, ih as i32), (ih as i32, iw as i32)] {
        for a0 in amin..=amax - wa + 1 {
            for b0 in bmin..=bmax - wb + 1 {
                let present: Vec<usize> = (a0..a0 + wa)
                    .flat_map(|a| (b0..b0 + wb).map(move |b| (a, b)))
                    .filter_map(|k| lattice.get(&k).copied())
                    .collect();
                let missing = n - present.len();
                if missing * 10 > n {
                    continue;
                }
                let mean = present.iter().map(|&i| f64::from(strength[i])).sum::<f64>()
                    / present.len() as f64;
                if best
                    .as_ref()
                    .is_none_or(|b| missing < b.0 || (missing == b.0 && mean > b.1))
                {
                    best = Some((missing, mean, a0, b0, wa, wb));
                }
            }
        }
    }
    let (_, _, a0, b0, wa, wb) = best?;
    let mut sub = Lattice::new();
    let mut missing = Vec::new();
    for a in 0..wa {
        for b in 0..wb {
            match lattice.get(&(a0 + a, b0 + b)) {
                Some(&i) => {
                    sub.insert((a, b), i);
                }
                None => missing.push((a, b)),
            }
        }
    }
    Some((sub, missing))
}

/// Fills the window's missing corners: each predicted from its lattice neighbours (a line
/// of two continued, or a parallelogram completed), refined, and kept only if it stays
/// within 30 % of a step of the prediction and reads as an X-junction there. `None` when one
/// cannot be filled. New corners are appended to `points`.
fn fill(
    sub: &mut Lattice,
    mut missing: Vec<(i32, i32)>,
    points: &mut Vec<Point2<f64>>,
    fine: &Plane,
    smooth: &Plane,
    sigma: f64,
) -> Option<()> {
    while !missing.is_empty() {
        let before = missing.len();
        let mut still = Vec::new();
        for (a, b) in missing {
            let at = |da: i32, db: i32| sub.get(&(a + da, b + db)).map(|&i| points[i]);
            let mut predictions = Vec::new();
            let mut steps = Vec::new();
            for (da, db) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                if let (Some(p1), Some(p2)) = (at(da, db), at(2 * da, 2 * db)) {
                    predictions.push(p1 + (p1 - p2));
                    steps.push((p1 - p2).norm());
                }
            }
            for (da, db) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
                if let (Some(pa), Some(pb), Some(pd)) = (at(da, 0), at(0, db), at(da, db)) {
                    predictions.push(pa + (pb - pd));
                    steps.push((pa - pd).norm().min((pb - pd).norm()));
                }
            }
            if predictions.is_empty() {
                still.push((a, b));
                continue;
            }
            let k = predictions.len() as f64;
            let predicted = Point2::from(
                predictions
                    .iter()
                    .fold(Vector2::zeros(), |acc, p| acc + p.coords)
                    / k,
            );
            let step = steps.iter().sum::<f64>() / k;
            let refined = refine(fine, predicted, (0.45 * step).clamp(2.0, 15.0));
            if (refined - predicted).norm() > 0.3 * step
                || !is_x_junction(smooth, refined.x, refined.y, ring(sigma))
            {
                return None;
            }
            sub.insert((a, b), points.len());
            points.push(refined);
        }
        if still.len() == before {
            return None;
        }
        missing = still;
    }
    Some(())
}

/// The local contrast of `plane`: (I − G ∗ I) / √(G ∗ (I − G ∗ I)²), G a Gaussian of
/// standard deviation `sigma` px, scaled to 60 grey levels per local standard deviation
/// around 128 (the detector's contrast floors are in 8-bit levels). The two smooth fields
/// G ∗ I and G ∗ (I − G ∗ I)² are computed on 4 × 4 block means with σ / 4 and read back
/// bilinearly: the blocks add (4² − 1) / 12 px² of variance to σ² = 225 px², and the
/// blur costs a sixty-fourth.
fn local_contrast(plane: &Plane, sigma: f64) -> Plane {
    const F: usize = 4;
    let up = |small: &Plane, x: usize, y: usize| {
        let s = |v: usize| (v as f64 + 0.5) / F as f64 - 0.5;
        small.sample(s(x), s(y)) as f32
    };
    let mean = gaussian(&shrink(plane, F), sigma / F as f64);
    let (w, h) = (plane.width, plane.height);
    let detail: Vec<f32> = (0..w * h)
        .map(|i| plane.data[i] - up(&mean, i % w, i / w))
        .collect();
    let squares = Plane {
        width: w,
        height: h,
        data: detail.iter().map(|d| d * d).collect(),
    };
    let energy = gaussian(&shrink(&squares, F), sigma / F as f64);
    Plane {
        width: w,
        height: h,
        // 0.2 grey levels keep a flat region (no detail at all) at 128 instead of 0 / 0.
        data: detail
            .iter()
            .enumerate()
            .map(|(i, d)| 128.0 + 60.0 * d / (up(&energy, i % w, i / w).max(0.0).sqrt() + 0.2))
            .collect(),
    }
}

/// Sub-pixel saddle points (step 4 of the module doc, on the image blurred by σ = 0.7 px as
/// the checkerboard's corners are): each `(start, half)` refined by the `cornerSubPix`-style
/// iteration in a Gaussian window of half-size `half` px (returned unmoved when the
/// iteration leaves the window). The ChArUco detector refines its corners with it.
pub fn refine_saddles<'a>(
    image: impl Into<GrayRef<'a>>,
    starts: &[(Point2<f64>, f64)],
) -> Vec<Point2<f64>> {
    let image = image.into();
    if starts.is_empty() || image.width < 3 || image.height < 3 {
        return starts.iter().map(|(p, _)| *p).collect();
    }
    let plane = Plane {
        width: image.width as usize,
        height: image.height as usize,
        data: image.data.iter().map(|&v| f32::from(v)).collect(),
    };
    let fine = gaussian(&plane, 0.7);
    starts
        .iter()
        .map(|&(p, half)| refine(&fine, p, half))
        .collect()
}

/// Finds the checkerboard's inner corners in `image`, or `None` unless every one is seen:
/// in the image as given, then (thermal frames, see the module doc) in its local contrast.
pub fn detect_checkerboard<'a>(
    image: impl Into<GrayRef<'a>>,
    board: &Checkerboard,
) -> Option<CheckerDetection> {
    let image = image.into();
    if image.width < 16 || image.height < 16 {
        return None;
    }
    let plane = Plane {
        width: image.width as usize,
        height: image.height as usize,
        data: image.data.iter().map(|&v| f32::from(v)).collect(),
    };
    find(&plane, board).or_else(|| find(&local_contrast(&plane, 15.0), board))
}

/// Steps 1–4 of the module doc on one plane.
fn find(plane: &Plane, board: &Checkerboard) -> Option<CheckerDetection> {
    // The refinement's plane, made once a lattice needs it.
    let mut fine: Option<Plane> = None;
    for sigma in [1.5, 3.0] {
        let smooth = gaussian(plane, sigma);
        let mut candidates = saddles(&smooth, sigma);
        candidates.sort_by(|a, b| b.strength.total_cmp(&a.strength));
        // The board's corners are among the strongest saddles; a bound keeps the lattice
        // search (quadratic in the candidates) short on cluttered or noisy images.
        candidates.truncate(4 * board.count() + 200);
        let points: Vec<Point2<f64>> = candidates.iter().map(|s| s.at).collect();
        let strength: Vec<f32> = candidates.iter().map(|s| s.strength).collect();
        for seed in 0..points.len().min(40) {
            let Some(lattice) = grow(&points, seed, 3 * board.count()) else {
                continue;
            };
            let Some((mut sub, missing)) = window(&lattice, &strength, board) else {
                continue;
            };
            let fine = fine.get_or_insert_with(|| gaussian(plane, 0.7));
            let mut points = points.clone();
            if fill(&mut sub, missing, &mut points, fine, &smooth, sigma).is_none() {
                continue;
            }
            let Some(idx) = order(&sub, &points, board, &smooth) else {
                continue;
            };
            let (iw, _) = board.inner();
            let corners = idx
                .iter()
                .enumerate()
                .map(|(k, &n)| {
                    // Half the distance to the nearest neighbour in the board, at most 15 px.
                    let p = points[n];
                    let neighbour = [k.wrapping_sub(1), k + 1, k.wrapping_sub(iw), k + iw]
                        .into_iter()
                        .filter(|&m| m < idx.len())
                        .map(|m| (points[idx[m]] - p).norm())
                        .fold(f64::MAX, f64::min);
                    refine(fine, p, (0.45 * neighbour).clamp(2.0, 15.0))
                })
                .collect();
            return Some(CheckerDetection { corners });
        }
    }
    None
}

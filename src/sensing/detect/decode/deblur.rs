//! Reading a small, blurred marker: every code of the dictionary fitted to its cells through a
//! blur model.
//!
//! Where a cell is only 2–4 px wide and the lens blurs by a σ of 1–2 px, a cell's own samples
//! carry more of its neighbours' light than its own: a light cell between dark ones reads half
//! way, a checker of cells nearly flat, and one threshold over the cell means misreads them. The
//! blur is linear, though, and the marker's layout is known around its data: the border cells
//! are dark, a ring of quiet zone outside is light. So every sampled cell (border, data and the
//! ring) is modelled as the dark level plus the light amplitude of each cell around it weighted
//! by the share of that cell a Gaussian blur carries to it (a box cell through a Gaussian, one
//! factor per axis).
//!
//! The blur σ is not known. A free fit (the data cells at any level, a small ridge pulling each
//! towards the middle) at a middling blur shortlists the codes of the dictionary, in each of
//! their four turns, by a quick score; the shortlist's best code picks σ from a ladder by its
//! own fit; at that σ the free fit's residual is the noise every code's fit is measured against,
//! and each shortlisted code is fitted with its cells fixed at dark or light (the dark level, the
//! light amplitude and the ring's four corners free: an AprilGrid has its corner squares there).
//! The closest is the reading when
//! - its residual is within what the noise allows of the free fit's (a pattern that is no code
//!   of the dictionary fits no code well), and
//! - every other code's residual is larger by a wide margin, in units of the noise (the
//!   likelihood ratio of the best against the runner-up).
//!
//! This is maximum-likelihood decoding of a linear blur channel: the whole pattern is weighed at
//! once, so a code 11 bits from every other is told apart even where single cells are not.

use crate::model::image::GrayRef;
use nalgebra::{DMatrix, DVector, Point2, SMatrix, SVector};

use super::{CellSamples, mean_side, square_to_quad};
use crate::sensing::detect::stats::mean;

/// The blur σ ladder tried, in pixels of the image.
const SIGMAS_PX: [f64; 9] = [0.0, 0.4, 0.8, 1.2, 1.6, 2.0, 2.4, 2.8, 3.2];

/// The blur of the free fit that shortlists the codes (the shortlist's best code then picks σ
/// from [`SIGMAS_PX`] by its own fit). A ladder of five free fits from 0 to 3 px gave the same
/// detections on the bench.
const FREE_SIGMA_PX: f64 = 1.0;

/// The least standard deviation of the data cells' readings, as a share of the frame's
/// contrast, for a grid to be read (see [`Grid::spread`]).
const MIN_DATA_SPREAD: f64 = 0.15;

/// The ridge pulling each free amplitude towards half the light amplitude (in the units of
/// one observation).
const RIDGE: f64 = 0.02;

/// The standard normal distribution function.
fn phi(x: f64) -> f64 {
    0.5 * (1.0 + erf(x / std::f64::consts::SQRT_2))
}

/// The error function (Abramowitz and Stegun 7.1.26, |error| < 1.5e-7).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let y = 1.0
        - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t
            + 0.254_829_592)
            * t
            * (-x * x).exp();
    if x >= 0.0 { y } else { -y }
}

/// The share of a cell `d` cells away (d = −2..=2) that a blur of σ `sigma` cells carries to a
/// cell's reading (the mean of its samples at −¼, 0 and ¼ of a cell from its middle).
fn shares(sigma: f64) -> [f64; 5] {
    let mut w = [0.0; 5];
    for (k, w) in w.iter_mut().enumerate() {
        let d = k as f64 - 2.0;
        *w = [-0.25, 0.0, 0.25]
            .iter()
            .map(|t| phi((d + 0.5 - t) / sigma) - phi((d - 0.5 - t) / sigma))
            .sum::<f64>()
            / 3.0;
    }
    w
}

/// One sampled cell's equation: its reading = dark + light amplitude × (`light` + the shares
/// of the light data cells) + the ring corners' amplitudes × `corners`.
struct Row {
    /// The reading (gray levels).
    y: f64,
    /// The share of the quiet zone (known light) in it.
    light: f64,
    /// The data cells (row-major index) whose light reaches it, with their shares: the first
    /// `count` of 25.
    data: [(usize, f64); 25],
    /// How many of `data` are set.
    count: usize,
    /// The shares of the ring's four corners (top-left, top-right, bottom-left, bottom-right).
    corners: [f64; 4],
}

/// A candidate's cells sampled: the grid of `n` = bits + 2 × border cells with one ring outside.
struct Grid {
    bits: usize,
    border: usize,
    /// The mean cell size (px).
    cell_px: f64,
    /// Readings of the (n + 2)² cells, row-major from (−1, −1).
    readings: Vec<f64>,
}

impl Grid {
    fn sample(
        image: GrayRef<'_>,
        corners: &[Point2<f64>; 4],
        bits: usize,
        border: usize,
    ) -> Option<Grid> {
        let h = square_to_quad(corners)?;
        let n = bits + 2 * border;
        // The 3 × 3 samples over the middle half of each cell; a grid with one leaving the
        // image is not read.
        let samples = CellSamples::new(&h, n);
        let side = mean_side(corners);
        let mut grid = Grid {
            bits,
            border,
            cell_px: side / n as f64,
            readings: vec![0.0; (n + 2) * (n + 2)],
        };
        // The ring and the border's outer ring first: most clutter fails the frame there,
        // before the rest of its cells are sampled.
        let nn = n as i64;
        let frame = |r: i64, c: i64| r <= 0 || c <= 0 || r >= nn - 1 || c >= nn - 1;
        for first in [true, false] {
            for r in -1..=nn {
                for c in -1..=nn {
                    if frame(r, c) == first {
                        grid.readings[((r + 1) * (nn + 2) + c + 1) as usize] =
                            samples.mean_within(image, r, c)?;
                    }
                }
            }
            if first && !grid.framed() {
                return None;
            }
        }
        grid.spread().then_some(grid)
    }

    /// Whether the grid looks like a marker's frame: every cell of the border's outer ring
    /// darker than midway between that ring's mean and the quiet zone's (the ring outside, its
    /// corners left out), the quiet zone lighter. Blur spares the outer ring most (it has the
    /// dark border on one side and the light quiet zone on the other, whatever the data), so a
    /// blurred marker passes where most clutter does not; [`Grid::spread`] then asks for a code
    /// inside.
    fn framed(&self) -> bool {
        let (outer, dark, light) = self.frame();
        let mid = 0.5 * (dark + light);
        light - dark > 0.0 && outer.iter().all(|&v| v < mid)
    }

    /// The readings of the border's outer ring, their mean and the quiet zone's (the ring
    /// outside, its corners left out).
    fn frame(&self) -> (Vec<f64>, f64, f64) {
        let n = (self.bits + 2 * self.border) as i64;
        let at = |r: i64, c: i64| self.readings[((r + 1) * (n + 2) + c + 1) as usize];
        let (mut outer, mut ring) = (Vec::new(), Vec::new());
        for k in 0..n {
            outer.extend([at(0, k), at(n - 1, k)]);
            if k > 0 && k < n - 1 {
                outer.extend([at(k, 0), at(k, n - 1)]);
            }
            ring.extend([at(-1, k), at(n, k), at(k, -1), at(k, n)]);
        }
        let (dark, light) = (mean(&outer), mean(&ring));
        (outer, dark, light)
    }

    /// Whether the data cells' readings spread by at least [`MIN_DATA_SPREAD`] of the frame's
    /// contrast.
    fn spread(&self) -> bool {
        let n = (self.bits + 2 * self.border) as i64;
        let at = |r: i64, c: i64| self.readings[((r + 1) * (n + 2) + c + 1) as usize];
        // The data cells' spread: a blurred code still varies (on the bench's AprilGrids
        // through a blur of 0.75 cells, a standard deviation of 0.27-0.55 of the frame's
        // contrast), a dark blob with noise does not (0.02-0.14 there).
        let b = self.border as i64;
        let inside: Vec<f64> = (b..n - b)
            .flat_map(|r| (b..n - b).map(move |c| (r, c)))
            .map(|(r, c)| at(r, c))
            .collect();
        let m = mean(&inside);
        let spread =
            (inside.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / inside.len() as f64).sqrt();
        let (_, dark, light) = self.frame();
        spread >= MIN_DATA_SPREAD * (light - dark)
    }

    /// The blur σ in cells of a σ of `sigma_px` pixels (with the bilinear sampling's own
    /// spread, a variance of 1/6 px²).
    fn sigma_cells(&self, sigma_px: f64) -> f64 {
        ((sigma_px * sigma_px + 1.0 / 6.0) / (self.cell_px * self.cell_px)).sqrt()
    }

    /// The equations of every sampled cell but the ring's corners, at a blur of `sigma_px`.
    fn rows(&self, sigma_px: f64) -> Equations {
        let n = (self.bits + 2 * self.border) as i64;
        let b = self.border as i64;
        let w = shares(self.sigma_cells(sigma_px));
        let is_corner = |r: i64, c: i64| (r == -1 || r == n) && (c == -1 || c == n);
        let mut rows = Vec::with_capacity(self.readings.len());
        for r in -1..=n {
            for c in -1..=n {
                if is_corner(r, c) {
                    continue;
                }
                let mut row = Row {
                    y: self.readings[((r + 1) * (n + 2) + c + 1) as usize],
                    light: 0.0,
                    data: [(0, 0.0); 25],
                    count: 0,
                    corners: [0.0; 4],
                };
                for dr in -2..=2i64 {
                    for dc in -2..=2i64 {
                        let share = w[(dr + 2) as usize] * w[(dc + 2) as usize];
                        let (rr, cc) = (r + dr, c + dc);
                        if is_corner(rr, cc) {
                            row.corners[usize::from(rr == n) * 2 + usize::from(cc == n)] += share;
                        } else if rr < 0 || cc < 0 || rr >= n || cc >= n {
                            row.light += share;
                        } else if rr >= b && cc >= b && rr < n - b && cc < n - b {
                            let j = (rr - b) as usize * self.bits + (cc - b) as usize;
                            row.data[row.count] = (j, share);
                            row.count += 1;
                        }
                    }
                }
                rows.push(row);
            }
        }
        Equations::new(rows, sigma_px)
    }
}

/// The sampled cells' equations at one blur, with the sums over them that no code changes
/// (the dark level's and the ring corners' columns and the readings), so that a code's fit
/// ([`fit_code`]) sums only the light amplitude's column, which the code sets.
struct Equations {
    /// The blur σ (px) they are written for.
    sigma_px: f64,
    rows: Vec<Row>,
    /// Σ 1 (the number of rows), Σ cₖ, Σ cₖ cₗ over the ring corners' shares cₖ.
    count: f64,
    corners: [f64; 4],
    corners_corners: [[f64; 4]; 4],
    /// Σ y, Σ cₖ y, Σ y² over the readings y.
    y: f64,
    corners_y: [f64; 4],
    yy: f64,
}

impl Equations {
    /// The constant sums, each accumulated row by row in order (as a fit summing every
    /// product row by row would: the same floating-point result).
    fn new(rows: Vec<Row>, sigma_px: f64) -> Equations {
        let mut e = Equations {
            sigma_px,
            rows: Vec::new(),
            count: 0.0,
            corners: [0.0; 4],
            corners_corners: [[0.0; 4]; 4],
            y: 0.0,
            corners_y: [0.0; 4],
            yy: 0.0,
        };
        for row in &rows {
            let c = &row.corners;
            e.count += 1.0;
            e.y += row.y;
            e.yy += row.y * row.y;
            for k in 0..4 {
                e.corners[k] += c[k];
                e.corners_y[k] += c[k] * row.y;
                for l in 0..4 {
                    e.corners_corners[k][l] += c[k] * c[l];
                }
            }
        }
        e.rows = rows;
        e
    }
}

/// The free fit at one blur: its residual, its solution and its normal equations.
struct FreeFit {
    rss: f64,
    /// The dark level, the light amplitude, the data cells' amplitudes, the ring's corners.
    theta: DVector<f64>,
    /// AᵀA and Aᵀy (the ridge included in AᵀA).
    ata: DMatrix<f64>,
    aty: DVector<f64>,
}

/// The fit with the data cells free (each towards half the light amplitude by the ridge).
fn fit_free(rows: &[Row], data: usize) -> Option<FreeFit> {
    // Unknowns: the dark level, the light amplitude, the data cells, the ring's corners.
    let unknowns = 2 + data + 4;
    let mut ata = DMatrix::<f64>::zeros(unknowns, unknowns);
    let mut aty = DVector::<f64>::zeros(unknowns);
    let mut yy = 0.0;
    let mut entries: Vec<(usize, f64)> = Vec::with_capacity(40);
    for row in rows {
        entries.clear();
        entries.push((0, 1.0));
        entries.push((1, row.light));
        entries.extend(row.data[..row.count].iter().map(|&(j, s)| (2 + j, s)));
        entries.extend(
            row.corners
                .iter()
                .enumerate()
                .filter(|(_, s)| **s != 0.0)
                .map(|(k, &s)| (2 + data + k, s)),
        );
        for &(i, a) in &entries {
            aty[i] += a * row.y;
            for &(j, b) in &entries {
                ata[(i, j)] += a * b;
            }
        }
        yy += row.y * row.y;
    }
    for j in 2..unknowns {
        ata[(j, j)] += RIDGE;
        ata[(j, 1)] -= 0.5 * RIDGE;
        ata[(1, j)] -= 0.5 * RIDGE;
        ata[(1, 1)] += 0.25 * RIDGE;
    }
    let theta = ata.clone().cholesky()?.solve(&aty);
    let rss = (yy - 2.0 * theta.dot(&aty) + theta.dot(&(&ata * &theta))).max(0.0);
    Some(FreeFit {
        rss,
        theta,
        ata,
        aty,
    })
}

/// How many codes, the closest by the quick score, are fitted exactly.
const SHORTLIST: usize = 16;

/// The codes of `rotated` closest to the free fit, by a quick score: the residual with the
/// dark level, the light amplitude and the ring's corners held at the free fit's values,
/// C² xᵀQx − 2C gᵀx for the code's light cells x, where g comes from the free fit's normal
/// equations and Q = A_dᵀA_d is taken as separable, G ⊗ G with G the one-dimensional blur's
/// Gram matrix over the grid (exact but for the ring's four corner cells, left out of the
/// readings, whose shares of the data are ≤ w(2)²). With one code row's bits as a 6-bit
/// pattern, xᵀQx = Σ_ab G_ab · (x_aᵀ G x_b), so a table of pᵀGq over pairs of row patterns makes
/// each code's score a few dozen look-ups. The `SHORTLIST` best, by index.
fn shortlist(free: &FreeFit, grid: &Grid, sigma_px: f64, rotated: &[u64]) -> Vec<usize> {
    let bits = grid.bits;
    let data = bits * bits;
    let c = free.theta[1];
    let w = shares(grid.sigma_cells(sigma_px));
    let n = (bits + 2 * grid.border) as i64;
    let b = grid.border as i64;
    // G over the data positions: Σ over the grid's rows k (ring included) of w(k − a) w(k − b).
    let mut gram = vec![0.0; bits * bits];
    for i in 0..bits {
        for j in 0..bits {
            let (pi, pj) = (i as i64 + b, j as i64 + b);
            gram[i * bits + j] = (-1..=n)
                .map(|k| {
                    let (di, dj) = (k - pi, k - pj);
                    if di.abs() > 2 || dj.abs() > 2 {
                        0.0
                    } else {
                        w[(di + 2) as usize] * w[(dj + 2) as usize]
                    }
                })
                .sum();
        }
    }
    // pᵀGq over the row patterns (bit `bits − 1 − j` of a pattern = column j).
    let patterns = 1usize << bits;
    // Built pattern by pattern from the one without its lowest bit.
    let low = |p: usize| bits - 1 - p.trailing_zeros() as usize;
    let mut gq = vec![0.0; patterns * bits];
    for q in 1..patterns {
        let (j, rest) = (low(q), q & (q - 1));
        for i in 0..bits {
            gq[q * bits + i] = gq[rest * bits + i] + gram[i * bits + j];
        }
    }
    let mut table = vec![0.0; patterns * patterns];
    for p in 1..patterns {
        let (i, rest) = (low(p), p & (p - 1));
        for q in 0..patterns {
            table[p * patterns + q] = table[rest * patterns + q] + gq[q * bits + i];
        }
    }
    // The linear term per row pattern: −2C Σ g over its light cells.
    let nuisance = [0, 1, 2 + data, 3 + data, 4 + data, 5 + data];
    let g: Vec<f64> = (0..data)
        .map(|i| {
            free.aty[2 + i]
                - nuisance
                    .iter()
                    .map(|&q| free.ata[(2 + i, q)] * free.theta[q])
                    .sum::<f64>()
        })
        .collect();
    let mut linear = vec![0.0; bits * patterns];
    for r in 0..bits {
        for p in 1..patterns {
            let (j, rest) = (low(p), p & (p - 1));
            linear[r * patterns + p] = linear[r * patterns + rest] - 2.0 * c * g[r * bits + j];
        }
    }
    let mask = (patterns - 1) as u64;
    let mut scored: Vec<(f64, usize)> = Vec::with_capacity(rotated.len());
    let mut rows = [0usize; 8];
    for (index, &code) in rotated.iter().enumerate() {
        for (r, row) in rows.iter_mut().enumerate().take(bits) {
            *row = ((code >> ((bits - 1 - r) * bits)) & mask) as usize;
        }
        let mut quadratic = 0.0;
        let mut lin = 0.0;
        for a in 0..bits {
            lin += linear[a * patterns + rows[a]];
            quadratic += gram[a * bits + a] * table[rows[a] * patterns + rows[a]];
            for bb in a + 1..bits {
                quadratic += 2.0 * gram[a * bits + bb] * table[rows[a] * patterns + rows[bb]];
            }
        }
        scored.push((c * c * quadratic + lin, index));
    }
    let k = SHORTLIST.min(scored.len());
    if k == 0 {
        return Vec::new();
    }
    scored.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
    scored.truncate(k);
    scored.into_iter().map(|(_, i)| i).collect()
}

/// The fit of one code (bit `bits² − 1 − j` = data cell `j`, 1 = light): the residual sum of
/// squares, the dark level and the light amplitude. Unknowns: the dark level, the light
/// amplitude and the ring's four corners; only the light amplitude's column depends on the
/// code, so only its sums are taken here ([`Equations`] holds the others).
fn fit_code(equations: &Equations, code: u64, data: usize) -> Option<(f64, f64, f64)> {
    let (mut s_sum, mut ss, mut sy) = (0.0, 0.0, 0.0);
    let mut sc = [0.0; 4];
    for row in &equations.rows {
        let mut s = row.light;
        for &(j, share) in &row.data[..row.count] {
            if code >> (data - 1 - j) & 1 == 1 {
                s += share;
            }
        }
        s_sum += s;
        ss += s * s;
        sy += s * row.y;
        for (acc, &c) in sc.iter_mut().zip(&row.corners) {
            *acc += s * c;
        }
    }
    let e = equations;
    let mut ata = SMatrix::<f64, 6, 6>::zeros();
    ata[(0, 0)] = e.count;
    ata[(0, 1)] = s_sum;
    ata[(1, 0)] = s_sum;
    ata[(1, 1)] = ss;
    for k in 0..4 {
        ata[(0, 2 + k)] = e.corners[k];
        ata[(2 + k, 0)] = e.corners[k];
        ata[(1, 2 + k)] = sc[k];
        ata[(2 + k, 1)] = sc[k];
        for l in 0..4 {
            ata[(2 + k, 2 + l)] = e.corners_corners[k][l];
        }
    }
    let aty = SVector::<f64, 6>::from([
        e.y,
        sy,
        e.corners_y[0],
        e.corners_y[1],
        e.corners_y[2],
        e.corners_y[3],
    ]);
    for q in 2..6 {
        ata[(q, q)] += RIDGE;
        ata[(q, 1)] -= 0.5 * RIDGE;
        ata[(1, q)] -= 0.5 * RIDGE;
        ata[(1, 1)] += 0.25 * RIDGE;
    }
    let theta = ata.cholesky()?.solve(&aty);
    let rss = e.yy - 2.0 * theta.dot(&aty) + theta.dot(&(ata * theta));
    Some((rss.max(0.0), theta[0], theta[1]))
}

/// The maximum-likelihood reading of a candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// Index into the rotated codes (code `i` turned `k` times at `4 i + k`).
    pub index: usize,
    /// The best code's residual above the free fit's, in noise variances.
    pub misfit: f64,
    /// The runner-up's residual above the best's, in noise variances.
    pub separation: f64,
    /// The dark level and the light level (gray levels).
    pub levels: (f64, f64),
    /// The blur σ kept (px).
    pub sigma_px: f64,
    /// The share of its own light a lone light cell among dark ones keeps through that blur
    /// (1 without blur).
    pub lone_cell_share: f64,
}

/// Fits every code of `rotated` (row-major data cells, the first cell the highest bit) to the
/// candidate `corners` of a marker of `bits` × `bits` data cells in a border of `border`
/// cells; `None` when the grid leaves the image, the quad is degenerate, or the light
/// amplitude is under `min_contrast`.
pub fn read(
    image: GrayRef<'_>,
    corners: &[Point2<f64>; 4],
    bits: usize,
    border: usize,
    min_contrast: f64,
    rotated: &[u64],
) -> Option<Reading> {
    let grid = Grid::sample(image, corners, bits, border)?;
    let data = bits * bits;
    // The shortlist, from the free fit at a middling blur.
    let sigma_free = FREE_SIGMA_PX;
    let rows = grid.rows(sigma_free);
    let free = fit_free(&rows.rows, data)?;
    let list = shortlist(&free, &grid, sigma_free, rotated);
    let (first, _, _) = rank(&rows, rotated, &list, data)?;
    // The blur again, by the best code's own fit (its cells fixed, σ is well determined where
    // the free fit trades blur for swinging cells), and the shortlist fitted again through it.
    let mut best: Option<(f64, Equations)> = None;
    for &s in &SIGMAS_PX {
        let rows = grid.rows(s);
        if let Some((rss, _, _)) = fit_code(&rows, rotated[first], data)
            && best.as_ref().is_none_or(|b| rss < b.0)
        {
            best = Some((rss, rows));
        }
    }
    // Where no code fits at any σ of the ladder, the free blur's rows and fit stand.
    let (sigma_px, rows, free_rss) = match best {
        Some((_, rows)) => {
            let free_rss = fit_free(&rows.rows, data)?.rss;
            (rows.sigma_px, rows, free_rss)
        }
        None => (sigma_free, rows, free.rss),
    };
    let (index, (rss, dark, amplitude), runner_up) = rank(&rows, rotated, &list, data)?;
    if amplitude < min_contrast {
        return None;
    }
    let dof = rows.rows.len().saturating_sub(2 + data + 4).max(1) as f64;
    // The noise variance of a reading; a floor of 0.25 gray levels² keeps a flawless render
    // from making every difference infinite.
    let noise = (free_rss / dof).max(0.25);
    Some(Reading {
        index,
        misfit: (rss - free_rss) / noise,
        separation: (runner_up - rss) / noise,
        levels: (dark, dark + amplitude),
        sigma_px,
        lone_cell_share: shares(grid.sigma_cells(sigma_px))[2].powi(2),
    })
}

/// The codes of `list` fitted: the best one's index and (rss, dark, amplitude), and the
/// runner-up's rss.
fn rank(
    rows: &Equations,
    rotated: &[u64],
    list: &[usize],
    data: usize,
) -> Option<(usize, (f64, f64, f64), f64)> {
    let mut best: Option<(usize, (f64, f64, f64))> = None;
    let mut runner_up = f64::MAX;
    for &index in list {
        let Some(fit) = fit_code(rows, rotated[index], data) else {
            continue;
        };
        match best {
            Some((_, b)) if fit.0 >= b.0 => runner_up = runner_up.min(fit.0),
            _ => {
                if let Some((_, b)) = best {
                    runner_up = b.0;
                }
                best = Some((index, fit));
            }
        }
    }
    best.map(|(i, f)| (i, f, runner_up))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::dictionary::builtin;
    use crate::sensing::detect::decode::tests::{no_code_patterns, render};
    use crate::sensing::detect::decode::{DecodeSettings, decode};

    #[test]
    fn a_code_too_blurred_for_its_cells_levels_is_read_through_the_blur() {
        let dict = builtin("apriltag_36h11").unwrap();
        let settings = DecodeSettings {
            border_cells: 2,
            ..DecodeSettings::default()
        };
        let plain = DecodeSettings {
            blur_max_cell_px: 0.0,
            ..settings.clone()
        };
        let code = dict.code(7).unwrap().0;
        let (image, corners) = render(code, 6, 2, 2.7, 1.9);
        let view = image.view();
        assert!(
            decode(view, &corners, &dict, dict.lookup(), &plain, 0.0).is_none(),
            "the cells' own levels read it: the render does not test the blur reading"
        );
        let d = decode(view, &corners, &dict, dict.lookup(), &settings, 0.0).expect("read");
        assert_eq!(d.id, 7);
        assert_eq!(d.corners[0], corners[0], "read unturned");
        // The blur kept is the ladder's step nearest the render's σ (0.4 px apart).
        assert!((d.blur_px - 1.9).abs() <= 0.4, "blur {}", d.blur_px);
        assert!(d.confidence > 0.0 && d.confidence < 0.5, "{}", d.confidence);
    }

    #[test]
    fn a_pattern_that_is_no_code_is_not_read_through_the_blur() {
        let dict = builtin("apriltag_36h11").unwrap();
        let settings = DecodeSettings {
            border_cells: 2,
            ..DecodeSettings::default()
        };
        // Patterns at least 5 bits from every code in every turn: the nearest code then
        // misfits 5 or more of the cells.
        for pattern in no_code_patterns(&dict, 36, 5, 20) {
            let (image, corners) = render(pattern, 6, 2, 2.7, 1.9);
            // The fit runs (the frame and its contrast are a marker's) and its rule refuses it.
            let r = read(
                image.view(),
                &corners,
                6,
                2,
                settings.min_contrast,
                dict.lookup().rotated_codes(),
            )
            .expect("a marker's frame");
            assert!(
                r.misfit > settings.blur_max_misfit * 36.0
                    || r.separation < settings.blur_min_separation,
                "pattern {pattern:036b}: {r:?}"
            );
            let d = decode(image.view(), &corners, &dict, dict.lookup(), &settings, 0.0);
            assert!(
                d.is_none(),
                "pattern {pattern:036b} read as {:?}",
                d.map(|d| d.id)
            );
        }
    }
}

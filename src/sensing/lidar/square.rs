//! The marker square in the plane: outline search, Levenberg–Marquardt fit of the layout, and
//! the cell vote that reads the code.
//!
//! In-plane coordinates are metres in an orthonormal basis (u, v) of the marker plane with
//! u × v = the normal towards the sensor, so that seen from the sensor u is right and v up.
//! A square pose (θ, tx, ty) maps marker coordinates m (x right, y up) to the plane:
//! q = t + R(θ) m.

use crate::model::dictionary::{Code, Lookup};

/// Share of a cell kept clear of its edges when voting (each side).
const CELL_MARGIN: f64 = 0.15;

/// A return projected into the marker plane.
#[derive(Debug, Clone, Copy)]
pub(super) struct Planar {
    pub x: f64,
    pub y: f64,
    pub bright: bool,
    pub intensity: f32,
}

/// What the layout has at a cell.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Outside,
    Quiet,
    Border,
    Data(usize, usize),
}

/// The marker's cell grid, quiet zone included.
#[derive(Debug, Clone, Copy)]
pub(super) struct Layout {
    pub bits: usize,
    pub border: usize,
    pub quiet: usize,
    /// Cell side (m).
    pub cell: f64,
    /// Cells across, quiet zone included.
    pub total: usize,
}

impl Layout {
    pub fn new(side_m: f64, bits: usize, border: usize, quiet: usize) -> Layout {
        Layout {
            bits,
            border,
            quiet,
            cell: side_m / (bits + 2 * border) as f64,
            total: bits + 2 * (border + quiet),
        }
    }

    /// Side of the bright outline (the quiet zone's outer edge), m.
    pub fn outer_m(&self) -> f64 {
        self.cell * self.total as f64
    }

    /// The marker's side (the black border's outer edge) over the bright outline's.
    pub fn side_from_outer(&self) -> f64 {
        (self.bits + 2 * self.border) as f64 / self.total as f64
    }

    fn kind(&self, row: i64, col: i64) -> Kind {
        let t = self.total as i64;
        if row < 0 || col < 0 || row >= t || col >= t {
            return Kind::Outside;
        }
        let q = self.quiet as i64;
        let inner = |i: i64| i >= q && i < t - q;
        if !(inner(row) && inner(col)) {
            return Kind::Quiet;
        }
        let d = (self.quiet + self.border) as i64;
        let data = |i: i64| i >= d && i < d + self.bits as i64;
        if data(row) && data(col) {
            Kind::Data((row - d) as usize, (col - d) as usize)
        } else {
            Kind::Border
        }
    }

    /// (row, col) in cell units (fractional) of marker coordinates: row 0 at the top.
    fn grid(&self, mx: f64, my: f64) -> (f64, f64) {
        let half = 0.5 * self.outer_m();
        ((half - my) / self.cell, (mx + half) / self.cell)
    }
}

/// Cells of background (value 0) around the grid in a [`Template`]: a point in the first two
/// of them sees the marker through its 5 × 5 neighbourhood, which stays inside the ring;
/// beyond, the template is 0.
const RING: usize = 4;

/// Expected value per cell (1 bright, 0 dark, NaN unknown) of the grid with a [`RING`]-cell
/// background ring: index (row + RING) · (total + 2 RING) + (col + RING).
#[derive(Debug, Clone)]
pub(super) struct Template {
    layout: Layout,
    values: Vec<f64>,
    /// `values` with the unknown cells at 0.5 (how a neighbour's unknown cell is blended).
    filled: Vec<f64>,
    stride: usize,
}

impl Template {
    /// The layout with the data cells unknown, or set from `code` (1 = white = bright).
    pub fn new(layout: Layout, code: Option<Code>) -> Template {
        let stride = layout.total + 2 * RING;
        let mut values = vec![0.0; stride * stride];
        for r in 0..layout.total {
            for c in 0..layout.total {
                values[(r + RING) * stride + c + RING] = match layout.kind(r as i64, c as i64) {
                    Kind::Outside | Kind::Border => 0.0,
                    Kind::Quiet => 1.0,
                    Kind::Data(i, j) => match code {
                        Some(code) => f64::from(u8::from(code.cell(layout.bits, i, j))),
                        None => f64::NAN,
                    },
                };
            }
        }
        let filled = values
            .iter()
            .map(|&v| if v.is_nan() { 0.5 } else { v })
            .collect();
        Template {
            layout,
            values,
            filled,
            stride,
        }
    }

    /// Soft template at marker coordinates with edge width `ws` (cell units, at most 0.25):
    /// value and derivatives in marker coordinates (per metre); `None` on an unknown cell.
    /// `decay` is e^(−1/ws) ([`Template::decay`]), given so that a fit computes it once.
    ///
    /// The value is Σ v(r, c) · w_r(y) · w_c(x) over the cells around the point, where a
    /// cell's weight along an axis is the difference of the logistic steps σ((k − x)/ws) at its
    /// two edges k. The steps along an axis need only one exponential: with
    /// e_k = e^((x − k)/ws), e_(k+1) = e_k · e^(−1/ws). The window is 5 × 5 cells, or 3 × 3
    /// when ws ≤ 1/8 cell: either way a cell outside it weighs at most e^−8 (σ(−2/ws) beyond
    /// two cells, σ(−1/ws) beyond one), and so does the marker seen from more than two cells
    /// outside it, where the template is taken as 0.
    fn eval(&self, mx: f64, my: f64, ws: f64, decay: f64) -> Option<(f64, f64, f64)> {
        if ws <= 0.125 {
            self.eval_in::<3, 4>(mx, my, ws, decay)
        } else {
            self.eval_in::<5, 6>(mx, my, ws, decay)
        }
    }

    /// [`Template::eval`] over a `W` × `W` window (`W` odd) with `E` = `W` + 1 edges per axis.
    fn eval_in<const W: usize, const E: usize>(
        &self,
        mx: f64,
        my: f64,
        ws: f64,
        decay: f64,
    ) -> Option<(f64, f64, f64)> {
        let (y, x) = self.layout.grid(mx, my);
        let reach = (RING - 2) as f64;
        let total = self.layout.total as f64;
        if !(-reach..total + reach).contains(&x) || !(-reach..total + reach).contains(&y) {
            return Some((0.0, 0.0, 0.0));
        }
        // In the padded grid: 2 ≤ row, col ≤ total + 2 RING − 3, so the window of up to 5 × 5
        // cells around them stays inside it.
        let (row, col) = ((y + RING as f64) as usize, (x + RING as f64) as usize);
        if self.values[row * self.stride + col].is_nan() {
            return None;
        }
        let half = W / 2;
        let inv = 1.0 / ws;
        let edges = |from_first: f64| axis_weights::<W, E>(from_first, inv, decay);
        // The point's distance from the first edge (`half` cells left of / above its cell).
        let (sx, dsx) = edges(x + RING as f64 - (col - half) as f64);
        let (sy, dsy) = edges(y + RING as f64 - (row - half) as f64);
        let (mut t, mut tx, mut ty) = (0.0, 0.0, 0.0);
        for i in 0..W {
            // Row sums first: Σ_j v·w_c and Σ_j v·dw_c, then weighted by the row's w_r, dw_r.
            let start = (row - half + i) * self.stride + col - half;
            let cells = &self.filled[start..start + W];
            let (mut sum, mut dsum) = (0.0, 0.0);
            for j in 0..W {
                sum += cells[j] * sx[j];
                dsum += cells[j] * dsx[j];
            }
            t += sy[i] * sum;
            tx += sy[i] * dsum;
            ty += dsy[i] * sum;
        }
        // x = (mx + half)/cell, y = (half - my)/cell.
        let cell = self.layout.cell;
        Some((t, tx / cell, -ty / cell))
    }

    /// e^(−1/ws): the ratio of successive edges' exponentials in [`Template::eval`].
    fn decay(ws: f64) -> f64 {
        (-1.0 / ws).exp()
    }
}

/// The soft template's weights of `W` consecutive cells along one axis and their derivatives
/// with respect to the point's coordinate, for a point `from_first` cells past the first
/// cell's leading edge; `inv` = 1/ws and `decay` = e^(−1/ws). Edges k = 0 ..= W (`E` = W + 1 of
/// them): g_k = σ((k − at)/ws) = 1/(1 + e_k), ≈ 0 behind the point and ≈ 1 ahead of it, with
/// dg_k/d(at) = −g_k(1 − g_k)/ws; a cell's weight is the difference of its two edges' steps.
fn axis_weights<const W: usize, const E: usize>(
    from_first: f64,
    inv: f64,
    decay: f64,
) -> ([f64; W], [f64; W]) {
    let mut e = (from_first * inv).exp();
    let mut g = [0.0; E];
    let mut dg = [0.0; E];
    for k in 0..E {
        let s = 1.0 / (1.0 + e);
        g[k] = s;
        dg[k] = -s * (1.0 - s) * inv;
        e *= decay;
    }
    let mut w = [0.0; W];
    let mut dw = [0.0; W];
    for j in 0..W {
        w[j] = g[j + 1] - g[j];
        dw[j] = dg[j + 1] - dg[j];
    }
    (w, dw)
}

/// What every return says about the data cells once the square is known, for soft-decision
/// decoding: with the data cells' bits b (1 = bright), the soft template at a return is
/// t₀ + Σ_c w_c b_c (t₀ from the known quiet zone, border and background, w_c the data cell's
/// weight at the return), so the fit's cost Σ (label − t)² is the quadratic
/// Σ r₀² − 2 hᵀb + bᵀGb in b, with r₀ = label − t₀, h = Σ r₀ w and G = Σ w wᵀ. Every return
/// counts, also the ones on a cell's edge, which the vote of [`read_cells`] weighs least:
/// at ~3 m an OS1-64's beam rows fall about one per cell, often near the cells' edges.
#[derive(Debug, Clone)]
pub(super) struct Evidence {
    bits: usize,
    h: Vec<f64>,
    gram: Vec<f64>,
}

impl Evidence {
    /// The evidence of `points` for `layout` placed at `sq`, with edge width `width_m` (as in
    /// [`refine`]).
    pub fn new(points: &[Planar], layout: &Layout, sq: &Square, width_m: f64) -> Evidence {
        let template = Template::new(*layout, None);
        let n = layout.bits * layout.bits;
        let mut h = vec![0.0; n];
        let mut gram = vec![0.0; n * n];
        let ws = (width_m / layout.cell).clamp(0.01, 0.25);
        let (inv, decay) = (1.0 / ws, Template::decay(ws));
        let reach = (RING - 2) as f64;
        let total = layout.total as f64;
        let to_marker = sq.to_marker();
        let first = (layout.quiet + layout.border) as i64;
        for p in points {
            let (mx, my) = to_marker(p.x, p.y);
            let (y, x) = layout.grid(mx, my);
            if !(-reach..total + reach).contains(&x) || !(-reach..total + reach).contains(&y) {
                continue;
            }
            let (row, col) = ((y + RING as f64) as usize, (x + RING as f64) as usize);
            let (sx, _) = axis_weights::<5, 6>(x + RING as f64 - (col - 2) as f64, inv, decay);
            let (sy, _) = axis_weights::<5, 6>(y + RING as f64 - (row - 2) as f64, inv, decay);
            let mut t0 = 0.0;
            let mut data: [(usize, f64); 25] = [(0, 0.0); 25];
            let mut count = 0;
            for (i, wy) in sy.iter().enumerate() {
                for (j, wx) in sx.iter().enumerate() {
                    let (r, c) = (row - 2 + i, col - 2 + j);
                    let w = wy * wx;
                    let v = template.values[r * template.stride + c];
                    if v.is_nan() {
                        // A data cell: its grid row and column less the quiet zone and border.
                        let (a, b) = (
                            (r as i64 - RING as i64 - first) as usize,
                            (c as i64 - RING as i64 - first) as usize,
                        );
                        data[count] = (a * layout.bits + b, w);
                        count += 1;
                    } else {
                        t0 += v * w;
                    }
                }
            }
            let r0 = f64::from(u8::from(p.bright)) - t0;
            for &(c, wc) in &data[..count] {
                h[c] += r0 * wc;
                for &(d, wd) in &data[..count] {
                    gram[c * n + d] += wc * wd;
                }
            }
        }
        Evidence {
            bits: layout.bits,
            h,
            gram,
        }
    }

    /// The fit's cost for the data cells of `observed` (as seen in the square's orientation,
    /// as [`read_cells`] reads them), less the part every code shares.
    pub fn cost(&self, observed: Code) -> f64 {
        let n = self.bits * self.bits;
        let ones: Vec<usize> = (0..n)
            .filter(|&c| observed.cell(self.bits, c / self.bits, c % self.bits))
            .collect();
        let mut cost = 0.0;
        for &c in &ones {
            cost -= 2.0 * self.h[c];
            for &d in &ones {
                cost += self.gram[c * n + d];
            }
        }
        cost
    }
}

/// A code and turn ranked by soft-decision decoding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SoftMatch {
    /// Dictionary id.
    pub id: usize,
    /// As [`crate::model::dictionary::Match::quarter_turns`].
    pub quarter_turns: usize,
    /// [`Evidence::cost`] of the code in that turn.
    pub cost: f64,
}

/// The `keep` dictionary codes and quarter turns that explain the returns best, best first.
pub(super) fn soft_ranked(evidence: &Evidence, codes: &[Code], keep: usize) -> Vec<SoftMatch> {
    let mut all: Vec<SoftMatch> = codes
        .iter()
        .enumerate()
        .flat_map(|(id, code)| {
            (0..4).map(move |quarter_turns| SoftMatch {
                id,
                quarter_turns,
                cost: evidence.cost(code.rotated(evidence.bits, quarter_turns)),
            })
        })
        .collect();
    let keep = keep.min(all.len());
    if keep == 0 {
        return Vec::new();
    }
    all.select_nth_unstable_by(keep - 1, |a, b| a.cost.total_cmp(&b.cost));
    all.truncate(keep);
    all.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    all
}

/// A square pose in the plane: marker (x, y) ↦ t + R(θ)(x, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Square {
    pub theta: f64,
    pub tx: f64,
    pub ty: f64,
}

impl Square {
    /// The map from plane to marker coordinates, with θ's sine and cosine computed once.
    fn to_marker(self) -> impl Fn(f64, f64) -> (f64, f64) {
        let (s, c) = self.theta.sin_cos();
        move |x, y| {
            let (dx, dy) = (x - self.tx, y - self.ty);
            (c * dx + s * dy, -s * dx + c * dy)
        }
    }
}

/// The minimum-area rectangle around `points` (bright points): its pose (θ in 0..π/2) and
/// side lengths (m).
pub(super) fn outline(points: &[(f64, f64)]) -> Option<(Square, f64, f64)> {
    if points.len() < 3 {
        return None;
    }
    let box_at = |theta: f64| {
        let (s, c) = f64::sin_cos(theta);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in points {
            let (a, b) = (c * x + s * y, -s * x + c * y);
            x0 = x0.min(a);
            x1 = x1.max(a);
            y0 = y0.min(b);
            y1 = y1.max(b);
        }
        let (ma, mb) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let square = Square {
            theta,
            tx: c * ma - s * mb,
            ty: s * ma + c * mb,
        };
        ((x1 - x0) * (y1 - y0), square, x1 - x0, y1 - y0)
    };
    let step = 2f64.to_radians();
    let mut best = box_at(0.0);
    for k in 1..45 {
        let b = box_at(k as f64 * step);
        if b.0 < best.0 {
            best = b;
        }
    }
    let around = best.1.theta;
    for k in -10..=10 {
        let b = box_at(around + k as f64 * step / 10.0);
        if b.0 < best.0 {
            best = b;
        }
    }
    let (_, square, w, h) = best;
    Some((square, w, h))
}

/// Levenberg–Marquardt on Σ (label − soft template)² over the points not on unknown cells,
/// edge width `width_m` (clamped to 1–25 % of a cell: the template's exponentials stay finite
/// and its 5 × 5 window holds all but e^−8 of its weight).
pub(super) fn refine(points: &[Planar], template: &Template, init: Square, width_m: f64) -> Fit {
    let ws = (width_m / template.layout.cell).clamp(0.01, 0.25);
    let decay = Template::decay(ws);
    let eval = |sq: &Square| {
        let (s, c) = sq.theta.sin_cos();
        let mut cost = 0.0;
        let mut a = [[0.0f64; 3]; 3];
        let mut g = [0.0f64; 3];
        let to_marker = sq.to_marker();
        for p in points {
            let (mx, my) = to_marker(p.x, p.y);
            let Some((t, dtx, dty)) = template.eval(mx, my, ws, decay) else {
                continue;
            };
            let r = f64::from(u8::from(p.bright)) - t;
            // d(mx, my)/d(θ, tx, ty).
            let j = [
                -(dtx * my - dty * mx),
                -(dtx * -c + dty * s),
                -(dtx * -s + dty * -c),
            ];
            cost += r * r;
            for u in 0..3 {
                g[u] += j[u] * r;
                for v in 0..3 {
                    a[u][v] += j[u] * j[v];
                }
            }
        }
        (cost, a, g)
    };
    let mut sq = init;
    let (mut cost, mut a, mut g) = eval(&sq);
    // Levenberg–Marquardt with Nielsen's damping update (Madsen, Nielsen & Tingleff, "Methods
    // for non-linear least squares problems", 2004, §3.2) and a parabolic line search along
    // each step. On these binary labels the Gauss–Newton model underestimates the curvature
    // (the labels are far from the soft template, so the residual term is large), and the
    // full step overshoots by up to twice, flipping sign from one iteration to the next; the
    // parabola through the cost at 0, its slope there and the cost at the full step finds the
    // better length at the price of one more evaluation when it is needed.
    let mut lambda = 1e-3;
    let mut nu = 2.0;
    // Done when a step moves the square's corners by under 1 % of the edge width: the scale
    // on which the cost changes, and far below the millimetres a LiDAR return resolves.
    let half_diagonal = 0.5 * std::f64::consts::SQRT_2 * template.layout.outer_m();
    let tolerance = 0.01 * width_m.max(1e-6);
    let moved = |d: &nalgebra::Vector3<f64>| d[1].hypot(d[2]) + half_diagonal * d[0].abs();
    let step = |sq: &Square, d: &nalgebra::Vector3<f64>| Square {
        theta: sq.theta + d[0],
        tx: sq.tx + d[1],
        ty: sq.ty + d[2],
    };
    // Converged unless the normal equations break down; hitting the iteration cap still
    // leaves the best square found (the caller checks it did not run off).
    let mut converged = true;
    // Rejected steps in a row; at three, even a step of a fraction of the first does not
    // lower the cost: the square sits in a minimum of the cost at the returns' own
    // resolution (sparse returns make the cost piecewise flat on that scale).
    let mut rejected = 0;
    for _ in 0..30 {
        let m =
            nalgebra::Matrix3::from_fn(|u, v| a[u][v] * if u == v { 1.0 + lambda } else { 1.0 });
        let gradient = nalgebra::Vector3::from(g);
        let Some(delta) = m.lu().solve(&-gradient) else {
            converged = false;
            break;
        };
        if !delta.iter().all(|d| d.is_finite()) {
            converged = false;
            break;
        }
        // The cost along the step: c(α) ≈ cost + slope·α + curvature·α², with slope = 2gᵀδ.
        let slope = 2.0 * gradient.dot(&delta);
        let full = eval(&step(&sq, &delta));
        let curvature = full.0 - cost - slope;
        let mut best = (full, 1.0);
        if curvature > 0.0 && slope < 0.0 {
            let alpha = (-slope / (2.0 * curvature)).clamp(0.05, 1.0);
            if alpha < 0.8 {
                let shorter = eval(&step(&sq, &(alpha * delta)));
                if shorter.0 < best.0.0 {
                    best = (shorter, alpha);
                }
            }
        }
        let ((c2, a2, g2), alpha) = best;
        let taken = alpha * delta;
        // Predicted decrease of Σr² for the step taken: −(2 gᵀδ + δᵀAδ).
        let a_taken = nalgebra::Matrix3::from_fn(|u, v| a[u][v]) * taken;
        let predicted = -(2.0 * gradient.dot(&taken) + taken.dot(&a_taken));
        if c2 <= cost && predicted > 0.0 {
            let gain = (cost - c2) / predicted;
            sq = step(&sq, &taken);
            (cost, a, g) = (c2, a2, g2);
            lambda *= (1.0 - (2.0 * gain - 1.0).powi(3)).max(1.0 / 3.0);
            nu = 2.0;
            rejected = 0;
        } else {
            lambda *= nu;
            nu *= 2.0;
            rejected += 1;
        }
        if moved(&taken) < tolerance || rejected == 3 || lambda > 1e8 {
            break;
        }
    }
    Fit {
        square: sq,
        converged,
        cost,
    }
}

/// What [`refine`] found.
#[derive(Debug, Clone, Copy)]
pub(super) struct Fit {
    /// The best square found.
    pub square: Square,
    /// False when the normal equations broke down (the square is then where they did).
    pub converged: bool,
    /// Σ (label − soft template)² at `square`.
    pub cost: f64,
}

/// Tallies of the returns on the known layout, margins excluded.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Agreement {
    pub quiet: usize,
    pub quiet_bright: usize,
    pub border: usize,
    pub border_dark: usize,
    pub data: usize,
    pub data_agree: usize,
    /// Returns inside the outline (margins included).
    pub inside: usize,
}

impl Agreement {
    pub fn share(&self) -> f64 {
        let total = self.quiet + self.border + self.data;
        if total == 0 {
            0.0
        } else {
            (self.quiet_bright + self.border_dark + self.data_agree) as f64 / total as f64
        }
    }
}

/// Where a return falls: its cell kind, or `None` in a cell's margin.
fn cell_of(
    layout: &Layout,
    to_marker: &impl Fn(f64, f64) -> (f64, f64),
    p: &Planar,
    margin: f64,
) -> (Option<Kind>, bool) {
    let (mx, my) = to_marker(p.x, p.y);
    let (y, x) = layout.grid(mx, my);
    let t = layout.total as f64;
    let inside = (0.0..t).contains(&x) && (0.0..t).contains(&y);
    let (fy, fx) = (y - y.floor(), x - x.floor());
    let clear = |f: f64| (margin..=1.0 - margin).contains(&f);
    if !(clear(fx) && clear(fy)) {
        return (None, inside);
    }
    (
        Some(layout.kind(y.floor() as i64, x.floor() as i64)),
        inside,
    )
}

/// Counts how the returns agree with the layout (data cells from `code` when given), margins
/// of [`CELL_MARGIN`] excluded.
pub(super) fn agreement(
    points: &[Planar],
    layout: &Layout,
    sq: &Square,
    code: Option<Code>,
) -> Agreement {
    agreement_with_margin(points, layout, sq, code, CELL_MARGIN)
}

/// [`agreement`] with the cells' margins (fraction of a cell on each side) given: when the scan
/// rows run parallel to the cells at about one row per cell (an OS1-64 at ~3 m), every row of a
/// ring can fall in the margins, and the counts need them back.
pub(super) fn agreement_with_margin(
    points: &[Planar],
    layout: &Layout,
    sq: &Square,
    code: Option<Code>,
    margin: f64,
) -> Agreement {
    let mut a = Agreement::default();
    let to_marker = sq.to_marker();
    for p in points {
        let (kind, inside) = cell_of(layout, &to_marker, p, margin);
        a.inside += usize::from(inside);
        match kind {
            Some(Kind::Quiet) => {
                a.quiet += 1;
                a.quiet_bright += usize::from(p.bright);
            }
            Some(Kind::Border) => {
                a.border += 1;
                a.border_dark += usize::from(!p.bright);
            }
            Some(Kind::Data(i, j)) => {
                if let Some(code) = code {
                    a.data += 1;
                    a.data_agree += usize::from(code.cell(layout.bits, i, j) == p.bright);
                }
            }
            _ => {}
        }
    }
    a
}

/// The code read by a vote of the returns in each data cell (as seen in `sq`'s orientation),
/// or `None` when a cell has no return. Each return votes with a tent weight that is 1 at the
/// cell's centre and 0 on its edges (so returns near a neighbour, which a small fit error or
/// the beam footprint may put on the wrong side, count least); a cell whose clear middle holds
/// no return — at 2–3 m the OS1-64's beam rows are 24–36 mm apart, about one 37 mm cell — is
/// still read from the returns nearer its edges. A tie goes by the weighted mean intensity
/// against `threshold`.
pub(super) fn read_cells(
    points: &[Planar],
    layout: &Layout,
    sq: &Square,
    threshold: f32,
) -> Option<Vec<bool>> {
    vote_cells(points, layout, sq, threshold)
        .into_iter()
        .collect()
}

/// [`read_cells`] per cell: `None` for a data cell with no return.
pub(super) fn vote_cells(
    points: &[Planar],
    layout: &Layout,
    sq: &Square,
    threshold: f32,
) -> Vec<Option<bool>> {
    let n = layout.bits;
    let first = (layout.quiet + layout.border) as f64;
    // Per cell: weighted bright votes, total weight, weighted intensity.
    let mut votes = vec![(0.0f64, 0.0f64, 0.0f64); n * n];
    let to_marker = sq.to_marker();
    for p in points {
        let (mx, my) = to_marker(p.x, p.y);
        let (y, x) = layout.grid(mx, my);
        let (i, j) = ((y - first).floor(), (x - first).floor());
        if !((0.0..n as f64).contains(&i) && (0.0..n as f64).contains(&j)) {
            continue;
        }
        let (fy, fx) = (y - y.floor(), x - x.floor());
        let w = (fx.min(1.0 - fx) * fy.min(1.0 - fy)).max(1e-6);
        let v = &mut votes[i as usize * n + j as usize];
        v.0 += w * f64::from(u8::from(p.bright));
        v.1 += w;
        v.2 += w * f64::from(p.intensity);
    }
    votes
        .iter()
        .map(|&(bright, total, sum)| {
            if total <= 0.0 {
                None
            } else if (2.0 * bright - total).abs() < 1e-12 * total {
                Some(sum / total >= f64::from(threshold))
            } else {
                Some(2.0 * bright > total)
            }
        })
        .collect()
}

/// (returns, bright returns) on a part of the layout.
pub(super) type Tally = (usize, usize);

/// How the quiet-zone frame reads side by side and at its corners: (returns, bright returns)
/// per side (left, right, top, bottom in marker coordinates; a corner cell counts for both its
/// sides) and per corner cell, cell margins of [`CELL_MARGIN`] excluded from both. A disc's or
/// a strip's outline can have the marker's size, but not a bright frame all round with bright
/// corners: the clear part of a corner cell lies wholly outside the disc inscribed in the
/// outline (for the ArTuga's 8 × 8 grid its inner corner is 3.15 √2 = 4.45 cells from the
/// centre, the disc's radius 4). The corners were counted whole cells before; at 4 m a square fit off by
/// a few millimetres then put the bed's dark returns on the frame's outer edge into them (one
/// tilted kit in 700, `tests/lidar_tilt.rs`), where the margin, as for the sides, keeps them
/// out.
pub(super) fn quiet_frame(
    points: &[Planar],
    layout: &Layout,
    sq: &Square,
) -> ([Tally; 4], [Tally; 4]) {
    let mut sides = [(0usize, 0usize); 4];
    let mut corners = [(0usize, 0usize); 4];
    let to_marker = sq.to_marker();
    let t = layout.total as i64;
    let q = layout.quiet as i64;
    for p in points {
        let (mx, my) = to_marker(p.x, p.y);
        let (y, x) = layout.grid(mx, my);
        let (fy, fx) = (y - y.floor(), x - x.floor());
        let clear = |f: f64| (CELL_MARGIN..=1.0 - CELL_MARGIN).contains(&f);
        let (row, col) = (y.floor() as i64, x.floor() as i64);
        if layout.kind(row, col) != Kind::Quiet || !(clear(fx) && clear(fy)) {
            continue;
        }
        let on = [col < q, col >= t - q, row < q, row >= t - q];
        for (k, &o) in on.iter().enumerate() {
            if o {
                sides[k].0 += 1;
                sides[k].1 += usize::from(p.bright);
            }
        }
        let corner = match (on[0], on[1], on[2], on[3]) {
            (true, _, true, _) => Some(0),
            (_, true, true, _) => Some(1),
            (_, true, _, true) => Some(2),
            (true, _, _, true) => Some(3),
            _ => None,
        };
        if let Some(k) = corner {
            corners[k].0 += 1;
            corners[k].1 += usize::from(p.bright);
        }
    }
    (sides, corners)
}

/// Cells of the whole grid (quiet zone included) holding at least one return, and the
/// grid's cell count.
pub(super) fn cells_with_returns(
    points: &[Planar],
    layout: &Layout,
    sq: &Square,
) -> (usize, usize) {
    let t = layout.total;
    let mut seen = vec![false; t * t];
    let to_marker = sq.to_marker();
    for p in points {
        let (mx, my) = to_marker(p.x, p.y);
        let (y, x) = layout.grid(mx, my);
        if (0.0..t as f64).contains(&x) && (0.0..t as f64).contains(&y) {
            seen[y as usize * t + x as usize] = true;
        }
    }
    (seen.iter().filter(|&&s| s).count(), t * t)
}

/// The decoded id: (id, hamming, square in the printed orientation).
pub(super) fn decode(
    cells: &[bool],
    lookup: &Lookup,
    max_errors: u32,
    sq: &Square,
) -> Option<(usize, u32, Square)> {
    let found = lookup.decode(Code::from_cells(cells), max_errors)?;
    // The cells read as the printed marker turned k quarter turns clockwise (seen from the
    // front): the printed x axis is ours turned k quarter turns clockwise, i.e. by −k·90°.
    let theta = sq.theta - found.quarter_turns as f64 * std::f64::consts::FRAC_PI_2;
    Some((found.id, found.hamming, Square { theta, ..*sq }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_of_a_4x4_marker_with_one_cell_borders() {
        let l = Layout::new(0.24, 4, 1, 1);
        assert!((l.cell - 0.04).abs() < 1e-12 && l.total == 8);
        assert_eq!(l.kind(0, 3), Kind::Quiet);
        assert_eq!(l.kind(1, 1), Kind::Border);
        assert_eq!(l.kind(2, 5), Kind::Data(0, 3));
        assert_eq!(l.kind(-1, 0), Kind::Outside);
        // Marker (x, y) = (−0.15, 0.15): 1 cm in from the top-left corner of the 0.32 m outline,
        // a quarter of a 4 cm cell → row 0.25, col 0.25.
        let (r, c) = l.grid(-0.15, 0.15);
        assert!((r - 0.25).abs() < 1e-12 && (c - 0.25).abs() < 1e-12);
    }

    #[test]
    fn the_soft_template_is_one_in_the_quiet_zone_and_zero_on_the_border() {
        let l = Layout::new(0.24, 4, 1, 1);
        let t = Template::new(l, None);
        let quiet = t.eval(0.0, 0.14, 0.05, Template::decay(0.05)).unwrap().0;
        let border = t.eval(0.0, 0.10, 0.05, Template::decay(0.05)).unwrap().0;
        let outside = t.eval(0.0, 0.30, 0.05, Template::decay(0.05)).unwrap().0;
        // Mid-cell, 10 edge widths from any edge: within e^-10 of the step.
        assert!((quiet - 1.0).abs() < 1e-3 && border.abs() < 1e-3 && outside.abs() < 1e-3);
        assert!(t.eval(0.0, 0.0, 0.05, Template::decay(0.05)).is_none());
        // The derivative across the quiet zone's outer edge (y = 0.16) points inwards.
        let (_, _, dy) = t.eval(0.0, 0.16, 0.1, Template::decay(0.1)).unwrap();
        assert!(dy < 0.0);
    }

    #[test]
    fn soft_evidence_is_the_fit_cost_as_a_quadratic_in_the_bits() {
        let layout = Layout::new(0.24, 4, 1, 1);
        let dict = crate::model::dictionary::builtin("4x4_50").unwrap();
        let (truth, other) = (dict.code(3).unwrap(), dict.code(17).unwrap());
        let sq = Square {
            theta: 0.2,
            tx: 0.01,
            ty: -0.02,
        };
        // Returns every 7 mm over the outline and a cell beyond, labelled by the printed code.
        let to_plane = |mx: f64, my: f64| {
            let (s, c) = sq.theta.sin_cos();
            (sq.tx + c * mx - s * my, sq.ty + s * mx + c * my)
        };
        let sharp = Template::new(layout, Some(truth));
        let mut points = Vec::new();
        for i in -29..=29 {
            for j in -29..=29 {
                let (mx, my) = (0.007 * f64::from(i), 0.007 * f64::from(j));
                let (t, _, _) = sharp.eval(mx, my, 0.01, Template::decay(0.01)).unwrap();
                let (x, y) = to_plane(mx, my);
                points.push(Planar {
                    x,
                    y,
                    bright: t > 0.5,
                    intensity: 0.0,
                });
            }
        }
        let width = 0.25 * layout.cell;
        let evidence = Evidence::new(&points, &layout, &sq, width);
        let direct = |code: Code| {
            let template = Template::new(layout, Some(code));
            let to_marker = sq.to_marker();
            points
                .iter()
                .map(|p| {
                    let (mx, my) = to_marker(p.x, p.y);
                    let (t, _, _) = template.eval(mx, my, 0.25, Template::decay(0.25)).unwrap();
                    (f64::from(u8::from(p.bright)) - t).powi(2)
                })
                .sum::<f64>()
        };
        // The quadratic and the direct sum differ by the part every code shares: equal
        // differences, to rounding (1e-9 of costs of ~100).
        let quadratic = evidence.cost(truth) - evidence.cost(other);
        let summed = direct(truth) - direct(other);
        assert!((quadratic - summed).abs() < 1e-9, "{quadratic} vs {summed}");
        // The printed code in its own turn ranks first, by a clear margin.
        let ranked = soft_ranked(&evidence, dict.codes(), 3);
        assert_eq!((ranked[0].id, ranked[0].quarter_turns), (3, 0));
        assert!(ranked[1].cost - ranked[0].cost > 10.0, "{ranked:?}");
    }

    #[test]
    fn the_outline_of_a_rotated_square_of_points() {
        let (theta, cx, cy) = (0.3f64, 0.05, -0.02);
        let mut pts = Vec::new();
        for i in 0..=20 {
            for j in 0..=20 {
                let (x, y) = (-0.1 + 0.01 * i as f64, -0.1 + 0.01 * j as f64);
                let (s, c) = theta.sin_cos();
                pts.push((cx + c * x - s * y, cy + s * x + c * y));
            }
        }
        let (sq, w, h) = outline(&pts).unwrap();
        // A 0.2° search step: the sides within 1e-3 m, the angle within 0.1°.
        assert!(
            (sq.theta - theta).abs() < 0.1f64.to_radians(),
            "{}",
            sq.theta
        );
        assert!((w - 0.2).abs() < 1e-3 && (h - 0.2).abs() < 1e-3);
        assert!((sq.tx - cx).abs() < 1e-3 && (sq.ty - cy).abs() < 1e-3);
    }
}

//! Stage 2: candidate quadrilaterals.
//!
//! Dark pixels are grouped into 8-connected components (one raster pass with union–find), the
//! outer boundary of each large-enough component is traced (Moore-neighbour tracing, as the
//! outer-border case of Suzuki & Abe, "Topological structural analysis of digitized binary
//! images by border following", CVGIP 1985), and four corners are fitted to it: the boundary
//! point farthest from the centroid, the point farthest from that, and the farthest point on each
//! side of the diagonal they span. When that fails (a strongly foreshortened marker's longest
//! side can be longer than its diagonals, so the first two corners are adjacent), Douglas–Peucker
//! splits from the same two points give the other corners. A candidate is kept when every side of
//! the boundary stays close to the straight line between its corners, the quad is convex, not too
//! small, and its sides and angles are those of a square seen in perspective.

use super::threshold::Binary;
use nalgebra::Point2;

/// A candidate: four corners in image order (clockwise on screen, y down), pixel centres.
#[derive(Debug, Clone, PartialEq)]
pub struct Quad {
    /// Corners, clockwise in the image.
    pub corners: [Point2<f64>; 4],
    /// Boundary length (px).
    pub perimeter: f64,
}

/// Limits on candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadLimits {
    /// Smallest side (px).
    pub min_side_px: f64,
    /// Largest boundary length, as a multiple of the image's larger side.
    pub max_perimeter_rate: f64,
    /// Largest deviation of the boundary from a side's straight line, as a fraction of that side
    /// (plus 1.5 px for pixelisation).
    pub max_side_deviation: f64,
    /// Smallest ratio of the shortest to the longest side.
    pub min_side_ratio: f64,
    /// Corners closer than this to the image edge are refused (px).
    pub min_border_distance_px: f64,
}

impl Default for QuadLimits {
    fn default() -> QuadLimits {
        QuadLimits {
            min_side_px: 8.0,
            max_perimeter_rate: 4.0,
            max_side_deviation: 0.06,
            min_side_ratio: 0.15,
            min_border_distance_px: 1.0,
        }
    }
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

/// The 8-connected dark components with at least `min_pixels` pixels: for each, its first pixel
/// in raster order (the top-most, then left-most, which lies on its outer boundary).
///
/// Works on runs of dark pixels (run-length connected components): a run joins every run of the
/// row above that overlaps it or touches it diagonally, so the work is proportional to the
/// number of runs, not of pixels.
pub fn components(binary: &Binary, min_pixels: usize) -> Vec<(usize, usize)> {
    let (runs, roots) = label_runs(binary);
    let mut count = vec![0usize; runs.len()];
    for (run, &root) in runs.iter().zip(&roots) {
        count[root as usize] += (run.2 - run.1) as usize;
    }
    // A root is its component's smallest run index, i.e. its first run in raster order.
    (0..runs.len())
        .filter(|&i| roots[i] as usize == i && count[i] >= min_pixels)
        .map(|i| (runs[i].1 as usize, runs[i].0 as usize))
        .collect()
}

/// A horizontal run of dark pixels: (y, x0, x1), x1 exclusive.
pub type Run = (u32, u32, u32);

/// Run-length labelling of the 8-connected dark components: the runs in raster order and, per
/// run, its component's root — the index of the component's first run (top-most, then
/// left-most), so roots are comparable across runs.
pub fn label_runs(binary: &Binary) -> (Vec<Run>, Vec<u32>) {
    let (w, h) = (binary.width, binary.height);
    // (y, x0, x1) with x1 exclusive, in raster order.
    let mut runs: Vec<Run> = Vec::new();
    let mut parent: Vec<u32> = Vec::new();
    let mut previous = 0..0; // runs of the row above
    for y in 0..h {
        let row = &binary.data[y * w..(y + 1) * w];
        let row_start = runs.len();
        let mut x = 0;
        let mut above = previous.start;
        while x < w {
            if row[x] == 0 {
                x += 1;
                continue;
            }
            let x0 = x;
            while x < w && row[x] != 0 {
                x += 1;
            }
            let index = runs.len() as u32;
            runs.push((y as u32, x0 as u32, x as u32));
            parent.push(index);
            // Runs above overlapping [x0 − 1, x + 1) (8-connectivity).
            while above < previous.end && (runs[above].2 as usize) < x0 {
                above += 1;
            }
            let mut k = above;
            while k < previous.end && (runs[k].1 as usize) <= x {
                let (a, b) = (find(&mut parent, k as u32), find(&mut parent, index));
                if a != b {
                    let (lo, hi) = (a.min(b), a.max(b));
                    parent[hi as usize] = lo;
                }
                k += 1;
            }
        }
        previous = row_start..runs.len();
    }
    let roots = (0..runs.len() as u32)
        .map(|i| find(&mut parent, i))
        .collect();
    (runs, roots)
}

/// The 8 neighbour offsets, clockwise on screen starting east.
const DIRS: [(i64, i64); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

/// Traces the outer boundary of the component containing `start` (its first raster pixel),
/// clockwise on screen; stops after `max_len` pixels (then returns `None`).
pub fn trace(binary: &Binary, start: (usize, usize), max_len: usize) -> Option<Vec<(i64, i64)>> {
    let (w, h) = (binary.width as i64, binary.height as i64);
    let dark = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && binary.data[(y * w + x) as usize] == 1
    };
    let s = (start.0 as i64, start.1 as i64);
    let mut boundary = vec![s];
    // The first raster pixel has only light neighbours to its west and north: start there.
    let mut dir = 4usize;
    let mut current = s;
    let mut second: Option<(i64, i64)> = None;
    loop {
        let mut found = None;
        for k in 0..8 {
            let d = (dir + k) % 8;
            let (dx, dy) = DIRS[d];
            let n = (current.0 + dx, current.1 + dy);
            if dark(n.0, n.1) {
                found = Some((n, d));
                break;
            }
        }
        let Some((next, d)) = found else {
            return Some(boundary); // an isolated pixel
        };
        if current == s && second == Some(next) {
            boundary.pop();
            return Some(boundary);
        }
        if second.is_none() {
            second = Some(next);
        }
        boundary.push(next);
        if boundary.len() > max_len {
            return None;
        }
        current = next;
        // The next search starts at the neighbour clockwise after the pixel we came from.
        dir = (d + 5) % 8;
    }
}

fn dist_to_line(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
    let ab = b - a;
    let len = ab.norm();
    if len < 1e-12 {
        return (p - a).norm();
    }
    ((p.x - a.x) * ab.y - (p.y - a.y) * ab.x).abs() / len
}

/// Fits a quad to a closed boundary, or `None` when it is not a square seen in perspective.
pub fn fit_quad(
    boundary: &[(i64, i64)],
    limits: &QuadLimits,
    image_size: (usize, usize),
) -> Option<Quad> {
    let n = boundary.len();
    if n < 8 {
        return None;
    }
    let pts: Vec<Point2<f64>> = boundary
        .iter()
        .map(|&(x, y)| Point2::new(x as f64, y as f64))
        .collect();
    let centroid = pts
        .iter()
        .fold(Point2::origin(), |acc, p| acc + p.coords / n as f64);
    let far = |from: Point2<f64>| -> usize {
        (0..n)
            .max_by(|&a, &b| {
                (pts[a] - from)
                    .norm_squared()
                    .total_cmp(&(pts[b] - from).norm_squared())
            })
            .unwrap_or(0)
    };
    // The farthest point from the chord `from`–`to` on the boundary walked from `from` to `to`.
    let farthest = |from: usize, to: usize| -> (f64, usize) {
        let mut best = (-1.0, from);
        let mut i = (from + 1) % n;
        while i != to {
            let d = dist_to_line(pts[i], pts[from], pts[to]);
            if d > best.0 {
                best = (d, i);
            }
            i = (i + 1) % n;
        }
        best
    };
    // Two corners: the point farthest from the centroid, and the point farthest from it (both
    // are vertices of a convex outline). Seen head-on they span a diagonal, and the other two
    // corners are the farthest points on each side of it.
    let i0 = far(centroid);
    let i2 = far(pts[i0]);
    let diagonal = [i0, farthest(i0, i2).1, i2, farthest(i2, i0).1];
    if let Some(quad) = quad_at(diagonal, &pts, limits, image_size) {
        return Some(quad);
    }
    // Under strong perspective the longest side can be longer than the diagonals, and i0, i2
    // adjacent corners: split as Douglas–Peucker does, twice adding the point farthest from the
    // chord of its stretch of boundary.
    let mut idx = vec![i0, i2];
    for _ in 0..2 {
        let m = idx.len();
        let (d, at, split) = (0..m)
            .map(|k| {
                let (d, i) = farthest(idx[k], idx[(k + 1) % m]);
                (d, i, k + 1)
            })
            .max_by(|a, b| a.0.total_cmp(&b.0))?;
        if d <= 0.0 || at == idx[split - 1] {
            return None;
        }
        idx.insert(split, at);
    }
    let mut idx = [idx[0], idx[1], idx[2], idx[3]];
    // A split point can land anywhere along a side nearly parallel to its chord: move each
    // corner to the point farthest from the chord of its neighbours, which a true corner is,
    // until none moves.
    for _ in 0..4 {
        let mut moved = false;
        for k in 0..4 {
            let (d, at) = farthest(idx[(k + 3) % 4], idx[(k + 1) % 4]);
            if d > 0.0 && at != idx[k] {
                idx[k] = at;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    if idx == diagonal {
        return None;
    }
    quad_at(idx, &pts, limits, image_size)
}

/// The quad with corners at boundary points `idx` (in boundary order), or `None` when it is not
/// a square seen in perspective.
fn quad_at(
    idx: [usize; 4],
    pts: &[Point2<f64>],
    limits: &QuadLimits,
    image_size: (usize, usize),
) -> Option<Quad> {
    let n = pts.len();
    let corners = idx.map(|i| pts[i]);
    // Every stretch of boundary must hug its side.
    let mut perimeter = 0.0;
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let len = (b - a).norm();
        perimeter += len;
        if len < limits.min_side_px {
            return None;
        }
        let allowed = limits.max_side_deviation * len + 1.5;
        let mut i = idx[k];
        while i != idx[(k + 1) % 4] {
            if dist_to_line(pts[i], a, b) > allowed {
                return None;
            }
            i = (i + 1) % n;
        }
    }
    let (w, h) = image_size;
    if perimeter > limits.max_perimeter_rate * w.max(h) as f64 {
        return None;
    }
    // Convex, clockwise on screen (y down: positive cross products), sides in proportion.
    let cross = |o: Point2<f64>, a: Point2<f64>, b: Point2<f64>| {
        (a - o).x * (b - o).y - (a - o).y * (b - o).x
    };
    let signs: Vec<f64> = (0..4)
        .map(|k| cross(corners[k], corners[(k + 1) % 4], corners[(k + 2) % 4]))
        .collect();
    let corners = if signs.iter().all(|&s| s > 0.0) {
        corners
    } else if signs.iter().all(|&s| s < 0.0) {
        [corners[0], corners[3], corners[2], corners[1]]
    } else {
        return None;
    };
    let sides: Vec<f64> = (0..4)
        .map(|k| (corners[(k + 1) % 4] - corners[k]).norm())
        .collect();
    let (lo, hi) = sides
        .iter()
        .fold((f64::MAX, 0.0f64), |(l, h), &s| (l.min(s), h.max(s)));
    if lo / hi < limits.min_side_ratio {
        return None;
    }
    let m = limits.min_border_distance_px;
    if corners
        .iter()
        .any(|c| c.x < m || c.y < m || c.x > w as f64 - 1.0 - m || c.y > h as f64 - 1.0 - m)
    {
        return None;
    }
    Some(Quad { corners, perimeter })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_binary(w: usize, h: usize, x0: usize, y0: usize, side: usize) -> Binary {
        let mut data = vec![0u8; w * h];
        for y in y0..y0 + side {
            for x in x0..x0 + side {
                data[y * w + x] = 1;
            }
        }
        Binary {
            width: w,
            height: h,
            data,
        }
    }

    #[test]
    fn a_filled_square_gives_one_clockwise_quad_at_its_corners() {
        let b = square_binary(60, 50, 10, 12, 20);
        let comps = components(&b, 10);
        assert_eq!(comps, vec![(10, 12)]);
        let boundary = trace(&b, comps[0], 10_000).unwrap();
        assert_eq!(boundary.len(), 76, "the 20 × 20 square's boundary pixels");
        let q = fit_quad(&boundary, &QuadLimits::default(), (60, 50)).unwrap();
        let mut xs: Vec<f64> = q.corners.iter().map(|c| c.x).collect();
        xs.sort_by(f64::total_cmp);
        assert_eq!((xs[0], xs[3]), (10.0, 29.0));
        let cross = (q.corners[1] - q.corners[0]).perp(&(q.corners[2] - q.corners[1]));
        assert!(cross > 0.0, "clockwise on screen");
    }

    #[test]
    fn a_disc_and_a_line_are_not_quads() {
        let (w, h) = (80, 80);
        let mut data = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let (dx, dy) = (x as f64 - 40.0, y as f64 - 40.0);
                data[y * w + x] = u8::from(dx * dx + dy * dy < 400.0);
            }
        }
        let disc = Binary {
            width: w,
            height: h,
            data,
        };
        let c = components(&disc, 10);
        let boundary = trace(&disc, c[0], 10_000).unwrap();
        assert!(fit_quad(&boundary, &QuadLimits::default(), (w, h)).is_none());
        let line = square_binary(80, 80, 5, 40, 1);
        assert!(components(&line, 10).is_empty());
    }

    #[test]
    fn a_quad_whose_longest_side_exceeds_its_diagonal_keeps_its_four_corners() {
        // Bench scene 22's marker outline at a quarter of its size: the side from (110, 68) to
        // (290, 211) is longer than the diagonal from (290, 211) to (72, 151), so the point
        // farthest from the first corner found is an adjacent corner.
        let truth = [(110.0, 68.0), (290.0, 211.0), (197.5, 248.5), (71.5, 151.0)];
        let (w, h) = (320, 280);
        let inside = |x: f64, y: f64| {
            (0..4).all(|k| {
                let ((ax, ay), (bx, by)) = (truth[k], truth[(k + 1) % 4]);
                (bx - ax) * (y - ay) - (by - ay) * (x - ax) >= 0.0
            })
        };
        let data = (0..w * h)
            .map(|i| u8::from(inside((i % w) as f64, (i / w) as f64)))
            .collect();
        let b = Binary {
            width: w,
            height: h,
            data,
        };
        let comps = components(&b, 10);
        assert_eq!(comps.len(), 1);
        let boundary = trace(&b, comps[0], 10_000).unwrap();
        let q = fit_quad(&boundary, &QuadLimits::default(), (w, h)).expect("a quad");
        for (x, y) in truth {
            let nearest = q
                .corners
                .iter()
                .map(|c| (c - Point2::new(x, y)).norm())
                .fold(f64::MAX, f64::min);
            // Boundary pixels are whole pixels inside the outline.
            assert!(nearest < 2.0, "corner ({x}, {y}): nearest {nearest:.2} px");
        }
    }
}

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
    /// Smallest interior angle (degrees). At a corner of angle θ an edge's error δ moves the
    /// corner by δ / sin θ along the other side: a square seen almost edge-on (a needle) has
    /// corners no fit can place. AprilTag 3 refuses quads under 10° (`critical_rad`).
    pub min_corner_angle_deg: f64,
    /// Corners closer than this to the image edge are refused (px).
    pub min_border_distance_px: f64,
    /// Components that hold no marker are cut at their necks by eroding them k times with a
    /// 3 × 3 square, k = 1 up to this ([`Pinches`]); 0 turns it off.
    pub max_pinch_px: usize,
}

impl Default for QuadLimits {
    fn default() -> QuadLimits {
        QuadLimits {
            min_side_px: 8.0,
            max_perimeter_rate: 4.0,
            max_side_deviation: 0.06,
            min_side_ratio: 0.15,
            min_corner_angle_deg: 25.0,
            min_border_distance_px: 1.0,
            max_pinch_px: 1,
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
    labelled_components(binary, min_pixels)
        .list
        .iter()
        .map(|c| c.start)
        .collect()
}

/// A dark component: where its runs are, its pixel count and bounding box.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Its first pixel in raster order (x, y), on its outer boundary.
    pub start: (usize, usize),
    /// Its runs' place in [`Components::runs`].
    pub span: std::ops::Range<usize>,
    /// Its pixel count.
    pub pixels: usize,
    /// Its bounding box: smallest x and y, largest x and y (inclusive).
    pub bounds: [u32; 4],
}

/// The components of a binary image (or of a set of runs), their runs grouped in one array.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Components {
    /// The components of at least the asked size, in the raster order of their first pixels.
    pub list: Vec<Component>,
    /// Their runs, component after component, each component's in raster order.
    flat: Vec<Run>,
}

impl Components {
    /// The runs of `component` (one of [`Components::list`]), in raster order.
    pub fn runs(&self, component: &Component) -> &[Run] {
        &self.flat[component.span.clone()]
    }
}

/// The 8-connected dark components with at least `min_pixels` pixels, with their runs, in the
/// raster order of their first pixels.
pub fn labelled_components(binary: &Binary, min_pixels: usize) -> Components {
    let (runs, roots) = label_runs(binary);
    grouped(&runs, &roots, min_pixels)
}

/// Runs grouped by their roots (from [`connect`]) into the components of at least `min_pixels`:
/// a counting sort by component, so one array holds every kept component's runs.
fn grouped(runs: &[Run], roots: &[u32], min_pixels: usize) -> Components {
    let mut count = vec![0usize; runs.len()];
    let mut run_count = vec![0usize; runs.len()];
    for (run, &root) in runs.iter().zip(roots) {
        count[root as usize] += (run.2 - run.1) as usize;
        run_count[root as usize] += 1;
    }
    // Each kept root's slot in the output.
    let mut slot = vec![u32::MAX; runs.len()];
    let mut list: Vec<Component> = Vec::new();
    let mut next = 0;
    for i in 0..runs.len() {
        if roots[i] as usize == i && count[i] >= min_pixels {
            slot[i] = list.len() as u32;
            list.push(Component {
                start: (runs[i].1 as usize, runs[i].0 as usize),
                span: next..next,
                pixels: count[i],
                bounds: [u32::MAX, runs[i].0, 0, 0],
            });
            next += run_count[i];
        }
    }
    let mut flat = vec![(0, 0, 0); next];
    for (run, &root) in runs.iter().zip(roots) {
        let s = slot[root as usize];
        if s != u32::MAX {
            let c = &mut list[s as usize];
            flat[c.span.end] = *run;
            c.span.end += 1;
            c.bounds[0] = c.bounds[0].min(run.1);
            c.bounds[2] = c.bounds[2].max(run.2 - 1);
            c.bounds[3] = run.0;
        }
    }
    Components { list, flat }
}

/// The holes (enclosed light regions) of one 8-connected component given by its runs in raster
/// order: the independent cycles of the graph whose nodes are its runs and whose edges join the
/// runs of consecutive rows that overlap or touch diagonally (edges − runs + 1). A dark
/// component without one holds no marker, whose border encloses its light cells, and no marker
/// joined to others at their corners either, whose light gaps the joins enclose.
pub fn holes(runs: &[Run]) -> usize {
    let mut edges = 0usize;
    for_each_join(runs, |_, _| edges += 1);
    (edges + 1).saturating_sub(runs.len())
}

/// A component cut at its pinches, one erosion at a time.
///
/// Markers whose corners touch other dark squares (a Kalibr AprilGrid's corner squares, an
/// ArUco chessboard's neighbours) join them into one component through necks a few pixels wide
/// at the touching corners. Each [`Pinches::next_level`] erodes the component once more with a
/// 3 × 3 square (so level k is the erosion by a (2k + 1)-px square, which opens every neck
/// narrower than that); the pieces are labelled, traced, and each piece's quad is grown back by
/// the erosion (each side moves out by k(|nₓ| + |n_y|), the square's support along the side's
/// normal), so its corners are as good as an unsplit candidate's for the decoder and the
/// refinement. The erosion and the labelling work on runs, so a level costs in proportion to
/// the component's runs; only pieces large enough to be a marker are traced.
pub struct Pinches<'a> {
    runs: Vec<Run>,
    bounds: [u32; 4],
    level: usize,
    limits: &'a QuadLimits,
    min_pixels: usize,
    image_size: (usize, usize),
}

impl<'a> Pinches<'a> {
    /// Starts from `component` (one of `components`), unsplit.
    pub fn new(
        components: &Components,
        component: &Component,
        limits: &'a QuadLimits,
        min_pixels: usize,
        image_size: (usize, usize),
    ) -> Pinches<'a> {
        Pinches {
            runs: components.runs(component).to_vec(),
            bounds: component.bounds,
            level: 0,
            limits,
            min_pixels,
            image_size,
        }
    }

    /// Erodes once more and returns the quads of the pieces (none once nothing is left).
    pub fn next_level(&mut self) -> Vec<Quad> {
        self.runs = eroded(&self.runs);
        self.level += 1;
        let k = self.level as f64;
        let roots = connect(&self.runs);
        let pieces = grouped(&self.runs, &roots, self.min_pixels);
        let limits = self.limits;
        // The pieces are smaller than the marker by the erosion; the border-distance test is
        // the whole image's, after growing.
        let relaxed = QuadLimits {
            min_border_distance_px: 0.0,
            min_side_px: (limits.min_side_px - 2.0 * k).max(3.0),
            ..limits.clone()
        };
        let max_len = (limits.max_perimeter_rate
            * self.image_size.0.max(self.image_size.1) as f64
            * 2.0) as usize;
        let mut out = Vec::new();
        for piece in &pieces.list {
            let [x0, y0, x1, y1] = piece.bounds;
            let small = relaxed.min_side_px as u32;
            if x1 - x0 + 1 < small || y1 - y0 + 1 < small {
                continue;
            }
            // A piece whose box is the component's shrunk by the erosion on every side is the
            // same outline, thinner, not a part cut off: what held no marker unsplit does not
            // hold one now (and most clutter only shrinks).
            let e = self.level as u32;
            let [a0, b0, a1, b1] = self.bounds;
            if [x0, y0, x1, y1] == [a0 + e, b0 + e, a1.saturating_sub(e), b1.saturating_sub(e)] {
                continue;
            }
            let piece_bounds = piece.bounds;
            let piece = pieces.runs(piece);
            let (local, (ox, oy)) = rasterised(piece);
            let start = (
                (piece[0].1 as i64 - ox) as usize,
                (piece[0].0 as i64 - oy) as usize,
            );
            let Some(boundary) = trace(&local, start, boundary_limit(piece_bounds, max_len)) else {
                continue;
            };
            // A piece still joined to the corners of other squares through necks wider than
            // the erosion is fitted by its sides.
            let size = (local.width, local.height);
            let Some(q) = fit_quad_or_sides(&boundary, &relaxed, size) else {
                continue;
            };
            let shifted = q
                .corners
                .map(|c| Point2::new(c.x + ox as f64, c.y + oy as f64));
            if let Some(quad) = grown(&shifted, k, limits, self.image_size) {
                out.push(quad);
            }
        }
        out
    }

    /// Whether anything is left to erode.
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }
}

/// The erosion of a set of runs (raster order) by a 3 × 3 square, in raster order.
///
/// A pixel survives when its row and the rows above and below are dark from x − 1 to x + 1:
/// each run shrunk by one pixel at both ends, and the three rows' shrunk runs intersected (two
/// sorted merges per row, into buffers reused from row to row).
fn eroded(runs: &[Run]) -> Vec<Run> {
    // Rows as ranges of `runs`.
    let mut rows: Vec<(u32, std::ops::Range<usize>)> = Vec::new();
    let mut i = 0;
    while i < runs.len() {
        let y = runs[i].0;
        let start = i;
        while i < runs.len() && runs[i].0 == y {
            i += 1;
        }
        rows.push((y, start..i));
    }
    let shrunk = |r: &Run| (r.1 + 1, r.2.saturating_sub(1));
    let mut out = Vec::new();
    let mut first: Vec<(u32, u32)> = Vec::new();
    let mut both: Vec<(u32, u32)> = Vec::new();
    for w in rows.windows(3) {
        let [(y0, a), (y1, b), (y2, c)] = [&w[0], &w[1], &w[2]];
        if *y1 != y0 + 1 || *y2 != y1 + 1 {
            continue;
        }
        first.clear();
        intersect_runs(
            runs[a.clone()].iter().map(shrunk),
            runs[b.clone()].iter().map(shrunk),
            &mut first,
        );
        both.clear();
        intersect_runs(
            first.iter().copied(),
            runs[c.clone()].iter().map(shrunk),
            &mut both,
        );
        out.extend(both.iter().map(|&(lo, hi)| (*y1, lo, hi)));
    }
    out
}

/// The non-empty intersections of two sorted lists of half-open x ranges, sorted by x, appended
/// to `out`.
fn intersect_runs(
    a: impl Iterator<Item = (u32, u32)>,
    b: impl Iterator<Item = (u32, u32)>,
    out: &mut Vec<(u32, u32)>,
) {
    let (mut a, mut b) = (a.peekable(), b.peekable());
    while let (Some(&p), Some(&q)) = (a.peek(), b.peek()) {
        let (lo, hi) = (p.0.max(q.0), p.1.min(q.1));
        if lo < hi {
            out.push((lo, hi));
        }
        if p.1 < q.1 {
            a.next();
        } else {
            b.next();
        }
    }
}

/// A piece's runs drawn into a binary image of its bounding box plus a one-pixel margin, and
/// that image's origin in the runs' coordinates.
fn rasterised(piece: &[Run]) -> (Binary, (i64, i64)) {
    let x0 = piece.iter().map(|r| r.1).min().unwrap_or(0) as i64 - 1;
    let x1 = piece.iter().map(|r| r.2).max().unwrap_or(0) as i64 + 1;
    let y0 = piece.first().map_or(0, |r| r.0) as i64 - 1;
    let y1 = piece.last().map_or(0, |r| r.0) as i64 + 2;
    let (w, h) = ((x1 - x0) as usize, (y1 - y0) as usize);
    let mut data = vec![0u8; w * h];
    for &(y, a, b) in piece {
        let row = (y as i64 - y0) as usize * w;
        data[row + (a as i64 - x0) as usize..row + (b as i64 - x0) as usize].fill(1);
    }
    (
        Binary {
            width: w,
            height: h,
            data,
        },
        (x0, y0),
    )
}

/// The quad (clockwise on screen) with each side moved out by `k(|nₓ| + |n_y|)`, or `None`
/// when it is degenerate, too small or too near the image's edge.
fn grown(
    corners: &[Point2<f64>; 4],
    k: f64,
    limits: &QuadLimits,
    image_size: (usize, usize),
) -> Option<Quad> {
    // Each side as a point and a direction, moved along its outward normal (to the left of
    // travel, clockwise on screen with y down).
    let lines: Vec<(Point2<f64>, nalgebra::Vector2<f64>)> = (0..4)
        .map(|i| {
            let d = (corners[(i + 1) % 4] - corners[i]).normalize();
            let n = nalgebra::Vector2::new(d.y, -d.x);
            (corners[i] + n * (k * (n.x.abs() + n.y.abs())), d)
        })
        .collect();
    let mut out = *corners;
    for i in 0..4 {
        let ((p, u), (q, v)) = (lines[(i + 3) % 4], lines[i]);
        let det = v.x * u.y - u.x * v.y;
        if det.abs() < 1e-9 {
            return None;
        }
        let r = q - p;
        let t = (v.x * r.y - r.x * v.y) / det;
        out[i] = p + u * t;
    }
    let (w, h) = image_size;
    let m = limits.min_border_distance_px;
    if out
        .iter()
        .any(|c| !(c.x >= m && c.y >= m && c.x <= w as f64 - 1.0 - m && c.y <= h as f64 - 1.0 - m))
    {
        return None;
    }
    let sides: Vec<f64> = (0..4).map(|i| (out[(i + 1) % 4] - out[i]).norm()).collect();
    if sides.iter().any(|&s| s < limits.min_side_px) {
        return None;
    }
    Some(Quad {
        corners: out,
        perimeter: sides.iter().sum(),
    })
}

/// A horizontal run of dark pixels: (y, x0, x1), x1 exclusive.
pub type Run = (u32, u32, u32);

/// Run-length labelling of the 8-connected dark components: the runs in raster order and, per
/// run, its component's root — the index of the component's first run (top-most, then
/// left-most), so roots are comparable across runs.
pub fn label_runs(binary: &Binary) -> (Vec<Run>, Vec<u32>) {
    let (w, h) = (binary.width, binary.height);
    let mut runs: Vec<Run> = Vec::new();
    // Each run's start is the next dark (1) byte and its end the next light (0) one: memchr's
    // vectorised byte search, so the light majority of an image (the threshold leaves flat areas
    // unclassified) costs a fraction of an instruction per pixel.
    for (y, row) in binary.data.chunks_exact(w.max(1)).take(h).enumerate() {
        let mut x = 0;
        while let Some(x0) = next_byte(row, x, 1) {
            x = next_byte(row, x0, 0).unwrap_or(w);
            runs.push((y as u32, x0 as u32, x as u32));
            if x >= w {
                break;
            }
        }
    }
    let roots = connect(&runs);
    (runs, roots)
}

/// Where the first byte `value` of `row` at or after `from` lies. The next eight bytes are
/// looked at as one word first (a zero-byte test, exact for the lowest byte it flags): a short
/// run or gap, the common case in a textured frame, ends there without a call to memchr, whose
/// setup costs more than eight bytes; a long one goes on with memchr's vectorised search.
fn next_byte(row: &[u8], from: usize, value: u8) -> Option<usize> {
    let rest = row.get(from..)?;
    if let Some(word) = rest.first_chunk::<8>() {
        const ONES: u64 = 0x0101_0101_0101_0101;
        let w = u64::from_le_bytes(*word) ^ (ONES * u64::from(value));
        let zero = w.wrapping_sub(ONES) & !w & (ONES << 7);
        if zero != 0 {
            return Some(from + (zero.trailing_zeros() / 8) as usize);
        }
    }
    memchr::memchr(value, rest).map(|offset| from + offset)
}

/// Per run (raster order), its 8-connected component's root: the index of the component's
/// first run. A run joins every run of the row above that overlaps it or touches it
/// diagonally.
pub fn connect(runs: &[Run]) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..runs.len() as u32).collect();
    // The run being joined and its root, kept as the unions go (no search for it).
    let mut current = (usize::MAX, 0u32);
    for_each_join(runs, |k, i| {
        if current.0 != i {
            current = (i, i as u32);
        }
        let a = find(&mut parent, k as u32);
        if a != current.1 {
            let (lo, hi) = (a.min(current.1), a.max(current.1));
            parent[hi as usize] = lo;
            current.1 = lo;
        }
    });
    (0..runs.len() as u32)
        .map(|i| find(&mut parent, i))
        .collect()
}

/// Calls `join(k, i)` for every run `k` of the row above run `i` that overlaps it or touches it
/// diagonally (runs in raster order), for each `i` in order and its `k`s left to right.
fn for_each_join(runs: &[Run], mut join: impl FnMut(usize, usize)) {
    let mut previous = 0..0; // runs of the row above
    let mut current_start = 0;
    for index in 0..runs.len() {
        let (y, x0, x1) = runs[index];
        if index == 0 || runs[index - 1].0 != y {
            // A new row: the row above is the previous one only when it is y − 1.
            previous = if index > 0 && runs[index - 1].0 + 1 == y {
                current_start..index
            } else {
                index..index
            };
            current_start = index;
        }
        let mut k = previous.start;
        while k < previous.end && runs[k].2 < x0 {
            k += 1;
        }
        // The first candidate for the next run of this row starts here too.
        previous.start = k;
        while k < previous.end && runs[k].1 <= x1 {
            join(k, index);
            k += 1;
        }
    }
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

/// The longest boundary worth tracing for a component with bounding box `bounds` (smallest x
/// and y, largest x and y), at most `max_len`.
///
/// The 8-connected outer boundary of a convex shape has at most about 2(w + h) pixels for a
/// w × h bounding box (an axis-aligned square has exactly that); on the quads the fit accepts
/// the ratio is at most 1.23 on the rendered bench scenes and 1.42 on the real photos in
/// `../shared/realdata` (measured: noise and lens distortion make the outline ragged). Allowing
/// 1.75× plus 8 px stops the tracing of ragged clutter (glare gradients, noise) early, which
/// makes up most of the boundary pixels traced on a cluttered frame, without refusing a quad.
pub fn boundary_limit(bounds: [u32; 4], max_len: usize) -> usize {
    let [x0, y0, x1, y1] = bounds;
    let box_perimeter = 2 * ((x1 - x0 + 1) + (y1 - y0 + 1)) as usize;
    (box_perimeter * 7 / 4 + 8).min(max_len)
}

/// Traces the outer boundary of the component containing `start` (its first raster pixel),
/// clockwise on screen; stops after `max_len` pixels (then returns `None`).
pub fn trace(binary: &Binary, start: (usize, usize), max_len: usize) -> Option<Vec<(i64, i64)>> {
    let (w, h) = (binary.width, binary.height);
    let data = &binary.data;
    // One unsigned comparison per coordinate covers both image edges.
    let dark = |x: i64, y: i64| {
        (x as u64) < w as u64 && (y as u64) < h as u64 && data[y as usize * w + x as usize] == 1
    };
    // Away from the image's edge every neighbour exists: look them up by index offset.
    let offsets = DIRS.map(|(dx, dy)| dx as isize + dy as isize * w as isize);
    let s = (start.0 as i64, start.1 as i64);
    let mut boundary = Vec::with_capacity(max_len.min(4096) + 1);
    boundary.push(s);
    // The first raster pixel has only light neighbours to its west and north: start there.
    let mut dir = 4usize;
    let mut current = s;
    let mut second: Option<(i64, i64)> = None;
    loop {
        let (x, y) = current;
        let inside = x > 0 && y > 0 && x + 1 < w as i64 && y + 1 < h as i64;
        let mut found = None;
        if inside {
            let at = y as usize * w + x as usize;
            for k in 0..8 {
                let d = (dir + k) & 7;
                if data[at.wrapping_add_signed(offsets[d])] == 1 {
                    found = Some(((x + DIRS[d].0, y + DIRS[d].1), d));
                    break;
                }
            }
        } else {
            for k in 0..8 {
                let d = (dir + k) & 7;
                let (dx, dy) = DIRS[d];
                if dark(x + dx, y + dy) {
                    found = Some(((x + dx, y + dy), d));
                    break;
                }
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
        dir = (d + 5) & 7;
    }
}

/// A closed boundary's points, the point farthest from their centroid (`i0`) and the point
/// farthest from that (`i2`): both vertices of a convex outline, where [`fit_quad`] and
/// [`fit_sides`] start.
struct Outline {
    pts: Vec<Point2<f64>>,
    i0: usize,
    i2: usize,
}

impl Outline {
    fn of(boundary: &[(i64, i64)]) -> Outline {
        let n = boundary.len();
        let pts: Vec<Point2<f64>> = boundary
            .iter()
            .map(|&(x, y)| Point2::new(x as f64, y as f64))
            .collect();
        let centroid = pts
            .iter()
            .fold(Point2::origin(), |acc, p| acc + p.coords / n as f64);
        let i0 = farthest_point(&pts, centroid);
        let i2 = farthest_point(&pts, pts[i0]);
        Outline { pts, i0, i2 }
    }
}

/// The index of the boundary point farthest from `from` (the last of equals, as
/// `Iterator::max_by`).
fn farthest_point(pts: &[Point2<f64>], from: Point2<f64>) -> usize {
    let mut best = (f64::NEG_INFINITY, 0);
    for (i, p) in pts.iter().enumerate() {
        let d = (p.x - from.x) * (p.x - from.x) + (p.y - from.y) * (p.y - from.y);
        if d >= best.0 {
            best = (d, i);
        }
    }
    best.1
}

/// The farthest point from the chord `from`–`to` on the closed boundary `pts` walked from `from`
/// to `to` (exclusive), and its distance: the largest |cross product| with the chord, divided by
/// its length once; the walk is two plain ranges, without a wrap test per point. `(-1, from)`
/// when the walk is empty.
fn farthest_from_chord(pts: &[Point2<f64>], from: usize, to: usize) -> (f64, usize) {
    let n = pts.len();
    let (a, b) = (pts[from], pts[to]);
    let ab = b - a;
    let len = ab.norm();
    let first = if from + 1 == n { 0 } else { from + 1 };
    let (head, tail) = if first <= to {
        (first..to, 0..0)
    } else {
        (first..n, 0..to)
    };
    let mut best = (-1.0, from);
    if len < 1e-12 {
        for i in head.clone().chain(tail.clone()) {
            let d = (pts[i] - a).norm();
            if d > best.0 {
                best = (d, i);
            }
        }
        return best;
    }
    // Two passes: the largest |cross product| in four independent lanes (which the compiler
    // vectorises), then the first point that reaches it. The boundary's coordinates are whole
    // pixels, so every product and difference is an exact integer in f64 and the value found
    // is the same whatever the order.
    let cross = |p: &Point2<f64>| ((p.x - a.x) * ab.y - (p.y - a.y) * ab.x).abs();
    let largest = |s: &[Point2<f64>]| {
        let mut lanes = [-1.0f64; 4];
        let chunks = s.chunks_exact(4);
        for p in chunks.remainder() {
            lanes[0] = lanes[0].max(cross(p));
        }
        for chunk in chunks {
            for (lane, p) in lanes.iter_mut().zip(chunk) {
                let c = cross(p);
                *lane = if c > *lane { c } else { *lane };
            }
        }
        lanes[0].max(lanes[1]).max(lanes[2].max(lanes[3]))
    };
    // The head runs from `first`, the tail from 0.
    let (head, tail) = (&pts[head], &pts[tail]);
    let most = largest(head).max(largest(tail));
    if most < 0.0 {
        return best;
    }
    let at = match head.iter().position(|p| cross(p) == most) {
        Some(k) => first + k,
        None => tail.iter().position(|p| cross(p) == most).unwrap_or(0),
    };
    (most / len, at)
}

/// The fewest boundary points [`fit_quad`] fits.
const QUAD_MIN_POINTS: usize = 8;

/// Fits a quad to a closed boundary, or `None` when it is not a square seen in perspective.
pub fn fit_quad(
    boundary: &[(i64, i64)],
    limits: &QuadLimits,
    image_size: (usize, usize),
) -> Option<Quad> {
    if boundary.len() < QUAD_MIN_POINTS {
        return None;
    }
    quad_of(&Outline::of(boundary), limits, image_size)
}

/// [`fit_quad`], and where it finds none [`fit_sides`], on one outline of the boundary.
pub fn fit_quad_or_sides(
    boundary: &[(i64, i64)],
    limits: &QuadLimits,
    image_size: (usize, usize),
) -> Option<Quad> {
    if boundary.len() < QUAD_MIN_POINTS {
        return None;
    }
    let outline = Outline::of(boundary);
    quad_of(&outline, limits, image_size).or_else(|| {
        (boundary.len() >= SIDES_MIN_POINTS)
            .then(|| sides_of(&outline, limits, image_size))
            .flatten()
    })
}

/// [`fit_quad`] on the boundary's outline.
fn quad_of(outline: &Outline, limits: &QuadLimits, image_size: (usize, usize)) -> Option<Quad> {
    // Two corners: the point farthest from the centroid, and the point farthest from it (both
    // are vertices of a convex outline). Seen head-on they span a diagonal, and the other two
    // corners are the farthest points on each side of it.
    let Outline { pts, i0, i2 } = outline;
    let (pts, i0, i2) = (pts.as_slice(), *i0, *i2);
    let farthest = |from: usize, to: usize| farthest_from_chord(pts, from, to);
    let ((d1, i1), (d3, i3)) = (farthest(i0, i2), farthest(i2, i0));
    let diagonal = [i0, i1, i2, i3];
    if let Some(quad) = quad_at(diagonal, pts, limits, image_size) {
        return Some(quad);
    }
    // Under strong perspective the longest side can be longer than the diagonals, and i0, i2
    // adjacent corners: split as Douglas–Peucker does, twice adding the point farthest from the
    // chord of its stretch of boundary. Adjacent corners leave one side of their chord straight
    // (its boundary within the deviation a side is allowed); where both sides bulge, i0–i2 is a
    // diagonal, the splits would add i1 and i3 again, and only the polishing below is left.
    let chord = (pts[i2] - pts[i0]).norm();
    let mut idx = if d1.min(d3) > limits.max_side_deviation * chord + 1.5 {
        diagonal
    } else {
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
        [idx[0], idx[1], idx[2], idx[3]]
    };
    // A split point can land anywhere along a side nearly parallel to its chord: move each
    // corner to the point farthest from the chord of its neighbours, which a true corner is,
    // until none moves.
    // A corner is looked at again only when one of its neighbours has moved since.
    let mut stale = [true; 4];
    for _ in 0..4 {
        let mut moved = false;
        for k in 0..4 {
            if !stale[k] {
                continue;
            }
            stale[k] = false;
            let (d, at) = farthest(idx[(k + 3) % 4], idx[(k + 1) % 4]);
            if d > 0.0 && at != idx[k] {
                idx[k] = at;
                moved = true;
                stale[(k + 1) % 4] = true;
                stale[(k + 3) % 4] = true;
            }
        }
        if !moved {
            break;
        }
    }
    if idx == diagonal {
        return None;
    }
    quad_at(idx, pts, limits, image_size)
}

/// The tolerance (px) of the polygon [`fit_sides`] draws through an outline: a ragged edge of
/// noise stays one side, an ear at a corner is cut off.
const SIDES_TOLERANCE_PX: f64 = 2.0;

/// The most vertices that polygon may have (measured: the AprilGrid tags it fits have 8–18, and
/// most clutter far more or under 8).
const SIDES_MAX_VERTICES: usize = 24;

/// Consecutive stretches of that polygon whose chords turn by less than this (degrees) are one
/// side.
const SIDES_MERGE_DEG: f64 = 20.0;

/// A side's stretch may end this far (as a share of the side) from the corner its line meets
/// the next side's at: the ear another dark square makes there.
const SIDES_MAX_GAP: f64 = 0.3;

/// Fits a quad to an outline whose corners carry ears (the corners of other dark squares that
/// touch the marker's, as an AprilGrid's corner squares do, joined through necks too wide to
/// cut), or `None`. The outline is drawn as a polygon (Douglas–Peucker, [`SIDES_TOLERANCE_PX`]),
/// its nearly collinear stretches joined, and its four longest stretches taken as the sides:
/// the quad's corners are where the lines fitted to them meet. Each stretch must hug its line as
/// [`fit_quad`]'s sides do, and end within [`SIDES_MAX_GAP`] of its corners.
pub fn fit_sides(
    boundary: &[(i64, i64)],
    limits: &QuadLimits,
    image_size: (usize, usize),
) -> Option<Quad> {
    if boundary.len() < SIDES_MIN_POINTS {
        return None;
    }
    sides_of(&Outline::of(boundary), limits, image_size)
}

/// The fewest boundary points [`fit_sides`] fits.
const SIDES_MIN_POINTS: usize = 16;

/// [`fit_sides`] on the boundary's outline.
fn sides_of(outline: &Outline, limits: &QuadLimits, image_size: (usize, usize)) -> Option<Quad> {
    let Outline { pts, i0, i2 } = outline;
    let (pts, i0, i2) = (pts.as_slice(), *i0, *i2);
    let n = pts.len();
    // Douglas–Peucker on the two arcs between them; an outline that needs more than
    // [`SIDES_MAX_VERTICES`] vertices is clutter, not four sides and their ears.
    let mut vertices = vec![i0];
    let mut stack = vec![(i2, i0), (i0, i2)];
    while let Some((a, b)) = stack.pop() {
        let (d, at) = farthest_from_chord(pts, a, b);
        if d > SIDES_TOLERANCE_PX {
            if vertices.len() + stack.len() >= SIDES_MAX_VERTICES {
                return None;
            }
            stack.push((at, b));
            stack.push((a, at));
        } else if b != i0 {
            vertices.push(b);
        }
    }
    // Stretches (start, end) in boundary order, nearly collinear neighbours joined.
    let direction = |a: usize, b: usize| (pts[b] - pts[a]).normalize();
    let mut stretches: Vec<(usize, usize)> = (0..vertices.len())
        .map(|k| (vertices[k], vertices[(k + 1) % vertices.len()]))
        .collect();
    let max_cos = SIDES_MERGE_DEG.to_radians().cos();
    let mut k = 0;
    while stretches.len() > 4 && k < stretches.len() {
        let next = (k + 1) % stretches.len();
        let (a, b) = (stretches[k], stretches[next]);
        if direction(a.0, a.1).dot(&direction(b.0, b.1)) > max_cos {
            stretches[k] = (a.0, b.1);
            stretches.remove(next);
            if next < k {
                k -= 1;
            }
        } else {
            k += 1;
        }
    }
    if stretches.len() < 4 {
        return None;
    }
    let span = |(a, b): (usize, usize)| if b > a { b - a } else { b + n - a };
    let chord = |(a, b): (usize, usize)| (pts[b] - pts[a]).norm();
    let mut order: Vec<usize> = (0..stretches.len()).collect();
    order.sort_by(|&x, &y| chord(stretches[y]).total_cmp(&chord(stretches[x])));
    let mut chosen = [order[0], order[1], order[2], order[3]];
    chosen.sort_unstable();
    let sides = chosen.map(|k| stretches[k]);
    let mut side = Vec::new();
    let mut lines = Vec::with_capacity(4);
    for &(a, b) in &sides {
        let len = span((a, b));
        let skip = (len as f64 * 0.15).ceil() as usize;
        side.clear();
        side.extend((skip..len.saturating_sub(skip)).map(|t| pts[(a + t) % n]));
        lines.push(super::refine::fit_line(&side)?);
    }
    let mut corners = [Point2::origin(); 4];
    for (k, corner) in corners.iter_mut().enumerate() {
        *corner = super::refine::intersect(&lines[(k + 3) % 4], &lines[k])?;
    }
    let mut perimeter = 0.0;
    for k in 0..4 {
        let (c0, c1) = (corners[k], corners[(k + 1) % 4]);
        let len = (c1 - c0).norm();
        perimeter += len;
        if !len.is_finite() || len < limits.min_side_px {
            return None;
        }
        // The stretch ends near the corners of its side, and hugs the line between them.
        let (a, b) = sides[k];
        if (pts[a] - c0).norm() > SIDES_MAX_GAP * len || (pts[b] - c1).norm() > SIDES_MAX_GAP * len
        {
            return None;
        }
        let allowed = (limits.max_side_deviation * len + 1.5) * len;
        let d = c1 - c0;
        for t in 0..=span((a, b)) {
            let p = pts[(a + t) % n];
            if ((p.x - c0.x) * d.y - (p.y - c0.y) * d.x).abs() > allowed {
                return None;
            }
        }
    }
    let (w, h) = image_size;
    if perimeter > limits.max_perimeter_rate * w.max(h) as f64 {
        return None;
    }
    let corners = in_perspective(corners, limits, image_size)?;
    Some(Quad { corners, perimeter })
}

/// `corners` clockwise on screen, or `None` when they are not those of a square seen in
/// perspective (convex, and as [`shape_holds`] asks).
fn in_perspective(
    corners: [Point2<f64>; 4],
    limits: &QuadLimits,
    image_size: (usize, usize),
) -> Option<[Point2<f64>; 4]> {
    let corners = turned(corners, reversed(&corners)?);
    shape_holds(&corners, limits, image_size).then_some(corners)
}

/// Whether convex `corners` run anticlockwise on screen (y down: negative cross products), so
/// that [`turned`] must reverse them; `None` when they are not convex.
fn reversed(corners: &[Point2<f64>; 4]) -> Option<bool> {
    let cross = |o: Point2<f64>, a: Point2<f64>, b: Point2<f64>| {
        (a - o).x * (b - o).y - (a - o).y * (b - o).x
    };
    let signs = [0, 1, 2, 3].map(|k| cross(corners[k], corners[(k + 1) % 4], corners[(k + 2) % 4]));
    if signs.iter().all(|&s| s > 0.0) {
        Some(false)
    } else if signs.iter().all(|&s| s < 0.0) {
        Some(true)
    } else {
        None
    }
}

/// `corners` in the opposite order from the same first corner when `reverse`.
fn turned(corners: [Point2<f64>; 4], reverse: bool) -> [Point2<f64>; 4] {
    if reverse {
        [corners[0], corners[3], corners[2], corners[1]]
    } else {
        corners
    }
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
        // |cross(p − a, b − a)| / len > allowed, without a division per point.
        let (ab, limit) = (b - a, allowed * len);
        let mut i = idx[k];
        while i != idx[(k + 1) % 4] {
            let p = pts[i];
            if ((p.x - a.x) * ab.y - (p.y - a.y) * ab.x).abs() > limit {
                return None;
            }
            i += 1;
            if i == n {
                i = 0;
            }
        }
    }
    let (w, h) = image_size;
    if perimeter > limits.max_perimeter_rate * w.max(h) as f64 {
        return None;
    }
    // Convex, clockwise on screen, sides in proportion. The tests judge the boundary's own
    // points; the quad reported has the fitted corners.
    let reverse = reversed(&corners)?;
    if !shape_holds(&turned(corners, reverse), limits, image_size) {
        return None;
    }
    let fitted = turned(fitted_corners(idx, pts, corners), reverse);
    Some(Quad {
        corners: fitted,
        perimeter,
    })
}

/// Whether clockwise `corners` are those of a square seen in perspective: its sides in
/// proportion, no interior angle under the limit, every corner away from the image's edge.
fn shape_holds(
    corners: &[Point2<f64>; 4],
    limits: &QuadLimits,
    image_size: (usize, usize),
) -> bool {
    let (w, h) = image_size;
    let sides: Vec<f64> = (0..4)
        .map(|k| (corners[(k + 1) % 4] - corners[k]).norm())
        .collect();
    let (lo, hi) = sides
        .iter()
        .fold((f64::MAX, 0.0f64), |(l, h), &s| (l.min(s), h.max(s)));
    if lo / hi < limits.min_side_ratio {
        return false;
    }
    // cos θ of each interior angle, θ between the sides leaving the corner.
    let min_cos = limits.min_corner_angle_deg.to_radians().cos();
    if (0..4).any(|k| {
        let (prev, next) = (
            corners[(k + 3) % 4] - corners[k],
            corners[(k + 1) % 4] - corners[k],
        );
        prev.dot(&next) > min_cos * prev.norm() * next.norm()
    }) {
        return false;
    }
    let m = limits.min_border_distance_px;
    corners
        .iter()
        .all(|c| c.x >= m && c.y >= m && c.x <= w as f64 - 1.0 - m && c.y <= h as f64 - 1.0 - m)
}

/// The quad's corners where the lines fitted to its sides meet, in place of the boundary points
/// at `idx` (`vertices`): the boundary rounds a blurred or pixelated corner off, pulling its
/// vertex up to a pixel inside, a third of a cell on a marker of 3 px per cell. Each side's line
/// is the total least-squares fit to the middle 70 % of its stretch of boundary (the ends bend
/// into the rounded corners). A side of fewer than 3 such points, or a corner that would move
/// more than 3 px (lines nearly parallel), keeps its vertex.
fn fitted_corners(
    idx: [usize; 4],
    pts: &[Point2<f64>],
    vertices: [Point2<f64>; 4],
) -> [Point2<f64>; 4] {
    const KEEP: f64 = 0.15;
    const MAX_MOVE_PX: f64 = 3.0;
    let n = pts.len();
    let mut side = Vec::new();
    let lines = std::array::from_fn::<_, 4, _>(|k| {
        let (a, b) = (idx[k], idx[(k + 1) % 4]);
        let len = if b >= a { b - a } else { b + n - a };
        let skip = (len as f64 * KEEP).ceil() as usize;
        side.clear();
        side.extend((skip..len.saturating_sub(skip)).map(|t| pts[(a + t) % n]));
        super::refine::fit_line(&side)
    });
    let mut out = vertices;
    for k in 0..4 {
        if let (Some(before), Some(after)) = (&lines[(k + 3) % 4], &lines[k])
            && let Some(c) = super::refine::intersect(before, after)
            && (c - vertices[k]).norm() <= MAX_MOVE_PX
        {
            out[k] = c;
        }
    }
    out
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
        // The sides' fitted lines meet at the corner pixels (rounding error only).
        assert!(
            (xs[0] - 10.0).abs() < 1e-9 && (xs[3] - 29.0).abs() < 1e-9,
            "{xs:?}"
        );
        let cross = (q.corners[1] - q.corners[0]).perp(&(q.corners[2] - q.corners[1]));
        assert!(cross > 0.0, "clockwise on screen");
    }

    /// A 30 px square with a 9 px square overlapping each corner by 3 px in x and y: an
    /// AprilGrid tag whose corner squares are joined to it by necks 3 px wide.
    fn eared_square() -> Binary {
        let (w, h) = (80usize, 80usize);
        let mut data = vec![0u8; w * h];
        let mut fill = |x0: usize, y0: usize, side: usize| {
            for y in y0..y0 + side {
                for x in x0..x0 + side {
                    data[y * w + x] = 1;
                }
            }
        };
        fill(20, 20, 30);
        for (x, y) in [(14, 14), (47, 14), (47, 47), (14, 47)] {
            fill(x, y, 9);
        }
        Binary {
            width: w,
            height: h,
            data,
        }
    }

    #[test]
    fn a_square_with_ears_at_its_corners_is_fitted_by_its_sides() {
        let b = eared_square();
        let start = components(&b, 10)[0];
        let boundary = trace(&b, start, 10_000).unwrap();
        let limits = QuadLimits::default();
        assert!(
            fit_quad(&boundary, &limits, (80, 80)).is_none(),
            "the ears bend the outline away from the corners' chords"
        );
        let q = fit_sides(&boundary, &limits, (80, 80)).expect("four sides");
        // The square's corner pixels; the sides' lines run through the boundary pixels' centres,
        // so only the pixelisation of the stretches' ends is left (under 0.5 px).
        let truth = [(20.0, 20.0), (49.0, 20.0), (49.0, 49.0), (20.0, 49.0)];
        for (x, y) in truth {
            let nearest = q
                .corners
                .iter()
                .map(|c| (c - Point2::new(x, y)).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 0.5,
                "corner ({x}, {y}) missed by {nearest:.2} px: {q:?}"
            );
        }
        let cross = (q.corners[1] - q.corners[0]).perp(&(q.corners[2] - q.corners[1]));
        assert!(cross > 0.0, "clockwise on screen");
    }

    /// A `w` × `h` binary image, dark where `inside`.
    fn binary_of(w: usize, h: usize, inside: &dyn Fn(usize, usize) -> bool) -> Binary {
        Binary {
            width: w,
            height: h,
            data: (0..w * h).map(|i| u8::from(inside(i % w, i / w))).collect(),
        }
    }

    #[test]
    fn shapes_that_are_not_a_square_with_ears_are_not_fitted_by_their_sides() {
        let limits = QuadLimits::default();
        // A plus sign (its arms are long straight stretches, but end far from where their lines
        // meet) and an L.
        let shape = |inside: &dyn Fn(usize, usize) -> bool| {
            let (w, h) = (80usize, 80usize);
            let b = binary_of(w, h, inside);
            let start = components(&b, 10)[0];
            let boundary = trace(&b, start, 10_000).unwrap();
            fit_sides(&boundary, &limits, (w, h))
        };
        let plus = |x: usize, y: usize| {
            ((30..50).contains(&x) && (10..70).contains(&y))
                || ((10..70).contains(&x) && (30..50).contains(&y))
        };
        let l = |x: usize, y: usize| {
            ((10..30).contains(&x) && (10..70).contains(&y))
                || ((10..70).contains(&x) && (50..70).contains(&y))
        };
        assert!(shape(&plus).is_none(), "plus: {:?}", shape(&plus));
        assert!(shape(&l).is_none(), "L: {:?}", shape(&l));
    }

    #[test]
    fn the_holes_of_a_component_are_counted_from_its_runs() {
        let count = |inside: &dyn Fn(usize, usize) -> bool| {
            let b = binary_of(40, 40, inside);
            let comps = labelled_components(&b, 1);
            assert_eq!(comps.list.len(), 1);
            holes(comps.runs(&comps.list[0]))
        };
        let square = |x: usize, y: usize| (5..30).contains(&x) && (5..30).contains(&y);
        assert_eq!(count(&square), 0);
        // A frame around one light cell, and around four (a marker's border and cells).
        let frame =
            |x: usize, y: usize| square(x, y) && !((10..25).contains(&x) && (10..25).contains(&y));
        assert_eq!(count(&frame), 1);
        let marker = |x: usize, y: usize| {
            square(x, y)
                && !(((10..15).contains(&x) || (20..25).contains(&x))
                    && ((10..15).contains(&y) || (20..25).contains(&y)))
        };
        assert_eq!(count(&marker), 4);
        // Two squares meeting diagonally at one corner pixel enclose nothing; a diagonal
        // ring of pixels encloses its middle (8-connected dark, 4-connected light).
        let corners = |x: usize, y: usize| {
            ((5..15).contains(&x) && (5..15).contains(&y))
                || ((15..25).contains(&x) && (15..25).contains(&y))
        };
        assert_eq!(count(&corners), 0);
        let diamond = |x: usize, y: usize| x.abs_diff(20) + y.abs_diff(20) == 5;
        assert_eq!(count(&diamond), 1);
    }

    #[test]
    fn the_next_byte_of_a_value_is_found_as_a_plain_search_finds_it() {
        // Rows of every length around the word's eight bytes, with runs and gaps of 1-20
        // bytes, and bytes other than 0 and 1 (which the zero-byte test must not confuse).
        use rand_core::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12345);
        let mut next = || rng.next_u64() as usize;
        for len in 0..40 {
            for _ in 0..50 {
                let mut row = Vec::with_capacity(len);
                while row.len() < len {
                    let value = [0u8, 1, 1, 0, 2, 255][next() % 6];
                    let run = 1 + next() % 20;
                    row.extend(std::iter::repeat_n(value, run.min(len - row.len())));
                }
                for from in 0..=len + 1 {
                    for value in [0u8, 1] {
                        let plain = row
                            .get(from..)
                            .and_then(|rest| rest.iter().position(|&v| v == value))
                            .map(|k| from + k);
                        assert_eq!(next_byte(&row, from, value), plain, "{row:?} from {from}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_farthest_point_from_a_chord_is_the_first_a_plain_walk_finds() {
        // Closed "boundaries" of whole-pixel points (with many equal distances, so that which
        // of equals is returned is tested), every chord of them: the lanes and the second pass
        // must give the point and the distance of one walk that keeps the first maximum.
        use rand_core::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(777);
        for n in 2..30 {
            for _ in 0..20 {
                let pts: Vec<Point2<f64>> = (0..n)
                    .map(|_| {
                        let v = rng.next_u64();
                        Point2::new((v % 9) as f64, ((v >> 8) % 9) as f64)
                    })
                    .collect();
                for from in 0..n {
                    for to in 0..n {
                        let (a, b) = (pts[from], pts[to]);
                        let len = (b - a).norm();
                        let mut plain = (-1.0, from);
                        let mut i = (from + 1) % n;
                        while i != to {
                            let p = pts[i];
                            let d = if len < 1e-12 {
                                (p - a).norm()
                            } else {
                                ((p.x - a.x) * (b.y - a.y) - (p.y - a.y) * (b.x - a.x)).abs() / len
                            };
                            if d > plain.0 {
                                plain = (d, i);
                            }
                            i = (i + 1) % n;
                        }
                        let got = farthest_from_chord(&pts, from, to);
                        // The same products of whole numbers and one division: equal to the bit.
                        assert_eq!(got, plain, "{pts:?} {from} -> {to}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_square_seen_almost_edge_on_is_refused() {
        // Rhombi 60 px long: a square tilted about its diagonal, foreshortened until its end
        // corners measure `angle`.
        let quad = |angle: f64, limits: &QuadLimits| {
            let (w, h) = (100usize, 60usize);
            let half = 30.0 * (angle.to_radians() / 2.0).tan();
            let mut data = vec![0u8; w * h];
            for y in 0..h {
                for x in 0..w {
                    let (dx, dy) = ((x as f64 - 50.0).abs(), (y as f64 - 30.0).abs());
                    if dx / 30.0 + dy / half <= 1.0 {
                        data[y * w + x] = 1;
                    }
                }
            }
            let b = Binary {
                width: w,
                height: h,
                data,
            };
            let start = components(&b, 10)[0];
            fit_quad(&trace(&b, start, 10_000).unwrap(), limits, (w, h))
        };
        let any_angle = QuadLimits {
            min_corner_angle_deg: 0.0,
            ..QuadLimits::default()
        };
        assert!(
            quad(20.0, &any_angle).is_some(),
            "a quad without the angle limit"
        );
        assert!(quad(20.0, &QuadLimits::default()).is_none(), "20° corners");
        assert!(quad(40.0, &QuadLimits::default()).is_some(), "40° corners");
    }

    #[test]
    fn rounded_corners_are_put_back_where_the_sides_meet() {
        // The 20 × 20 square with its corners cut by a triangle of 3 pixels each, as a blurred
        // threshold rounds them: the boundary's vertices sit inside, the sides' lines do not.
        let mut b = square_binary(60, 50, 10, 12, 20);
        for (cx, cy, sx, sy) in [
            (10i64, 12i64, 1, 1),
            (29, 12, -1, 1),
            (29, 31, -1, -1),
            (10, 31, 1, -1),
        ] {
            for dy in 0..2i64 {
                for dx in 0..2 - dy {
                    b.data[((cy + sy * dy) * 60 + cx + sx * dx) as usize] = 0;
                }
            }
        }
        let comps = components(&b, 10);
        let boundary = trace(&b, comps[0], 10_000).unwrap();
        let q = fit_quad(&boundary, &QuadLimits::default(), (60, 50)).unwrap();
        for truth in [(10.0, 12.0), (29.0, 12.0), (29.0, 31.0), (10.0, 31.0)] {
            let nearest = q
                .corners
                .iter()
                .map(|c| (c.x - truth.0).hypot(c.y - truth.1))
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-9, "corner {truth:?}: {:?}", q.corners);
        }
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

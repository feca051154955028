//! Planar geometry shared by designs and exporters: points, regions with holes, and the exact
//! outlines of sets of grid cells.
//!
//! Units are whatever the caller uses (millimetres for designs). Orientation convention, y up:
//! a region's outer ring runs counter-clockwise and its holes clockwise, so the region is always
//! on the left of its edges.

/// A point in the plane (x right, y up), an alias of nalgebra's point so that the whole crate
/// shares one set of geometry types.
pub type Point = nalgebra::Point2<f64>;

/// A polygon with holes: one outer ring (counter-clockwise) and any number of holes (clockwise).
/// Rings are closed implicitly (the last point connects to the first).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The outer boundary, counter-clockwise.
    pub outer: Vec<Point>,
    /// Holes, each clockwise.
    pub holes: Vec<Vec<Point>>,
}

impl Region {
    /// An axis-aligned rectangle from its lower-left corner and size.
    pub fn rectangle(x: f64, y: f64, width: f64, height: f64) -> Region {
        Region {
            outer: vec![
                Point::new(x, y),
                Point::new(x + width, y),
                Point::new(x + width, y + height),
                Point::new(x, y + height),
            ],
            holes: Vec::new(),
        }
    }

    /// Area of the region (outer minus holes).
    pub fn area(&self) -> f64 {
        signed_area(&self.outer) + self.holes.iter().map(|h| signed_area(h)).sum::<f64>()
    }

    /// The same region moved by (`dx`, `dy`).
    pub fn translated(&self, dx: f64, dy: f64) -> Region {
        let shift = |ring: &Vec<Point>| {
            ring.iter()
                .map(|p| Point::new(p.x + dx, p.y + dy))
                .collect()
        };
        Region {
            outer: shift(&self.outer),
            holes: self.holes.iter().map(shift).collect(),
        }
    }
}

/// Signed area of a closed ring: positive when counter-clockwise (y up).
pub fn signed_area(ring: &[Point]) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        / 2.0
}

/// Whether `p` is inside the closed ring (even-odd rule; points on the boundary are undefined).
pub fn ring_contains(ring: &[Point], p: Point) -> bool {
    let n = ring.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
            inside = !inside;
        }
    }
    inside
}

/// The exact outlines of the cells of a `rows × cols` grid for which `filled(row, col)` holds.
///
/// Row 0 is the top row. Cell (row, col) covers x ∈ [x0 + col·s, x0 + (col+1)·s] and
/// y ∈ [y0 + (rows−1−row)·s, y0 + (rows−row)·s], so (`x0`, `y0`) is the grid's lower-left
/// corner and `s` the cell size. Each returned region is one **edge-connected** set of filled
/// cells: cells that touch only at a corner become separate regions (their rings share that
/// vertex but no edge). Holes (enclosed unfilled cells) are attached to the region around them.
/// Rings have no collinear vertices. The order of regions is deterministic (by their first
/// vertex, bottom-up then left-to-right).
pub fn grid_regions(
    rows: usize,
    cols: usize,
    x0: f64,
    y0: f64,
    cell: f64,
    filled: impl Fn(usize, usize) -> bool,
) -> Vec<Region> {
    let xs: Vec<f64> = (0..=cols).map(|i| x0 + i as f64 * cell).collect();
    let ys: Vec<f64> = (0..=rows).map(|j| y0 + j as f64 * cell).collect();
    grid_regions_on(&xs, &ys, filled)
}

/// [`grid_regions`] on a rectilinear grid with arbitrary lines: column `col` spans
/// `xs[col]..xs[col+1]` and row `row` (0 at the top) spans `ys[rows−1−row]..ys[rows−row]`, with
/// `xs` and `ys` increasing. Vertices are exactly the given coordinates, so regions computed on
/// one grid share their vertices bit for bit.
pub fn grid_regions_on(
    xs: &[f64],
    ys: &[f64],
    filled: impl Fn(usize, usize) -> bool,
) -> Vec<Region> {
    let cols = xs.len().saturating_sub(1);
    let rows = ys.len().saturating_sub(1);
    use std::collections::BTreeMap;
    // Lattice vertices (i, j): i = column line 0..=cols (x), j = row line from the bottom 0..=rows.
    // Directed boundary edges, keyed by start vertex, with the filled cell on the left.
    let mut edges: BTreeMap<(i64, i64), Vec<(i64, i64)>> = BTreeMap::new();
    let is_filled = |c: i64, r_from_bottom: i64| {
        c >= 0
            && r_from_bottom >= 0
            && (c as usize) < cols
            && (r_from_bottom as usize) < rows
            && filled(rows - 1 - r_from_bottom as usize, c as usize)
    };
    for j in 0..rows as i64 {
        for i in 0..cols as i64 {
            if !is_filled(i, j) {
                continue;
            }
            // Counter-clockwise edges of the cell whose neighbour across them is empty.
            if !is_filled(i, j - 1) {
                edges.entry((i, j)).or_default().push((i + 1, j));
            }
            if !is_filled(i + 1, j) {
                edges.entry((i + 1, j)).or_default().push((i + 1, j + 1));
            }
            if !is_filled(i, j + 1) {
                edges.entry((i + 1, j + 1)).or_default().push((i, j + 1));
            }
            if !is_filled(i - 1, j) {
                edges.entry((i, j + 1)).or_default().push((i, j));
            }
        }
    }
    // Chain edges into loops; at a vertex with two ways out, turn left (keeps the filled cells
    // on either side of a corner contact in separate loops).
    let mut loops: Vec<Vec<(i64, i64)>> = Vec::new();
    while let Some((&start, _)) = edges.iter().next() {
        let mut ring = vec![start];
        let mut from = start;
        let mut to = take_edge(&mut edges, from, None);
        while to != start {
            ring.push(to);
            let direction = (to.0 - from.0, to.1 - from.1);
            from = to;
            to = take_edge(&mut edges, from, Some(direction));
        }
        loops.push(simplify(&ring));
    }
    let to_points = |ring: &[(i64, i64)]| -> Vec<Point> {
        ring.iter()
            .map(|&(i, j)| Point::new(xs[i as usize], ys[j as usize]))
            .collect()
    };
    let lattice_area = |ring: &[(i64, i64)]| -> i64 {
        let n = ring.len();
        (0..n)
            .map(|k| {
                let (a, b) = (ring[k], ring[(k + 1) % n]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<i64>()
    };
    let (outers, holes): (Vec<_>, Vec<_>) = loops.into_iter().partition(|r| lattice_area(r) > 0);
    let mut regions: Vec<(i64, Region)> = outers
        .iter()
        .map(|r| {
            (
                lattice_area(r),
                Region {
                    outer: to_points(r),
                    holes: Vec::new(),
                },
            )
        })
        .collect();
    for hole in &holes {
        // The centre of that empty cell is inside the hole and never on a grid line, so
        // containment is unambiguous.
        let (a, b) = (hole[0], hole[1 % hole.len()]);
        let (dx, dy) = ((b.0 - a.0).signum(), (b.1 - a.1).signum());
        // The empty cell on the right of the hole's first edge (the filled one is on its left).
        let (ci, cj) = match (dx, dy) {
            (1, 0) => (a.0, a.1 - 1),
            (-1, 0) => (a.0 - 1, a.1),
            (0, 1) => (a.0, a.1),
            _ => (a.0 - 1, a.1 - 1),
        };
        let mid = |lines: &[f64], k: i64| 0.5 * (lines[k as usize] + lines[k as usize + 1]);
        let probe = Point::new(mid(xs, ci), mid(ys, cj));
        let owner = regions
            .iter_mut()
            .filter(|(_, region)| ring_contains(&region.outer, probe))
            .min_by_key(|(area, _)| *area);
        if let Some((_, region)) = owner {
            region.holes.push(to_points(hole));
        }
    }
    regions.into_iter().map(|(_, r)| r).collect()
}

/// Removes the edge leaving `from`, choosing by turn when there are two (left, straight, right).
fn take_edge(
    edges: &mut std::collections::BTreeMap<(i64, i64), Vec<(i64, i64)>>,
    from: (i64, i64),
    arriving: Option<(i64, i64)>,
) -> (i64, i64) {
    let outs = edges
        .get_mut(&from)
        .expect("boundary edges form closed loops");
    let pick = match arriving {
        Some((dx, dy)) if outs.len() > 1 => {
            let left = (from.0 - dy, from.1 + dx);
            let straight = (from.0 + dx, from.1 + dy);
            outs.iter()
                .position(|&t| t == left)
                .or_else(|| outs.iter().position(|&t| t == straight))
                .unwrap_or(0)
        }
        _ => 0,
    };
    let to = outs.swap_remove(pick);
    if outs.is_empty() {
        edges.remove(&from);
    }
    to
}

/// Drops vertices where the ring goes straight on.
fn simplify(ring: &[(i64, i64)]) -> Vec<(i64, i64)> {
    let n = ring.len();
    (0..n)
        .filter(|&k| {
            let (p, c, q) = (ring[(k + n - 1) % n], ring[k], ring[(k + 1) % n]);
            (c.0 - p.0) * (q.1 - c.1) - (c.1 - p.1) * (q.0 - c.0) != 0
        })
        .map(|k| ring[k])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid<'a>(rows: &'a [&'a str]) -> impl Fn(usize, usize) -> bool + 'a {
        move |r, c| rows[r].as_bytes()[c] == b'#'
    }

    #[test]
    fn a_ring_of_cells_is_one_region_with_one_hole() {
        let rows = ["###", "#.#", "###"];
        let regions = grid_regions(3, 3, 0.0, 0.0, 1.0, grid(&rows));
        assert_eq!(regions.len(), 1);
        assert_eq!(regions[0].outer.len(), 4);
        assert_eq!(regions[0].holes.len(), 1);
        assert!((regions[0].area() - 8.0).abs() < 1e-12);
        assert!(signed_area(&regions[0].outer) > 0.0);
        assert!(signed_area(&regions[0].holes[0]) < 0.0);
    }

    #[test]
    fn cells_touching_at_a_corner_are_separate_regions() {
        let rows = ["#.", ".#"];
        let regions = grid_regions(2, 2, 0.0, 0.0, 1.0, grid(&rows));
        assert_eq!(regions.len(), 2);
        assert!(
            regions
                .iter()
                .all(|r| r.outer.len() == 4 && r.holes.is_empty())
        );
    }

    #[test]
    fn an_island_inside_a_hole_is_its_own_region() {
        let rows = ["#####", "#...#", "#.#.#", "#...#", "#####"];
        let regions = grid_regions(5, 5, 0.0, 0.0, 1.0, grid(&rows));
        assert_eq!(regions.len(), 2);
        let total: f64 = regions.iter().map(Region::area).sum();
        assert!((total - 17.0).abs() < 1e-12);
    }

    #[test]
    fn row_zero_is_the_top_row() {
        let rows = ["#.", ".."];
        let regions = grid_regions(2, 2, 0.0, 0.0, 1.0, grid(&rows));
        let ys: Vec<f64> = regions[0].outer.iter().map(|p| p.y).collect();
        assert!(
            ys.iter().all(|&y| y >= 1.0),
            "top-left cell spans y in [1, 2]: {ys:?}"
        );
    }

    proptest::proptest! {
        #[test]
        fn region_areas_add_up_to_the_filled_cell_count(cells in proptest::collection::vec(proptest::bool::ANY, 36)) {
            let regions = grid_regions(6, 6, 0.0, 0.0, 1.0, |r, c| cells[r * 6 + c]);
            let total: f64 = regions.iter().map(Region::area).sum();
            let expected = cells.iter().filter(|&&b| b).count() as f64;
            proptest::prop_assert!((total - expected).abs() < 1e-9);
        }
    }
}

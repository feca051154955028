//! The neutral solid model every 3D design produces and the STL exporter serialises: the 3D
//! counterpart of [`crate::output::drawing::Drawing`].
//!
//! A [`Mesh`] is an indexed triangle mesh in **millimetres**, in the drawing's plane frame
//! extended by z: x right, y up (as in the `Drawing`), z up out of the plate. Triangles run
//! **counter-clockwise seen from outside**, so their right-hand normals point outward and a
//! closed mesh has a positive signed volume (as STL and every slicer expect).
//!
//! Solids are built from planar regions: [`extrude`] turns a polygon with holes into a prism
//! whose caps are triangulated with `earcutr` (the Rust port of Mapbox's earcut) without Steiner
//! points, so caps and side walls share exactly the ring vertices and the mesh is watertight;
//! [`cuboid`] is the axis-aligned box (the heated bed plate). Degenerate input never panics: it
//! gives an empty mesh.

use crate::model::geometry::{Point, Region, signed_area};
use nalgebra::{Point3, Vector3};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// An indexed triangle mesh (mm; x right, y up, z out of the plate).
///
/// Each triangle lists three indices into `vertices`, counter-clockwise seen from outside
/// (outward right-hand normal). Indices that are out of range are tolerated by every method
/// (they are skipped, or make the mesh "not closed"), never a panic.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions (mm).
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// An empty mesh.
    ///
    /// ```
    /// let mesh = artuga::output::solid::Mesh::new();
    /// assert!(mesh.vertices.is_empty() && mesh.triangles.is_empty());
    /// ```
    pub fn new() -> Mesh {
        Mesh::default()
    }

    /// Whether the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Adds the vertices and triangles of `other` (its indices shifted past this mesh's
    /// vertices). If the combined vertex count would not fit the `u32` indices, `self` is left
    /// unchanged.
    pub fn append(&mut self, other: &Mesh) {
        let Ok(offset) = u32::try_from(self.vertices.len()) else {
            return;
        };
        if u32::try_from(self.vertices.len() + other.vertices.len()).is_err() {
            return;
        }
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| t.map(|i| i.saturating_add(offset))),
        );
    }

    /// The same mesh moved by (`dx`, `dy`, `dz`) mm.
    pub fn translated(&self, dx: f64, dy: f64, dz: f64) -> Mesh {
        let shift = Vector3::new(dx, dy, dz);
        Mesh {
            vertices: self.vertices.iter().map(|p| p + shift).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// The three corners of triangle `t`, or `None` if an index is out of range.
    pub fn corners(&self, t: &[u32; 3]) -> Option<[Point3<f64>; 3]> {
        let get = |i: u32| self.vertices.get(usize::try_from(i).ok()?).copied();
        Some([get(t[0])?, get(t[1])?, get(t[2])?])
    }

    /// Signed volume (mm³) by the divergence theorem: the sum over triangles of
    /// `a · (b × c) / 6`. Positive for a closed mesh with outward normals; meaningless for an
    /// open one. Triangles with out-of-range indices are skipped.
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .filter_map(|t| self.corners(t))
            .map(|[a, b, c]| a.coords.dot(&b.coords.cross(&c.coords)))
            .sum::<f64>()
            / 6.0
    }

    /// Whether the mesh is a closed, consistently oriented 2-manifold surface as far as its
    /// edges go: every undirected edge is used by exactly two triangles, once in each
    /// direction. Edges are compared by vertex index (not position). A mesh with no triangles,
    /// a degenerate triangle (repeated index) or an out-of-range index is not closed.
    pub fn is_closed_manifold(&self) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let n = self.vertices.len();
        let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.triangles {
            if t.iter()
                .any(|&i| usize::try_from(i).map_or(true, |i| i >= n))
                || t[0] == t[1]
                || t[1] == t[2]
                || t[2] == t[0]
            {
                return false;
            }
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        directed
            .iter()
            .all(|(&(a, b), &count)| count == 1 && directed.get(&(b, a)) == Some(&1))
    }
}

/// The prism of `region` between the planes `z = z0` and `z = z1` (mm, `z0 < z1`).
///
/// The outer ring becomes the outside wall, each hole a wall facing into the hole; the bottom
/// cap faces −z and the top cap +z. Caps are triangulated by earcut with no Steiner points, so
/// the mesh is watertight ([`Mesh::is_closed_manifold`]) and its volume is `area × (z1 − z0)`.
///
/// Rings are cleaned first: repeated consecutive points and vertices where a ring goes straight
/// on are dropped, and rings are re-oriented if needed (outer counter-clockwise, holes
/// clockwise), so the normals point outward whichever way the caller ran them. Degenerate input
/// gives an empty mesh: a non-finite coordinate, `z1 <= z0`, an outer ring of fewer than three
/// distinct points or zero area, or a region earcut cannot triangulate into a cap whose
/// boundary is exactly the rings (self-intersecting rings, holes crossing the outer ring).
/// Holes of zero area are ignored.
///
/// ```
/// use artuga::model::geometry::Region;
/// let mesh = artuga::output::solid::extrude(&Region::rectangle(0.0, 0.0, 2.0, 3.0), 0.0, 4.0);
/// assert!(mesh.is_closed_manifold());
/// assert!((mesh.volume() - 24.0).abs() < 1e-9);
/// ```
pub fn extrude(region: &Region, z0: f64, z1: f64) -> Mesh {
    if !(z0.is_finite() && z1.is_finite() && z0 < z1) {
        return Mesh::new();
    }
    let all_finite = std::iter::once(&region.outer)
        .chain(&region.holes)
        .flatten()
        .all(|p| p.x.is_finite() && p.y.is_finite());
    if !all_finite {
        return Mesh::new();
    }
    let Some(outer) = clean_ring(&region.outer, true) else {
        return Mesh::new();
    };
    let mut rings = vec![outer];
    rings.extend(region.holes.iter().filter_map(|h| clean_ring(h, false)));

    // Flattened 2D coordinates for earcut, and the index where each hole starts.
    let mut flat = Vec::new();
    let mut hole_starts = Vec::new();
    for (k, ring) in rings.iter().enumerate() {
        if k > 0 {
            hole_starts.push(flat.len() / 2);
        }
        flat.extend(ring.iter().flat_map(|p| [p.x, p.y]));
    }
    let Ok(indices) = earcutr::earcut(&flat, &hole_starts, 2) else {
        return Mesh::new();
    };
    let ring_points: Vec<Point> = rings.iter().flatten().copied().collect();
    let count = ring_points.len();
    let Ok(count_u32) = u32::try_from(count) else {
        return Mesh::new();
    };
    if count_u32 > u32::MAX / 2 || indices.iter().any(|&i| i >= count) {
        return Mesh::new();
    }
    let mut cap: Vec<[u32; 3]> = indices
        .chunks_exact(3)
        .map(|t| [t[0] as u32, t[1] as u32, t[2] as u32])
        .collect();
    // earcut orients all its triangles alike: make them counter-clockwise seen from +z.
    let cap_area: f64 = cap
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| ring_points[i as usize]);
            (b - a).perp(&(c - a))
        })
        .sum();
    if cap_area < 0.0 {
        for t in &mut cap {
            t.swap(1, 2);
        }
    }
    let ring_edges: Vec<(u32, u32)> = ring_edges(&rings);
    if !repair_cap(&mut cap, &ring_points, &ring_edges) {
        return Mesh::new();
    }

    // Vertices: all ring points at z0 (indices 0..count), then at z1 (count..2·count).
    let mut mesh = Mesh {
        vertices: ring_points
            .iter()
            .map(|p| Point3::new(p.x, p.y, z0))
            .chain(ring_points.iter().map(|p| Point3::new(p.x, p.y, z1)))
            .collect(),
        triangles: Vec::with_capacity(2 * cap.len() + 2 * count),
    };
    let top = count_u32;
    for t in &cap {
        mesh.triangles.push([t[0] + top, t[1] + top, t[2] + top]);
        mesh.triangles.push([t[0], t[2], t[1]]);
    }
    // Walls: the region is on the left of each ring edge a → b, so outside is on its right and
    // (a0, b0, b1), (a0, b1, a1) run counter-clockwise seen from there.
    for &(a, b) in &ring_edges {
        mesh.triangles.push([a, b, b + top]);
        mesh.triangles.push([a, b + top, a + top]);
    }
    mesh
}

/// The axis-aligned box between two opposite corners (mm, in any order): 8 vertices and 12
/// triangles, normals outward. A box of zero or non-finite extent gives an empty mesh.
///
/// ```
/// let plate = artuga::output::solid::cuboid(0.0, 0.0, -3.0, 300.0, 300.0, 0.0);
/// assert!(plate.is_closed_manifold());
/// assert!((plate.volume() - 270_000.0).abs() < 1e-6);
/// ```
pub fn cuboid(x0: f64, y0: f64, z0: f64, x1: f64, y1: f64, z1: f64) -> Mesh {
    let (xa, xb) = (x0.min(x1), x0.max(x1));
    let (ya, yb) = (y0.min(y1), y0.max(y1));
    extrude(
        &Region::rectangle(xa, ya, xb - xa, yb - ya),
        z0.min(z1),
        z0.max(z1),
    )
}

/// The ring without repeated consecutive points and straight-on vertices, oriented
/// counter-clockwise (`ccw`) or clockwise; `None` if fewer than three points or zero area remain.
fn clean_ring(ring: &[Point], ccw: bool) -> Option<Vec<Point>> {
    let mut points: Vec<Point> = Vec::with_capacity(ring.len());
    for &p in ring {
        if points.last() != Some(&p) {
            points.push(p);
        }
    }
    while points.len() > 1 && points.first() == points.last() {
        points.pop();
    }
    // Drop straight-on vertices until none is left (removing one can make its neighbour one).
    loop {
        let n = points.len();
        if n < 3 {
            return None;
        }
        let straight = (0..n).find(|&k| {
            let (p, c, q) = (points[(k + n - 1) % n], points[k], points[(k + 1) % n]);
            (c - p).perp(&(q - c)) == 0.0 && (c - p).dot(&(q - c)) >= 0.0
        });
        match straight {
            Some(k) => {
                points.remove(k);
            }
            None => break,
        }
    }
    let area = signed_area(&points);
    if area == 0.0 || !area.is_finite() {
        return None;
    }
    if (area > 0.0) != ccw {
        points.reverse();
    }
    Some(points)
}

/// The directed edges of the rings (indices into their concatenation), region on the left.
fn ring_edges(rings: &[Vec<Point>]) -> Vec<(u32, u32)> {
    let mut edges = Vec::new();
    let mut start = 0u32;
    for ring in rings {
        let n = ring.len() as u32;
        edges.extend((0..n).map(|k| (start + k, start + (k + 1) % n)));
        start += n;
    }
    edges
}

/// How far (relative to an edge's length) a point may lie off a line and still count as on it:
/// earcut decides collinearity with its own rounding, e.g. for the corners of a diagonal
/// staircase of square cells, whose coordinates are rarely exactly representable.
const COLLINEAR: f64 = 1e-9;

/// Whether the points are collinear within [`COLLINEAR`] (relative to the longest side).
fn collinear(a: Point, b: Point, c: Point) -> bool {
    let longest = (b - a)
        .norm_squared()
        .max((c - b).norm_squared())
        .max((a - c).norm_squared());
    (b - a).perp(&(c - a)).abs() <= COLLINEAR * longest
}

/// Makes the cap's boundary exactly the ring edges, as a watertight prism needs.
///
/// earcut drops points it finds collinear (after bridging a hole, or at the last, flat
/// triangle of a staircase) and can emit flat triangles; both leave T-junctions, where a cap
/// edge runs along ring edges through a ring vertex. Flat triangles are removed, then every
/// cap triangle whose unmatched edge passes through a ring vertex is split there. Returns
/// whether the boundary now matches: every cap edge is either shared with a cap triangle in
/// the opposite direction or a ring edge, and every ring edge is used once.
fn repair_cap(cap: &mut Vec<[u32; 3]>, points: &[Point], ring_edges: &[(u32, u32)]) -> bool {
    let at = |i: u32| points[i as usize];
    cap.retain(|t| !collinear(at(t[0]), at(t[1]), at(t[2])));
    let wanted: BTreeSet<(u32, u32)> = ring_edges.iter().copied().collect();
    let directed = |cap: &[[u32; 3]]| {
        let mut uses: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        for t in cap {
            for k in 0..3 {
                *uses.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        uses
    };
    // Each split settles one (edge, vertex) incidence; bounded so odd input cannot loop.
    for _ in 0..4 * points.len() + 16 {
        let uses = directed(cap);
        let split = cap.iter().enumerate().find_map(|(ti, t)| {
            (0..3).find_map(|k| {
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                if uses.contains_key(&(b, a)) || wanted.contains(&(a, b)) {
                    return None;
                }
                let (pa, pb) = (at(a), at(b));
                (0..points.len() as u32)
                    .find(|&v| {
                        let pv = at(v);
                        v != a
                            && v != b
                            && v != c
                            && pv != pa
                            && pv != pb
                            && (pb - pa).perp(&(pv - pa)).abs()
                                <= COLLINEAR * (pb - pa).norm_squared()
                            && (pv - pa).dot(&(pb - pa)) > 0.0
                            && (pv - pb).dot(&(pa - pb)) > 0.0
                    })
                    .map(|v| (ti, [a, b, c], v))
            })
        });
        let Some((ti, [a, b, c], v)) = split else {
            break;
        };
        cap[ti] = [a, v, c];
        cap.push([v, b, c]);
    }
    let uses = directed(cap);
    uses.iter()
        .all(|(&(a, b), &n)| n == 1 && (uses.get(&(b, a)) == Some(&1)) != wanted.contains(&(a, b)))
        && wanted.iter().all(|e| uses.get(e) == Some(&1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::grid_regions;

    fn square_with_hole() -> Region {
        let mut region = Region::rectangle(0.0, 0.0, 10.0, 10.0);
        region.holes.push(vec![
            Point::new(3.0, 3.0),
            Point::new(3.0, 7.0),
            Point::new(7.0, 7.0),
            Point::new(7.0, 3.0),
        ]);
        region
    }

    #[test]
    fn a_unit_square_prism_has_volume_one_and_is_closed() {
        let mesh = extrude(&Region::rectangle(0.0, 0.0, 1.0, 1.0), 0.0, 1.0);
        assert_eq!(mesh.vertices.len(), 8);
        assert_eq!(mesh.triangles.len(), 12);
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - 1.0).abs() < 1e-12, "{}", mesh.volume());
    }

    #[test]
    fn a_square_with_a_hole_has_the_net_volume_and_is_closed() {
        let mesh = extrude(&square_with_hole(), 2.0, 5.0);
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - (100.0 - 16.0) * 3.0).abs() < 1e-9);
    }

    #[test]
    fn normals_point_outward_so_the_volume_is_positive() {
        let mesh = extrude(&square_with_hole(), -1.0, 1.0);
        assert!(mesh.volume() > 0.0);
        // Top-cap triangles face +z, bottom-cap triangles −z.
        for t in &mesh.triangles {
            let [a, b, c] = mesh.corners(t).expect("indices in range");
            let normal = (b - a).cross(&(c - a));
            if a.z == b.z && b.z == c.z {
                assert_eq!(normal.z > 0.0, a.z > 0.0, "cap at z = {}", a.z);
            }
        }
        // A hole's wall faces into the hole: the wall triangle at x = 3 faces +x.
        let faces_into_hole = mesh.triangles.iter().any(|t| {
            let [a, b, c] = mesh.corners(t).expect("indices in range");
            a.x == 3.0 && b.x == 3.0 && c.x == 3.0 && (b - a).cross(&(c - a)).x > 0.0
        });
        assert!(faces_into_hole);
    }

    #[test]
    fn rings_given_the_wrong_way_round_are_reoriented() {
        let mut region = square_with_hole();
        region.outer.reverse();
        region.holes[0].reverse();
        let mesh = extrude(&region, 0.0, 1.0);
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - 84.0).abs() < 1e-9);
    }

    #[test]
    fn collinear_and_repeated_points_still_give_a_watertight_prism() {
        let region = Region {
            outer: vec![
                Point::new(0.0, 0.0),
                Point::new(1.0, 0.0),
                Point::new(1.0, 0.0),
                Point::new(2.0, 0.0),
                Point::new(2.0, 2.0),
                Point::new(0.0, 2.0),
                Point::new(0.0, 1.0),
                Point::new(0.0, 0.0),
            ],
            holes: vec![],
        };
        let mesh = extrude(&region, 0.0, 1.0);
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - 4.0).abs() < 1e-12);
    }

    #[test]
    fn earcut_dropping_a_vertex_collinear_with_a_hole_bridge_leaves_no_t_junction() {
        // Found by the grid proptest: earcut bridges the hole along y = 12.5 to the outer
        // vertex (3, 12.5), then drops that vertex as collinear, leaving a cap edge across it.
        let p = |x, y| Point::new(x, y);
        let region = Region {
            outer: vec![
                p(1.5, 11.0),
                p(7.5, 11.0),
                p(7.5, 15.5),
                p(3.0, 15.5),
                p(3.0, 12.5),
                p(1.5, 12.5),
            ],
            holes: vec![vec![p(4.5, 12.5), p(4.5, 14.0), p(6.0, 14.0), p(6.0, 12.5)]],
        };
        let mesh = extrude(&region, 0.0, 2.0);
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - region.area() * 2.0).abs() < 1e-9);
    }

    #[test]
    fn a_diagonal_staircase_whose_last_ear_is_flat_is_still_closed() {
        // Found by the grid proptest: corners of square cells on one diagonal are collinear only
        // up to rounding; earcut emitted a flat triangle and skipped a vertex on that diagonal.
        let p = |x, y| Point::new(x, y);
        let region = Region {
            outer: vec![
                p(0.0, -0.6217973973659088),
                p(2.6830899807473676, -0.6217973973659088),
                p(2.6830899807473676, 2.0612925833814586),
                p(1.3415449903736838, 2.0612925833814586),
                p(1.3415449903736838, 0.719747593007775),
                p(0.0, 0.719747593007775),
            ],
            holes: vec![],
        };
        let mesh = extrude(&region, 0.0, 1.0);
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - region.area()).abs() < 1e-12);
    }

    #[test]
    fn a_flat_triangle_from_earcut_along_a_staircase_diagonal_is_dropped_and_patched() {
        // Found by the grid proptest: earcut's cap held the flat triangle (3, 5, 7), all three
        // on one diagonal with vertex 9, so that diagonal carried three T-junctions.
        let p = |x, y| Point::new(x, y);
        let (a, b, c, d) = (
            -47.92291723363489,
            -43.09302433353977,
            -38.263131433444656,
            -33.43323853334954,
        );
        let region = Region {
            outer: vec![
                p(a, 0.0),
                p(-28.603345633254417, 0.0),
                p(-28.603345633254417, 19.319571600380474),
                p(d, 19.319571600380474),
                p(d, 28.979357400570713),
                p(b, 28.979357400570713),
                p(b, 33.80925030066583),
                p(a, 33.80925030066583),
                p(a, 24.14946450047559),
                p(c, 24.14946450047559),
                p(c, 14.489678700285356),
                p(d, 14.489678700285356),
                p(d, 4.8298929000951185),
                p(a, 4.8298929000951185),
            ],
            holes: vec![],
        };
        let mesh = extrude(&region, 0.0, 1.0);
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - region.area()).abs() < 1e-9 * region.area());
    }

    #[test]
    fn a_polygonal_disc_with_an_off_centre_hole_is_closed() {
        let ring = |cx: f64, cy: f64, r: f64, n: usize, ccw: bool| -> Vec<Point> {
            (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    let a = if ccw { a } else { -a };
                    Point::new(cx + r * a.cos(), cy + r * a.sin())
                })
                .collect()
        };
        let region = Region {
            outer: ring(40.0, 40.0, 30.0, 96, true),
            holes: vec![
                ring(50.0, 35.0, 8.0, 32, false),
                ring(25.0, 45.0, 5.0, 24, false),
            ],
        };
        let mesh = extrude(&region, 0.0, 2.5);
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - region.area() * 2.5).abs() < 1e-9 * mesh.volume());
    }

    #[test]
    fn degenerate_input_gives_an_empty_mesh() {
        let square = Region::rectangle(0.0, 0.0, 1.0, 1.0);
        assert!(extrude(&square, 1.0, 1.0).is_empty());
        assert!(extrude(&square, 2.0, 1.0).is_empty());
        assert!(extrude(&square, 0.0, f64::NAN).is_empty());
        assert!(extrude(&Region::rectangle(0.0, 0.0, 0.0, 1.0), 0.0, 1.0).is_empty());
        let line = Region {
            outer: vec![Point::new(0.0, 0.0), Point::new(1.0, 1.0)],
            holes: vec![],
        };
        assert!(extrude(&line, 0.0, 1.0).is_empty());
        let collinear = Region {
            outer: vec![
                Point::new(0.0, 0.0),
                Point::new(1.0, 1.0),
                Point::new(2.0, 2.0),
            ],
            holes: vec![],
        };
        assert!(extrude(&collinear, 0.0, 1.0).is_empty());
        let nan = Region {
            outer: vec![
                Point::new(0.0, 0.0),
                Point::new(1.0, f64::NAN),
                Point::new(2.0, 0.0),
            ],
            holes: vec![],
        };
        assert!(extrude(&nan, 0.0, 1.0).is_empty());
        assert!(cuboid(0.0, 0.0, 0.0, 1.0, 0.0, 1.0).is_empty());
        assert!(!Mesh::new().is_closed_manifold());
    }

    #[test]
    fn a_cuboid_is_closed_with_its_volume_whatever_the_corner_order() {
        let mesh = cuboid(10.0, 0.0, 3.0, 0.0, 20.0, 0.0);
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - 600.0).abs() < 1e-9);
    }

    #[test]
    fn append_and_translate_keep_closed_meshes_closed() {
        let mut mesh = cuboid(0.0, 0.0, 0.0, 1.0, 1.0, 1.0);
        mesh.append(&extrude(&square_with_hole(), 0.0, 1.0).translated(5.0, 0.0, 2.0));
        assert!(mesh.is_closed_manifold());
        assert!((mesh.volume() - 85.0).abs() < 1e-9);
        let moved = mesh.translated(-100.0, 40.0, 7.5);
        assert!((moved.volume() - 85.0).abs() < 1e-9);
    }

    #[test]
    fn open_or_broken_meshes_are_not_closed() {
        let mut mesh = cuboid(0.0, 0.0, 0.0, 1.0, 1.0, 1.0);
        mesh.triangles.pop();
        assert!(!mesh.is_closed_manifold());
        let mut flipped = cuboid(0.0, 0.0, 0.0, 1.0, 1.0, 1.0);
        flipped.triangles[0].swap(1, 2);
        assert!(!flipped.is_closed_manifold());
        let mut out_of_range = cuboid(0.0, 0.0, 0.0, 1.0, 1.0, 1.0);
        out_of_range.triangles[0][0] = 99;
        assert!(!out_of_range.is_closed_manifold());
        assert!(out_of_range.volume().is_finite());
    }

    proptest::proptest! {
        #[test]
        fn extruded_grid_regions_are_closed_with_area_times_height(
            rows in 1usize..=10,
            cols in 1usize..=10,
            cells in proptest::collection::vec(proptest::bool::ANY, 100),
            cell in 0.1f64..5.0,
            x0 in -50.0f64..50.0,
            y0 in -50.0f64..50.0,
            z0 in -10.0f64..10.0,
            height in 0.1f64..20.0,
        ) {
            let regions = grid_regions(rows, cols, x0, y0, cell, |r, c| cells[r * cols + c]);
            let mut all = Mesh::new();
            for region in &regions {
                let mesh = extrude(region, z0, z0 + height);
                proptest::prop_assert!(mesh.is_closed_manifold(), "region {:?}", region);
                let expected = region.area() * height;
                proptest::prop_assert!(
                    (mesh.volume() - expected).abs() <= 1e-9 * expected,
                    "volume {} != {}", mesh.volume(), expected
                );
                all.append(&mesh);
            }
            let total: f64 = regions.iter().map(Region::area).sum::<f64>() * height;
            proptest::prop_assert_eq!(all.is_closed_manifold(), !regions.is_empty());
            proptest::prop_assert!((all.volume() - total).abs() <= 1e-9 * total.max(1.0));
        }
    }
}

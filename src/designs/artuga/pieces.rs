//! From a marker's code to physical pieces of aluminium, cork and tape.
//!
//! White cells and the quiet-zone frame are aluminium (covered by tape); the black border and
//! black cells are cork. A **piece** is one edge-connected region of one material, so cork
//! islands (black cells enclosed by white) are pieces of their own.
//!
//! Where four cells meet as a checkerboard, two pieces of each material would touch only at that
//! vertex, which no cutter can make and no contour may do. Exact tiling and separation cannot
//! both hold for all four pieces there, so one material has to bridge the vertex: a square of
//! side 2 × `corner_gap_mm` centred on it is given to the **aluminium**, which joins its two
//! diagonal cells through a stiff metal bridge, while the two cork pieces lose a corner each and
//! end up 2√2 × `corner_gap_mm` apart. Cork (weak, charred by the laser) thus never has a
//! thin neck, cork cells touching at a corner stay separate pieces, and the pieces still tile
//! the plate exactly. The tape, inset by more than the bridge's half-width, does not cross it.

use super::polygon;
use crate::model::geometry::{Point, Region, grid_regions_on, ring_contains};
use crate::model::marker::Marker;

/// A material of the ArTuga stack.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Material {
    /// Aluminium inlays (the white code cells and the quiet zone): hot on the heated bed.
    Aluminium,
    /// Cork inlays (the black border and cells), painted black: cold, matte.
    Cork,
    /// White retroreflective tape on the aluminium: bright to the LiDAR, white to the camera.
    Tape,
}

impl Material {
    /// Lower-case name, as used in file names.
    pub fn name(self) -> &'static str {
        match self {
            Material::Aluminium => "aluminium",
            Material::Cork => "cork",
            Material::Tape => "tape",
        }
    }

    /// Prefix of piece labels (`AL3`, `CK1`, `TP12`).
    pub fn prefix(self) -> &'static str {
        match self {
            Material::Aluminium => "AL",
            Material::Cork => "CK",
            Material::Tape => "TP",
        }
    }
}

/// One physical piece, in the plate frame: mm, origin at the marker centre, x right, y up.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Its material.
    pub material: Material,
    /// 1-based number within the material, in reading order (top row first, left to right).
    pub number: usize,
    /// Nominal outline (no kerf, no fit).
    pub region: Region,
    /// The cells it covers, as (row, col) of the marker's black square (row 0 at the top;
    /// the quiet zone is outside 0..cells, so its cells have negative or ≥ cells indices).
    pub cells: Vec<(i64, i64)>,
    /// A point inside the piece where its label goes.
    pub label_at: Point,
}

impl Piece {
    /// `AL3`.
    pub fn code(&self) -> String {
        format!("{}{}", self.material.prefix(), self.number)
    }

    /// Human description of the cells: `r1c2 r1c3` or `quiet zone` or a count when long.
    pub fn cells_text(&self, cells_per_side: i64) -> String {
        let inside = |&(r, c): &(i64, i64)| {
            (0..cells_per_side).contains(&r) && (0..cells_per_side).contains(&c)
        };
        let frame = self.cells.iter().filter(|c| !inside(c)).count();
        let names: Vec<String> = self
            .cells
            .iter()
            .filter(|c| inside(c))
            .map(|(r, c)| format!("r{r}c{c}"))
            .collect();
        let mut parts = Vec::new();
        if frame > 0 {
            parts.push("quiet-zone frame".to_string());
        }
        match names.len() {
            0 => {}
            1..=4 => parts.push(names.join(" ")),
            n => parts.push(format!("{n} cells {}…{}", names[0], names[n - 1])),
        }
        parts.join(" + ")
    }
}

/// Lattice vertices (in mm, marker frame) where the four cells around form a checkerboard.
fn checkerboard_vertices(marker: &Marker) -> Vec<Point> {
    let n = marker.cells_per_side();
    let s = marker.cell_mm();
    let h = marker.side_mm() / 2.0;
    let mut out = Vec::new();
    // Only vertices strictly inside the black square can be checkerboards (the border is black
    // and the quiet zone white, so the square's edge has no white-black diagonal pairs).
    for j in 1..n {
        for i in 1..n {
            let tl = marker.is_white(j - 1, i - 1);
            let tr = marker.is_white(j - 1, i);
            let bl = marker.is_white(j, i - 1);
            let br = marker.is_white(j, i);
            if tl == br && tr == bl && tl != tr {
                out.push(Point::new(-h + i as f64 * s, h - j as f64 * s));
            }
        }
    }
    out
}

/// The nominal pieces of aluminium and cork, in reading order, each numbered from 1.
///
/// `corner_gap_mm` is the half-side of the aluminium square placed at checkerboard vertices
/// (see the module doc); it must be smaller than half a cell. The pieces are traced on one
/// rectilinear grid (the cell lines plus the bridge squares' sides), so neighbouring pieces
/// share their vertices exactly and tile the plate without gaps or overlaps.
pub fn plate_pieces(marker: &Marker, corner_gap_mm: f64) -> (Vec<Piece>, Vec<Piece>) {
    let g = corner_gap_mm;
    let n = marker.cells_per_side();
    let q = marker.quiet_zone_cells();
    let s = marker.cell_mm();
    let half = marker.extent_mm() / 2.0;
    let bridges = checkerboard_vertices(marker);
    // Grid lines: every cell line, plus both sides of every bridge square.
    let mut xs: Vec<f64> = (0..=n + 2 * q).map(|i| -half + i as f64 * s).collect();
    let mut ys = xs.clone();
    for v in &bridges {
        xs.extend([v.x - g, v.x + g]);
        ys.extend([v.y - g, v.y + g]);
    }
    for lines in [&mut xs, &mut ys] {
        lines.sort_by(f64::total_cmp);
        lines.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    }
    let rows = ys.len() - 1;
    let cell_of = |x: f64| ((x + half) / s).floor() as i64 - q as i64;
    let aluminium_at = |row: usize, col: usize| {
        let cx = 0.5 * (xs[col] + xs[col + 1]);
        let cy = 0.5 * (ys[rows - 1 - row] + ys[rows - row]);
        if bridges
            .iter()
            .any(|v| (cx - v.x).abs() < g && (cy - v.y).abs() < g)
        {
            return true;
        }
        let (r, c) = (cell_of(-cy), cell_of(cx));
        let inside = |i: i64| (0..n as i64).contains(&i);
        !(inside(r) && inside(c)) || marker.is_white(r as usize, c as usize)
    };
    let aluminium = grid_regions_on(&xs, &ys, aluminium_at);
    let cork = grid_regions_on(&xs, &ys, |r, c| !aluminium_at(r, c));
    (
        number(marker, Material::Aluminium, aluminium),
        number(marker, Material::Cork, cork),
    )
}

/// Whether `p` is inside the region (outer minus holes).
pub fn region_contains(region: &Region, p: Point) -> bool {
    ring_contains(&region.outer, p) && !region.holes.iter().any(|h| ring_contains(h, p))
}

/// Assigns cells, label points and numbers (reading order of each piece's first cell).
fn number(marker: &Marker, material: Material, regions: Vec<Region>) -> Vec<Piece> {
    let n = marker.cells_per_side() as i64;
    let q = marker.quiet_zone_cells() as i64;
    let s = marker.cell_mm();
    let h = marker.side_mm() / 2.0;
    let centre = |r: i64, c: i64| Point::new(-h + (c as f64 + 0.5) * s, h - (r as f64 + 0.5) * s);
    let mut pieces: Vec<Piece> = regions
        .into_iter()
        .map(|region| {
            let mut cells = Vec::new();
            for r in -q..n + q {
                for c in -q..n + q {
                    if region_contains(&region, centre(r, c)) {
                        cells.push((r, c));
                    }
                }
            }
            let label_at = cells
                .first()
                .map(|&(r, c)| centre(r, c))
                .unwrap_or_else(|| region.outer[0]);
            Piece {
                material,
                number: 0,
                region,
                cells,
                label_at,
            }
        })
        .collect();
    pieces.sort_by_key(|p| p.cells.first().copied().unwrap_or((i64::MAX, i64::MAX)));
    for (i, p) in pieces.iter_mut().enumerate() {
        p.number = i + 1;
    }
    pieces
}

/// The tape pieces: each aluminium piece shrunk by `inset_mm`, cut into strips no wider than
/// `roll_width_mm` (equal horizontal bands), numbered in reading order.
pub fn tape_pieces(aluminium: &[Piece], inset_mm: f64, roll_width_mm: f64) -> Vec<Piece> {
    let mut strips = Vec::new();
    for piece in aluminium {
        let covered = polygon::offset(std::slice::from_ref(&piece.region), -inset_mm);
        for region in covered {
            let (y0, y1) = y_range(&region);
            let (x0, x1) = x_range(&region);
            // Equal bands, so no strip is a sliver.
            let bands = ((y1 - y0) / roll_width_mm - 1e-9).ceil().max(1.0) as usize;
            let band_h = (y1 - y0) / bands as f64;
            for b in 0..bands {
                let lo = y0 + b as f64 * band_h;
                let band = Region::rectangle(x0 - 1.0, lo, x1 - x0 + 2.0, band_h);
                for strip in polygon::intersection(std::slice::from_ref(&region), &[band]) {
                    let label_at = inner_point(&strip).unwrap_or(strip.outer[0]);
                    strips.push(Piece {
                        material: Material::Tape,
                        number: 0,
                        region: strip,
                        cells: piece.cells.clone(),
                        label_at,
                    });
                }
            }
        }
    }
    // Reading order: top first, then left.
    strips.sort_by(|a, b| {
        let ka = (-y_range(&a.region).1, x_range(&a.region).0);
        let kb = (-y_range(&b.region).1, x_range(&b.region).0);
        ka.partial_cmp(&kb).unwrap_or(std::cmp::Ordering::Equal)
    });
    for (i, p) in strips.iter_mut().enumerate() {
        p.number = i + 1;
    }
    strips
}

/// The point of a 32 × 32 grid over a region that lies inside it farthest from its edges (where
/// a piece's label fits best; for the tape strips, whose first inside point was at the plate's
/// edge and put labels outside their pieces).
fn inner_point(region: &Region) -> Option<Point> {
    let (x0, x1) = x_range(region);
    let (y0, y1) = y_range(region);
    let steps = 32;
    let edges = |ring: &[Point]| {
        (0..ring.len())
            .map(|i| (ring[i], ring[(i + 1) % ring.len()]))
            .collect::<Vec<_>>()
    };
    let mut all = edges(&region.outer);
    for hole in &region.holes {
        all.extend(edges(hole));
    }
    let clearance = |p: Point| {
        all.iter()
            .map(|&(a, b)| {
                let (dx, dy) = (b.x - a.x, b.y - a.y);
                let len2 = dx * dx + dy * dy;
                let t = if len2 > 0.0 {
                    (((p.x - a.x) * dx + (p.y - a.y) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (p.x - a.x - t * dx).hypot(p.y - a.y - t * dy)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut best: Option<(f64, Point)> = None;
    for j in 0..steps {
        for i in 0..steps {
            let p = Point::new(
                x0 + (x1 - x0) * (i as f64 + 0.5) / steps as f64,
                y1 - (y1 - y0) * (j as f64 + 0.5) / steps as f64,
            );
            if region_contains(region, p) {
                let c = clearance(p);
                // Strictly better only: the first of equals (top-left first) is kept.
                if best.is_none_or(|(b, _)| c > b + 1e-9) {
                    best = Some((c, p));
                }
            }
        }
    }
    best.map(|(_, p)| p)
}

/// (min, max) of x over the outer ring.
pub fn x_range(region: &Region) -> (f64, f64) {
    region
        .outer
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.x), hi.max(p.x))
        })
}

/// (min, max) of y over the outer ring.
pub fn y_range(region: &Region) -> (f64, f64) {
    region
        .outer
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        })
}

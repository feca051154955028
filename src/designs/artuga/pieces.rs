//! From a two-tone design — a marker's code, a board's pattern — to physical pieces of
//! aluminium, cork and tape.
//!
//! The design is a [`Plate`]: two tones on a rectilinear grid. White cells (a marker's white
//! cells and quiet-zone frame, a board's white squares and margin) are aluminium, covered by
//! tape or painted white; black cells (a marker's border and black cells, a board's black
//! squares) are cork. A **piece** is one edge-connected region of one material, so cork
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
use crate::output::drawing::{Drawing, Item, Role};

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

/// One physical piece, in the plate frame: mm, origin at the plate's centre (a marker's centre),
/// x right, y up.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Its material.
    pub material: Material,
    /// 1-based number within the material, in reading order (top row first, left to right).
    pub number: usize,
    /// Nominal outline (no kerf, no fit).
    pub region: Region,
    /// The grid cells it covers, as (row, col) (row 0 at the top): a marker's cells counted from
    /// its black square's top-left cell (the quiet zone is outside 0..cells, so its cells have
    /// negative or ≥ cells indices), a board's from the top-left cell of its plate grid.
    pub cells: Vec<(i64, i64)>,
    /// A point inside the piece where its label goes.
    pub label_at: Point,
}

impl Piece {
    /// `AL3`.
    pub fn code(&self) -> String {
        format!("{}{}", self.material.prefix(), self.number)
    }

    /// Human description of the piece for the labels and the bill of materials: a marker's
    /// cells (`r1c2 r1c3`, `quiet-zone frame`, or a count when long); a board's piece by its
    /// size and place (`23.1 x 23.1 mm at 20, 43.1 mm`, mm from the board's top-left corner to
    /// the piece's).
    pub fn cells_text(&self, plate: &Plate) -> String {
        let Naming::Marker {
            cells: cells_per_side,
            ..
        } = plate.naming
        else {
            let (x0, x1) = x_range(&self.region);
            let (y0, y1) = y_range(&self.region);
            let (w, h) = plate.size_mm;
            return format!(
                "{} x {} mm at {}, {} mm",
                crate::model::units::format_mm(x1 - x0),
                crate::model::units::format_mm(y1 - y0),
                crate::model::units::format_mm(x0 + w / 2.0),
                crate::model::units::format_mm(h / 2.0 - y1)
            );
        };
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

/// What a plate's grid cells are called in the labels and the bill of materials.
#[derive(Debug, Clone, PartialEq)]
pub enum Naming {
    /// A marker's cells: `r1c2` in the code's rows and columns (the quiet zone outside
    /// 0..`cells`), centres on the marker's own lattice (`cell_mm` apart, the black square's
    /// half-side `half_mm`).
    Marker {
        /// Cells per side of the black square.
        cells: i64,
        /// Quiet-zone cells around it.
        quiet: i64,
        /// Cell side (mm).
        cell_mm: f64,
        /// Half the black square's side (mm).
        half_mm: f64,
    },
    /// A board's pieces: by their size and place, mm from the board's top-left corner.
    Board,
}

/// A plate to be built: two tones on one rectilinear grid, in the plate frame (mm, origin at
/// the plate's centre, x right, y up). White cells become aluminium (hot on the bed), black ones
/// cork; [`plate_pieces`] turns the grid into pieces.
#[derive(Debug, Clone, PartialEq)]
pub struct Plate {
    /// The design's title (the marker's or the board's), for the files.
    pub title: String,
    /// What the product is called in the kit's texts (`ArTuga`, `checkerboard`, …).
    pub product: String,
    /// The file stem of the kit's PDF (`artuga` gives `artuga-kit.pdf`).
    pub stem: String,
    /// What the design is, for the rules' advice (`marker`, `board`).
    pub noun: String,
    /// The flag that makes the design's features larger (`size`, `square`, `tag`), named by the
    /// rules on features.
    pub size_field: &'static str,
    /// Width and height (mm).
    pub size_mm: (f64, f64),
    /// The grid's column lines, increasing, from −width/2 to width/2.
    pub xs: Vec<f64>,
    /// The grid's row lines, increasing, from −height/2 to height/2.
    pub ys: Vec<f64>,
    /// Per grid cell, row-major with row 0 at the top: whether it is white (aluminium).
    pub white: Vec<bool>,
    /// The design's characteristic cell (mm): a marker's cell, a board's smallest feature. It
    /// sizes the labels and the previews' margin and is what the feature rules compare.
    pub cell_mm: f64,
    /// How cells are named.
    pub naming: Naming,
}

impl Plate {
    /// The ArTuga plate of a marker: its cells plus the aluminium quiet-zone frame.
    pub fn of_marker(marker: &Marker) -> Plate {
        let n = marker.cells_per_side();
        let q = marker.quiet_zone_cells();
        let s = marker.cell_mm();
        let half = marker.extent_mm() / 2.0;
        let lines: Vec<f64> = (0..=n + 2 * q).map(|i| -half + i as f64 * s).collect();
        let side = n + 2 * q;
        let inside = |i: usize| (q..q + n).contains(&i);
        let white = (0..side * side)
            .map(|k| {
                let (r, c) = (k / side, k % side);
                !(inside(r) && inside(c)) || marker.is_white(r - q, c - q)
            })
            .collect();
        Plate {
            title: marker.title(),
            product: "ArTuga".into(),
            stem: "artuga".into(),
            noun: "marker".into(),
            size_field: "size",
            size_mm: (marker.extent_mm(), marker.extent_mm()),
            xs: lines.clone(),
            ys: lines,
            white,
            cell_mm: s,
            naming: Naming::Marker {
                cells: n as i64,
                quiet: q as i64,
                cell_mm: s,
                half_mm: marker.side_mm() / 2.0,
            },
        }
    }

    /// The plate of a printed two-tone design whose filled regions are rectilinear (a board's
    /// drawing): the grid's lines are every vertex coordinate of its print layers' regions, and
    /// each grid cell takes the tone painted last over its centre (white where nothing is;
    /// grey levels below 128 count as black). `None` when a region has a slanted edge or a
    /// circle is drawn: such a design is not a grid.
    pub fn from_drawing(
        drawing: &Drawing,
        product: &str,
        stem: &str,
        size_field: &'static str,
    ) -> Option<Plate> {
        let (w, h) = (drawing.width_mm, drawing.height_mm);
        let mut painted: Vec<(&Region, bool, [f64; 4])> = Vec::new();
        let (mut xs, mut ys) = (vec![0.0, w], vec![0.0, h]);
        for layer in drawing.layers.iter().filter(|l| l.role == Role::Print) {
            for item in &layer.items {
                match item {
                    Item::Region { region, fill } => {
                        for ring in std::iter::once(&region.outer).chain(&region.holes) {
                            for (k, a) in ring.iter().enumerate() {
                                let b = ring[(k + 1) % ring.len()];
                                if (a.x - b.x).abs() > 1e-9 && (a.y - b.y).abs() > 1e-9 {
                                    return None;
                                }
                                xs.push(a.x);
                                ys.push(a.y);
                            }
                        }
                        let (x0, x1) = x_range(region);
                        let (y0, y1) = y_range(region);
                        painted.push((region, fill.level() >= 128, [x0, y0, x1, y1]));
                    }
                    Item::Circle { .. } => return None,
                    _ => {}
                }
            }
        }
        for lines in [&mut xs, &mut ys] {
            lines.retain(|v| v.is_finite());
            lines.sort_by(f64::total_cmp);
            lines.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        }
        let (cols, rows) = (xs.len() - 1, ys.len() - 1);
        let mut white = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            let y = 0.5 * (ys[rows - 1 - r] + ys[rows - r]);
            for c in 0..cols {
                let x = 0.5 * (xs[c] + xs[c + 1]);
                let p = Point::new(x, y);
                let tone = painted
                    .iter()
                    .rev()
                    .find(|(region, _, b)| {
                        b[0] <= x
                            && x <= b[2]
                            && b[1] <= y
                            && y <= b[3]
                            && region_contains(region, p)
                    })
                    .is_none_or(|(_, white, _)| *white);
                white.push(tone);
            }
        }
        let smallest = |lines: &[f64]| {
            lines
                .windows(2)
                .map(|p| p[1] - p[0])
                .fold(f64::INFINITY, f64::min)
        };
        Some(Plate {
            title: drawing.title.clone(),
            product: product.into(),
            stem: stem.into(),
            noun: "board".into(),
            size_field,
            size_mm: (w, h),
            xs: xs.iter().map(|x| x - w / 2.0).collect(),
            ys: ys.iter().map(|y| y - h / 2.0).collect(),
            white,
            cell_mm: smallest(&xs).min(smallest(&ys)),
            naming: Naming::Board,
        })
    }

    /// Rows and columns of the grid.
    pub fn grid(&self) -> (usize, usize) {
        (self.ys.len() - 1, self.xs.len() - 1)
    }

    /// Whether grid cell (row, col) is white (row 0 at the top).
    pub fn is_white(&self, row: usize, col: usize) -> bool {
        self.white[row * (self.xs.len() - 1) + col]
    }

    /// The centre of grid cell (row, col) (row 0 at the top).
    fn centre(&self, row: usize, col: usize) -> Point {
        match self.naming {
            Naming::Marker {
                quiet,
                cell_mm,
                half_mm,
                ..
            } => {
                let (r, c) = (row as i64 - quiet, col as i64 - quiet);
                Point::new(
                    -half_mm + (c as f64 + 0.5) * cell_mm,
                    half_mm - (r as f64 + 0.5) * cell_mm,
                )
            }
            Naming::Board => {
                let rows = self.ys.len() - 1;
                Point::new(
                    0.5 * (self.xs[col] + self.xs[col + 1]),
                    0.5 * (self.ys[rows - 1 - row] + self.ys[rows - row]),
                )
            }
        }
    }

    /// The name of grid cell (row, col) in [`Piece::cells`]: a marker's cells are counted from
    /// its black square's top-left cell, a board's from the grid's.
    fn cell_name(&self, row: usize, col: usize) -> (i64, i64) {
        match self.naming {
            Naming::Marker { quiet, .. } => (row as i64 - quiet, col as i64 - quiet),
            Naming::Board => (row as i64, col as i64),
        }
    }
}

/// Grid vertices where the four cells around form a checkerboard, as (column line, row line
/// from the bottom) indices into the plate's `xs` and `ys`.
fn checkerboard_vertices(plate: &Plate) -> Vec<(usize, usize)> {
    let (rows, cols) = plate.grid();
    let mut out = Vec::new();
    // Only interior vertices can be checkerboards (the plate's edge has cells on one side).
    for j in 1..rows {
        for i in 1..cols {
            let tl = plate.is_white(j - 1, i - 1);
            let tr = plate.is_white(j - 1, i);
            let bl = plate.is_white(j, i - 1);
            let br = plate.is_white(j, i);
            if tl == br && tr == bl && tl != tr {
                out.push((i, rows - j));
            }
        }
    }
    out
}

/// The nominal pieces of aluminium and cork, in reading order, each numbered from 1.
///
/// `corner_gap_mm` is the half-side of the aluminium square placed at checkerboard vertices
/// (see the module doc); it must be smaller than half the plate's smallest cell. The pieces are
/// traced on one rectilinear grid (the plate's lines plus the bridge squares' sides), so
/// neighbouring pieces share their vertices exactly and tile the plate without gaps or
/// overlaps.
pub fn plate_pieces(plate: &Plate, corner_gap_mm: f64) -> (Vec<Piece>, Vec<Piece>) {
    let g = corner_gap_mm;
    let bridges = checkerboard_vertices(plate);
    // Grid lines: every plate line, plus both sides of every bridge square.
    let mut xs = plate.xs.clone();
    let mut ys = plate.ys.clone();
    for &(i, j) in &bridges {
        xs.extend([plate.xs[i] - g, plate.xs[i] + g]);
        ys.extend([plate.ys[j] - g, plate.ys[j] + g]);
    }
    for lines in [&mut xs, &mut ys] {
        lines.sort_by(f64::total_cmp);
        lines.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    }
    let bridges: std::collections::HashSet<(usize, usize)> = bridges.into_iter().collect();
    let rows = ys.len() - 1;
    // The plate cell holding a coordinate (lines increase; the last cell takes its far edge).
    let cell_of = |lines: &[f64], v: f64| {
        lines
            .partition_point(|&l| l <= v)
            .saturating_sub(1)
            .min(lines.len() - 2)
    };
    // The plate line within the bridge half-side of a coordinate, if any.
    let line_near = |lines: &[f64], v: f64| {
        let k = lines.partition_point(|&l| l < v);
        [k.wrapping_sub(1), k]
            .into_iter()
            .find(|&c| lines.get(c).is_some_and(|&l| (v - l).abs() < g))
    };
    let plate_rows = plate.ys.len() - 1;
    let aluminium_at = |row: usize, col: usize| {
        let cx = 0.5 * (xs[col] + xs[col + 1]);
        let cy = 0.5 * (ys[rows - 1 - row] + ys[rows - row]);
        if let (Some(i), Some(j)) = (line_near(&plate.xs, cx), line_near(&plate.ys, cy))
            && bridges.contains(&(i, j))
        {
            return true;
        }
        let r = plate_rows - 1 - cell_of(&plate.ys, cy);
        plate.is_white(r, cell_of(&plate.xs, cx))
    };
    // Each cell's material once: the tracer asks about every cell and its four neighbours, for
    // both materials.
    let cols = xs.len() - 1;
    let mask: Vec<bool> = (0..rows * cols)
        .map(|k| aluminium_at(k / cols, k % cols))
        .collect();
    let aluminium = grid_regions_on(&xs, &ys, |r, c| mask[r * cols + c]);
    let cork = grid_regions_on(&xs, &ys, |r, c| !mask[r * cols + c]);
    (
        number(plate, Material::Aluminium, aluminium),
        number(plate, Material::Cork, cork),
    )
}

/// Whether `p` is inside the region (outer minus holes).
pub fn region_contains(region: &Region, p: Point) -> bool {
    ring_contains(&region.outer, p) && !region.holes.iter().any(|h| ring_contains(h, p))
}

/// Assigns cells, label points and numbers (reading order of each piece's first cell).
fn number(plate: &Plate, material: Material, regions: Vec<Region>) -> Vec<Piece> {
    let (rows, cols) = plate.grid();
    let mut pieces: Vec<Piece> = regions
        .into_iter()
        .map(|region| {
            let (x0, x1) = x_range(&region);
            let (y0, y1) = y_range(&region);
            let mut cells = Vec::new();
            let mut label_at = None;
            for r in 0..rows {
                for c in 0..cols {
                    let p = plate.centre(r, c);
                    if (x0..=x1).contains(&p.x)
                        && (y0..=y1).contains(&p.y)
                        && region_contains(&region, p)
                    {
                        cells.push(plate.cell_name(r, c));
                        label_at.get_or_insert(p);
                    }
                }
            }
            let label_at = label_at.unwrap_or_else(|| region.outer[0]);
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

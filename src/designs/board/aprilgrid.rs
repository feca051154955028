//! The AprilGrid, Kalibr's calibration target: a grid of tag36h11 tags with a black square at
//! every crossing of the gaps between them.
//!
//! Everything here follows Kalibr (ethz-asl/kalibr), read from its sources:
//! `aslam_cv/aslam_cameras_april/src/GridCalibrationTargetAprilgrid.cpp` (the grid points, the
//! corner numbering, `AprilgridOptions` in its header: `blackTagBorder` 2,
//! `minTagsForValidObs` 4, `minBorderDistance` 4 px) and
//! `aslam_offline_calibration/kalibr/python/kalibr_create_target_pdf` (how the board is drawn).
//!
//! **Parameters**, Kalibr's target YAML: `tagCols` tags along x, `tagRows` along y, `tagSize`
//! the side of a tag's black square (edge to edge of its outer border), `tagSpacing` the gap
//! between neighbouring tags as a fraction of `tagSize` (Kalibr's generator refuses values
//! outside 0 … 1; we refuse 0 and 1 too: no gap, or squares as large as the tags).
//!
//! **Tags.** Tag36h11's 6 × 6 data bits inside a black border **two cells** wide (Kalibr's
//! `borderBits=2`, matching its detector's `blackTagBorder` 2), so the black square is
//! 10 × 10 cells of `tagSize / 10` with no white frame of its own: the white around a tag is
//! the gap. Each tag is printed **turned by a half turn** from the way
//! `cv2.aruco.generateImageMarker` draws the same `DICT_APRILTAG_36h11` id (our
//! [`Marker`]'s orientation): Kalibr's generator draws the code's LSB-first bit matrix after a
//! `np.rot90(…, 2)`, and on the real Kalibr boards of `../shared/realdata/aprilgrid_rs/`
//! OpenCV's (and our detector's) corner 0 of every tag — the code's top-left — lies at the
//! tag's bottom-right as printed, with tag 0 at the bottom-left of the board (checked by
//! `tests/realdata.rs` and `tests/interop/test_aprilgrid.py`). A detector's corners
//! (top-left, top-right, bottom-right, bottom-left of the code) are thus the printed tag's
//! bottom-right, bottom-left, top-left and top-right.
//!
//! **Ids and origin.** Tag 0 is at the bottom-left of the printed board; ids increase along a
//! row to the right, then row by row upwards: tag (column `tc`, row `tr`, both from the
//! bottom-left) has id `tr · tagCols + tc` and its bottom-left corner at
//! (`tc · (1 + tagSpacing) · tagSize`, `tr · (1 + tagSpacing) · tagSize`).
//!
//! **Corner squares.** At each of a tag's four corners Kalibr draws a black square of side
//! `tagSpacing · tagSize` touching the tag diagonally at that corner (“to make corners
//! symmetric”, so each tag corner is an X-junction for the sub-pixel refinement). Neighbours
//! share theirs: (tagCols + 1) × (tagRows + 1) squares, filling every crossing of the gaps,
//! the outer ones sticking out of the grid of tags by one gap.
//!
//! **Object points, Kalibr's order.** The grid has 2·tagRows rows and 2·tagCols columns of
//! points (every tag's corners); point (r, c) has index r · 2·tagCols + c and lies at
//! x = ⌊c/2⌋ · (1 + tagSpacing) · tagSize + (c mod 2) · tagSize, y the same with r, z = 0.
//! Tag id's corners are the points base, base + 1, base + 2·tagCols + 1, base + 2·tagCols with
//! base = ⌊id / tagCols⌋ · 4·tagCols + (id mod tagCols) · 2: its bottom-left, bottom-right,
//! top-right and top-left corners as printed ([`AprilGrid::tag_point_ids`]).
//!
//! **Board frame** (Kalibr's): origin at tag 0's bottom-left corner, x along a row of tags to
//! the right, y up the rows as printed, z out of the face (right-handed); metres in files, mm
//! in drawings. It differs from the circle board's and the checkerboard's (origin top-left,
//! y down), because Kalibr's does; the render frame ([`crate::model::target::Target`]: centre
//! origin, x right, y up, z out) is it shifted: [`AprilGrid::board_from_target`].

use crate::error::Error;
use crate::model::dictionary::{Dictionary, builtin};
use crate::model::geometry::Region;
use crate::model::marker::Marker;
use crate::model::target::{Surface, Target};
use crate::model::units::{display_mm, format_mm};
use crate::output::drawing::{Drawing, Item, Tone};
use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;

/// The dictionary of every AprilGrid (Kalibr's only family for it).
pub const DICTIONARY: &str = "apriltag_36h11";

/// Cells of a tag's black border (Kalibr's `borderBits` / `blackTagBorder`).
pub const BORDER_CELLS: usize = 2;

/// Cells across a tag's black square: tag36h11's 6 bits and the border on both sides.
const CELLS: usize = 6 + 2 * BORDER_CELLS;

/// Tags along either side, at most.
pub const MAX_TAGS_PER_SIDE: usize = 64;

/// An AprilGrid (see the module doc for its layout, numbering and frame).
#[derive(Debug, Clone, PartialEq)]
pub struct AprilGrid {
    cols: usize,
    rows: usize,
    tag_mm: f64,
    spacing: f64,
    margin_mm: f64,
}

fn dictionary() -> Arc<Dictionary> {
    builtin(DICTIONARY).expect("tag36h11 is built in")
}

impl AprilGrid {
    /// A grid of `cols × rows` tags (Kalibr's tagCols × tagRows) of `tag_mm` (tagSize), gaps
    /// of `spacing · tag_mm` (tagSpacing), and a plain white `margin_mm` around the outer
    /// corner squares. Refused, naming the flag: a side of 0 or above [`MAX_TAGS_PER_SIDE`]
    /// tags or more tags than tag36h11 has ids (`tags`), a spacing outside (0, 1) (`spacing`),
    /// a tag outside 1 mm … 10 m (`tag`), a margin outside 0 … 10 m (`margin`).
    pub fn new(
        cols: usize,
        rows: usize,
        tag_mm: f64,
        spacing: f64,
        margin_mm: f64,
    ) -> Result<AprilGrid, Error> {
        for (what, n) in [("columns", cols), ("rows", rows)] {
            if !(1..=MAX_TAGS_PER_SIDE).contains(&n) {
                return Err(Error::invalid(
                    "tags",
                    format!(
                        "{cols}x{rows}: {n} {what} of tags is out of range; allowed 1..={MAX_TAGS_PER_SIDE}"
                    ),
                ));
            }
        }
        let ids = dictionary().len();
        if cols * rows > ids {
            return Err(Error::invalid(
                "tags",
                format!(
                    "{cols}x{rows} is {} tags but tag36h11 has {ids} ids (0..={}); allowed at most {ids} tags",
                    cols * rows,
                    ids - 1
                ),
            ));
        }
        if !(spacing.is_finite() && spacing > 0.0 && spacing < 1.0) {
            return Err(Error::invalid(
                "spacing",
                format!(
                    "{spacing} is out of range; allowed 0 < spacing < 1 (Kalibr's tagSpacing: the gap between tags over the tag size, e.g. 0.3)"
                ),
            ));
        }
        let least = crate::model::marker::MIN_SIDE_MM;
        if !(tag_mm.is_finite() && (least..=10_000.0).contains(&tag_mm)) {
            return Err(Error::invalid(
                "tag",
                format!(
                    "{} mm is out of range; allowed {least} mm to 10 m",
                    display_mm(tag_mm)
                ),
            ));
        }
        if !(margin_mm.is_finite() && (0.0..=10_000.0).contains(&margin_mm)) {
            return Err(Error::invalid(
                "margin",
                format!(
                    "{} is out of range; allowed 0 … 10 m",
                    display_mm(margin_mm)
                ),
            ));
        }
        Ok(AprilGrid {
            cols,
            rows,
            tag_mm,
            spacing,
            margin_mm,
        })
    }

    /// Tags along x (Kalibr's tagCols).
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// Tags along y (Kalibr's tagRows).
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Number of tags, ids 0..count.
    pub fn count(&self) -> usize {
        self.cols * self.rows
    }
    /// Number of grid points (four per tag).
    pub fn point_count(&self) -> usize {
        4 * self.count()
    }
    /// Side of a tag's black square (mm; Kalibr's tagSize).
    pub fn tag_mm(&self) -> f64 {
        self.tag_mm
    }
    /// The gap between tags over the tag size (Kalibr's tagSpacing).
    pub fn spacing(&self) -> f64 {
        self.spacing
    }
    /// The gap between neighbouring tags, the side of a corner square (mm).
    pub fn gap_mm(&self) -> f64 {
        self.spacing * self.tag_mm
    }
    /// Plain margin around the outer corner squares (mm).
    pub fn margin_mm(&self) -> f64 {
        self.margin_mm
    }
    /// Distance from one tag's corner to the same corner of the next tag (mm).
    fn pitch_mm(&self) -> f64 {
        (1.0 + self.spacing) * self.tag_mm
    }
    /// Width and height of the board (mm): tags, gaps, the outer corner squares and the margin.
    pub fn extent_mm(&self) -> (f64, f64) {
        let side = |n: usize| n as f64 * self.pitch_mm() + self.gap_mm() + 2.0 * self.margin_mm;
        (side(self.cols), side(self.rows))
    }

    /// The fewest tags for a view to count: Kalibr's `max(tagRows, tagCols) + 1`
    /// (`kalibr_common`'s target reader sets `minTagsForValidObs` so, to "enforce more than
    /// one row": tags along one row or column alone give a degenerate, nearly collinear pose).
    pub fn min_tags_per_view(&self) -> usize {
        self.cols.max(self.rows) + 1
    }

    /// The grid's points per row and rows of points (2·tagCols, 2·tagRows).
    pub fn point_grid(&self) -> (usize, usize) {
        (2 * self.cols, 2 * self.rows)
    }

    /// Grid point (`r`, `c`) in the board frame (mm): Kalibr's
    /// (⌊c/2⌋ · (1 + spacing) · size + (c mod 2) · size, the same with r).
    pub fn point_mm(&self, r: usize, c: usize) -> (f64, f64) {
        let at = |k: usize| (k / 2) as f64 * self.pitch_mm() + (k % 2) as f64 * self.tag_mm;
        (at(c), at(r))
    }

    /// The object points in Kalibr's order (index r · 2·tagCols + c), board frame, metres.
    pub fn object_points_m(&self) -> Vec<Point3<f64>> {
        let (pc, pr) = self.point_grid();
        // Rounded to 1e-12 m so that files show 0.088, not 0.08800000000000001.
        let m = |v_mm: f64| (v_mm * 1e9).round() / 1e12;
        let mut out = Vec::with_capacity(self.point_count());
        for r in 0..pr {
            for c in 0..pc {
                let (x, y) = self.point_mm(r, c);
                out.push(Point3::new(m(x), m(y), 0.0));
            }
        }
        out
    }

    /// Tag `id`'s four grid points: bottom-left, bottom-right, top-right, top-left as printed
    /// (Kalibr's `computeObservation`). `None` for an id beyond the grid.
    pub fn tag_point_ids(&self, id: usize) -> Option<[usize; 4]> {
        if id >= self.count() {
            return None;
        }
        let row = 2 * self.cols;
        let base = (id / self.cols) * 2 * row + (id % self.cols) * 2;
        Some([base, base + 1, base + row + 1, base + row])
    }

    /// Tag `id` as a marker: tag36h11, side `tag_mm`, two-cell border, no quiet zone (in the
    /// code's own orientation; the board prints it turned by a half turn, see the module doc).
    pub fn tag(&self, id: usize) -> Marker {
        Marker::new(dictionary(), id, self.tag_mm, BORDER_CELLS, 0)
            .expect("ids below the dictionary's size, side checked in new")
    }

    /// The board frame's origin (tag 0's bottom-left corner) in drawing coordinates (mm,
    /// origin at the board's lower-left, y up).
    fn origin_drawing_mm(&self) -> (f64, f64) {
        let o = self.margin_mm + self.gap_mm();
        (o, o)
    }

    /// The pose of the render (target) frame in the board frame: X_board = T · X_target (a
    /// shift: both frames have x right, y up, z out of the face).
    pub fn board_from_target(&self) -> Isometry3<f64> {
        let (w, h) = self.extent_mm();
        let (ox, oy) = self.origin_drawing_mm();
        Isometry3::from_parts(
            Translation3::from(Vector3::new(
                (w / 2.0 - ox) / 1000.0,
                (h / 2.0 - oy) / 1000.0,
                0.0,
            )),
            UnitQuaternion::identity(),
        )
    }

    /// The grid points in the target frame (metres; centre origin, x right, y up), Kalibr's
    /// order.
    pub fn points_target_m(&self) -> Vec<Point3<f64>> {
        let t = self.board_from_target().inverse();
        self.object_points_m()
            .iter()
            .map(|p| t.transform_point(p))
            .collect()
    }

    /// The printed board: white plate (with a trim hairline), the tags and the corner squares.
    pub fn drawing(&self) -> Drawing {
        let (w, h) = self.extent_mm();
        let (ox, oy) = self.origin_drawing_mm();
        let (p, half, gap) = (self.pitch_mm(), self.tag_mm / 2.0, self.gap_mm());
        let mut items = Vec::new();
        for id in 0..self.count() {
            let (tc, tr) = ((id % self.cols) as f64, (id / self.cols) as f64);
            let (cx, cy) = (ox + tc * p + half, oy + tr * p + half);
            for region in self.tag(id).black_regions() {
                items.push(Item::Region {
                    region: half_turn(&region).translated(cx, cy),
                    fill: Tone::Black,
                });
            }
        }
        for j in 0..=self.rows {
            for i in 0..=self.cols {
                items.push(Item::Region {
                    region: Region::rectangle(
                        ox - gap + i as f64 * p,
                        oy - gap + j as f64 * p,
                        gap,
                        gap,
                    ),
                    fill: Tone::Black,
                });
            }
        }
        super::plate_drawing(w, h, &self.title(), &self.caption(), "tags", items)
    }

    /// The title of the board's files.
    pub fn title(&self) -> String {
        format!(
            "artuga AprilGrid {}x{} tags, tag {} mm, spacing {}",
            self.cols,
            self.rows,
            format_mm(self.tag_mm),
            self.spacing
        )
    }

    /// The caption: what Kalibr's target YAML asks for, the ids and the frame.
    pub fn caption(&self) -> Vec<String> {
        let (w, h) = self.extent_mm();
        vec![
            format!(
                "artuga AprilGrid, tag36h11 with a 2-cell black border: {} x {} tags of {} mm, gap {} mm (spacing {})",
                self.cols,
                self.rows,
                format_mm(self.tag_mm),
                format_mm(self.gap_mm()),
                self.spacing
            ),
            format!(
                "Kalibr: target_type 'aprilgrid', tagCols {}, tagRows {}, tagSize {} (m), tagSpacing {}",
                self.cols,
                self.rows,
                self.tag_mm / 1000.0,
                self.spacing
            ),
            format!(
                "ids 0..={} from the bottom-left, along a row, rows upward; board {} x {} mm. Print at 100 %.",
                self.count() - 1,
                format_mm(w),
                format_mm(h)
            ),
        ]
    }

    /// Where a board-frame coordinate (mm) falls along one axis of `n` tags.
    fn slot(&self, u_mm: f64, n: usize) -> Slot {
        let (p, gap) = (self.pitch_mm(), self.gap_mm());
        if u_mm < -gap {
            return Slot::Before;
        }
        if u_mm >= n as f64 * p {
            return Slot::After;
        }
        let t = ((u_mm + gap) / p).floor().max(0.0);
        let w = u_mm + gap - t * p;
        let t = t as usize;
        if w < gap || t >= n {
            return Slot::Gap(t.min(n));
        }
        let cells = CELLS as f64;
        let k = ((w - gap) / (self.tag_mm / cells))
            .floor()
            .clamp(0.0, cells - 1.0);
        Slot::Cell(t, k as usize)
    }

    /// The order of a slot along its axis (for scanning a box).
    fn slot_index(&self, s: Slot, n: usize) -> usize {
        let per = CELLS + 1;
        match s {
            Slot::Before => 0,
            Slot::Gap(t) => 1 + per * t,
            Slot::Cell(t, k) => 2 + per * t + k,
            Slot::After => 2 + per * n,
        }
    }

    /// Target-frame metres → board-frame mm.
    fn to_board_mm(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let o = self.board_from_target().translation.vector;
        ((x_m + o.x) * 1000.0, (y_m + o.y) * 1000.0)
    }
}

/// `region` turned by a half turn about the origin (a rotation: rings keep their orientation).
fn half_turn(region: &Region) -> Region {
    let turn = |ring: &Vec<crate::model::geometry::Point>| {
        ring.iter()
            .map(|p| crate::model::geometry::Point::new(-p.x, -p.y))
            .collect()
    };
    Region {
        outer: turn(&region.outer),
        holes: region.holes.iter().map(turn).collect(),
    }
}

/// Where a coordinate falls along one axis of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    /// Before the first corner square (the margin).
    Before,
    /// In gap `t` (0 before tag 0, n after the last).
    Gap(usize),
    /// In tag `t`, cell `k` from the low side.
    Cell(usize, usize),
    /// Past the last corner square.
    After,
}

/// How the AprilGrid looks to the renderer (printed: black ink on white paper).
#[derive(Debug, Clone)]
pub struct AprilGridTarget {
    board: AprilGrid,
    tags: Vec<Marker>,
}

impl AprilGridTarget {
    /// The printed `board`.
    pub fn new(board: AprilGrid) -> AprilGridTarget {
        let tags = (0..board.count()).map(|id| board.tag(id)).collect();
        AprilGridTarget { board, tags }
    }

    /// The board.
    pub fn board(&self) -> &AprilGrid {
        &self.board
    }

    fn slot_surface(&self, sx: Slot, sy: Slot) -> Surface {
        match (sx, sy) {
            (Slot::Gap(_), Slot::Gap(_)) => Surface::InkBlack,
            (Slot::Cell(tc, kx), Slot::Cell(tr, ky)) => {
                let m = &self.tags[tr * self.board.cols + tc];
                let n = m.cells_per_side();
                // Printed turned by a half turn: the printed cell kx from the left, ky from
                // the bottom is the code's row ky from its top, column n - 1 - kx.
                if m.is_white(ky, n - 1 - kx) {
                    Surface::PaperWhite
                } else {
                    Surface::InkBlack
                }
            }
            _ => Surface::PaperWhite,
        }
    }

    fn slots(&self, x_m: f64, y_m: f64) -> (Slot, Slot) {
        let (x, y) = self.board.to_board_mm(x_m, y_m);
        (
            self.board.slot(x, self.board.cols),
            self.board.slot(y, self.board.rows),
        )
    }

    fn on_plate(&self, x_m: f64, y_m: f64) -> bool {
        let (w, h) = self.board.extent_mm();
        (x_m * 1000.0).abs() <= w / 2.0 && (y_m * 1000.0).abs() <= h / 2.0
    }
}

impl Target for AprilGridTarget {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        if !self.on_plate(x_m, y_m) {
            return None;
        }
        let (sx, sy) = self.slots(x_m, y_m);
        Some(self.slot_surface(sx, sy))
    }

    fn uniform(&self, x0_m: f64, y0_m: f64, x1_m: f64, y1_m: f64) -> Option<Option<Surface>> {
        let (w, h) = self.board.extent_mm();
        let (hw, hh) = (w / 2000.0, h / 2000.0);
        if x1_m < -hw || x0_m > hw || y1_m < -hh || y0_m > hh {
            return Some(None);
        }
        if x0_m < -hw || x1_m > hw || y0_m < -hh || y1_m > hh {
            return None;
        }
        let (b, (cols, rows)) = (&self.board, (self.board.cols, self.board.rows));
        let (ax, ay) = self.slots(x0_m, y0_m);
        let (bx, by) = self.slots(x1_m, y1_m);
        let (ix0, ix1) = (b.slot_index(ax, cols), b.slot_index(bx, cols));
        let (iy0, iy1) = (b.slot_index(ay, rows), b.slot_index(by, rows));
        if ix1 < ix0 || iy1 < iy0 || (ix1 - ix0 + 1) * (iy1 - iy0 + 1) > 4 {
            return None;
        }
        // Within at most two slots each way: sample the slots at the box's corners and, where
        // it spans two, both; every slot of the box is one of those.
        let xs: &[f64] = if ix0 == ix1 { &[x0_m] } else { &[x0_m, x1_m] };
        let ys: &[f64] = if iy0 == iy1 { &[y0_m] } else { &[y0_m, y1_m] };
        let first = self.surface(x0_m, y0_m)?;
        for &x in xs {
            for &y in ys {
                if self.surface(x, y)? != first {
                    return None;
                }
            }
        }
        Some(Some(first))
    }

    fn ids(&self) -> Vec<usize> {
        (0..self.board.count()).collect()
    }

    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        let p = self.board.points_target_m();
        (0..self.board.count())
            .map(|id| {
                let [bl, br, tr, tl] = self.board.tag_point_ids(id).expect("id in range");
                let q = |i: usize| Point2::new(p[i].x, p[i].y);
                // The code's top-left, top-right, bottom-right, bottom-left (the tag is
                // printed turned by a half turn).
                [q(br), q(bl), q(tl), q(tr)]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_corners_follow_kalibr() {
        let b = AprilGrid::new(6, 6, 88.0, 0.3, 20.0).unwrap();
        let p = b.object_points_m();
        assert_eq!(p.len(), 144);
        // Point (r 1, c 3): x = 1 · 1.3 · 88 + 88 mm, y = 88 mm.
        assert!((p[12 + 3].x - 0.2024).abs() < 1e-12 && (p[15].y - 0.088).abs() < 1e-12);
        // Tag 7 (row 1, column 1): base 1 · 24 + 2 = 26.
        assert_eq!(b.tag_point_ids(7), Some([26, 27, 39, 38]));
        assert_eq!(b.tag_point_ids(36), None);
        // Its bottom-left corner is at (1.3 · 88, 1.3 · 88) mm.
        assert!((p[26].x - 0.1144).abs() < 1e-12 && (p[26].y - 0.1144).abs() < 1e-12);
    }

    #[test]
    fn the_printed_surface_matches_the_layout() {
        let b = AprilGrid::new(3, 2, 50.0, 0.3, 10.0).unwrap();
        let t = AprilGridTarget::new(b.clone());
        let p = b.points_target_m();
        let d = 0.001;
        // Tag 0's bottom-left corner: its border above-right, the corner square below-left,
        // white gaps to the other two sides.
        let c = p[0];
        assert_eq!(t.surface(c.x + d, c.y + d), Some(Surface::InkBlack));
        assert_eq!(t.surface(c.x - d, c.y - d), Some(Surface::InkBlack));
        assert_eq!(t.surface(c.x + d, c.y - d), Some(Surface::PaperWhite));
        assert_eq!(t.surface(c.x - d, c.y + d), Some(Surface::PaperWhite));
        // Tag 0 is at the bottom-left: left of and below the board's centre.
        assert!(c.x < 0.0 && c.y < 0.0);
        assert_eq!(b.tag(0).cells_per_side(), CELLS);
        // Every cell of every tag reads as the marker's cell.
        for id in 0..b.count() {
            let m = b.tag(id);
            let [_, _, _, tl] = b.tag_point_ids(id).unwrap();
            let cell = m.cell_mm() / 1000.0;
            for row in 0..CELLS {
                for col in 0..CELLS {
                    let x = p[tl].x + (col as f64 + 0.5) * cell;
                    let y = p[tl].y - (row as f64 + 0.5) * cell;
                    // Printed turned by a half turn.
                    let want = if m.is_white(CELLS - 1 - row, CELLS - 1 - col) {
                        Surface::PaperWhite
                    } else {
                        Surface::InkBlack
                    };
                    assert_eq!(t.surface(x, y), Some(want), "tag {id} cell {row},{col}");
                }
            }
        }
    }

    #[test]
    fn uniform_never_hides_an_edge() {
        let t = AprilGridTarget::new(AprilGrid::new(3, 2, 40.0, 0.3, 10.0).unwrap());
        crate::model::target::assert_uniform_agrees(&t, t.board.extent_mm(), 0.0017);
    }

    #[test]
    fn bad_grids_are_refused_naming_the_flag() {
        let e = |r: Result<AprilGrid, Error>| r.unwrap_err().to_string();
        assert!(e(AprilGrid::new(0, 3, 88.0, 0.3, 10.0)).starts_with("tags:"));
        assert!(e(AprilGrid::new(25, 24, 88.0, 0.3, 10.0)).starts_with("tags:"));
        assert!(e(AprilGrid::new(30, 20, 88.0, 0.3, 10.0)).contains("587"));
        assert!(AprilGrid::new(29, 20, 88.0, 0.3, 10.0).is_ok());
        assert!(AprilGrid::new(1, 587, 88.0, 0.3, 10.0).is_err());
        assert!(AprilGrid::new(64, 9, 8.0, 0.3, 10.0).is_ok());
        for s in [0.0, 1.0, -0.2, 1.5, f64::NAN] {
            assert!(e(AprilGrid::new(6, 6, 88.0, s, 10.0)).starts_with("spacing:"));
        }
        assert!(e(AprilGrid::new(6, 6, 0.0, 0.3, 10.0)).starts_with("tag:"));
        assert!(e(AprilGrid::new(6, 6, 88.0, 0.3, -1.0)).starts_with("margin:"));
    }
}

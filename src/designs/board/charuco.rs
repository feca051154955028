//! The ChArUco board, OpenCV's `cv::aruco::CharucoBoard(size, squareLength, markerLength,
//! dictionary)`: a chessboard with an ArUco marker in every white square.
//!
//! Everything here follows OpenCV (opencv `modules/objdetect/src/aruco/aruco_board.cpp`,
//! `CharucoBoardImpl`), measured with OpenCV 5.1's `cv2.aruco.CharucoBoard` in the test venv
//! (`tests/interop/test_charuco.py` checks each fact against it):
//!
//! - **Layout** (OpenCV ≥ 4.6, the default): `squaresX × squaresY` squares of side
//!   `squareLength`; square (column c, row r, from the top-left as printed) is **black when
//!   c + r is even** — the top-left square is black — and every white square holds a marker of
//!   side `markerLength` centred in it (a white rim of (square − marker) / 2 around it),
//!   drawn as `generateImageMarker` draws it (one-cell border, `borderBits` 1), upright.
//! - **Legacy layout** (`setLegacyPattern(true)`, OpenCV before 4.6): the same when
//!   `squaresY` is odd; when it is even the colours are swapped (top-left square white, black
//!   when c + r is odd), since the old boards were laid out from the bottom-left square.
//! - **Marker ids** 0, 1, … in the order of the white squares, row by row from the top, left to
//!   right in a row (`ids` of `getIds()`: 0..n), n = the number of white squares.
//! - **ChArUco corners** are the chessboard's inner corners: corner (row i, column j),
//!   0 ≤ i < squaresY − 1, 0 ≤ j < squaresX − 1, has id i·(squaresX − 1) + j
//!   (`getChessboardCorners()`'s order) and the object point ((j + 1)·s, (i + 1)·s, 0).
//! - **Board frame** (OpenCV's object frame): origin at the outer top-left corner of the
//!   chessboard as printed, x along a row to the right, y down the rows, z into the board
//!   (away from a camera that sees its face); metres in files, mm in drawings. A marker's
//!   object corners (`getObjPoints()`) are its top-left, top-right, bottom-right, bottom-left
//!   as printed.
//! - **Corner rule** (`CharucoParameters::minMarkers`, default 2): each inner corner touches
//!   two white squares (diagonally opposite), so two markers; OpenCV returns a corner only when
//!   at least `minMarkers` of them are detected ([`crate::estimation::charuco_detect`]).
//!
//! OpenCV refuses `markerLength ≥ squareLength` and boards of fewer than 2 squares a side, and
//! a dictionary must have a code per white square; so does [`Charuco::new`], naming the flag.
//! **Kalibr** has no ChArUco target type in mainline (its `target_type`s are `aprilgrid`,
//! `checkerboard` and `circlegrid`), so no `kalibr_target.yaml` is written for it: the caption
//! and `board.json` say so.

use crate::error::Error;
use crate::model::dictionary::{Dictionary, builtin};
use crate::model::geometry::Region;
use crate::model::marker::Marker;
use crate::model::target::{Surface, Target};
use crate::model::units::{display_mm, format_mm};
use crate::output::drawing::{Drawing, Item, Tone};
use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;

/// Squares along either side, at most.
pub const MAX_SQUARES_PER_SIDE: usize = 128;

/// A ChArUco board (see the module doc for its layout, numbering and frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Charuco {
    cols: usize,
    rows: usize,
    square_mm: f64,
    marker_mm: f64,
    dictionary: Arc<Dictionary>,
    legacy: bool,
    margin_mm: f64,
}

impl Charuco {
    /// A board of `cols × rows` squares (OpenCV's `size`: squaresX × squaresY) of `square_mm`
    /// (squareLength) with markers of `marker_mm` (markerLength) of the predefined dictionary
    /// `dictionary` (OpenCV's name, lower case, without `DICT_`), OpenCV's legacy layout when
    /// `legacy`, and a plain white `margin_mm` around the squares. Refused, naming the flag:
    /// fewer than 2 or more than [`MAX_SQUARES_PER_SIDE`] squares a side (`squares`), a square
    /// outside 1 mm … 10 m (`square`), a marker not smaller than the square or below 1 mm
    /// (`marker`), a dictionary that is not a predefined one or has fewer codes than the board
    /// has markers (`dict`), a margin outside 0 … 10 m (`margin`).
    pub fn new(
        cols: usize,
        rows: usize,
        square_mm: f64,
        marker_mm: f64,
        dictionary: &str,
        legacy: bool,
        margin_mm: f64,
    ) -> Result<Charuco, Error> {
        for (what, n) in [("columns", cols), ("rows", rows)] {
            if !(2..=MAX_SQUARES_PER_SIDE).contains(&n) {
                return Err(Error::invalid(
                    "squares",
                    format!(
                        "{cols}x{rows}: {n} {what} of squares is out of range; allowed 2..={MAX_SQUARES_PER_SIDE} (a ChArUco board needs inner corners both ways)"
                    ),
                ));
            }
        }
        let least = crate::model::marker::MIN_SIDE_MM;
        if !(square_mm.is_finite() && (least..=10_000.0).contains(&square_mm)) {
            return Err(Error::invalid(
                "square",
                format!(
                    "{} mm is out of range; allowed {least} mm to 10 m",
                    display_mm(square_mm)
                ),
            ));
        }
        if !(marker_mm.is_finite() && marker_mm >= least && marker_mm < square_mm) {
            return Err(Error::invalid(
                "marker",
                format!(
                    "{} mm is out of range; allowed {least} mm ≤ marker < the square ({} mm), as OpenCV's CharucoBoard requires",
                    display_mm(marker_mm),
                    display_mm(square_mm)
                ),
            ));
        }
        let dict = builtin(dictionary).ok_or_else(|| {
            Error::invalid(
                "dict",
                format!(
                    "'{dictionary}' is not a predefined dictionary; allowed: {}",
                    crate::model::dictionary::BUILTIN_NAMES.join(", ")
                ),
            )
        })?;
        let markers = white_squares(cols, rows);
        if dict.len() < markers {
            return Err(Error::invalid(
                "dict",
                format!(
                    "{dictionary} has {} codes but a {cols}x{rows} board has {markers} markers; allowed a dictionary of at least {markers} codes (e.g. {})",
                    dict.len(),
                    suggest(dict.bits(), markers)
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
        Ok(Charuco {
            cols,
            rows,
            square_mm,
            marker_mm,
            dictionary: dict,
            legacy,
            margin_mm,
        })
    }

    /// Squares per row (OpenCV's squaresX).
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// Rows of squares (OpenCV's squaresY).
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Side of a square (mm; squareLength).
    pub fn square_mm(&self) -> f64 {
        self.square_mm
    }
    /// Side of a marker's black square (mm; markerLength).
    pub fn marker_mm(&self) -> f64 {
        self.marker_mm
    }
    /// The markers' dictionary.
    pub fn dictionary(&self) -> &Arc<Dictionary> {
        &self.dictionary
    }
    /// Whether the board has OpenCV's legacy (pre-4.6) layout.
    pub fn legacy(&self) -> bool {
        self.legacy
    }
    /// Plain margin around the squares (mm).
    pub fn margin_mm(&self) -> f64 {
        self.margin_mm
    }
    /// Inner corners per row and per column: (cols − 1, rows − 1).
    pub fn inner(&self) -> (usize, usize) {
        (self.cols - 1, self.rows - 1)
    }
    /// Number of ChArUco corners (the inner corners).
    pub fn corner_count(&self) -> usize {
        (self.cols - 1) * (self.rows - 1)
    }
    /// Number of markers (one per white square), ids 0..count.
    pub fn marker_count(&self) -> usize {
        white_squares(self.cols, self.rows)
    }
    /// Width and height of the board (mm): the squares plus the margin.
    pub fn extent_mm(&self) -> (f64, f64) {
        let pad = 2.0 * self.margin_mm;
        (
            self.cols as f64 * self.square_mm + pad,
            self.rows as f64 * self.square_mm + pad,
        )
    }

    /// Whether square (column `c`, row `r`, from the top-left as printed) is black: c + r
    /// even, or odd on a legacy board with an even row count (the module doc).
    pub fn is_black(&self, c: usize, r: usize) -> bool {
        let swapped = self.legacy && self.rows.is_multiple_of(2);
        (c + r).is_multiple_of(2) != swapped
    }

    /// The white squares (column, row) in marker-id order: row by row from the top, left to
    /// right.
    pub fn marker_squares(&self) -> Vec<(usize, usize)> {
        (0..self.rows)
            .flat_map(|r| (0..self.cols).map(move |c| (c, r)))
            .filter(|&(c, r)| !self.is_black(c, r))
            .collect()
    }

    /// Marker `id` (one-cell border, no quiet zone: the square's white rim is its quiet zone).
    pub fn marker(&self, id: usize) -> Marker {
        Marker::new(self.dictionary.clone(), id, self.marker_mm, 1, 0)
            .expect("ids below the dictionary's size, sides checked in new")
    }

    /// The ChArUco corners' object points in OpenCV's order (id i·(cols − 1) + j at
    /// ((j + 1)·s, (i + 1)·s, 0)), board frame, metres.
    pub fn object_points_m(&self) -> Vec<Point3<f64>> {
        let (w, h) = self.inner();
        let mut out = Vec::with_capacity(self.corner_count());
        for i in 0..h {
            for j in 0..w {
                out.push(Point3::new(
                    metres((j + 1) as f64 * self.square_mm),
                    metres((i + 1) as f64 * self.square_mm),
                    0.0,
                ));
            }
        }
        out
    }

    /// Marker `id`'s four corners in the board frame (mm; y down): top-left, top-right,
    /// bottom-right, bottom-left as printed (OpenCV's `getObjPoints()[id]`).
    pub fn marker_corners_mm(&self, id: usize) -> [Point2<f64>; 4] {
        let (c, r) = self.marker_squares()[id];
        let pad = (self.square_mm - self.marker_mm) / 2.0;
        let (x, y) = (
            c as f64 * self.square_mm + pad,
            r as f64 * self.square_mm + pad,
        );
        let m = self.marker_mm;
        [
            Point2::new(x, y),
            Point2::new(x + m, y),
            Point2::new(x + m, y + m),
            Point2::new(x, y + m),
        ]
    }

    /// The ids of the two markers touching ChArUco corner `id` (in the white squares on its
    /// diagonal), by increasing id.
    pub fn corner_markers(&self, id: usize) -> [usize; 2] {
        let w = self.cols - 1;
        let (i, j) = (id / w, id % w);
        let squares = self.marker_squares();
        let mut out = [0; 2];
        let mut k = 0;
        for (c, r) in [(j, i), (j + 1, i), (j, i + 1), (j + 1, i + 1)] {
            if !self.is_black(c, r) {
                out[k] = squares
                    .iter()
                    .position(|&s| s == (c, r))
                    .expect("a white square");
                k += 1;
            }
        }
        out
    }

    /// The pose of the render (target) frame in the board frame: X_board = T · X_target (the
    /// target's centre origin and y up turned 180° about x to OpenCV's y down, z in).
    pub fn board_from_target(&self) -> Isometry3<f64> {
        let (w, h) = self.extent_mm();
        let origin = Vector3::new(
            (w / 2.0 - self.margin_mm) / 1000.0,
            (h / 2.0 - self.margin_mm) / 1000.0,
            0.0,
        );
        Isometry3::from_parts(
            Translation3::from(origin),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
    }

    /// The ChArUco corners in the target frame (metres; centre origin, x right, y up), in
    /// OpenCV's order.
    pub fn corners_target_m(&self) -> Vec<Point3<f64>> {
        let t = self.board_from_target().inverse();
        self.object_points_m()
            .iter()
            .map(|p| t.transform_point(p))
            .collect()
    }

    /// The printed board: white plate (with a trim hairline), black squares and the markers.
    pub fn drawing(&self) -> Drawing {
        let (w, h) = self.extent_mm();
        let s = self.square_mm;
        // Drawing coordinates: origin lower-left, y up.
        let top = h - self.margin_mm;
        let mut items = Vec::new();
        for r in 0..self.rows {
            for c in 0..self.cols {
                if self.is_black(c, r) {
                    items.push(Item::Region {
                        region: Region::rectangle(
                            self.margin_mm + c as f64 * s,
                            top - (r + 1) as f64 * s,
                            s,
                            s,
                        ),
                        fill: Tone::Black,
                    });
                }
            }
        }
        for (id, (c, r)) in self.marker_squares().into_iter().enumerate() {
            let (cx, cy) = (
                self.margin_mm + (c as f64 + 0.5) * s,
                top - (r as f64 + 0.5) * s,
            );
            for region in self.marker(id).black_regions() {
                items.push(Item::Region {
                    region: region.translated(cx, cy),
                    fill: Tone::Black,
                });
            }
        }
        super::plate_drawing(w, h, &self.title(), &self.caption(), "squares", items)
    }

    /// The title of the board's files.
    pub fn title(&self) -> String {
        format!(
            "artuga ChArUco {}x{}, square {} mm, marker {} mm, {}{}",
            self.cols,
            self.rows,
            format_mm(self.square_mm),
            format_mm(self.marker_mm),
            self.dictionary.name(),
            if self.legacy { ", legacy layout" } else { "" }
        )
    }

    /// OpenCV's call that makes the same board (Python).
    pub fn opencv_call(&self) -> String {
        format!(
            "cv2.aruco.CharucoBoard(({}, {}), {}, {}, cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_{})){}",
            self.cols,
            self.rows,
            metres(self.square_mm),
            metres(self.marker_mm),
            self.dictionary.name().to_ascii_uppercase(),
            if self.legacy {
                "; board.setLegacyPattern(True)"
            } else {
                ""
            }
        )
    }

    /// The caption: what OpenCV's CharucoBoard asks for, the numbering, and Kalibr's lack of it.
    pub fn caption(&self) -> Vec<String> {
        let (w, h) = self.extent_mm();
        let (iw, ih) = self.inner();
        vec![
            format!(
                "artuga ChArUco: squares {} x {} of {} mm, markers {} mm, DICT_{} ids 0..={} ({} layout)",
                self.cols,
                self.rows,
                format_mm(self.square_mm),
                format_mm(self.marker_mm),
                self.dictionary.name().to_ascii_uppercase(),
                self.marker_count() - 1,
                if self.legacy {
                    "legacy, setLegacyPattern(True)"
                } else {
                    "OpenCV 4.6+"
                }
            ),
            format!(
                "OpenCV: CharucoBoard(({}, {}), {}, {}, dictionary); {iw} x {ih} corners, ids row-major from the top-left",
                self.cols,
                self.rows,
                metres(self.square_mm),
                metres(self.marker_mm),
            ),
            format!(
                "(Kalibr has no ChArUco target.) Board {} x {} mm. Print at 100 %.",
                format_mm(w),
                format_mm(h)
            ),
        ]
    }

    /// Target-frame metres → board-frame mm (origin at the squares' top-left, y down).
    fn to_board_mm(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let (w, h) = self.extent_mm();
        (
            x_m * 1000.0 + w / 2.0 - self.margin_mm,
            -y_m * 1000.0 + h / 2.0 - self.margin_mm,
        )
    }

    /// Where a board-frame coordinate (mm) falls along one axis of `n` squares: before the
    /// squares, after them, or in square `k` at part `p` (0 the rim before a marker, 1..=cells
    /// a marker cell, cells + 1 the rim after it; black squares are split the same way).
    fn slot(&self, u_mm: f64, n: usize) -> (usize, usize) {
        let cells = self.dictionary.bits() + 2;
        if u_mm < 0.0 {
            return (0, 0);
        }
        let k = (u_mm / self.square_mm).floor();
        if k >= n as f64 {
            return (n + 1, 0);
        }
        let k = k as usize;
        let v = u_mm - k as f64 * self.square_mm - (self.square_mm - self.marker_mm) / 2.0;
        let part = if v < 0.0 {
            0
        } else if v >= self.marker_mm {
            cells + 1
        } else {
            1 + ((v / (self.marker_mm / cells as f64)).floor() as usize).min(cells - 1)
        };
        (k + 1, part)
    }

    /// The printed surface of the slots `(sx, sy)` (see [`Charuco::slot`]).
    fn slot_surface(&self, sx: (usize, usize), sy: (usize, usize)) -> Surface {
        let on = |s: (usize, usize), n: usize| (1..=n).contains(&s.0);
        if !on(sx, self.cols) || !on(sy, self.rows) {
            return Surface::PaperWhite;
        }
        let (c, r) = (sx.0 - 1, sy.0 - 1);
        if self.is_black(c, r) {
            return Surface::InkBlack;
        }
        let cells = self.dictionary.bits() + 2;
        let inside = |p: usize| (1..=cells).contains(&p);
        if !inside(sx.1) || !inside(sy.1) {
            return Surface::PaperWhite;
        }
        let id = self
            .marker_squares()
            .iter()
            .position(|&s| s == (c, r))
            .expect("a white square");
        if self.marker(id).is_white(sy.1 - 1, sx.1 - 1) {
            Surface::PaperWhite
        } else {
            Surface::InkBlack
        }
    }
}

/// Millimetres as metres, rounded to 1e-12 m (so that files show 0.04, not 0.04000000000000001).
fn metres(mm: f64) -> f64 {
    (mm * 1e9).round() / 1e12
}

/// The number of white squares of a `cols × rows` board, ⌊cols·rows / 2⌋ in either layout (an
/// odd × odd board has black corners in both, the legacy swap needing an even row count).
fn white_squares(cols: usize, rows: usize) -> usize {
    cols * rows / 2
}

/// A predefined dictionary of `bits` with at least `count` codes, for the error message.
fn suggest(bits: usize, count: usize) -> String {
    [50, 100, 250, 1000]
        .iter()
        .map(|n| format!("{bits}x{bits}_{n}"))
        .find(|name| builtin(name).is_some_and(|d| d.len() >= count))
        .unwrap_or_else(|| "7x7_1000".into())
}

/// How the ChArUco board looks to the renderer (printed: black ink on white paper).
#[derive(Debug, Clone)]
pub struct CharucoTarget {
    board: Charuco,
}

impl CharucoTarget {
    /// The printed `board`.
    pub fn new(board: Charuco) -> CharucoTarget {
        CharucoTarget { board }
    }

    /// The board.
    pub fn board(&self) -> &Charuco {
        &self.board
    }

    fn slots(&self, x_m: f64, y_m: f64) -> ((usize, usize), (usize, usize)) {
        let (x, y) = self.board.to_board_mm(x_m, y_m);
        (
            self.board.slot(x, self.board.cols),
            self.board.slot(y, self.board.rows),
        )
    }
}

impl Target for CharucoTarget {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        let (w, h) = self.board.extent_mm();
        if (x_m * 1000.0).abs() > w / 2.0 || (y_m * 1000.0).abs() > h / 2.0 {
            return None;
        }
        let (sx, sy) = self.slots(x_m, y_m);
        Some(self.board.slot_surface(sx, sy))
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
        // Every slot is an interval along its axis, so a box whose corners share both slots
        // lies in one rectangle of one surface.
        let (ax, ay) = self.slots(x0_m, y0_m);
        let (bx, by) = self.slots(x1_m, y1_m);
        (ax == bx && ay == by).then(|| Some(self.board.slot_surface(ax, ay)))
    }

    fn ids(&self) -> Vec<usize> {
        (0..self.board.marker_count()).collect()
    }

    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        let (w, h) = self.board.extent_mm();
        let m = self.board.margin_mm;
        (0..self.board.marker_count())
            .map(|id| {
                self.board.marker_corners_mm(id).map(|p| {
                    Point2::new((p.x + m - w / 2.0) / 1000.0, (h / 2.0 - m - p.y) / 1000.0)
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn board(legacy: bool, rows: usize) -> Charuco {
        Charuco::new(5, rows, 40.0, 20.0, "6x6_250", legacy, 10.0).unwrap()
    }

    #[test]
    fn layout_and_numbering_follow_opencv() {
        let b = board(false, 7);
        // Measured with OpenCV 5.1's generateImage: top row B W B W B.
        assert!(b.is_black(0, 0) && !b.is_black(1, 0) && b.is_black(0, 6));
        assert_eq!(b.marker_count(), 17);
        assert_eq!(b.marker_squares()[0], (1, 0));
        assert_eq!(b.marker_squares()[2], (0, 1));
        // getObjPoints()[0]: (0.05, 0.01), (0.07, 0.01), (0.07, 0.03), (0.05, 0.03) m.
        let c = b.marker_corners_mm(0);
        assert!((c[0].x - 50.0).abs() < 1e-9 && (c[0].y - 10.0).abs() < 1e-9);
        assert!((c[2].x - 70.0).abs() < 1e-9 && (c[2].y - 30.0).abs() < 1e-9);
        let p = b.object_points_m();
        assert_eq!(p.len(), 24);
        assert!((p[5].x - 0.08).abs() < 1e-12 && (p[5].y - 0.08).abs() < 1e-12);
        // Corner 0 touches markers 0 (square (1, 0)) and 2 (square (0, 1)).
        assert_eq!(b.corner_markers(0), [0, 2]);
        // Legacy with an even row count: the top-left square is white, marker 0 in it.
        let l = board(true, 6);
        assert!(!l.is_black(0, 0) && l.marker_squares()[0] == (0, 0));
        assert_eq!(board(true, 7).marker_squares(), b.marker_squares());
        assert_eq!(board(false, 6).marker_squares()[0], (1, 0));
    }

    #[test]
    fn the_printed_surface_matches_the_layout() {
        let b = board(false, 7);
        let t = CharucoTarget::new(b.clone());
        let corners = t.corners_m();
        for (id, marker_corners) in corners.iter().enumerate() {
            let m = b.marker(id);
            let n = m.cells_per_side();
            let tl = marker_corners[0];
            let cell = m.cell_mm() / 1000.0;
            for row in 0..n {
                for col in 0..n {
                    let x = tl.x + (col as f64 + 0.5) * cell;
                    let y = tl.y - (row as f64 + 0.5) * cell;
                    let want = if m.is_white(row, col) {
                        Surface::PaperWhite
                    } else {
                        Surface::InkBlack
                    };
                    assert_eq!(t.surface(x, y), Some(want), "marker {id} cell {row},{col}");
                }
            }
        }
        // Around corner 0: black squares top-left and bottom-right, white rims elsewhere.
        let c = b.corners_target_m()[0];
        let d = 0.002;
        assert_eq!(t.surface(c.x - d, c.y + d), Some(Surface::InkBlack));
        assert_eq!(t.surface(c.x + d, c.y - d), Some(Surface::InkBlack));
        assert_eq!(t.surface(c.x + d, c.y + d), Some(Surface::PaperWhite));
        assert_eq!(t.surface(c.x - d, c.y - d), Some(Surface::PaperWhite));
        assert!(c.x < 0.0 && c.y > 0.0);
    }

    #[test]
    fn uniform_never_hides_an_edge() {
        let t = CharucoTarget::new(Charuco::new(4, 3, 30.0, 21.0, "4x4_50", false, 7.0).unwrap());
        crate::model::target::assert_uniform_agrees(&t, t.board.extent_mm(), 0.0013);
    }

    #[test]
    fn bad_boards_are_refused_naming_the_flag() {
        let e = |r: Result<Charuco, Error>| r.unwrap_err().to_string();
        assert!(e(Charuco::new(1, 5, 40.0, 20.0, "6x6_250", false, 0.0)).starts_with("squares:"));
        assert!(e(Charuco::new(5, 7, 40.0, 40.0, "6x6_250", false, 0.0)).starts_with("marker:"));
        assert!(e(Charuco::new(5, 7, 40.0, 50.0, "6x6_250", false, 0.0)).starts_with("marker:"));
        let small = e(Charuco::new(12, 10, 40.0, 20.0, "4x4_50", false, 0.0));
        assert!(
            small.starts_with("dict:") && small.contains("60 markers"),
            "{small}"
        );
        assert!(e(Charuco::new(5, 7, 40.0, 20.0, "nope", false, 0.0)).starts_with("dict:"));
        assert!(e(Charuco::new(5, 7, 0.5, 0.2, "6x6_250", false, 0.0)).starts_with("square:"));
        assert!(Charuco::new(10, 10, 40.0, 20.0, "4x4_50", false, 0.0).is_ok());
    }
}

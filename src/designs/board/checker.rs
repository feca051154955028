//! The checkerboard (OpenCV's `findChessboardCorners` / `findChessboardCornersSB`, MATLAB's
//! `detectCheckerboardPoints`, Kalibr's `checkerboard` target).
//!
//! **Layout.** `cols × rows` squares of side `s`; square (column c, row r, from the top-left
//! as printed) is black when c + r is odd, so the top-left square is white. A calibration tool
//! asks for the **inner corners**, where four squares meet: (cols − 1) × (rows − 1), OpenCV's
//! `patternSize`, and for the square size.
//!
//! **Object points, OpenCV's order.** Inner corner (row i, column j), 0 ≤ i < rows − 1,
//! 0 ≤ j < cols − 1, has the index i·(cols − 1) + j and the object point (j·s, i·s, 0).
//!
//! **Board frame** (as the circle board's, [`super`]): origin at inner corner (0, 0) — the
//! top-left inner corner as printed, the corner of the black top-left square —, x along a
//! row to the right, y down the rows, z into the board; metres in files, mm in drawings.
//!
//! **Orientation rule.** A checkerboard is symmetric under a half turn when cols + rows is
//! even (the two ends look alike); such boards are refused ([`Checkerboard::new`]), as
//! OpenCV's documentation advises one even and one odd side. Then the two ends of the board's
//! diagonal differ in colour, and of the labelings consistent with the lattice the one kept
//! (i) has corner 0 at the end whose outer diagonal square is **white**, and (ii) is seen from
//! the front: the row direction (+x) turned to the column direction (+y) is clockwise on the
//! image (y down), as for the circle board. This is what OpenCV's `findChessboardCornersSB`
//! returns (measured with OpenCV 5.1 on boards of either colouring, turned and mirrored;
//! `tests/interop/test_checkerboard.py` checks it on our prints), which is why the top-left
//! square is printed white: corner 0 is then the top-left inner corner as printed. OpenCV's
//! older `findChessboardCorners` (and so Kalibr, which calls it) starts at the other end, the
//! corner of the black outer square: its list is ours reversed (index n − 1 − k).

use crate::error::Error;
use crate::model::geometry::Region;
use crate::model::target::{Surface, Target};
use crate::model::units::{display_mm, format_mm};
use crate::output::drawing::{Drawing, Item, Tone};
use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector3};

/// A checkerboard of `cols × rows` squares.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkerboard {
    cols: usize,
    rows: usize,
    square_mm: f64,
    margin_mm: f64,
}

impl Checkerboard {
    /// A board of `cols × rows` squares of side `square_mm` with a plain (white) `margin_mm`
    /// around them. Refused, naming the flag: fewer than 2 squares either way or more than
    /// 128, cols + rows even (symmetric under a half turn, see the module doc), a square
    /// outside 1 mm … 10 m, a margin outside 0 … 10 m.
    pub fn new(
        cols: usize,
        rows: usize,
        square_mm: f64,
        margin_mm: f64,
    ) -> Result<Checkerboard, Error> {
        for (what, n) in [("columns", cols), ("rows", rows)] {
            if !(2..=128).contains(&n) {
                return Err(Error::invalid(
                    "squares",
                    format!(
                        "{cols}x{rows}: {n} {what} of squares is out of range; allowed 2..=128 (a checkerboard needs inner corners both ways)"
                    ),
                ));
            }
        }
        if (cols + rows).is_multiple_of(2) {
            return Err(Error::invalid(
                "squares",
                format!(
                    "{cols}x{rows} looks the same turned by a half turn (cols + rows even), so its corner order is ambiguous; use one even and one odd side (e.g. {}x{rows})",
                    cols + 1
                ),
            ));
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
        if !(margin_mm.is_finite() && (0.0..=10_000.0).contains(&margin_mm)) {
            return Err(Error::invalid(
                "margin",
                format!(
                    "{} is out of range; allowed 0 … 10 m",
                    display_mm(margin_mm)
                ),
            ));
        }
        Ok(Checkerboard {
            cols,
            rows,
            square_mm,
            margin_mm,
        })
    }

    /// Squares per row.
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// Rows of squares.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Inner corners per row and per column: OpenCV's `patternSize` (cols − 1, rows − 1).
    pub fn inner(&self) -> (usize, usize) {
        (self.cols - 1, self.rows - 1)
    }
    /// Number of inner corners.
    pub fn count(&self) -> usize {
        (self.cols - 1) * (self.rows - 1)
    }
    /// Side of a square (mm).
    pub fn square_mm(&self) -> f64 {
        self.square_mm
    }
    /// Plain margin around the squares (mm).
    pub fn margin_mm(&self) -> f64 {
        self.margin_mm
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
    /// odd (the top-left square is white).
    pub fn is_black(&self, c: usize, r: usize) -> bool {
        !(c + r).is_multiple_of(2)
    }

    /// The inner corners' object points in OpenCV's order (index i·(cols − 1) + j), board
    /// frame, metres.
    pub fn object_points_m(&self) -> Vec<Point3<f64>> {
        let (w, h) = self.inner();
        let s = self.square_mm / 1000.0;
        // Rounded to 1e-12 m so that files show 0.0231, not 0.023100000000000002.
        let m = |k: usize| (k as f64 * s * 1e12).round() / 1e12;
        let mut out = Vec::with_capacity(self.count());
        for i in 0..h {
            for j in 0..w {
                out.push(Point3::new(m(j), m(i), 0.0));
            }
        }
        out
    }

    /// The pose of the render (target) frame in the board frame: X_board = T · X_target.
    pub fn board_from_target(&self) -> Isometry3<f64> {
        let (w, h) = self.extent_mm();
        let first = self.margin_mm + self.square_mm;
        let origin = Vector3::new((w / 2.0 - first) / 1000.0, (h / 2.0 - first) / 1000.0, 0.0);
        Isometry3::from_parts(
            Translation3::from(origin),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
    }

    /// The inner corners in the target frame (metres; centre origin, x right, y up), OpenCV's
    /// order.
    pub fn corners_target_m(&self) -> Vec<Point3<f64>> {
        let t = self.board_from_target().inverse();
        self.object_points_m()
            .iter()
            .map(|p| t.transform_point(p))
            .collect()
    }

    /// The printed board: white plate (with a trim hairline) and black squares.
    pub fn drawing(&self) -> Drawing {
        let (w, h) = self.extent_mm();
        let s = self.square_mm;
        let mut squares = Vec::new();
        for r in 0..self.rows {
            for c in 0..self.cols {
                if self.is_black(c, r) {
                    // Drawing coordinates: origin lower-left, y up.
                    let x = self.margin_mm + c as f64 * s;
                    let y = h - self.margin_mm - (r + 1) as f64 * s;
                    squares.push(Item::Region {
                        region: Region::rectangle(x, y, s, s),
                        fill: Tone::Black,
                    });
                }
            }
        }
        super::plate_drawing(w, h, &self.title(), &self.caption(), "squares", squares)
    }

    /// The title of the board's files.
    pub fn title(&self) -> String {
        format!(
            "artuga checkerboard {}x{} squares, square {} mm",
            self.cols,
            self.rows,
            format_mm(self.square_mm)
        )
    }

    /// The caption: the values to type into a calibration tool.
    pub fn caption(&self) -> Vec<String> {
        let (w, h) = self.extent_mm();
        let (iw, ih) = self.inner();
        vec![
            format!(
                "artuga checkerboard: {} x {} squares of {} mm; inner corners {} x {} (cols - 1) x (rows - 1)",
                self.cols,
                self.rows,
                format_mm(self.square_mm),
                iw,
                ih
            ),
            format!(
                "OpenCV: findChessboardCornersSB(img, ({iw}, {ih})), square size {} mm; Kalibr: targetCols {iw}, targetRows {ih}",
                format_mm(self.square_mm)
            ),
            format!(
                "board {} x {} mm. Print at 100 %.",
                format_mm(w),
                format_mm(h)
            ),
        ]
    }

    /// Target-frame metres → (column, row) of the square there, as printed, or `None` on the
    /// margin (or off the board).
    fn square_at(&self, x_m: f64, y_m: f64) -> Option<(usize, usize)> {
        let (w, h) = self.extent_mm();
        let x = x_m * 1000.0 + w / 2.0 - self.margin_mm;
        let y = h / 2.0 - y_m * 1000.0 - self.margin_mm;
        let (c, r) = ((x / self.square_mm).floor(), (y / self.square_mm).floor());
        if c < 0.0 || r < 0.0 || c >= self.cols as f64 || r >= self.rows as f64 {
            return None;
        }
        Some((c as usize, r as usize))
    }
}

/// How the checkerboard looks to the renderer (printed: black ink on white paper).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckerTarget {
    /// The board.
    pub board: Checkerboard,
}

impl Target for CheckerTarget {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        let (w, h) = self.board.extent_mm();
        if (x_m * 1000.0).abs() > w / 2.0 || (y_m * 1000.0).abs() > h / 2.0 {
            return None;
        }
        Some(match self.board.square_at(x_m, y_m) {
            Some((c, r)) if self.board.is_black(c, r) => Surface::InkBlack,
            _ => Surface::PaperWhite,
        })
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
        // Uniform when both opposite corners of the box fall in the same square (or both on
        // the margin with the box clear of the squares).
        let a = self.board.square_at(x0_m, y1_m);
        let b = self.board.square_at(x1_m, y0_m);
        match (a, b) {
            (Some(p), Some(q)) if p == q => Some(self.surface(x0_m, y1_m)),
            _ => None,
        }
    }

    fn ids(&self) -> Vec<usize> {
        Vec::new()
    }

    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        Vec::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_points_follow_opencv() {
        let b = Checkerboard::new(10, 7, 23.1, 20.0).unwrap();
        let p = b.object_points_m();
        assert_eq!(p.len(), 54);
        // Row 1, column 2 of the 9 x 6 inner corners.
        let q = p[9 + 2];
        assert!((q.x - 0.0462).abs() < 1e-12 && (q.y - 0.0231).abs() < 1e-12 && q.z == 0.0);
    }

    #[test]
    fn the_frames_agree() {
        let b = Checkerboard::new(10, 7, 30.0, 20.0).unwrap();
        let t = CheckerTarget { board: b.clone() };
        let c = b.corners_target_m();
        // Corner 0 is the top-left inner corner: its up-left neighbour square is white.
        let d = 0.001;
        assert_eq!(t.surface(c[0].x - d, c[0].y + d), Some(Surface::PaperWhite));
        assert_eq!(t.surface(c[0].x + d, c[0].y + d), Some(Surface::InkBlack));
        assert_eq!(t.surface(c[0].x + d, c[0].y - d), Some(Surface::PaperWhite));
        assert_eq!(t.surface(c[0].x - d, c[0].y - d), Some(Surface::InkBlack));
        assert!(c[0].x < 0.0 && c[0].y > 0.0);
        assert!((c[1].x - c[0].x - 0.03).abs() < 1e-12);
        assert!((c[9].y - c[0].y + 0.03).abs() < 1e-12);
    }

    #[test]
    fn uniform_never_hides_an_edge() {
        let t = CheckerTarget {
            board: Checkerboard::new(5, 4, 30.0, 10.0).unwrap(),
        };
        crate::model::target::assert_uniform_agrees(&t, t.board.extent_mm(), 0.0023);
    }

    #[test]
    fn bad_boards_are_refused_naming_the_flag() {
        let e = |r: Result<Checkerboard, Error>| r.unwrap_err().to_string();
        assert!(e(Checkerboard::new(10, 1, 20.0, 10.0)).starts_with("squares:"));
        assert!(e(Checkerboard::new(9, 7, 20.0, 10.0)).starts_with("squares:"));
        assert!(e(Checkerboard::new(10, 7, 0.0, 10.0)).starts_with("square:"));
        assert!(e(Checkerboard::new(10, 7, 20.0, -1.0)).starts_with("margin:"));
    }
}

//! The asymmetric circle calibration board (the ArTuga paper, §3.2.1, Fig. 7).
//!
//! **Geometry, OpenCV's exactly.** `cols` circles per row, `rows` rows, spacing `s`: the circle
//! of row i, column j has the object point ((2j + i mod 2)·s, i·s, 0) and the index
//! i·cols + j, so `cv2.findCirclesGrid(img, (cols, rows), flags=CALIB_CB_ASYMMETRIC_GRID)`
//! returns the board's points in this order.
//!
//! **Board frame** (the calibration's object frame, as OpenCV's): origin at the centre of
//! circle (0, 0) — the top-left circle as printed —, x along a row to the right, y down the
//! rows, z into the board (away from a camera that sees its face); metres in files, mm in
//! drawings. The render frame ([`crate::model::target::Target`]: origin at the board's centre, x
//! right, y up, z out of the face) is the board frame turned 180° about x:
//! [`CircleBoard::board_from_target`].
//!
//! **Order on an image.** The printed pattern is mirror-symmetric about its middle row (rows
//! must be odd, see below), so an image admits two labelings consistent with a homography: the
//! one seen from the front and its mirror. OpenCV returns the one whose row direction (j) turned
//! towards the column direction (i) is clockwise on the image (y down): the cross product
//! (p(0,1) − p(0,0)) × (p(1,·) … ) > 0; we return the same (checked on the nine real photos in
//! `tests/board.rs`).
//!
//! **Even row counts** make the pattern 180°-symmetric, so its order on an image is ambiguous
//! (OpenCV returns such boards in either order); [`CircleBoard::new`] refuses them unless
//! asked.

pub mod aprilgrid;
pub mod charuco;
pub mod checker;
pub mod description;
pub mod heated;
pub mod make;

use crate::error::Error;
use crate::model::geometry::{Point, Region};
use crate::model::target::{Surface, Target};
use crate::model::units::{display_mm, format_mm};
use crate::output::drawing::{Drawing, Item, Role, Tone};
use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector3};

pub use aprilgrid::AprilGrid;
pub use charuco::Charuco;
pub use checker::Checkerboard;

/// A calibration board of any pattern: what `board.json` describes, and what `detect-board`
/// and `calibrate` take.
#[derive(Debug, Clone, PartialEq)]
pub enum Board {
    /// The asymmetric circle grid.
    Circles(CircleBoard),
    /// The checkerboard.
    Checker(Checkerboard),
    /// Kalibr's AprilGrid.
    AprilGrid(AprilGrid),
    /// OpenCV's ChArUco board.
    Charuco(Charuco),
}

impl Board {
    /// The object points in the pattern's order (board frame, metres).
    pub fn object_points_m(&self) -> Vec<Point3<f64>> {
        match self {
            Board::Circles(b) => b.object_points_m(),
            Board::Checker(b) => b.object_points_m(),
            Board::AprilGrid(b) => b.object_points_m(),
            Board::Charuco(b) => b.object_points_m(),
        }
    }
    /// The pattern's name in `board.json` (`asymmetric_circles`, `checkerboard`, `aprilgrid`,
    /// `charuco`).
    pub fn pattern(&self) -> &'static str {
        match self {
            Board::Circles(_) => "asymmetric_circles",
            Board::Checker(_) => "checkerboard",
            Board::AprilGrid(_) => "aprilgrid",
            Board::Charuco(_) => "charuco",
        }
    }
    /// The pattern size a tool asks for: circles per row × rows, inner corners, or an
    /// AprilGrid's grid of tag corners (2·tagCols × 2·tagRows), or a ChArUco board's inner
    /// corners.
    pub fn pattern_size(&self) -> (usize, usize) {
        match self {
            Board::Circles(b) => (b.cols(), b.rows()),
            Board::Checker(b) => b.inner(),
            Board::AprilGrid(b) => b.point_grid(),
            Board::Charuco(b) => b.inner(),
        }
    }
    /// The pose of the render (target) frame — the board's centre, x right, y up as printed,
    /// z out of the face — in the board frame: X_board = T · X_target.
    pub fn board_from_target(&self) -> Isometry3<f64> {
        match self {
            Board::Circles(b) => b.board_from_target(),
            Board::Checker(b) => b.board_from_target(),
            Board::AprilGrid(b) => b.board_from_target(),
            Board::Charuco(b) => b.board_from_target(),
        }
    }
    /// The points' spacing (mm): the circle spacing, the square side (checkerboard, ChArUco),
    /// or the tag size.
    pub fn spacing_mm(&self) -> f64 {
        match self {
            Board::Circles(b) => b.spacing_mm(),
            Board::Checker(b) => b.square_mm(),
            Board::AprilGrid(b) => b.tag_mm(),
            Board::Charuco(b) => b.square_mm(),
        }
    }
}

/// Smallest gap between two circles' edges, as a fraction of the diameter, for the blobs to
/// stay apart in a blurred image.
pub const MIN_GAP_FRACTION: f64 = 0.25;

/// An asymmetric circle grid.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleBoard {
    cols: usize,
    rows: usize,
    spacing_mm: f64,
    diameter_mm: f64,
    margin_mm: f64,
}

impl CircleBoard {
    /// A board of `cols` circles per row and `rows` rows, centre spacing `spacing_mm` (OpenCV's
    /// square size: half the distance between neighbours in a row), circles of `diameter_mm`,
    /// a plain `margin_mm` around the outermost circles' edges. `allow_even_rows` accepts an
    /// even row count (ambiguous order, see the module doc).
    pub fn new(
        cols: usize,
        rows: usize,
        spacing_mm: f64,
        diameter_mm: f64,
        margin_mm: f64,
        allow_even_rows: bool,
    ) -> Result<CircleBoard, Error> {
        if !(2..=64).contains(&cols) {
            return Err(Error::invalid(
                "cols",
                format!("{cols} is out of range; allowed 2..=64 circles per row"),
            ));
        }
        if !(3..=128).contains(&rows) {
            return Err(Error::invalid(
                "rows",
                format!("{rows} is out of range; allowed 3..=128 rows"),
            ));
        }
        if rows.is_multiple_of(2) && !allow_even_rows {
            return Err(Error::invalid(
                "rows",
                format!(
                    "{rows} is even: the pattern is then symmetric under a half turn and OpenCV's asymmetric-grid detector returns it in either order; use an odd count (e.g. {}) or --allow-even-rows",
                    rows + 1
                ),
            ));
        }
        // At least what a workshop can make (a marker's smallest side), at most 10 m.
        let finite_positive = |field: &str, v: f64| {
            let least = crate::model::marker::MIN_SIDE_MM;
            if v.is_finite() && (least..=10_000.0).contains(&v) {
                Ok(())
            } else {
                Err(Error::invalid(
                    field,
                    format!(
                        "{} mm is out of range; allowed {least} mm to 10 m",
                        display_mm(v)
                    ),
                ))
            }
        };
        finite_positive("spacing", spacing_mm)?;
        finite_positive("diameter", diameter_mm)?;
        if !(margin_mm.is_finite() && (0.0..=10_000.0).contains(&margin_mm)) {
            return Err(Error::invalid(
                "margin",
                format!(
                    "{} is out of range; allowed 0 … 10 m",
                    display_mm(margin_mm)
                ),
            ));
        }
        // Nearest neighbours are the diagonal ones, s·√2 apart.
        let pitch = spacing_mm * std::f64::consts::SQRT_2;
        let max_diameter = pitch / (1.0 + MIN_GAP_FRACTION);
        if diameter_mm > max_diameter {
            return Err(Error::invalid(
                "diameter",
                format!(
                    "{} mm is too large for spacing {} mm: neighbouring circles are {} mm apart (spacing × √2) and need a gap of at least {} × the diameter; allowed ≤ {} mm",
                    display_mm(diameter_mm),
                    display_mm(spacing_mm),
                    display_mm(pitch),
                    MIN_GAP_FRACTION,
                    display_mm(max_diameter)
                ),
            ));
        }
        Ok(CircleBoard {
            cols,
            rows,
            spacing_mm,
            diameter_mm,
            margin_mm,
        })
    }

    /// Circles per row (OpenCV's pattern width).
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// Rows (OpenCV's pattern height).
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Number of circles.
    pub fn count(&self) -> usize {
        self.cols * self.rows
    }
    /// Centre spacing (mm): OpenCV's square size.
    pub fn spacing_mm(&self) -> f64 {
        self.spacing_mm
    }
    /// Circle diameter (mm).
    pub fn diameter_mm(&self) -> f64 {
        self.diameter_mm
    }
    /// Plain margin around the outermost circles' edges (mm).
    pub fn margin_mm(&self) -> f64 {
        self.margin_mm
    }

    /// Width and height of the board (mm): the circles' extent plus the margin.
    pub fn extent_mm(&self) -> (f64, f64) {
        let s = self.spacing_mm;
        let pad = self.diameter_mm + 2.0 * self.margin_mm;
        (
            (2 * self.cols - 1) as f64 * s + pad,
            (self.rows - 1) as f64 * s + pad,
        )
    }

    /// (x, y) of circle (`row`, `col`) in the board frame (mm; y down the rows).
    pub fn grid_mm(&self, row: usize, col: usize) -> (f64, f64) {
        let s = self.spacing_mm;
        ((2 * col + row % 2) as f64 * s, row as f64 * s)
    }

    /// The object points in OpenCV's order (index row·cols + col), board frame, metres.
    pub fn object_points_m(&self) -> Vec<Point3<f64>> {
        let mut out = Vec::with_capacity(self.count());
        for row in 0..self.rows {
            for col in 0..self.cols {
                let (x, y) = self.grid_mm(row, col);
                out.push(Point3::new(x / 1000.0, y / 1000.0, 0.0));
            }
        }
        out
    }

    /// Circle centres in drawing coordinates (mm, origin lower-left of the board, y up), in
    /// OpenCV's order.
    pub fn centres_drawing_mm(&self) -> Vec<Point> {
        let (_, h) = self.extent_mm();
        let first = self.margin_mm + self.diameter_mm / 2.0;
        let mut out = Vec::with_capacity(self.count());
        for row in 0..self.rows {
            for col in 0..self.cols {
                let (x, y) = self.grid_mm(row, col);
                out.push(Point::new(first + x, h - first - y));
            }
        }
        out
    }

    /// The pose of the render (target) frame in the board frame: X_board = T · X_target.
    pub fn board_from_target(&self) -> Isometry3<f64> {
        let (w, h) = self.extent_mm();
        let first = self.margin_mm + self.diameter_mm / 2.0;
        // Target origin (board centre) in board-frame metres.
        let origin = Vector3::new((w / 2.0 - first) / 1000.0, (h / 2.0 - first) / 1000.0, 0.0);
        Isometry3::from_parts(
            Translation3::from(origin),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
    }

    /// The printed board: white plate outline (a hairline, to trim to) and black circles.
    pub fn drawing(&self) -> Drawing {
        let (w, h) = self.extent_mm();
        let circles = self
            .centres_drawing_mm()
            .into_iter()
            .map(|c| Item::Circle {
                centre: c,
                radius_mm: self.diameter_mm / 2.0,
                fill: Tone::Black,
            })
            .collect();
        plate_drawing(w, h, &self.title(), &self.caption(), "circles", circles)
    }

    /// The title of the board's files.
    pub fn title(&self) -> String {
        format!(
            "artuga asymmetric circle board {}x{}, spacing {} mm",
            self.cols,
            self.rows,
            format_mm(self.spacing_mm)
        )
    }

    /// The caption: the values to type into a calibration tool.
    pub fn caption(&self) -> Vec<String> {
        let (w, h) = self.extent_mm();
        vec![
            format!(
                "artuga asymmetric circle grid: cols (points per row) {}, rows {}, spacing {} mm, circle diameter {} mm",
                self.cols,
                self.rows,
                format_mm(self.spacing_mm),
                format_mm(self.diameter_mm)
            ),
            format!(
                "OpenCV: findCirclesGrid(img, ({}, {}), flags=CALIB_CB_ASYMMETRIC_GRID),",
                self.cols, self.rows,
            ),
            // Two lines, so that the caption stays on the page (one ran off an A3 page).
            format!(
                "point (i, j) = ((2j + i%2) * {}, i * {}) mm; board {} x {} mm. Print at 100 %.",
                format_mm(self.spacing_mm),
                format_mm(self.spacing_mm),
                format_mm(w),
                format_mm(h)
            ),
        ]
    }

    /// The circle (row-major index) whose disc contains the board-frame point (mm), if any.
    fn circle_at(&self, x_mm: f64, y_mm: f64) -> Option<usize> {
        let s = self.spacing_mm;
        let r = self.diameter_mm / 2.0;
        let row = (y_mm / s).round();
        if !(0.0..self.rows as f64).contains(&row) {
            return None;
        }
        let row = row as usize;
        let col = ((x_mm / s - (row % 2) as f64) / 2.0).round();
        if !(0.0..self.cols as f64).contains(&col) {
            return None;
        }
        let col = col as usize;
        let (cx, cy) = self.grid_mm(row, col);
        ((x_mm - cx).powi(2) + (y_mm - cy).powi(2) <= r * r).then_some(row * self.cols + col)
    }

    /// Target-frame metres → board-frame mm.
    fn to_board_mm(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let (w, h) = self.extent_mm();
        let first = self.margin_mm + self.diameter_mm / 2.0;
        (
            x_m * 1000.0 + w / 2.0 - first,
            -y_m * 1000.0 + h / 2.0 - first,
        )
    }
}

/// A printed board of `w × h` mm: the white plate, the pattern's black `items` in the layer
/// `layer`, and the plate's outline as a hairline to trim to.
pub(crate) fn plate_drawing(
    w: f64,
    h: f64,
    title: &str,
    caption: &[String],
    layer: &str,
    items: Vec<Item>,
) -> Drawing {
    let mut d = Drawing::new(w, h, title);
    d.description = caption.join(" ");
    d.layer("board", Role::Print).items.push(Item::Region {
        region: Region::rectangle(0.0, 0.0, w, h),
        fill: Tone::White,
    });
    d.layer(layer, Role::Print).items = items;
    d.layer("trim", Role::Label).items.push(Item::Line {
        points: vec![
            Point::new(0.0, 0.0),
            Point::new(w, 0.0),
            Point::new(w, h),
            Point::new(0.0, h),
        ],
        closed: true,
        width_mm: 0.0,
        dash_mm: None,
    });
    d
}

/// How a board looks to the renderer: printed (black ink on paper) or as built (aluminium discs
/// painted black, inlaid in cork painted white: dark and hot discs on a light, cooler plate).
#[derive(Debug, Clone, PartialEq)]
pub struct BoardTarget {
    /// The board.
    pub board: CircleBoard,
    /// As built (painted aluminium in painted cork) rather than printed.
    pub as_built: bool,
}

impl BoardTarget {
    fn disc(&self) -> Surface {
        if self.as_built {
            Surface::BlackAluminium
        } else {
            Surface::InkBlack
        }
    }
    fn plate(&self) -> Surface {
        if self.as_built {
            Surface::WhiteCork
        } else {
            Surface::PaperWhite
        }
    }

    /// The circle centres in the target frame (metres), OpenCV's order.
    pub fn centres_m(&self) -> Vec<Point3<f64>> {
        let t = self.board.board_from_target().inverse();
        self.board
            .object_points_m()
            .iter()
            .map(|p| t.transform_point(p))
            .collect()
    }
}

impl Target for BoardTarget {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        let (w, h) = self.board.extent_mm();
        if (x_m * 1000.0).abs() > w / 2.0 || (y_m * 1000.0).abs() > h / 2.0 {
            return None;
        }
        let (x, y) = self.board.to_board_mm(x_m, y_m);
        Some(match self.board.circle_at(x, y) {
            Some(_) => self.disc(),
            None => self.plate(),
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
        // The box is plate only when its nearest point to every circle nearby is outside it.
        let (bx0, by1) = self.board.to_board_mm(x0_m, y0_m);
        let (bx1, by0) = self.board.to_board_mm(x1_m, y1_m);
        let s = self.board.spacing_mm;
        let r = self.board.diameter_mm / 2.0;
        let row0 = ((by0 - r) / s).floor().max(0.0) as usize;
        let row1 = (((by1 + r) / s).ceil().max(0.0) as usize).min(self.board.rows - 1);
        for row in row0..=row1 {
            for col in 0..self.board.cols {
                let (cx, cy) = self.board.grid_mm(row, col);
                let dx = (bx0 - cx).max(0.0).max(cx - bx1);
                let dy = (by0 - cy).max(0.0).max(cy - by1);
                if dx * dx + dy * dy <= r * r {
                    return None;
                }
            }
        }
        Some(Some(self.plate()))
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

    fn board() -> CircleBoard {
        CircleBoard::new(4, 11, 30.0, 12.0, 20.0, false).unwrap()
    }

    #[test]
    fn object_points_follow_opencv() {
        let b = board();
        let p = b.object_points_m();
        assert_eq!(p.len(), 44);
        // Row 1, column 2: ((2·2 + 1)·s, s).
        let q = p[4 + 2];
        assert!((q.x - 0.15).abs() < 1e-12 && (q.y - 0.03).abs() < 1e-12 && q.z == 0.0);
        // Row 10 (even), column 3: (6·s, 10·s).
        assert!((p[43].x - 0.18).abs() < 1e-12 && (p[43].y - 0.30).abs() < 1e-12);
    }

    #[test]
    fn the_frames_agree() {
        let b = board();
        let t = BoardTarget {
            board: b.clone(),
            as_built: false,
        };
        for (k, c) in t.centres_m().iter().enumerate() {
            assert!(c.z.abs() < 1e-12);
            assert_eq!(t.surface(c.x, c.y), Some(Surface::InkBlack), "circle {k}");
            let (x, y) = b.to_board_mm(c.x, c.y);
            assert_eq!(b.circle_at(x, y), Some(k));
        }
        // Circle 0 is top-left as printed: negative x, positive y in the target frame.
        let c0 = t.centres_m()[0];
        assert!(c0.x < 0.0 && c0.y > 0.0);
        let d = b.centres_drawing_mm();
        let (w, h) = b.extent_mm();
        assert!((d[0].x - (c0.x * 1000.0 + w / 2.0)).abs() < 1e-9);
        assert!((d[0].y - (c0.y * 1000.0 + h / 2.0)).abs() < 1e-9);
    }

    #[test]
    fn uniform_never_hides_a_circle() {
        let t = BoardTarget {
            board: board(),
            as_built: true,
        };
        crate::model::target::assert_uniform_agrees(&t, t.board.extent_mm(), 0.0023);
    }

    #[test]
    fn bad_boards_are_refused_naming_the_field() {
        let e = |r: Result<CircleBoard, Error>| r.unwrap_err().to_string();
        assert!(e(CircleBoard::new(4, 10, 30.0, 12.0, 20.0, false)).starts_with("rows:"));
        assert!(CircleBoard::new(4, 10, 30.0, 12.0, 20.0, true).is_ok());
        assert!(e(CircleBoard::new(1, 11, 30.0, 12.0, 20.0, false)).starts_with("cols:"));
        assert!(e(CircleBoard::new(4, 11, 30.0, 40.0, 20.0, false)).starts_with("diameter:"));
        assert!(e(CircleBoard::new(4, 11, f64::NAN, 12.0, 20.0, false)).starts_with("spacing:"));
        assert!(e(CircleBoard::new(4, 11, 30.0, 12.0, -1.0, false)).starts_with("margin:"));
    }
}

//! Markers whose corners touch other dark squares (#14, item 1): a Kalibr AprilGrid (black
//! squares at every tag corner) and an ArUco chessboard (markers meeting at their corners),
//! rendered through the project's renderer. A detector that needs a white gap around each marker
//! sees one dark component and finds nothing; ours cuts it at its pinches.

use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::builtin;
use artuga::model::marker::Marker;
use artuga::model::target::{Surface, Target};
use artuga::sensing::detect::{DetectorConfig, detect};
use artuga::simulation::render::{Renderer, VisualScene};
use nalgebra::{Point2, UnitQuaternion, Vector3};

/// Markers (each with its centre in the target frame, metres) and black squares
/// (`[x0, y0, x1, y1]`, metres) on white paper.
struct Grid {
    tags: Vec<(Marker, [f64; 2])>,
    squares: Vec<[f64; 4]>,
    /// The paper: `[x0, y0, x1, y1]` (metres).
    paper: [f64; 4],
}

impl Grid {
    fn half(m: &Marker) -> f64 {
        m.side_mm() / 2000.0
    }

    /// A Kalibr AprilGrid: `n × n` tag36h11 tags of `tag_m` with Kalibr's two-cell black border,
    /// gaps of `spacing × tag_m`, and a black square of the gap's size at every crossing of the
    /// gaps (the outer ones too), so each tag touches four squares at its corners.
    fn aprilgrid(n: usize, tag_m: f64, spacing: f64) -> Grid {
        let dict = builtin("apriltag_36h11").unwrap();
        let gap = spacing * tag_m;
        let pitch = tag_m + gap;
        let offset = (n as f64 - 1.0) * pitch / 2.0;
        let mut tags = Vec::new();
        for row in 0..n {
            for col in 0..n {
                let m = Marker::new(dict.clone(), row * n + col, tag_m * 1000.0, 2, 0).unwrap();
                // Kalibr numbers from the bottom-left, along x, rows upwards (y up).
                tags.push((
                    m,
                    [col as f64 * pitch - offset, row as f64 * pitch - offset],
                ));
            }
        }
        let mut squares = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                let x = i as f64 * pitch - offset - tag_m / 2.0 - gap;
                let y = j as f64 * pitch - offset - tag_m / 2.0 - gap;
                squares.push([x, y, x + gap, y + gap]);
            }
        }
        let e = offset + tag_m / 2.0 + 2.0 * gap;
        Grid {
            tags,
            squares,
            paper: [-e, -e, e, e],
        }
    }

    /// An ArUco chessboard: a `cols × rows` checkerboard of `square_m` squares whose dark
    /// squares are 4x4_50 markers (one-cell border, no quiet zone), so every marker meets its
    /// diagonal neighbours at its corners.
    fn aruco_chessboard(cols: usize, rows: usize, square_m: f64) -> Grid {
        let dict = builtin("4x4_50").unwrap();
        let (ox, oy) = (
            (cols as f64 - 1.0) * square_m / 2.0,
            (rows as f64 - 1.0) * square_m / 2.0,
        );
        let mut tags = Vec::new();
        for row in 0..rows {
            for col in 0..cols {
                if (row + col) % 2 == 0 {
                    let m = Marker::new(dict.clone(), tags.len(), square_m * 1000.0, 1, 0).unwrap();
                    tags.push((m, [col as f64 * square_m - ox, oy - row as f64 * square_m]));
                }
            }
        }
        let (ex, ey) = (ox + square_m, oy + square_m);
        Grid {
            tags,
            squares: Vec::new(),
            paper: [-ex, -ey, ex, ey],
        }
    }
}

impl Target for Grid {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        let [x0, y0, x1, y1] = self.paper;
        if !(x0..=x1).contains(&x_m) || !(y0..=y1).contains(&y_m) {
            return None;
        }
        for (m, [cx, cy]) in &self.tags {
            let h = Grid::half(m);
            if (x_m - cx).abs() < h && (y_m - cy).abs() < h {
                return m.surface(x_m - cx, y_m - cy);
            }
        }
        if self
            .squares
            .iter()
            .any(|[a, b, c, d]| (*a..*c).contains(&x_m) && (*b..*d).contains(&y_m))
        {
            return Some(Surface::InkBlack);
        }
        Some(Surface::PaperWhite)
    }

    fn ids(&self) -> Vec<usize> {
        self.tags.iter().map(|(m, _)| m.id()).collect()
    }

    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        self.tags
            .iter()
            .map(|(m, [cx, cy])| {
                let h = Grid::half(m);
                [
                    Point2::new(cx - h, cy + h),
                    Point2::new(cx + h, cy + h),
                    Point2::new(cx + h, cy - h),
                    Point2::new(cx - h, cy - h),
                ]
            })
            .collect()
    }
}

/// Poses: frontal, tilted about the target's x and y axes, and turned in its plane.
fn poses(distance_m: f64) -> Vec<(&'static str, CameraFromTarget)> {
    let turn =
        |axis: Vector3<f64>, deg: f64| UnitQuaternion::from_scaled_axis(axis * deg.to_radians());
    let base = CameraFromTarget::frontal(0.0, 0.0, distance_m);
    vec![
        ("frontal", base),
        (
            "tilted 35° about x",
            base.rotated_in_target(turn(Vector3::x(), 35.0)),
        ),
        (
            "tilted 30° about y",
            base.rotated_in_target(turn(Vector3::y(), -30.0)),
        ),
        (
            "turned 20° in plane",
            base.rotated_in_target(turn(Vector3::z(), 20.0)),
        ),
    ]
}

/// Every marker found with the right id and each corner within `tolerance_px` of the truth.
fn every_marker_found(grid: &Grid, border: usize, distance_m: f64, tolerance_px: f64) {
    let renderer = Renderer::new(Camera::visual_preset()).unwrap();
    let dict = grid.tags[0].0.dictionary().clone();
    let mut config = DetectorConfig::default();
    config.decode.border_cells = border;
    for (name, pose) in poses(distance_m) {
        let (image, truth) = renderer
            .visual(grid, &pose, &VisualScene::default(), 7)
            .unwrap();
        let found = detect(&image, &dict, &config);
        let mut worst = 0.0f64;
        let mut missing = Vec::new();
        for (id, corners) in truth.ids.iter().zip(&truth.corners_px) {
            match found.iter().find(|d| d.id == *id) {
                Some(d) => {
                    for (ours, truth) in d.corners.iter().zip(corners) {
                        worst = worst.max((ours - truth).norm());
                    }
                }
                None => missing.push(*id),
            }
        }
        let wrong: Vec<usize> = found
            .iter()
            .map(|d| d.id)
            .filter(|id| !truth.ids.contains(id))
            .collect();
        println!(
            "{name} at {distance_m} m: found {}/{}, worst corner {worst:.3} px, wrong ids {wrong:?}",
            truth.ids.len() - missing.len(),
            truth.ids.len()
        );
        assert!(missing.is_empty(), "{name}: missing {missing:?}");
        assert!(wrong.is_empty(), "{name}: wrong ids {wrong:?}");
        assert_eq!(
            found.len(),
            truth.ids.len(),
            "{name}: one detection per marker"
        );
        assert!(
            worst <= tolerance_px,
            "{name}: a corner {worst:.3} px from the truth"
        );
        // The same detector without the cutting at pinches misses markers here: the scene
        // does test it.
        let mut unsplit = config.clone();
        unsplit.quads.max_pinch_px = 0;
        let without = detect(&image, &dict, &unsplit).len();
        assert!(
            without < truth.ids.len(),
            "{name}: found {without} without cutting at pinches"
        );
    }
}

/// The bound for clean renders: corners within 0.5 px.
const CLEAN_TOLERANCE_PX: f64 = 0.5;

#[test]
fn every_tag_of_a_rendered_aprilgrid_is_found() {
    // Kalibr's default 6 × 6 grid of 88 mm tags, spacing 0.3 (0.77 m across with its outer
    // squares): the whole grid in the 1440 × 1080 preset from 1.4 m, about 110 px per tag
    // (11 px per cell) there and 64 px (6.4 px per cell) at 2.4 m.
    let grid = Grid::aprilgrid(6, 0.088, 0.3);
    every_marker_found(&grid, 2, 1.4, CLEAN_TOLERANCE_PX);
    every_marker_found(&grid, 2, 2.4, CLEAN_TOLERANCE_PX);
}

#[test]
fn every_marker_of_a_rendered_aruco_chessboard_is_found() {
    // 7 × 5 squares of 60 mm, 18 markers meeting at their corners.
    let grid = Grid::aruco_chessboard(7, 5, 0.06);
    every_marker_found(&grid, 1, 0.8, CLEAN_TOLERANCE_PX);
    every_marker_found(&grid, 1, 1.6, CLEAN_TOLERANCE_PX);
}

//! Render targets of markers whose corners touch other dark squares: a Kalibr AprilGrid (a
//! black square at every crossing of the gaps between its tags) and an ArUco chessboard (markers
//! as the dark squares of a checkerboard, meeting at their corners). The touching-marker tests
//! and the detector's bench render them through [`super::Renderer`] like any [`Target`].

use crate::model::dictionary::builtin;
use crate::model::marker::Marker;
use crate::model::target::{Surface, Target};
use nalgebra::Point2;

/// Markers (each with its centre in the target frame, metres) and black squares
/// (`[x0, y0, x1, y1]`, metres) on white paper.
pub struct TouchingGrid {
    /// The markers and their centres (metres, target frame: x right, y up).
    pub tags: Vec<(Marker, [f64; 2])>,
    /// The black squares: `[x0, y0, x1, y1]` (metres).
    pub squares: Vec<[f64; 4]>,
    /// The paper: `[x0, y0, x1, y1]` (metres).
    pub paper: [f64; 4],
}

impl TouchingGrid {
    fn half(m: &Marker) -> f64 {
        m.side_mm() / 2000.0
    }

    /// A Kalibr AprilGrid: `n × n` tag36h11 tags of `tag_m` with Kalibr's two-cell black border,
    /// gaps of `spacing × tag_m`, and a black square of the gap's size at every crossing of the
    /// gaps (the outer ones too), so each tag touches four squares at its corners.
    pub fn aprilgrid(n: usize, tag_m: f64, spacing: f64) -> TouchingGrid {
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
        TouchingGrid {
            tags,
            squares,
            paper: [-e, -e, e, e],
        }
    }

    /// An ArUco chessboard: a `cols × rows` checkerboard of `square_m` squares whose dark
    /// squares are 4x4_50 markers (one-cell border, no quiet zone), so every marker meets its
    /// diagonal neighbours at its corners.
    pub fn aruco_chessboard(cols: usize, rows: usize, square_m: f64) -> TouchingGrid {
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
        TouchingGrid {
            tags,
            squares: Vec::new(),
            paper: [-ex, -ey, ex, ey],
        }
    }
}

impl Target for TouchingGrid {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        let [x0, y0, x1, y1] = self.paper;
        if !(x0..=x1).contains(&x_m) || !(y0..=y1).contains(&y_m) {
            return None;
        }
        for (m, [cx, cy]) in &self.tags {
            let h = TouchingGrid::half(m);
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
                let h = TouchingGrid::half(m);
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

//! Stage 4: sub-pixel corners from the gray-level edges.
//!
//! Each side of the marker's outer border is sampled at points between its corners; at each,
//! the intensity profile across the edge (bilinear, ¼-px steps) is searched for the crossing of
//! the level midway between the marker's dark and light levels, which is where a blurred step
//! edge truly lies. A total-least-squares line is fitted to the crossings of each side, and the
//! corners are the intersections of adjacent lines. This uses every pixel along the edge, unlike
//! a corner-window search (OpenCV's cornerSubPix), so it is robust to blur and noise.

use crate::image::Gray8;
use nalgebra::{Matrix2, Point2, Vector2};

/// A line through `point` with unit `direction`.
#[derive(Debug, Clone, Copy)]
struct Line {
    point: Point2<f64>,
    direction: Vector2<f64>,
}

fn fit_line(points: &[Point2<f64>]) -> Option<Line> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / n;
    let mut cov = Matrix2::zeros();
    for p in points {
        let d = p.coords - mean;
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let k = if eig.eigenvalues[0] > eig.eigenvalues[1] {
        0
    } else {
        1
    };
    let direction = eig.eigenvectors.column(k).into_owned();
    Some(Line {
        point: Point2::from(mean),
        direction,
    })
}

fn intersect(a: &Line, b: &Line) -> Option<Point2<f64>> {
    let m = Matrix2::from_columns(&[a.direction, -b.direction]);
    let t = m.try_inverse()? * (b.point - a.point);
    Some(a.point + a.direction * t[0])
}

/// The sub-pixel crossing of `level` along the profile from `start` in direction `normal`
/// (dark inside → light outside), searched over ±`reach` px; `None` if there is none.
fn crossing(
    image: &Gray8,
    start: Point2<f64>,
    normal: Vector2<f64>,
    reach: f64,
    level: f64,
) -> Option<Point2<f64>> {
    let step = 0.25;
    let steps = (2.0 * reach / step) as i32;
    let mut prev_t = -reach;
    let mut prev_v = image.sample(start.x + normal.x * prev_t, start.y + normal.y * prev_t);
    let mut best: Option<(f64, f64)> = None; // (|t|, t)
    for k in 1..=steps {
        let t = -reach + k as f64 * step;
        let v = image.sample(start.x + normal.x * t, start.y + normal.y * t);
        if prev_v <= level && v > level {
            let frac = (level - prev_v) / (v - prev_v);
            let tc = prev_t + frac * step;
            if best.is_none_or(|(d, _)| tc.abs() < d) {
                best = Some((tc.abs(), tc));
            }
        }
        prev_t = t;
        prev_v = v;
    }
    best.map(|(_, t)| start + normal * t)
}

/// Refines corners (clockwise on screen, any start) of a dark square on a light surround with
/// dark/light `levels`; returns the input corners where a side cannot be fitted.
pub fn refine(
    image: &Gray8,
    corners: &[Point2<f64>; 4],
    levels: (f64, f64),
    cells_per_side: usize,
) -> [Point2<f64>; 4] {
    let level = 0.5 * (levels.0 + levels.1);
    let mut lines = Vec::with_capacity(4);
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let along = b - a;
        let len = along.norm();
        if len < 4.0 {
            return *corners;
        }
        let dir = along / len;
        // Clockwise on screen with y down: the outside is to the left of the direction of travel.
        let outward = Vector2::new(dir.y, -dir.x);
        let cell = len / cells_per_side.max(1) as f64;
        let reach = (0.4 * cell).clamp(1.5, 6.0);
        let samples = (len / 1.5).clamp(6.0, 200.0) as usize;
        let mut points = Vec::with_capacity(samples);
        for s in 0..samples {
            // Stay off the corners, where the two edges' blur overlaps.
            let t = 0.12 + 0.76 * (s as f64 + 0.5) / samples as f64;
            if let Some(p) = crossing(image, a + along * t, outward, reach, level) {
                points.push(p);
            }
        }
        if points.len() < samples / 3 {
            return *corners;
        }
        // One round of outlier rejection: drop crossings more than 1 px off the first fit.
        let Some(first) = fit_line(&points) else {
            return *corners;
        };
        let normal = Vector2::new(-first.direction.y, first.direction.x);
        let kept: Vec<Point2<f64>> = points
            .into_iter()
            .filter(|p| (p - first.point).dot(&normal).abs() < 1.0)
            .collect();
        let Some(line) = fit_line(&kept) else {
            return *corners;
        };
        lines.push(line);
    }
    let mut out = *corners;
    for k in 0..4 {
        // Corner k is where side k−1 (ending at it) meets side k (starting at it).
        let Some(p) = intersect(&lines[(k + 3) % 4], &lines[k]) else {
            return *corners;
        };
        if (p - corners[k]).norm() > 0.25 * (corners[(k + 1) % 4] - corners[k]).norm() + 2.0 {
            return *corners;
        }
        out[k] = p;
    }
    out
}

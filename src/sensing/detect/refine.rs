//! Stage 4: sub-pixel corners from the gray-level edges.
//!
//! Each side of the marker's outer border is sampled at points between its corners; at each,
//! the intensity profile across the edge (bilinear, ¼-px steps) is searched for the crossing of
//! the level midway between the marker's dark and light levels, which is where a blurred step
//! edge truly lies. A total-least-squares line is fitted to the crossings of each side, and the
//! corners are the intersections of adjacent lines. This uses every pixel along the edge, unlike
//! a corner-window search (OpenCV's cornerSubPix), so it is robust to blur and noise.
//!
//! **Glare** adds light to the image, so across an edge under a glare blob both ends of the
//! profile read brighter than the marker's levels and the crossing of the marker's midway level
//! moves into the dark side. Blur instead moves the two ends symmetrically towards each other,
//! leaving their midpoint in place. So where *both* ends are lifted (by more than [`LIFT`] of
//! the contrast), the level searched is the marker's plus the lift (the median over the
//! profile and its [`LIFT_WINDOW`] neighbours on each side, as glare varies smoothly); where the
//! inner end is lifted and the outer one clipped at full scale the lift cannot be measured and
//! the profile is dropped. A side clipped in part is fitted to the crossings left when they are
//! a stretch long enough to extrapolate ([`MIN_CLIPPED_SIDE_PART`]); a side left with fewer is
//! replaced by the candidate's own side, so the corners away from the glare are still refined
//! (such a reading is not reported: its corners are only the candidate's).

use nalgebra::{Matrix2, Point2, Vector2};

use super::stats::{CLIPPED, median};

/// A line through `point` with unit `direction`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Line {
    point: Point2<f64>,
    direction: Vector2<f64>,
}

/// The total least-squares line through `points` (at least 3).
pub(crate) fn fit_line(points: &[Point2<f64>]) -> Option<Line> {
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

/// Where two lines meet (`None` when parallel).
pub(crate) fn intersect(a: &Line, b: &Line) -> Option<Point2<f64>> {
    let m = Matrix2::from_columns(&[a.direction, -b.direction]);
    let t = m.try_inverse()? * (b.point - a.point);
    Some(a.point + a.direction * t[0])
}

/// The sub-pixel crossing of `level` in `profile` (samples `STEP` px apart from −`reach`, dark
/// inside → light outside), as a signed offset from the profile's middle; the crossing nearest
/// the middle, or `None` if there is none.
fn crossing(profile: &[f64], reach: f64, level: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    for k in 1..profile.len() {
        let (prev_v, v) = (profile[k - 1], profile[k]);
        if prev_v <= level && v > level {
            let frac = (level - prev_v) / (v - prev_v);
            let tc = -reach + (k - 1) as f64 * STEP + frac * STEP;
            if best.is_none_or(|d| tc.abs() < d.abs()) {
                best = Some(tc);
            }
        }
    }
    best
}

/// Profile sampling step (px).
const STEP: f64 = 0.25;

/// Both profile ends brighter than the marker's levels by this fraction of its contrast: glare.
pub const LIFT: f64 = 0.05;

/// An inner (dark) end lifted by this fraction of the contrast with a clipped outer end: glare
/// that saturates the edge, whose profile is dropped.
pub const CLIPPED_LIFT: f64 = 0.2;

/// Profiles on each side whose lifts are pooled (by their median).
pub const LIFT_WINDOW: usize = 2;

/// A side partly clipped by glare is fitted to the crossings of its other profiles when they
/// are at least this part of its profiles (1/N), and at least [`MIN_SIDE_CROSSINGS`]. Measured
/// on the bench's glare scenes: stretches of 0.20–0.33 of a side (10 to 51 crossings) fitted
/// lines that put every corner within 1.8 px of the truth; a stretch of 0.12 (8 crossings)
/// put one 3.4 px off, so a part of 1/8 is refused. Unclipped sides need a third.
pub const MIN_CLIPPED_SIDE_PART: usize = 5;

/// The fewest crossings a side is fitted to.
pub const MIN_SIDE_CROSSINGS: usize = 6;

/// Refined corners and how well the edges fitted them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refined {
    /// The corners (the input ones where a side could not be fitted).
    pub corners: [Point2<f64>; 4],
    /// RMS distance (px) of the edge crossings kept from their sides' fitted lines; `None`
    /// when the corners were not refined. A straight, sharp edge gives a few hundredths of a
    /// pixel; a curved side (lens distortion), an occluder or a wrong candidate more.
    pub edge_residual_px: Option<f64>,
    /// The sides whose edges were fitted: 4, or fewer where glare clipped a side and the
    /// candidate's own side stood in (its corners are then only as good as the candidate's).
    pub sides_fitted: usize,
}

/// Refines corners (clockwise on screen, any start) of a dark square on a light surround with
/// dark/light `levels`; returns the input corners where a side cannot be fitted. With `shaded`
/// (levels that vary across the marker, read at its middle), a profile whose two ends both lie
/// below the levels by [`LIFT`] is searched at its own midway level too, as a lifted one is.
pub fn refine(
    image: crate::model::image::GrayRef<'_>,
    corners: &[Point2<f64>; 4],
    levels: (f64, f64),
    cells_per_side: usize,
    shaded: bool,
) -> Refined {
    let unrefined = Refined {
        corners: *corners,
        edge_residual_px: None,
        sides_fitted: 0,
    };
    let mut squared = 0.0;
    let mut crossings = 0usize;
    let mut lines = Vec::with_capacity(4);
    let mut unfitted = 0;
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let along = b - a;
        let len = along.norm();
        if len < 4.0 {
            return unrefined;
        }
        let dir = along / len;
        // Clockwise on screen with y down: the outside is to the left of the direction of travel.
        let outward = Vector2::new(dir.y, -dir.x);
        let cell = len / cells_per_side.max(1) as f64;
        let reach = (0.4 * cell).clamp(1.5, 6.0);
        let samples = (len / 1.5).clamp(6.0, 200.0) as usize;
        let steps = (2.0 * reach / STEP) as usize;
        let end = (steps / 6).max(1);
        let mid = 0.5 * (levels.0 + levels.1);
        let contrast = levels.1 - levels.0;
        let mut profiles = Vec::with_capacity(samples * (steps + 1));
        let mut starts = Vec::with_capacity(samples);
        // Per profile: how far glare lifts it (0 where it does not, NaN where it is clipped).
        let mut lifts = Vec::with_capacity(samples);
        // ... and for a clipped profile, its inner end's lift where the marker's midway level
        // lifted by it still lies below full scale (NaN where it does not).
        let mut inner_lifts = Vec::with_capacity(samples);
        for s in 0..samples {
            // Stay off the corners, where the two edges' blur overlaps.
            let t = 0.12 + 0.76 * (s as f64 + 0.5) / samples as f64;
            let start = a + along * t;
            let first = profiles.len();
            // A plain loop (an `extend` over a map called the sampling once per element,
            // out of line, reloading the image's size each time).
            for k in 0..=steps {
                let u = -reach + k as f64 * STEP;
                profiles.push(image.sample(start.x + outward.x * u, start.y + outward.y * u));
            }
            let profile = &profiles[first..];
            let inner = profile[..end].iter().sum::<f64>() / end as f64;
            let outer = profile[steps + 1 - end..].iter().sum::<f64>() / end as f64;
            let (up_in, up_out) = (inner - levels.0, outer - levels.1);
            let clipped = up_in > CLIPPED_LIFT * contrast && outer >= CLIPPED;
            let lift = if clipped {
                f64::NAN
            } else if up_in.min(up_out) > LIFT * contrast
                || (shaded && up_in.max(up_out) < -LIFT * contrast)
            {
                0.5 * (up_in + up_out)
            } else {
                0.0
            };
            starts.push(start);
            lifts.push(lift);
            inner_lifts.push(if !clipped {
                lift
            } else if mid + up_in < CLIPPED {
                up_in
            } else {
                f64::NAN
            });
        }
        let mut points = Vec::with_capacity(samples);
        let mut near = Vec::with_capacity(2 * LIFT_WINDOW + 1);
        // The side's line through the crossings of its profiles at the marker's midway level
        // lifted by `lifts` (NaN: a profile not searched), with the squared residuals and the
        // number of crossings kept; `None` when too few cross.
        let mut fit_side = |lifts: &[f64]| -> Option<(Line, f64, usize)> {
            points.clear();
            for s in 0..samples {
                if lifts[s].is_nan() {
                    continue;
                }
                near.clear();
                near.extend(
                    lifts[s.saturating_sub(LIFT_WINDOW)..(s + LIFT_WINDOW + 1).min(samples)]
                        .iter()
                        .copied()
                        .filter(|v| !v.is_nan()),
                );
                let lift = if near.is_empty() {
                    0.0
                } else {
                    median(&mut near).unwrap_or(0.0)
                };
                let level = mid + lift;
                let profile = &profiles[s * (steps + 1)..(s + 1) * (steps + 1)];
                if let Some(u) = crossing(profile, reach, level) {
                    points.push(starts[s] + outward * u);
                }
            }
            // Where glare clipped part of the side, the crossings left (a stretch of it) fit
            // it when they are a fifth of its profiles; elsewhere a third.
            let clipped = lifts.iter().filter(|v| v.is_nan()).count();
            let needed = if clipped > 0 {
                (samples / MIN_CLIPPED_SIDE_PART).max(MIN_SIDE_CROSSINGS)
            } else {
                samples / 3
            };
            if points.len() < needed {
                return None;
            }
            // One round of outlier rejection: drop crossings more than 1 px off the first fit.
            let first = fit_line(&points)?;
            let normal = Vector2::new(-first.direction.y, first.direction.x);
            let kept: Vec<Point2<f64>> = points
                .iter()
                .copied()
                .filter(|p| (p - first.point).dot(&normal).abs() < 1.0)
                .collect();
            let line = fit_line(&kept)?;
            let normal = Vector2::new(-line.direction.y, line.direction.x);
            let squared = kept
                .iter()
                .map(|p| (p - line.point).dot(&normal).powi(2))
                .sum::<f64>();
            Some((line, squared, kept.len()))
        };
        let clipped = lifts.iter().filter(|v| v.is_nan()).count();
        // A side that glare clips too much to fit from its unclipped profiles: its clipped
        // profiles searched too, at the level their inner end's lift gives (glare adds the
        // same light to both sides of an edge).
        let fitted = fit_side(&lifts).or_else(|| {
            (clipped >= samples / 3)
                .then(|| fit_side(&inner_lifts))
                .flatten()
        });
        let fitted = fitted.map(|(line, sq, n)| {
            squared += sq;
            crossings += n;
            line
        });
        match fitted {
            Some(line) => lines.push(line),
            None if clipped < samples / 3 => return unrefined,
            // Glare clips the side: the candidate's own side stands in, so that the other
            // corners are still refined.
            None => {
                unfitted += 1;
                lines.push(Line {
                    point: a,
                    direction: dir,
                })
            }
        }
    }
    if unfitted == 4 {
        return unrefined;
    }
    let mut out = *corners;
    for k in 0..4 {
        // Corner k is where side k−1 (ending at it) meets side k (starting at it).
        let Some(p) = intersect(&lines[(k + 3) % 4], &lines[k]) else {
            return unrefined;
        };
        if (p - corners[k]).norm() > 0.25 * (corners[(k + 1) % 4] - corners[k]).norm() + 2.0 {
            return unrefined;
        }
        out[k] = p;
    }
    Refined {
        corners: out,
        edge_residual_px: (crossings > 0).then(|| (squared / crossings as f64).sqrt()),
        sides_fitted: 4 - unfitted,
    }
}

/// A detection whose weakest corner has less local contrast than this fraction of the marker's
/// ([`corner_contrast`]) is not reported. Measured with the bench's scenes (1 599 detections
/// of the rendered and the real sets): every detection on a real photo is at 0.65 or more;
/// below 0.45 lie 8 rendered detections under glare or heavy blur, three of them with a
/// corner 3.9–5.4 px from the truth and three more 1.4–1.7 px off.
pub const MIN_CORNER_CONTRAST: f64 = 0.45;

/// The weakest corner's local contrast, as a fraction of the marker's (`levels`: dark, light):
/// at each corner, the light just outside each of its two sides (half a cell out, beside the
/// corner's border cell) less the dark of that border cell's centre, the smaller of the two.
/// Glare adds light evenly and leaves this near 1; where it clips the light to full scale or
/// washes a corner out, the corner's edges are gone and its refined place is a guess.
///
/// `corners` in the decoder's order (the printed top-left first, clockwise); `cells` the
/// marker's cells per side, border included. The sides' outside is sampled, not the diagonal,
/// so markers touching at their corners (AprilGrids, ArUco chessboards) keep their contrast.
pub fn corner_contrast(
    image: crate::model::image::GrayRef<'_>,
    corners: &[Point2<f64>; 4],
    levels: (f64, f64),
    cells: usize,
) -> f64 {
    let Some(h) = super::decode::square_to_quad(corners) else {
        return 0.0;
    };
    let contrast = levels.1 - levels.0;
    if contrast <= 0.0 {
        return 0.0;
    }
    let half = 0.5 / cells.max(1) as f64;
    let at = |u: f64, v: f64| {
        let p = super::decode::apply(&h, u, v);
        image.sample(p.x, p.y)
    };
    [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
        .iter()
        .map(|&(cu, cv): &(f64, f64)| {
            // Inwards from the corner along u and v.
            let (su, sv) = (1.0 - 2.0 * cu, 1.0 - 2.0 * cv);
            let inside = at(cu + su * half, cv + sv * half);
            let beside_u = at(cu + su * half, cv - sv * half);
            let beside_v = at(cu - su * half, cv + sv * half);
            (beside_u.min(beside_v) - inside) / contrast
        })
        .fold(f64::INFINITY, f64::min)
}

/// How far each corner lies from where the marker's inner edges put it (px): for each
/// boundary between two cells of different colour inside the marker (its code's cells and its
/// border ring), the crossing of the level midway between the two cells' levels across the
/// middle of that boundary (under glare that clips it, the dark cell's level lifted by half
/// the marker's contrast) and its signed distance from where `corners` predict it; then the
/// corner displacements that explain those distances best (least squares, each boundary's
/// point moving with the corners through the homography they make). `None` for every corner
/// where the boundaries read (contrast enough: glare washes cells out) do not pin each corner
/// down.
///
/// A corner whose place is only extrapolated from far along its sides (glare washing it out)
/// can be pixels off; the cell edges near it then are too, while a well placed corner's lie
/// within a fraction of a pixel of their predicted places.
///
/// `corners` in the decoder's order (the printed top-left first, clockwise); `code` the
/// marker's code as printed, of `bits × bits` cells, inside a border of `border` cells;
/// `contrast` the marker's (light − dark).
pub fn inner_edge_corner_errors(
    image: crate::model::image::GrayRef<'_>,
    corners: &[Point2<f64>; 4],
    code: crate::model::dictionary::Code,
    bits: usize,
    border: usize,
    contrast: f64,
) -> [Option<f64>; 4] {
    let Some(h) = super::decode::square_to_quad(corners) else {
        return [None; 4];
    };
    let n = bits + 2 * border;
    let white = |r: usize, c: usize| code.square_cell(bits, border, r, c);
    let cell = 1.0 / n as f64;
    // The homographies with one corner coordinate moved by `NUDGE` px (x then y of each corner,
    // clockwise from the top-left): how a point of the marker moves with each corner.
    const NUDGE: f64 = 0.01;
    let nudged: Option<Vec<_>> = (0..8)
        .map(|j| {
            let mut moved = *corners;
            moved[j / 2][j % 2] += NUDGE;
            super::decode::square_to_quad(&moved)
        })
        .collect();
    let Some(nudged) = nudged else {
        return [None; 4];
    };
    // Normal equations of the corner displacements (x then y of each corner, clockwise from
    // the top-left) given each boundary's signed offset along its profile.
    let mut normal = nalgebra::SMatrix::<f64, 8, 8>::zeros();
    let mut rhs = nalgebra::SVector::<f64, 8>::zeros();
    let mut profile = Vec::new();
    // Boundary between cells `a` and `b` (row, col), `b` to the right of or below `a`.
    let mut measure = |(ar, ac): (usize, usize), (br, bc): (usize, usize)| {
        let (wa, wb) = (white(ar, ac), white(br, bc));
        if wa == wb {
            return;
        }
        // The boundary's middle, and the centres of the two cells, in the unit square.
        let (u, v) = if br == ar {
            (bc as f64 * cell, (ar as f64 + 0.5) * cell)
        } else {
            ((ac as f64 + 0.5) * cell, br as f64 * cell)
        };
        let (du, dv) = if br == ar {
            (0.5 * cell, 0.0)
        } else {
            (0.0, 0.5 * cell)
        };
        // From the dark cell towards the light one.
        let sign = if wb { 1.0 } else { -1.0 };
        let middle = super::decode::apply(&h, u, v);
        let towards = super::decode::apply(&h, u + sign * du, v + sign * dv) - middle;
        let half = towards.norm();
        if half < 2.0 {
            return;
        }
        let dir = towards / half;
        // Within 0.9 of the half cell, so a neighbouring boundary stays out of the profile.
        let steps = (1.8 * half / STEP) as usize;
        let reach = 0.5 * steps as f64 * STEP;
        profile.clear();
        profile.extend((0..=steps).map(|k| {
            let t = -reach + k as f64 * STEP;
            image.sample(middle.x + dir.x * t, middle.y + dir.y * t)
        }));
        let end = (steps / 6).max(1);
        let dark = profile[..end].iter().sum::<f64>() / end as f64;
        let light = profile[steps + 1 - end..].iter().sum::<f64>() / end as f64;
        if light - dark < MIN_INNER_EDGE_CONTRAST * contrast {
            return;
        }
        // Where glare clips the profile its light end's level is the sensor's, not the cell's:
        // the midway level is the dark end's lifted by half the marker's contrast (glare adds
        // the same light to both cells), when that lies under full scale.
        let level = if profile.iter().any(|&p| p >= CLIPPED) {
            dark + 0.5 * contrast
        } else {
            0.5 * (dark + light)
        };
        if level >= CLIPPED {
            return;
        }
        if let Some(t) = crossing(&profile, reach, level) {
            // How the boundary point moves with each corner coordinate, seen along the
            // profile's direction.
            let row = nalgebra::SVector::<f64, 8>::from_fn(|j, _| {
                (super::decode::apply(&nudged[j], u, v) - middle).dot(&dir) / NUDGE
            });
            normal += row * row.transpose();
            rhs += row * t;
        }
    };
    for r in 0..n {
        for c in 0..n {
            if c + 1 < n {
                measure((r, c), (r, c + 1));
            }
            if r + 1 < n {
                measure((r, c), (r + 1, c));
            }
        }
    }
    // The corners are pinned down when no combination of their moves is left to fewer than
    // the equivalent of 1/100 of a boundary read at a corner (the normal matrix's least
    // eigenvalue): otherwise too few boundaries were read (glare washing a quarter of the
    // marker out), or too many along one line, to place them by.
    let eigen = normal.symmetric_eigen();
    let least = eigen.eigenvalues.min();
    if least.is_nan() || least < MIN_INNER_EDGE_EIGENVALUE {
        return [None; 4];
    }
    let moved = eigen.eigenvectors
        * eigen
            .eigenvalues
            .map(|l| 1.0 / l)
            .component_mul(&(eigen.eigenvectors.transpose() * rhs));
    std::array::from_fn(|k| Some(Vector2::new(moved[2 * k], moved[2 * k + 1]).norm()))
}

/// The least eigenvalue of [`inner_edge_corner_errors`]' normal matrix it places corners by.
/// Measured: the readings it placed on the benches had 0.038-0.25 (a 4x4 marker of id 3 read
/// whole, 0.059); the two whose glare washed a quarter out, 1e-16.
const MIN_INNER_EDGE_EIGENVALUE: f64 = 0.01;

/// The least contrast (a fraction of the marker's) across an inner edge that
/// [`inner_edge_corner_errors`] reads it by.
pub const MIN_INNER_EDGE_CONTRAST: f64 = 0.25;

/// A reading whose corner contrast is under [`MIN_CORNER_CONTRAST`] is still reported when
/// every corner's [`inner_edge_corner_errors`] is measured and at most this (px): the benches'
/// wrong-corner bound (3 px) less the most an estimate of a corner within it ran under the
/// truth there (0.51 px). Measured on the bench's rendered scenes and boards, the 9 readings
/// under that contrast it placed: 7 with every corner within 2.7 px of the truth, estimated
/// 0.51 px under to 0.84 px over it (corner by corner); the two with a corner 9.23 and 50.8 px
/// off, estimated 9.20 and 49.2 px.
pub const MAX_INNER_EDGE_CORNER_ERROR_PX: f64 = 2.5;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::image::Gray8;

    /// A dark square `[x0, x1] × [y0, y1]` (exact pixel-area coverage) on a light surround, plus
    /// a gaussian glare blob, clipped to 0..=255.
    fn square_with_glare(
        (x0, x1, y0, y1): (f64, f64, f64, f64),
        (dark, light): (f64, f64),
        glare: ([f64; 2], f64, f64),
    ) -> Gray8 {
        let (w, h) = (200u32, 200u32);
        let overlap = |lo: f64, hi: f64, c: f64| (hi.min(c + 0.5) - lo.max(c - 0.5)).max(0.0);
        let ([gx, gy], sigma, peak) = glare;
        let data = (0..w * h)
            .map(|i| {
                let (x, y) = (f64::from(i % w), f64::from(i / w));
                let ink = overlap(x0, x1, x) * overlap(y0, y1, y);
                let g =
                    peak * (-((x - gx).powi(2) + (y - gy).powi(2)) / (2.0 * sigma * sigma)).exp();
                (light + (dark - light) * ink + g).round().clamp(0.0, 255.0) as u8
            })
            .collect();
        Gray8 {
            width: w,
            height: h,
            data,
        }
    }

    #[test]
    fn a_corner_washed_out_by_glare_has_no_contrast_left() {
        let square = (50.3, 150.6, 49.8, 150.2);
        let corners = [
            Point2::new(50.3, 49.8),
            Point2::new(150.6, 49.8),
            Point2::new(150.6, 150.2),
            Point2::new(50.3, 150.2),
        ];
        let levels = (30.0, 150.0);
        let contrast = |glare| {
            let image = square_with_glare(square, levels, glare);
            corner_contrast(image.view(), &corners, levels, 6)
        };
        // No glare, and broad glare that lifts both sides of every edge alike (by up to 60).
        let clean = contrast(([0.0, 0.0], 1.0, 0.0));
        let lifted = contrast(([100.0, 100.0], 300.0, 60.0));
        // Glare on the top-left corner that clips both sides of it at full scale.
        let washed = contrast(([50.3, 49.8], 15.0, 400.0));
        assert!(
            clean > 0.95 && lifted > 0.95,
            "clean {clean}, lifted {lifted}"
        );
        assert!(washed < MIN_CORNER_CONTRAST, "washed out {washed}");
    }

    /// The square the glare tests refine: its extent `(x0, x1, y0, y1)`, its true corners, the
    /// candidate's corners a pixel or so off (as the quad stage gives them), and its levels.
    #[allow(clippy::type_complexity)]
    fn glare_square() -> (
        (f64, f64, f64, f64),
        [Point2<f64>; 4],
        [Point2<f64>; 4],
        (f64, f64),
    ) {
        let (x0, x1, y0, y1) = (50.3, 150.6, 49.8, 150.2);
        let truth = [
            Point2::new(x0, y0),
            Point2::new(x1, y0),
            Point2::new(x1, y1),
            Point2::new(x0, y1),
        ];
        let start = [
            Point2::new(51.0, 51.0),
            Point2::new(150.0, 50.0),
            Point2::new(149.0, 149.0),
            Point2::new(51.0, 150.0),
        ];
        ((x0, x1, y0, y1), truth, start, (30.0, 150.0))
    }

    #[test]
    fn a_side_whose_light_glare_clips_is_fitted_by_its_dark_sides_lift() {
        let (square, truth, start, levels) = glare_square();
        // Glare of 150 centred on the right side: the light beside it clips at full scale over
        // its middle 70 px (most of its profiles), the dark stays under it (at most 180).
        let image = square_with_glare(square, levels, ([150.6, 100.0], 40.0, 150.0));
        let refined = refine(image.view(), &start, levels, 6, false);
        assert_eq!(refined.sides_fitted, 4);
        // The bound of an unblurred edge's bilinear profile (0.15 px, above) doubled for the
        // glare's slope across each profile.
        for (k, (found, truth)) in refined.corners.iter().zip(truth).enumerate() {
            let err = (found - truth).norm();
            assert!(err < 0.3, "corner {k} found {err} px off");
        }
    }

    /// A 4x4_50 marker (id 3, a one-cell border, 20 px cells) with its top-left corner at
    /// (40.3, 39.8), on a light surround.
    fn marker_image(
        dark: f64,
        light: f64,
    ) -> (Gray8, [Point2<f64>; 4], crate::model::dictionary::Code) {
        let dictionary = crate::model::dictionary::builtin("4x4_50").unwrap();
        let code = dictionary.code(3).unwrap();
        let (x0, y0, cell) = (40.3, 39.8, 20.0);
        let (w, h) = (200u32, 200u32);
        let overlap = |lo: f64, hi: f64, c: f64| (hi.min(c + 0.5) - lo.max(c - 0.5)).max(0.0);
        let data = (0..w * h)
            .map(|i| {
                let (x, y) = (f64::from(i % w), f64::from(i / w));
                let mut ink = 0.0;
                for r in 0..6 {
                    for c in 0..6 {
                        let inside = (1..5).contains(&r) && (1..5).contains(&c);
                        if inside && code.cell(4, r - 1, c - 1) {
                            continue;
                        }
                        let (cx, cy) = (x0 + c as f64 * cell, y0 + r as f64 * cell);
                        ink += overlap(cx, cx + cell, x) * overlap(cy, cy + cell, y);
                    }
                }
                (light + (dark - light) * ink).round() as u8
            })
            .collect();
        let side = 6.0 * cell;
        let corners = [
            Point2::new(x0, y0),
            Point2::new(x0 + side, y0),
            Point2::new(x0 + side, y0 + side),
            Point2::new(x0, y0 + side),
        ];
        (
            Gray8 {
                width: w,
                height: h,
                data,
            },
            corners,
            code,
        )
    }

    #[test]
    fn inner_edges_place_true_corners_on_themselves_and_tell_a_moved_corner_by_its_move() {
        let (image, corners, code) = marker_image(30.0, 200.0);
        let errors = |corners: &[Point2<f64>; 4]| {
            inner_edge_corner_errors(image.view(), corners, code, 4, 1, 170.0)
        };
        // At the true corners every corner is placed within the bilinear profile's error.
        for (k, o) in errors(&corners).iter().enumerate() {
            let o = o.expect("id 3's inner edges pin every corner down");
            assert!(o < 0.15, "corner {k}: estimated {o} px off");
        }
        // The bottom-right corner moved along the diagonal: the estimate for it is the move,
        // and the others stay where they were, each within 0.2 px (the bound above, plus the
        // profile's error over a cell's edge displaced by the move).
        for d in [2.0, 3.5, 5.0] {
            let mut moved = corners;
            moved[2] += Vector2::new(d, d);
            let o = errors(&moved).map(|o| o.expect("placed"));
            let off = d * std::f64::consts::SQRT_2;
            assert!((o[2] - off).abs() < 0.2, "moved {off} px: {o:?}");
            for k in [0, 1, 3] {
                assert!(o[k] < 0.2, "moved {off} px: {o:?}");
            }
        }
        // 3.5 px along each axis is flagged.
        assert!(
            errors(&{
                let mut moved = corners;
                moved[2] += Vector2::new(3.5, 3.5);
                moved
            })[2]
                .is_some_and(|o| o > MAX_INNER_EDGE_CORNER_ERROR_PX)
        );
    }

    #[test]
    fn glare_clipping_the_light_cells_does_not_move_the_corners_their_edges_place() {
        let (mut image, corners, code) = marker_image(30.0, 200.0);
        // Blurred (a 5 × 5 box, about σ 1.4 px), then glare of 120 (σ 40 px) on the top-right
        // corner: the light cells near it clip at full scale, the dark ones stay under it (at
        // most 150).
        let sharp = image.data.clone();
        let (cx, cy) = (corners[1].x, corners[1].y);
        for (i, p) in image.data.iter_mut().enumerate() {
            let (x, y) = ((i % 200) as i64, (i / 200) as i64);
            let mut sum = 0.0;
            for dy in -2..=2 {
                for dx in -2..=2 {
                    let (sx, sy) = ((x + dx).clamp(0, 199), (y + dy).clamp(0, 199));
                    sum += f64::from(sharp[(sy * 200 + sx) as usize]);
                }
            }
            let (gx, gy) = (x as f64 - cx, y as f64 - cy);
            let glare = 120.0 * (-(gx * gx + gy * gy) / (2.0 * 40.0 * 40.0)).exp();
            *p = (sum / 25.0 + glare).min(255.0).round() as u8;
        }
        let errors = inner_edge_corner_errors(image.view(), &corners, code, 4, 1, 170.0);
        // Under 0.5 px: the glare's slope (up to 1.8 DN/px) lifts the edge's true midway level
        // by up to 9 DN over the half cell between its dark end and the edge, about 0.2 px of
        // the blurred edge, and the corners are extrapolated from the edges. Measured 0.44 px;
        // with the midway level of the clipped profiles' ends, 0.78 px.
        for (k, o) in errors.iter().enumerate() {
            let o = o.expect("placed");
            assert!(o < 0.5, "corner {k}: estimated {o} px off: {errors:?}");
        }
    }

    #[test]
    fn glare_over_a_side_neither_shifts_nor_tilts_its_line() {
        let (square, truth, start, levels) = glare_square();
        // Over the right side (its clean corners must come out as if there were no glare, 0.15 px
        // being the bound of an unblurred edge's bilinear profile): lifting it (peak 90 on a
        // white of 150) around its middle; saturating its top third; saturating its top two
        // thirds, when the line fitted to the bottom third places the top-right corner; and
        // saturating more of it, when the candidate's side stands in and only the left corners
        // are checked.
        for (centre, sigma, peak, checked, sides) in [
            ([150.0, 100.0], 20.0, 90.0, &[0, 1, 2, 3][..], 4),
            ([150.0, 55.0], 12.0, 400.0, &[0, 1, 2, 3][..], 4),
            ([150.0, 80.0], 20.0, 400.0, &[0, 2, 3][..], 4),
            ([150.0, 100.0], 30.0, 400.0, &[0, 3][..], 3),
        ] {
            let image = square_with_glare(square, levels, (centre, sigma, peak));
            let refined = refine(image.view(), &start, levels, 6, false);
            // Only the side that glare saturates over most of its length is not fitted.
            assert_eq!(refined.sides_fitted, sides, "glare at {centre:?}");
            let found = refined.corners;
            for &k in checked {
                let err = (found[k] - truth[k]).norm();
                assert!(
                    err < 0.15,
                    "glare at {centre:?} peak {peak}: corner {} found at {}",
                    truth[k],
                    found[k]
                );
            }
            // The corner placed by a third of its side, extrapolated over the other two: the
            // 0.15 px of its crossings' line times about two (measured: 0.30 px).
            if centre == [150.0, 80.0] {
                let err = (found[1] - truth[1]).norm();
                assert!(err < 0.4, "the top-right corner found {err} px off");
            }
        }
    }
}

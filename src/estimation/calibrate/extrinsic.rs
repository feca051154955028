//! Extrinsic calibration of two calibrated cameras (e.g. the visual and the thermal one) from
//! simultaneous views of a calibration board of any pattern (circles, checkerboard, AprilGrid):
//! stereo calibration with the intrinsics fixed.
//!
//! Each pair's board pose is found in each camera ([`view_pose`]); their compositions
//! M_{b,a} = M_{b,board} · M_{a,board}⁻¹ are averaged (quaternion mean, mean translation) as
//! the start; Levenberg–Marquardt then refines M_{b,a} and every pair's board pose in camera a
//! on the reprojection errors in both images (the points each camera saw: an AprilGrid's
//! partial views count), after removing each circle's perspective bias through the current
//! solution (corners have none).

use super::pose_from;
use crate::designs::board::{Board, CircleBoard};
use crate::error::Error;
use crate::estimation::board_detect::perspective_bias;
use crate::model::camera::{Camera, CameraFromTarget};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{
    DMatrix, DVector, Dyn, Isometry3, Owned, Point2, Point3, Quaternion, Translation3,
    UnitQuaternion, Vector3,
};

/// The pose of a planar target (object points with z = 0, metres) in a calibrated camera from
/// its points' pixels: a homography on the undistorted points, then Levenberg–Marquardt on the
/// reprojection error ([`super::refine_pose`]); with the RMS (px). `None` when the points are
/// fewer than 4, degenerate, or the solution diverges.
pub fn planar_pose(
    camera: &Camera,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> Option<(CameraFromTarget, f64)> {
    if image.len() != object.len() || object.len() < 4 {
        return None;
    }
    let plane: Vec<Point2<f64>> = object.iter().map(|p| Point2::new(p.x, p.y)).collect();
    let normalised: Vec<Point2<f64>> = image
        .iter()
        .map(|c| camera.pixel_to_normalized(*c))
        .collect();
    let h = super::homography::fit_homography(&plane, &normalised)?;
    let start = pose_from(&super::initial_pose(&h, &nalgebra::Matrix3::identity())?);
    let fit = super::refine_pose(camera, object, image, &start)?;
    let rms = (fit.residuals.norm_squared() / object.len() as f64).sqrt();
    Some((CameraFromTarget(fit.pose), rms))
}

/// The pose of the board in a calibrated camera from its centres, and the RMS (px); `None`
/// when the centres are degenerate or the solution diverges.
pub fn board_pose(
    camera: &Camera,
    board: &CircleBoard,
    centres: &[Point2<f64>],
) -> Option<(CameraFromTarget, f64)> {
    let object = board.object_points_m();
    let (CameraFromTarget(first), _) = planar_pose(camera, &object, centres)?;
    // Second pass on the centres with the circles' perspective bias removed.
    let bias = perspective_bias(board, &|p| {
        camera.project(&first.transform_point(&Point3::new(p.x, p.y, 0.0)))
    });
    let corrected: Vec<Point2<f64>> = centres.iter().zip(&bias).map(|(o, b)| o - b).collect();
    let fit = super::refine_pose(camera, &object, &corrected, &first)?;
    let rms = (fit.residuals.norm_squared() / object.len() as f64).sqrt();
    Some((CameraFromTarget(fit.pose), rms))
}

/// The pose of `board` in a calibrated camera from one view of its points (in the board's
/// order; NaN where a point was not seen), and the RMS (px): [`board_pose`] for a whole circle
/// board, [`planar_pose`] on the points seen otherwise. `None` with fewer than
/// [`super::MIN_POINTS_PER_VIEW`] points seen (or all of them, for a board that small), or a
/// degenerate view.
pub fn view_pose(
    camera: &Camera,
    board: &Board,
    view: &[Point2<f64>],
) -> Option<(CameraFromTarget, f64)> {
    let object = board.object_points_m();
    if view.len() != object.len() {
        return None;
    }
    let seen: Vec<usize> = (0..view.len())
        .filter(|&i| view[i].x.is_finite() && view[i].y.is_finite())
        .collect();
    if seen.len() < super::MIN_POINTS_PER_VIEW.min(object.len()) {
        return None;
    }
    match board {
        Board::Circles(b) if seen.len() == object.len() => board_pose(camera, b, view),
        Board::Circles(_) => None,
        _ => {
            let object: Vec<Point3<f64>> = seen.iter().map(|&i| object[i]).collect();
            let image: Vec<Point2<f64>> = seen.iter().map(|&i| view[i]).collect();
            planar_pose(camera, &object, &image)
        }
    }
}

/// The result of an extrinsic calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Extrinsic {
    /// M_{b,a}: X_b = M_{b,a} · X_a (metres).
    pub b_from_a: Isometry3<f64>,
    /// RMS reprojection error over both images of every pair (px).
    pub rms_px: f64,
    /// RMS in camera a's images (px).
    pub rms_a_px: f64,
    /// RMS in camera b's images (px).
    pub rms_b_px: f64,
    /// Indices of the pairs used (both cameras saw the board: the whole circle board, or at
    /// least [`super::MIN_POINTS_PER_VIEW`] points of a grid board).
    pub pairs: Vec<usize>,
}

struct Stereo<'a> {
    object: &'a [Point3<f64>],
    a: Camera,
    b: Camera,
    obs_a: Vec<Vec<Point2<f64>>>,
    obs_b: Vec<Vec<Point2<f64>>>,
    /// 6 for M_{b,a}, then 6 per pair.
    params: Vec<f64>,
}

impl Stereo<'_> {
    fn residuals_of(&self, params: &[f64]) -> DVector<f64> {
        let per = 4 * self.object.len();
        let b_from_a = pose_from(&params[0..6]);
        let mut r = DVector::zeros(per * self.obs_a.len());
        for v in 0..self.obs_a.len() {
            let board_in_a = pose_from(&params[6 + 6 * v..12 + 6 * v]);
            let board_in_b = b_from_a * board_in_a;
            for (k, x) in self.object.iter().enumerate() {
                let base = v * per + 4 * k;
                let pa = self.a.project(&board_in_a.transform_point(x));
                let pb = self.b.project(&board_in_b.transform_point(x));
                let (oa, ob) = (self.obs_a[v][k], self.obs_b[v][k]);
                // A point a camera did not see has no residual; a point behind a camera a large
                // one, which steers the solver away.
                let residual = |p: Option<Point2<f64>>, o: Point2<f64>| {
                    if !(o.x.is_finite() && o.y.is_finite()) {
                        nalgebra::Vector2::zeros()
                    } else {
                        p.map_or(nalgebra::Vector2::new(1e3, 1e3), |p| p - o)
                    }
                };
                let (ra, rb) = (residual(pa, oa), residual(pb, ob));
                r[base] = ra.x;
                r[base + 1] = ra.y;
                r[base + 2] = rb.x;
                r[base + 3] = rb.y;
            }
        }
        r
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Stereo<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.params.copy_from_slice(x.as_slice());
    }

    fn params(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.params)
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.residuals_of(&self.params);
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let n = self.params.len();
        let m = 4 * self.object.len() * self.obs_a.len();
        let mut j = DMatrix::zeros(m, n);
        for c in 0..n {
            let is_rotation = c % 6 < 3;
            let h = if is_rotation {
                1e-7
            } else {
                1e-7 * self.params[c].abs().max(0.1)
            };
            let mut plus = self.params.clone();
            let mut minus = self.params.clone();
            plus[c] += h;
            minus[c] -= h;
            let d = (self.residuals_of(&plus) - self.residuals_of(&minus)) / (2.0 * h);
            j.set_column(c, &d);
        }
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// M_{b,a} from paired views of `board` (`views_a[i]` and `views_b[i]` taken at the same time,
/// each the board's points in its order with NaN where a point was not seen; a view
/// [`view_pose`] cannot place skips the pair). Needs at least 2 pairs.
pub fn calibrate_extrinsic(
    board: &Board,
    a: &Camera,
    views_a: &[Vec<Point2<f64>>],
    b: &Camera,
    views_b: &[Vec<Point2<f64>>],
) -> Result<Extrinsic, Error> {
    if views_a.len() != views_b.len() {
        return Err(Error::invalid(
            "images",
            format!(
                "{} images for the first camera but {} for the second; give them in pairs taken at the same time",
                views_a.len(),
                views_b.len()
            ),
        ));
    }
    let object = board.object_points_m();
    let mut pairs = Vec::new();
    let mut starts = Vec::new();
    let mut poses_a = Vec::new();
    for i in 0..views_a.len() {
        let (Some((pa, _)), Some((pb, _))) = (
            view_pose(a, board, &views_a[i]),
            view_pose(b, board, &views_b[i]),
        ) else {
            continue;
        };
        pairs.push(i);
        starts.push(pb.0 * pa.0.inverse());
        poses_a.push(pa.0);
    }
    if pairs.len() < 2 {
        return Err(Error::invalid(
            "images",
            format!(
                "{} pair(s) with the board seen by both cameras; extrinsic calibration needs at least 2 (5-10 recommended)",
                pairs.len()
            ),
        ));
    }
    // Mean of the pairs' estimates: quaternions aligned to the first, summed and normalised.
    let q0 = starts[0].rotation;
    let mut sum = Quaternion::new(0.0, 0.0, 0.0, 0.0);
    let mut t = Vector3::zeros();
    for s in &starts {
        let q = s.rotation.into_inner();
        sum += if q.dot(&q0.into_inner()) < 0.0 { -q } else { q };
        t += s.translation.vector;
    }
    let mean = Isometry3::from_parts(
        Translation3::from(t / starts.len() as f64),
        UnitQuaternion::from_quaternion(sum),
    );
    let to6 = |m: &Isometry3<f64>| {
        let r = m.rotation.scaled_axis();
        let v = m.translation.vector;
        [r.x, r.y, r.z, v.x, v.y, v.z]
    };
    let mut params = to6(&mean).to_vec();
    for p in &poses_a {
        params.extend(to6(p));
    }
    let raw_a: Vec<Vec<Point2<f64>>> = pairs.iter().map(|&i| views_a[i].clone()).collect();
    let raw_b: Vec<Vec<Point2<f64>>> = pairs.iter().map(|&i| views_b[i].clone()).collect();
    let mut problem = Stereo {
        object: &object,
        a: *a,
        b: *b,
        obs_a: raw_a.clone(),
        obs_b: raw_b.clone(),
        params,
    };
    // The circles' perspective bias (corners have none).
    let circles = match board {
        Board::Circles(b) => Some(b),
        _ => None,
    };
    for pass in 0..2 {
        if let (1, Some(board)) = (pass, circles) {
            let b_from_a = pose_from(&problem.params[0..6]);
            for v in 0..pairs.len() {
                let in_a = pose_from(&problem.params[6 + 6 * v..12 + 6 * v]);
                let in_b = b_from_a * in_a;
                for (camera, pose, raw, obs) in [
                    (a, in_a, &raw_a[v], &mut problem.obs_a[v]),
                    (b, in_b, &raw_b[v], &mut problem.obs_b[v]),
                ] {
                    let bias = perspective_bias(board, &|p| {
                        camera.project(&pose.transform_point(&Point3::new(p.x, p.y, 0.0)))
                    });
                    *obs = raw.iter().zip(&bias).map(|(o, d)| o - d).collect();
                }
            }
        }
        let (solved, _) = LevenbergMarquardt::new().minimize(problem);
        problem = solved;
    }
    let r = problem
        .residuals()
        .ok_or_else(|| Error::invalid("images", "the extrinsic calibration diverged"))?;
    let seen = |views: &[Vec<Point2<f64>>]| {
        views
            .iter()
            .flatten()
            .filter(|p| p.x.is_finite() && p.y.is_finite())
            .count()
            .max(1)
    };
    let (na, nb) = (seen(&raw_a), seen(&raw_b));
    let (mut sa, mut sb) = (0.0, 0.0);
    for chunk in r.as_slice().chunks(4) {
        sa += chunk[0] * chunk[0] + chunk[1] * chunk[1];
        sb += chunk[2] * chunk[2] + chunk[3] * chunk[3];
    }
    Ok(Extrinsic {
        b_from_a: pose_from(&problem.params[0..6]),
        rms_px: ((sa + sb) / (na + nb) as f64).sqrt(),
        rms_a_px: (sa / na as f64).sqrt(),
        rms_b_px: (sb / nb as f64).sqrt(),
        pairs,
    })
}

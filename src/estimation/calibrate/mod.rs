//! Camera calibration from views of a planar target (the circle board).
//!
//! 1. **Initialisation** (Zhang, "A flexible new technique for camera calibration", PAMI 2000,
//!    in the variant OpenCV's `initIntrinsicParams2D` uses): a homography per view
//!    ([`homography::fit_homography`]); with the principal point at the image centre and no
//!    skew, each homography gives two equations linear in 1/fx² and 1/fy² (h₁ᵀBh₂ = 0,
//!    h₁ᵀBh₁ = h₂ᵀBh₂), solved by least squares over all views; each view's pose follows from
//!    K⁻¹H (rotation orthonormalised by SVD). Fronto-parallel views carry no focal information:
//!    when the system is degenerate the calibration is refused.
//! 2. **Refinement**: Levenberg–Marquardt (the `levenberg-marquardt` crate, a MINPACK port) over
//!    fx, fy, cx, cy, the distortion of the model (`pinhole-k5`: k1, k2, p1, p2, k3, OpenCV's
//!    default; `pinhole-k3`: k1, k2, k3 radial, no tangential) and every view's rotation vector
//!    and translation, minimising the reprojection error in pixels through OpenCV's model
//!    ([`Camera::project`]). The Jacobian is by central differences, block by block (a view's
//!    pose moves only its own residuals).
//! 3. **Perspective bias**: the measured blob centres are the centroids of the imaged discs,
//!    not the images of the circles' centres. After a first solution the bias of every circle
//!    is computed through the current camera and pose ([`perspective_bias`]), subtracted, and
//!    the solution refined again (twice).
//! 4. **Rejection**: views whose RMS exceeds 3 × the median (and 0.5 px) are dropped and the
//!    calibration redone once; they are reported.
//! 5. **Uncertainty**: standard deviations from σ²(JᵀJ)⁻¹ with σ² = SSR / (m − n). A result
//!    whose deviations are unusable (fx, fy above 2 %, cx, cy above 10 % of the image size, or
//!    not finite) is refused, naming the parameter.

pub mod extrinsic;
pub mod homography;
pub mod report;
pub mod rigid;

use crate::designs::board::{Board, CircleBoard};
use crate::error::Error;
use crate::estimation::board_detect::perspective_bias;
use crate::model::camera::{Camera, CameraFromTarget};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{
    DMatrix, DVector, Dyn, Isometry3, Matrix3, Owned, Point2, Point3, Rotation3, Translation3,
    UnitQuaternion, Vector3,
};

/// Which distortion coefficients are estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// k1, k2, p1, p2, k3 (OpenCV's default five).
    PinholeK5,
    /// k1, k2, k3 radial; p1 = p2 = 0.
    PinholeK3,
}

impl Model {
    /// Parses `pinhole-k5` or `pinhole-k3`.
    pub fn parse(text: &str) -> Result<Model, Error> {
        match text {
            "pinhole-k5" => Ok(Model::PinholeK5),
            "pinhole-k3" => Ok(Model::PinholeK3),
            other => Err(Error::invalid(
                "model",
                format!(
                    "'{other}' is not a model; allowed: pinhole-k5 (k1 k2 p1 p2 k3), pinhole-k3 (k1 k2 k3)"
                ),
            )),
        }
    }

    /// Indices into [fx, fy, cx, cy, k1, k2, p1, p2, k3] of the free intrinsics.
    fn free(self) -> Vec<usize> {
        match self {
            Model::PinholeK5 => (0..9).collect(),
            Model::PinholeK3 => vec![0, 1, 2, 3, 4, 5, 8],
        }
    }
}

/// Names of the nine intrinsic parameters, in their order.
pub const INTRINSIC_NAMES: [&str; 9] = ["fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"];

/// One view's result.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewResult {
    /// Index of the view in the input.
    pub index: usize,
    /// M_{camera,board}.
    pub camera_from_board: CameraFromTarget,
    /// RMS reprojection error (px).
    pub rms_px: f64,
}

/// A calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The camera.
    pub camera: Camera,
    /// Overall RMS reprojection error over the used views (px).
    pub rms_px: f64,
    /// Standard deviation of each of [`INTRINSIC_NAMES`] (0 for fixed ones).
    pub std_dev: [f64; 9],
    /// The views used.
    pub views: Vec<ViewResult>,
    /// Views rejected, with their RMS in the first solution (px).
    pub rejected: Vec<(usize, f64)>,
    /// The model.
    pub model: Model,
}

fn camera_from(p: &[f64; 9], width: u32, height: u32) -> Camera {
    Camera {
        width,
        height,
        fx: p[0],
        fy: p[1],
        cx: p[2],
        cy: p[3],
        distortion: [p[4], p[5], p[6], p[7], p[8]],
    }
}

/// A camera's [fx, fy, cx, cy, k1, k2, p1, p2, k3] (the inverse of [`camera_from`]).
fn intrinsics_of(c: &Camera) -> [f64; 9] {
    let [k1, k2, p1, p2, k3] = c.distortion;
    [c.fx, c.fy, c.cx, c.cy, k1, k2, p1, p2, k3]
}

fn pose_from(v: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(v[3], v[4], v[5]),
        UnitQuaternion::from_scaled_axis(Vector3::new(v[0], v[1], v[2])),
    )
}

/// The calibration problem for the LM solver.
struct Problem<'a> {
    object: &'a [Point3<f64>],
    /// Observations per view (already bias-corrected).
    observed: Vec<Vec<Point2<f64>>>,
    width: u32,
    height: u32,
    /// All nine intrinsics (fixed ones keep their value).
    intrinsics: [f64; 9],
    free: Vec<usize>,
    /// 6 per view.
    poses: Vec<f64>,
}

impl Problem<'_> {
    fn n_params(&self) -> usize {
        self.free.len() + self.poses.len()
    }

    fn view_residuals(&self, camera: &Camera, view: usize, pose: &[f64], out: &mut [f64]) {
        let m = pose_from(pose);
        for (k, (x, o)) in self.object.iter().zip(&self.observed[view]).enumerate() {
            if !(o.x.is_finite() && o.y.is_finite()) {
                // Not seen (a partial view): no residual.
                out[2 * k] = 0.0;
                out[2 * k + 1] = 0.0;
                continue;
            }
            match camera.project(&m.transform_point(x)) {
                Some(p) => {
                    out[2 * k] = p.x - o.x;
                    out[2 * k + 1] = p.y - o.y;
                }
                None => {
                    out[2 * k] = 1e3;
                    out[2 * k + 1] = 1e3;
                }
            }
        }
    }

    fn all_residuals(&self, intrinsics: &[f64; 9], poses: &[f64]) -> DVector<f64> {
        let camera = camera_from(intrinsics, self.width, self.height);
        let per = 2 * self.object.len();
        let mut r = DVector::zeros(per * self.observed.len());
        for v in 0..self.observed.len() {
            self.view_residuals(
                &camera,
                v,
                &poses[6 * v..6 * v + 6],
                &mut r.as_mut_slice()[v * per..(v + 1) * per],
            );
        }
        r
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        for (k, &i) in self.free.iter().enumerate() {
            self.intrinsics[i] = x[k];
        }
        let nf = self.free.len();
        self.poses.copy_from_slice(&x.as_slice()[nf..]);
    }

    fn params(&self) -> DVector<f64> {
        let mut x = DVector::zeros(self.n_params());
        for (k, &i) in self.free.iter().enumerate() {
            x[k] = self.intrinsics[i];
        }
        x.as_mut_slice()[self.free.len()..].copy_from_slice(&self.poses);
        x
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.all_residuals(&self.intrinsics, &self.poses);
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let per = 2 * self.object.len();
        let m = per * self.observed.len();
        let nf = self.free.len();
        let mut j = DMatrix::zeros(m, self.n_params());
        // Intrinsic columns: every residual.
        for (k, &i) in self.free.iter().enumerate() {
            let h = 1e-6 * self.intrinsics[i].abs().max(1e-2);
            let (mut plus, mut minus) = (self.intrinsics, self.intrinsics);
            plus[i] += h;
            minus[i] -= h;
            let d = (self.all_residuals(&plus, &self.poses)
                - self.all_residuals(&minus, &self.poses))
                / (2.0 * h);
            j.set_column(k, &d);
        }
        // Pose columns: only their view's rows.
        let camera = camera_from(&self.intrinsics, self.width, self.height);
        let (mut rp, mut rm) = (vec![0.0; per], vec![0.0; per]);
        for v in 0..self.observed.len() {
            for c in 0..6 {
                let mut pose = [0.0; 6];
                pose.copy_from_slice(&self.poses[6 * v..6 * v + 6]);
                let h = if c < 3 {
                    1e-7
                } else {
                    1e-7 * pose[c].abs().max(0.1)
                };
                pose[c] += h;
                self.view_residuals(&camera, v, &pose, &mut rp);
                pose[c] -= 2.0 * h;
                self.view_residuals(&camera, v, &pose, &mut rm);
                for r in 0..per {
                    j[(v * per + r, nf + 6 * v + c)] = (rp[r] - rm[r]) / (2.0 * h);
                }
            }
        }
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// A camera pose fitted to 3D–2D correspondences.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseFit {
    /// M_{camera,object}.
    pub pose: Isometry3<f64>,
    /// Reprojection residuals (px), x and y per point.
    pub residuals: DVector<f64>,
    /// Covariance of (rvec, tvec) of the pose, σ²(JᵀJ)⁻¹ with σ² = SSR / (2n − 6); `None` when
    /// singular or with too few points.
    pub covariance: Option<nalgebra::Matrix6<f64>>,
}

/// Refines M_{camera,object} from `start` by Levenberg–Marquardt on the reprojection error
/// through `camera` (intrinsics fixed); `None` if it diverges (a point behind the camera).
pub fn refine_pose(
    camera: &Camera,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
    start: &Isometry3<f64>,
) -> Option<PoseFit> {
    if object.len() != image.len() || object.len() < 3 {
        return None;
    }
    let c = camera;
    let r = start.rotation.scaled_axis();
    let t = start.translation.vector;
    let problem = Problem {
        object,
        observed: vec![image.to_vec()],
        width: c.width,
        height: c.height,
        intrinsics: intrinsics_of(c),
        free: Vec::new(),
        poses: vec![r.x, r.y, r.z, t.x, t.y, t.z],
    };
    let (problem, _) = LevenbergMarquardt::new().minimize(problem);
    let residuals = problem.residuals()?;
    if residuals.iter().any(|v| v.abs() >= 1e3) {
        return None;
    }
    let dof = residuals.len() as f64 - 6.0;
    let covariance = if dof > 0.0 {
        problem.jacobian().and_then(|j| {
            let sigma2 = residuals.norm_squared() / dof;
            let jtj = j.transpose() * &j;
            let m6 = nalgebra::Matrix6::from_iterator(jtj.iter().copied());
            m6.try_inverse().map(|inv| inv * sigma2)
        })
    } else {
        None
    };
    Some(PoseFit {
        pose: pose_from(&problem.poses),
        residuals,
        covariance,
    })
}

/// Zhang-style initial focal lengths with the principal point at (cx, cy).
fn initial_focal(homographies: &[Matrix3<f64>], cx: f64, cy: f64) -> Option<(f64, f64)> {
    let shift = Matrix3::new(1.0, 0.0, -cx, 0.0, 1.0, -cy, 0.0, 0.0, 1.0);
    let mut a = DMatrix::<f64>::zeros(2 * homographies.len(), 2);
    let mut b = DVector::<f64>::zeros(2 * homographies.len());
    for (k, h) in homographies.iter().enumerate() {
        let h = shift * h;
        let (h1, h2) = (h.column(0), h.column(1));
        // Scale each view's rows so that no view dominates by the homography's arbitrary scale.
        let s = 1.0 / (h1.norm() * h2.norm()).max(1e-300);
        a[(2 * k, 0)] = h1.x * h2.x * s;
        a[(2 * k, 1)] = h1.y * h2.y * s;
        b[2 * k] = -h1.z * h2.z * s;
        a[(2 * k + 1, 0)] = (h1.x * h1.x - h2.x * h2.x) * s;
        a[(2 * k + 1, 1)] = (h1.y * h1.y - h2.y * h2.y) * s;
        b[2 * k + 1] = -(h1.z * h1.z - h2.z * h2.z) * s;
    }
    let svd = a.clone().svd(true, true);
    let sv = &svd.singular_values;
    if sv.len() < 2 || sv[1] < 1e-9 * sv[0].max(1e-300) {
        return None;
    }
    let x = svd.solve(&b, 1e-12).ok()?;
    if !(x[0] > 0.0 && x[1] > 0.0) {
        return None;
    }
    Some((1.0 / x[0].sqrt(), 1.0 / x[1].sqrt()))
}

/// The pose of a view from its homography (board metres → pixels) and K.
fn initial_pose(h: &Matrix3<f64>, k: &Matrix3<f64>) -> Option<[f64; 6]> {
    let m = k.try_inverse()? * h;
    let (c1, c2, c3) = (m.column(0), m.column(1), m.column(2));
    let mut lambda = 1.0 / c1.norm();
    if c3.z * lambda < 0.0 {
        lambda = -lambda;
    }
    let r1 = c1 * lambda;
    let r2 = c2 * lambda;
    let r3 = r1.cross(&r2);
    let r = Matrix3::from_columns(&[r1, r2, r3]);
    let svd = r.svd(true, true);
    let mut rot = svd.u? * svd.v_t?;
    if rot.determinant() < 0.0 {
        rot = -rot;
    }
    let rotation = Rotation3::from_matrix_unchecked(rot);
    let t = c3 * lambda;
    let axis = rotation.scaled_axis();
    Some([axis.x, axis.y, axis.z, t.x, t.y, t.z])
}

/// Per image, the board's points in its order (empty when it was not found; an AprilGrid's or
/// a ChArUco board's view has every point, NaN where the point was not seen), and the images'
/// size.
pub type Views = (Vec<Vec<Point2<f64>>>, (u32, u32));

/// Finds the board in images of one camera at one resolution, for [`calibrate`]: per image
/// (its name, and its pixels or why it could not be read) the board's centres, empty for an
/// image that could not be read or shows no board (each told to `warn` as one line, `error: …`
/// or `warning: …`, and the view skipped); and the images' size. Images of different sizes, no
/// readable image, or no board in any are errors.
pub fn board_views(
    board: &CircleBoard,
    images: impl IntoIterator<Item = (String, Result<crate::model::image::Gray8, String>)>,
    warn: impl FnMut(String),
) -> Result<Views, Error> {
    views_of(&Board::Circles(board.clone()), images, warn)
}

/// [`board_views`] for a board of any pattern: per image the board's points in its order
/// (circle centres, or a checkerboard's inner corners), empty where it was not found.
pub fn views_of(
    board: &Board,
    images: impl IntoIterator<Item = (String, Result<crate::model::image::Gray8, String>)>,
    mut warn: impl FnMut(String),
) -> Result<Views, Error> {
    let (cols, rows) = board.pattern_size();
    let config = crate::estimation::board_detect::BoardDetectorConfig::default();
    let mut size = None;
    let mut views = Vec::new();
    for (name, image) in images {
        let gray = match image {
            Ok(gray) => gray,
            Err(e) => {
                warn(format!("error: {e}"));
                views.push(Vec::new());
                continue;
            }
        };
        match size {
            None => size = Some((gray.width, gray.height)),
            Some((w, h)) if (w, h) != (gray.width, gray.height) => {
                return Err(Error::invalid(
                    "images",
                    format!(
                        "{name} is {}x{} px but the first image is {w}x{h} px; one calibration is for one camera at one resolution",
                        gray.width, gray.height
                    ),
                ));
            }
            _ => {}
        }
        match board_points(board, &gray, &config) {
            Some(points) => views.push(points),
            None => {
                warn(format!(
                    "warning: {name}: board {cols}x{rows} not found; view skipped"
                ));
                views.push(Vec::new());
            }
        }
    }
    let size = size.ok_or_else(|| Error::invalid("images", "none of the images could be read"))?;
    if views.iter().all(|v| v.is_empty()) {
        return Err(Error::invalid(
            "images",
            format!(
                "the {cols}x{rows} board was found in none of the {} image(s)",
                views.len()
            ),
        ));
    }
    Ok((views, size))
}

/// The points of `board` in one image, in the board's order, as `detect-board` and
/// `calibrate` find them: a circle board's centres (all of them or none), a checkerboard's
/// inner corners, or an AprilGrid's or ChArUco board's points with NaN where a point was not
/// seen; `None` when the board is not found.
pub fn board_points(
    board: &Board,
    gray: &crate::model::image::Gray8,
    config: &crate::estimation::board_detect::BoardDetectorConfig,
) -> Option<Vec<Point2<f64>>> {
    match board {
        Board::Circles(b) => {
            crate::estimation::board_detect::detect_board(gray, b, config).map(|f| f.centres)
        }
        Board::Checker(b) => {
            crate::estimation::checker_detect::detect_checkerboard(gray, b).map(|f| f.corners)
        }
        Board::AprilGrid(b) => {
            crate::estimation::aprilgrid_detect::detect_aprilgrid(gray, b).map(|f| f.points(b))
        }
        Board::Charuco(b) => {
            let f = crate::estimation::charuco_detect::detect_charuco(gray, b);
            f.is_view(b).then(|| f.points(b))
        }
    }
}

/// Calibrates a camera of `width × height` px from `views` of `board` (each the board's
/// centres in its order). Errors name what is wrong: too few views, degenerate views,
/// unusable standard deviations.
pub fn calibrate(
    board: &CircleBoard,
    views: &[Vec<Point2<f64>>],
    width: u32,
    height: u32,
    model: Model,
) -> Result<Calibration, Error> {
    calibrate_board(&Board::Circles(board.clone()), views, width, height, model)
}

/// [`calibrate`] for a board of any pattern: its object points; the circles' perspective bias
/// is removed for the circle board (corners have none). A view is used when it has every
/// point, or (an AprilGrid's or a ChArUco board's partial view) a point per object point with NaN for those not
/// seen and at least [`MIN_POINTS_PER_VIEW`] seen.
pub fn calibrate_board(
    board: &Board,
    views: &[Vec<Point2<f64>>],
    width: u32,
    height: u32,
    model: Model,
) -> Result<Calibration, Error> {
    let object = board.object_points_m();
    let board = match board {
        Board::Circles(b) => Some(b),
        Board::Checker(_) | Board::AprilGrid(_) | Board::Charuco(_) => None,
    };
    let indices: Vec<usize> = (0..views.len())
        .filter(|&i| {
            let n = seen(&views[i]).count();
            views[i].len() == object.len() && (n == object.len() || n >= MIN_POINTS_PER_VIEW)
        })
        .collect();
    if indices.len() < 3 {
        return Err(Error::invalid(
            "images",
            format!(
                "{} usable view(s) of the board; calibration needs at least 3 (15-25 recommended, tilted up to 45° and covering the image edges)",
                indices.len()
            ),
        ));
    }
    let first = solve(board, &object, views, &indices, width, height, model, None)?;
    let mut rms: Vec<f64> = first.views.iter().map(|v| v.rms_px).collect();
    rms.sort_by(f64::total_cmp);
    let median = rms[rms.len() / 2];
    let limit = (3.0 * median).max(0.5);
    let keep: Vec<usize> = first
        .views
        .iter()
        .filter(|v| v.rms_px <= limit)
        .map(|v| v.index)
        .collect();
    let rejected: Vec<(usize, f64)> = first
        .views
        .iter()
        .filter(|v| v.rms_px > limit)
        .map(|v| (v.index, v.rms_px))
        .collect();
    let mut result = if rejected.is_empty() || keep.len() < 3 {
        first
    } else {
        solve(
            board,
            &object,
            views,
            &keep,
            width,
            height,
            model,
            Some(&first),
        )?
    };
    if keep.len() >= 3 {
        result.rejected = rejected;
    }
    check_uncertainty(&result)?;
    Ok(result)
}

/// The fewest points a partial view needs to take part in a calibration: a homography's four,
/// and twice that so that the view's pose is over-determined.
pub const MIN_POINTS_PER_VIEW: usize = 8;

/// The indices of the points of a view that were seen (not NaN).
fn seen(view: &[Point2<f64>]) -> impl Iterator<Item = usize> + '_ {
    (0..view.len()).filter(|&k| view[k].x.is_finite() && view[k].y.is_finite())
}

#[allow(clippy::too_many_arguments)]
fn solve(
    board: Option<&CircleBoard>,
    object: &[Point3<f64>],
    views: &[Vec<Point2<f64>>],
    indices: &[usize],
    width: u32,
    height: u32,
    model: Model,
    start: Option<&Calibration>,
) -> Result<Calibration, Error> {
    let plane: Vec<Point2<f64>> = object.iter().map(|p| Point2::new(p.x, p.y)).collect();
    let (intrinsics, poses) = match start {
        Some(s) => {
            let c = s.camera;
            let mut poses = Vec::new();
            for &i in indices {
                let v = s
                    .views
                    .iter()
                    .find(|v| v.index == i)
                    .expect("kept views come from the start");
                let rv = v.camera_from_board.rvec();
                let tv = v.camera_from_board.tvec();
                poses.extend([rv.x, rv.y, rv.z, tv.x, tv.y, tv.z]);
            }
            (intrinsics_of(&c), poses)
        }
        None => {
            let homographies: Vec<Matrix3<f64>> = indices
                .iter()
                .map(|&i| {
                    let (from, to): (Vec<Point2<f64>>, Vec<Point2<f64>>) =
                        seen(&views[i]).map(|k| (plane[k], views[i][k])).unzip();
                    homography::fit_homography(&from, &to).ok_or_else(|| {
                        Error::invalid(
                            "images",
                            format!("view {i}: the board's centres are degenerate (collinear)"),
                        )
                    })
                })
                .collect::<Result<_, _>>()?;
            let (cx, cy) = (
                (f64::from(width) - 1.0) / 2.0,
                (f64::from(height) - 1.0) / 2.0,
            );
            let (fx, fy) = initial_focal(&homographies, cx, cy).ok_or_else(|| {
                Error::invalid(
                    "images",
                    "the views are degenerate (all nearly fronto-parallel, or the same view): the focal length is not observable; add views with the board tilted 20-45° about different axes",
                )
            })?;
            let k = Matrix3::new(fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0);
            let mut poses = Vec::new();
            for h in &homographies {
                poses.extend(initial_pose(h, &k).ok_or_else(|| {
                    Error::invalid("images", "a view's homography gives no pose")
                })?);
            }
            ([fx, fy, cx, cy, 0.0, 0.0, 0.0, 0.0, 0.0], poses)
        }
    };
    let raw: Vec<Vec<Point2<f64>>> = indices.iter().map(|&i| views[i].clone()).collect();
    let mut problem = Problem {
        object,
        observed: raw.clone(),
        width,
        height,
        intrinsics,
        free: model.free(),
        poses,
    };
    let lm = LevenbergMarquardt::new().with_patience(200);
    // Pass 0 on the raw centres, then two passes with the perspective bias removed.
    let passes = if board.is_some() { 3 } else { 1 };
    for pass in 0..passes {
        if let Some(board) = board.filter(|_| pass > 0) {
            let camera = camera_from(&problem.intrinsics, width, height);
            for (v, raw_view) in raw.iter().enumerate() {
                let pose = pose_from(&problem.poses[6 * v..6 * v + 6]);
                let bias = perspective_bias(board, &|p| {
                    camera.project(&pose.transform_point(&Point3::new(p.x, p.y, 0.0)))
                });
                problem.observed[v] = raw_view.iter().zip(&bias).map(|(o, b)| o - b).collect();
            }
        }
        let (solved, report) = lm.minimize(problem);
        problem = solved;
        if !report.termination.was_successful() && problem.residuals().is_none() {
            return Err(Error::invalid(
                "images",
                format!(
                    "the calibration did not converge ({:?}); check that every image shows the board given",
                    report.termination
                ),
            ));
        }
    }
    let r = problem.residuals().ok_or_else(|| {
        Error::invalid(
            "images",
            "the calibration diverged (a board point fell behind the camera)",
        )
    })?;
    let per = 2 * object.len();
    let view_results: Vec<ViewResult> = indices
        .iter()
        .enumerate()
        .map(|(v, &index)| {
            let s = &r.as_slice()[v * per..(v + 1) * per];
            let n = seen(&views[index]).count().max(1);
            let rms = (s.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt();
            ViewResult {
                index,
                camera_from_board: CameraFromTarget(pose_from(&problem.poses[6 * v..6 * v + 6])),
                rms_px: rms,
            }
        })
        .collect();
    let points: usize = indices.iter().map(|&i| seen(&views[i]).count()).sum();
    let rms = (r.norm_squared() / points as f64).sqrt();
    // Standard deviations from σ²(JᵀJ)⁻¹.
    let mut std_dev = [0.0; 9];
    if let Some(j) = problem.jacobian() {
        let dof = (2.0 * points as f64 - problem.n_params() as f64).max(1.0);
        let sigma2 = r.norm_squared() / dof;
        let jtj = j.transpose() * &j;
        match jtj.try_inverse() {
            Some(cov) => {
                for (k, &i) in problem.free.iter().enumerate() {
                    std_dev[i] = (sigma2 * cov[(k, k)]).max(0.0).sqrt();
                }
            }
            None => {
                for &i in &problem.free {
                    std_dev[i] = f64::INFINITY;
                }
            }
        }
    }
    Ok(Calibration {
        camera: camera_from(&problem.intrinsics, width, height),
        rms_px: rms,
        std_dev,
        views: view_results,
        rejected: Vec::new(),
        model,
    })
}

fn check_uncertainty(c: &Calibration) -> Result<(), Error> {
    let cam = &c.camera;
    let limits = [
        (0, 0.02 * cam.fx),
        (1, 0.02 * cam.fy),
        (2, 0.1 * f64::from(cam.width)),
        (3, 0.1 * f64::from(cam.height)),
    ];
    for (i, limit) in limits {
        let s = c.std_dev[i];
        if !s.is_finite() || s > limit {
            return Err(Error::invalid(
                INTRINSIC_NAMES[i],
                format!(
                    "the views do not determine {} (standard deviation {s:.3} px, allowed ≤ {limit:.3} px): add views tilted 20-45° about different axes, with the board near the image edges",
                    INTRINSIC_NAMES[i]
                ),
            ));
        }
    }
    for (name, s) in INTRINSIC_NAMES.iter().zip(c.std_dev).skip(4) {
        if !s.is_finite() {
            return Err(Error::invalid(
                name,
                format!(
                    "the views do not determine {name}: cover the image corners, or use --model pinhole-k3"
                ),
            ));
        }
    }
    Ok(())
}

/// A deterministic set of `n` board poses for simulated calibrations: depths 0.75–1.35 m
/// (times `scale`), tilts up to 40° about both board axes, in-plane rolls up to ±45° and
/// offsets of up to 12 % of the depth, so a 4 × 11, 30 mm board reaches the edges of a 45°–50°
/// camera's image without leaving it.
pub fn calibration_poses(n: usize, scale: f64) -> Vec<CameraFromTarget> {
    let tilts_x = [-35.0f64, -20.0, 0.0, 20.0, 35.0, 10.0];
    let tilts_y = [30.0f64, -30.0, 15.0, -15.0, 0.0, 40.0, -40.0, 25.0, -5.0];
    (0..n)
        .map(|k| {
            let z = scale * (0.75 + 0.3 * (k % 3) as f64);
            let x = z * [0.12, -0.12, 0.06, -0.06, 0.0, 0.1][k % 6];
            let y = z * [0.06, -0.06, 0.0, 0.04, -0.04][k % 5];
            let r = UnitQuaternion::from_euler_angles(
                tilts_x[k % 6].to_radians(),
                tilts_y[k % 9].to_radians(),
                (k as f64 * 23.0 - 180.0).to_radians() * 0.25,
            );
            CameraFromTarget::frontal(x, y, z).rotated_in_target(r)
        })
        .collect()
}

/// Cells of the coverage grid across and down the image.
const COVERAGE_CELLS: (usize, usize) = (16, 12);

/// How many board points fell in each cell of a 16 × 12 grid over the image (row-major).
pub fn coverage_counts(views: &[Vec<Point2<f64>>], width: u32, height: u32) -> Vec<u32> {
    let (gx_n, gy_n) = COVERAGE_CELLS;
    let mut counts = vec![0u32; gx_n * gy_n];
    for p in views.iter().flatten() {
        let gx = ((p.x + 0.5) / f64::from(width) * gx_n as f64).floor();
        let gy = ((p.y + 0.5) / f64::from(height) * gy_n as f64).floor();
        if (0.0..gx_n as f64).contains(&gx) && (0.0..gy_n as f64).contains(&gy) {
            counts[gy as usize * gx_n + gx as usize] += 1;
        }
    }
    counts
}

/// Fraction of the coverage cells holding at least one point.
pub fn coverage_fraction(views: &[Vec<Point2<f64>>], width: u32, height: u32) -> f64 {
    let counts = coverage_counts(views, width, height);
    counts.iter().filter(|&&c| c > 0).count() as f64 / counts.len() as f64
}

/// The coverage heat map as a PNG (the image's aspect, at most 320 px wide): black = no board
/// point in that cell, 64 … 255 = one point … the most; users calibrate with too few edge views.
pub fn coverage_png(views: &[Vec<Point2<f64>>], width: u32, height: u32) -> Vec<u8> {
    let (gx_n, gy_n) = COVERAGE_CELLS;
    let counts = coverage_counts(views, width, height);
    let max = counts.iter().copied().max().unwrap_or(0).max(1);
    let scale = (320.0 / f64::from(width.max(1))).min(1.0);
    let (w, h) = (
        ((f64::from(width) * scale).round() as u32).max(gx_n as u32),
        ((f64::from(height) * scale).round() as u32).max(gy_n as u32),
    );
    let mut data = vec![0u8; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let gx = (x as usize * gx_n / w as usize).min(gx_n - 1);
            let gy = (y as usize * gy_n / h as usize).min(gy_n - 1);
            let c = counts[gy * gx_n + gx];
            data[(y * w + x) as usize] = if c == 0 {
                0
            } else {
                (64.0 + 191.0 * f64::from(c) / f64::from(max)).round() as u8
            };
        }
    }
    crate::model::image::Gray8 {
        width: w,
        height: h,
        data,
    }
    .to_png()
}

/// The board's centres with the circles' perspective bias removed: through the camera and the
/// board's pose when a camera is given, else through a homography fitted to the centres (two
/// rounds). `None` when no pose or homography can be fitted.
pub fn unbiased_centres(
    board: &CircleBoard,
    centres: &[Point2<f64>],
    camera: Option<&Camera>,
) -> Option<Vec<Point2<f64>>> {
    let plane: Vec<Point2<f64>> = board
        .object_points_m()
        .iter()
        .map(|p| Point2::new(p.x, p.y))
        .collect();
    let mut out = centres.to_vec();
    match camera {
        Some(camera) => {
            let (pose, _) = extrinsic::board_pose(camera, board, centres)?;
            let bias = perspective_bias(board, &|p| {
                camera.project(&pose.transform_point(&Point3::new(p.x, p.y, 0.0)))
            });
            for (o, b) in out.iter_mut().zip(bias) {
                *o -= b;
            }
        }
        None => {
            for _ in 0..2 {
                let h = homography::fit_homography(&plane, &out)?;
                let bias = perspective_bias(board, &|p| homography::apply(&h, p));
                out = centres.iter().zip(bias).map(|(c, b)| c - b).collect();
            }
        }
    }
    Some(out)
}

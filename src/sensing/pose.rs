//! Pose of a square marker from its four corners: both planar solutions, refined.
//!
//! **IPPE** (Collins & Bartoli, "Infinitesimal Plane-Based Pose Estimation", IJCV 109(3), 2014)
//! gives the two rotations a plane's homography admits at its centre — the true pose and its
//! mirror about the line of sight, which a small or distant square cannot tell apart. Each
//! rotation's translation follows by linear least squares, and each pose is then refined by
//! Levenberg–Marquardt (Levenberg 1944, Marquardt 1963) on the reprojection error in pixels,
//! through the camera's distortion. Both are returned, best first, with the ambiguity ratio
//! (best error / alternative error: near 1 means the two cannot be told apart).
//!
//! **Frames**: the marker frame of [`crate::model::marker`] in metres (origin at the centre, x right,
//! y up, z out of the face); object corners in OpenCV's order. The result is
//! M_{camera,marker} ([`CameraFromTarget`]).

use crate::model::camera::{Camera, CameraFromTarget};
use nalgebra::{
    Isometry3, Matrix2, Matrix3, Point2, Point3, Rotation3, SMatrix, SVector, Translation3,
    UnitQuaternion, Vector2, Vector3,
};

/// One pose hypothesis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSolution {
    /// M_{camera,marker}.
    pub camera_from_marker: CameraFromTarget,
    /// Root-mean-square reprojection error of the four corners (px).
    pub reprojection_error_px: f64,
}

/// Both planar solutions, best first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEstimate {
    /// The solution with the smaller reprojection error.
    pub best: PoseSolution,
    /// The mirrored solution, when IPPE gave a second one.
    pub alternative: Option<PoseSolution>,
    /// best error / alternative error (0..1; near 1 = ambiguous).
    pub ambiguity: f64,
}

/// The marker's corners in its own frame (metres), OpenCV's order: top-left, top-right,
/// bottom-right, bottom-left.
pub fn square_corners_m(side_m: f64) -> [Point3<f64>; 4] {
    let h = side_m / 2.0;
    [
        Point3::new(-h, h, 0.0),
        Point3::new(h, h, 0.0),
        Point3::new(h, -h, 0.0),
        Point3::new(-h, -h, 0.0),
    ]
}

/// Homography (plane → normalized image) from four correspondences, normalized so H₃₃ = 1.
fn homography(plane: &[Point2<f64>; 4], image: &[Point2<f64>; 4]) -> Option<Matrix3<f64>> {
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    let mut b = SVector::<f64, 8>::zeros();
    for k in 0..4 {
        let (x, y) = (plane[k].x, plane[k].y);
        let (u, v) = (image[k].x, image[k].y);
        let r0 = [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y];
        let r1 = [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y];
        for j in 0..8 {
            a[(2 * k, j)] = r0[j];
            a[(2 * k + 1, j)] = r1[j];
        }
        b[2 * k] = u;
        b[2 * k + 1] = v;
    }
    let h = a.lu().solve(&b)?;
    Some(Matrix3::new(
        h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0,
    ))
}

/// IPPE's two rotations from a homography whose plane origin is the point of interest.
fn ippe_rotations(h: &Matrix3<f64>) -> Option<[Rotation3<f64>; 2]> {
    let v = Vector2::new(h[(0, 2)], h[(1, 2)]);
    let j = Matrix2::new(
        h[(0, 0)] - h[(2, 0)] * h[(0, 2)],
        h[(0, 1)] - h[(2, 1)] * h[(0, 2)],
        h[(1, 0)] - h[(2, 0)] * h[(1, 2)],
        h[(1, 1)] - h[(2, 1)] * h[(1, 2)],
    );
    // Rv: the rotation taking the z axis onto the ray through the image of the origin.
    let t = v.norm();
    let s = (t * t + 1.0).sqrt();
    let rv = if t < 1e-12 {
        Matrix3::identity()
    } else {
        let k = Matrix3::new(0.0, 0.0, v.x, 0.0, 0.0, v.y, -v.x, -v.y, 0.0) / t;
        let (cos, sin) = (1.0 / s, (1.0 - 1.0 / (s * s)).max(0.0).sqrt());
        Matrix3::identity() + k * sin + k * k * (1.0 - cos)
    };
    let m = nalgebra::Matrix2x3::new(1.0, 0.0, -v.x, 0.0, 1.0, -v.y) * rv;
    let b = m.fixed_view::<2, 2>(0, 0).into_owned();
    let a = b.try_inverse()? * j;
    let gamma = a.singular_values().max();
    if !gamma.is_finite() || gamma <= 0.0 {
        return None;
    }
    let r22 = a / gamma;
    let rr = Matrix2::identity() - r22.transpose() * r22;
    let bvec = Vector2::new(
        rr[(0, 0)].max(0.0).sqrt(),
        rr[(0, 1)].signum() * rr[(1, 1)].max(0.0).sqrt(),
    );
    let c1 = Vector3::new(r22[(0, 0)], r22[(1, 0)], bvec.x);
    let c2 = Vector3::new(r22[(0, 1)], r22[(1, 1)], bvec.y);
    let c3 = c1.cross(&c2);
    let build = |sign: f64| {
        let local = Matrix3::new(
            r22[(0, 0)],
            r22[(0, 1)],
            sign * c3.x,
            r22[(1, 0)],
            r22[(1, 1)],
            sign * c3.y,
            sign * bvec.x,
            sign * bvec.y,
            c3.z,
        );
        // Re-orthonormalise against rounding.
        Rotation3::from_matrix(&(rv * local))
    };
    Some([build(1.0), build(-1.0)])
}

/// The translation that best places `object` (in the marker frame) on the normalized image
/// points for rotation `r` (linear least squares on the projection equations).
fn translation_for(
    r: &Rotation3<f64>,
    object: &[Point3<f64>; 4],
    normalized: &[Point2<f64>; 4],
) -> Option<Vector3<f64>> {
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for k in 0..4 {
        let p = r * object[k].coords;
        let (u, v) = (normalized[k].x, normalized[k].y);
        let rows = [
            (Vector3::new(1.0, 0.0, -u), u * p.z - p.x),
            (Vector3::new(0.0, 1.0, -v), v * p.z - p.y),
        ];
        for (a, b) in rows {
            ata += a * a.transpose();
            atb += a * b;
        }
    }
    ata.try_inverse().map(|m| m * atb)
}

/// RMS reprojection error (px) of `object` under `pose`, or infinity if a point is behind.
fn rms_error(
    camera: &Camera,
    pose: &Isometry3<f64>,
    object: &[Point3<f64>; 4],
    image: &[Point2<f64>; 4],
) -> f64 {
    let mut sum = 0.0;
    for k in 0..4 {
        match camera.project(&pose.transform_point(&object[k])) {
            Some(p) => sum += (p - image[k]).norm_squared(),
            None => return f64::INFINITY,
        }
    }
    (sum / 4.0).sqrt()
}

fn residuals(
    camera: &Camera,
    params: &SVector<f64, 6>,
    object: &[Point3<f64>; 4],
    image: &[Point2<f64>; 4],
) -> Option<SVector<f64, 8>> {
    let pose = to_pose(params);
    let mut r = SVector::<f64, 8>::zeros();
    for k in 0..4 {
        let p = camera.project(&pose.transform_point(&object[k]))?;
        r[2 * k] = p.x - image[k].x;
        r[2 * k + 1] = p.y - image[k].y;
    }
    Some(r)
}

fn to_pose(p: &SVector<f64, 6>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[3], p[4], p[5]),
        UnitQuaternion::from_scaled_axis(Vector3::new(p[0], p[1], p[2])),
    )
}

/// Levenberg–Marquardt on the reprojection error (rotation vector + translation; central
/// differences; at most 30 iterations).
pub fn refine(
    camera: &Camera,
    initial: &Isometry3<f64>,
    object: &[Point3<f64>; 4],
    image: &[Point2<f64>; 4],
) -> Isometry3<f64> {
    let mut p = SVector::<f64, 6>::zeros();
    let rv = initial.rotation.scaled_axis();
    p.fixed_rows_mut::<3>(0).copy_from(&rv);
    p.fixed_rows_mut::<3>(3)
        .copy_from(&initial.translation.vector);
    let Some(mut r) = residuals(camera, &p, object, image) else {
        return *initial;
    };
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    for _ in 0..30 {
        let mut jac = SMatrix::<f64, 8, 6>::zeros();
        for j in 0..6 {
            let step = if j < 3 {
                1e-6
            } else {
                1e-6 * (1.0 + p[5].abs())
            };
            let mut plus = p;
            let mut minus = p;
            plus[j] += step;
            minus[j] -= step;
            let (Some(rp), Some(rm)) = (
                residuals(camera, &plus, object, image),
                residuals(camera, &minus, object, image),
            ) else {
                return to_pose(&p);
            };
            jac.set_column(j, &((rp - rm) / (2.0 * step)));
        }
        let jtj = jac.transpose() * jac;
        let jtr = jac.transpose() * r;
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj;
            for d in 0..6 {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let Some(delta) = a.lu().solve(&(-jtr)) else {
                break;
            };
            let candidate = p + delta;
            if let Some(rc) = residuals(camera, &candidate, object, image) {
                let c = rc.norm_squared();
                if c < cost {
                    p = candidate;
                    r = rc;
                    let done = cost - c < 1e-14 * (1.0 + cost);
                    cost = c;
                    lambda = (lambda * 0.3).max(1e-12);
                    improved = true;
                    if done {
                        return to_pose(&p);
                    }
                    break;
                }
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    to_pose(&p)
}

/// Both poses of a square marker of side `side_m` whose corners (OpenCV's order, pixels) were
/// detected; `None` when the corners are degenerate.
pub fn estimate_square(
    camera: &Camera,
    corners_px: &[Point2<f64>; 4],
    side_m: f64,
) -> Option<PoseEstimate> {
    if !(side_m.is_finite() && side_m > 0.0)
        || corners_px
            .iter()
            .any(|c| !c.x.is_finite() || !c.y.is_finite())
    {
        return None;
    }
    let object = square_corners_m(side_m);
    let plane: [Point2<f64>; 4] = std::array::from_fn(|k| Point2::new(object[k].x, object[k].y));
    let normalized: [Point2<f64>; 4] =
        std::array::from_fn(|k| camera.pixel_to_normalized(corners_px[k]));
    let h = homography(&plane, &normalized)?;
    let mut solutions: Vec<PoseSolution> = ippe_rotations(&h)?
        .iter()
        .filter_map(|r| {
            let t = translation_for(r, &object, &normalized)?;
            let initial = Isometry3::from_parts(
                Translation3::from(t),
                UnitQuaternion::from_rotation_matrix(r),
            );
            let pose = refine(camera, &initial, &object, corners_px);
            let error = rms_error(camera, &pose, &object, corners_px);
            error.is_finite().then_some(PoseSolution {
                camera_from_marker: CameraFromTarget(pose),
                reprojection_error_px: error,
            })
        })
        .collect();
    solutions.sort_by(|a, b| a.reprojection_error_px.total_cmp(&b.reprojection_error_px));
    let best = *solutions.first()?;
    let alternative = solutions.get(1).copied();
    let ambiguity = alternative.map_or(0.0, |alt| {
        if alt.reprojection_error_px > 0.0 {
            (best.reprojection_error_px / alt.reprojection_error_px).min(1.0)
        } else {
            1.0
        }
    });
    Some(PoseEstimate {
        best,
        alternative,
        ambiguity,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn project(camera: &Camera, pose: &CameraFromTarget, side: f64) -> [Point2<f64>; 4] {
        let obj = square_corners_m(side);
        std::array::from_fn(|k| camera.project(&pose.transform_point(&obj[k])).unwrap())
    }

    #[test]
    fn a_tilted_marker_pose_is_recovered_and_its_mirror_is_the_alternative() {
        let camera = Camera::visual_preset();
        let truth = CameraFromTarget::frontal(0.1, -0.05, 1.0)
            .rotated_in_target(UnitQuaternion::from_euler_angles(0.5, 0.3, 0.2));
        let corners = project(&camera, &truth, 0.22);
        let est = estimate_square(&camera, &corners, 0.22).unwrap();
        let got = est.best.camera_from_marker;
        assert!(
            (got.tvec() - truth.tvec()).norm() < 1e-6,
            "{:?} vs {:?}",
            got.tvec(),
            truth.tvec()
        );
        assert!(got.0.rotation.angle_to(&truth.0.rotation) < 1e-6);
        assert!(est.best.reprojection_error_px < 1e-6);
        let alt = est.alternative.unwrap();
        assert!(
            alt.camera_from_marker
                .0
                .rotation
                .angle_to(&truth.0.rotation)
                > 0.1,
            "the alternative is the mirrored pose"
        );
        assert!(est.ambiguity < 0.01);
    }

    #[test]
    fn pose_composed_with_its_inverse_is_the_identity() {
        let truth = CameraFromTarget::frontal(0.0, 0.0, 2.0)
            .rotated_in_target(UnitQuaternion::from_euler_angles(0.2, -0.4, 1.0));
        let id = truth.0 * truth.0.inverse();
        assert!(id.translation.vector.norm() < 1e-12 && id.rotation.angle() < 1e-12);
    }

    #[test]
    fn degenerate_corners_give_no_pose() {
        let camera = Camera::visual_preset();
        let p = Point2::new(100.0, 100.0);
        assert!(estimate_square(&camera, &[p, p, p, p], 0.2).is_none());
        assert!(estimate_square(&camera, &[p, Point2::new(f64::NAN, 0.0), p, p], 0.2).is_none());
    }
}

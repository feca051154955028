//! Plane-to-image homographies from n ≥ 4 correspondences: the normalised direct linear
//! transform (Hartley, "In defense of the eight-point algorithm", PAMI 1997; Hartley &
//! Zisserman, Multiple View Geometry, alg. 4.2): both point sets are moved to their centroid
//! and scaled to a mean distance of √2, the 2n × 9 system is solved by SVD, and the result is
//! denormalised.

use nalgebra::{DMatrix, Matrix3, Point2};

/// The similarity moving `points` to their centroid at mean distance √2 (None if degenerate).
fn normaliser(points: &[Point2<f64>]) -> Option<Matrix3<f64>> {
    let n = points.len() as f64;
    let c = points
        .iter()
        .fold(nalgebra::Vector2::zeros(), |a, p| a + p.coords)
        / n;
    let mean = points.iter().map(|p| (p.coords - c).norm()).sum::<f64>() / n;
    if !(mean.is_finite() && mean > 1e-12) {
        return None;
    }
    let s = std::f64::consts::SQRT_2 / mean;
    Some(Matrix3::new(
        s,
        0.0,
        -s * c.x,
        0.0,
        s,
        -s * c.y,
        0.0,
        0.0,
        1.0,
    ))
}

/// H with `dst ≈ H · src` (homogeneous), H₃₃ = 1 where possible; `None` for fewer than 4
/// points, mismatched lengths or a degenerate configuration.
pub fn fit_homography(src: &[Point2<f64>], dst: &[Point2<f64>]) -> Option<Matrix3<f64>> {
    if src.len() < 4 || src.len() != dst.len() {
        return None;
    }
    let (ts, td) = (normaliser(src)?, normaliser(dst)?);
    let apply = |t: &Matrix3<f64>, p: &Point2<f64>| {
        let v = t * nalgebra::Vector3::new(p.x, p.y, 1.0);
        (v.x, v.y)
    };
    let rows = 2 * src.len();
    let mut a = DMatrix::<f64>::zeros(rows.max(9), 9);
    for (k, (s, d)) in src.iter().zip(dst).enumerate() {
        let (x, y) = apply(&ts, s);
        let (u, v) = apply(&td, d);
        let r0 = [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u];
        let r1 = [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v];
        for j in 0..9 {
            a[(2 * k, j)] = r0[j];
            a[(2 * k + 1, j)] = r1[j];
        }
    }
    let svd = a.svd(false, true);
    let v_t = svd.v_t?;
    // The right singular vector of the smallest singular value.
    let (min_index, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let h = v_t.row(min_index);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let full = td.try_inverse()? * hn * ts;
    let scale = if full[(2, 2)].abs() > 1e-12 {
        full[(2, 2)]
    } else {
        full.norm()
    };
    let out = full / scale;
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// Applies a homography to a point (`None` at infinity).
pub fn apply(h: &Matrix3<f64>, p: Point2<f64>) -> Option<Point2<f64>> {
    let v = h * nalgebra::Vector3::new(p.x, p.y, 1.0);
    (v.z.abs() > 1e-15).then(|| Point2::new(v.x / v.z, v.y / v.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_known_homography_is_recovered() {
        let h = Matrix3::new(1.2, 0.1, 30.0, -0.05, 0.9, 12.0, 0.001, 0.0005, 1.0);
        let src: Vec<Point2<f64>> = (0..20)
            .map(|k| Point2::new((k % 5) as f64 * 10.0, (k / 5) as f64 * 7.0))
            .collect();
        let dst: Vec<Point2<f64>> = src.iter().map(|p| apply(&h, *p).unwrap()).collect();
        let fit = fit_homography(&src, &dst).unwrap();
        assert!((fit - h).norm() < 1e-9, "{fit}");
    }

    #[test]
    fn too_few_or_collinear_points_give_none() {
        let p = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(2.0, 0.0),
        ];
        assert!(fit_homography(&p, &p).is_none());
    }
}

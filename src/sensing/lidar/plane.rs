//! Plane fit: seeded RANSAC, then least squares (PCA of the inliers).

use nalgebra::{Matrix3, SymmetricEigen, Unit, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// RANSAC hypotheses per cluster: with half the points inliers, 64 draws of 3 miss an
/// all-inlier sample with probability (1 − 1/8)^64 ≈ 2e-4; a marker cluster is mostly inliers.
const RANSAC_ITERATIONS: usize = 64;

/// A fitted plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Plane {
    /// Mean of the inliers (m).
    pub centroid: Vector3<f64>,
    /// Unit normal (the smallest principal axis), sign not yet chosen.
    pub normal: Unit<Vector3<f64>>,
    /// Variances along the principal axes, largest first (m²).
    pub variances: [f64; 3],
}

impl Plane {
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        self.normal.dot(&(p - self.centroid))
    }
}

/// Principal axes of `points[indices]`.
pub(super) fn pca(points: &[Vector3<f64>], indices: &[usize]) -> Option<Plane> {
    if indices.len() < 3 {
        return None;
    }
    let n = indices.len() as f64;
    let centroid = indices.iter().map(|&i| points[i]).sum::<Vector3<f64>>() / n;
    let mut cov = Matrix3::zeros();
    for &i in indices {
        let d = points[i] - centroid;
        cov += d * d.transpose();
    }
    cov /= n;
    let eigen = SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let normal = eigen.eigenvectors.column(order[2]).into_owned();
    if !normal.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some(Plane {
        centroid,
        normal: Unit::new_normalize(normal),
        variances: order.map(|k| eigen.eigenvalues[k].max(0.0)),
    })
}

/// The plane through most of `points` (within `tolerance` m), refined by least squares; with
/// its inliers. `None` for fewer than 3 points or a degenerate (collinear) set.
pub(super) fn fit(
    points: &[Vector3<f64>],
    tolerance: f64,
    seed: u64,
) -> Option<(Plane, Vec<usize>)> {
    let n = points.len();
    if n < 3 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut best: Option<(usize, Vector3<f64>, Vector3<f64>)> = None;
    for _ in 0..RANSAC_ITERATIONS {
        let a = (rng.next_u64() % n as u64) as usize;
        let b = (rng.next_u64() % n as u64) as usize;
        let c = (rng.next_u64() % n as u64) as usize;
        if a == b || b == c || a == c {
            continue;
        }
        let normal = (points[b] - points[a]).cross(&(points[c] - points[a]));
        let len = normal.norm();
        if len.is_nan() || len <= 1e-12 {
            continue;
        }
        let normal = normal / len;
        let origin = points[a];
        let count = points
            .iter()
            .filter(|p| normal.dot(&(*p - origin)).abs() <= tolerance)
            .count();
        if best.is_none_or(|(k, _, _)| count > k) {
            best = Some((count, normal, origin));
        }
    }
    let (_, normal, origin) = best?;
    let mut inliers: Vec<usize> = (0..n)
        .filter(|&i| normal.dot(&(points[i] - origin)).abs() <= tolerance)
        .collect();
    let mut plane = pca(points, &inliers)?;
    // Least-squares refinement: re-select the inliers against the fitted plane once more.
    for _ in 0..2 {
        let next: Vec<usize> = (0..n)
            .filter(|&i| plane.distance(&points[i]).abs() <= tolerance)
            .collect();
        if next == inliers {
            break;
        }
        inliers = next;
        plane = pca(points, &inliers)?;
    }
    Some((plane, inliers))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ransac_finds_the_plane_among_outliers() {
        // A tilted plane z = 0.2 x + 2 sampled on a grid, plus 20 % points far off it.
        let mut points = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                let (x, y) = (i as f64 * 0.01, j as f64 * 0.01);
                points.push(Vector3::new(x, y, 0.2 * x + 2.0));
            }
        }
        for k in 0..100 {
            points.push(Vector3::new(0.1, 0.1, 3.0 + k as f64 * 0.01));
        }
        let (plane, inliers) = fit(&points, 0.01, 7).unwrap();
        assert_eq!(inliers.len(), 400);
        let expected = Vector3::new(-0.2, 0.0, 1.0).normalize();
        // Exact data: the normal is exact to rounding.
        assert!(plane.normal.dot(&expected).abs() > 1.0 - 1e-9);
        assert!(plane.variances[2] < 1e-12);
    }
}

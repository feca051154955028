//! Rigid transforms as files and reports write them. A transform `M_{a,b}` maps coordinates in
//! frame b into frame a (X_a = M_{a,b} X_b); in code it is an `Isometry3<f64>` named after its
//! frames (`sensor_from_marker`, `ref_from_sensor`).

use nalgebra::Isometry3;

/// The 4 × 4 homogeneous matrix of `m`, row by row (the last row is 0 0 0 1).
///
/// ```
/// let m = nalgebra::Isometry3::translation(1.0, 2.0, 3.0);
/// let rows = artuga::model::transform::matrix_rows(&m);
/// assert_eq!(rows[0], [1.0, 0.0, 0.0, 1.0]);
/// assert_eq!(rows[3], [0.0, 0.0, 0.0, 1.0]);
/// ```
pub fn matrix_rows(m: &Isometry3<f64>) -> [[f64; 4]; 4] {
    let h = m.to_homogeneous();
    std::array::from_fn(|r| std::array::from_fn(|c| h[(r, c)]))
}

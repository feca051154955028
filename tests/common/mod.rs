//! Helpers shared by the seeded test sweeps; a test file takes them with `mod common;`.

// Each test crate uses a part of them.
#![allow(dead_code)]

use artuga::model::camera::CameraFromTarget;
use nalgebra::{UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_core::Rng as _;

/// A uniform draw in `lo..hi` (53 bits of the generator's next word).
pub fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// A seeded pose of a target `z` m in front of the camera: tilted by up to `max_tilt_deg`
/// about an in-plane axis of any direction, turned in its plane by any angle, and its centre
/// moved across the view by up to `shift` · z along x and along y (draws in that order).
pub fn seeded_pose(
    rng: &mut ChaCha8Rng,
    z: f64,
    max_tilt_deg: f64,
    shift: f64,
) -> CameraFromTarget {
    let tilt = uniform(rng, 0.0, max_tilt_deg).to_radians();
    let azimuth = uniform(rng, 0.0, std::f64::consts::TAU);
    let spin = uniform(rng, 0.0, std::f64::consts::TAU);
    let axis = Vector3::new(azimuth.cos(), azimuth.sin(), 0.0);
    let rotation = UnitQuaternion::from_scaled_axis(axis * tilt)
        * UnitQuaternion::from_scaled_axis(Vector3::z() * spin);
    CameraFromTarget::frontal(
        uniform(rng, -shift, shift) * z,
        uniform(rng, -shift, shift) * z,
        z,
    )
    .rotated_in_target(rotation)
}

/// A seeded marker of a sweep: its id, the marker (100 mm, border one cell), the size of its
/// cells in the image and its pose.
pub struct SeededMarker {
    /// Its id in the dictionary.
    pub id: usize,
    /// The marker.
    pub marker: artuga::model::marker::Marker,
    /// Its cells' size (px).
    pub cell_px: f64,
    /// Its pose.
    pub pose: CameraFromTarget,
}

/// A marker of `dict` with an id drawn at random, seen by a camera of focal length `focal_px`
/// with cells of `cell_px` (drawn in that range), tilted by up to 40° and moved across the view
/// by up to `shift` · z ([`seeded_pose`]); the draws in that order.
pub fn seeded_marker(
    rng: &mut ChaCha8Rng,
    dict: &std::sync::Arc<artuga::model::dictionary::Dictionary>,
    focal_px: f64,
    cell_px: (f64, f64),
    shift: f64,
) -> SeededMarker {
    let side_m = 0.1;
    let id = (rng.next_u64() % dict.len() as u64) as usize;
    let marker =
        artuga::model::marker::Marker::new(dict.clone(), id, side_m * 1000.0, 1, 1).unwrap();
    let cell_px = uniform(rng, cell_px.0, cell_px.1);
    let z = focal_px * side_m / ((dict.bits() + 2) as f64 * cell_px);
    let pose = seeded_pose(rng, z, 40.0, shift);
    SeededMarker {
        id,
        marker,
        cell_px,
        pose,
    }
}

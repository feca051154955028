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

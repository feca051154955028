//! How densely a scan samples a marker: measured from the returns ([`sampling_steps`],
//! [`largest_gap`]) and, for a known sensor, expected from its beam layout ([`expected`]).

use crate::model::lidar::{LidarModel, ScanPattern};
use nalgebra::{Point3, Vector3};

/// The largest gap between consecutive values of `along` (sorted in place): the sampling
/// step of the returns along that direction (the beam rows' spacing across them).
pub(super) fn largest_gap(along: &mut [f64]) -> f64 {
    along.sort_by(f64::total_cmp);
    along.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max)
}

/// Most returns whose nearest neighbour [`sampling_steps`] measures.
const STEP_PROBES: usize = 64;

/// The sampling steps of `points` spread over a square of side `side`: the smaller, the
/// median distance from a return to its nearest neighbour (over at most [`STEP_PROBES`]
/// returns, spread through the list); the larger, the area per return over the smaller (a
/// lattice of steps a × b has area a·b per return). Infinite for fewer than 2 returns.
pub(super) fn sampling_steps(points: &[(f64, f64)], side: f64) -> (f64, f64) {
    if points.len() < 2 {
        return (f64::INFINITY, f64::INFINITY);
    }
    let k = points.len().div_ceil(STEP_PROBES).max(1);
    let mut nearest: Vec<f64> = points
        .iter()
        .enumerate()
        .step_by(k)
        .map(|(i, a)| {
            points
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, b)| (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2))
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        })
        .collect();
    let mid = nearest.len() / 2;
    let step_min = *nearest.select_nth_unstable_by(mid, f64::total_cmp).1;
    let area = side * side / points.len() as f64;
    (step_min, (area / step_min.max(1e-9)).max(step_min))
}

/// What a sensor must give on a marker square at a pose: its rays that meet the square within
/// the sensor's range, every one assumed to return.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Expected {
    /// Rays of one frame that meet the square.
    pub returns: usize,
    /// The rows' spacing on the square (m): the larger of the larger sampling step and the
    /// widest gap across the square's axes, as the detector measures it from returns
    /// ([`sampling_steps`], [`largest_gap`]); infinite for fewer than 2 rays.
    pub rows_m: f64,
}

/// The rays of `model` (one frame) that meet the square of side `side` centred at `centre`
/// with axes `x_axis`, `y_axis` and normal `normal` (sensor frame, metres), within the
/// sensor's minimum and maximum range, and the spacing of their rows on it.
///
/// A spinning head is searched over the columns whose azimuth can reach the square (its
/// angular half-width seen from the spin axis, widened by the beams' azimuth offsets, the
/// beam-origin parallax and two columns) and the beams whose elevation can; when the square
/// comes within its half-diagonal of the spin axis every column is searched. A
/// non-repetitive scanner's frame is searched point by point (its pattern at the model's
/// phase: successive real frames differ, the count is an expectation).
pub(super) fn expected(
    model: &LidarModel,
    centre: &Vector3<f64>,
    x_axis: &Vector3<f64>,
    y_axis: &Vector3<f64>,
    normal: &Vector3<f64>,
    side: f64,
) -> Expected {
    let half = 0.5 * side;
    let radius = half * std::f64::consts::SQRT_2;
    let mut hits: Vec<(f64, f64)> = Vec::new();
    let mut probe = |(o, d): (Point3<f64>, Vector3<f64>)| {
        let facing = normal.dot(&d);
        if facing.abs() < 1e-9 {
            return;
        }
        let t = normal.dot(&(centre - o.coords)) / facing;
        if !(t >= model.min_range_m && t <= model.max_range_m) {
            return;
        }
        let p = o.coords + t * d - centre;
        let (a, b) = (x_axis.dot(&p), y_axis.dot(&p));
        if a.abs() <= half && b.abs() <= half {
            hits.push((a, b));
        }
    };
    let (beams, columns) = model.grid();
    match model.pattern {
        ScanPattern::Spinning if columns > 0 && beams > 0 => {
            let rho = centre.x.hypot(centre.y);
            let tau = std::f64::consts::TAU;
            let step = tau / columns as f64;
            let mean = model.azimuths_deg.iter().sum::<f64>() / beams as f64;
            let spread = model
                .azimuths_deg
                .iter()
                .map(|a| (a - mean).abs())
                .fold(0.0, f64::max)
                .to_radians();
            let range = centre.norm().max(1e-9);
            let elevation = (centre.z - model.lidar_origin_z_m).atan2(rho);
            let reach_el = (radius / range).min(1.0).asin() + 1f64.to_radians();
            let rows: Vec<(usize, [f64; 4])> = (0..beams)
                .filter(|&b| (model.altitudes_deg[b].to_radians() - elevation).abs() <= reach_el)
                .map(|b| (b, beam_trig(model, b)))
                .collect();
            if rho <= radius + model.beam_origin_m {
                for m in 0..columns {
                    let enc = column_trig(model, m);
                    for (_, t) in &rows {
                        probe(spinning_ray(model, t, enc));
                    }
                }
            } else {
                let reach = (radius / rho).min(1.0).asin()
                    + ((model.beam_origin_m + 1e-3) / rho).min(1.0).asin()
                    + spread
                    + 2.0 * step;
                // Sensor azimuth α of column m: 2π(1 − m / columns) + offset + π (the sensor
                // frame is the lidar frame turned by π about z), so m = columns (1 − (α − π −
                // offset) / 2π), decreasing with α.
                let azimuth = centre.y.atan2(centre.x);
                let first = columns as f64
                    * (1.0 - (azimuth + reach - std::f64::consts::PI - mean.to_radians()) / tau);
                let count = ((2.0 * reach / step).ceil() as usize + 1).min(columns);
                let first = first.floor().rem_euclid(columns as f64) as usize;
                for k in 0..count {
                    let enc = column_trig(model, (first + k) % columns);
                    for (_, t) in &rows {
                        probe(spinning_ray(model, t, enc));
                    }
                }
            }
        }
        ScanPattern::Spinning => {}
        ScanPattern::Rosette { .. } | ScanPattern::Band { .. } => {
            for m in 0..columns {
                probe(model.ray(0, m));
            }
        }
    }
    let rows_m = if hits.len() < 2 {
        f64::INFINITY
    } else {
        let (_, step_max) = sampling_steps(&hits, side);
        let mut along: Vec<f64> = hits.iter().map(|h| h.0).collect();
        let gap_x = largest_gap(&mut along);
        let mut along: Vec<f64> = hits.iter().map(|h| h.1).collect();
        step_max.max(gap_x).max(largest_gap(&mut along))
    };
    Expected {
        returns: hits.len(),
        rows_m,
    }
}

/// A spinning head's beam `b` by its angles' cosines and sines: (cos φ, sin φ, cos θ, sin θ)
/// of its elevation φ and azimuth offset θ.
fn beam_trig(model: &LidarModel, b: usize) -> [f64; 4] {
    let (sa, ca) = model.altitudes_deg[b].to_radians().sin_cos();
    let (sz, cz) = model.azimuths_deg[b].to_radians().sin_cos();
    [ca, sa, cz, sz]
}

/// (sin, cos) of measurement `m`'s encoder angle θ_enc = 2π(1 − m / columns).
fn column_trig(model: &LidarModel, m: usize) -> (f64, f64) {
    (std::f64::consts::TAU * (1.0 - m as f64 / model.columns as f64)).sin_cos()
}

/// [`LidarModel::ray`] of a spinning head from its beam's and column's angles computed once
/// ([`beam_trig`], [`column_trig`]): the same ray (to rounding), three sines and cosines
/// fewer per ray. In the lidar frame the beam leaves n (cos θ_enc, sin θ_enc, 0) along
/// (cos(θ_enc + θ) cos φ, sin(θ_enc + θ) cos φ, sin φ); the sensor frame is the lidar frame
/// turned by π about z and raised by the lidar origin's height.
fn spinning_ray(
    model: &LidarModel,
    beam: &[f64; 4],
    (se, ce): (f64, f64),
) -> (Point3<f64>, Vector3<f64>) {
    let [ca, sa, cz, sz] = *beam;
    let (c, s) = (ce * cz - se * sz, se * cz + ce * sz);
    let n = model.beam_origin_m;
    (
        Point3::new(-n * ce, -n * se, model.lidar_origin_z_m),
        Vector3::new(-c * ca, -s * ca, sa),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::lidar_sensors::sensor;

    /// The by-parts rays are the model's own, for every beam of two heads at a few columns.
    #[test]
    fn spinning_rays_by_parts_are_the_models_rays() {
        for name in ["os1-64", "vlp-32c", "os0-128"] {
            let model = sensor(name, 1024).unwrap();
            let (beams, columns) = model.grid();
            for b in 0..beams {
                for m in [0, 1, columns / 3, columns - 1] {
                    let (o, d) = model.ray(b, m);
                    let (o2, d2) =
                        spinning_ray(&model, &beam_trig(&model, b), column_trig(&model, m));
                    assert!(
                        (o - o2).norm() < 1e-12 && (d - d2).norm() < 1e-12,
                        "{name} {b} {m}"
                    );
                }
            }
        }
    }
}

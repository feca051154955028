//! The array tracker: the camera's pose in the array frame g from the markers detected in one
//! image (the spatial-array paper, §3.2).
//!
//! - **average** (the paper's): per detected marker, (M_{g,c})_i = (M_{c,mi} · M_{mi,g})⁻¹ from
//!   its own pose (IPPE + LM, the better solution); the position is the mean of the markers'
//!   positions. With two or more markers the image is rejected when any of them lies farther
//!   from the mean than `sanity` (15 %) of the mean's distance to the origin of g; a single
//!   marker passes unchecked, as in the paper. The rotation reported is that of the marker with
//!   the smallest reprojection error (the paper uses only the position).
//! - **joint** (default, beyond the paper): one PnP over every corner of every detected marker.
//!   Each marker's two IPPE solutions give a candidate M_{c,g}; the one with the smallest
//!   reprojection error over *all* corners starts Levenberg–Marquardt (so a distant marker's
//!   mirror ambiguity is settled by the others). Markers whose corner RMS exceeds
//!   max(`outlier_px`, 3 × the median) are dropped and the pose refitted. The covariance of the
//!   position follows from σ²(JᵀJ)⁻¹.

use crate::designs::array::pose_table::MapMarker;
use crate::estimation::calibrate::refine_pose;
use crate::model::camera::Camera;
use crate::sensing::detect::Detection;
use crate::sensing::pose::estimate_square;
use nalgebra::{Isometry3, Matrix3, Point2, Point3, Vector3};
use serde::Serialize;

/// How the per-marker poses are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// One PnP over all corners.
    Joint,
    /// The paper's mean of per-marker positions with the sanity check.
    Average,
}

impl Method {
    /// Parses `joint` or `average`.
    pub fn parse(text: &str) -> Result<Method, crate::error::Error> {
        match text {
            "joint" => Ok(Method::Joint),
            "average" => Ok(Method::Average),
            other => Err(crate::error::Error::invalid(
                "method",
                format!("'{other}' is not a method; allowed: joint, average"),
            )),
        }
    }
}

/// Tracker settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackConfig {
    /// The method. Default joint.
    pub method: Method,
    /// The average method's sanity fraction. Default 0.15 (the paper's 15 %).
    pub sanity: f64,
    /// The joint method's outlier limit (px RMS over a marker's corners). Default 3.
    pub outlier_px: f64,
}

impl Default for TrackConfig {
    fn default() -> TrackConfig {
        TrackConfig {
            method: Method::Joint,
            sanity: 0.15,
            outlier_px: 3.0,
        }
    }
}

/// One marker's contribution.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerEstimate {
    /// Marker id.
    pub id: usize,
    /// The camera position (g, metres) from this marker alone.
    pub position: Point3<f64>,
    /// RMS reprojection error of its corners (px): under its own pose (average) or the joint
    /// pose (joint).
    pub residual_px: f64,
}

/// The camera pose found in one image.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackResult {
    /// The method used.
    pub method: Method,
    /// M_{g,c}: the camera in the array frame.
    pub g_from_camera: Isometry3<f64>,
    /// Markers used.
    pub used: Vec<MarkerEstimate>,
    /// Markers detected but not used, with the reason.
    pub rejected: Vec<(usize, String)>,
    /// RMS reprojection error over the used markers' corners under the reported pose (px).
    pub rms_px: f64,
    /// Covariance of the camera position in g (m²), joint method.
    pub position_covariance: Option<Matrix3<f64>>,
    /// True when the average method's sanity check rejected the image (the pose is then the
    /// unchecked mean, reported for inspection only).
    pub failed_sanity: bool,
}

impl TrackResult {
    /// The camera position in g (metres).
    pub fn camera_position(&self) -> Point3<f64> {
        Point3::from(self.g_from_camera.translation.vector)
    }
}

fn rms(
    camera: &Camera,
    c_from_g: &Isometry3<f64>,
    object: &[Point3<f64>],
    image: &[Point2<f64>],
) -> f64 {
    let mut s = 0.0;
    for (o, i) in object.iter().zip(image) {
        s += match camera.project(&c_from_g.transform_point(o)) {
            Some(p) => (p - i).norm_squared(),
            None => 1e12,
        };
    }
    (s / object.len().max(1) as f64).sqrt()
}

/// Tracks the camera from `detections` of the markers in `map`.
pub fn track(
    detections: &[Detection],
    map: &[MapMarker],
    camera: &Camera,
    config: &TrackConfig,
) -> Option<TrackResult> {
    let mut rejected = Vec::new();
    // Per detected marker of the map: its corners in g, in the image, and its poses.
    struct Seen {
        id: usize,
        object: Vec<Point3<f64>>,
        image: Vec<Point2<f64>>,
        candidates: Vec<(Isometry3<f64>, f64)>,
    }
    let mut seen: Vec<Seen> = Vec::new();
    for d in detections {
        let Some(m) = map.iter().find(|m| m.id == d.id) else {
            rejected.push((d.id, "not in the array".to_string()));
            continue;
        };
        if seen.iter().any(|s| s.id == d.id) {
            rejected.push((d.id, "detected twice".to_string()));
            continue;
        }
        let Some(estimate) = estimate_square(camera, &d.corners, m.side_m) else {
            rejected.push((d.id, "no pose from its corners".to_string()));
            continue;
        };
        let mi_from_g = m.g_from_marker.inverse();
        let mut candidates = vec![(
            estimate.best.camera_from_marker.0 * mi_from_g,
            estimate.best.reprojection_error_px,
        )];
        if let Some(alt) = estimate.alternative {
            candidates.push((
                alt.camera_from_marker.0 * mi_from_g,
                alt.reprojection_error_px,
            ));
        }
        seen.push(Seen {
            id: d.id,
            object: m.corners_g().to_vec(),
            image: d.corners.to_vec(),
            candidates,
        });
    }
    if seen.is_empty() {
        return None;
    }
    match config.method {
        Method::Average => {
            let used: Vec<MarkerEstimate> = seen
                .iter()
                .map(|s| MarkerEstimate {
                    id: s.id,
                    position: Point3::from(s.candidates[0].0.inverse().translation.vector),
                    residual_px: s.candidates[0].1,
                })
                .collect();
            let mean = used
                .iter()
                .fold(Vector3::zeros(), |a, e| a + e.position.coords)
                / used.len() as f64;
            let limit = config.sanity * mean.norm();
            let failed_sanity = used.len() >= 2
                && used
                    .iter()
                    .any(|e| (e.position.coords - mean).norm() > limit);
            let best = seen
                .iter()
                .min_by(|a, b| a.candidates[0].1.total_cmp(&b.candidates[0].1))
                .expect("non-empty");
            let rotation = best.candidates[0].0.inverse().rotation;
            let g_from_camera = Isometry3::from_parts(nalgebra::Translation3::from(mean), rotation);
            let (object, image): (Vec<_>, Vec<_>) = seen
                .iter()
                .flat_map(|s| s.object.iter().copied().zip(s.image.iter().copied()))
                .unzip();
            Some(TrackResult {
                method: Method::Average,
                rms_px: rms(camera, &g_from_camera.inverse(), &object, &image),
                g_from_camera,
                used,
                rejected,
                position_covariance: None,
                failed_sanity,
            })
        }
        Method::Joint => {
            let mut active: Vec<usize> = (0..seen.len()).collect();
            loop {
                let object: Vec<Point3<f64>> = active
                    .iter()
                    .flat_map(|&k| seen[k].object.clone())
                    .collect();
                let image: Vec<Point2<f64>> =
                    active.iter().flat_map(|&k| seen[k].image.clone()).collect();
                let start = active
                    .iter()
                    .flat_map(|&k| seen[k].candidates.iter().map(|c| c.0))
                    .min_by(|a, b| {
                        rms(camera, a, &object, &image).total_cmp(&rms(camera, b, &object, &image))
                    })?;
                let fit = refine_pose(camera, &object, &image, &start)?;
                let per: Vec<f64> = active
                    .iter()
                    .enumerate()
                    .map(|(n, _)| {
                        let r = &fit.residuals.as_slice()[8 * n..8 * n + 8];
                        (r.iter().map(|v| v * v).sum::<f64>() / 4.0).sqrt()
                    })
                    .collect();
                let mut sorted = per.clone();
                sorted.sort_by(f64::total_cmp);
                let median = sorted[sorted.len() / 2];
                let limit = config.outlier_px.max(3.0 * median);
                let worst = per
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map(|(n, &v)| (n, v));
                if let Some((n, v)) = worst
                    && v > limit
                    && active.len() > 1
                {
                    rejected.push((
                        seen[active[n]].id,
                        format!("reprojection RMS {v:.2} px above {limit:.2} px"),
                    ));
                    active.remove(n);
                    continue;
                }
                let g_from_camera = fit.pose.inverse();
                let position_covariance = fit.covariance.map(|cov| {
                    // Numerical Jacobian of the camera position −Rᵀt with respect to (rvec, tvec).
                    let base = fit.pose;
                    let position = |p: &[f64; 6]| {
                        let m = Isometry3::from_parts(
                            nalgebra::Translation3::new(p[3], p[4], p[5]),
                            nalgebra::UnitQuaternion::from_scaled_axis(Vector3::new(
                                p[0], p[1], p[2],
                            )),
                        );
                        m.inverse().translation.vector
                    };
                    let r = base.rotation.scaled_axis();
                    let t = base.translation.vector;
                    let p0 = [r.x, r.y, r.z, t.x, t.y, t.z];
                    let mut j = nalgebra::Matrix3x6::zeros();
                    for c in 0..6 {
                        let (mut a, mut b) = (p0, p0);
                        a[c] += 1e-7;
                        b[c] -= 1e-7;
                        j.set_column(c, &((position(&a) - position(&b)) / 2e-7));
                    }
                    j * cov * j.transpose()
                });
                let used = active
                    .iter()
                    .zip(&per)
                    .map(|(&k, &residual_px)| MarkerEstimate {
                        id: seen[k].id,
                        position: Point3::from(
                            seen[k].candidates[0].0.inverse().translation.vector,
                        ),
                        residual_px,
                    })
                    .collect();
                return Some(TrackResult {
                    method: Method::Joint,
                    rms_px: (fit.residuals.norm_squared() / object.len() as f64).sqrt(),
                    g_from_camera,
                    used,
                    rejected,
                    position_covariance,
                    failed_sanity: false,
                });
            }
        }
    }
}

/// One marker the tracker used, as `artuga track --json` reports it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UsedMarkerReport {
    /// Its id.
    pub id: usize,
    /// The camera position its own pose gave (m, array frame g).
    pub position: [f64; 3],
    /// Its corners' RMS reprojection error under the final pose (px).
    pub reprojection_rms_px: f64,
}

/// A marker the tracker dropped, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RejectedMarkerReport {
    /// Its id.
    pub id: usize,
    /// Why it was dropped.
    pub reason: String,
}

/// The camera's pose when the array was seen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseInArrayReport {
    /// M_{g,camera}'s rotation, row by row.
    pub camera_rotation: [[f64; 3]; 3],
    /// The markers used.
    pub markers_used: Vec<UsedMarkerReport>,
    /// The markers dropped.
    pub markers_rejected: Vec<RejectedMarkerReport>,
    /// RMS reprojection error of every used corner (px).
    pub reprojection_rms_px: f64,
    /// Whether the average method's sanity check rejected the image.
    pub rejected_by_sanity_check: bool,
    /// The position's covariance (m², joint method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_covariance_m2: Option<[[f64; 3]; 3]>,
}

/// One image's entry in `artuga track --json` (`camera_position` null when no marker of the
/// array was found).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackReport {
    /// The image's path as given.
    pub image: String,
    /// Detection and tracking time (ms).
    pub time_ms: f64,
    /// The method.
    pub method: Method,
    /// The ids the detector found.
    pub markers_detected: Vec<usize>,
    /// The camera's position in the array frame g (m).
    pub camera_position: Option<[f64; 3]>,
    /// The rest of the pose, when there is one.
    #[serde(flatten)]
    pub pose: Option<PoseInArrayReport>,
}

fn rows3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

impl TrackReport {
    /// The report of one image: what was detected and what the tracker made of it.
    pub fn new(
        image: String,
        time_ms: f64,
        method: Method,
        detected: &[Detection],
        result: Option<&TrackResult>,
    ) -> TrackReport {
        TrackReport {
            image,
            time_ms,
            method,
            markers_detected: detected.iter().map(|d| d.id).collect(),
            camera_position: result.map(|r| {
                let p = r.camera_position();
                [p.x, p.y, p.z]
            }),
            pose: result.map(|r| PoseInArrayReport {
                camera_rotation: rows3(r.g_from_camera.rotation.to_rotation_matrix().matrix()),
                markers_used: r
                    .used
                    .iter()
                    .map(|u| UsedMarkerReport {
                        id: u.id,
                        position: [u.position.x, u.position.y, u.position.z],
                        reprojection_rms_px: u.residual_px,
                    })
                    .collect(),
                markers_rejected: r
                    .rejected
                    .iter()
                    .map(|(id, why)| RejectedMarkerReport {
                        id: *id,
                        reason: why.clone(),
                    })
                    .collect(),
                reprojection_rms_px: r.rms_px,
                rejected_by_sanity_check: r.failed_sanity,
                position_covariance_m2: r.position_covariance.as_ref().map(rows3),
            }),
        }
    }
}

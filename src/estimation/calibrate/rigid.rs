//! Extrinsics between sensors that see the same marker (the ArTuga paper, §3.2.1): the marker
//! is put at several positions, each sensor estimates its pose (cameras: PnP; LiDAR: plane and
//! square fit) or at least its centre, and the rigid transform M_{b,a} between two sensor
//! frames follows from the paired estimates.
//!
//! Method: Kabsch/Umeyama (the SVD solution without scale, with the reflection guard) on the
//! marker centres gives the start; Gauss–Newton then refines M_{b,a} over the full poses where
//! both sensors have one — the residuals are the marker's four corners, M_{b,a} · M_{a,m} · c_k
//! − M_{b,m} · c_k, so a rotation error weighs as the corner displacement it causes — and over
//! the centres where a sensor gives only a position. Residuals are reported per pair.

use crate::error::Error;
use nalgebra::{
    Isometry3, Matrix3, Matrix6, Point3, Translation3, UnitQuaternion, Vector3, Vector6,
};

/// One sensor's estimate of the marker at one position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Observed {
    /// The full pose M_{sensor,marker} (metres).
    Pose(Isometry3<f64>),
    /// Only the marker centre in the sensor frame (metres).
    Centre(Point3<f64>),
}

impl Observed {
    /// The marker centre in the sensor frame.
    pub fn centre(&self) -> Point3<f64> {
        match self {
            Observed::Pose(m) => Point3::from(m.translation.vector),
            Observed::Centre(c) => *c,
        }
    }
}

/// A fitted transform between two sensors and how well it explains the pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidFit {
    /// M_{b,a}: X_b = M_{b,a} · X_a (metres).
    pub b_from_a: Isometry3<f64>,
    /// Per pair, the distance between the centre seen by b and a's centre carried into b (m).
    pub centre_residuals_m: Vec<f64>,
    /// RMS of the centre residuals (m).
    pub rms_m: f64,
    /// Per pair with both poses, the angle between b's marker rotation and a's carried into b
    /// (degrees); `None` for centre-only pairs.
    pub rotation_residuals_deg: Vec<Option<f64>>,
}

/// The rigid transform (no scale) that best maps the points `a` onto `b` in least squares
/// (Kabsch 1976, Umeyama 1991): M with b_i ≈ M a_i. `None` for fewer than 3 pairs, or points
/// that are (nearly) collinear, which leave a rotation free.
pub fn kabsch(a: &[Point3<f64>], b: &[Point3<f64>]) -> Option<Isometry3<f64>> {
    if a.len() != b.len() || a.len() < 3 {
        return None;
    }
    let n = a.len() as f64;
    let ca = a.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let cb = b.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let mut h = Matrix3::zeros();
    for (p, q) in a.iter().zip(b) {
        h += (q.coords - cb) * (p.coords - ca).transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let s = &svd.singular_values;
    // Collinear (or coincident) points: the second singular value vanishes.
    let spread = a
        .iter()
        .map(|p| (p.coords - ca).norm_squared())
        .sum::<f64>()
        / n;
    if !(s[1] > 1e-9 * spread.max(1e-12) && spread > 1e-12) {
        return None;
    }
    let d = (u * v_t).determinant().signum();
    let r = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * v_t;
    let rotation = UnitQuaternion::from_matrix(&r);
    let t = cb - rotation * ca;
    Some(Isometry3::from_parts(Translation3::from(t), rotation))
}

/// The transform M_{b,a} from paired observations of the marker (`pairs[i]` = (sensor a's,
/// sensor b's) at position i) of side `side_m`. Needs at least 3 positions, not all on one
/// line.
pub fn fit_transform(pairs: &[(Observed, Observed)], side_m: f64) -> Result<RigidFit, Error> {
    if pairs.len() < 3 {
        return Err(Error::invalid(
            "observations",
            "at least 3 marker positions seen by both sensors",
        ));
    }
    if !(side_m.is_finite() && side_m > 0.0) {
        return Err(Error::invalid("length", "a marker side above 0 m"));
    }
    let a: Vec<Point3<f64>> = pairs.iter().map(|(p, _)| p.centre()).collect();
    let b: Vec<Point3<f64>> = pairs.iter().map(|(_, q)| q.centre()).collect();
    if a.iter()
        .chain(&b)
        .any(|p| !p.coords.iter().all(|v| v.is_finite()))
    {
        return Err(Error::invalid("observations", "finite marker positions"));
    }
    let mut m = kabsch(&a, &b).ok_or_else(|| {
        Error::invalid(
            "observations",
            "marker positions that are not all on one line (move the marker sideways as well)",
        )
    })?;
    let h = side_m / 2.0;
    let corners = [(-h, h), (h, h), (h, -h), (-h, -h)].map(|(x, y)| Point3::new(x, y, 0.0));
    // Each pair's correspondences: (point in a's frame, the same point in b's frame).
    let mut points: Vec<(Point3<f64>, Point3<f64>)> = Vec::new();
    for (pa, pb) in pairs {
        match (pa, pb) {
            (Observed::Pose(ma), Observed::Pose(mb)) => {
                points.extend(corners.iter().map(|c| (ma * c, mb * c)));
            }
            _ => points.push((pa.centre(), pb.centre())),
        }
    }
    for _ in 0..20 {
        // Gauss–Newton on a left perturbation exp(δ) of the rotation and the translation.
        let mut jtj = Matrix6::zeros();
        let mut jtr = Vector6::zeros();
        for (p, q) in &points {
            let rp = m.rotation * p.coords;
            let r = rp + m.translation.vector - q.coords;
            let mut j = nalgebra::Matrix3x6::zeros();
            j.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(-rp.cross_matrix()));
            j.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&Matrix3::identity());
            jtj += j.transpose() * j;
            jtr += j.transpose() * r;
        }
        let Some(step) = jtj.cholesky().map(|c| c.solve(&(-jtr))) else {
            break;
        };
        let dr = UnitQuaternion::from_scaled_axis(Vector3::new(step[0], step[1], step[2]));
        let rotation = dr * m.rotation;
        let t = dr * m.translation.vector + Vector3::new(step[3], step[4], step[5]);
        m = Isometry3::from_parts(Translation3::from(t), rotation);
        if step.norm() < 1e-12 {
            break;
        }
    }
    let centre_residuals_m: Vec<f64> = a.iter().zip(&b).map(|(p, q)| (m * p - q).norm()).collect();
    let rms_m = (centre_residuals_m.iter().map(|e| e * e).sum::<f64>()
        / centre_residuals_m.len() as f64)
        .sqrt();
    let rotation_residuals_deg = pairs
        .iter()
        .map(|(pa, pb)| match (pa, pb) {
            (Observed::Pose(ma), Observed::Pose(mb)) => Some(
                (m.rotation * ma.rotation)
                    .angle_to(&mb.rotation)
                    .to_degrees(),
            ),
            _ => None,
        })
        .collect();
    Ok(RigidFit {
        b_from_a: m,
        centre_residuals_m,
        rms_m,
        rotation_residuals_deg,
    })
}

/// The marker observations in a detection report, one per entry (image or cloud), in order:
/// the JSON array (or single object) that `artuga detect --json --camera … --length …` or
/// `artuga lidar detect --json` prints. Per entry the detection with id `id` is taken (with no
/// id given: the entry's only detection); an entry with an `"error"`, without that marker or
/// with several candidates gives `None`. A detection's pose is read from `"pose"`: a camera's
/// `{"rvec", "tvec"}` (OpenCV's M_{camera,marker}) or a 4 × 4 matrix (nested rows or 16
/// numbers row-major); without a pose its `"centre"` ([x, y, z]) is used. `what` names the
/// file in errors.
pub fn parse_observations(
    text: &str,
    what: &str,
    id: Option<usize>,
) -> Result<Vec<Option<Observed>>, Error> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        Error::invalid(
            what,
            format!(
                "not valid JSON (line {}, column {}): {e}",
                e.line(),
                e.column()
            ),
        )
    })?;
    let entries = match value {
        serde_json::Value::Array(v) => v,
        v @ serde_json::Value::Object(_) => vec![v],
        _ => {
            return Err(Error::invalid(
                what,
                "a JSON array of detection reports (artuga detect --json / artuga lidar detect --json)",
            ));
        }
    };
    let numbers = |v: &serde_json::Value, n: usize| -> Option<Vec<f64>> {
        let a = v.as_array()?;
        let flat: Vec<f64> = if a.first()?.is_array() {
            a.iter()
                .flat_map(|r| r.as_array().cloned().unwrap_or_default())
                .map(|x| x.as_f64())
                .collect::<Option<Vec<f64>>>()?
        } else {
            a.iter().map(|x| x.as_f64()).collect::<Option<Vec<f64>>>()?
        };
        (flat.len() == n && flat.iter().all(|x| x.is_finite())).then_some(flat)
    };
    let mut out = Vec::with_capacity(entries.len());
    for (i, entry) in entries.iter().enumerate() {
        if entry.get("error").is_some() {
            out.push(None);
            continue;
        }
        let Some(detections) = entry.get("detections").and_then(|d| d.as_array()) else {
            return Err(Error::invalid(
                what,
                format!("entry {i} has no \"detections\" array"),
            ));
        };
        let chosen: Vec<&serde_json::Value> = match id {
            Some(id) => detections
                .iter()
                .filter(|d| d.get("id").and_then(|v| v.as_u64()) == Some(id as u64))
                .collect(),
            None => detections.iter().collect(),
        };
        let [d] = chosen.as_slice() else {
            out.push(None);
            continue;
        };
        let pose = d.get("pose").filter(|p| !p.is_null());
        let observed = if let Some(p) = pose {
            if let (Some(r), Some(t)) = (
                p.get("rvec").and_then(|v| numbers(v, 3)),
                p.get("tvec").and_then(|v| numbers(v, 3)),
            ) {
                Observed::Pose(Isometry3::from_parts(
                    Translation3::new(t[0], t[1], t[2]),
                    UnitQuaternion::from_scaled_axis(Vector3::new(r[0], r[1], r[2])),
                ))
            } else if let Some(m) = numbers(p, 16) {
                let m = nalgebra::Matrix4::from_row_slice(&m);
                let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
                if (r.transpose() * r - Matrix3::identity()).norm() > 1e-6 {
                    return Err(Error::invalid(
                        what,
                        format!("entry {i}: the pose's rotation is not orthonormal"),
                    ));
                }
                Observed::Pose(Isometry3::from_parts(
                    Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
                    UnitQuaternion::from_matrix(&r),
                ))
            } else {
                return Err(Error::invalid(
                    what,
                    format!(
                        "entry {i}: \"pose\" is neither {{\"rvec\", \"tvec\"}} nor a 4x4 matrix"
                    ),
                ));
            }
        } else if let Some(c) = d.get("centre").and_then(|v| numbers(v, 3)) {
            Observed::Centre(Point3::new(c[0], c[1], c[2]))
        } else {
            return Err(Error::invalid(
                what,
                format!(
                    "entry {i}: the detection has neither a \"pose\" nor a \"centre\" (give --camera and --length to artuga detect)"
                ),
            ));
        };
        out.push(Some(observed));
    }
    Ok(out)
}

/// One pair of sensors fitted in marker mode: M_{a,b} (b's frame into a's) from the positions
/// both saw.
#[derive(Debug, Clone, PartialEq)]
pub struct PairCalibration {
    /// The first sensor's name (the frame the transform maps into).
    pub a: String,
    /// The second sensor's name.
    pub b: String,
    /// Marker positions both saw.
    pub positions: usize,
    /// The fit: its `b_from_a` is M_{a,b} here (the pairs are fitted as (b's view, a's view)).
    pub fit: RigidFit,
}

/// Every pair of the sensors given, the first being the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorsCalibration {
    /// The reference sensor (the first given).
    pub reference: String,
    /// Every pair (a, b) with a given before b; the reference's pairs give M_{ref,sensor}.
    pub pairs: Vec<PairCalibration>,
}

/// Marker-mode extrinsics: each sensor's observations of the marker at the same positions, in
/// the same order (`None` where it did not see it), and the marker side (m). Errors name the
/// sensor: fewer than two sensors, different position counts, a pair with too few positions.
pub fn calibrate_sensors(
    sensors: &[(String, Vec<Option<Observed>>)],
    side_m: f64,
) -> Result<SensorsCalibration, Error> {
    if sensors.len() < 2 {
        return Err(Error::invalid(
            "visual",
            "marker mode needs the reports of at least two of --visual, --thermal, --lidar",
        ));
    }
    let positions = sensors[0].1.len();
    if let Some((name, obs)) = sensors.iter().find(|(_, o)| o.len() != positions) {
        return Err(Error::invalid(
            name,
            format!(
                "{} entries but the {} report has {positions}; give one entry per marker position, in the same order",
                obs.len(),
                sensors[0].0
            ),
        ));
    }
    let mut pairs = Vec::new();
    for i in 0..sensors.len() {
        for j in i + 1..sensors.len() {
            let (a, b) = (&sensors[i], &sensors[j]);
            // Fit M_{a,b} (b's frame into a's): pairs are (b's view, a's view).
            let seen: Vec<(Observed, Observed)> =
                a.1.iter()
                    .zip(&b.1)
                    .filter_map(|(p, q)| Some(((*q)?, (*p)?)))
                    .collect();
            let fit = fit_transform(&seen, side_m).map_err(|e| {
                Error::invalid(
                    format!("{}/{}", a.0, b.0),
                    format!("{} positions seen by both: {e}", seen.len()),
                )
            })?;
            pairs.push(PairCalibration {
                a: a.0.clone(),
                b: b.0.clone(),
                positions: seen.len(),
                fit,
            });
        }
    }
    Ok(SensorsCalibration {
        reference: sensors[0].0.clone(),
        pairs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth() -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(0.05, -0.12, 0.03),
            UnitQuaternion::from_euler_angles(0.02, -0.3, 1.2),
        )
    }

    #[test]
    fn kabsch_recovers_an_exact_transform_and_refuses_a_line() {
        let a: Vec<Point3<f64>> = [
            (0.0, 0.0, 1.0),
            (0.5, 0.1, 1.2),
            (-0.3, 0.4, 0.9),
            (0.2, -0.5, 1.5),
        ]
        .iter()
        .map(|&(x, y, z)| Point3::new(x, y, z))
        .collect();
        let b: Vec<Point3<f64>> = a.iter().map(|p| truth() * p).collect();
        let m = kabsch(&a, &b).unwrap();
        // Exact data: only rounding remains.
        assert!((m.to_homogeneous() - truth().to_homogeneous()).norm() < 1e-12);
        let line: Vec<Point3<f64>> = (0..4).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        let moved: Vec<Point3<f64>> = line.iter().map(|p| truth() * p).collect();
        assert!(kabsch(&line, &moved).is_none());
    }

    #[test]
    fn full_poses_fix_what_noisy_centres_leave_loose() {
        // Three positions close together with 5 mm of centre noise: centres alone give a poor
        // rotation; the poses' corners pin it down.
        let marker = |x: f64, y: f64| {
            Isometry3::from_parts(
                Translation3::new(x, y, 1.0),
                UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.1 * x),
            )
        };
        let noise = [
            Vector3::new(0.005, -0.003, 0.002),
            Vector3::new(-0.004, 0.005, -0.001),
            Vector3::new(0.001, -0.002, 0.004),
        ];
        let positions = [marker(0.0, 0.0), marker(0.2, 0.0), marker(0.0, 0.2)];
        let pairs: Vec<(Observed, Observed)> = positions
            .iter()
            .zip(noise)
            .map(|(a, n)| {
                let mut b = truth() * a;
                b.translation.vector += n;
                (Observed::Pose(*a), Observed::Pose(b))
            })
            .collect();
        let centres: Vec<(Observed, Observed)> = pairs
            .iter()
            .map(|(a, b)| (Observed::Centre(a.centre()), Observed::Centre(b.centre())))
            .collect();
        let angle = |f: &RigidFit| f.b_from_a.rotation.angle_to(&truth().rotation).to_degrees();
        let full = fit_transform(&pairs, 0.22).unwrap();
        let loose = fit_transform(&centres, 0.22).unwrap();
        assert!(
            angle(&full) < 0.5 * angle(&loose),
            "{} vs {}",
            angle(&full),
            angle(&loose)
        );
        assert!(full.rotation_residuals_deg.iter().all(|r| r.is_some()));
        assert!(loose.rotation_residuals_deg.iter().all(|r| r.is_none()));
        assert!(fit_transform(&centres[..2], 0.22).is_err());
    }
}

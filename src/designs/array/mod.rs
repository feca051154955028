//! The spatial marker array (the spatial-array paper, §3.1): square markers on a 3D body, each
//! with its pose M_{m_i,g}, so a camera that sees any of them knows where it is.
//!
//! **Frames.** Array/global frame g: origin at the centre of the footprint on the ground, x and y
//! along the footprint's edges, z up; metres in files, mm in drawings and models. Marker frame
//! m_i: origin at the marker's centre, x right, y up as printed, z out of the face (the marker
//! frame of [`crate::model::marker`]). M_{m_i,g} maps g into m_i (X_mi = M_{mi,g} · X_g, the paper's
//! eq. 1); M_{g,mi} = M_{mi,g}⁻¹ has the marker's axes as its columns and its centre as its
//! translation.
//!
//! **Orientation.** A marker at azimuth ψ (about +z, from +x) and tilt t (from the horizontal)
//! faces outward: z_m = (sin t cos ψ, sin t sin ψ, cos t). Its "up" (y_m) climbs the slope
//! towards the array's axis, y_m = (−cos t cos ψ, −cos t sin ψ, sin t), and x_m = y_m × z_m. A
//! level marker (t = 0) has x_m = (cos ψ, sin ψ, 0), y_m = (−sin ψ, cos ψ, 0).
//!
//! **Placement.** A marker without a position is placed automatically: a level one centred on
//! the top (z = height); a tilted one with the upper edge of its plate's underside at the top
//! plate's underside level, 2 mm outside the top plate, running down the slope, centred on its
//! azimuth. Markers are the outer surfaces of their plates (`plate-thickness`, film on a
//! backing). The body is the convex solid bounded by the envelope and every marker's plane moved
//! in by one plate thickness ([`body`]); each plate lies on its face. [`MarkerArray::new`] refuses arrays
//! whose plates leave the envelope, overlap (parry3d intersection tests), do not fit their face,
//! repeat an id, or tilt by 90° or more.

pub mod body;
pub mod make;
pub mod pose_table;
pub mod visibility;

use crate::error::Error;
use crate::model::dictionary::Dictionary;
use crate::model::dictionary::resolve;
use crate::model::marker::Marker;
use crate::model::units::{format_mm, parse_length_mm, parse_size_mm};
use nalgebra::{
    Isometry3, Matrix3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Horizontal gap (mm) between a tilted plate's upper edge and the top plate.
pub const PLACEMENT_GAP_MM: f64 = 2.0;

/// One marker of an array description; field names are the template keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct MarkerSpec {
    /// Dictionary name or file; default: the array's `dict`.
    #[serde(default)]
    pub dict: Option<String>,
    /// Marker id.
    pub id: usize,
    /// Outer edge of the black border, with a unit.
    pub size: String,
    /// Azimuth about the vertical axis (degrees, from +x towards +y). Default 0.
    #[serde(default)]
    pub azimuth: f64,
    /// Tilt from the horizontal (degrees, 0 = level, facing up; < 90). Default 0.
    #[serde(default)]
    pub tilt: f64,
    /// Centre of the marker in g (mm); default: placed automatically.
    #[serde(default)]
    pub position: Option<[f64; 3]>,
}

/// An array description: the keys of a `design = "array"` template (TOML, or JSON) and, with the
/// `cli` feature, the flags of `artuga make array` (the same names, kebab-case; the markers come
/// only from a template). A key left out takes its serde default, which
/// `artuga make array --help` shows (the defaults are the spatial-array paper's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct ArraySpec {
    /// Which design a template describes (`"array"`); ignored here.
    #[serde(default, skip_serializing)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub design: Option<String>,
    /// Footprint of the envelope WxD.
    #[serde(default = "default_footprint")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub footprint: String,
    /// Height of the envelope.
    #[serde(default = "default_height")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub height: String,
    /// Dictionary of the markers that name none (see `artuga dict list`).
    #[serde(default = "crate::designs::default_dict")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub dict: String,
    /// White quiet zone around each marker's border, in cells (retroreflective film).
    #[serde(default = "crate::designs::one")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub quiet_zone: usize,
    /// Thickness of each marker plate: film on a backing sheet.
    #[serde(default = "default_plate")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub plate_thickness: String,
    /// The markers (`[[marker]]` tables of a template). Default: the paper's nine.
    #[serde(default = "paper_markers")]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub marker: Vec<MarkerSpec>,
    /// Formats, comma-separated: svg, pdf, dxf (per-face film and print), stl (models).
    #[serde(default = "default_formats")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub format: crate::output::artifact::FormatList,
    /// PDF page of each face's print: auto (the smallest A-size that holds it; beyond A0, fit), A4, A3, A2, A1, A0,
    /// Letter, WxHmm.
    #[serde(default = "default_page")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub page: String,
    /// Largest entrance angle in degrees at which a marker counts as visible.
    #[serde(default = "default_entrance")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub max_entrance: f64,
    /// Lowest elevation in degrees of the visibility report: it gives the fewest markers seen from
    /// any viewpoint at or above it.
    #[serde(default = "default_min_elevation")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub min_elevation: f64,
}

fn default_min_elevation() -> f64 {
    30.0
}

fn default_formats() -> crate::output::artifact::FormatList {
    crate::output::artifact::FormatList::Text("svg,pdf,dxf,stl".into())
}
fn default_page() -> String {
    "auto".into()
}
fn default_entrance() -> f64 {
    visibility::DEFAULT_MAX_ENTRANCE_DEG
}

fn default_footprint() -> String {
    "500x500mm".into()
}
fn default_height() -> String {
    "126mm".into()
}
fn default_plate() -> String {
    "1mm".into()
}

/// The paper's nine markers: 280 mm level on top (id 0); 90 mm at 60° (ids 1, 3, 5, 7) and
/// 77 mm at 70° (ids 2, 4, 6, 8), azimuths stepping by 45°.
pub fn paper_markers() -> Vec<MarkerSpec> {
    let mut out = vec![MarkerSpec {
        dict: None,
        id: 0,
        size: "280mm".into(),
        azimuth: 0.0,
        tilt: 0.0,
        position: None,
    }];
    for k in 0..8 {
        let (size, tilt) = if k % 2 == 0 {
            ("90mm", 60.0)
        } else {
            ("77mm", 70.0)
        };
        out.push(MarkerSpec {
            dict: None,
            id: k + 1,
            size: size.into(),
            azimuth: 45.0 * k as f64,
            tilt,
            position: None,
        });
    }
    out
}

impl Default for ArraySpec {
    fn default() -> ArraySpec {
        toml::from_str("").expect("every field has a default")
    }
}

/// One placed marker.
#[derive(Debug, Clone)]
pub struct ArrayMarker {
    /// The marker (its side and cells).
    pub marker: Marker,
    /// Name of its face (`top`, `face-045` …).
    pub face: String,
    /// Azimuth (degrees).
    pub azimuth_deg: f64,
    /// Tilt from the horizontal (degrees).
    pub tilt_deg: f64,
    /// M_{g,mi} (metres).
    pub g_from_marker: Isometry3<f64>,
    /// Whether its position was chosen automatically.
    pub placed: bool,
}

impl ArrayMarker {
    /// M_{mi,g} (metres).
    pub fn marker_from_g(&self) -> Isometry3<f64> {
        self.g_from_marker.inverse()
    }

    /// Side of the black border (m).
    pub fn side_m(&self) -> f64 {
        self.marker.side_mm() / 1000.0
    }

    /// The four corners (outer edge of the black border) in g (metres), OpenCV's order.
    pub fn corners_g(&self) -> [Point3<f64>; 4] {
        let h = self.side_m() / 2.0;
        [(-h, h), (h, h), (h, -h), (-h, -h)]
            .map(|(x, y)| self.g_from_marker.transform_point(&Point3::new(x, y, 0.0)))
    }

    /// The plate's four corners (marker plus quiet zone) in g (metres), same order.
    pub fn plate_corners_g(&self) -> [Point3<f64>; 4] {
        let h = self.marker.extent_mm() / 2000.0;
        [(-h, h), (h, h), (h, -h), (-h, -h)]
            .map(|(x, y)| self.g_from_marker.transform_point(&Point3::new(x, y, 0.0)))
    }

    /// The outward normal in g.
    pub fn normal(&self) -> Vector3<f64> {
        self.g_from_marker.rotation * Vector3::z()
    }

    /// The centre in g (metres).
    pub fn centre(&self) -> Point3<f64> {
        Point3::from(self.g_from_marker.translation.vector)
    }
}

/// M_{c,g} of a camera at `position` (g, metres) looking at `target`, image x horizontal and
/// y pointing down (OpenCV's camera frame); straight-down views take image y along −y of g.
pub fn look_at(position: &Point3<f64>, target: &Point3<f64>) -> Isometry3<f64> {
    let z = (target - position).normalize();
    let side = z.cross(&Vector3::z());
    let x = if side.norm() > 1e-9 {
        side.normalize()
    } else {
        Vector3::x()
    };
    let y = z.cross(&x);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        Translation3::from(position.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    )
    .inverse()
}

/// The rotation of a marker frame in g for an azimuth and tilt (radians).
pub fn marker_rotation(azimuth: f64, tilt: f64) -> UnitQuaternion<f64> {
    let (sp, cp) = azimuth.sin_cos();
    let (st, ct) = tilt.sin_cos();
    let (x, y, z) = if tilt.abs() < 1e-12 {
        (
            Vector3::new(cp, sp, 0.0),
            Vector3::new(-sp, cp, 0.0),
            Vector3::z(),
        )
    } else {
        let z = Vector3::new(st * cp, st * sp, ct);
        let y = Vector3::new(-ct * cp, -ct * sp, st);
        (y.cross(&z), y, z)
    };
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[x, y, z],
    )))
}

/// A placed, validated array.
#[derive(Debug, Clone)]
pub struct MarkerArray {
    /// Footprint (mm).
    pub footprint_mm: (f64, f64),
    /// Height (mm).
    pub height_mm: f64,
    /// Plate thickness (mm).
    pub plate_thickness_mm: f64,
    /// The markers, in the description's order.
    pub markers: Vec<ArrayMarker>,
}

fn marker_field(index: usize, id: usize, field: &str) -> String {
    format!("marker[{index}] (id {id}).{field}")
}

impl MarkerArray {
    /// Places and validates the markers of `spec` (see the module doc).
    pub fn new(spec: &ArraySpec) -> Result<MarkerArray, Error> {
        let footprint_mm = parse_size_mm("footprint", &spec.footprint)?;
        let height_mm = parse_length_mm("height", &spec.height)?;
        let plate_thickness_mm = parse_length_mm("plate-thickness", &spec.plate_thickness)?;
        if spec.marker.is_empty() {
            return Err(Error::invalid(
                "marker",
                "the array has no markers; add [[marker]] entries",
            ));
        }
        if spec.marker.len() > 1000 {
            return Err(Error::invalid(
                "marker",
                format!("{} markers; allowed at most 1000", spec.marker.len()),
            ));
        }
        let default_dict = resolve(&spec.dict)?;
        let mut built: Vec<(Marker, &MarkerSpec, Arc<Dictionary>)> = Vec::new();
        for (i, m) in spec.marker.iter().enumerate() {
            let dictionary = match &m.dict {
                Some(d) => resolve(d)?,
                None => default_dict.clone(),
            };
            let side = parse_length_mm(&marker_field(i, m.id, "size"), &m.size)?;
            if !(m.tilt.is_finite() && (0.0..90.0).contains(&m.tilt)) {
                return Err(Error::invalid(
                    marker_field(i, m.id, "tilt"),
                    format!(
                        "{}° is out of range; allowed 0 ≤ tilt < 90° (from the horizontal)",
                        m.tilt
                    ),
                ));
            }
            if !m.azimuth.is_finite() {
                return Err(Error::invalid(
                    marker_field(i, m.id, "azimuth"),
                    "must be a finite angle in degrees",
                ));
            }
            if let Some(p) = m.position
                && p.iter().any(|v| !v.is_finite())
            {
                return Err(Error::invalid(
                    marker_field(i, m.id, "position"),
                    "must be three finite numbers (mm)",
                ));
            }
            let marker = Marker::new(dictionary.clone(), m.id, side, 1, spec.quiet_zone)
                .map_err(|e| Error::invalid(marker_field(i, m.id, "id"), e.to_string()))?;
            for (j, (other, other_spec, other_dict)) in built.iter().enumerate() {
                if other.id() == m.id && other_dict.name() == dictionary.name() {
                    return Err(Error::invalid(
                        marker_field(i, m.id, "id"),
                        format!(
                            "id {} of {} is also marker[{j}] (id {}); ids must be unique",
                            m.id,
                            dictionary.name(),
                            other_spec.id
                        ),
                    ));
                }
            }
            built.push((marker, m, dictionary));
        }
        // The top plate: the level marker placed automatically (at most one).
        let auto_level: Vec<usize> = (0..built.len())
            .filter(|&i| built[i].1.tilt == 0.0 && built[i].1.position.is_none())
            .collect();
        if auto_level.len() > 1 {
            let i = auto_level[1];
            return Err(Error::invalid(
                marker_field(i, built[i].1.id, "position"),
                "only one level marker can be placed automatically (on top); give the others a position",
            ));
        }
        let top_half = auto_level.first().map(|&i| built[i].0.extent_mm() / 2.0);
        let mut markers = Vec::new();
        for (marker, m, _) in &built {
            let (psi, t) = (m.azimuth.to_radians(), m.tilt.to_radians());
            let rotation = marker_rotation(psi, t);
            let extent = marker.extent_mm();
            let centre_mm = match m.position {
                Some(p) => Vector3::new(p[0], p[1], p[2]),
                None if m.tilt == 0.0 => Vector3::new(0.0, 0.0, height_mm),
                None => {
                    // The plate's underside starts at the top plate's underside level, a gap
                    // outside the top plate's support in direction ψ, and runs down the slope;
                    // the marker is the plate's outer face, one thickness out along the normal.
                    let support = top_half.map_or(0.0, |h| h * (psi.cos().abs() + psi.sin().abs()));
                    let (st, ct) = t.sin_cos();
                    let u = Vector3::new(psi.cos(), psi.sin(), 0.0);
                    let edge = u * (support + PLACEMENT_GAP_MM)
                        + Vector3::new(0.0, 0.0, height_mm - plate_thickness_mm);
                    let down = u * ct - Vector3::z() * st;
                    let normal = u * st + Vector3::z() * ct;
                    edge + down * (extent / 2.0) + normal * plate_thickness_mm
                }
            };
            let face = if m.tilt == 0.0 {
                "top".to_string()
            } else {
                format!("face-{:03}", (m.azimuth.rem_euclid(360.0)).round() as i64)
            };
            markers.push(ArrayMarker {
                marker: marker.clone(),
                face,
                azimuth_deg: m.azimuth,
                tilt_deg: m.tilt,
                g_from_marker: Isometry3::from_parts(
                    Translation3::from(centre_mm / 1000.0),
                    rotation,
                ),
                placed: m.position.is_none(),
            });
        }
        let array = MarkerArray {
            footprint_mm,
            height_mm,
            plate_thickness_mm,
            markers,
        };
        array.validate()?;
        Ok(array)
    }

    fn validate(&self) -> Result<(), Error> {
        let (w, d) = self.footprint_mm;
        let eps = 1e-6;
        for (i, m) in self.markers.iter().enumerate() {
            let id = m.marker.id();
            for c in m.plate_corners_g() {
                let (x, y, z) = (c.x * 1000.0, c.y * 1000.0, c.z * 1000.0);
                if x.abs() > w / 2.0 + eps
                    || y.abs() > d / 2.0 + eps
                    || z < -eps
                    || z > self.height_mm + eps
                {
                    return Err(Error::invalid(
                        marker_field(i, id, "position"),
                        format!(
                            "the plate's corner ({}, {}, {}) mm is outside the {} x {} x {} mm envelope",
                            format_mm(x),
                            format_mm(y),
                            format_mm(z),
                            format_mm(w),
                            format_mm(d),
                            format_mm(self.height_mm)
                        ),
                    ));
                }
            }
        }
        // Plates (as thin boxes on their faces) must not overlap.
        use parry3d::query::intersection_test;
        let boxes = body::plate_boxes(self);
        for i in 0..boxes.len() {
            for j in i + 1..boxes.len() {
                let hit = intersection_test(&boxes[i].0, &boxes[i].1, &boxes[j].0, &boxes[j].1)
                    .unwrap_or(true);
                if hit {
                    let (a, b) = (&self.markers[i], &self.markers[j]);
                    return Err(Error::invalid(
                        marker_field(j, b.marker.id(), "position"),
                        format!(
                            "the plate overlaps marker[{i}] (id {})'s plate; move one of them",
                            a.marker.id()
                        ),
                    ));
                }
            }
        }
        // No plate may cut into another marker's support.
        let identity = parry3d::math::Isometry::identity();
        for support in body::supports(self) {
            let points = body::parry_points_m(&support.mesh);
            let Some(shape) = parry3d::shape::ConvexPolyhedron::from_convex_hull(&points) else {
                return Err(Error::invalid(
                    "marker",
                    format!("the support '{}' is degenerate", support.name),
                ));
            };
            for (i, (pose, plate)) in boxes.iter().enumerate() {
                if support.carries == Some(i) {
                    continue;
                }
                if intersection_test(pose, plate, &identity, &shape).unwrap_or(true) {
                    let m = &self.markers[i];
                    return Err(Error::invalid(
                        marker_field(i, m.marker.id(), "position"),
                        format!(
                            "the plate cuts into the support of the '{}' face; move it outward or make it smaller",
                            support.name
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The 4×4 matrix of an isometry.
    pub fn matrix(m: &Isometry3<f64>) -> Matrix4<f64> {
        m.to_homogeneous()
    }

    /// The markers as render targets seen from M_{c,g} (camera from array), each with the
    /// brightness `gain(marker, M_{c,mi})` (1 for a plain print; a retroreflector's return).
    pub fn placed<'a>(
        &'a self,
        c_from_g: &Isometry3<f64>,
        gain: &dyn Fn(&ArrayMarker, &Isometry3<f64>) -> f64,
    ) -> Vec<crate::model::target::Placed<'a>> {
        self.markers
            .iter()
            .map(|m| {
                let pose = c_from_g * m.g_from_marker;
                crate::model::target::Placed {
                    target: &m.marker,
                    pose: crate::model::camera::CameraFromTarget(pose),
                    gain: gain(m, &pose),
                }
            })
            .collect()
    }

    /// The marker with `id` (of any dictionary), if any.
    pub fn by_id(&self, id: usize) -> Option<&ArrayMarker> {
        self.markers.iter().find(|m| m.marker.id() == id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_right_handed_and_face_outward() {
        for (psi, t) in [(0.0f64, 0.0f64), (45.0, 60.0), (90.0, 70.0), (315.0, 30.0)] {
            let r = marker_rotation(psi.to_radians(), t.to_radians());
            let m = r.to_rotation_matrix();
            assert!((m.matrix().determinant() - 1.0).abs() < 1e-12);
            let z = r * Vector3::z();
            assert!((z.z - t.to_radians().cos()).abs() < 1e-12);
            if t > 0.0 {
                // Outward: the horizontal part of the normal points along the azimuth.
                let h = Vector3::new(psi.to_radians().cos(), psi.to_radians().sin(), 0.0);
                assert!(z.dot(&h) > 0.0);
                // Up the slope: y_m has a positive z component.
                assert!((r * Vector3::y()).z > 0.0);
            }
        }
    }

    #[test]
    fn the_papers_array_is_placed_inside_its_envelope() {
        let a = MarkerArray::new(&ArraySpec::default()).unwrap();
        assert_eq!(a.markers.len(), 9);
        for m in &a.markers {
            let g = m.g_from_marker;
            let back = m.marker_from_g() * g;
            assert!((back.to_homogeneous() - Matrix4::identity()).norm() < 1e-12);
        }
    }

    #[test]
    fn bad_arrays_name_the_marker_and_field() {
        let e = |toml_text: &str| {
            let spec: ArraySpec = toml::from_str(toml_text).unwrap();
            MarkerArray::new(&spec).unwrap_err().to_string()
        };
        let t = e("[[marker]]\nid = 1\nsize = \"90mm\"\ntilt = 90\n");
        assert!(t.starts_with("marker[0] (id 1).tilt:"), "{t}");
        let t = e(
            "[[marker]]\nid = 1\nsize = \"90mm\"\n[[marker]]\nid = 1\nsize = \"50mm\"\nposition = [0, 0, 50]\n",
        );
        assert!(
            t.starts_with("marker[1] (id 1).id:") && t.contains("unique"),
            "{t}"
        );
        let t = e("[[marker]]\nid = 1\nsize = \"90mm\"\nposition = [400, 0, 50]\n");
        assert!(
            t.starts_with("marker[0] (id 1).position:") && t.contains("envelope"),
            "{t}"
        );
        let t = e("dict = \"nope\"\n");
        assert!(t.contains("unknown dictionary"), "{t}");
        let t = e(
            "[[marker]]\nid = 1\nsize = \"90mm\"\ntilt = 60\nposition = [150, 0, 60]\n[[marker]]\nid = 2\nsize = \"90mm\"\ntilt = 60\nposition = [150, 0, 60]\n",
        );
        assert!(t.contains("overlaps") || t.contains("does not fit"), "{t}");
    }
}

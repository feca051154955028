//! Which markers a camera sees from where: viewpoints over the hemisphere around the array
//! (distance r from the origin of g, elevation β above the ground plane, azimuth ψ from +x), a
//! marker counting when it faces the camera (entrance angle between its normal and the line to
//! the camera below a limit, default 75°) and the rays from the camera to its four corners hit
//! neither the body nor another plate first (parry3d ray casts).

use super::{MarkerArray, body};
use crate::model::geometry::{Point, Region};
use crate::output::drawing::{Drawing, Item, Role, Tone};
use nalgebra::{Point3, Vector3};
use parry3d::query::{Ray, RayCast};

/// Default largest entrance angle (degrees) at which a marker still counts as visible.
pub const DEFAULT_MAX_ENTRANCE_DEG: f64 = 75.0;

/// The scene the rays are cast against (metres, f32 as parry3d computes).
pub struct Occluders {
    body: parry3d::shape::TriMesh,
    plates: Vec<(parry3d::math::Isometry<f32>, parry3d::shape::Cuboid)>,
}

impl Occluders {
    /// The body and the plates of `array`.
    pub fn new(array: &MarkerArray) -> Option<Occluders> {
        let mesh = body::body_mesh(array);
        let body =
            parry3d::shape::TriMesh::new(body::parry_points_m(&mesh), mesh.triangles).ok()?;
        let plates = body::plate_boxes(array);
        Some(Occluders { body, plates })
    }

    /// Whether the segment from `from` to `to` (metres) is blocked before `to`.
    fn blocked(&self, from: &Point3<f64>, to: &Point3<f64>) -> bool {
        let d = to - from;
        let length = d.norm();
        let ray = Ray::new(from.cast::<f32>(), (d / length).cast::<f32>());
        // Stop just short of the corner (which lies on its own plate's surface).
        let max = (length - 1e-4) as f32;
        let identity = parry3d::math::Isometry::identity();
        self.body.intersects_ray(&identity, &ray, max)
            || self
                .plates
                .iter()
                .any(|(pose, plate)| plate.intersects_ray(pose, &ray, max))
    }
}

/// The camera position (metres in g) for a viewpoint (r metres, β and ψ in degrees).
pub fn viewpoint(r: f64, elevation_deg: f64, azimuth_deg: f64) -> Point3<f64> {
    let (b, p) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    Point3::new(r * b.cos() * p.cos(), r * b.cos() * p.sin(), r * b.sin())
}

/// The indices of the markers visible from `camera` (metres in g).
pub fn visible_from(
    array: &MarkerArray,
    occluders: &Occluders,
    camera: &Point3<f64>,
    max_entrance_deg: f64,
) -> Vec<usize> {
    let limit = max_entrance_deg.to_radians().cos();
    array
        .markers
        .iter()
        .enumerate()
        .filter(|(_, m)| {
            let to_camera: Vector3<f64> = camera - m.centre();
            if to_camera.normalize().dot(&m.normal()) <= limit {
                return false;
            }
            m.corners_g().iter().all(|c| !occluders.blocked(camera, c))
        })
        .map(|(i, _)| i)
        .collect()
}

/// Visible-marker counts over a grid of viewpoints.
#[derive(Debug, Clone, PartialEq)]
pub struct VisibilityMap {
    /// Distances (m).
    pub distances_m: Vec<f64>,
    /// Elevations (degrees).
    pub elevations_deg: Vec<f64>,
    /// Azimuths (degrees).
    pub azimuths_deg: Vec<f64>,
    /// `counts[r][β][ψ]`.
    pub counts: Vec<Vec<Vec<usize>>>,
    /// Per marker, the number of viewpoints that see it.
    pub seen_by: Vec<usize>,
    /// The entrance-angle limit used (degrees).
    pub max_entrance_deg: f64,
}

impl VisibilityMap {
    /// The fewest markers seen from any viewpoint at or above `elevation_deg`.
    pub fn minimum_above(&self, elevation_deg: f64) -> Option<usize> {
        let mut out: Option<usize> = None;
        for by_r in &self.counts {
            for (b, row) in by_r.iter().enumerate() {
                if self.elevations_deg[b] >= elevation_deg {
                    for &c in row {
                        out = Some(out.map_or(c, |m| m.min(c)));
                    }
                }
            }
        }
        out
    }
}

/// Counts the visible markers at every (r, β, ψ) of the grid.
pub fn analyse(
    array: &MarkerArray,
    distances_m: &[f64],
    elevations_deg: &[f64],
    azimuths_deg: &[f64],
    max_entrance_deg: f64,
) -> Option<VisibilityMap> {
    let occluders = Occluders::new(array)?;
    let mut seen_by = vec![0; array.markers.len()];
    let counts = distances_m
        .iter()
        .map(|&r| {
            elevations_deg
                .iter()
                .map(|&b| {
                    azimuths_deg
                        .iter()
                        .map(|&p| {
                            let v = visible_from(
                                array,
                                &occluders,
                                &viewpoint(r, b, p),
                                max_entrance_deg,
                            );
                            for &i in &v {
                                seen_by[i] += 1;
                            }
                            v.len()
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    Some(VisibilityMap {
        distances_m: distances_m.to_vec(),
        elevations_deg: elevations_deg.to_vec(),
        azimuths_deg: azimuths_deg.to_vec(),
        counts,
        seen_by,
        max_entrance_deg,
    })
}

/// The plot: per distance, a heat map of the count over elevation (rows, top = highest) and
/// azimuth (columns), each cell labelled with its count (mm drawing for the SVG writer).
pub fn plot(map: &VisibilityMap) -> Drawing {
    let cell = 6.0;
    let (nb, np) = (map.elevations_deg.len(), map.azimuths_deg.len());
    let panel_w = np as f64 * cell + 20.0;
    let panel_h = nb as f64 * cell + 16.0;
    let w = 10.0 + map.distances_m.len() as f64 * panel_w;
    let h = panel_h + 24.0;
    let mut d = Drawing::new(w, h, "visible markers over elevation and azimuth");
    d.description = format!(
        "Number of markers facing the camera (entrance angle < {}°) with all four corners unoccluded; rows: elevation, columns: azimuth.",
        map.max_entrance_deg
    );
    let max = map
        .counts
        .iter()
        .flatten()
        .flatten()
        .copied()
        .max()
        .unwrap_or(1)
        .max(1);
    let mut items = Vec::new();
    let mut labels = Vec::new();
    for (ri, r) in map.distances_m.iter().enumerate() {
        let x0 = 14.0 + ri as f64 * panel_w;
        let y0 = 12.0;
        labels.push(Item::Text {
            at: Point::new(x0, h - 6.0),
            size_mm: 3.0,
            text: format!("r = {r} m"),
        });
        for (bi, b) in map.elevations_deg.iter().enumerate() {
            let y = y0 + bi as f64 * cell;
            if ri == 0 {
                labels.push(Item::Text {
                    at: Point::new(1.0, y + 2.0),
                    size_mm: 2.0,
                    text: format!("{b}"),
                });
            }
            for (pi, _) in map.azimuths_deg.iter().enumerate() {
                let c = map.counts[ri][bi][pi];
                let level = (255.0 * (1.0 - c as f64 / max as f64)).round() as u8;
                items.push(Item::Region {
                    region: Region::rectangle(x0 + pi as f64 * cell, y, cell, cell),
                    fill: Tone::Grey(level),
                });
                labels.push(Item::Text {
                    at: Point::new(x0 + pi as f64 * cell + 1.5, y + 1.8),
                    size_mm: 2.2,
                    text: c.to_string(),
                });
            }
        }
        for (pi, p) in map.azimuths_deg.iter().enumerate() {
            if pi % 3 == 0 {
                labels.push(Item::Text {
                    at: Point::new(x0 + pi as f64 * cell, 6.0),
                    size_mm: 2.0,
                    text: format!("{p}"),
                });
            }
        }
    }
    d.layer("counts", Role::Print).items = items;
    d.layer("labels", Role::Label).items = labels;
    d
}

//! The array's solids (mm): the support body and the marker plates.
//!
//! The body is a set of convex supports, each a closed shell from parry3d's convex hull: a
//! central block under the level (top) marker's plate, and one wedge per tilted marker — the
//! hull of its plate's underside, the underside's footprint on the ground, and the underside's
//! upper edge carried inward under the top (so the wedge runs into the central block). Each
//! plate (the marker's extent — marker plus quiet zone — by the plate thickness) lies on its
//! support's inclined (or top) face. The supports overlap where they join; `body.stl` holds
//! them as separate closed shells, which slicers merge (a single boolean-union manifold needs a
//! mesh-CSG step the crate does not have).

use super::MarkerArray;
use crate::output::solid::Mesh;
use nalgebra::{Point3, Vector3};

/// One convex support of the body: its hull vertices (mm) and triangles.
#[derive(Debug, Clone)]
pub struct Support {
    /// `centre` or the marker's face name.
    pub name: String,
    /// Index of the marker it carries.
    pub carries: Option<usize>,
    /// The closed hull (mm).
    pub mesh: Mesh,
}

fn hull(points: &[Point3<f64>]) -> Mesh {
    let p: Vec<parry3d::math::Point<f32>> = points
        .iter()
        .map(|p| parry3d::math::Point::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    match parry3d::transformation::try_convex_hull(&p) {
        Ok((v, t)) => Mesh {
            vertices: v
                .iter()
                .map(|p| Point3::new(f64::from(p.x), f64::from(p.y), f64::from(p.z)))
                .collect(),
            triangles: t,
        },
        Err(_) => Mesh::new(),
    }
}

/// How far (mm) a wedge's inner end lies below the top plate's underside, so that the two
/// never touch.
const WEDGE_DROP_MM: f64 = 0.5;

/// The supports of `array` (mm).
pub fn supports(array: &MarkerArray) -> Vec<Support> {
    let t = array.plate_thickness_mm;
    let mut out = Vec::new();
    let to_mm = |p: Point3<f64>| Point3::from(p.coords * 1000.0);
    for (i, m) in array.markers.iter().enumerate() {
        let n = m.normal();
        let under: Vec<Point3<f64>> = m
            .plate_corners_g()
            .iter()
            .map(|p| to_mm(*p) - n * t)
            .collect();
        let mut points = under.clone();
        if m.tilt_deg == 0.0 {
            // A block from the ground up to the plate's underside.
            points.extend(under.iter().map(|p| Point3::new(p.x, p.y, 0.0)));
            out.push(Support {
                name: "centre".into(),
                carries: Some(i),
                mesh: hull(&points),
            });
            continue;
        }
        let u = Vector3::new(n.x, n.y, 0.0).normalize();
        let extent = m.marker.extent_mm();
        points.extend(under.iter().map(|p| Point3::new(p.x, p.y, 0.0)));
        // The upper edge (the two highest underside corners) carried inward under the top.
        let mut by_height = under.clone();
        by_height.sort_by(|a, b| b.z.total_cmp(&a.z));
        for p in &by_height[..2] {
            let inner = p - u * (extent + 20.0) - Vector3::z() * WEDGE_DROP_MM;
            points.push(inner);
            points.push(Point3::new(inner.x, inner.y, 0.0));
        }
        out.push(Support {
            name: m.face.clone(),
            carries: Some(i),
            mesh: hull(&points),
        });
    }
    out
}

/// A mesh's vertices (mm) as parry3d points in metres (f32, as parry3d computes).
pub fn parry_points_m(mesh: &Mesh) -> Vec<parry3d::math::Point<f32>> {
    mesh.vertices
        .iter()
        .map(|p| {
            parry3d::math::Point::new(
                (p.x / 1000.0) as f32,
                (p.y / 1000.0) as f32,
                (p.z / 1000.0) as f32,
            )
        })
        .collect()
}

/// Every marker's plate as a parry3d box (metres) lying on its face: pose and shape.
pub fn plate_boxes(
    array: &MarkerArray,
) -> Vec<(parry3d::math::Isometry<f32>, parry3d::shape::Cuboid)> {
    let t = array.plate_thickness_mm / 1000.0;
    array
        .markers
        .iter()
        .map(|m| {
            let h = (m.marker.extent_mm() / 2000.0) as f32;
            let pose = m.g_from_marker * nalgebra::Isometry3::translation(0.0, 0.0, -t / 2.0);
            (
                pose.cast::<f32>(),
                parry3d::shape::Cuboid::new(parry3d::math::Vector::new(h, h, (t / 2.0) as f32)),
            )
        })
        .collect()
}

/// The body as one mesh of closed shells (mm).
pub fn body_mesh(array: &MarkerArray) -> Mesh {
    let mut mesh = Mesh::new();
    for s in supports(array) {
        mesh.append(&s.mesh);
    }
    mesh
}

/// The plate of marker `index` as a closed box mesh (mm) on its face.
pub fn plate_mesh(array: &MarkerArray, index: usize) -> Mesh {
    let m = &array.markers[index];
    let h = m.marker.extent_mm() / 2.0;
    let t = array.plate_thickness_mm;
    let corner = |x: f64, y: f64, z: f64| {
        let p = m
            .g_from_marker
            .transform_point(&Point3::new(x / 1000.0, y / 1000.0, z / 1000.0));
        Point3::new(p.x * 1000.0, p.y * 1000.0, p.z * 1000.0)
    };
    // The 8 corners: bottom (z = −t) then top (z = 0), counter-clockwise seen from +z.
    let vertices = vec![
        corner(-h, -h, -t),
        corner(h, -h, -t),
        corner(h, h, -t),
        corner(-h, h, -t),
        corner(-h, -h, 0.0),
        corner(h, -h, 0.0),
        corner(h, h, 0.0),
        corner(-h, h, 0.0),
    ];
    let triangles = vec![
        [0, 2, 1],
        [0, 3, 2],
        [4, 5, 6],
        [4, 6, 7],
        [0, 1, 5],
        [0, 5, 4],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 0, 4],
        [3, 4, 7],
    ];
    Mesh {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::designs::array::ArraySpec;

    #[test]
    fn the_body_is_watertight_and_inside_the_envelope() {
        let a = MarkerArray::new(&ArraySpec::default()).unwrap();
        for s in supports(&a) {
            assert!(s.mesh.is_closed_manifold(), "{}", s.name);
            assert!(s.mesh.volume() > 0.0, "{}", s.name);
        }
        let body = body_mesh(&a);
        assert!(body.is_closed_manifold());
        for p in &body.vertices {
            assert!(p.x.abs() <= 250.0 + 1e-3 && p.y.abs() <= 250.0 + 1e-3);
            assert!(p.z >= -1e-3 && p.z <= 126.0 + 1e-3);
        }
        for i in 0..a.markers.len() {
            let plate = plate_mesh(&a, i);
            assert!(plate.is_closed_manifold(), "plate {i}");
            assert!((plate.volume() - a.markers[i].marker.extent_mm().powi(2) * 1.0).abs() < 1e-6);
        }
    }
}

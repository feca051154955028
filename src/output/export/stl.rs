//! Binary STL writer (`stl_io`) for a [`Mesh`].
//!
//! Layout: an 80-byte header that does **not** start with `solid` (readers that see `solid`
//! try to parse ASCII STL), here `artuga binary STL, mm: <name>` padded with spaces; a
//! little-endian `u32` triangle count; then per triangle 50 bytes: the unit normal computed
//! from the vertices (right-hand rule, so outward for our counter-clockwise-from-outside
//! meshes), the three vertices as `f32`, and a `u16` attribute of 0. STL has no unit field:
//! coordinates are millimetres, which every slicer assumes. The output is a pure function of
//! the mesh and name, so it is byte-identical across runs.

use crate::output::solid::Mesh;
use stl_io::{Normal, Triangle, Vertex};

/// Length of the binary STL header.
const HEADER_LEN: usize = 80;

/// The 80-byte header: `artuga binary STL, mm: <name>`, non-ASCII and control characters as
/// `?`, cut to 80 bytes and padded with spaces.
fn header(name: &str) -> [u8; HEADER_LEN] {
    let mut bytes = [b' '; HEADER_LEN];
    let text = format!("artuga binary STL, mm: {name}");
    let printable = text.chars().map(|c| {
        if c.is_ascii_graphic() || c == ' ' {
            c as u8
        } else {
            b'?'
        }
    });
    for (slot, b) in bytes.iter_mut().zip(printable) {
        *slot = b;
    }
    bytes
}

/// Serialises `mesh` as binary STL; `name` goes into the header (see the module doc).
///
/// Triangles with an out-of-range vertex index are left out; a degenerate triangle gets a zero
/// normal.
///
/// ```
/// let stl = artuga::output::export::stl::to_stl(&artuga::output::solid::cuboid(0.0, 0.0, 0.0, 1.0, 1.0, 1.0), "cube");
/// assert_eq!(stl.len(), 80 + 4 + 12 * 50);
/// assert!(!stl.starts_with(b"solid"));
/// ```
pub fn to_stl(mesh: &Mesh, name: &str) -> Vec<u8> {
    let vertex = |p: nalgebra::Point3<f64>| Vertex::new([p.x as f32, p.y as f32, p.z as f32]);
    let triangles: Vec<Triangle> = mesh
        .triangles
        .iter()
        .filter_map(|t| mesh.corners(t))
        .map(|[a, b, c]| {
            let n = (b - a).cross(&(c - a));
            let length = n.norm();
            let unit = if length > 0.0 && length.is_finite() {
                n / length
            } else {
                nalgebra::Vector3::zeros()
            };
            Triangle {
                normal: Normal::new([unit.x as f32, unit.y as f32, unit.z as f32]),
                vertices: [vertex(a), vertex(b), vertex(c)],
            }
        })
        .collect();
    let mut bytes = Vec::with_capacity(HEADER_LEN + 4 + 50 * triangles.len());
    // Writing into a Vec cannot fail; stl_io writes a zero header, replaced below.
    let written = stl_io::write_stl(&mut bytes, triangles.iter());
    debug_assert!(written.is_ok(), "writing into memory cannot fail");
    if bytes.len() >= HEADER_LEN {
        bytes[..HEADER_LEN].copy_from_slice(&header(name));
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::solid::{Mesh, cuboid};
    use nalgebra::Point3;

    /// Reads an STL back with stl_io into our mesh type (vertices merged by position).
    fn read_back(bytes: &[u8]) -> Mesh {
        let indexed =
            stl_io::read_stl(&mut std::io::Cursor::new(bytes)).expect("stl_io reads our STL");
        Mesh {
            vertices: indexed
                .vertices
                .iter()
                .map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64))
                .collect(),
            triangles: indexed
                .faces
                .iter()
                .map(|f| f.vertices.map(|i| i as u32))
                .collect(),
        }
    }

    #[test]
    fn a_cube_reads_back_closed_with_its_volume_and_normals() {
        let cube = cuboid(0.0, 0.0, 0.0, 10.0, 10.0, 10.0);
        let bytes = to_stl(&cube, "cube");
        assert_eq!(bytes.len(), 80 + 4 + 50 * cube.triangles.len());
        assert!(!bytes.starts_with(b"solid"));
        assert!(bytes.starts_with(b"artuga binary STL, mm: cube   "));
        assert_eq!(
            u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]),
            12
        );
        let indexed = stl_io::read_stl(&mut std::io::Cursor::new(&bytes)).expect("reads");
        assert_eq!(indexed.faces.len(), 12);
        indexed.validate().expect("stl_io finds the mesh valid");
        for face in &indexed.faces {
            let n = face.normal.0;
            let length = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((length - 1.0).abs() < 1e-6, "unit normal {n:?}");
        }
        let back = read_back(&bytes);
        assert!(back.is_closed_manifold());
        assert!((back.volume() - 1000.0).abs() < 1e-9, "{}", back.volume());
    }

    #[test]
    fn the_same_mesh_gives_the_same_bytes() {
        let mesh = crate::output::solid::extrude(
            &crate::model::geometry::Region::rectangle(0.0, 0.0, 100.0, 60.0),
            0.0,
            6.0,
        );
        assert_eq!(to_stl(&mesh, "plate"), to_stl(&mesh.clone(), "plate"));
    }

    #[test]
    fn long_or_odd_names_fit_the_header() {
        let bytes = to_stl(&Mesh::new(), &format!("é\n{}", "x".repeat(200)));
        assert_eq!(bytes.len(), 84);
        assert!(
            bytes[..80]
                .iter()
                .all(|b| b.is_ascii_graphic() || *b == b' ')
        );
        assert_eq!(&bytes[80..84], &[0, 0, 0, 0]);
    }

    #[test]
    fn broken_triangles_never_panic() {
        let mesh = Mesh {
            vertices: vec![Point3::origin(); 3],
            triangles: vec![[0, 1, 2], [0, 1, 7]],
        };
        let bytes = to_stl(&mesh, "broken");
        assert_eq!(bytes.len(), 84 + 50);
        assert!(bytes[84..96].iter().all(|&b| b == 0), "zero normal");
    }
}

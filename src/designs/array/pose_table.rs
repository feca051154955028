//! The array's pose table in the formats its users load: `array.json` (ours, read by
//! `artuga track`), `array.csv`, `array.yaml`, the ArUco library's MarkerMap YAML and an OpenCV
//! `cv::aruco::Board` description — and the reader of our JSON and of MarkerMap files.

use super::MarkerArray;
use crate::error::Error;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion};

/// The frames and units line every pose-table file states.
pub const FRAMES: &str = "g: array frame, origin at the footprint centre on the ground, x/y along the footprint edges, z up; m_i: marker frame, origin at the marker centre, x right, y up as printed, z out of the face; X_mi = M_mi_g X_g; metres; corners top-left, top-right, bottom-right, bottom-left (OpenCV's order)";

fn rows(m: &Isometry3<f64>) -> Vec<Vec<f64>> {
    let h = m.to_homogeneous();
    (0..4)
        .map(|r| (0..4).map(|c| h[(r, c)]).collect())
        .collect()
}

/// `array.json`.
pub fn to_json(array: &MarkerArray) -> Vec<u8> {
    let markers: Vec<serde_json::Value> = array
        .markers
        .iter()
        .map(|m| {
            let c = m.centre();
            serde_json::json!({
                "id": m.marker.id(),
                "dictionary": m.marker.dictionary().name(),
                "side_m": m.side_m(),
                "face": m.face,
                "azimuth_deg": m.azimuth_deg,
                "tilt_deg": m.tilt_deg,
                "position_m": [c.x, c.y, c.z],
                "placed_automatically": m.placed,
                "M_mi_g": rows(&m.marker_from_g()),
                "M_g_mi": rows(&m.g_from_marker),
                "corners_g_m": m.corners_g().iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
            })
        })
        .collect();
    let value = serde_json::json!({
        "design": "spatial marker array",
        "frames": FRAMES,
        "envelope_m": [array.footprint_mm.0 / 1000.0, array.footprint_mm.1 / 1000.0, array.height_mm / 1000.0],
        "markers": markers,
    });
    let mut bytes = serde_json::to_vec_pretty(&value).expect("JSON");
    bytes.push(b'\n');
    bytes
}

/// `array.csv`: one row per marker, M_mi_g row-major and the corners in g.
pub fn to_csv(array: &MarkerArray) -> Vec<u8> {
    let mut s = format!("# {FRAMES}\n");
    let mut header = vec![
        "id".to_string(),
        "dictionary".into(),
        "side_m".into(),
        "face".into(),
    ];
    for r in 0..4 {
        for c in 0..4 {
            header.push(format!("M_mi_g_{r}{c}"));
        }
    }
    for k in 0..4 {
        for a in ["x", "y", "z"] {
            header.push(format!("corner{k}_{a}_m"));
        }
    }
    s.push_str(&header.join(","));
    s.push('\n');
    for m in &array.markers {
        let mut row = vec![
            m.marker.id().to_string(),
            m.marker.dictionary().name().to_string(),
            format!("{}", m.side_m()),
            m.face.clone(),
        ];
        row.extend(
            rows(&m.marker_from_g())
                .into_iter()
                .flatten()
                .map(|v| format!("{v}")),
        );
        row.extend(
            m.corners_g()
                .iter()
                .flat_map(|p| [p.x, p.y, p.z])
                .map(|v| format!("{v}")),
        );
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s.into_bytes()
}

fn yaml_matrix(name: &str, rows: usize, cols: usize, values: &[f64]) -> String {
    let data: Vec<String> = values.iter().map(|v| format!("{v}")).collect();
    format!(
        "{name}: !!opencv-matrix\n      rows: {rows}\n      cols: {cols}\n      dt: d\n      data: [{}]\n",
        data.join(", ")
    )
}

/// `array.yaml` (OpenCV FileStorage): per marker its id, side, M_mi_g and corners.
pub fn to_yaml(array: &MarkerArray) -> Vec<u8> {
    let mut s = format!("%YAML:1.0\n---\n# {FRAMES}\nmarkers:\n");
    for m in &array.markers {
        s.push_str(&format!(
            "  - id: {}\n    dictionary: \"{}\"\n    side_m: {}\n    face: \"{}\"\n",
            m.marker.id(),
            m.marker.dictionary().name(),
            m.side_m(),
            m.face
        ));
        let mg: Vec<f64> = rows(&m.marker_from_g()).into_iter().flatten().collect();
        s.push_str(&format!("    {}", yaml_matrix("M_mi_g", 4, 4, &mg)));
        let corners: Vec<f64> = m.corners_g().iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        s.push_str(&format!("    {}", yaml_matrix("corners_g", 4, 3, &corners)));
    }
    s.into_bytes()
}

/// The ArUco library's (3.x) name of a dictionary that it predefines with the same codes in
/// the same order, if it has one.
fn aruco_library_name(name: &str) -> Option<&'static str> {
    Some(match name {
        "aruco_original" => "ARUCO",
        "aruco_mip_36h12" => "ARUCO_MIP_36h12",
        "apriltag_16h5" => "TAG16h5",
        "apriltag_25h9" => "TAG25h9",
        "apriltag_36h10" => "TAG36h10",
        "apriltag_36h11" => "TAG36h11",
        _ => return None,
    })
}

/// The file name of the ArUco dictionary written beside the MarkerMap when ArUco has no
/// predefined dictionary of the array's (OpenCV's 4x4_50 … 7x7_1000, or a user's).
pub const ARUCO_DICTIONARY_FILE: &str = "markermap_dictionary.txt";

/// The array's dictionary, if it has markers.
fn dictionary(array: &MarkerArray) -> Option<&crate::model::dictionary::Dictionary> {
    array.markers.first().map(|m| &**m.marker.dictionary())
}

/// The ArUco library's MarkerMap YAML (`aruco_bc_*` keys, metres). `aruco_bc_dict` is the
/// name ArUco predefines for the array's dictionary (`ARUCO`, `ARUCO_MIP_36h12`, `TAG36h11`,
/// …) or else [`ARUCO_DICTIONARY_FILE`], the dictionary file written beside the map by
/// [`to_aruco_dictionary`] (ArUco's `MarkerDetector::setDictionary` opens a name it does not
/// predefine as such a file, relative to the working directory: run it beside the map).
pub fn to_markermap(array: &MarkerArray) -> Vec<u8> {
    let dict = dictionary(array)
        .map(|d| aruco_library_name(d.name()).unwrap_or(ARUCO_DICTIONARY_FILE))
        .unwrap_or_default();
    let mut s = format!(
        "%YAML:1.0\n# ArUco MarkerMap of an artuga spatial array; {FRAMES}\naruco_bc_dict: {dict}\naruco_bc_nmarkers: {}\naruco_bc_mInfoType: 1\naruco_bc_markers:\n",
        array.markers.len()
    );
    for m in &array.markers {
        let c: Vec<String> = m
            .corners_g()
            .iter()
            .map(|p| format!("[ {}, {}, {} ]", p.x, p.y, p.z))
            .collect();
        s.push_str(&format!(
            "   - {{ id:{}, corners:[ {} ] }}\n",
            m.marker.id(),
            c.join(", ")
        ));
    }
    s.into_bytes()
}

/// The array's dictionary in the ArUco library's custom dictionary format
/// (`Dictionary::loadFromFile`: a line `name NAME`, a line `nbits N` with N the number of
/// cells, then one code per line, id 0 first, N characters `0`/`1` row-major from the
/// top-left cell, 1 = white), when ArUco does not predefine it; `None` when it does.
pub fn to_aruco_dictionary(array: &MarkerArray) -> Option<Vec<u8>> {
    let d = dictionary(array)?;
    if aruco_library_name(d.name()).is_some() {
        return None;
    }
    // ArUco reads the name as one blank-free token.
    let name: String = d
        .name()
        .chars()
        .map(|c| if c.is_ascii_graphic() { c } else { '_' })
        .collect();
    let mut s = format!("name {name}\nnbits {}\n", d.bits() * d.bits());
    for code in d.codes() {
        s.push_str(&code.to_bit_string(d.bits()));
        s.push('\n');
    }
    Some(s.into_bytes())
}

/// The AprilTag family (`apriltag_ros`'s `tag_family`) of the array's dictionary, if it is one
/// that AprilTag 3 detects with OpenCV's ids.
fn apriltag_family(array: &MarkerArray) -> Option<&'static str> {
    Some(match dictionary(array)?.name() {
        "apriltag_16h5" => "tag16h5",
        "apriltag_25h9" => "tag25h9",
        "apriltag_36h11" => "tag36h11",
        _ => return None,
    })
}

/// `apriltag_bundle.yaml`: the array as an `apriltag_ros` tag bundle (its `tags.yaml`), when
/// its dictionary is an AprilTag family: `standalone_tags` empty and one bundle in
/// `tag_bundles` whose `layout` gives per tag its id, `size` (the black square's side, m) and
/// its pose in the bundle frame, which is the array frame g: position x, y, z and unit
/// quaternion qw, qx, qy, qz of M_{g,mi} (marker frame as stated in the file). `None` for
/// other dictionaries.
pub fn to_apriltag_bundle(array: &MarkerArray) -> Option<Vec<u8>> {
    let family = apriltag_family(array)?;
    let mut s = format!(
        "# apriltag_ros tags.yaml (tag_family: '{family}'): the artuga spatial array as one bundle; {FRAMES}; each layout entry is M_g_mi as position and unit quaternion\nstandalone_tags:\n  [\n  ]\ntag_bundles:\n  [\n    {{\n      name: 'artuga_array',\n      layout:\n        [\n"
    );
    let rows: Vec<String> = array
        .markers
        .iter()
        .map(|m| {
            let t = m.g_from_marker.translation.vector;
            let q = m.g_from_marker.rotation;
            format!(
                "          {{id: {}, size: {}, x: {}, y: {}, z: {}, qw: {}, qx: {}, qy: {}, qz: {}}}",
                m.marker.id(),
                m.side_m(),
                t.x,
                t.y,
                t.z,
                q.w,
                q.i,
                q.j,
                q.k
            )
        })
        .collect();
    s.push_str(&rows.join(",\n"));
    s.push_str("\n        ]\n    }\n  ]\n");
    Some(s.into_bytes())
}

/// `fiducial_map.txt`: the array as a `fiducial_slam` map (its `map.txt`): one line per
/// marker, `id x y z rx ry rz variance observations`, the pose M_{g,mi} with x, y, z in metres
/// and rx, ry, rz the roll, pitch and yaw in degrees (R = Rz(rz) · Ry(ry) · Rx(rx), as tf2's
/// getRPY/setRPY), variance 0 (the positions are the design's) and 1 observation.
pub fn to_fiducial_map(array: &MarkerArray) -> Vec<u8> {
    let mut s = String::new();
    for m in &array.markers {
        let t = m.g_from_marker.translation.vector;
        let (roll, pitch, yaw) = m.g_from_marker.rotation.euler_angles();
        s.push_str(&format!(
            "{} {} {} {} {} {} {} 0 1\n",
            m.marker.id(),
            t.x + 0.0,
            t.y + 0.0,
            t.z + 0.0,
            roll.to_degrees() + 0.0,
            pitch.to_degrees() + 0.0,
            yaw.to_degrees() + 0.0
        ));
    }
    s.into_bytes()
}

/// An OpenCV `cv::aruco::Board` description: `cv2.aruco.Board(np.array(objPoints,
/// np.float32), cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)),
/// np.array(ids))`.
pub fn to_opencv_board(array: &MarkerArray) -> Vec<u8> {
    let dict = array
        .markers
        .first()
        .map(|m| format!("DICT_{}", m.marker.dictionary().name().to_ascii_uppercase()))
        .unwrap_or_default();
    let value = serde_json::json!({
        "frames": FRAMES,
        "usage": "cv2.aruco.Board(np.array(objPoints, np.float32), cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)), np.array(ids))",
        "dictionary": dict,
        "ids": array.markers.iter().map(|m| m.marker.id()).collect::<Vec<_>>(),
        "objPoints": array.markers.iter().map(|m| m.corners_g().iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>()).collect::<Vec<_>>(),
    });
    let mut bytes = serde_json::to_vec_pretty(&value).expect("JSON");
    bytes.push(b'\n');
    bytes
}

/// A marker as the tracker needs it: id, side and M_{g,mi}.
#[derive(Debug, Clone, PartialEq)]
pub struct MapMarker {
    /// Id.
    pub id: usize,
    /// Side (m).
    pub side_m: f64,
    /// M_{g,mi}.
    pub g_from_marker: Isometry3<f64>,
}

impl MapMarker {
    /// The corners in g, OpenCV's order.
    pub fn corners_g(&self) -> [Point3<f64>; 4] {
        let h = self.side_m / 2.0;
        [(-h, h), (h, h), (h, -h), (-h, -h)]
            .map(|(x, y)| self.g_from_marker.transform_point(&Point3::new(x, y, 0.0)))
    }
}

/// A marker's frame from its four corners in g (OpenCV's order): centre, x along the top edge,
/// y up the left edge; `None` when the corners are not a square.
fn frame_from_corners(id: usize, c: &[Point3<f64>; 4]) -> Result<MapMarker, String> {
    let centre = Point3::from((c[0].coords + c[1].coords + c[2].coords + c[3].coords) / 4.0);
    let x = ((c[1] - c[0]) + (c[2] - c[3])) / 2.0;
    let y = ((c[0] - c[3]) + (c[1] - c[2])) / 2.0;
    let side = (x.norm() + y.norm()) / 2.0;
    if !(side.is_finite() && side > 0.0)
        || (x.norm() - y.norm()).abs() > 0.01 * side
        || x.dot(&y).abs() > 0.01 * side * side
    {
        return Err(format!("marker {id}: its corners are not a square"));
    }
    let xu = x.normalize();
    let z = xu.cross(&y).normalize();
    let yu = z.cross(&xu);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[xu, yu, z]));
    Ok(MapMarker {
        id,
        side_m: side,
        g_from_marker: Isometry3::from_parts(
            Translation3::from(centre.coords),
            UnitQuaternion::from_rotation_matrix(&r),
        ),
    })
}

/// Reads our `array.json` or an ArUco MarkerMap YAML (`aruco_bc_markers`; metres when
/// `aruco_bc_mInfoType` is 1). Returns the markers and the dictionary name given, if any.
pub fn parse_map(path: &str, text: &str) -> Result<(Vec<MapMarker>, Option<String>), Error> {
    let bad = |m: String| Error::invalid("array", format!("{path}: {m}"));
    if text.trim_start().starts_with('{') {
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            bad(format!(
                "not valid JSON (line {}, column {}): {e}",
                e.line(),
                e.column()
            ))
        })?;
        let markers = v["markers"]
            .as_array()
            .ok_or_else(|| bad("missing 'markers'".into()))?;
        let mut out = Vec::new();
        let mut dict = None;
        for (i, m) in markers.iter().enumerate() {
            let id = m["id"]
                .as_u64()
                .ok_or_else(|| bad(format!("markers[{i}]: missing 'id'")))?
                as usize;
            dict = dict.or_else(|| m["dictionary"].as_str().map(str::to_string));
            let corners = m["corners_g_m"]
                .as_array()
                .filter(|c| c.len() == 4)
                .ok_or_else(|| {
                    bad(format!(
                        "markers[{i}] (id {id}): 'corners_g_m' must hold 4 points"
                    ))
                })?;
            let mut c = [Point3::origin(); 4];
            for (k, p) in corners.iter().enumerate() {
                let xyz: Vec<f64> = p
                    .as_array()
                    .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                    .unwrap_or_default();
                if xyz.len() != 3 || xyz.iter().any(|x| !x.is_finite()) {
                    return Err(bad(format!(
                        "markers[{i}] (id {id}): corner {k} must be [x, y, z]"
                    )));
                }
                c[k] = Point3::new(xyz[0], xyz[1], xyz[2]);
            }
            out.push(frame_from_corners(id, &c).map_err(bad)?);
        }
        check_unique(&out).map_err(bad)?;
        return Ok((out, dict));
    }
    // MarkerMap YAML, as the ArUco library's MarkerMap::saveToFile writes it through
    // cv::FileStorage: `aruco_bc_markers` a sequence of `{ id:N, corners:[ [x,y,z], … ] }`,
    // read as YAML (the flow mappings may wrap over several lines, or be block mappings).
    let entries = crate::formats::yaml::parse(text).map_err(|e| {
        bad(format!(
            "line {}, column {}: {}",
            e.line, e.column, e.reason
        ))
    })?;
    let at = |line: usize| format!("line {line}: ");
    let find = |key: &str| crate::formats::yaml::find(&entries, key);
    if let Some(info) = find("aruco_bc_mInfoType") {
        // 0: pixels (no metric information), 1: metres.
        if info.node.scalar().map(str::trim) != Some("1") {
            return Err(bad(format!(
                "{}aruco_bc_mInfoType must be 1 (metres); a map in pixels has no scale",
                at(info.line)
            )));
        }
    }
    let dict = find("aruco_bc_dict")
        .and_then(|d| d.node.scalar())
        .map(|d| d.trim().to_string())
        .filter(|d| !d.is_empty());
    let markers = find("aruco_bc_markers").ok_or_else(|| {
        bad(
            "no markers (expected our array.json or an ArUco MarkerMap with aruco_bc_markers)"
                .into(),
        )
    })?;
    let items = markers.node.items().ok_or_else(|| {
        bad(format!(
            "{}aruco_bc_markers must be a sequence of {{ id, corners }}",
            at(markers.line)
        ))
    })?;
    let mut out = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let here = at(item.line);
        let id_entry = item
            .get("id")
            .ok_or_else(|| bad(format!("{here}aruco_bc_markers[{i}]: no id")))?;
        let id: usize = id_entry
            .node
            .scalar()
            .and_then(|t| t.trim().parse().ok())
            .ok_or_else(|| {
                bad(format!(
                    "{}aruco_bc_markers[{i}]: id must be a whole number ≥ 0",
                    at(id_entry.line)
                ))
            })?;
        let corners = item
            .get("corners")
            .and_then(|c| c.node.items())
            .ok_or_else(|| bad(format!("{here}marker {id}: no corners")))?;
        let numbers: Vec<Vec<f64>> = corners
            .iter()
            .map(|p| {
                p.items()
                    .map(|xyz| {
                        xyz.iter()
                            .filter_map(|v| v.scalar().and_then(crate::formats::yaml::parse_number))
                            .filter(|v| v.is_finite())
                            .collect::<Vec<f64>>()
                    })
                    .unwrap_or_default()
            })
            .collect();
        let well_formed = numbers.len() == 4
            && numbers
                .iter()
                .zip(corners)
                .all(|(n, p)| n.len() == 3 && p.items().is_some_and(|xyz| xyz.len() == 3));
        if !well_formed {
            return Err(bad(format!(
                "{here}marker {id}: corners must be 4 points of 3 finite numbers"
            )));
        }
        let c: [Point3<f64>; 4] =
            std::array::from_fn(|k| Point3::new(numbers[k][0], numbers[k][1], numbers[k][2]));
        out.push(frame_from_corners(id, &c).map_err(bad)?);
    }
    if out.is_empty() {
        return Err(bad(
            "no markers (expected our array.json or an ArUco MarkerMap with aruco_bc_markers)"
                .into(),
        ));
    }
    check_unique(&out).map_err(bad)?;
    Ok((out, dict))
}

fn check_unique(markers: &[MapMarker]) -> Result<(), String> {
    let mut seen = std::collections::HashSet::new();
    for m in markers {
        if !seen.insert(m.id) {
            return Err(format!("marker id {} appears twice", m.id));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::designs::array::ArraySpec;

    #[test]
    fn the_aruco_dictionary_beside_the_map_reads_back_to_the_arrays_codes() {
        let a = MarkerArray::new(&ArraySpec::default()).unwrap();
        let (_, dict) = parse_map("m", &String::from_utf8(to_markermap(&a)).unwrap()).unwrap();
        assert_eq!(dict.as_deref(), Some(ARUCO_DICTIONARY_FILE));
        let text = String::from_utf8(to_aruco_dictionary(&a).unwrap()).unwrap();
        let back = crate::model::dictionary::format::parse_any("d.txt", &text).unwrap();
        let ours = a.markers[0].marker.dictionary();
        assert_eq!((back.name(), back.bits()), (ours.name(), ours.bits()));
        assert_eq!(back.codes(), ours.codes());
    }

    #[test]
    fn json_and_markermap_read_back_as_the_same_frames() {
        let a = MarkerArray::new(&ArraySpec::default()).unwrap();
        for bytes in [to_json(&a), to_markermap(&a)] {
            let text = String::from_utf8(bytes).unwrap();
            let (map, _) = parse_map("a", &text).unwrap();
            assert_eq!(map.len(), a.markers.len());
            for (m, o) in map.iter().zip(&a.markers) {
                assert_eq!(m.id, o.marker.id());
                assert!((m.side_m - o.side_m()).abs() < 1e-9);
                let d = (m.g_from_marker.inverse() * o.g_from_marker).to_homogeneous();
                assert!((d - nalgebra::Matrix4::identity()).norm() < 1e-9, "{d}");
            }
        }
    }
}

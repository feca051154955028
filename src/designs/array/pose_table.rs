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

/// The ArUco library's name of a dictionary, where it has one (else OpenCV's `DICT_` name).
fn aruco_library_name(name: &str) -> String {
    match name {
        "aruco_original" => "ARUCO".into(),
        "aruco_mip_36h12" => "ARUCO_MIP_36h12".into(),
        "apriltag_16h5" => "TAG16h5".into(),
        "apriltag_25h9" => "TAG25h9".into(),
        "apriltag_36h10" => "TAG36h10".into(),
        "apriltag_36h11" => "TAG36h11".into(),
        other => format!("DICT_{}", other.to_ascii_uppercase()),
    }
}

/// The ArUco library's MarkerMap YAML (`aruco_bc_*` keys, metres).
pub fn to_markermap(array: &MarkerArray) -> Vec<u8> {
    let dict = array
        .markers
        .first()
        .map(|m| aruco_library_name(m.marker.dictionary().name()))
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

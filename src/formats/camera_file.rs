//! Camera files: OpenCV FileStorage YAML (`camera_matrix` and `distortion_coefficients` as
//! `!!opencv-matrix`, `image_width`, `image_height`, as `calibrateCamera` samples write them) and
//! ROS `camera_info` YAML (`camera_matrix: {rows, cols, data}`, `distortion_model: plumb_bob`),
//! read through [`crate::formats::yaml`] and written back exactly.

use crate::formats::yaml::{self, Entry, Value, parse_number};
use crate::model::camera::{Camera, CameraError, DISTORTION_NAMES};

/// Reads a camera from OpenCV FileStorage YAML or ROS `camera_info` YAML (see the module
/// doc). The image size (`image_width`, `image_height`) is required; use
/// [`parse_for_image`] for files that lack it. Distortion may have 4, 5, 8, 12
/// or 14 coefficients (OpenCV's k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [τx τy]]]]); the first five
/// are kept and the others must be zero. Errors are one line, `"<file>: line L: <what>"`,
/// naming the key.
///
/// ```
/// let text = "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, 319.5, 0, 600, 239.5, 0, 0, 1]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.1, 0, 0, 0, 0]\n";
/// let c = artuga::formats::camera_file::parse("cam.yaml", text).unwrap();
/// assert_eq!((c.fx, c.cy, c.distortion[0]), (600.0, 239.5, 0.1));
/// ```
pub fn parse(source_name: &str, text: &str) -> Result<Camera, CameraError> {
    parse_camera(source_name, text, None)
}

/// [`parse`] for a camera used on `width × height` images: a file without
/// `image_width`/`image_height` (OpenCV's ArUco tutorial files) takes that size; a file with
/// a different size is refused (the intrinsics would not apply).
pub fn parse_for_image(
    source_name: &str,
    text: &str,
    width: u32,
    height: u32,
) -> Result<Camera, CameraError> {
    parse_camera(source_name, text, Some((width, height)))
}

/// The camera as OpenCV FileStorage YAML (what `cv::FileStorage` reads and
/// [`parse`] reads back exactly: numbers are written in Rust's shortest
/// round-trip form).
pub fn to_opencv_yaml(camera: &Camera) -> String {
    let [k1, k2, p1, p2, k3] = camera.distortion;
    format!(
        "%YAML:1.0\n---\nimage_width: {}\nimage_height: {}\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ {}, 0., {}, 0., {}, {}, 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ {}, {}, {}, {}, {} ]\n",
        camera.width,
        camera.height,
        num(camera.fx),
        num(camera.cx),
        num(camera.fy),
        num(camera.cy),
        num(k1),
        num(k2),
        num(p1),
        num(p2),
        num(k3)
    )
}

/// Whether `name` is a valid ROS camera name: letters, digits and underscores, starting with a
/// letter (ROS's graph-name rule for a base name; `camera_calibration_parsers` and the
/// `camera_info_manager` check the name a file states against the driver's). `Err` says why.
pub fn check_ros_camera_name(name: &str) -> Result<(), String> {
    let mut chars = name.chars();
    match chars.next() {
        None => {
            Err("empty; allowed: letters, digits and underscores, starting with a letter".into())
        }
        Some(c) if !c.is_ascii_alphabetic() => Err(format!(
            "'{name}' starts with '{c}'; allowed: letters, digits and underscores, starting with a letter"
        )),
        _ => match chars.find(|c| !(c.is_ascii_alphanumeric() || *c == '_')) {
            Some(c) => Err(format!(
                "'{name}' holds '{c}'; allowed: letters, digits and underscores, starting with a letter"
            )),
            None => Ok(()),
        },
    }
}

/// `text` (a file stem, say) made a valid ROS camera name (see [`check_ros_camera_name`]):
/// every other character becomes `_`, and a name that does not start with a letter is
/// prefixed with `camera_` (`my-cam.v2` → `my_cam_v2`, `2cam` → `camera_2cam`, `` → `camera`).
pub fn ros_camera_name(text: &str) -> String {
    let body: String = text
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    match body.chars().next() {
        None => "camera".to_string(),
        Some(c) if c.is_ascii_alphabetic() => body,
        Some(_) => format!("camera_{body}"),
    }
}

/// The camera as ROS `camera_info` YAML (`camera_calibration_parsers` layout, distortion
/// model `plumb_bob`, identity rectification) under the camera name `name`, made a valid ROS
/// name with [`ros_camera_name`].
pub fn to_ros_yaml(camera: &Camera, name: &str) -> String {
    let name = ros_camera_name(name);
    let [k1, k2, p1, p2, k3] = camera.distortion;
    let quoted: String = name
        .chars()
        .flat_map(|c| match c {
            '"' => vec!['\\', '"'],
            '\\' => vec!['\\', '\\'],
            c if c.is_control() => vec![' '],
            c => vec![c],
        })
        .collect();
    let (fx, fy, cx, cy) = (
        num(camera.fx),
        num(camera.fy),
        num(camera.cx),
        num(camera.cy),
    );
    format!(
        "image_width: {}\nimage_height: {}\ncamera_name: \"{quoted}\"\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [{fx}, 0.0, {cx}, 0.0, {fy}, {cy}, 0.0, 0.0, 1.0]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [{}, {}, {}, {}, {}]\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: [{fx}, 0.0, {cx}, 0.0, 0.0, {fy}, {cy}, 0.0, 0.0, 0.0, 1.0, 0.0]\n",
        camera.width,
        camera.height,
        num(k1),
        num(k2),
        num(p1),
        num(p2),
        num(k3)
    )
}

/// Shortest round-trip decimal form (`1738.2329421420717`, `0.0`, `1e-20`).
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// Numbers of a matrix, each with its line.
type Numbers = Vec<(f64, usize)>;

struct Extractor<'a> {
    source_name: &'a str,
    entries: Vec<Entry>,
}

impl Extractor<'_> {
    fn error(&self, line: usize, reason: impl Into<String>) -> CameraError {
        CameraError::Syntax {
            source_name: self.source_name.to_string(),
            line,
            reason: reason.into(),
        }
    }

    fn find<'e>(entries: &'e [Entry], key: &str) -> Option<&'e Entry> {
        yaml::find(entries, key)
    }

    fn missing(&self, key: &str, hint: &str) -> CameraError {
        CameraError::Missing {
            source_name: self.source_name.to_string(),
            key: key.to_string(),
            hint: hint.to_string(),
        }
    }

    fn integer(&self, entry: &Entry, what: &str) -> Result<u32, CameraError> {
        match &entry.node.value {
            Value::Scalar(s) => s.trim().parse::<u32>().map_err(|_| {
                self.error(
                    entry.line,
                    format!("{what}: '{s}' is not a whole number ≥ 0"),
                )
            }),
            _ => Err(self.error(entry.line, format!("{what}: expected a whole number"))),
        }
    }

    fn size(&self, key: &str) -> Result<Option<(u32, usize)>, CameraError> {
        let Some(entry) = Self::find(&self.entries, key) else {
            return Ok(None);
        };
        let value = self.integer(entry, key)?;
        if value == 0 {
            return Err(self.error(
                entry.line,
                format!("{key}: 0 is out of range; allowed ≥ 1 px"),
            ));
        }
        Ok(Some((value, entry.line)))
    }

    /// A matrix (`rows`, `cols`, `data`) under `key`: its numbers with their lines, and the
    /// key's line. `rows`/`cols`, when present, must agree with the data.
    fn matrix(&self, key: &str) -> Result<Option<(Numbers, usize)>, CameraError> {
        let Some(entry) = Self::find(&self.entries, key) else {
            return Ok(None);
        };
        let items = match &entry.node.value {
            Value::Map(fields) => {
                let data = Self::find(fields, "data")
                    .ok_or_else(|| self.error(entry.line, format!("{key}: missing 'data'")))?;
                let Value::Sequence(items) = &data.node.value else {
                    return Err(self.error(data.line, format!("{key}: data must be [ … ]")));
                };
                let dim = |name: &str| -> Result<Option<u32>, CameraError> {
                    Self::find(fields, name)
                        .map(|e| self.integer(e, &format!("{key}: {name}")))
                        .transpose()
                };
                let (rows, cols) = (dim("rows")?, dim("cols")?);
                if let (Some(r), Some(c)) = (rows, cols)
                    && (r as usize) * (c as usize) != items.len()
                {
                    return Err(self.error(
                        data.line,
                        format!(
                            "{key}: rows × cols = {r} × {c} but data has {} numbers",
                            items.len()
                        ),
                    ));
                }
                items
            }
            // ROS also writes `D: [ … ]`-style flat lists under some keys.
            Value::Sequence(items) => items,
            Value::Scalar(_) => {
                return Err(self.error(
                    entry.line,
                    format!("{key}: expected a matrix (rows, cols, data: [ … ])"),
                ));
            }
        };
        let numbers = items
            .iter()
            .map(|item| {
                let text = item.scalar().unwrap_or("[ … ]");
                parse_number(text).map(|v| (v, item.line)).ok_or_else(|| {
                    self.error(item.line, format!("{key}: '{text}' is not a number"))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Some((numbers, entry.line)))
    }
}

fn parse_camera(
    source_name: &str,
    text: &str,
    image: Option<(u32, u32)>,
) -> Result<Camera, CameraError> {
    let entries = yaml::parse(text).map_err(|e| CameraError::Syntax {
        source_name: source_name.to_string(),
        line: e.line,
        reason: e.reason,
    })?;
    let x = Extractor {
        source_name,
        entries,
    };
    let size_hint = "the image size in pixels (image_width, image_height)";
    let (width, height) = match (x.size("image_width")?, x.size("image_height")?, image) {
        (Some((w, wl)), Some((h, _)), Some((iw, ih))) => {
            if (w, h) != (iw, ih) {
                return Err(x.error(
                    wl,
                    format!(
                        "image_width/image_height: the camera was calibrated at {w}x{h} px but the image is {iw}x{ih} px"
                    ),
                ));
            }
            (w, h)
        }
        (Some((w, _)), Some((h, _)), None) => (w, h),
        (None, None, Some(size)) => size,
        (None, _, _) => return Err(x.missing("image_width", size_hint)),
        (_, None, _) => return Err(x.missing("image_height", size_hint)),
    };
    let (k, k_line) = x.matrix("camera_matrix")?.ok_or_else(|| {
        x.missing(
            "camera_matrix",
            "the 3x3 intrinsic matrix [fx 0 cx; 0 fy cy; 0 0 1]",
        )
    })?;
    if k.len() != 9 {
        return Err(x.error(
            k_line,
            format!(
                "camera_matrix: {} numbers; allowed 9 (a 3x3 matrix)",
                k.len()
            ),
        ));
    }
    let line_of = |i: usize| k[i].1;
    let value = |i: usize| k[i].0;
    for (i, name) in [(0, "fx"), (4, "fy")] {
        let f = value(i);
        if !(f.is_finite() && f > 0.0) {
            return Err(x.error(
                line_of(i),
                format!("camera_matrix: {name} = {f} is out of range; allowed a finite focal length > 0 px"),
            ));
        }
    }
    for (i, name) in [(2, "cx"), (5, "cy")] {
        if !value(i).is_finite() {
            return Err(x.error(
                line_of(i),
                format!("camera_matrix: {name} = {} must be finite", value(i)),
            ));
        }
    }
    for (i, expected, what) in [
        (1, 0.0, "skew (row 1, column 2) must be 0"),
        (3, 0.0, "row 2, column 1 must be 0"),
        (6, 0.0, "row 3 must be [0 0 1]"),
        (7, 0.0, "row 3 must be [0 0 1]"),
        (8, 1.0, "row 3 must be [0 0 1]"),
    ] {
        if value(i) != expected {
            return Err(x.error(
                line_of(i),
                format!("camera_matrix: {what}, found {}", value(i)),
            ));
        }
    }
    if let Some(model) = Extractor::find(&x.entries, "distortion_model") {
        let name = match &model.node.value {
            Value::Scalar(s) => s.trim().to_string(),
            _ => String::new(),
        };
        if name != "plumb_bob" && name != "rational_polynomial" {
            return Err(x.error(
                model.line,
                format!(
                    "distortion_model: '{name}' is not supported; allowed plumb_bob (or rational_polynomial with k4 = k5 = k6 = 0)"
                ),
            ));
        }
    }
    let mut distortion = [0.0; 5];
    if let Some((d, d_line)) = x.matrix("distortion_coefficients")? {
        if ![0, 4, 5, 8, 12, 14].contains(&d.len()) {
            return Err(x.error(
                d_line,
                format!(
                    "distortion_coefficients: {} numbers; allowed 4, 5, 8, 12 or 14",
                    d.len()
                ),
            ));
        }
        for (i, &(v, line)) in d.iter().enumerate() {
            if !v.is_finite() {
                let name = DISTORTION_NAMES.get(i).copied().unwrap_or("a higher term");
                return Err(x.error(
                    line,
                    format!("distortion_coefficients: {name} = {v} must be finite"),
                ));
            }
            if i < 5 {
                distortion[i] = v;
            } else if v != 0.0 {
                const HIGHER: [&str; 9] = ["k4", "k5", "k6", "s1", "s2", "s3", "s4", "τx", "τy"];
                return Err(x.error(
                    line,
                    format!(
                        "distortion_coefficients: {} = {v} is not supported; only k1 k2 p1 p2 k3 are modelled, higher terms must be 0",
                        HIGHER[i - 5]
                    ),
                ));
            }
        }
    }
    let camera = Camera {
        width,
        height,
        fx: value(0),
        fy: value(4),
        cx: value(2),
        cy: value(5),
        distortion,
    };
    camera
        .validate()
        .map_err(|e| x.error(k_line, e.to_string()))?;
    Ok(camera)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_names_are_made_valid_ros_names() {
        for (given, want) in [
            ("my-cam.v2", "my_cam_v2"),
            ("2cam", "camera_2cam"),
            ("", "camera"),
            ("front_left", "front_left"),
            ("é", "camera__"),
        ] {
            let name = ros_camera_name(given);
            assert_eq!(name, want, "{given:?}");
            assert!(check_ros_camera_name(&name).is_ok(), "{name}");
        }
        for bad in ["", "2cam", "my-cam", "a b"] {
            assert!(check_ros_camera_name(bad).is_err(), "{bad:?}");
        }
        let yaml = to_ros_yaml(&Camera::visual_preset(), "my-cam.v2");
        assert!(yaml.contains("camera_name: \"my_cam_v2\"\n"), "{yaml}");
    }
}

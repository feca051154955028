//! PLY (Stanford polygon format): read `ascii`, `binary_little_endian` and
//! `binary_big_endian`; write `ascii` and `binary_little_endian`.
//!
//! Reading: the `vertex` element gives the points; its properties are found by name in any
//! order (`x y z`, `intensity` also as `scalar_intensity` — Open3D's and CloudCompare's name —
//! or `signal`; optional `ring`, `reflectivity`, also with `scalar_`), other properties and
//! other elements (faces, lists) are skipped. Types: `char uchar short ushort int uint float
//! double` and their `int8 … float64` names. ASCII data has one element per line.
//!
//! PLY has no notion of a scan grid. We write an organised cloud's shape as the header line
//! `obj_info width W height H` (with every grid point, NaN for no return) and read it back; a
//! file without it is unorganised (a point NaN in all three coordinates is a no-return, as everywhere).
//!
//! Writing: `float` x, y, z, intensity, `ushort` ring and reflectivity; deterministic bytes.

use super::codec::{self, CloudFileError, Encoding, Role, Scalar, Slots, Values};
use super::{CloudError, CloudPoint, PointCloud};

/// One property of an element.
#[derive(Debug, Clone)]
enum Property {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<(String, Property)>,
    line: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Ascii,
    Little,
    Big,
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    grid: Option<(usize, usize, usize)>,
    body: usize,
    end_line: usize,
}

fn scalar(name: &str) -> Option<Scalar> {
    Some(match name {
        "char" | "int8" => Scalar::I8,
        "uchar" | "uint8" => Scalar::U8,
        "short" | "int16" => Scalar::I16,
        "ushort" | "uint16" => Scalar::U16,
        "int" | "int32" => Scalar::I32,
        "uint" | "uint32" => Scalar::U32,
        "float" | "float32" => Scalar::F32,
        "double" | "float64" => Scalar::F64,
        _ => return None,
    })
}

const TYPES: &str = "char uchar short ushort int uint float double (or int8 … float64)";

fn declared(message: impl std::fmt::Display) -> String {
    format!("malformed PLY header (declared count ≠ data): {message}")
}

fn parse_header(file: &str, bytes: &[u8]) -> Result<Header, CloudFileError> {
    let mut lines = codec::lines_from(bytes, 0, 0);
    match lines.next() {
        Some((_, b"ply", _)) => {}
        _ => {
            return Err(CloudFileError::line(
                file,
                1,
                "the file does not start with 'ply'; allowed: a PLY file",
            ));
        }
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut grid = None;
    for (number, raw, start) in lines {
        let line = codec::text(file, number, raw)?.trim();
        let tokens: Vec<&str> = line.split_whitespace().collect();
        let bad = |m: String| CloudFileError::line(file, number, m);
        match tokens.as_slice() {
            [] => {}
            ["comment", ..] => {}
            ["obj_info", "width", w, "height", h] => {
                let w: usize = w
                    .parse()
                    .map_err(|_| bad(format!("obj_info width '{w}'; allowed: an integer ≥ 0")))?;
                let h: usize = h
                    .parse()
                    .map_err(|_| bad(format!("obj_info height '{h}'; allowed: an integer ≥ 0")))?;
                grid = Some((w, h, number));
            }
            ["obj_info", ..] => {}
            ["format", f, version] => {
                if format.is_some() {
                    return Err(bad("a second format line; allowed: one".into()));
                }
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Little,
                    "binary_big_endian" => Format::Big,
                    _ => {
                        return Err(bad(format!(
                            "format '{f}'; allowed: ascii, binary_little_endian, binary_big_endian"
                        )));
                    }
                });
                if *version != "1.0" {
                    return Err(bad(format!("format version '{version}'; allowed: 1.0")));
                }
            }
            ["element", name, count] => {
                let count: usize = count.parse().map_err(|_| {
                    bad(format!(
                        "element '{name}' count '{count}'; allowed: an integer ≥ 0"
                    ))
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    line: number,
                });
            }
            ["property", "list", c, i, name] => {
                let (Some(c), Some(i)) = (scalar(c), scalar(i)) else {
                    return Err(bad(format!(
                        "list property '{name}' has types '{c} {i}'; allowed: {TYPES}"
                    )));
                };
                if !c.is_integer() {
                    return Err(bad(format!(
                        "list property '{name}' has a non-integer count type; allowed: an integer type"
                    )));
                }
                let Some(e) = elements.last_mut() else {
                    return Err(bad(
                        "a property before any element; allowed: element lines first".into(),
                    ));
                };
                e.properties
                    .push((name.to_string(), Property::List { count: c, item: i }));
            }
            ["property", t, name] => {
                let s = scalar(t).ok_or_else(|| {
                    bad(format!(
                        "property '{name}' has type '{t}'; allowed: {TYPES}"
                    ))
                })?;
                let Some(e) = elements.last_mut() else {
                    return Err(bad(
                        "a property before any element; allowed: element lines first".into(),
                    ));
                };
                e.properties.push((name.to_string(), Property::Scalar(s)));
            }
            ["end_header"] => {
                let Some(format) = format else {
                    return Err(bad("end_header before a format line; allowed: format ascii|binary_little_endian|binary_big_endian 1.0".into()));
                };
                for e in &elements {
                    if e.properties.is_empty() && e.count > 0 {
                        return Err(CloudFileError::line(
                            file,
                            e.line,
                            format!(
                                "element '{}' has no properties; allowed: at least one",
                                e.name
                            ),
                        ));
                    }
                }
                let body = (start
                    + raw.len()
                    + 1
                    + usize::from(bytes.get(start + raw.len()) == Some(&b'\r')))
                .min(bytes.len());
                return Ok(Header {
                    format,
                    elements,
                    grid,
                    body,
                    end_line: number,
                });
            }
            _ => {
                return Err(bad(format!(
                    "header line '{}' is not understood; allowed: format, comment, obj_info, element, property, end_header",
                    line.chars().take(40).collect::<String>()
                )));
            }
        }
    }
    Err(CloudFileError::file(
        file,
        "the header has no end_header line; allowed: a PLY header ending in end_header",
    ))
}

/// Reads a PLY file's bytes; `file` names it in errors. The cloud is checked with
/// [`PointCloud::validate`].
pub fn parse(file: &str, bytes: &[u8]) -> Result<PointCloud, CloudFileError> {
    let h = parse_header(file, bytes)?;
    let Some(vertex_index) = h.elements.iter().position(|e| e.name == "vertex") else {
        return Err(CloudFileError::file(
            file,
            "no 'vertex' element; allowed: a PLY file with element vertex",
        ));
    };
    let vertex = &h.elements[vertex_index];
    let mut slots = Slots::default();
    for (i, (name, p)) in vertex.properties.iter().enumerate() {
        if let Some(role) = Role::of(name) {
            if matches!(p, Property::List { .. }) {
                return Err(CloudFileError::line(
                    file,
                    vertex.line,
                    format!("vertex property '{name}' is a list; allowed: a scalar"),
                ));
            }
            slots
                .assign(role, i, name)
                .map_err(|m| CloudFileError::line(file, vertex.line, m))?;
        }
    }
    slots
        .require()
        .map_err(|m| CloudFileError::line(file, vertex.line, m))?;
    let roles: Vec<Option<usize>> = (0..vertex.properties.len())
        .map(|i| slots.role_of(i))
        .collect();

    let mut points: Vec<CloudPoint> = Vec::new();
    match h.format {
        Format::Ascii => {
            let mut lines = codec::lines_from(bytes, h.body, h.end_line)
                .filter(|(_, l, _)| !l.iter().all(u8::is_ascii_whitespace));
            let remaining = bytes.len() - h.body;
            for (k, e) in h.elements.iter().enumerate() {
                if k == vertex_index {
                    let min_line = (2 * e.properties.len()).saturating_sub(1).max(1);
                    points.reserve(e.count.min(remaining / min_line + 1));
                }
                for n in 0..e.count {
                    let Some((number, raw, _)) = lines.next() else {
                        return Err(CloudFileError::file(
                            file,
                            declared(format!(
                                "element '{}' declares {} but the data ends after {n}",
                                e.name, e.count
                            )),
                        ));
                    };
                    let line = codec::text(file, number, raw)?;
                    let mut tokens = line.split_whitespace();
                    let mut v: Values = [0.0; 6];
                    for (i, (name, p)) in e.properties.iter().enumerate() {
                        let mut next = |s: Scalar, what: &str| -> Result<f64, CloudFileError> {
                            let t = tokens.next().ok_or_else(|| {
                                CloudFileError::line(
                                    file,
                                    number,
                                    format!(
                                        "{} '{name}' is missing; allowed: one value per property",
                                        e.name
                                    ),
                                )
                            })?;
                            s.parse(t).ok_or_else(|| {
                                CloudFileError::line(file, number, format!("{} {what} '{name}' value '{t}' is not a {s:?}; allowed: a value of the declared type", e.name))
                            })
                        };
                        match p {
                            Property::Scalar(s) => {
                                let x = next(*s, "property")?;
                                if k == vertex_index
                                    && let Some(r) = roles[i]
                                {
                                    v[r] = x;
                                }
                            }
                            Property::List { count, item } => {
                                let c = next(*count, "list count")?;
                                if c < 0.0 {
                                    return Err(CloudFileError::line(
                                        file,
                                        number,
                                        format!("list '{name}' count {c}; allowed: ≥ 0"),
                                    ));
                                }
                                for _ in 0..c as u64 {
                                    next(*item, "list item")?;
                                }
                            }
                        }
                    }
                    if tokens.next().is_some() {
                        return Err(CloudFileError::line(
                            file,
                            number,
                            format!(
                                "{} line has more values than its properties; allowed: one value per property",
                                e.name
                            ),
                        ));
                    }
                    if k == vertex_index {
                        points.push(
                            codec::make_point(&v)
                                .map_err(|m| CloudFileError::line(file, number, m))?,
                        );
                    }
                }
            }
            if let Some((number, _, _)) = lines.next() {
                return Err(CloudFileError::line(
                    file,
                    number,
                    declared(
                        "more data lines than the elements declare; allowed: exactly the declared elements",
                    ),
                ));
            }
        }
        Format::Little | Format::Big => {
            let big = h.format == Format::Big;
            let mut at = h.body;
            for (k, e) in h.elements.iter().enumerate() {
                let fixed: Option<usize> = e
                    .properties
                    .iter()
                    .map(|(_, p)| match p {
                        Property::Scalar(s) => Some(s.size()),
                        Property::List { .. } => None,
                    })
                    .sum();
                if let Some(size) = fixed {
                    let need = size.checked_mul(e.count).filter(|n| *n <= bytes.len() - at).ok_or_else(|| {
                        CloudFileError::byte(file, at, declared(format!("element '{}' declares {} × {size} bytes but the file holds {} bytes from here", e.name, e.count, bytes.len() - at)))
                    })?;
                    if k == vertex_index {
                        points.reserve(e.count);
                        let offsets: Vec<usize> = e
                            .properties
                            .iter()
                            .scan(0, |o, (_, p)| {
                                let here = *o;
                                if let Property::Scalar(s) = p {
                                    *o += s.size();
                                }
                                Some(here)
                            })
                            .collect();
                        for n in 0..e.count {
                            let record = &bytes[at + n * size..at + (n + 1) * size];
                            let mut v: Values = [0.0; 6];
                            for (i, (_, p)) in e.properties.iter().enumerate() {
                                if let (Some(r), Property::Scalar(s)) = (roles[i], p) {
                                    v[r] = s.read(&record[offsets[i]..], big);
                                }
                            }
                            points.push(codec::make_point(&v).map_err(|m| {
                                CloudFileError::byte(
                                    file,
                                    at + n * size,
                                    format!("vertex {n}: {m}"),
                                )
                            })?);
                        }
                    }
                    at += need;
                    continue;
                }
                // Elements with lists: walk them value by value.
                for n in 0..e.count {
                    let element_start = at;
                    let mut v: Values = [0.0; 6];
                    for (i, (name, p)) in e.properties.iter().enumerate() {
                        let take = |s: Scalar, at: &mut usize| -> Result<f64, CloudFileError> {
                            if bytes.len() - *at < s.size() {
                                return Err(CloudFileError::byte(
                                    file,
                                    *at,
                                    declared(format!(
                                        "element '{}' {n} property '{name}' is cut off; allowed: the declared elements in full",
                                        e.name
                                    )),
                                ));
                            }
                            let x = s.read(&bytes[*at..], big);
                            *at += s.size();
                            Ok(x)
                        };
                        match p {
                            Property::Scalar(s) => {
                                let x = take(*s, &mut at)?;
                                if k == vertex_index
                                    && let Some(r) = roles[i]
                                {
                                    v[r] = x;
                                }
                            }
                            Property::List { count, item } => {
                                let c = take(*count, &mut at)?;
                                if c < 0.0 {
                                    return Err(CloudFileError::byte(
                                        file,
                                        at,
                                        format!("list '{name}' count {c}; allowed: ≥ 0"),
                                    ));
                                }
                                let skip = (c as usize).checked_mul(item.size()).filter(|s| *s <= bytes.len() - at).ok_or_else(|| {
                                    CloudFileError::byte(file, at, declared(format!("list '{name}' of {c} items runs past the end of the file")))
                                })?;
                                at += skip;
                            }
                        }
                    }
                    if k == vertex_index {
                        points.push(codec::make_point(&v).map_err(|m| {
                            CloudFileError::byte(file, element_start, format!("vertex {n}: {m}"))
                        })?);
                    }
                }
            }
            if at != bytes.len() {
                return Err(CloudFileError::byte(
                    file,
                    at,
                    declared(format!(
                        "{} bytes after the declared elements; allowed: exactly the declared elements",
                        bytes.len() - at
                    )),
                ));
            }
        }
    }
    let (width, height) = match h.grid {
        Some((w, hgt, line)) => {
            if w.checked_mul(hgt) != Some(points.len()) {
                return Err(CloudFileError::line(
                    file,
                    line,
                    format!(
                        "obj_info width {w} height {hgt} but {} vertices; allowed: width × height = vertex count",
                        points.len()
                    ),
                ));
            }
            (w, hgt)
        }
        None => (points.len(), 1),
    };
    codec::finish(file, points, width, height, slots.fields())
}

/// The PLY bytes of `cloud` (checked with [`PointCloud::validate`] first), ASCII or binary
/// little-endian. Deterministic.
pub fn to_bytes(cloud: &PointCloud, encoding: Encoding) -> Result<Vec<u8>, CloudError> {
    cloud.validate()?;
    let format = match encoding {
        Encoding::Ascii => "ascii",
        Encoding::Binary => "binary_little_endian",
    };
    let mut head =
        format!("ply\nformat {format} 1.0\ncomment artuga point cloud, positions in metres\n");
    if cloud.is_organised() {
        head.push_str(&format!(
            "obj_info width {} height {}\n",
            cloud.width, cloud.height
        ));
    }
    head.push_str(&format!(
        "element vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\n",
        cloud.points.len()
    ));
    // As float scalar fields (CloudCompare's way): Open3D's tensor PLY reader skips 16- and
    // 32-bit integer properties ("unsupported datatype ushort"); u16 values are exact in f32.
    if cloud.fields.ring {
        head.push_str("property float ring\n");
    }
    if cloud.fields.reflectivity {
        head.push_str("property float reflectivity\n");
    }
    head.push_str("end_header\n");
    match encoding {
        Encoding::Ascii => {
            let mut text = head;
            for p in &cloud.points {
                for (k, c) in p.position.iter().chain([&p.intensity]).enumerate() {
                    if k > 0 {
                        text.push(' ');
                    }
                    codec::push_f32(&mut text, *c);
                }
                if cloud.fields.ring {
                    text.push_str(&format!(" {}", p.ring));
                }
                if cloud.fields.reflectivity {
                    text.push_str(&format!(" {}", p.reflectivity));
                }
                text.push('\n');
            }
            Ok(text.into_bytes())
        }
        Encoding::Binary => {
            let mut out = head.into_bytes();
            for p in &cloud.points {
                for c in p.position.iter().chain([&p.intensity]) {
                    out.extend_from_slice(&c.to_le_bytes());
                }
                if cloud.fields.ring {
                    out.extend_from_slice(&f32::from(p.ring).to_le_bytes());
                }
                if cloud.fields.reflectivity {
                    out.extend_from_slice(&f32::from(p.reflectivity).to_le_bytes());
                }
            }
            Ok(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::cloud::test_clouds;

    #[test]
    fn round_trips_are_bit_exact_for_both_encodings_shapes_and_field_sets() {
        for cloud in test_clouds() {
            for encoding in [Encoding::Ascii, Encoding::Binary] {
                let bytes = to_bytes(&cloud, encoding).unwrap();
                let back = parse("t.ply", &bytes).unwrap_or_else(|e| panic!("{encoding:?}: {e}"));
                crate::formats::cloud::assert_bit_equal(&cloud, &back, &format!("{encoding:?}"));
                assert_eq!(bytes, to_bytes(&cloud, encoding).unwrap(), "deterministic");
            }
        }
    }

    #[test]
    fn reads_big_endian_aliases_faces_and_double_coordinates() {
        let mut bytes = b"ply\r\nformat binary_big_endian 1.0\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\nelement vertex 2\r\nproperty double x\r\nproperty float scalar_Intensity\r\nproperty double y\r\nproperty double z\r\nproperty uchar red\r\nend_header\r\n".to_vec();
        bytes.push(2);
        bytes.extend_from_slice(&7i32.to_be_bytes());
        bytes.extend_from_slice(&8i32.to_be_bytes());
        for (x, i, y, z) in [(1.5f64, 10f32, 2.0f64, -3.0f64), (0.25, 0.0, 0.5, 0.75)] {
            bytes.extend_from_slice(&x.to_be_bytes());
            bytes.extend_from_slice(&i.to_be_bytes());
            bytes.extend_from_slice(&y.to_be_bytes());
            bytes.extend_from_slice(&z.to_be_bytes());
            bytes.push(200);
        }
        let c = parse("b.ply", &bytes).unwrap();
        assert_eq!(c.points.len(), 2);
        assert_eq!(c.points[0].position, [1.5, 2.0, -3.0]);
        assert_eq!(c.points[0].intensity, 10.0);
        assert_eq!(c.points[1].position, [0.25, 0.5, 0.75]);
        assert!(!c.is_organised());
    }

    #[test]
    fn malformed_files_give_one_line_errors_naming_what_is_wrong() {
        const V: &str = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\n";
        let cases: &[(String, &str)] = &[
            (format!("{V}end_header\n1 2 3 4\n"), "c.ply: malformed PLY header (declared count ≠ data): element 'vertex' declares 2 but the data ends after 1"),
            (format!("{V}end_header\n1 2 3 4\n1 2 3 4\n1 2 3 4\n"), "c.ply: line 11: malformed PLY header (declared count ≠ data): more data lines"),
            (format!("{V}end_header\n1 2 3 4\n1 2 z 4\n"), "c.ply: line 10: vertex property 'z' value 'z' is not a F32"),
            (format!("{V}end_header\n1 2 3 4\n1 2 3\n"), "c.ply: line 10: vertex 'intensity' is missing"),
            (format!("{V}end_header\n1 2 3 4\nnan 2 3 4\n"), "c.ply: cloud: point 1 has a non-finite x"),
            (format!("{V}obj_info width 3 height 2\nend_header\n1 2 3 4\n1 2 3 4\n"), "c.ply: line 8: obj_info width 3 height 2 but 2 vertices"),
            ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n".into(), "c.ply: line 3: no intensity field; allowed names"),
            ("ply\nformat ascii 2.0\n".into(), "c.ply: line 2: format version '2.0'; allowed: 1.0"),
            ("ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\n".into(), "c.ply: line 4: property 'x' has type 'half'; allowed: char uchar"),
            ("plx\n".into(), "c.ply: line 1: the file does not start with 'ply'"),
            ("ply\nformat ascii 1.0\nelement vertex 1\n".into(), "c.ply: the header has no end_header line"),
            ("ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\nend_header\n\0\0\0\0".into(), "c.ply: byte 152: malformed PLY header (declared count ≠ data): element 'vertex' declares 1000000000000 × 16 bytes but the file holds 4 bytes from here"),
            ("ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\nend_header\n".into(), "c.ply: cloud: no points with a return"),
            ("ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\nelement face 1\nproperty list uchar int v\nend_header\n\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\x09\0\0\0\0".into(), "c.ply: byte 198: malformed PLY header (declared count ≠ data): list 'v' of 9 items runs past the end"),
        ];
        for (text, want) in cases {
            let got = parse("c.ply", text.as_bytes()).unwrap_err().to_string();
            assert!(got.starts_with(want), "got: {got}\nwant: {want}");
            assert!(!got.contains('\n'), "one line: {got}");
        }
    }
}

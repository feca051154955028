//! PCD, the Point Cloud Library's format (v0.7): read `ascii`, `binary` and
//! `binary_compressed` (LZF, fields stored column by column); write `ascii`, `binary` and
//! `binary_compressed`.
//!
//! Reading: the header entries may come in any order (`COLUMNS` is read as `FIELDS`, `#` lines
//! are comments); fields are found by name in any order ([`super`]'s names: `x y z intensity`,
//! `intensity` also as `signal` or `scalar_intensity`, optional `ring` and `reflectivity`) and
//! other fields are skipped whatever their COUNT; the fields we use must have COUNT 1 and a
//! TYPE/SIZE of F4 F8 U1 U2 U4 U8 I1 I2 I4 I8. `HEIGHT` > 1 gives an organised cloud of
//! `HEIGHT` rows of `WIDTH` columns, `HEIGHT` 1 an unorganised one; `POINTS` (when present) must
//! be `WIDTH × HEIGHT`, and the data must hold exactly that many points. `VIEWPOINT` is checked
//! to be 7 numbers but not applied: points stay in the file's frame. Nothing is allocated for
//! more points than the file's bytes can hold.
//!
//! Writing: `FIELDS x y z intensity [ring] [reflectivity]`, `F4` coordinates and intensity,
//! `U2` ring and reflectivity, `VIEWPOINT 0 0 0 1 0 0 0` (identity), little-endian binary.

use super::codec::{self, CloudFileError, Encoding, Role, Scalar, Slots, Values};
use super::{CloudError, PointCloud};

/// The largest ratio of decompressed to compressed size LZF can reach (a 3-byte back
/// reference expands to at most 264 bytes).
const LZF_MAX_RATIO: usize = 88;

/// One field of the header.
#[derive(Debug, Clone)]
struct Field {
    name: String,
    scalar: Scalar,
    count: usize,
}

/// How the data section is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Data {
    Ascii,
    Binary,
    Compressed,
}

/// The header as read.
#[derive(Debug)]
struct Header {
    fields: Vec<Field>,
    slots: Slots,
    width: usize,
    height: usize,
    points: usize,
    data: Data,
    /// Byte offset of the data section.
    body: usize,
    /// Line number of the DATA line.
    data_line: usize,
    /// Bytes per point.
    record: usize,
}

const KEYWORDS: [&str; 10] = [
    "VERSION",
    "FIELDS",
    "SIZE",
    "TYPE",
    "COUNT",
    "WIDTH",
    "HEIGHT",
    "VIEWPOINT",
    "POINTS",
    "DATA",
];

fn declared(message: impl std::fmt::Display) -> String {
    format!("malformed PCD headers (declared count ≠ data): {message}")
}

fn parse_header(file: &str, bytes: &[u8]) -> Result<Header, CloudFileError> {
    let mut seen: [Option<(usize, Vec<String>)>; 10] = Default::default();
    let mut body = None;
    for (number, raw, start) in codec::lines_from(bytes, 0, 0) {
        let line = codec::text(file, number, raw)?.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut tokens = line.split_whitespace();
        let Some(key) = tokens.next() else { continue };
        let upper = key.to_ascii_uppercase();
        let upper = if upper == "COLUMNS" {
            "FIELDS"
        } else {
            upper.as_str()
        };
        let Some(k) = KEYWORDS.iter().position(|w| *w == upper) else {
            return Err(CloudFileError::line(
                file,
                number,
                format!(
                    "unknown PCD header entry '{key}'; allowed: {} (and # comments)",
                    KEYWORDS.join(" ")
                ),
            ));
        };
        if seen[k].is_some() {
            return Err(CloudFileError::line(
                file,
                number,
                format!("{} appears twice; allowed: once", KEYWORDS[k]),
            ));
        }
        seen[k] = Some((number, tokens.map(str::to_string).collect()));
        if k == 9 {
            body = Some(
                start + raw.len() + 1 + usize::from(bytes.get(start + raw.len()) == Some(&b'\r')),
            );
            break;
        }
    }
    let Some(body) = body else {
        return Err(CloudFileError::file(
            file,
            "the header ends without a DATA line; allowed: a PCD v0.7 header ending in DATA ascii|binary|binary_compressed",
        ));
    };
    let body = body.min(bytes.len());
    let get = |k: usize| seen[k].as_ref();
    let required = |k: usize| {
        get(k).ok_or_else(|| {
            CloudFileError::file(file, format!("the header has no {} entry; allowed: a PCD v0.7 header with FIELDS SIZE TYPE WIDTH POINTS DATA", KEYWORDS[k]))
        })
    };

    let (fields_line, names) = required(1)?;
    if names.is_empty() {
        return Err(CloudFileError::line(
            file,
            *fields_line,
            "FIELDS names no field; allowed: field names such as x y z intensity",
        ));
    }
    let n = names.len();
    let list = |k: usize, default: Option<&str>| -> Result<(usize, Vec<String>), CloudFileError> {
        let (line, tokens) = match (get(k), default) {
            (Some((line, tokens)), _) => (*line, tokens.clone()),
            (None, Some(d)) => (*fields_line, vec![d.to_string(); n]),
            (None, None) => return Err(required(k).unwrap_err()),
        };
        if tokens.len() != n {
            return Err(CloudFileError::line(
                file,
                line,
                format!(
                    "{} has {} entries but FIELDS names {n}; allowed: one per field",
                    KEYWORDS[k],
                    tokens.len()
                ),
            ));
        }
        Ok((line, tokens))
    };
    let (size_line, sizes) = list(2, None)?;
    let (type_line, types) = list(3, None)?;
    let (count_line, counts) = list(4, Some("1"))?;

    let mut fields = Vec::with_capacity(n);
    let mut slots = Slots::default();
    let mut record = 0usize;
    for (i, name) in names.iter().enumerate() {
        let size: usize = sizes[i].parse().map_err(|_| {
            CloudFileError::line(
                file,
                size_line,
                format!(
                    "SIZE of field '{name}' is '{}'; allowed: 1, 2, 4 or 8",
                    sizes[i]
                ),
            )
        })?;
        let scalar = match (types[i].as_str(), size) {
            ("F", 4) => Scalar::F32,
            ("F", 8) => Scalar::F64,
            ("U", 1) => Scalar::U8,
            ("U", 2) => Scalar::U16,
            ("U", 4) => Scalar::U32,
            ("U", 8) => Scalar::U64,
            ("I", 1) => Scalar::I8,
            ("I", 2) => Scalar::I16,
            ("I", 4) => Scalar::I32,
            ("I", 8) => Scalar::I64,
            (t, s) => {
                return Err(CloudFileError::line(
                    file,
                    type_line,
                    format!(
                        "field '{name}' has TYPE {t} SIZE {s}; allowed: F4 F8 U1 U2 U4 U8 I1 I2 I4 I8"
                    ),
                ));
            }
        };
        let count: usize = counts[i].parse().ok().filter(|c| *c >= 1).ok_or_else(|| {
            CloudFileError::line(
                file,
                count_line,
                format!(
                    "COUNT of field '{name}' is '{}'; allowed: integers ≥ 1",
                    counts[i]
                ),
            )
        })?;
        if let Some(role) = Role::of(name) {
            if count != 1 {
                return Err(CloudFileError::line(
                    file,
                    count_line,
                    format!(
                        "field '{name}' has COUNT {count}; allowed: COUNT 1 for the {} field",
                        role.name()
                    ),
                ));
            }
            slots
                .assign(role, i, name)
                .map_err(|m| CloudFileError::line(file, *fields_line, m))?;
        }
        record = size
            .checked_mul(count)
            .and_then(|b| record.checked_add(b))
            .ok_or_else(|| CloudFileError::line(file, count_line, "the point record is too large; allowed: COUNT × SIZE summing to what fits in memory"))?;
        fields.push(Field {
            name: name.clone(),
            scalar,
            count,
        });
    }
    slots
        .require()
        .map_err(|m| CloudFileError::line(file, *fields_line, m))?;

    let number = |k: usize, default: Option<usize>| -> Result<usize, CloudFileError> {
        match (get(k), default) {
            (Some((line, tokens)), _) => match tokens.as_slice() {
                [t] => t.parse().map_err(|_| {
                    CloudFileError::line(
                        file,
                        *line,
                        format!("{} is '{t}'; allowed: an integer ≥ 0", KEYWORDS[k]),
                    )
                }),
                _ => Err(CloudFileError::line(
                    file,
                    *line,
                    format!(
                        "{} has {} values; allowed: one integer ≥ 0",
                        KEYWORDS[k],
                        tokens.len()
                    ),
                )),
            },
            (None, Some(d)) => Ok(d),
            (None, None) => Err(required(k).unwrap_err()),
        }
    };
    let width = number(5, None)?;
    let height = number(6, Some(1))?;
    let grid = width.checked_mul(height).ok_or_else(|| {
        CloudFileError::file(file, format!("WIDTH × HEIGHT = {width} × {height} overflows; allowed: a point count that fits in memory"))
    })?;
    let points = number(8, Some(grid))?;
    if points != grid {
        let line = get(8).map_or(0, |(l, _)| *l);
        return Err(CloudFileError::line(
            file,
            line,
            declared(format!(
                "POINTS {points} but WIDTH × HEIGHT = {width} × {height} = {grid}; allowed: POINTS = WIDTH × HEIGHT"
            )),
        ));
    }
    if let Some((line, tokens)) = get(7)
        && (tokens.len() != 7 || tokens.iter().any(|t| t.parse::<f64>().is_err()))
    {
        return Err(CloudFileError::line(
            file,
            *line,
            "VIEWPOINT is not 7 numbers; allowed: tx ty tz qw qx qy qz (e.g. 0 0 0 1 0 0 0)",
        ));
    }
    let (data_line, data) = required(9)?;
    let data = match data.as_slice() {
        [d] if d.eq_ignore_ascii_case("ascii") => Data::Ascii,
        [d] if d.eq_ignore_ascii_case("binary") => Data::Binary,
        [d] if d.eq_ignore_ascii_case("binary_compressed") => Data::Compressed,
        _ => {
            return Err(CloudFileError::line(
                file,
                *data_line,
                format!(
                    "DATA is '{}'; allowed: ascii, binary, binary_compressed",
                    data.join(" ")
                ),
            ));
        }
    };
    Ok(Header {
        fields,
        slots,
        width,
        height,
        points,
        data,
        body,
        data_line: *data_line,
        record,
    })
}

/// Reads a PCD file's bytes; `file` names it in errors. The cloud is checked with
/// [`PointCloud::validate`].
pub fn parse(file: &str, bytes: &[u8]) -> Result<PointCloud, CloudFileError> {
    let h = parse_header(file, bytes)?;
    let points = match h.data {
        Data::Ascii => read_ascii(file, bytes, &h)?,
        Data::Binary => read_binary(file, bytes, &h)?,
        Data::Compressed => read_compressed(file, bytes, &h)?,
    };
    codec::finish(file, points, h.width, h.height, h.slots.fields())
}

fn read_ascii(
    file: &str,
    bytes: &[u8],
    h: &Header,
) -> Result<Vec<super::CloudPoint>, CloudFileError> {
    let values: usize = h.fields.iter().map(|f| f.count).sum();
    // Each point's line holds `values` tokens and separators: at least 2 × values − 1 bytes.
    let min_line = (2 * values).saturating_sub(1).max(1);
    let mut points = Vec::with_capacity(h.points.min((bytes.len() - h.body) / min_line + 1));
    let roles: Vec<Option<usize>> = (0..h.fields.len()).map(|i| h.slots.role_of(i)).collect();
    for (number, raw, _) in codec::lines_from(bytes, h.body, h.data_line) {
        let line = codec::text(file, number, raw)?.trim();
        if line.is_empty() {
            continue;
        }
        if points.len() == h.points {
            return Err(CloudFileError::line(
                file,
                number,
                declared(format!(
                    "POINTS {} but the data has more lines; allowed: exactly POINTS data lines",
                    h.points
                )),
            ));
        }
        let mut tokens = line.split_whitespace();
        let mut v: Values = [0.0; 6];
        let mut found = 0usize;
        for (field, role) in h.fields.iter().zip(&roles) {
            for _ in 0..field.count {
                let Some(token) = tokens.next() else {
                    return Err(CloudFileError::line(
                        file,
                        number,
                        format!(
                            "{found} values but the header declares {values}; allowed: one value per field and count"
                        ),
                    ));
                };
                found += 1;
                if let Some(r) = role {
                    v[*r] = field.scalar.parse(token).ok_or_else(|| {
                        CloudFileError::line(
                            file,
                            number,
                            format!(
                                "field '{}' value '{token}' is not a {}; allowed: {}",
                                field.name,
                                type_name(field.scalar),
                                allowed(field.scalar)
                            ),
                        )
                    })?;
                }
            }
        }
        if tokens.next().is_some() {
            return Err(CloudFileError::line(
                file,
                number,
                format!(
                    "more than the {values} values the header declares; allowed: one value per field and count"
                ),
            ));
        }
        points.push(codec::make_point(&v).map_err(|m| CloudFileError::line(file, number, m))?);
    }
    if points.len() != h.points {
        return Err(CloudFileError::file(
            file,
            declared(format!(
                "POINTS {} but the data holds {} points",
                h.points,
                points.len()
            )),
        ));
    }
    Ok(points)
}

fn type_name(s: Scalar) -> &'static str {
    match s {
        Scalar::I8 => "I1 integer",
        Scalar::U8 => "U1 integer",
        Scalar::I16 => "I2 integer",
        Scalar::U16 => "U2 integer",
        Scalar::I32 => "I4 integer",
        Scalar::U32 => "U4 integer",
        Scalar::I64 => "I8 integer",
        Scalar::U64 => "U8 integer",
        Scalar::F32 => "F4 number",
        Scalar::F64 => "F8 number",
    }
}

fn allowed(s: Scalar) -> &'static str {
    if s.is_integer() {
        "an integer in the type's range"
    } else {
        "a decimal number, nan or inf"
    }
}

/// Bytes of data needed for the header's points, or the error saying they overflow.
fn data_size(file: &str, h: &Header) -> Result<usize, CloudFileError> {
    h.points.checked_mul(h.record).ok_or_else(|| {
        CloudFileError::file(
            file,
            declared(format!(
                "POINTS {} × {} bytes per point overflows; allowed: what the file holds",
                h.points, h.record
            )),
        )
    })
}

/// Decodes the points of row-major (`binary`) or column-major (`binary_compressed`) data.
fn decode(data: &[u8], h: &Header, columns: bool) -> Result<Vec<super::CloudPoint>, String> {
    // Offset of each used field: within the record (rows) or of its column (columns).
    let mut offsets = [(0usize, Scalar::F32); 6];
    let mut at = 0usize;
    for (i, f) in h.fields.iter().enumerate() {
        if let Some(r) = h.slots.role_of(i) {
            offsets[r] = (at, f.scalar);
        }
        let bytes = f.scalar.size() * f.count;
        at += if columns { bytes * h.points } else { bytes };
    }
    let used: Vec<(usize, usize, Scalar, usize)> = (0..6)
        .filter(|r| h.slots.0[*r].is_some())
        .map(|r| {
            let (off, s) = offsets[r];
            let stride = if columns { s.size() } else { h.record };
            (r, off, s, stride)
        })
        .collect();
    let mut points = Vec::with_capacity(h.points);
    for i in 0..h.points {
        let mut v: Values = [0.0; 6];
        for &(r, off, s, stride) in &used {
            let start = off + i * stride;
            v[r] = s.read(&data[start..start + s.size()], false);
        }
        points.push(codec::make_point(&v).map_err(|m| format!("point {i}: {m}"))?);
    }
    Ok(points)
}

fn read_binary(
    file: &str,
    bytes: &[u8],
    h: &Header,
) -> Result<Vec<super::CloudPoint>, CloudFileError> {
    let need = data_size(file, h)?;
    let have = bytes.len() - h.body;
    if have != need {
        return Err(CloudFileError::byte(
            file,
            h.body,
            declared(format!(
                "POINTS {} × {} bytes per point = {need} bytes but the file holds {have} bytes of binary data",
                h.points, h.record
            )),
        ));
    }
    decode(&bytes[h.body..], h, false).map_err(|m| CloudFileError::byte(file, h.body, m))
}

fn read_compressed(
    file: &str,
    bytes: &[u8],
    h: &Header,
) -> Result<Vec<super::CloudPoint>, CloudFileError> {
    let need = data_size(file, h)?;
    let body = &bytes[h.body..];
    if body.len() < 8 {
        return Err(CloudFileError::byte(
            file,
            h.body,
            format!(
                "binary_compressed data holds {} bytes; allowed: at least the 8-byte compressed and uncompressed sizes",
                body.len()
            ),
        ));
    }
    let compressed = u32::from_le_bytes([body[0], body[1], body[2], body[3]]) as usize;
    let uncompressed = u32::from_le_bytes([body[4], body[5], body[6], body[7]]) as usize;
    if uncompressed != need {
        return Err(CloudFileError::byte(
            file,
            h.body + 4,
            declared(format!(
                "binary_compressed uncompressed size {uncompressed} bytes but POINTS {} × {} bytes per point = {need}",
                h.points, h.record
            )),
        ));
    }
    if body.len() - 8 != compressed {
        return Err(CloudFileError::byte(
            file,
            h.body,
            declared(format!(
                "binary_compressed compressed size {compressed} bytes but the file holds {} bytes after the sizes",
                body.len() - 8
            )),
        ));
    }
    if need == 0 {
        return Ok(Vec::new());
    }
    if compressed == 0 || need / compressed > LZF_MAX_RATIO {
        return Err(CloudFileError::byte(
            file,
            h.body,
            format!(
                "binary_compressed: {compressed} compressed bytes cannot hold {need} bytes; allowed: LZF data (at most {LZF_MAX_RATIO} × expansion)"
            ),
        ));
    }
    let data = lzf::decompress(&body[8..], need).map_err(|e| {
        CloudFileError::byte(file, h.body + 8, format!("binary_compressed data is not valid LZF ({e:?}); allowed: LZF-compressed point data"))
    })?;
    if data.len() != need {
        return Err(CloudFileError::byte(
            file,
            h.body + 8,
            declared(format!(
                "binary_compressed data decompresses to {} bytes but POINTS × record = {need}",
                data.len()
            )),
        ));
    }
    decode(&data, h, true).map_err(|m| CloudFileError::byte(file, h.body + 8, m))
}

/// The header we write, up to and including the DATA line.
fn header(cloud: &PointCloud, data: &str) -> String {
    let mut names = vec!["x", "y", "z", "intensity"];
    let mut sizes = vec!["4"; 4];
    let mut types = vec!["F"; 4];
    for (present, name) in [
        (cloud.fields.ring, "ring"),
        (cloud.fields.reflectivity, "reflectivity"),
    ] {
        if present {
            names.push(name);
            sizes.push("2");
            types.push("U");
        }
    }
    let counts = vec!["1"; names.len()];
    format!(
        "# .PCD v0.7 - Point Cloud Data file format (artuga; metres)\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\nWIDTH {}\nHEIGHT {}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA {data}\n",
        names.join(" "),
        sizes.join(" "),
        types.join(" "),
        counts.join(" "),
        cloud.width,
        cloud.height,
        cloud.points.len()
    )
}

/// Appends one point's record, little-endian, row layout.
fn push_record(out: &mut Vec<u8>, cloud: &PointCloud, p: &super::CloudPoint) {
    for c in p.position {
        out.extend_from_slice(&c.to_le_bytes());
    }
    out.extend_from_slice(&p.intensity.to_le_bytes());
    if cloud.fields.ring {
        out.extend_from_slice(&p.ring.to_le_bytes());
    }
    if cloud.fields.reflectivity {
        out.extend_from_slice(&p.reflectivity.to_le_bytes());
    }
}

/// The PCD bytes of `cloud` (checked with [`PointCloud::validate`] first), ASCII or binary.
/// Deterministic: the same cloud gives the same bytes.
pub fn to_bytes(cloud: &PointCloud, encoding: Encoding) -> Result<Vec<u8>, CloudError> {
    cloud.validate()?;
    match encoding {
        Encoding::Ascii => {
            let mut text = header(cloud, "ascii");
            text.reserve(cloud.points.len() * 40);
            for p in &cloud.points {
                for (k, c) in p.position.iter().enumerate() {
                    if k > 0 {
                        text.push(' ');
                    }
                    codec::push_f32(&mut text, *c);
                }
                text.push(' ');
                codec::push_f32(&mut text, p.intensity);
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
            let mut out = header(cloud, "binary").into_bytes();
            for p in &cloud.points {
                push_record(&mut out, cloud, p);
            }
            Ok(out)
        }
    }
}

/// The `binary_compressed` PCD bytes of `cloud` (checked first): the fields column by column,
/// LZF-compressed (stored as LZF literal runs where LZF cannot shrink the data, which every LZF
/// reader accepts). Deterministic.
pub fn to_bytes_compressed(cloud: &PointCloud) -> Result<Vec<u8>, CloudError> {
    cloud.validate()?;
    let mut columns: Vec<u8> = Vec::new();
    for k in 0..3 {
        for p in &cloud.points {
            columns.extend_from_slice(&p.position[k].to_le_bytes());
        }
    }
    for p in &cloud.points {
        columns.extend_from_slice(&p.intensity.to_le_bytes());
    }
    if cloud.fields.ring {
        for p in &cloud.points {
            columns.extend_from_slice(&p.ring.to_le_bytes());
        }
    }
    if cloud.fields.reflectivity {
        for p in &cloud.points {
            columns.extend_from_slice(&p.reflectivity.to_le_bytes());
        }
    }
    let packed = lzf::compress(&columns).unwrap_or_else(|_| lzf_literals(&columns));
    let mut out = header(cloud, "binary_compressed").into_bytes();
    out.extend_from_slice(&(packed.len() as u32).to_le_bytes());
    out.extend_from_slice(&(columns.len() as u32).to_le_bytes());
    out.extend_from_slice(&packed);
    Ok(out)
}

/// `data` as LZF literal runs only (control byte n − 1, then n ≤ 32 bytes).
fn lzf_literals(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() + data.len() / 32 + 1);
    for chunk in data.chunks(32) {
        out.push((chunk.len() - 1) as u8);
        out.extend_from_slice(chunk);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::cloud::test_clouds;

    #[test]
    fn round_trips_are_bit_exact_for_every_encoding_shape_and_field_set() {
        for cloud in test_clouds() {
            for (name, bytes) in [
                ("ascii", to_bytes(&cloud, Encoding::Ascii).unwrap()),
                ("binary", to_bytes(&cloud, Encoding::Binary).unwrap()),
                ("compressed", to_bytes_compressed(&cloud).unwrap()),
            ] {
                let back = parse("t.pcd", &bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
                crate::formats::cloud::assert_bit_equal(&cloud, &back, name);
                assert_eq!(bytes, to_bytes_again(&cloud, name), "{name}: deterministic");
            }
        }
    }

    fn to_bytes_again(cloud: &PointCloud, name: &str) -> Vec<u8> {
        match name {
            "ascii" => to_bytes(cloud, Encoding::Ascii).unwrap(),
            "binary" => to_bytes(cloud, Encoding::Binary).unwrap(),
            _ => to_bytes_compressed(cloud).unwrap(),
        }
    }

    #[test]
    fn literal_runs_are_valid_lzf() {
        let data: Vec<u8> = (0..100u32).map(|i| (i * 37 % 251) as u8).collect();
        assert_eq!(
            lzf::decompress(&lzf_literals(&data), data.len()).unwrap(),
            data
        );
    }

    const HEAD: &str =
        "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n";

    fn err(text: &str) -> String {
        parse("c.pcd", text.as_bytes()).unwrap_err().to_string()
    }

    #[test]
    fn reads_any_field_order_extra_fields_aliases_and_integer_types() {
        let text = "# comment\nFIELDS _ signal rgb z y x ring\nSIZE 4 2 4 8 4 4 1\nTYPE F U U F F F U\nCOUNT 3 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 500 7 3.5 2 1 4\n0 0 0 65535 7 -1 -2 -3 63 \n";
        let c = parse("c.pcd", text.as_bytes()).unwrap();
        assert_eq!(c.points[0].position, [1.0, 2.0, 3.5]);
        assert_eq!(c.points[0].intensity, 500.0);
        assert_eq!(c.points[0].ring, 4);
        assert_eq!(c.points[1].position, [-3.0, -2.0, -1.0]);
        assert_eq!(c.points[1].intensity, 65535.0);
        assert!(c.fields.ring && !c.fields.reflectivity);
    }

    #[test]
    fn malformed_files_give_one_line_errors_naming_what_is_wrong() {
        let cases: &[(String, &str)] = &[
            (format!("{HEAD}WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3 4\n1 2 3 4\n"), "c.pcd: malformed PCD headers (declared count ≠ data): POINTS 3 but the data holds 2 points"),
            (format!("{HEAD}WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 4\n1 2 3 4\n"), "c.pcd: line 11: malformed PCD headers (declared count ≠ data): POINTS 1 but the data has more lines"),
            (format!("{HEAD}WIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n"), "c.pcd: line 8: malformed PCD headers (declared count ≠ data): POINTS 3 but WIDTH × HEIGHT = 2 × 2 = 4"),
            (format!("{HEAD}WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 x 4\n"), "c.pcd: line 10: field 'z' value 'x' is not a F4 number"),
            (format!("{HEAD}WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n"), "c.pcd: line 10: 3 values but the header declares 4"),
            (format!("{HEAD}WIDTH 1\nPOINTS 1\nDATA lzma\n"), "c.pcd: line 8: DATA is 'lzma'; allowed: ascii, binary, binary_compressed"),
            ("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n".to_string(), "c.pcd: line 1: no intensity field; allowed names: x, y, z; intensity (or signal"),
            ("FIELDS x y z intensity\nSIZE 4 4 4 2\nTYPE F F F F\nWIDTH 1\nDATA ascii\n".to_string(), "c.pcd: line 3: field 'intensity' has TYPE F SIZE 2; allowed: F4 F8"),
            ("FIELDS x y z intensity\nSIZE 4 4 4\nTYPE F F F F\nWIDTH 1\nDATA ascii\n".to_string(), "c.pcd: line 2: SIZE has 3 entries but FIELDS names 4"),
            (format!("{HEAD}WIDTH 1\nDATA ascii\nnan 0 0 1\n"), "c.pcd: cloud: point 0 has a non-finite x"),
            (format!("{HEAD}WIDTH 1\nDATA ascii\n1 1 inf 1\n"), "c.pcd: cloud: point 0 has a non-finite z"),
            (format!("{HEAD}WIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n"), "c.pcd: cloud: no points with a return"),
            (format!("{HEAD}FOO 1\nWIDTH 1\nDATA ascii\n"), "c.pcd: line 6: unknown PCD header entry 'FOO'"),
            (format!("{HEAD}WIDTH 1\nPOINTS 1\n"), "c.pcd: the header ends without a DATA line"),
            (format!("{HEAD}WIDTH 1000000\nHEIGHT 1000000\nPOINTS 1000000000000\nDATA binary\n\0\0\0\0"), "c.pcd: byte 137: malformed PCD headers (declared count ≠ data): POINTS 1000000000000 × 16 bytes per point = 16000000000000 bytes but the file holds 4 bytes of binary data"),
            (format!("{HEAD}WIDTH 4294967295\nHEIGHT 4294967295\nDATA binary\n"), "c.pcd: malformed PCD headers (declared count ≠ data): POINTS 18446744065119617025 × 16 bytes per point overflows"),
            (format!("{HEAD}WIDTH 1\nDATA binary_compressed\n\x05\0\0\0\x10\0\0\0ab"), "c.pcd: byte 106: malformed PCD headers (declared count ≠ data): binary_compressed compressed size 5 bytes but the file holds 2 bytes after the sizes"),
            (format!("{HEAD}WIDTH 1\nDATA binary_compressed\n\x05\0\0\0\x11\0\0\0abcde"), "c.pcd: byte 110: malformed PCD headers (declared count ≠ data): binary_compressed uncompressed size 17 bytes but POINTS 1 × 16 bytes per point = 16"),
            (format!("{HEAD}WIDTH 1\nDATA binary_compressed\n\x02\0\0\0\x10\0\0\0\x20\x05"), "c.pcd: byte 114: binary_compressed data is not valid LZF"),
            ("FIELDS x y z intensity ring\nSIZE 4 4 4 4 4\nTYPE F F F F F\nWIDTH 1\nDATA ascii\n1 2 3 4 2.5\n".to_string(), "c.pcd: line 6: ring value 2.5 is not allowed; allowed: integers 0–65535"),
        ];
        for (text, want) in cases {
            let got = err(text);
            assert!(got.starts_with(want), "got: {got}\nwant: {want}");
            assert!(!got.contains('\n'), "one line: {got}");
        }
    }

    #[test]
    fn truncated_binary_data_is_an_error_at_the_data_offset() {
        let cloud = &test_clouds()[0];
        let bytes = to_bytes(cloud, Encoding::Binary).unwrap();
        for cut in [1, 7, 16] {
            let e = parse("t.pcd", &bytes[..bytes.len() - cut]).unwrap_err();
            assert!(e.message.contains("declared count ≠ data"), "{e}");
            assert!(matches!(e.position, Some(codec::Position::Byte(_))), "{e}");
        }
    }

    #[test]
    fn nan_intensity_of_organised_no_return_points_reads_as_zero() {
        let text = format!("{HEAD}WIDTH 1\nHEIGHT 2\nDATA ascii\nnan nan nan nan\n1 2 3 4\n");
        let c = parse("c.pcd", text.as_bytes()).unwrap();
        assert!(!c.points[0].is_return());
        assert_eq!(c.points[0].intensity, 0.0);
        assert_eq!((c.width, c.height), (1, 2));
    }
}

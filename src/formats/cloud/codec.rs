//! What the PCD, PLY and CSV readers and writers share: the file error, the scalar types of the
//! binary formats, the names a field may go by, and the assembly of a read point.

use super::{CloudPoint, Fields, PointCloud};
use std::fmt;

/// Where in a file a reading error is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Position {
    /// 1-based line (text headers and text data).
    Line(usize),
    /// 0-based byte offset from the start of the file (binary data).
    Byte(usize),
}

/// Why a point-cloud file could not be read or written: one line naming the file, the position
/// where there is one, the field and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct CloudFileError {
    /// The file (as given by the caller).
    pub file: String,
    /// Where in the file, when known.
    pub position: Option<Position>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for CloudFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.position {
            Some(Position::Line(line)) => write!(f, "{}: line {line}: {}", self.file, self.message),
            Some(Position::Byte(byte)) => write!(f, "{}: byte {byte}: {}", self.file, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for CloudFileError {}

impl CloudFileError {
    /// An error about the whole file.
    pub(crate) fn file(file: &str, message: impl Into<String>) -> CloudFileError {
        CloudFileError {
            file: file.to_string(),
            position: None,
            message: message.into(),
        }
    }

    /// An error at a 1-based line.
    pub(crate) fn line(file: &str, line: usize, message: impl Into<String>) -> CloudFileError {
        CloudFileError {
            file: file.to_string(),
            position: Some(Position::Line(line)),
            message: message.into(),
        }
    }

    /// An error at a 0-based byte offset.
    pub(crate) fn byte(file: &str, byte: usize, message: impl Into<String>) -> CloudFileError {
        CloudFileError {
            file: file.to_string(),
            position: Some(Position::Byte(byte)),
            message: message.into(),
        }
    }
}

/// How a written file encodes its points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// Text: every value in the shortest decimal form that reads back to the same `f32`
    /// (Rust's `Display`, so an ASCII round trip is bit-exact), `nan` for no-return points.
    Ascii,
    /// Little-endian binary (PCD `binary`, PLY `binary_little_endian`); not for CSV.
    Binary,
}

/// A scalar type of the binary formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    /// Bytes per value.
    pub(crate) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    /// Whether the type holds integers.
    pub(crate) fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// Decodes one value from `b` (`b.len() >= self.size()`); `f32` values convert exactly.
    pub(crate) fn read(self, b: &[u8], big_endian: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                if big_endian {
                    <$t>::from_be_bytes(a) as f64
                } else {
                    <$t>::from_le_bytes(a) as f64
                }
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => get!(i16, 2),
            Scalar::U16 => get!(u16, 2),
            Scalar::I32 => get!(i32, 4),
            Scalar::U32 => get!(u32, 4),
            Scalar::I64 => get!(i64, 8),
            Scalar::U64 => get!(u64, 8),
            Scalar::F32 => get!(f32, 4),
            Scalar::F64 => get!(f64, 8),
        }
    }

    /// Parses one text value of this type (`f32` directly, so no double rounding); `None` when
    /// the text is not a value of the type (integers out of range, fractions in integer fields).
    pub(crate) fn parse(self, token: &str) -> Option<f64> {
        let int = |lo: i64, hi: i64| -> Option<f64> {
            let v: i64 = token.parse().ok()?;
            (lo..=hi).contains(&v).then_some(v as f64)
        };
        match self {
            Scalar::I8 => int(i8::MIN as i64, i8::MAX as i64),
            Scalar::U8 => int(0, u8::MAX as i64),
            Scalar::I16 => int(i16::MIN as i64, i16::MAX as i64),
            Scalar::U16 => int(0, u16::MAX as i64),
            Scalar::I32 => int(i32::MIN as i64, i32::MAX as i64),
            Scalar::U32 => int(0, u32::MAX as i64),
            Scalar::I64 => int(i64::MIN, i64::MAX),
            Scalar::U64 => token.parse::<u64>().ok().map(|v| v as f64),
            Scalar::F32 => token.parse::<f32>().ok().map(f64::from),
            Scalar::F64 => token.parse::<f64>().ok(),
        }
    }
}

/// The values of a point the clouds keep, indexed by [`Role`].
pub(crate) type Values = [f64; 6];

/// What a file field means to us.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Role {
    X = 0,
    Y = 1,
    Z = 2,
    Intensity = 3,
    Ring = 4,
    Reflectivity = 5,
}

/// The field names each role is recognised by (case-insensitive).
pub(crate) const NAMES: &str = "x, y, z; intensity (or signal, scalar_intensity; without one, reflectivity); optional ring (or scalar_ring), reflectivity (or scalar_reflectivity)";

impl Role {
    /// The role of a field name, if we use it: `intensity` also as Ouster's `signal` and
    /// Open3D/CloudCompare's `scalar_intensity`; `ring`/`reflectivity` also with `scalar_`.
    pub(crate) fn of(name: &str) -> Option<Role> {
        let lower = name.trim().to_ascii_lowercase();
        Some(match lower.as_str() {
            "x" => Role::X,
            "y" => Role::Y,
            "z" => Role::Z,
            "intensity" | "signal" | "scalar_intensity" => Role::Intensity,
            "ring" | "scalar_ring" => Role::Ring,
            "reflectivity" | "scalar_reflectivity" => Role::Reflectivity,
            _ => return None,
        })
    }

    /// Our name of the role.
    pub(crate) fn name(self) -> &'static str {
        ["x", "y", "z", "intensity", "ring", "reflectivity"][self as usize]
    }
}

/// Which file field (by index) holds each role.
#[derive(Debug, Clone, Default)]
pub(crate) struct Slots(pub(crate) [Option<usize>; 6]);

impl Slots {
    /// Records that field `index`, named `name`, holds `role`; an error when another does.
    pub(crate) fn assign(&mut self, role: Role, index: usize, name: &str) -> Result<(), String> {
        if self.0[role as usize].is_some() {
            return Err(format!(
                "field '{name}' is a second {} field; allowed: one field per value ({NAMES})",
                role.name()
            ));
        }
        self.0[role as usize] = Some(index);
        Ok(())
    }

    /// An error naming the first missing required field. The return strength is the
    /// `intensity` a driver writes (Ouster's ROS driver: the signal, photon counts; Velodyne's
    /// and Hesai's: the calibrated reflectivity, 0–255; Livox's `PointXYZI`: its reflectivity)
    /// or Ouster's `signal`; a file with neither but a `reflectivity` field (Livox's
    /// `CustomMsg` points, an Ouster export without signal) takes its reflectivity as the
    /// return strength, and then has no separate reflectivity field.
    pub(crate) fn require(&mut self) -> Result<(), String> {
        if self.0[Role::Intensity as usize].is_none() {
            self.0[Role::Intensity as usize] = self.0[Role::Reflectivity as usize].take();
        }
        for role in [Role::X, Role::Y, Role::Z, Role::Intensity] {
            if self.0[role as usize].is_none() {
                return Err(format!("no {} field; allowed names: {NAMES}", role.name()));
            }
        }
        Ok(())
    }

    /// The role held by field `index`, if any.
    pub(crate) fn role_of(&self, index: usize) -> Option<usize> {
        self.0.iter().position(|s| *s == Some(index))
    }

    /// The optional fields present.
    pub(crate) fn fields(&self) -> Fields {
        Fields {
            ring: self.0[Role::Ring as usize].is_some(),
            reflectivity: self.0[Role::Reflectivity as usize].is_some(),
        }
    }
}

/// A point from its values; ring and reflectivity must be integers 0–65535.
pub(crate) fn make_point(v: &Values) -> Result<CloudPoint, String> {
    let small = |role: Role| -> Result<u16, String> {
        let x = v[role as usize];
        if x.fract() == 0.0 && (0.0..=65535.0).contains(&x) {
            Ok(x as u16)
        } else {
            Err(format!(
                "{} value {x} is not allowed; allowed: integers 0–65535",
                role.name()
            ))
        }
    };
    Ok(CloudPoint {
        position: [v[0] as f32, v[1] as f32, v[2] as f32],
        intensity: v[3] as f32,
        ring: small(Role::Ring)?,
        reflectivity: small(Role::Reflectivity)?,
    })
}

/// The cloud of read points, checked with [`PointCloud::validate`]. In an organised cloud a
/// no-return point (all-NaN position) with a non-finite intensity gets intensity 0 (PCL files
/// often store NaN there; the value has no meaning without a return).
pub(crate) fn finish(
    file: &str,
    mut points: Vec<CloudPoint>,
    width: usize,
    height: usize,
    fields: Fields,
) -> Result<PointCloud, CloudFileError> {
    if height > 1 {
        for p in &mut points {
            if p.position.iter().all(|c| c.is_nan()) && !p.intensity.is_finite() {
                p.intensity = 0.0;
            }
        }
    }
    let cloud = PointCloud {
        points,
        width,
        height,
        fields,
    };
    cloud
        .validate()
        .map_err(|e| CloudFileError::file(file, e.to_string()))?;
    Ok(cloud)
}

/// Appends `v` as text that reads back to the same `f32` (`nan`, `inf`, `-inf` for the
/// non-finite values, as PCL and C's `strtof` spell them).
pub(crate) fn push_f32(out: &mut String, v: f32) {
    use std::fmt::Write;
    if v.is_nan() {
        out.push_str("nan");
    } else if v.is_infinite() {
        out.push_str(if v > 0.0 { "inf" } else { "-inf" });
    } else {
        let _ = write!(out, "{v}");
    }
}

/// The lines of `bytes` from `at`: (1-based line number, line without `\n`/`\r\n`, offset of
/// the line's first byte).
pub(crate) fn lines_from(
    bytes: &[u8],
    at: usize,
    first_line: usize,
) -> impl Iterator<Item = (usize, &[u8], usize)> {
    let mut pos = at.min(bytes.len());
    let mut number = first_line;
    std::iter::from_fn(move || {
        if pos >= bytes.len() {
            return None;
        }
        let start = pos;
        let end = bytes[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |k| start + k);
        pos = end + 1;
        number += 1;
        let mut line = &bytes[start..end];
        if let Some(stripped) = line.strip_suffix(b"\r") {
            line = stripped;
        }
        Some((number, line, start))
    })
}

/// `bytes` as text, or an error at `line`.
pub(crate) fn text<'a>(
    file: &str,
    line: usize,
    bytes: &'a [u8],
) -> Result<&'a str, CloudFileError> {
    std::str::from_utf8(bytes)
        .map_err(|_| CloudFileError::line(file, line, "the line is not UTF-8 text; allowed: text"))
}

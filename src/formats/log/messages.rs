//! The ROS messages a flight's sensors publish, decoded into our types: `sensor_msgs/Image`
//! and `CompressedImage` (an `image::DynamicImage`, which [`crate::formats::image`] turns into
//! the detector's gray view exactly as it does a file), `PointCloud2` (a [`PointCloud`], its
//! fields found by the names the cloud files use), `CameraInfo` (a [`Camera`]) and
//! `tf2_msgs/TFMessage` (transforms between frames).
//!
//! Type names are accepted in both spellings, ROS 2's `sensor_msgs/msg/Image` and ROS 1's
//! `sensor_msgs/Image`; the fields are the same in both, read by [`wire`](super::wire).

use super::wire::{Reader, Wire, WireError};
use crate::formats::cloud::PointCloud;
use crate::formats::cloud::codec::{Role, Scalar, Slots, Values, finish, make_point};
use crate::model::camera::Camera;
use crate::model::image::MAX_PIXELS;

/// The message types we decode, by their ROS 2 names without `/msg/`.
pub const IMAGE: &str = "sensor_msgs/Image";
/// A compressed camera frame.
pub const COMPRESSED_IMAGE: &str = "sensor_msgs/CompressedImage";
/// A LiDAR scan.
pub const POINT_CLOUD2: &str = "sensor_msgs/PointCloud2";
/// A camera's calibration.
pub const CAMERA_INFO: &str = "sensor_msgs/CameraInfo";
/// Transforms between frames.
pub const TF_MESSAGE: &str = "tf2_msgs/TFMessage";

/// A type name in ROS 1 form (`sensor_msgs/Image`, from `sensor_msgs/msg/Image` too).
pub fn ros1_name(type_name: &str) -> String {
    type_name.replacen("/msg/", "/", 1)
}

/// `std_msgs/Header`: when and in which frame (ROS 1's `seq` is read and dropped).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// The stamp: nanoseconds since the epoch (the sensor's time of the data).
    pub stamp_ns: i64,
    /// The frame the data is in.
    pub frame_id: String,
}

fn header(r: &mut Reader<'_>, wire: Wire) -> Result<Header, WireError> {
    if wire == Wire::Ros1 {
        r.u32("header.seq")?;
    }
    let stamp_ns = r.time_ns("header.stamp")?;
    let frame_id = r.string("header.frame_id")?;
    Ok(Header { stamp_ns, frame_id })
}

/// A decoded camera frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The message's header.
    pub header: Header,
    /// The pixels: 8-bit gray, 16-bit gray, RGB or RGBA.
    pub image: image::DynamicImage,
}

/// The `encoding`s of `sensor_msgs/Image` that are read.
pub const IMAGE_ENCODINGS: &str = "mono8, 8UC1, mono16, 16UC1, rgb8, bgr8, rgba8, bgra8, 8UC3 (as bgr8), bayer_rggb8, bayer_bggr8, bayer_gbrg8, bayer_grbg8";

/// Decodes a `sensor_msgs/Image`. Rows may be padded (`step` > width × bytes per pixel);
/// 16-bit data in either byte order (`is_bigendian`); Bayer mosaics are demosaiced by
/// averaging each 2 × 2 cell's samples of a colour (half resolution upsampled, enough for a
/// detector that reads luma).
pub fn image(wire: Wire, data: &[u8], type_name: &str) -> Result<Frame, WireError> {
    let mut r = Reader::new(wire, data, type_name)?;
    let header = header(&mut r, wire)?;
    let height = r.u32("height")?;
    let width = r.u32("width")?;
    let encoding = r.string("encoding")?;
    let big_endian = r.u8("is_bigendian")? != 0;
    let step = r.u32("step")? as usize;
    let pixels = r.bytes("data")?;
    if width < 2 || height < 2 || u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(r.error(
            "width",
            format!("{width}x{height} pixels; allowed: 2x2 up to {MAX_PIXELS} pixels"),
        ));
    }
    let bpp = match encoding.as_str() {
        "mono8" | "8UC1" => 1,
        "mono16" | "16UC1" => 2,
        "rgb8" | "bgr8" | "8UC3" => 3,
        "rgba8" | "bgra8" => 4,
        "bayer_rggb8" | "bayer_bggr8" | "bayer_gbrg8" | "bayer_grbg8" => 1,
        other => {
            return Err(r.error(
                "encoding",
                format!("'{other}' is not read; allowed: {IMAGE_ENCODINGS}"),
            ));
        }
    };
    let (w, h) = (width as usize, height as usize);
    if step < w * bpp {
        return Err(r.error(
            "step",
            format!(
                "{step} bytes per row, but {width} px of {encoding} need {}; allowed: step ≥ width × {bpp}",
                w * bpp
            ),
        ));
    }
    if pixels.len() < step * (h - 1) + w * bpp {
        return Err(r.error(
            "data",
            format!(
                "{} bytes, but {height} rows of step {step} need {}; allowed: data of height × step bytes",
                pixels.len(),
                step * h
            ),
        ));
    }
    let rows = (0..h).map(|y| &pixels[y * step..y * step + w * bpp]);
    let image = match encoding.as_str() {
        "mono8" | "8UC1" => image::DynamicImage::ImageLuma8(
            image::GrayImage::from_raw(width, height, rows.flatten().copied().collect())
                .ok_or_else(|| r.error("data", "size"))?,
        ),
        "mono16" | "16UC1" => {
            let samples: Vec<u16> = rows
                .flat_map(|row| {
                    row.chunks_exact(2).map(|b| {
                        if big_endian {
                            u16::from_be_bytes([b[0], b[1]])
                        } else {
                            u16::from_le_bytes([b[0], b[1]])
                        }
                    })
                })
                .collect();
            image::DynamicImage::ImageLuma16(
                image::ImageBuffer::from_raw(width, height, samples)
                    .ok_or_else(|| r.error("data", "size"))?,
            )
        }
        "rgb8" => image::DynamicImage::ImageRgb8(
            image::RgbImage::from_raw(width, height, rows.flatten().copied().collect())
                .ok_or_else(|| r.error("data", "size"))?,
        ),
        "bgr8" | "8UC3" => image::DynamicImage::ImageRgb8(
            image::RgbImage::from_raw(
                width,
                height,
                rows.flat_map(|row| row.chunks_exact(3).flat_map(|p| [p[2], p[1], p[0]]))
                    .collect(),
            )
            .ok_or_else(|| r.error("data", "size"))?,
        ),
        "rgba8" => image::DynamicImage::ImageRgba8(
            image::RgbaImage::from_raw(width, height, rows.flatten().copied().collect())
                .ok_or_else(|| r.error("data", "size"))?,
        ),
        "bgra8" => image::DynamicImage::ImageRgba8(
            image::RgbaImage::from_raw(
                width,
                height,
                rows.flat_map(|row| row.chunks_exact(4).flat_map(|p| [p[2], p[1], p[0], p[3]]))
                    .collect(),
            )
            .ok_or_else(|| r.error("data", "size"))?,
        ),
        bayer => {
            let mosaic: Vec<u8> = rows.flatten().copied().collect();
            let pattern = &bayer.as_bytes()[6..10];
            image::DynamicImage::ImageRgb8(demosaic(&mosaic, w, h, pattern))
        }
    };
    Ok(Frame { header, image })
}

/// A simple demosaic: each 2 × 2 cell's red, the mean of its two greens and its blue, given to
/// the cell's four pixels (an odd last row or column repeats its neighbour cell).
fn demosaic(mosaic: &[u8], w: usize, h: usize, pattern: &[u8]) -> image::RgbImage {
    let mut out = vec![0u8; w * h * 3];
    let colour = |dx: usize, dy: usize| pattern[dy * 2 + dx];
    for cy in (0..h).step_by(2) {
        for cx in (0..w).step_by(2) {
            let (x0, y0) = (cx.min(w - 2), cy.min(h - 2));
            let (mut red, mut green, mut blue) = (0u32, 0u32, 0u32);
            for dy in 0..2 {
                for dx in 0..2 {
                    let v = u32::from(mosaic[(y0 + dy) * w + x0 + dx]);
                    match colour(dx, dy) {
                        b'r' => red += v,
                        b'b' => blue += v,
                        _ => green += v,
                    }
                }
            }
            let rgb = [red as u8, (green / 2) as u8, blue as u8];
            for y in cy..(cy + 2).min(h) {
                for x in cx..(cx + 2).min(w) {
                    out[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&rgb);
                }
            }
        }
    }
    image::RgbImage::from_raw(w as u32, h as u32, out).expect("w × h × 3 samples")
}

/// Decodes a `sensor_msgs/CompressedImage` (`format` jpeg or png, as `image_transport` names
/// them: `jpeg`, `png`, `rgb8; jpeg compressed bgr8`, …): the same decoder and checks as an
/// image file (size, a JPEG cut before its end marker).
pub fn compressed_image(wire: Wire, data: &[u8], type_name: &str) -> Result<Frame, WireError> {
    let mut r = Reader::new(wire, data, type_name)?;
    let header = header(&mut r, wire)?;
    let format = r.string("format")?;
    let bytes = r.bytes("data")?;
    let lower = format.to_ascii_lowercase();
    let kind = if lower.contains("jpeg") || lower.contains("jpg") {
        image::ImageFormat::Jpeg
    } else if lower.contains("png") {
        image::ImageFormat::Png
    } else {
        return Err(r.error(
            "format",
            format!("'{format}'; allowed: jpeg or png (image_transport's compressed formats)"),
        ));
    };
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), kind);
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_PIXELS * 8);
    limits.max_image_width = Some(MAX_PIXELS as u32);
    reader.limits(limits);
    let decoded = reader
        .decode()
        .map_err(|e| r.error("data", format!("{format}: {}", one_line(&e.to_string()))))?;
    let (width, height) = (decoded.width(), decoded.height());
    if width < 2 || height < 2 || u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(r.error(
            "data",
            format!("{width}x{height} pixels; allowed: 2x2 up to {MAX_PIXELS} pixels"),
        ));
    }
    if kind == image::ImageFormat::Jpeg && !crate::formats::image::jpeg_is_whole(bytes) {
        return Err(r.error(
            "data",
            "damaged JPEG: it ends before its end-of-image marker (truncated); allowed: whole images",
        ));
    }
    Ok(Frame {
        header,
        image: decoded,
    })
}

fn one_line(text: &str) -> String {
    text.split('\n')
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// A decoded LiDAR scan.
#[derive(Debug, Clone)]
pub struct Scan {
    /// The message's header.
    pub header: Header,
    /// The points, organised (`height` > 1) or not, as the message lays them out.
    pub cloud: PointCloud,
}

/// Decodes a `sensor_msgs/PointCloud2`: fields found by name as in the cloud files (x, y, z;
/// intensity, signal or reflectivity; optional ring and reflectivity), of any datatype, at any
/// offset, in either byte order; `point_step` and `row_step` padding skipped; NaN positions
/// are no returns.
pub fn point_cloud2(wire: Wire, data: &[u8], type_name: &str) -> Result<Scan, WireError> {
    let mut r = Reader::new(wire, data, type_name)?;
    let header = header(&mut r, wire)?;
    let height = r.u32("height")? as usize;
    let width = r.u32("width")? as usize;
    let n_fields = r.count("fields", 9)?;
    let mut slots = Slots::default();
    let mut layout: Vec<(usize, Scalar)> = Vec::new();
    for i in 0..n_fields {
        let name = r.string("fields.name")?;
        let offset = r.u32("fields.offset")? as usize;
        let datatype = r.u8("fields.datatype")?;
        let count = r.u32("fields.count")?;
        let scalar = match datatype {
            1 => Scalar::I8,
            2 => Scalar::U8,
            3 => Scalar::I16,
            4 => Scalar::U16,
            5 => Scalar::I32,
            6 => Scalar::U32,
            7 => Scalar::F32,
            8 => Scalar::F64,
            other => {
                return Err(r.error(
                    "fields.datatype",
                    format!(
                        "field '{name}' has datatype {other}; allowed: 1 to 8 (INT8 … FLOAT64)"
                    ),
                ));
            }
        };
        layout.push((offset, scalar));
        if let Some(role) = Role::of(&name)
            && count >= 1
        {
            slots
                .assign(role, i, &name)
                .map_err(|e| r.error("fields", e))?;
        }
    }
    slots.require().map_err(|e| r.error("fields", e))?;
    let big_endian = r.u8("is_bigendian")? != 0;
    let point_step = r.u32("point_step")? as usize;
    let row_step = r.u32("row_step")? as usize;
    let bytes = r.bytes("data")?;
    for (offset, scalar) in &layout {
        if offset + scalar.size() > point_step {
            return Err(r.error(
                "point_step",
                format!(
                    "{point_step} bytes, but a field at offset {offset} needs {}; allowed: point_step ≥ every field's offset + size",
                    offset + scalar.size()
                ),
            ));
        }
    }
    if row_step < width.saturating_mul(point_step) {
        return Err(r.error(
            "row_step",
            format!(
                "{row_step} bytes, but {width} points of {point_step} need {}; allowed: row_step ≥ width × point_step",
                width.saturating_mul(point_step)
            ),
        ));
    }
    let needed = if height == 0 || width == 0 {
        0
    } else {
        row_step
            .saturating_mul(height - 1)
            .saturating_add(width.saturating_mul(point_step))
    };
    if bytes.len() < needed {
        return Err(r.error(
            "data",
            format!(
                "{} bytes, but {height} rows of row_step {row_step} need {needed}; allowed: height × row_step bytes",
                bytes.len()
            ),
        ));
    }
    let mut points = Vec::with_capacity(width.saturating_mul(height));
    for row in 0..height {
        for col in 0..width {
            let at = row * row_step + col * point_step;
            let point = &bytes[at..at + point_step];
            let mut v: Values = [0.0; 6];
            for (role, slot) in slots.0.iter().enumerate() {
                if let Some(field) = slot {
                    let (offset, scalar) = layout[*field];
                    v[role] = scalar.read(&point[offset..], big_endian);
                }
            }
            points.push(make_point(&v).map_err(|e| r.error("data", e))?);
        }
    }
    let (w, h) = if height > 1 {
        (width, height)
    } else {
        (points.len(), 1)
    };
    let cloud = finish("", points, w, h, slots.fields()).map_err(|e| {
        let text = e.to_string();
        r.error("data", text.strip_prefix(": ").unwrap_or(&text).to_string())
    })?;
    Ok(Scan { header, cloud })
}

/// A decoded `sensor_msgs/CameraInfo`.
#[derive(Debug, Clone)]
pub struct Info {
    /// The message's header.
    pub header: Header,
    /// The camera: size, K, and D (plumb_bob, or rational_polynomial with k4 = k5 = k6 = 0).
    pub camera: Camera,
}

/// Decodes a `sensor_msgs/CameraInfo` into a [`Camera`] (binning and ROI must be unused).
pub fn camera_info(wire: Wire, data: &[u8], type_name: &str) -> Result<Info, WireError> {
    let mut r = Reader::new(wire, data, type_name)?;
    let header = header(&mut r, wire)?;
    let height = r.u32("height")?;
    let width = r.u32("width")?;
    let model = r.string("distortion_model")?;
    let d = r.f64_seq("d")?;
    let k: [f64; 9] = r.f64_array("k")?;
    let _rectification: [f64; 9] = r.f64_array("r")?;
    let _projection: [f64; 12] = r.f64_array("p")?;
    let mut distortion = [0.0; 5];
    match model.as_str() {
        "plumb_bob" | "rational_polynomial" | "" => {
            let extra = d.get(5..).unwrap_or(&[]);
            if d.len() > 8 || extra.iter().any(|&v| v != 0.0) || (model.is_empty() && !d.is_empty())
            {
                return Err(r.error(
                    "d",
                    format!(
                        "{} coefficients {d:?} for '{model}'; allowed: k1 k2 p1 p2 [k3] (rational_polynomial with k4 = k5 = k6 = 0)",
                        d.len()
                    ),
                ));
            }
            for (slot, v) in distortion.iter_mut().zip(&d) {
                *slot = *v;
            }
        }
        other => {
            return Err(r.error(
                "distortion_model",
                format!("'{other}'; allowed: plumb_bob or rational_polynomial"),
            ));
        }
    }
    let camera = Camera::new(width, height, k[0], k[4], k[2], k[5], distortion)
        .map_err(|e| r.error("k", e.to_string()))?;
    Ok(Info { header, camera })
}

/// One `geometry_msgs/TransformStamped`: `parent_from_child`, the child frame's pose in its
/// parent (`header.frame_id`), as tf2 stores it.
#[derive(Debug, Clone, PartialEq)]
pub struct Transform {
    /// The stamp (ns since the epoch; 0 for most static transforms).
    pub stamp_ns: i64,
    /// The parent frame.
    pub parent: String,
    /// The child frame.
    pub child: String,
    /// Translation (m) of the child's origin in the parent frame.
    pub translation: [f64; 3],
    /// Rotation of the child in the parent, a unit quaternion (x, y, z, w) as ROS writes it.
    pub rotation_xyzw: [f64; 4],
}

/// Decodes a `tf2_msgs/TFMessage` (a `/tf_static` or `/tf` message).
pub fn tf_message(wire: Wire, data: &[u8], type_name: &str) -> Result<Vec<Transform>, WireError> {
    let mut r = Reader::new(wire, data, type_name)?;
    let n = r.count("transforms", 8 + 4 + 4 + 56)?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let h = header(&mut r, wire)?;
        let child = r.string("transforms.child_frame_id")?;
        let translation: [f64; 3] = r.f64_array("transforms.transform.translation")?;
        let rotation_xyzw: [f64; 4] = r.f64_array("transforms.transform.rotation")?;
        out.push(Transform {
            stamp_ns: h.stamp_ns,
            parent: h.frame_id,
            child,
            translation,
            rotation_xyzw,
        });
    }
    Ok(out)
}

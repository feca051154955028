//! Writing a flight as MCAP with ROS 2 messages (CDR, little-endian), as rosbag2 records it,
//! so Foxglove, `ros2 bag play` and our own reader take it: `sensor_msgs/msg/Image` (mono8,
//! mono16, rgb8), `sensor_msgs/msg/CameraInfo` (plumb_bob), `sensor_msgs/msg/PointCloud2`
//! (x y z intensity as float32, ring and reflectivity as uint16 when the cloud has them),
//! `tf2_msgs/msg/TFMessage` (static transforms),
//! zstd-compressed chunks with their indexes and statistics; and detections as JSON
//! `foxglove.ImageAnnotations` ([`image_annotations_json`]) to play back over the images.

use crate::formats::cloud::PointCloud;
use crate::model::camera::Camera;
use crate::model::image::{Gray8, Gray16, Rgb8};
use std::collections::BTreeMap;

const HEADER_DEF: &str = "================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

fn image_def() -> String {
    format!(
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n{HEADER_DEF}"
    )
}

fn camera_info_def() -> String {
    format!(
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nsensor_msgs/RegionOfInterest roi\n{HEADER_DEF}================================================================================\nMSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"
    )
}

fn point_cloud2_def() -> String {
    format!(
        "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\nbool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n{HEADER_DEF}================================================================================\nMSG: sensor_msgs/PointField\nuint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\nuint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\nuint32 offset\nuint8 datatype\nuint32 count\n"
    )
}

/// A little-endian CDR message being written.
struct Cdr(Vec<u8>);

impl Cdr {
    fn new() -> Cdr {
        Cdr(vec![0, 1, 0, 0])
    }
    fn align(&mut self, n: usize) {
        while !(self.0.len() - 4).is_multiple_of(n) {
            self.0.push(0);
        }
    }
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.align(8);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u32(b.len() as u32);
        self.0.extend_from_slice(b);
    }
    fn header(&mut self, stamp_ns: i64, frame_id: &str) {
        self.i32(stamp_ns.div_euclid(1_000_000_000) as i32);
        self.u32(stamp_ns.rem_euclid(1_000_000_000) as u32);
        self.string(frame_id);
    }
}

/// A camera frame to write.
pub enum Pixels<'a> {
    /// `mono8`.
    Gray8(&'a Gray8),
    /// `mono16` (a radiometric thermal frame).
    Gray16(&'a Gray16),
    /// `rgb8`.
    Rgb8(&'a Rgb8),
}

/// `sensor_msgs/msg/Image` in CDR.
pub fn image_cdr(stamp_ns: i64, frame_id: &str, pixels: &Pixels<'_>) -> Vec<u8> {
    let (w, h, encoding, bpp, data): (u32, u32, &str, u32, std::borrow::Cow<'_, [u8]>) =
        match pixels {
            Pixels::Gray8(g) => (g.width, g.height, "mono8", 1, (&g.data[..]).into()),
            Pixels::Gray16(g) => (
                g.width,
                g.height,
                "mono16",
                2,
                g.data
                    .iter()
                    .flat_map(|v| v.to_le_bytes())
                    .collect::<Vec<u8>>()
                    .into(),
            ),
            Pixels::Rgb8(c) => (c.width, c.height, "rgb8", 3, (&c.data[..]).into()),
        };
    let mut m = Cdr::new();
    m.header(stamp_ns, frame_id);
    m.u32(h);
    m.u32(w);
    m.string(encoding);
    m.u8(0);
    m.u32(w * bpp);
    m.bytes(&data);
    m.0
}

/// `sensor_msgs/msg/CameraInfo` in CDR (plumb_bob, identity rectification).
pub fn camera_info_cdr(stamp_ns: i64, frame_id: &str, c: &Camera) -> Vec<u8> {
    let mut m = Cdr::new();
    m.header(stamp_ns, frame_id);
    m.u32(c.height);
    m.u32(c.width);
    m.string("plumb_bob");
    m.u32(5);
    for v in c.distortion {
        m.f64(v);
    }
    for v in [c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0] {
        m.f64(v);
    }
    for v in [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0] {
        m.f64(v);
    }
    for v in [
        c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
    ] {
        m.f64(v);
    }
    m.u32(1);
    m.u32(1);
    for _ in 0..4 {
        m.u32(0);
    }
    m.u8(0);
    m.0
}

/// `sensor_msgs/msg/PointCloud2` in CDR: float32 x y z intensity, then uint16 ring and
/// reflectivity when the cloud has them; organised clouds keep their grid.
pub fn point_cloud2_cdr(stamp_ns: i64, frame_id: &str, cloud: &PointCloud) -> Vec<u8> {
    let mut fields: Vec<(&str, u32, u8)> =
        vec![("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 12, 7)];
    let mut step = 16;
    if cloud.fields.ring {
        fields.push(("ring", step, 4));
        step += 2;
    }
    if cloud.fields.reflectivity {
        fields.push(("reflectivity", step, 4));
        step += 2;
    }
    let mut m = Cdr::new();
    m.header(stamp_ns, frame_id);
    m.u32(cloud.height as u32);
    m.u32(cloud.width as u32);
    m.u32(fields.len() as u32);
    for (name, offset, datatype) in &fields {
        m.string(name);
        m.u32(*offset);
        m.u8(*datatype);
        m.u32(1);
    }
    m.u8(0);
    m.u32(step);
    m.u32(step * cloud.width as u32);
    let mut data = Vec::with_capacity(cloud.points.len() * step as usize);
    for p in &cloud.points {
        for v in p.position {
            data.extend_from_slice(&v.to_le_bytes());
        }
        data.extend_from_slice(&p.intensity.to_le_bytes());
        if cloud.fields.ring {
            data.extend_from_slice(&p.ring.to_le_bytes());
        }
        if cloud.fields.reflectivity {
            data.extend_from_slice(&p.reflectivity.to_le_bytes());
        }
    }
    m.bytes(&data);
    m.u8(u8::from(cloud.points.iter().all(|p| p.is_return())));
    m.0
}

fn tf_message_def() -> String {
    format!(
        "geometry_msgs/TransformStamped[] transforms\n================================================================================\nMSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n{HEADER_DEF}================================================================================\nMSG: geometry_msgs/Transform\ngeometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n================================================================================\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n================================================================================\nMSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
    )
}

/// `tf2_msgs/msg/TFMessage` in CDR: each transform `parent_from_child`, the child frame's
/// pose in its parent (translation m, rotation quaternion x y z w).
pub fn tf_message_cdr(transforms: &[crate::formats::log::messages::Transform]) -> Vec<u8> {
    let mut m = Cdr::new();
    m.u32(transforms.len() as u32);
    for t in transforms {
        m.header(t.stamp_ns, &t.parent);
        m.string(&t.child);
        for v in t.translation.iter().chain(&t.rotation_xyzw) {
            m.f64(*v);
        }
    }
    m.0
}

/// A channel's schema and message encoding.
struct Schema<'a> {
    name: &'a str,
    encoding: &'a str,
    data: &'a [u8],
    message_encoding: &'a str,
}

/// Why a flight could not be written.
#[derive(Debug, thiserror::Error)]
#[error("mcap: {0}")]
pub struct WriteError(String);

impl From<std::io::Error> for WriteError {
    fn from(e: std::io::Error) -> WriteError {
        WriteError(e.to_string())
    }
}

/// A flight being written: into memory (the caller writes the bytes atomically), or into
/// any seekable writer ([`FlightWriter::streaming`], for a flight too long for memory).
pub struct FlightWriter<W: std::io::Write + std::io::Seek = std::io::Cursor<Vec<u8>>> {
    writer: mcap::Writer<W>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
}

impl FlightWriter {
    /// An empty flight in memory (zstd chunks of the `mcap` crate's default size).
    pub fn new() -> Result<FlightWriter, WriteError> {
        FlightWriter::with_chunk_size(None)
    }

    /// An empty flight in memory whose chunks close past `chunk_bytes` (uncompressed;
    /// `None`: the crate's default).
    pub fn with_chunk_size(chunk_bytes: Option<u64>) -> Result<FlightWriter, WriteError> {
        FlightWriter::streaming(std::io::Cursor::new(Vec::new()), chunk_bytes)
    }

    /// The finished file's bytes.
    pub fn finish(self) -> Result<Vec<u8>, WriteError> {
        Ok(self.finish_into()?.into_inner())
    }
}

impl<W: std::io::Write + std::io::Seek> FlightWriter<W> {
    /// An empty flight written into `out` as it goes (zstd chunks closed past `chunk_bytes`
    /// uncompressed; `None`: the crate's default).
    pub fn streaming(out: W, chunk_bytes: Option<u64>) -> Result<FlightWriter<W>, WriteError> {
        let mut options = mcap::WriteOptions::new();
        if chunk_bytes.is_some() {
            options = options.chunk_size(chunk_bytes);
        }
        let writer = options
            .compression(Some(mcap::Compression::Zstd))
            .profile("ros2")
            .library("artuga")
            .create(out)
            .map_err(|e| WriteError(e.to_string()))?;
        Ok(FlightWriter {
            writer,
            channels: BTreeMap::new(),
            sequence: 0,
        })
    }

    /// Finishes the file (summary, footer) and gives back the writer.
    pub fn finish_into(mut self) -> Result<W, WriteError> {
        self.writer
            .finish()
            .map_err(|e| WriteError(e.to_string()))?;
        Ok(self.writer.into_inner())
    }

    /// Writes one CDR message of `type_name` (`sensor_msgs/msg/Image`, …) on `topic`.
    pub fn write(
        &mut self,
        topic: &str,
        type_name: &str,
        log_time_ns: u64,
        cdr: &[u8],
    ) -> Result<(), WriteError> {
        let def = match type_name {
            "sensor_msgs/msg/Image" => image_def(),
            "sensor_msgs/msg/CameraInfo" => camera_info_def(),
            "sensor_msgs/msg/PointCloud2" => point_cloud2_def(),
            "tf2_msgs/msg/TFMessage" => tf_message_def(),
            other => return Err(WriteError(format!("no schema for {other}"))),
        };
        let schema = Schema {
            name: type_name,
            encoding: "ros2msg",
            data: def.as_bytes(),
            message_encoding: "cdr",
        };
        self.write_message(topic, &schema, log_time_ns, cdr)
    }

    /// Writes one message on `topic`, its channel (with `schema`) added at its first message.
    fn write_message(
        &mut self,
        topic: &str,
        schema: &Schema<'_>,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), WriteError> {
        let id = match self.channels.get(topic) {
            Some(id) => *id,
            None => {
                let added = self
                    .writer
                    .add_schema(schema.name, schema.encoding, schema.data)
                    .map_err(|e| WriteError(e.to_string()))?;
                let id = self
                    .writer
                    .add_channel(added, topic, schema.message_encoding, &BTreeMap::new())
                    .map_err(|e| WriteError(e.to_string()))?;
                self.channels.insert(topic.to_string(), id);
                id
            }
        };
        self.sequence += 1;
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: self.sequence,
                    log_time: log_time_ns,
                    publish_time: log_time_ns,
                },
                data,
            )
            .map_err(|e| WriteError(e.to_string()))
    }
}

/// The JSON schema of `foxglove.ImageAnnotations` as written here (the fields used: `points`
/// as LINE_LOOP outlines, `texts` as labels; Foxglove knows the message by its name).
pub const IMAGE_ANNOTATIONS_SCHEMA: &str = r#"{"title":"foxglove.ImageAnnotations","type":"object","properties":{"circles":{"type":"array"},"points":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"type":{"type":"integer","description":"2: LINE_LOOP"},"points":{"type":"array","items":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"}}}},"outline_color":{"type":"object"},"outline_colors":{"type":"array"},"fill_color":{"type":"object"},"thickness":{"type":"number"}}}},"texts":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object"},"position":{"type":"object"},"text":{"type":"string"},"font_size":{"type":"number"},"text_color":{"type":"object"},"background_color":{"type":"object"}}}}}}"#;

/// A time (ns since the epoch) as Foxglove's JSON `{sec, nsec}`.
fn time_json(stamp_ns: i64) -> serde_json::Value {
    serde_json::json!({
        "sec": stamp_ns.div_euclid(1_000_000_000),
        "nsec": stamp_ns.rem_euclid(1_000_000_000),
    })
}

/// One image's markers as a JSON `foxglove.ImageAnnotations` message: per marker its outline
/// (the four corners in pixels, OpenCV's order, a closed green loop) and its id as a label at
/// its first corner, stamped with the image's header stamp.
pub fn image_annotations_json(stamp_ns: i64, markers: &[(usize, [[f64; 2]; 4])]) -> Vec<u8> {
    let time = time_json(stamp_ns);
    let green = serde_json::json!({"r": 0.1, "g": 0.9, "b": 0.2, "a": 1.0});
    let clear = serde_json::json!({"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0});
    let points: Vec<serde_json::Value> = markers
        .iter()
        .map(|(_, c)| {
            serde_json::json!({
                "timestamp": time,
                "type": 2,
                "points": c.iter().map(|p| serde_json::json!({"x": p[0], "y": p[1]})).collect::<Vec<_>>(),
                "outline_color": green,
                "outline_colors": [],
                "fill_color": clear,
                "thickness": 2.0,
            })
        })
        .collect();
    let texts: Vec<serde_json::Value> = markers
        .iter()
        .map(|(id, c)| {
            serde_json::json!({
                "timestamp": time,
                "position": {"x": c[0][0], "y": c[0][1]},
                "text": format!("id {id}"),
                "font_size": 14.0,
                "text_color": green,
                "background_color": {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.6},
            })
        })
        .collect();
    serde_json::json!({"circles": [], "points": points, "texts": texts})
        .to_string()
        .into_bytes()
}

/// The JSON schema of `foxglove.SceneUpdate` as written here (the fields used: `deletions`,
/// and per entity its `cubes`, `spheres` and `texts`; Foxglove knows the message by its name).
pub const SCENE_UPDATE_SCHEMA: &str = r#"{"title":"foxglove.SceneUpdate","type":"object","properties":{"deletions":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"type":{"type":"integer","description":"0: MATCHING_ID, 1: ALL"},"id":{"type":"string"}}}},"entities":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object"},"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object"},"frame_locked":{"type":"boolean"},"metadata":{"type":"array"},"arrows":{"type":"array"},"cubes":{"type":"array","items":{"type":"object","properties":{"pose":{"type":"object","properties":{"position":{"type":"object"},"orientation":{"type":"object"}}},"size":{"type":"object"},"color":{"type":"object"}}}},"spheres":{"type":"array"},"cylinders":{"type":"array"},"lines":{"type":"array"},"triangles":{"type":"array"},"texts":{"type":"array"},"models":{"type":"array"}}}}}}"#;

/// What a [`scene_update_json`] entity draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A box (a marker's face: its side × side × a few mm).
    Cube,
    /// A ball (a fused position).
    Sphere,
}

/// One entity of a `foxglove.SceneUpdate`: a shape at a pose, with a label beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneEntity {
    /// The entity's id (a later update with the same id replaces it).
    pub id: String,
    /// What is drawn.
    pub shape: Shape,
    /// Its centre in the frame (m).
    pub position: [f64; 3],
    /// Its orientation as a quaternion x, y, z, w.
    pub orientation: [f64; 4],
    /// Its extent along its own axes (m).
    pub size: [f64; 3],
    /// The label drawn at it.
    pub label: String,
}

/// One message's scene as a JSON `foxglove.SceneUpdate`: every earlier entity deleted (type
/// ALL, so a marker no longer seen disappears), then `entities` in `frame_id`, each stamped
/// with `stamp_ns` (its sensor's header stamp) and kept until the next update.
pub fn scene_update_json(stamp_ns: i64, frame_id: &str, entities: &[SceneEntity]) -> Vec<u8> {
    let time = time_json(stamp_ns);
    let green = serde_json::json!({"r": 0.1, "g": 0.9, "b": 0.2, "a": 0.8});
    let white = serde_json::json!({"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0});
    let entities: Vec<serde_json::Value> = entities
        .iter()
        .map(|e| {
            let [x, y, z] = e.position;
            let [qx, qy, qz, qw] = e.orientation;
            let pose = serde_json::json!({
                "position": {"x": x, "y": y, "z": z},
                "orientation": {"x": qx, "y": qy, "z": qz, "w": qw},
            });
            let primitive = serde_json::json!({
                "pose": pose,
                "size": {"x": e.size[0], "y": e.size[1], "z": e.size[2]},
                "color": green,
            });
            let (cubes, spheres) = match e.shape {
                Shape::Cube => (vec![primitive], vec![]),
                Shape::Sphere => (vec![], vec![primitive]),
            };
            serde_json::json!({
                "timestamp": time,
                "frame_id": frame_id,
                "id": e.id,
                "lifetime": {"sec": 0, "nsec": 0},
                "frame_locked": false,
                "metadata": [],
                "arrows": [],
                "cubes": cubes,
                "spheres": spheres,
                "cylinders": [],
                "lines": [],
                "triangles": [],
                "texts": [{
                    "pose": pose,
                    "billboard": true,
                    "font_size": 14.0,
                    "scale_invariant": true,
                    "color": white,
                    "text": e.label,
                }],
                "models": [],
            })
        })
        .collect();
    serde_json::json!({
        "deletions": [{"timestamp": time, "type": 1, "id": ""}],
        "entities": entities,
    })
    .to_string()
    .into_bytes()
}

impl<W: std::io::Write + std::io::Seek> FlightWriter<W> {
    /// Writes one JSON message of schema `schema_name` (its JSON schema `schema`) on `topic`.
    pub fn write_json(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &str,
        log_time_ns: u64,
        json: &[u8],
    ) -> Result<(), WriteError> {
        let schema = Schema {
            name: schema_name,
            encoding: "jsonschema",
            data: schema.as_bytes(),
            message_encoding: "json",
        };
        self.write_message(topic, &schema, log_time_ns, json)
    }
}

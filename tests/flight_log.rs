//! Recorded flights (#22): the readers on files we write here with the `mcap` crate (ours and
//! hand-made bad ones), the binary's refusals (one line, exit 2, nothing written) and a
//! never-panic sweep of damaged files and messages.

use artuga::formats::cloud::{CloudPoint, Fields, PointCloud};
use artuga::formats::log::write::{
    FlightWriter, Pixels, camera_info_cdr, image_cdr, point_cloud2_cdr,
};
use artuga::formats::log::{self, Selection, messages, wire::Wire};
use artuga::model::camera::Camera;
use artuga::model::image::Gray8;
use std::path::Path;
use std::process::{Command, Output};

const T0: u64 = 1_700_000_000_000_000_000;

fn artuga(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// A gray test card: a gradient with a dark square, so every pixel differs from its neighbours.
fn card(w: u32, h: u32, seed: u32) -> Gray8 {
    let data = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            if (10..20).contains(&x) && (5..15).contains(&y) {
                0
            } else {
                ((x * 7 + y * 13 + seed) % 251) as u8
            }
        })
        .collect();
    Gray8 {
        width: w,
        height: h,
        data,
    }
}

fn scan() -> PointCloud {
    let mut points = Vec::new();
    for ring in 0..4u16 {
        for col in 0..8 {
            if col == 3 {
                points.push(CloudPoint::no_return(ring));
            } else {
                let mut p = CloudPoint::new(
                    1.0 + col as f32 * 0.25,
                    ring as f32 * 0.1,
                    -0.5,
                    100.0 + col as f32,
                );
                p.ring = ring;
                points.push(p);
            }
        }
    }
    PointCloud {
        points,
        width: 8,
        height: 4,
        fields: Fields {
            ring: true,
            reflectivity: false,
        },
    }
}

/// A flight of 5 camera frames (5 Hz), a camera_info and 3 scans, as our writer writes it.
fn flight() -> Vec<u8> {
    flight_in_chunks(None)
}

/// The same flight with chunks closed past `chunk_bytes`.
fn flight_in_chunks(chunk_bytes: Option<u64>) -> Vec<u8> {
    let mut w = FlightWriter::with_chunk_size(chunk_bytes).unwrap();
    let camera = Camera::new(40, 30, 50.0, 50.0, 19.5, 14.5, [0.01, 0.0, 0.0, 0.0, 0.0]).unwrap();
    w.write(
        "/cam/camera_info",
        "sensor_msgs/msg/CameraInfo",
        T0,
        &camera_info_cdr(T0 as i64, "cam", &camera),
    )
    .unwrap();
    for i in 0..5u64 {
        let t = T0 + i * 200_000_000;
        let img = card(40, 30, i as u32);
        w.write(
            "/cam/image_raw",
            "sensor_msgs/msg/Image",
            t,
            &image_cdr(t as i64, "cam", &Pixels::Gray8(&img)),
        )
        .unwrap();
    }
    for i in 0..3u64 {
        let t = T0 + i * 100_000_000 + 50_000_000;
        w.write(
            "/lidar/points",
            "sensor_msgs/msg/PointCloud2",
            t,
            &point_cloud2_cdr(t as i64, "lidar", &scan()),
        )
        .unwrap();
    }
    w.finish().unwrap()
}

fn write_tmp(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn our_flight_reads_back_frame_for_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_tmp(dir.path(), "f.mcap", &flight());
    let info = log::info(&path).unwrap();
    assert!(info.indexed);
    assert_eq!(info.messages, 9);
    assert_eq!(info.compression, vec!["zstd".to_string()]);
    let counts: Vec<(String, u64)> = info
        .topics
        .iter()
        .map(|t| (t.topic.topic.clone(), t.topic.count))
        .collect();
    assert_eq!(
        counts,
        [
            ("/cam/camera_info".into(), 1),
            ("/cam/image_raw".into(), 5),
            ("/lidar/points".into(), 3)
        ]
    );
    // 5 frames 0.2 s apart over a 0.8 s log: 5 Hz.
    assert!(
        (info.topics[1].rate_hz - 5.0).abs() < 1e-9,
        "{}",
        info.topics[1].rate_hz
    );
    let mut frames = Vec::new();
    let mut scans = Vec::new();
    let mut cameras = Vec::new();
    log::read(&path, &Selection::default(), |r| {
        match messages::ros1_name(r.type_name).as_str() {
            messages::IMAGE => frames.push(messages::image(r.wire, r.data, r.type_name).unwrap()),
            messages::POINT_CLOUD2 => {
                scans.push(messages::point_cloud2(r.wire, r.data, r.type_name).unwrap())
            }
            messages::CAMERA_INFO => {
                cameras.push(messages::camera_info(r.wire, r.data, r.type_name).unwrap())
            }
            other => panic!("{other}"),
        }
        Ok::<(), log::LogError>(())
    })
    .unwrap();
    assert_eq!(frames.len(), 5);
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(f.header.stamp_ns, (T0 + i as u64 * 200_000_000) as i64);
        assert_eq!(
            f.image.as_luma8().unwrap().as_raw(),
            &card(40, 30, i as u32).data
        );
    }
    assert_eq!(scans.len(), 3);
    for s in &scans {
        // Point for point, the no-returns NaN.
        assert_eq!(s.cloud.width, 8);
        assert_eq!(s.cloud.height, 4);
        for (a, b) in s.cloud.points.iter().zip(&scan().points) {
            assert_eq!(a.position.map(f32::to_bits), b.position.map(f32::to_bits));
            assert_eq!((a.intensity, a.ring), (b.intensity, b.ring));
        }
    }
    assert_eq!(cameras[0].camera.fx, 50.0);
    assert_eq!(cameras[0].camera.distortion[0], 0.01);
}

#[test]
fn a_window_and_a_topic_read_only_what_they_select() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_tmp(dir.path(), "f.mcap", &flight());
    let selection = Selection {
        topics: vec!["/cam/image_raw".into()],
        start_s: Some(0.3),
        end_s: Some(0.6),
        ..Selection::default()
    };
    let mut times = Vec::new();
    log::read(&path, &selection, |r| {
        assert_eq!(r.topic, "/cam/image_raw");
        times.push(r.log_time_ns - T0);
        Ok::<(), log::LogError>(())
    })
    .unwrap();
    assert_eq!(times, [400_000_000, 600_000_000]);
}

/// The index is used: with one message per chunk, damage in the LiDAR's chunks leaves the
/// camera topic readable (its chunks alone are read), and reading the LiDAR topic reports
/// the damage at the damaged chunk's offset.
#[test]
fn a_topic_is_read_from_its_own_chunks_only() {
    let bytes = flight_in_chunks(Some(1));
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    // One chunk per message (and one more for the first records the writer puts in one).
    assert!(
        summary.chunk_indexes.len() >= 9,
        "{}",
        summary.chunk_indexes.len()
    );
    let lidar = summary
        .channels
        .values()
        .find(|c| c.topic == "/lidar/points")
        .unwrap()
        .id;
    let mut damaged = bytes.clone();
    let mut offsets = Vec::new();
    for c in &summary.chunk_indexes {
        if c.message_index_offsets.contains_key(&lidar) {
            let mid = (c.chunk_start_offset + c.chunk_length / 2) as usize;
            for b in &mut damaged[mid..mid + 16] {
                *b ^= 0x5A;
            }
            offsets.push(c.chunk_start_offset..c.chunk_start_offset + c.chunk_length);
        }
    }
    assert_eq!(offsets.len(), 3);
    let dir = tempfile::tempdir().unwrap();
    let path = write_tmp(dir.path(), "d.mcap", &damaged);
    let only = |topic: &str| Selection {
        topics: vec![topic.into()],
        ..Selection::default()
    };
    let mut frames = 0;
    log::read(&path, &only("/cam/image_raw"), |r| {
        messages::image(r.wire, r.data, r.type_name).unwrap();
        frames += 1;
        Ok::<(), log::LogError>(())
    })
    .unwrap();
    assert_eq!(frames, 5);
    let e = log::read(&path, &only("/lidar/points"), |_| {
        Ok::<(), log::LogError>(())
    })
    .unwrap_err();
    match e {
        // The offset is in a damaged chunk (where its compressed records start).
        log::LogError::Damaged { offset, .. } => {
            assert!(
                offsets.iter().any(|c| c.contains(&offset)),
                "{offset} not in {offsets:?}"
            )
        }
        other => panic!("{other}"),
    }
}

#[test]
fn image_encodings_padding_and_byte_order() {
    // A 3 x 2 image in each encoding, with 2 bytes of row padding, in CDR by hand.
    fn msg(encoding: &str, bpp: usize, big: bool, pixels: &[u8]) -> Vec<u8> {
        let mut m = vec![0u8, 1, 0, 0];
        let pad4 = |m: &mut Vec<u8>| {
            while !(m.len() - 4).is_multiple_of(4) {
                m.push(0)
            }
        };
        m.extend_from_slice(&5i32.to_le_bytes());
        m.extend_from_slice(&7u32.to_le_bytes());
        m.extend_from_slice(&2u32.to_le_bytes());
        m.extend_from_slice(b"c\0");
        pad4(&mut m);
        m.extend_from_slice(&2u32.to_le_bytes()); // height
        m.extend_from_slice(&3u32.to_le_bytes()); // width
        m.extend_from_slice(&(encoding.len() as u32 + 1).to_le_bytes());
        m.extend_from_slice(encoding.as_bytes());
        m.push(0);
        m.push(u8::from(big));
        pad4(&mut m);
        let step = 3 * bpp + 2;
        m.extend_from_slice(&(step as u32).to_le_bytes());
        let mut data = Vec::new();
        for row in pixels.chunks(3 * bpp) {
            data.extend_from_slice(row);
            data.extend_from_slice(&[0xEE, 0xEE]);
        }
        m.extend_from_slice(&(data.len() as u32).to_le_bytes());
        m.extend_from_slice(&data);
        m
    }
    let t = "sensor_msgs/msg/Image";
    let f = messages::image(Wire::Cdr, &msg("mono8", 1, false, &[1, 2, 3, 4, 5, 6]), t).unwrap();
    assert_eq!(f.image.as_luma8().unwrap().as_raw(), &[1, 2, 3, 4, 5, 6]);
    assert_eq!(f.header.stamp_ns, 5_000_000_007);
    let px: Vec<u8> = (0..18).collect();
    let f = messages::image(Wire::Cdr, &msg("bgr8", 3, false, &px), t).unwrap();
    let rgb = f.image.as_rgb8().unwrap().as_raw().clone();
    assert_eq!(&rgb[..6], &[2, 1, 0, 5, 4, 3]);
    let f = messages::image(
        Wire::Cdr,
        &msg("mono16", 2, true, &[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]),
        t,
    )
    .unwrap();
    assert_eq!(f.image.as_luma16().unwrap().as_raw()[0], 0x0102);
    let f = messages::image(
        Wire::Cdr,
        &msg("mono16", 2, false, &[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]),
        t,
    )
    .unwrap();
    assert_eq!(f.image.as_luma16().unwrap().as_raw()[0], 0x0201);
    let f = messages::image(
        Wire::Cdr,
        &msg("bayer_rggb8", 1, false, &[200, 100, 200, 50, 10, 50]),
        t,
    )
    .unwrap();
    // The first 2 x 2 cell: red 200, greens 100 and 50, blue 10.
    assert_eq!(&f.image.as_rgb8().unwrap().as_raw()[..3], &[200, 75, 10]);
    let e = messages::image(Wire::Cdr, &msg("yuv422", 2, false, &[0; 12]), t).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "sensor_msgs/msg/Image.encoding: 'yuv422' is not read; allowed: {}",
            messages::IMAGE_ENCODINGS
        )
    );
    // A step that disagrees with the width and encoding.
    let mut bad = msg("rgb8", 1, false, &[0; 6]);
    let n = bad.len();
    bad.truncate(n - 10);
    assert!(messages::image(Wire::Cdr, &bad, t).is_err());
    let e = messages::image(Wire::Cdr, &msg("rgb8", 1, false, &[0; 6]), t).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("sensor_msgs/msg/Image.step: 5 bytes per row, but 3 px of rgb8 need 9"),
        "{e}"
    );
}

/// Asserts a bad-input failure of the binary: exit 2, one stderr line with `needle`, nothing
/// written in the folder beyond the inputs.
fn refused(dir: &Path, args: &[&str], needle: &str) {
    let before = std::fs::read_dir(dir).unwrap().count();
    let out = artuga(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    assert!(
        stderr.contains(needle),
        "{args:?}: '{needle}' not in {stderr}"
    );
    assert_eq!(
        std::fs::read_dir(dir).unwrap().count(),
        before,
        "{args:?} wrote files"
    );
}

#[test]
fn bad_logs_are_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bytes = flight();
    write_tmp(d, "f.mcap", &bytes);
    write_tmp(
        d,
        "wrong.mcap",
        b"PK\x03\x04 this is a zip file, not a flight",
    );
    write_tmp(d, "empty.bag", b"");
    refused(
        d,
        &["log", "info", "wrong.mcap"],
        "wrong.mcap: not a recorded flight",
    );
    refused(
        d,
        &["log", "info", "empty.bag"],
        "allowed: an MCAP file (ROS 2), a rosbag2 sqlite3 database",
    );
    refused(
        d,
        &[
            "detect",
            "f.mcap",
            "--topic",
            "/cam/image",
            "--dict",
            "4x4_50",
        ],
        "topic '/cam/image' is not in the log; allowed: /cam/camera_info, /cam/image_raw, /lidar/points",
    );
    refused(
        d,
        &["detect", "f.mcap", "--dict", "4x4_50"],
        "f.mcap is a recorded flight: give --topic",
    );
    refused(
        d,
        &["lidar", "detect", "f.mcap", "--topic", "/cam/image_raw"],
        "allowed: sensor_msgs/PointCloud2",
    );
    refused(
        d,
        &[
            "detect",
            "f.mcap",
            "--topic",
            "/cam/image_raw",
            "--dict",
            "4x4_50",
            "--start",
            "0.5",
            "--end",
            "0.2",
        ],
        "end: 0.2 s is before --start 0.5 s",
    );
    refused(
        d,
        &[
            "detect",
            "f.mcap",
            "--topic",
            "/cam/image_raw",
            "--dict",
            "4x4_50",
            "--draw",
            "x",
        ],
        "draw: not with a recorded flight",
    );
    // Truncated: the prefix read, the damage with its offset.
    write_tmp(d, "cut.mcap", &bytes[..bytes.len() / 2]);
    let out = artuga(
        d,
        &[
            "detect",
            "cut.mcap",
            "--topic",
            "/cam/image_raw",
            "--dict",
            "4x4_50",
            "--json",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("cut.mcap: damaged at byte"), "{stderr}");
}

#[test]
fn an_unknown_message_encoding_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut w = mcap::Writer::new(std::io::Cursor::new(Vec::new())).unwrap();
    let schema = w
        .add_schema("foxglove.RawImage", "jsonschema", b"{}")
        .unwrap();
    let channel = w
        .add_channel(schema, "/cam/json", "json", &Default::default())
        .unwrap();
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: channel,
            sequence: 0,
            log_time: T0,
            publish_time: T0,
        },
        b"{}",
    )
    .unwrap();
    w.finish().unwrap();
    let bytes = w.into_inner().into_inner();
    write_tmp(dir.path(), "j.mcap", &bytes);
    refused(
        dir.path(),
        &[
            "detect",
            "j.mcap",
            "--topic",
            "/cam/json",
            "--dict",
            "4x4_50",
        ],
        "topic '/cam/json' has message encoding 'json'; allowed: cdr (ROS 2) or ros1",
    );
}

#[test]
fn detect_over_the_flight_prints_one_line_per_frame() {
    let dir = tempfile::tempdir().unwrap();
    write_tmp(dir.path(), "f.mcap", &flight());
    let out = artuga(
        dir.path(),
        &[
            "detect",
            "f.mcap",
            "--topic",
            "/cam/image_raw",
            "--dict",
            "4x4_50",
            "--json",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 5);
    for (i, l) in lines.iter().enumerate() {
        assert_eq!(l["topic"], "/cam/image_raw");
        assert_eq!(
            l["stamp_ns"].as_i64().unwrap(),
            (T0 + i as u64 * 200_000_000) as i64
        );
        assert!((l["time_s"].as_f64().unwrap() - 0.2 * i as f64).abs() < 1e-9);
        assert_eq!(l["width"], 40);
        assert_eq!(l["detections"].as_array().unwrap().len(), 0);
    }
}

/// Damaged flights and messages: every prefix of the file, and bytes flipped through it, end
/// in an error or a result, never a panic (the test fails on any panic).
#[test]
fn damaged_flights_and_messages_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = flight();
    let path = dir.path().join("x.mcap");
    let decode_all = |path: &Path| {
        let _ = log::info(path);
        let _ = log::read(path, &Selection::default(), |r| {
            let _ = messages::image(r.wire, r.data, r.type_name);
            let _ = messages::point_cloud2(r.wire, r.data, r.type_name);
            let _ = messages::camera_info(r.wire, r.data, r.type_name);
            let _ = messages::compressed_image(r.wire, r.data, r.type_name);
            let _ = messages::tf_message(r.wire, r.data, r.type_name);
            Ok::<(), log::LogError>(())
        });
    };
    let step = (bytes.len() / 150).max(1);
    for cut in (0..bytes.len()).step_by(step) {
        std::fs::write(&path, &bytes[..cut]).unwrap();
        decode_all(&path);
    }
    for at in (0..bytes.len()).step_by(step) {
        let mut b = bytes.clone();
        b[at] ^= 0xFF;
        std::fs::write(&path, &b).unwrap();
        decode_all(&path);
    }
    // The messages themselves, cut at every byte and flipped, in both wire formats.
    let img = image_cdr(0, "c", &Pixels::Gray8(&card(4, 3, 0)));
    let cloud = point_cloud2_cdr(0, "l", &scan());
    let info = camera_info_cdr(
        0,
        "c",
        &Camera::new(4, 3, 5.0, 5.0, 1.5, 1.0, [0.0; 5]).unwrap(),
    );
    for m in [img, cloud, info] {
        for cut in 0..m.len() {
            for wire in [Wire::Cdr, Wire::Ros1] {
                let part = &m[..cut];
                let _ = messages::image(wire, part, "t");
                let _ = messages::point_cloud2(wire, part, "t");
                let _ = messages::camera_info(wire, part, "t");
                let _ = messages::tf_message(wire, part, "t");
                let mut flipped = m.clone();
                flipped[cut] ^= 0xA5;
                let _ = messages::image(wire, &flipped, "t");
                let _ = messages::point_cloud2(wire, &flipped, "t");
                let _ = messages::camera_info(wire, &flipped, "t");
            }
        }
    }
}

/// A ROS 1 bag by hand (the documented 2.0 layout: bag header, an uncompressed chunk with a
/// connection and two messages, the index), read through its index and without it.
#[test]
fn a_ros1_bag_reads_with_and_without_its_index() {
    fn field(name: &str, value: &[u8]) -> Vec<u8> {
        let mut f = ((name.len() + 1 + value.len()) as u32)
            .to_le_bytes()
            .to_vec();
        f.extend_from_slice(name.as_bytes());
        f.push(b'=');
        f.extend_from_slice(value);
        f
    }
    fn record(fields: &[Vec<u8>], data: &[u8]) -> Vec<u8> {
        let header: Vec<u8> = fields.concat();
        let mut r = (header.len() as u32).to_le_bytes().to_vec();
        r.extend_from_slice(&header);
        r.extend_from_slice(&(data.len() as u32).to_le_bytes());
        r.extend_from_slice(data);
        r
    }
    fn time(ns: u64) -> Vec<u8> {
        let mut t = ((ns / 1_000_000_000) as u32).to_le_bytes().to_vec();
        t.extend_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
        t
    }
    // A ROS 1 mono8 Image 3 x 2.
    fn ros1_image(ns: u64) -> Vec<u8> {
        let mut m = 0u32.to_le_bytes().to_vec();
        m.extend_from_slice(&time(ns));
        m.extend_from_slice(&1u32.to_le_bytes());
        m.push(b'c');
        m.extend_from_slice(&2u32.to_le_bytes());
        m.extend_from_slice(&3u32.to_le_bytes());
        m.extend_from_slice(&5u32.to_le_bytes());
        m.extend_from_slice(b"mono8");
        m.push(0);
        m.extend_from_slice(&3u32.to_le_bytes());
        m.extend_from_slice(&6u32.to_le_bytes());
        m.extend_from_slice(&[9, 8, 7, 6, 5, 4]);
        m
    }
    let conn = record(
        &[
            field("op", &[7]),
            field("conn", &0u32.to_le_bytes()),
            field("topic", b"/cam/image_raw"),
        ],
        &[
            field("topic", b"/cam/image_raw"),
            field("type", b"sensor_msgs/Image"),
        ]
        .concat(),
    );
    let msg = |ns: u64| {
        record(
            &[
                field("op", &[2]),
                field("conn", &0u32.to_le_bytes()),
                field("time", &time(ns)),
            ],
            &ros1_image(ns),
        )
    };
    let inner = [conn.clone(), msg(T0), msg(T0 + 100_000_000)].concat();
    let chunk = record(
        &[
            field("op", &[5]),
            field("compression", b"none"),
            field("size", &(inner.len() as u32).to_le_bytes()),
        ],
        &inner,
    );
    let header_len = |index_pos: u64| {
        let mut r = record(
            &[
                field("op", &[3]),
                field("index_pos", &index_pos.to_le_bytes()),
                field("conn_count", &1u32.to_le_bytes()),
                field("chunk_count", &1u32.to_le_bytes()),
            ],
            &[],
        );
        // Bag headers are padded to 4096 bytes.
        let pad = 4096 - r.len();
        let n = r.len();
        r.truncate(n - 4);
        r.extend_from_slice(&(pad as u32).to_le_bytes());
        r.extend(std::iter::repeat_n(b' ', pad));
        r
    };
    let magic = b"#ROSBAG V2.0\n".to_vec();
    let chunk_pos = (magic.len() + header_len(0).len()) as u64;
    let index_pos = chunk_pos + chunk.len() as u64;
    let mut counts = 0u32.to_le_bytes().to_vec();
    counts.extend_from_slice(&2u32.to_le_bytes());
    let chunk_info = record(
        &[
            field("op", &[6]),
            field("ver", &1u32.to_le_bytes()),
            field("chunk_pos", &chunk_pos.to_le_bytes()),
            field("start_time", &time(T0)),
            field("end_time", &time(T0 + 100_000_000)),
            field("count", &1u32.to_le_bytes()),
        ],
        &counts,
    );
    let closed = [
        magic.clone(),
        header_len(index_pos),
        chunk.clone(),
        conn.clone(),
        chunk_info,
    ]
    .concat();
    let unclosed = [magic, header_len(0), chunk].concat();
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes, indexed) in [
        ("closed.bag", closed, true),
        ("unclosed.bag", unclosed, false),
    ] {
        let path = write_tmp(dir.path(), name, &bytes);
        let info = log::info(&path).unwrap();
        assert_eq!(info.indexed, indexed, "{name}");
        assert_eq!(info.messages, 2, "{name}");
        assert_eq!(info.topics[0].topic.type_name, "sensor_msgs/Image");
        let mut frames = Vec::new();
        log::read(&path, &Selection::default(), |r| {
            frames.push(messages::image(r.wire, r.data, r.type_name).unwrap());
            Ok::<(), log::LogError>(())
        })
        .unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[1].header.stamp_ns, (T0 + 100_000_000) as i64);
        assert_eq!(
            frames[0].image.as_luma8().unwrap().as_raw(),
            &[9, 8, 7, 6, 5, 4]
        );
        // Every prefix: an error or a result, never a panic.
        for cut in 0..bytes.len() {
            std::fs::write(&path, &bytes[..cut]).unwrap();
            let _ = log::info(&path);
            let _ = log::read(
                &path,
                &Selection::default(),
                |_| Ok::<(), log::LogError>(()),
            );
        }
    }
}

/// The synthetic approach of the issue (10 m → 1 m in 6 s, sun glare over 30–45 % of it,
/// darkness over 60–75 %) recorded by `experiment flight` and fused by `fuse FLIGHT`: the
/// track has a position at every LiDAR time (each stretch is seen by at least one sensor: the
/// thermal camera in the glare, where the LiDAR is still too high; the LiDAR in the dark),
/// the visual camera drops out in the glare and the dark. Each contribution is checked
/// against the truth at its own stamp: xOy within 1 cm (measured ≤ 3.7 mm; the marker is near
/// the axis, so the lateral error is the corners' sub-pixel error times z / f), z within 1.5 %
/// of the altitude, the tolerance of the 8 m approach this test ran before (measured ≤ 1.32 %, the thermal camera at 9.4 m: a camera ranges by the
/// marker's apparent size, δz/z = δs/s, and the thermal marker spans ~16 px there with corners
/// good to ~0.15 px, so ~1.3 %; ≤ 0.85 % elsewhere). The fused position, a weighted mean per
/// axis, must lie within the contributions' spread around the truth at the track's time
/// (which differs from theirs by up to the 0.1 s tolerance: at this descent's 1.5 m/s, up to
/// 15 cm in z). The errors against the truth are printed (`--nocapture`).
#[test]
fn a_synthetic_approach_fuses_into_a_continuous_track_near_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = artuga(
        d,
        &[
            "experiment",
            "flight",
            "--from",
            "10",
            "--to",
            "1",
            "--seconds",
            "6",
            "--out",
            "f.mcap",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = artuga(
        d,
        &[
            "fuse",
            "f.mcap",
            "--visual-topic",
            "/camera/image_raw",
            "--thermal-topic",
            "/thermal/image_raw",
            "--lidar-topic",
            "/ouster/points",
            "--plot",
            "track.svg",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let truth: Vec<serde_json::Value> =
        serde_json::from_slice(&std::fs::read(d.join("f.truth.json")).unwrap()).unwrap();
    let truth: std::collections::BTreeMap<i64, &serde_json::Value> = truth
        .iter()
        .map(|t| (t["stamp_ns"].as_i64().unwrap(), t))
        .collect();
    let track: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    // The LiDAR at 10 Hz is the reference: 60 times (0.05 s … 5.95 s).
    assert_eq!(track.len(), 60);
    let mut visual_in = std::collections::BTreeMap::<String, usize>::new();
    // Per sensor and fused: (count, sum of squared 3-D errors, worst 3-D error) against the
    // truth, each at its own stamp (the fused at the track's).
    let mut errors = std::collections::BTreeMap::<String, (usize, f64, f64)>::new();
    let mut note = |name: &str, e: f64| {
        let entry = errors.entry(name.to_string()).or_default();
        *entry = (entry.0 + 1, entry.1 + e * e, entry.2.max(e));
    };
    for s in &track {
        let t = truth[&s["stamp_ns"].as_i64().unwrap()];
        let lighting = t["lighting"].as_str().unwrap().to_string();
        let p = s["position"]
            .as_array()
            .unwrap_or_else(|| panic!("no position at {}", s["time_s"]));
        let q = t["marker_in_camera_m"].as_array().unwrap();
        let v = |a: &[serde_json::Value], i: usize| a[i].as_f64().unwrap();
        let altitude = t["altitude_m"].as_f64().unwrap();
        let (mut worst_xy, mut worst_z) = (0.0f64, 0.0f64);
        for (name, c) in s["sensors"].as_object().unwrap() {
            let Some(cp) = c["position"].as_array() else {
                continue;
            };
            let own = truth[&c["stamp_ns"].as_i64().unwrap()];
            let oq = own["marker_in_camera_m"].as_array().unwrap();
            let oa = own["altitude_m"].as_f64().unwrap();
            let exy = (v(cp, 0) - v(oq, 0)).hypot(v(cp, 1) - v(oq, 1));
            let ez = (v(cp, 2) - v(oq, 2)).abs();
            assert!(exy < 0.01, "{name}: xy error {exy} m at {oa} m");
            assert!(ez < 0.015 * oa, "{name}: z error {ez} m at {oa} m");
            note(name, exy.hypot(ez));
            for a in 0..2 {
                worst_xy = worst_xy.max((v(cp, a) - v(q, a)).abs());
            }
            worst_z = worst_z.max((v(cp, 2) - v(q, 2)).abs());
        }
        let tiny = 1e-9;
        note(
            "fused",
            (0..3)
                .map(|a| (v(p, a) - v(q, a)).powi(2))
                .sum::<f64>()
                .sqrt(),
        );
        assert!(
            (v(p, 0) - v(q, 0)).abs() <= worst_xy + tiny
                && (v(p, 1) - v(q, 1)).abs() <= worst_xy + tiny
        );
        assert!(
            (v(p, 2) - v(q, 2)).abs() <= worst_z + tiny,
            "fused z outside its contributions at {altitude} m"
        );
        let contributed: Vec<&str> = s["contributed"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        if contributed.contains(&"visual") {
            *visual_in.entry(lighting).or_default() += 1;
        }
    }
    for (name, (n, sum, worst)) in &errors {
        eprintln!(
            "approach 10 m -> 1 m, {name}: {n} positions, error against the truth rms {:.1} mm, worst {:.1} mm",
            (sum / *n as f64).sqrt() * 1e3,
            worst * 1e3
        );
    }
    assert_eq!(errors["fused"].0, 60);
    // The visual camera contributes by day, hardly in the glare and the dark (a frame
    // rendered just before a stretch starts may be the nearest to its first time).
    assert!(visual_in["day"] > 30, "{visual_in:?}");
    assert!(
        visual_in.get("sun-glare").copied().unwrap_or(0) <= 1,
        "{visual_in:?}"
    );
    assert!(
        visual_in.get("dark").copied().unwrap_or(0) <= 1,
        "{visual_in:?}"
    );
    let svg = std::fs::read_to_string(d.join("track.svg")).unwrap();
    assert!(
        svg.starts_with("<svg")
            && svg.contains("detection rate")
            && svg.matches("<circle").count() > 100
    );
}

/// The value of every `"time_ms"` key in JSON lines replaced by 0 (the one thing in the
/// output that is measured, not computed).
fn without_times(jsonl: &[u8]) -> String {
    String::from_utf8(jsonl.to_vec())
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            assert!(v["time_ms"].as_f64().unwrap() >= 0.0);
            v["time_ms"] = 0.into();
            v.to_string() + "\n"
        })
        .collect()
}

/// The detector threads over a log change nothing in the output: `detect`, `lidar detect`
/// (CSV byte for byte, JSON lines but for their measured `time_ms`) and `fuse` (byte for
/// byte) print the same with 1, 2 and 3 threads, in message order, on a short low flight
/// where all three sensors see the marker (so the output has detections to reorder).
#[test]
fn threads_print_the_same_as_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = artuga(
        d,
        &[
            "experiment",
            "flight",
            "--from",
            "3",
            "--to",
            "1",
            "--seconds",
            "2",
            "--out",
            "f.mcap",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let runs: [(&str, Vec<&str>); 5] = [
        (
            "detect csv",
            vec![
                "detect",
                "f.mcap",
                "--topic",
                "/camera/image_raw",
                "--dict",
                "4x4_50",
                "--length",
                "0.22",
                "--csv",
            ],
        ),
        (
            "detect json",
            vec![
                "detect",
                "f.mcap",
                "--topic",
                "/thermal/image_raw",
                "--dict",
                "4x4_50",
                "--length",
                "0.22",
                "--json",
            ],
        ),
        (
            "lidar csv",
            vec![
                "lidar",
                "detect",
                "f.mcap",
                "--topic",
                "/ouster/points",
                "--csv",
            ],
        ),
        (
            "lidar json",
            vec![
                "lidar",
                "detect",
                "f.mcap",
                "--topic",
                "/ouster/points",
                "--json",
            ],
        ),
        (
            "fuse",
            vec![
                "fuse",
                "f.mcap",
                "--visual-topic",
                "/camera/image_raw",
                "--thermal-topic",
                "/thermal/image_raw",
                "--lidar-topic",
                "/ouster/points",
            ],
        ),
    ];
    for (what, args) in runs {
        let outputs: Vec<String> = ["1", "2", "3"]
            .iter()
            .map(|n| {
                let mut a = args.clone();
                a.extend(["--threads", n]);
                let out = artuga(d, &a);
                assert_eq!(
                    out.status.code(),
                    Some(0),
                    "{what}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                if what.ends_with("json") {
                    without_times(&out.stdout)
                } else {
                    String::from_utf8(out.stdout).unwrap()
                }
            })
            .collect();
        // Every message is there (5 Hz over 2 s: 11 visual frames, 10 thermal ones 20 ms
        // later; 20 scans at 10 Hz), the
        // marker in more than half (the visual camera is blind in the flight's glare and dark
        // stretches, 30 % of it).
        let lines = outputs[0].lines().count() - usize::from(what.ends_with("csv"));
        assert!(lines >= 10, "{what}: {lines} lines");
        let with_marker = match what {
            "detect csv" | "lidar csv" => outputs[0]
                .lines()
                .skip(1)
                .filter(|l| !l.split(',').nth(3).unwrap().is_empty())
                .count(),
            "fuse" => outputs[0].matches("\"contributed\":[\"").count(),
            _ => outputs[0].matches("\"detections\":[{").count(),
        };
        assert!(
            with_marker * 2 > lines,
            "{what}: {with_marker} of {lines} with the marker"
        );
        assert_eq!(outputs[0], outputs[1], "{what}: 2 threads differ from 1");
        assert_eq!(outputs[0], outputs[2], "{what}: 3 threads differ from 1");
    }
}

/// A rosbag2 sqlite3 database as rosbag2 lays it out (tables `topics` and `messages`; the
/// Python `rosbags` writer's interop test is in tests/interop): read through the bag folder
/// and the .db3 alike, in timestamp order, a window and a topic selecting; every prefix of
/// the file and a flipped byte through it end in an error or a result, never a panic; a file
/// that is only SQLite's header is one line, exit 2.
#[test]
fn a_rosbag2_sqlite3_database_reads_by_folder_and_file() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    let db_path = bag.join("bag_0.db3");
    let db = rusqlite::Connection::open(&db_path).unwrap();
    db.execute_batch(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
             serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
             timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);
         INSERT INTO topics VALUES (1, '/cam/image_raw', 'sensor_msgs/msg/Image', 'cdr', '');
         INSERT INTO topics VALUES (2, '/lidar/points', 'sensor_msgs/msg/PointCloud2', 'cdr', '');",
    )
    .unwrap();
    // Inserted out of time order: the reader gives them by timestamp.
    let frames: Vec<Gray8> = (0..4).map(|k| card(16, 12, k)).collect();
    for (k, f) in frames.iter().enumerate().rev() {
        let t = T0 as i64 + k as i64 * 200_000_000;
        db.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (1, ?1, ?2)",
            rusqlite::params![t, image_cdr(t, "cam", &Pixels::Gray8(f))],
        )
        .unwrap();
    }
    db.execute(
        "INSERT INTO messages (topic_id, timestamp, data) VALUES (2, ?1, ?2)",
        rusqlite::params![T0 as i64 + 50_000_000, point_cloud2_cdr(0, "l", &scan())],
    )
    .unwrap();
    drop(db);
    std::fs::write(
        bag.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths:\n    - bag_0.db3\n  duration:\n    nanoseconds: 600000000\n",
    )
    .unwrap();
    for given in [bag.clone(), bag.join("metadata.yaml"), db_path.clone()] {
        assert!(log::is_log_path(&given), "{}", given.display());
        let info = log::info(&given).unwrap();
        assert_eq!(info.format, "rosbag2 sqlite3");
        assert_eq!(info.messages, 5);
        assert_eq!((info.start_ns, info.end_ns), (T0, T0 + 600_000_000));
        let mut got = Vec::new();
        log::read(
            &given,
            &Selection {
                topics: vec!["/cam/image_raw".into()],
                start_s: Some(0.1),
                end_s: None,
                ..Selection::default()
            },
            |r| {
                let frame = messages::image(r.wire, r.data, r.type_name).unwrap();
                got.push((r.log_time_ns, frame.image.to_luma8().into_raw()));
                Ok::<(), log::LogError>(())
            },
        )
        .unwrap();
        let want: Vec<(u64, Vec<u8>)> = (1..4)
            .map(|k| (T0 + k as u64 * 200_000_000, frames[k].data.clone()))
            .collect();
        assert_eq!(got, want, "{}", given.display());
    }
    let missing = log::read(
        &bag,
        &Selection {
            topics: vec!["/nope".into()],
            ..Selection::default()
        },
        |_| Ok::<(), log::LogError>(()),
    )
    .unwrap_err()
    .to_string();
    assert!(
        missing
            .ends_with("topic '/nope' is not in the log; allowed: /cam/image_raw, /lidar/points"),
        "{missing}"
    );
    let bytes = std::fs::read(&db_path).unwrap();
    let path = dir.path().join("x.db3");
    let step = (bytes.len() / 60).max(1);
    for at in (0..bytes.len()).step_by(step) {
        std::fs::write(&path, &bytes[..at]).unwrap();
        let _ = log::info(&path);
        let _ = log::read(&path, &Selection::default(), |r| {
            let _ = messages::image(r.wire, r.data, r.type_name);
            let _ = messages::point_cloud2(r.wire, r.data, r.type_name);
            Ok::<(), log::LogError>(())
        });
        let mut b = bytes.clone();
        b[at] ^= 0xFF;
        std::fs::write(&path, &b).unwrap();
        let _ = log::info(&path);
        let _ = log::read(
            &path,
            &Selection::default(),
            |_| Ok::<(), log::LogError>(()),
        );
    }
    write_tmp(dir.path(), "head.db3", &bytes[..16]);
    refused(dir.path(), &["log", "info", "head.db3"], "head.db3");
}

/// A message that does not decode is one error line and the others are processed, in
/// message order whatever the threads: a flight of 6 frames whose 2nd and 5th are cut short
/// prints 4 reports and 2 error lines (naming each bad frame's log time, in order), the same
/// bytes on stdout and stderr with 1 and with 2 threads, exit 0; a flight of only bad frames
/// is refused (exit 2) with either.
#[test]
fn bad_messages_are_reported_in_order_with_threads() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, bad: &[u64]| {
        let mut w = FlightWriter::new().unwrap();
        for i in 0..6u64 {
            let t = T0 + i * 200_000_000;
            let mut m = image_cdr(t as i64, "cam", &Pixels::Gray8(&card(40, 30, i as u32)));
            if bad.contains(&i) {
                m.truncate(m.len() - 100);
            }
            w.write("/cam/image_raw", "sensor_msgs/msg/Image", t, &m)
                .unwrap();
        }
        write_tmp(dir.path(), name, &w.finish().unwrap());
    };
    write("some.mcap", &[1, 4]);
    write("all.mcap", &[0, 1, 2, 3, 4, 5]);
    let run = |name: &str, threads: &str| {
        artuga(
            dir.path(),
            &[
                "detect",
                name,
                "--topic",
                "/cam/image_raw",
                "--dict",
                "4x4_50",
                "--csv",
                "--threads",
                threads,
            ],
        )
    };
    let one = run("some.mcap", "1");
    let two = run("some.mcap", "2");
    for out in [&one, &two] {
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let stdout = String::from_utf8(one.stdout.clone()).unwrap();
    let stamps: Vec<&str> = stdout
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    let want: Vec<String> = [0u64, 2, 3, 5]
        .iter()
        .map(|i| (T0 + i * 200_000_000).to_string())
        .collect();
    assert_eq!(stamps, want);
    let stderr = String::from_utf8(one.stderr.clone()).unwrap();
    let errors: Vec<&str> = stderr.lines().collect();
    assert_eq!(errors.len(), 2, "{stderr}");
    for (line, i) in errors.iter().zip([1u64, 4]) {
        assert!(line.starts_with("error: "), "{line}");
        assert!(line.contains(&(T0 + i * 200_000_000).to_string()), "{line}");
    }
    assert_eq!(one.stdout, two.stdout);
    assert_eq!(one.stderr, two.stderr);
    for threads in ["1", "2"] {
        let out = run("all.mcap", threads);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("none of the 6 message(s) on /cam/image_raw could be decoded"),
            "{stderr}"
        );
    }
}

/// A chunk that does not decompress (its zstd frame's magic overwritten) in an indexed file:
/// the messages before it are printed, then one line names the chunk's offset, exit 2; the
/// same with the chunks decompressed on 2 detector threads as on the reading one.
#[test]
fn a_chunk_that_does_not_decompress_is_damage_at_its_offset_with_any_threads() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = artuga(
        d,
        &["experiment", "flight", "--seconds", "2", "--out", "f.mcap"],
    );
    assert_eq!(out.status.code(), Some(0));
    let mut bytes = std::fs::read(d.join("f.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let lidar = summary
        .channels
        .iter()
        .find(|(_, c)| c.topic == "/ouster/points")
        .map(|(id, _)| *id)
        .unwrap();
    let mut chunks: Vec<_> = summary
        .chunk_indexes
        .iter()
        .filter(|c| c.compression == "zstd" && c.message_index_offsets.contains_key(&lidar))
        .collect();
    chunks.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
    let bad = chunks[chunks.len() / 2];
    let at = bad.compressed_data_offset().unwrap();
    assert_eq!(
        &bytes[at as usize..at as usize + 4],
        &[0x28, 0xB5, 0x2F, 0xFD]
    );
    bytes[at as usize..at as usize + 4].copy_from_slice(b"JUNK");
    std::fs::write(d.join("f.mcap"), &bytes).unwrap();
    let mut printed = Vec::new();
    for threads in ["1", "2"] {
        let out = artuga(
            d,
            &[
                "lidar",
                "detect",
                "f.mcap",
                "--topic",
                "/ouster/points",
                "--csv",
                "--threads",
                threads,
            ],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains(&format!("damaged at byte {at}")),
            "{stderr}"
        );
        printed.push(out.stdout);
    }
    let rows = String::from_utf8_lossy(&printed[0]).lines().count();
    assert!(rows > 2, "the scans before the chunk are printed");
    assert_eq!(printed[0], printed[1]);
}

//! A seeded mutation fuzzer for the recorded-flight readers (`formats::log`): MCAP files, and
//! the messages inside them in both wire formats (cargo-fuzz needs a nightly toolchain; this
//! runs on stable, as `fuzz_cloud` does).
//!
//! `cargo run --release --example fuzz_log -- SECONDS [SEED] [CRASH_DIR]`. The corpus: a small
//! flight written by `formats::log::write` (an image, a camera_info, two point clouds, a
//! transform message; zstd chunks), the same messages in a rosbag2 sqlite3 database (.db3,
//! the tables rosbag2 writes), and each message alone. Each iteration mutates one corpus
//! entry (bit flips, byte sets, 4-byte lengths set small or huge, truncations, inserts,
//! deletes) and reads it under `catch_unwind`: a file through `log::info` and `log::read` with
//! every decoder on every message, a message through every decoder in CDR and ROS 1. Prints
//! the iterations and every panic; saves each panicking input to CRASH_DIR (default
//! `fuzz-crashes/`) and exits 1 if any.

use artuga::formats::cloud::{CloudPoint, Fields, PointCloud};
use artuga::formats::log::messages::{self, Transform};
use artuga::formats::log::wire::Wire;
use artuga::formats::log::write::{
    FlightWriter, Pixels, camera_info_cdr, image_cdr, point_cloud2_cdr, tf_message_cdr,
};
use artuga::formats::log::{self, Selection};
use artuga::model::camera::Camera;
use artuga::model::image::Gray8;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn corpus() -> (Vec<u8>, Vec<Vec<u8>>) {
    let image = Gray8 {
        width: 6,
        height: 4,
        data: (0..24).collect(),
    };
    let mut points: Vec<CloudPoint> = (0..8)
        .map(|k| CloudPoint::new(k as f32, 1.0, -0.5, 10.0 * k as f32))
        .collect();
    points[2] = CloudPoint::no_return(0);
    let cloud = PointCloud {
        points,
        width: 4,
        height: 2,
        fields: Fields {
            ring: true,
            reflectivity: true,
        },
    };
    let camera = Camera::new(6, 4, 5.0, 5.0, 2.5, 1.5, [0.1, 0.0, 0.0, 0.0, 0.0]).expect("camera");
    let tf = [Transform {
        stamp_ns: 0,
        parent: "camera".into(),
        child: "lidar".into(),
        translation: [0.1, 0.0, 0.0],
        rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
    }];
    let messages = vec![
        image_cdr(1, "c", &Pixels::Gray8(&image)),
        camera_info_cdr(1, "c", &camera),
        point_cloud2_cdr(2, "l", &cloud),
        tf_message_cdr(&tf),
    ];
    let mut w = FlightWriter::with_chunk_size(Some(200)).expect("writer");
    let types = [
        "sensor_msgs/msg/Image",
        "sensor_msgs/msg/CameraInfo",
        "sensor_msgs/msg/PointCloud2",
        "tf2_msgs/msg/TFMessage",
    ];
    let topics = ["/c/image_raw", "/c/camera_info", "/l/points", "/tf_static"];
    for (i, m) in messages.iter().enumerate() {
        w.write(topics[i], types[i], 1 + i as u64, m)
            .expect("write");
    }
    (w.finish().expect("finish"), messages)
}

/// The corpus messages in a rosbag2 sqlite3 database (rosbag2's schema, version 9 tables).
fn db3(messages: &[Vec<u8>]) -> Vec<u8> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("corpus.db3");
    let db = rusqlite::Connection::open(&path).expect("sqlite");
    db.execute_batch(
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         INSERT INTO schema VALUES (4, 'humble');
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
             serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
             type_description_hash TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
             timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
    )
    .expect("tables");
    let types = [
        "sensor_msgs/msg/Image",
        "sensor_msgs/msg/CameraInfo",
        "sensor_msgs/msg/PointCloud2",
        "tf2_msgs/msg/TFMessage",
    ];
    for (i, m) in messages.iter().enumerate() {
        db.execute(
            "INSERT INTO topics VALUES (?1, ?2, ?3, 'cdr', '', '')",
            rusqlite::params![i as i64 + 1, format!("/t{i}"), types[i]],
        )
        .expect("topic");
        db.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)",
            rusqlite::params![i as i64 + 1, 1 + i as i64, m],
        )
        .expect("message");
    }
    drop(db);
    std::fs::read(&path).expect("read back")
}

fn mutate(rng: &mut ChaCha8Rng, mut b: Vec<u8>) -> Vec<u8> {
    for _ in 0..1 + rng.next_u32() % 4 {
        let len = b.len().max(1);
        let at = rng.next_u32() as usize % len;
        match rng.next_u32() % 7 {
            0 if !b.is_empty() => b[at] ^= 1 << (rng.next_u32() % 8),
            1 if !b.is_empty() => b[at] = rng.next_u32() as u8,
            2 if at + 4 <= b.len() => {
                let v: u32 =
                    [0, 1, 3, 255, 65_535, 0x7FFF_FFFF, u32::MAX][rng.next_u32() as usize % 7];
                b[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            3 => b.truncate(at),
            4 => b.insert(at.min(b.len()), rng.next_u32() as u8),
            5 if !b.is_empty() => {
                b.remove(at);
            }
            _ => {}
        }
    }
    b
}

fn read_file(path: &Path) {
    let _ = log::info(path);
    let _ = log::read(path, &Selection::default(), |r| {
        decode(r.wire, r.data);
        Ok::<(), log::LogError>(())
    });
}

fn decode(wire: Wire, data: &[u8]) {
    let _ = messages::image(wire, data, "t");
    let _ = messages::compressed_image(wire, data, "t");
    let _ = messages::point_cloud2(wire, data, "t");
    let _ = messages::camera_info(wire, data, "t");
    let _ = messages::tf_message(wire, data, "t");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let crash_dir = PathBuf::from(args.get(3).map_or("fuzz-crashes", String::as_str));
    let (file, messages) = corpus();
    let files = [(file, "f.mcap"), (db3(&messages), "f.db3")];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dir = tempfile::tempdir().expect("temp dir");
    std::panic::set_hook(Box::new(|_| {}));
    let end = Instant::now() + Duration::from_secs(seconds);
    let (mut iterations, mut panics) = (0u64, 0u64);
    while Instant::now() < end {
        let k = rng.next_u32() as usize % (messages.len() + files.len());
        let input = mutate(
            &mut rng,
            match files.get(k) {
                Some((file, _)) => file.clone(),
                None => messages[k - files.len()].clone(),
            },
        );
        let outcome = if let Some((_, name)) = files.get(k) {
            let path = dir.path().join(name);
            std::fs::write(&path, &input).expect("write");
            catch_unwind(AssertUnwindSafe(|| read_file(&path)))
        } else {
            catch_unwind(AssertUnwindSafe(|| {
                decode(Wire::Cdr, &input);
                decode(Wire::Ros1, &input);
            }))
        };
        if outcome.is_err() {
            panics += 1;
            std::fs::create_dir_all(&crash_dir).expect("crash dir");
            let name = crash_dir.join(format!("log-{seed}-{iterations}.bin"));
            std::fs::write(&name, &input).expect("save");
            eprintln!("panic: saved {}", name.display());
        }
        iterations += 1;
    }
    println!("{iterations} iterations, {panics} panic(s)");
    if panics > 0 {
        std::process::exit(1);
    }
}

//! Point-cloud files for the interop suite (`tests/interop/test_cloud.py`).
//!
//! `cargo run --release --example cloud_samples -- OUT` writes two clouds in every format and
//! encoding we write: `OUT/{unorganised,organised}_{ascii,binary,compressed}.pcd`,
//! `OUT/{…}_{ascii,binary}.ply`, `OUT/{…}.csv`, and `OUT/truth.json` with each cloud's width,
//! height, fields and points (`[x, y, z, intensity, ring, reflectivity]`, `null` for NaN).
//! The unorganised cloud (500 points, no ring/reflectivity) is a tilted plate with a bright
//! patch; the organised one is a 16 × 32 scan grid with ring and reflectivity and NaN
//! no-return points.
//!
//! `cargo run --release --example cloud_samples -- --read FILE…` reads each file with
//! `artuga::formats::cloud::read` and prints one JSON object per line: `{"file", "width", "height",
//! "fields", "points"}` on success, `{"file", "error"}` otherwise.

use artuga::formats::cloud::{self, CloudPoint, Encoding, Fields, PointCloud};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

fn unorganised() -> PointCloud {
    let points = (0..500)
        .map(|k| {
            let (u, v) = (
                (k % 25) as f32 * 0.011 - 0.13,
                (k / 25) as f32 * 0.013 - 0.12,
            );
            let bright = u.abs() < 0.05 && v.abs() < 0.05;
            CloudPoint::new(
                1.2 + 0.3 * u,
                u,
                v + 0.1 * u * v,
                if bright {
                    1500.0 + k as f32
                } else {
                    40.0 + (k % 7) as f32 / 3.0
                },
            )
        })
        .collect();
    PointCloud::unorganised(points, Fields::default())
}

fn organised() -> PointCloud {
    let (width, height) = (32, 16);
    let mut points = Vec::with_capacity(width * height);
    for row in 0..height {
        for col in 0..width {
            if (row * width + col) % 11 == 3 {
                points.push(CloudPoint::no_return(row as u16));
                continue;
            }
            let azimuth = (col as f32 / width as f32 - 0.5) * 0.7;
            let elevation = (0.5 - row as f32 / height as f32) * 0.37;
            let range = 2.0 + 0.01 * col as f32 + 1.0e-3 * row as f32;
            points.push(CloudPoint {
                position: [
                    range * elevation.cos() * azimuth.cos(),
                    range * elevation.cos() * azimuth.sin(),
                    range * elevation.sin(),
                ],
                intensity: (col * 37 + row * 11) as f32 / 7.0,
                ring: row as u16,
                reflectivity: ((row * width + col) * 97 % 65536) as u16,
            });
        }
    }
    PointCloud {
        points,
        width,
        height,
        fields: Fields {
            ring: true,
            reflectivity: true,
        },
    }
}

fn number(v: f32) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn describe(c: &PointCloud) -> Value {
    let points: Vec<Value> = c
        .points
        .iter()
        .map(|p| {
            json!([
                number(p.position[0]),
                number(p.position[1]),
                number(p.position[2]),
                number(p.intensity),
                p.ring,
                p.reflectivity
            ])
        })
        .collect();
    json!({
        "width": c.width,
        "height": c.height,
        "fields": {"ring": c.fields.ring, "reflectivity": c.fields.reflectivity},
        "points": points,
    })
}

fn write_samples(out: &Path) {
    std::fs::create_dir_all(out).expect("out folder");
    let mut truth = serde_json::Map::new();
    for (name, c) in [("unorganised", unorganised()), ("organised", organised())] {
        for (suffix, encoding) in [("ascii", Encoding::Ascii), ("binary", Encoding::Binary)] {
            for ext in ["pcd", "ply"] {
                let path = out.join(format!("{name}_{suffix}.{ext}"));
                cloud::write(&path, &c, encoding).expect("write");
            }
        }
        let compressed = cloud::pcd::to_bytes_compressed(&c).expect("compress");
        std::fs::write(out.join(format!("{name}_compressed.pcd")), compressed).expect("write");
        cloud::write(&out.join(format!("{name}.csv")), &c, Encoding::Ascii).expect("write");
        truth.insert(name.to_string(), describe(&c));
    }
    std::fs::write(
        out.join("truth.json"),
        serde_json::to_string(&Value::Object(truth)).expect("json"),
    )
    .expect("write");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("--read") => {
            for file in &args[1..] {
                let line = match cloud::read(Path::new(file)) {
                    Ok(c) => {
                        let mut v = describe(&c);
                        v["file"] = json!(file);
                        v
                    }
                    Err(e) => json!({"file": file, "error": e.to_string()}),
                };
                println!("{line}");
            }
        }
        Some(out) => write_samples(&PathBuf::from(out)),
        None => {
            eprintln!("usage: cloud_samples OUT | cloud_samples --read FILE...");
            std::process::exit(2);
        }
    }
}

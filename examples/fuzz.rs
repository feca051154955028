//! A seeded mutation fuzzer for the parsers and the detector (cargo-fuzz needs a nightly
//! toolchain, which this project's machines cannot fetch; this harness does the same job on
//! stable): it mutates valid inputs (bit flips, byte insertions and deletions, splices, random
//! numbers in text) and feeds them to the code under test, catching any panic.
//!
//! `cargo run --release --example fuzz -- TARGET SECONDS [SEED]`, TARGET one of `image`
//! (file bytes → decode → detect), `detect` (random scenes → detect), `camera` (camera YAML),
//! `dictionary` (dictionary files). Exits 1 and prints the input on the first panic.

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

fn mutate(rng: &mut ChaCha8Rng, input: &[u8]) -> Vec<u8> {
    let mut out = input.to_vec();
    let edits = 1 + rng.next_u32() % 8;
    for _ in 0..edits {
        let len = out.len().max(1);
        let at = (rng.next_u64() as usize) % len;
        match rng.next_u32() % 6 {
            0 if !out.is_empty() => out[at] ^= 1 << (rng.next_u32() % 8),
            1 if !out.is_empty() => out[at] = rng.next_u32() as u8,
            2 => out.insert(at.min(out.len()), rng.next_u32() as u8),
            3 if !out.is_empty() => {
                out.remove(at);
            }
            4 => {
                let digits = format!("{}", (rng.next_u64() as i64) >> (rng.next_u32() % 60));
                for (k, b) in digits.bytes().enumerate() {
                    out.insert((at + k).min(out.len()), b);
                }
            }
            _ => {
                let cut = (rng.next_u64() as usize) % len;
                out.truncate(cut.max(at));
            }
        }
    }
    out
}

fn random_scene(rng: &mut ChaCha8Rng) -> artuga::model::image::Gray8 {
    let w = 2 + rng.next_u32() % 300;
    let h = 2 + rng.next_u32() % 300;
    let mut img = artuga::model::image::Gray8::filled(w, h, rng.next_u32() as u8);
    for _ in 0..rng.next_u32() % 12 {
        let (x0, y0) = (rng.next_u32() % w, rng.next_u32() % h);
        let (x1, y1) = (
            (x0 + rng.next_u32() % 120).min(w),
            (y0 + rng.next_u32() % 120).min(h),
        );
        let v = rng.next_u32() as u8;
        for y in y0..y1 {
            for x in x0..x1 {
                img.data[(y * w + x) as usize] = v;
            }
        }
    }
    if rng.next_u32().is_multiple_of(2) {
        for p in img.data.iter_mut() {
            *p = p.wrapping_add((rng.next_u32() % 32) as u8);
        }
    }
    img
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: fuzz image|detect|camera|dictionary SECONDS [SEED]");
        std::process::exit(2);
    }
    let target = args[1].as_str();
    let seconds: u64 = args[2].parse().unwrap_or(10);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let root = env!("CARGO_MANIFEST_DIR");
    let dict = artuga::model::dictionary::builtin("4x4_50").expect("builtin");
    let config = artuga::sensing::detect::DetectorConfig {
        inverted: true,
        ..artuga::sensing::detect::DetectorConfig::default()
    };
    let marker = artuga::model::marker::Marker::new(dict.clone(), 7, 20.0, 1, 1).expect("marker");
    let png =
        artuga::output::export::png::to_png(&artuga::designs::marker::drawing(&marker), 150.0)
            .expect("png");
    let seeds: Vec<Vec<u8>> = match target {
        "image" => vec![png.clone()],
        "camera" => {
            let camera = artuga::model::camera::Camera::visual_preset();
            vec![
                std::fs::read(format!("{root}/tests/data/ubiquity_camera.yml")).expect("seed"),
                artuga::formats::camera_file::to_opencv_yaml(&camera).into_bytes(),
                artuga::formats::camera_file::to_ros_yaml(&camera, "cam").into_bytes(),
            ]
        }
        "dictionary" => {
            let mut seeds =
                vec![std::fs::read(format!("{root}/dictionaries/4x4_50.txt")).expect("seed")];
            // OpenCV's dictionary YAML (the ArUco tutorial's), from the real data when present.
            let realdata = std::env::var("ARTUGA_REALDATA")
                .unwrap_or_else(|_| format!("{root}/../shared/realdata"));
            if let Ok(yaml) =
                std::fs::read(format!("{realdata}/opencv_contrib_aruco/tutorial_dict.yml"))
            {
                seeds.push(yaml);
            }
            seeds
        }
        _ => Vec::new(),
    };
    let deadline = Instant::now() + Duration::from_secs(seconds);
    let mut runs = 0u64;
    let dir = std::env::temp_dir().join(format!("artuga-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    while Instant::now() < deadline {
        let input = if seeds.is_empty() {
            Vec::new()
        } else {
            let pick = (rng.next_u32() as usize) % seeds.len();
            mutate(&mut rng, &seeds[pick])
        };
        let scene = random_scene(&mut rng);
        let result = catch_unwind(AssertUnwindSafe(|| match target {
            "image" => {
                let path = dir.join("input.img");
                std::fs::write(&path, &input).expect("write");
                if let Ok(g) = artuga::formats::image::read_gray(&path) {
                    let _ = artuga::sensing::detect::detect(&g, &dict, &config);
                }
            }
            "detect" => {
                for d in artuga::sensing::detect::detect(&scene, &dict, &config) {
                    assert!(d.corners.iter().all(|c| c.x.is_finite() && c.y.is_finite()));
                }
            }
            "camera" => {
                let text = String::from_utf8_lossy(&input);
                let _ = artuga::formats::camera_file::parse("fuzz.yml", &text);
                let _ = artuga::formats::camera_file::parse_for_image("fuzz.yml", &text, 640, 480);
            }
            "dictionary" => {
                let text = String::from_utf8_lossy(&input);
                let _ = artuga::model::dictionary::format::parse_any("fuzz", &text);
            }
            other => {
                eprintln!("unknown target {other}");
                std::process::exit(2);
            }
        }));
        runs += 1;
        if result.is_err() {
            let path = dir.join("crash.bin");
            let _ = std::fs::write(&path, &input);
            eprintln!(
                "{target}: panic after {runs} runs; input saved to {}",
                path.display()
            );
            std::process::exit(1);
        }
    }
    println!("{target}: {runs} inputs in {seconds} s, no panic (seed {seed})");
}

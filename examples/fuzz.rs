//! A seeded mutation fuzzer for the parsers and the detector (cargo-fuzz needs a nightly
//! toolchain, which this project's machines cannot fetch; this harness does the same job on
//! stable): it mutates valid inputs (bit flips, byte insertions and deletions, splices, random
//! numbers in text) and feeds them to the code under test, catching any panic.
//!
//! `cargo run --release --example fuzz -- TARGET SECONDS [SEED]`, TARGET one of `image`
//! (file bytes → decode → detect), `detect` (random scenes → detect), `camera` (camera YAML),
//! `dictionary` (dictionary files, text and YAML), `template` (TOML and JSON templates of every
//! design → parameters → the design made), `numbers` (every numeric parameter of every design
//! drawn across its whole range, with infinities, NaN and odd units → the design made),
//! `board` (board.yaml / board.json), `array` (MarkerMap YAML of an array, and array templates),
//! `fuse` (fuse input and weights files → the fusion). Exits 1 and prints the input on the
//! first panic.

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

/// The files of a made design whose paths end with one of `ends`.
fn made_files(made: &artuga::designs::Made, ends: &[&str]) -> Vec<Vec<u8>> {
    made.files()
        .expect("files")
        .into_iter()
        .filter(|f| ends.iter().any(|e| f.path.ends_with(e)))
        .map(|f| f.bytes)
        .collect()
}

/// How many fuzzed templates made a design (the rest were refused).
static MADE: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// A template's design made from its parameters (the files too, but for the raster, which
/// only costs time), as `artuga make --config` does.
fn make_template(text: &str) {
    use artuga::designs::template::{DesignKind, design_of, parse};
    let made = match design_of("fuzz.toml", text) {
        Ok(DesignKind::Marker) => {
            parse("fuzz.toml", text).and_then(|p| artuga::designs::marker::make(&p))
        }
        Ok(DesignKind::Sheet) => {
            parse("fuzz.toml", text).and_then(|p| artuga::designs::sheet::make(&p))
        }
        Ok(DesignKind::Artuga) => {
            parse("fuzz.toml", text).and_then(|p| artuga::designs::artuga::make::make(&p))
        }
        Ok(DesignKind::Board) => {
            parse("fuzz.toml", text).and_then(|p| artuga::designs::board::make::make(&p))
        }
        Ok(DesignKind::Array) => {
            parse("fuzz.toml", text).and_then(|p| artuga::designs::array::make::make(&p))
        }
        Ok(DesignKind::Kit) | Err(_) => return,
    };
    if let Ok(mut made) = made {
        MADE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        made.artifacts
            .retain(|a| a.content.format() != artuga::output::Format::Png);
        if let Ok(files) = made.files() {
            for f in files {
                if matches!(
                    f.format,
                    artuga::output::Format::Svg | artuga::output::Format::Json
                ) {
                    let text = String::from_utf8_lossy(&f.bytes);
                    assert!(
                        !text.contains("NaN") && !text.contains("inf\""),
                        "{}: a non-finite number",
                        f.path
                    );
                }
            }
        }
    }
}

/// `template` with every number (and every quoted length) replaced, with odds, by a value drawn
/// across the whole range: random bit patterns, 0, negatives, ±inf, NaN, huge and tiny, with
/// and without units.
fn random_numbers(rng: &mut ChaCha8Rng, template: &str) -> String {
    let value = |rng: &mut ChaCha8Rng| -> String {
        let units = ["", "mm", "cm", "m", "in", "um", "km", "px"];
        let unit = units[rng.next_u32() as usize % units.len()];
        let number = match rng.next_u32() % 10 {
            0 => f64::from_bits(rng.next_u64()).to_string(),
            1 => "inf".to_string(),
            2 => "-inf".to_string(),
            3 => "nan".to_string(),
            4 => "0".to_string(),
            5 => format!("-{}", rng.next_u32() % 1000),
            6 => format!("1e{}", (rng.next_u32() % 617) as i32 - 308),
            7 => (rng.next_u64() as i64).to_string(),
            _ => format!("{}", f64::from(rng.next_u32() % 100_000) / 100.0),
        };
        format!("{number}{unit}")
    };
    let mut out = String::new();
    for line in template.lines() {
        match line.split_once('=') {
            Some((key, rest)) if rng.next_u32().is_multiple_of(2) => {
                let rest = rest.trim();
                let v = value(rng);
                if rest.starts_with('"') {
                    out.push_str(&format!("{key}= \"{v}\"\n"));
                } else if v.chars().all(|c| c.is_ascii_digit() || "-+.eE".contains(c))
                    || ["inf", "-inf", "nan"].contains(&v.as_str())
                {
                    out.push_str(&format!("{key}= {v}\n"));
                } else {
                    out.push_str(&format!("{key}= \"{v}\"\n"));
                }
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!(
            "usage: fuzz image|detect|camera|dictionary|template|numbers|board|array|fuse SECONDS [SEED]"
        );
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
        "template" | "numbers" => ["array-paper", "artuga-220", "artuga-kit-220", "board-4x11", "sheet-a4-50mm"]
            .iter()
            .map(|t| std::fs::read(format!("{root}/templates/{t}.toml")).expect("seed"))
            .chain([b"design = \"marker\"\nsize = \"50mm\"\nid = 3\n".to_vec()])
            .collect(),
        "board" => {
            let made = artuga::designs::board::make::make(&Default::default()).expect("board");
            made_files(&made, &["board.json", "board.yaml"])
        }
        "array" => {
            let made = artuga::designs::array::make::make(&Default::default()).expect("array");
            let mut seeds = made_files(&made, &[".yml", ".yaml"]);
            seeds.push(std::fs::read(format!("{root}/templates/array-paper.toml")).expect("seed"));
            seeds
        }
        "fuse" => vec![
            std::fs::read(format!("{root}/docs/fuse-input.json")).expect("seed"),
            br#"{"method": "inverse-variance", "characterisation": {"visual": {"mean_xy": 0.005, "sd_xy": 0.002, "mean_z": 0.06, "sd_z": 0.02}, "thermal": {"mean_xy": 0.01, "sd_xy": 0.004, "mean_z": 0.1, "sd_z": 0.03}, "lidar": {"mean_xy": 0.07, "sd_xy": 0.02, "mean_z": 0.02, "sd_z": 0.01}}}"#.to_vec(),
            br#"{"by_altitude": [{"altitude_m": 1, "visual": {"mean_xy": 0.005, "sd_xy": 0.002, "mean_z": 0.06, "sd_z": 0.02}, "thermal": {"mean_xy": 0.01, "sd_xy": 0.004, "mean_z": 0.1, "sd_z": 0.03}, "lidar": {"mean_xy": 0.07, "sd_xy": 0.02, "mean_z": 0.02, "sd_z": 0.01}}]}"#.to_vec(),
        ],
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
            if target == "numbers" {
                // Whole templates with their numbers drawn anew (a mutated template would
                // mostly stop at its syntax).
                random_numbers(&mut rng, &String::from_utf8_lossy(&seeds[pick])).into_bytes()
            } else {
                mutate(&mut rng, &seeds[pick])
            }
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
                let _ = artuga::model::dictionary::format::parse_text("fuzz.txt", &text);
                let _ = artuga::model::dictionary::format::parse_opencv_yaml("fuzz.yml", &text);
            }
            "template" => make_template(&String::from_utf8_lossy(&input)),
            "numbers" => make_template(&String::from_utf8_lossy(&input)),
            "board" => {
                let text = String::from_utf8_lossy(&input);
                let _ = artuga::designs::board::description::parse("fuzz.yaml", &text);
                let _ = artuga::designs::board::description::parse("fuzz.json", &text);
            }
            "array" => {
                let text = String::from_utf8_lossy(&input);
                let _ = artuga::designs::array::pose_table::parse_map("fuzz.yml", &text);
                make_template(&text);
            }
            "fuse" => {
                let text = String::from_utf8_lossy(&input);
                if let Ok((inputs, _)) = artuga::estimation::fusion::parse_input("fuzz.json", &text)
                {
                    for estimates in &inputs {
                        let _ = artuga::estimation::fusion::fuse(
                            estimates,
                            &artuga::estimation::fusion::Weights::paper(),
                        );
                    }
                }
                if let Ok(weights) =
                    artuga::estimation::fusion::Weights::parse_file("fuzz.json", &text)
                {
                    let none = artuga::estimation::fusion::SensorEstimate {
                        position: None,
                        ref_from_sensor: nalgebra::Isometry3::identity(),
                        confidence: 1.0,
                    };
                    let seen = artuga::estimation::fusion::SensorEstimate {
                        position: Some(nalgebra::Point3::new(0.1, 0.2, 1.5)),
                        ..none.clone()
                    };
                    let _ = artuga::estimation::fusion::fuse(&[seen.clone(), seen, none], &weights);
                }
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
    println!(
        "{target}: {runs} inputs in {seconds} s, no panic (seed {seed}); {} made a design",
        MADE.load(std::sync::atomic::Ordering::Relaxed)
    );
}

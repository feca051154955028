//! A seeded mutation fuzzer for the point-cloud readers (cargo-fuzz needs a nightly toolchain,
//! which this project's machines cannot fetch; this harness does the job on stable).
//!
//! `cargo run --release --example fuzz_cloud -- FORMAT SECONDS [SEED] [CRASH_DIR]`, FORMAT one
//! of `pcd`, `ply`, `csv`. The corpus is generated: small clouds (organised and unorganised,
//! with and without ring/reflectivity) written by our writers in every encoding (PCD ascii,
//! binary, binary_compressed; PLY ascii, binary little-endian, plus a big-endian file with a
//! face list; CSV). Each iteration mutates one corpus file (bit flips, byte sets, inserts,
//! deletes, header-number edits with small/huge/negative numbers, truncations, splices with
//! another corpus file, line duplications and deletions) and calls the reader under
//! `catch_unwind`. Prints iterations, how many inputs were accepted and rejected, and every
//! panic; saves each panicking input to CRASH_DIR (default `fuzz-crashes/`) and exits 1 if any.

use artuga::formats::cloud::{CloudPoint, Encoding, Fields, PointCloud, pcd, ply};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn clouds() -> Vec<PointCloud> {
    let mut out = Vec::new();
    for (ring, reflectivity) in [(false, false), (true, true), (true, false)] {
        let fields = Fields { ring, reflectivity };
        let point = |k: usize| CloudPoint {
            position: [k as f32 * 0.25, -(k as f32) / 3.0, 1.5 + k as f32 * 1e-3],
            intensity: (k * 97 % 4096) as f32,
            ring: (k % 4) as u16,
            reflectivity: (k * 13 % 255) as u16,
        };
        out.push(PointCloud::unorganised((0..7).map(point).collect(), fields));
        let mut grid: Vec<CloudPoint> = (0..12).map(point).collect();
        grid[3] = CloudPoint::no_return(0);
        out.push(PointCloud {
            points: grid,
            width: 4,
            height: 3,
            fields,
        });
    }
    out
}

fn corpus(format: &str) -> Vec<Vec<u8>> {
    let mut files = Vec::new();
    for c in clouds() {
        match format {
            "pcd" => {
                files.push(pcd::to_bytes(&c, Encoding::Ascii).unwrap());
                files.push(pcd::to_bytes(&c, Encoding::Binary).unwrap());
                files.push(pcd::to_bytes_compressed(&c).unwrap());
            }
            "ply" => {
                files.push(ply::to_bytes(&c, Encoding::Ascii).unwrap());
                files.push(ply::to_bytes(&c, Encoding::Binary).unwrap());
            }
            _ => files.push(artuga::formats::cloud::csv::to_bytes(&c).unwrap()),
        }
    }
    if format == "ply" {
        // Big-endian, double coordinates, a face list before the vertices.
        let mut b = b"ply\nformat binary_big_endian 1.0\ncomment x\nelement face 2\nproperty list uchar int vertex_indices\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nproperty float scalar_intensity\nproperty uchar red\nend_header\n".to_vec();
        for face in [[0i32, 1, 2], [2, 1, 0]] {
            b.push(3);
            for v in face {
                b.extend_from_slice(&v.to_be_bytes());
            }
        }
        for k in 0..3 {
            for c in [k as f64, 1.0, -2.0] {
                b.extend_from_slice(&c.to_be_bytes());
            }
            b.extend_from_slice(&(k as f32 * 10.0).to_be_bytes());
            b.push(7);
        }
        files.push(b);
        files.push(b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 1\n1 1 1 2\n3 0 1 1\n".to_vec());
    }
    files
}

const NUMBERS: [&str; 12] = [
    "0",
    "1",
    "2",
    "-1",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "1000000000000",
    "65536",
    "nan",
    "1e30",
    "3",
];

fn mutate(rng: &mut ChaCha8Rng, input: &[u8], other: &[u8]) -> Vec<u8> {
    let mut out = input.to_vec();
    let edits = 1 + rng.next_u32() % 6;
    for _ in 0..edits {
        let len = out.len().max(1);
        let at = (rng.next_u64() as usize) % len;
        match rng.next_u32() % 10 {
            0 if !out.is_empty() => out[at] ^= 1 << (rng.next_u32() % 8),
            1 if !out.is_empty() => out[at] = rng.next_u32() as u8,
            2 => out.insert(at.min(out.len()), rng.next_u32() as u8),
            3 if !out.is_empty() => {
                let n = (1 + rng.next_u32() as usize % 8).min(out.len() - at);
                out.drain(at..at + n);
            }
            4 | 5 => {
                // Replace a run of digits (header numbers mostly) by another number.
                let digits: Vec<usize> = (0..out.len().min(400))
                    .filter(|&i| out[i].is_ascii_digit())
                    .collect();
                if let Some(&start) = digits.get(rng.next_u32() as usize % digits.len().max(1)) {
                    let mut end = start;
                    while end < out.len() && out[end].is_ascii_digit() {
                        end += 1;
                    }
                    let n = if rng.next_u32().is_multiple_of(2) {
                        NUMBERS[rng.next_u32() as usize % NUMBERS.len()].to_string()
                    } else {
                        format!("{}", rng.next_u64() >> (rng.next_u32() % 64))
                    };
                    out.splice(start..end, n.bytes());
                }
            }
            6 => out.truncate(at),
            7 if !other.is_empty() => {
                // Splice: our prefix, the other file's suffix.
                let from = (rng.next_u64() as usize) % other.len();
                out.truncate(at);
                out.extend_from_slice(&other[from..]);
            }
            8 => {
                // Duplicate or delete a line.
                let starts: Vec<usize> = std::iter::once(0)
                    .chain((0..out.len()).filter(|&i| out[i] == b'\n').map(|i| i + 1))
                    .filter(|&i| i < out.len())
                    .collect();
                if let Some(&s) = starts.get(rng.next_u32() as usize % starts.len().max(1)) {
                    let e = out[s..]
                        .iter()
                        .position(|&b| b == b'\n')
                        .map_or(out.len(), |k| s + k + 1);
                    if rng.next_u32().is_multiple_of(2) {
                        let line = out[s..e].to_vec();
                        out.splice(s..s, line);
                    } else {
                        out.drain(s..e);
                    }
                }
            }
            _ => {
                // Swap two bytes.
                let b = (rng.next_u64() as usize) % len;
                if at < out.len() && b < out.len() {
                    out.swap(at, b);
                }
            }
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: fuzz_cloud pcd|ply|csv SECONDS [SEED] [CRASH_DIR]";
    let format = args.get(1).expect(usage).clone();
    assert!(["pcd", "ply", "csv"].contains(&format.as_str()), "{usage}");
    let seconds: u64 = args.get(2).and_then(|s| s.parse().ok()).expect(usage);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let crash_dir = PathBuf::from(args.get(4).map_or("fuzz-crashes", |s| s.as_str()));
    let corpus = corpus(&format);
    for (k, file) in corpus.iter().enumerate() {
        let ok = match format.as_str() {
            "pcd" => pcd::parse("corpus", file).map(|_| ()),
            "ply" => ply::parse("corpus", file).map(|_| ()),
            _ => artuga::formats::cloud::csv::parse("corpus", file).map(|_| ()),
        };
        if let Err(e) = ok {
            panic!("corpus file {k} does not read: {e}");
        }
    }
    std::panic::set_hook(Box::new(|_| {}));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let start = Instant::now();
    let (mut iterations, mut accepted, mut panics) = (0u64, 0u64, 0u64);
    while start.elapsed() < Duration::from_secs(seconds) {
        for _ in 0..256 {
            let a = &corpus[rng.next_u32() as usize % corpus.len()];
            let b = &corpus[rng.next_u32() as usize % corpus.len()];
            let input = mutate(&mut rng, a, b);
            let result = catch_unwind(AssertUnwindSafe(|| match format.as_str() {
                "pcd" => pcd::parse("fuzz", &input).is_ok(),
                "ply" => ply::parse("fuzz", &input).is_ok(),
                _ => artuga::formats::cloud::csv::parse("fuzz", &input).is_ok(),
            }));
            iterations += 1;
            match result {
                Ok(true) => accepted += 1,
                Ok(false) => {}
                Err(_) => {
                    panics += 1;
                    std::fs::create_dir_all(&crash_dir).expect("crash folder");
                    let path = crash_dir.join(format!("{format}-crash-{seed}-{iterations}.bin"));
                    std::fs::write(&path, &input).expect("write crash");
                    eprintln!("PANIC on input saved to {}", path.display());
                }
            }
        }
    }
    println!(
        "fuzz_cloud {format}: seed {seed}, {iterations} iterations in {:.0} s, {accepted} accepted, {} rejected with an error, {panics} panics",
        start.elapsed().as_secs_f64(),
        iterations - accepted - panics
    );
    if panics > 0 {
        std::process::exit(1);
    }
}

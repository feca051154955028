//! Runs the detector over images already in memory, again and again, and prints the mean time
//! per image: `cargo run --release --example detect_loop -- REPEATS IMAGE@DICT[:BORDER] ...`.
//!
//! For comparing two builds on a noisy machine: build this example in each and alternate their
//! runs; images are decoded once before the clock starts and each dictionary's lookup is built
//! before it, so only detection is timed (single thread, the library's own allocator: the
//! system's, not the CLI's mimalloc). `benches/instructions.py` counts the same work in
//! instructions.
use std::collections::HashMap;
use std::process::exit;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: detect_loop REPEATS IMAGE@DICT[:BORDER] ...";
    let Some(repeats) = args.get(1).and_then(|r| r.parse::<usize>().ok()) else {
        eprintln!("{usage}");
        exit(2);
    };
    if args.len() < 3 || repeats == 0 {
        eprintln!("{usage}");
        exit(2);
    }
    let mut dictionaries = HashMap::new();
    let mut items = Vec::new();
    for item in &args[2..] {
        let Some((file, rest)) = item.rsplit_once('@') else {
            eprintln!("{item}: expected IMAGE@DICT[:BORDER]");
            exit(2);
        };
        let (dict, border) = rest.split_once(':').unwrap_or((rest, "1"));
        let Ok(border) = border.parse::<usize>() else {
            eprintln!("{item}: BORDER must be a whole number of cells");
            exit(2);
        };
        let gray = match artuga::formats::image::read_gray(std::path::Path::new(file)) {
            Ok(gray) => gray,
            Err(e) => {
                eprintln!("{file}: {e}");
                exit(2);
            }
        };
        let dictionary = match dictionaries.get(dict) {
            Some(d) => std::sync::Arc::clone(d),
            None => match artuga::model::dictionary::resolve(dict) {
                Ok(d) => {
                    let d = std::sync::Arc::new(d);
                    dictionaries.insert(dict.to_string(), std::sync::Arc::clone(&d));
                    d
                }
                Err(e) => {
                    eprintln!("{dict}: {e}");
                    exit(2);
                }
            },
        };
        dictionary.lookup();
        let mut config = artuga::sensing::detect::DetectorConfig::default();
        config.decode.border_cells = border;
        items.push((gray, dictionary, config));
    }
    let start = std::time::Instant::now();
    let mut found = 0;
    for _ in 0..repeats {
        for (gray, dictionary, config) in &items {
            found += artuga::sensing::detect::detect(gray.view(), dictionary, config).len();
        }
    }
    let ms = start.elapsed().as_secs_f64() * 1e3 / (repeats * items.len()) as f64;
    println!(
        "{} images, {} repeats: {} detections, {ms:.3} ms per image",
        items.len(),
        repeats,
        found
    );
}

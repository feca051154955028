//! Prints the detector's per-stage times on an image: `cargo run --release --example
//! trace_detect -- IMAGE DICT [BORDER [DECIMATE]]` (DECIMATE: the candidate search's
//! decimation, 1 for none; the detector's automatic choice when left out).
fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: trace_detect IMAGE DICT [BORDER [DECIMATE]]");
        std::process::exit(2);
    }
    let gray = artuga::formats::image::read_gray(std::path::Path::new(&args[1])).expect("image");
    let dict = artuga::model::dictionary::resolve(&args[2]).expect("dictionary");
    let mut config = artuga::sensing::detect::DetectorConfig::default();
    if let Some(b) = args.get(3) {
        config.decode.border_cells = b.parse().expect("BORDER: a whole number of cells");
    }
    if let Some(d) = args.get(4) {
        config.quad_decimate = Some(d.parse().expect("DECIMATE: a whole number"));
    }
    for _ in 0..3 {
        let mut trace = artuga::sensing::detect::Trace::default();
        let found =
            artuga::sensing::detect::detect_traced(gray.view(), &dict, &config, Some(&mut trace));
        let stages: Vec<String> = trace
            .stages
            .iter()
            .map(|(n, ms)| format!("{n} {ms:.2} ms"))
            .collect();
        println!(
            "{} markers, {} candidates, noise {:.2}: {}",
            found.len(),
            trace.candidates,
            artuga::sensing::detect::noise_sigma(gray.view()),
            stages.join(", ")
        );
    }
}

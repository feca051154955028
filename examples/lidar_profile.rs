//! Runs the LiDAR detector on the bench's simulated OS1-64 1024 × 10 frames (one ArTuga in
//! view at 1, 2 and 3 m) a fixed number of times: a steady loop to profile (`perf record`) or
//! to count instructions (`perf stat -e instructions:u`), which unlike wall time does not
//! depend on the machine's load.
//!
//! `cargo run --release --example lidar_profile -- [altitude_m] [repeats] [--sensor]`
//! (`--sensor`: with the OS1-64 model in the detector, `lidar detect --sensor os1-64`).

use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::model::dictionary::builtin;
use artuga::sensing::lidar::{LidarConfig, LidarDetector};
use artuga::simulation::render::lidar::{LidarModel, kit_scan_down};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let altitude: f64 = args.next().map_or(Ok(1.0), |a| a.parse())?;
    let repeats: usize = args.next().map_or(Ok(200), |a| a.parse())?;
    let kit = Kit::new(&ArtugaParams {
        id: 7,
        ..ArtugaParams::default()
    })?;
    // The same scene as benches/lidar.rs.
    let frame = kit_scan_down(
        &kit,
        &LidarModel::os1_64(1024),
        altitude,
        (0.1, -0.05, 0.3),
        1,
    )?;
    let dictionary = builtin("4x4_50").ok_or("4x4_50 is built in")?;
    let sensor = args
        .next()
        .filter(|a| a == "--sensor")
        .and_then(|_| artuga::model::lidar_sensors::sensor("os1-64", 1024));
    let detector = LidarDetector::new(
        &dictionary,
        LidarConfig {
            sensor,
            ..LidarConfig::default()
        },
    )?;
    let start = std::time::Instant::now();
    let mut found = 0;
    for _ in 0..repeats {
        found += detector.detect(&frame.cloud)?.len();
    }
    let per = start.elapsed().as_secs_f64() * 1e3 / repeats as f64;
    println!("altitude {altitude} m: {found} detections in {repeats} runs, {per:.3} ms per frame");
    Ok(())
}

//! `artuga lidar detect`: the ArTuga in point clouds.

use super::inputs::length_m;
use artuga::error::Error;
use clap::{Args, Subcommand};
use std::path::PathBuf;

/// `artuga lidar …`.
#[derive(Debug, Subcommand)]
pub enum LidarCommand {
    /// Find ArTuga markers in point clouds (centre, normal, 6-DoF pose, id when readable).
    Detect(LidarDetectArgs),
}

/// `artuga lidar detect CLOUD… --dict D --length L [--json] [--min-intensity X]`.
#[derive(Debug, Args)]
pub struct LidarDetectArgs {
    /// Point clouds: PCD, PLY or CSV (x, y, z, intensity; organised or not).
    #[arg(required = true)]
    pub clouds: Vec<PathBuf>,
    /// Dictionary name or dictionary file (artuga .txt or OpenCV .yml).
    #[arg(long, default_value = "4x4_50")]
    pub dict: String,
    /// Marker side (outer edge of the black border): metres (0.22) or with a unit (22cm).
    #[arg(long, default_value = "0.22", allow_hyphen_values = true)]
    pub length: String,
    /// Intensity threshold of the high-pass filter (sensor units) [default: Otsu's].
    #[arg(long, allow_hyphen_values = true)]
    pub min_intensity: Option<f32>,
    /// Seed of the RANSAC plane fit.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON array, one object per cloud.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: LidarDetectArgs) -> Result<(), Error> {
    use artuga::sensing::lidar::{LidarConfig, LidarDetector};
    use std::io::IsTerminal;
    let dictionary = artuga::model::dictionary::resolve(&args.dict)?;
    let config = LidarConfig {
        side_m: length_m(&args.length)?,
        min_intensity: args.min_intensity,
        seed: args.seed,
        ..LidarConfig::default()
    };
    let detector = LidarDetector::new(&dictionary, config)?;
    let progress = args.clouds.len() > 1 && std::io::stderr().is_terminal();
    let mut reports = Vec::new();
    let mut failures = 0;
    for (n, path) in args.clouds.iter().enumerate() {
        if progress {
            eprint!("\r[{}/{}] {}", n + 1, args.clouds.len(), path.display());
        }
        let name = path.display().to_string();
        let result = artuga::formats::cloud::read(path)
            .map_err(Error::from)
            .and_then(|cloud| {
                let start = std::time::Instant::now();
                let found = detector.detect(&cloud).map_err(|e| Error::Invalid {
                    field: name.clone(),
                    message: e.to_string(),
                })?;
                Ok((cloud, found, start.elapsed().as_secs_f64() * 1e3))
            });
        let (cloud, found, time_ms) = match result {
            Ok(r) => r,
            Err(e) if args.clouds.len() == 1 => return Err(e),
            Err(e) => {
                eprintln!("error: {e}");
                failures += 1;
                reports.push(serde_json::json!({"cloud": name, "error": e.to_string()}));
                continue;
            }
        };
        let points = cloud.returns().count();
        if !args.json {
            println!(
                "{name}: {} marker(s) among {points} returns in {time_ms:.2} ms",
                found.len()
            );
            for d in &found {
                let id = d.id.map_or("unreadable".to_string(), |i| i.to_string());
                println!(
                    "  id {id} centre ({:.4}, {:.4}, {:.4}) m normal ({:.3}, {:.3}, {:.3}) {} points{}",
                    d.centre.x,
                    d.centre.y,
                    d.centre.z,
                    d.normal.x,
                    d.normal.y,
                    d.normal.z,
                    d.points_on_marker,
                    if d.sensor_from_marker.is_some() {
                        ""
                    } else {
                        ", no square fit"
                    }
                );
            }
        }
        reports.push(serde_json::json!({
            "cloud": name,
            "points": points,
            "time_ms": time_ms,
            "detections": found.iter().map(lidar_detection_json).collect::<Vec<_>>(),
        }));
    }
    if progress {
        eprintln!();
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports).expect("JSON"));
    }
    if failures == args.clouds.len() {
        return Err(Error::invalid(
            "clouds",
            format!("none of the {failures} cloud(s) could be searched"),
        ));
    }
    Ok(())
}

fn lidar_detection_json(d: &artuga::sensing::lidar::LidarDetection) -> serde_json::Value {
    let pose = d.sensor_from_marker.map(|p| {
        let m = p.to_homogeneous();
        (0..4)
            .map(|r| (0..4).map(|c| m[(r, c)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    });
    serde_json::json!({
        "id": d.id,
        "hamming": d.hamming,
        "centre": [d.centre.x, d.centre.y, d.centre.z],
        "normal": [d.normal.x, d.normal.y, d.normal.z],
        "pose": pose,
        "points_on_marker": d.points_on_marker,
        "bright_points": d.bright_points,
        "agreement": d.agreement,
        "centre_extremes": [d.centre_extremes.x, d.centre_extremes.y, d.centre_extremes.z],
    })
}

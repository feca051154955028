//! `artuga track`: the camera's pose in the spatial array.

use super::inputs::{CameraFile, IMAGES, each_input, print_json, read_text};
use artuga::error::Error;
use artuga::estimation::track::{Method, TrackConfig, TrackReport, TrackResult, track};
use artuga::formats::image::read_gray;
use artuga::sensing::detect::{DetectorConfig, detect};
use clap::Args;
use std::path::{Path, PathBuf};

/// `artuga track IMG... --array array.json --camera cam.yaml [--method joint|average] [--json]`.
#[derive(Debug, Args)]
pub struct TrackArgs {
    /// Images: PNG, JPEG, TIFF, PGM.
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// The array: our array.json or an ArUco MarkerMap YAML (aruco_bc_markers, metres).
    #[arg(long)]
    pub array: PathBuf,
    /// Camera file (OpenCV YAML or ROS camera_info YAML).
    #[arg(long)]
    pub camera: PathBuf,
    /// joint (one PnP over all corners) or average (the paper's mean with the 15 % check).
    #[arg(long, default_value = "joint")]
    pub method: String,
    /// The average method's sanity fraction.
    #[arg(long, default_value_t = 0.15)]
    pub sanity: f64,
    /// Dictionary, when the array file does not name one ArUco/OpenCV knows.
    #[arg(long)]
    pub dict: Option<String>,
    /// One JSON array on stdout, one object per image.
    #[arg(long)]
    pub json: bool,
}

/// `artuga track`.
pub fn run(args: TrackArgs) -> Result<(), Error> {
    let method = Method::parse(&args.method)?;
    if !(args.sanity.is_finite() && args.sanity > 0.0 && args.sanity < 10.0) {
        return Err(Error::invalid(
            "sanity",
            format!("{} is out of range; allowed 0 < fraction < 10", args.sanity),
        ));
    }
    let (map, dict_in_file) = artuga::designs::array::pose_table::parse_map(
        &args.array.display().to_string(),
        &read_text(&args.array)?,
    )?;
    let dict_name = match (&args.dict, &dict_in_file) {
        (Some(d), _) => d.clone(),
        (None, Some(d)) => {
            // A name ArUco does not predefine is a dictionary file beside the map (as
            // `make array` writes markermap_dictionary.txt).
            let ours = artuga::model::dictionary::our_name(d);
            let beside = args
                .array
                .parent()
                .map(|dir| dir.join(d))
                .filter(|p| p.is_file());
            match beside {
                Some(path) if artuga::model::dictionary::builtin(&ours).is_none() => {
                    path.display().to_string()
                }
                _ => ours,
            }
        }
        (None, None) => {
            return Err(Error::invalid(
                "dict",
                "the array file names no dictionary; give --dict",
            ));
        }
    };
    let dictionary = artuga::model::dictionary::resolve(&dict_name)?;
    let camera_file = CameraFile::read(&args.camera)?;
    let config = TrackConfig {
        method,
        sanity: args.sanity,
        ..TrackConfig::default()
    };
    let reports = each_input(
        &IMAGES,
        &args.images,
        |path| Ok(read_gray(path)?),
        |path, gray| {
            let camera = camera_file.for_image(gray.width, gray.height)?;
            let start = std::time::Instant::now();
            let found = detect(&gray, &dictionary, &DetectorConfig::default());
            let result = track(&found, &map, &camera, &config);
            let time_ms = start.elapsed().as_secs_f64() * 1e3;
            if !args.json {
                print_text(path, result.as_ref());
            }
            Ok(TrackReport::new(
                path.display().to_string(),
                time_ms,
                method,
                &found,
                result.as_ref(),
            ))
        },
    )?;
    if args.json {
        print_json(&reports);
    }
    Ok(())
}

/// The text report of one image.
fn print_text(path: &Path, result: Option<&TrackResult>) {
    match result {
        Some(r) => {
            let p = r.camera_position();
            println!(
                "{}: camera at ({:.4}, {:.4}, {:.4}) m from {} marker(s){}, RMS {:.2} px",
                path.display(),
                p.x,
                p.y,
                p.z,
                r.used.len(),
                if r.failed_sanity {
                    " — REJECTED by the sanity check"
                } else {
                    ""
                },
                r.rms_px
            );
        }
        None => println!("{}: no marker of the array found", path.display()),
    }
}

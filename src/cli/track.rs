//! `artuga track`: the camera's pose in the spatial array.

use super::inputs::{read_image, read_text};
use artuga::error::Error;
use clap::Args;
use std::path::PathBuf;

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
    /// joint (one PnP over all corners, default) or average (the paper's mean with the 15 % check).
    #[arg(long, default_value = "joint")]
    pub method: String,
    /// The average method's sanity fraction [default: 0.15].
    #[arg(long, default_value_t = 0.15)]
    pub sanity: f64,
    /// Dictionary, when the array file does not name one ArUco/OpenCV knows.
    #[arg(long)]
    pub dict: Option<String>,
    /// One JSON array on stdout, one object per image.
    #[arg(long)]
    pub json: bool,
}

/// Our dictionary name for a name written in an array file (ours, OpenCV's `DICT_…` or the
/// ArUco library's).
fn dictionary_name(name: &str) -> String {
    match name {
        "ARUCO" => "aruco_original".into(),
        "ARUCO_MIP_36h12" => "aruco_mip_36h12".into(),
        "TAG16h5" => "apriltag_16h5".into(),
        "TAG25h9" => "apriltag_25h9".into(),
        "TAG36h10" => "apriltag_36h10".into(),
        "TAG36h11" => "apriltag_36h11".into(),
        other => other
            .strip_prefix("DICT_")
            .unwrap_or(other)
            .to_ascii_lowercase(),
    }
}

/// `artuga track`.
pub fn run(args: TrackArgs) -> Result<(), Error> {
    use artuga::estimation::track::{Method, TrackConfig, track as solve};
    use artuga::sensing::detect::{DetectorConfig, detect};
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
        (None, Some(d)) => dictionary_name(d),
        (None, None) => {
            return Err(Error::invalid(
                "dict",
                "the array file names no dictionary; give --dict",
            ));
        }
    };
    let dictionary = artuga::model::dictionary::resolve(&dict_name)?;
    let camera_text = read_text(&args.camera)?;
    let config = TrackConfig {
        method,
        sanity: args.sanity,
        ..TrackConfig::default()
    };
    let mut reports = Vec::new();
    let mut unreadable = 0;
    for path in &args.images {
        let Some(gray) = read_image(path) else {
            unreadable += 1;
            reports.push(
                serde_json::json!({"image": path.display().to_string(), "error": "unreadable"}),
            );
            continue;
        };
        let camera = artuga::formats::camera_file::parse_for_image(
            &args.camera.display().to_string(),
            &camera_text,
            gray.width,
            gray.height,
        )
        .map_err(|e| Error::invalid("camera", e.to_string()))?;
        let start = std::time::Instant::now();
        let found = detect(&gray, &dictionary, &DetectorConfig::default());
        let result = solve(&found, &map, &camera, &config);
        let time_ms = start.elapsed().as_secs_f64() * 1e3;
        let mut report = serde_json::json!({
            "image": path.display().to_string(),
            "time_ms": time_ms,
            "method": method,
            "markers_detected": found.iter().map(|d| d.id).collect::<Vec<_>>(),
        });
        match &result {
            Some(r) => {
                let p = r.camera_position();
                let m = r.g_from_camera.rotation.to_rotation_matrix();
                report["camera_position"] = serde_json::json!([p.x, p.y, p.z]);
                report["camera_rotation"] = serde_json::json!(
                    (0..3)
                        .map(|i| (0..3).map(|j| m[(i, j)]).collect::<Vec<f64>>())
                        .collect::<Vec<_>>()
                );
                report["markers_used"] = serde_json::json!(r.used.iter().map(|u| serde_json::json!({"id": u.id, "position": [u.position.x, u.position.y, u.position.z], "reprojection_rms_px": u.residual_px})).collect::<Vec<_>>());
                report["markers_rejected"] = serde_json::json!(
                    r.rejected
                        .iter()
                        .map(|(id, why)| serde_json::json!({"id": id, "reason": why}))
                        .collect::<Vec<_>>()
                );
                report["reprojection_rms_px"] = r.rms_px.into();
                report["rejected_by_sanity_check"] = r.failed_sanity.into();
                if let Some(c) = r.position_covariance {
                    report["position_covariance_m2"] = serde_json::json!(
                        (0..3)
                            .map(|i| (0..3).map(|j| c[(i, j)]).collect::<Vec<f64>>())
                            .collect::<Vec<_>>()
                    );
                }
                if !args.json {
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
            }
            None => {
                report["camera_position"] = serde_json::Value::Null;
                if !args.json {
                    println!("{}: no marker of the array found", path.display());
                }
            }
        }
        reports.push(report);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports).expect("JSON"));
    }
    if unreadable == args.images.len() {
        return Err(Error::invalid(
            "images",
            format!("none of the {unreadable} image(s) could be read"),
        ));
    }
    Ok(())
}

//! `artuga detect-board`, `artuga calibrate`, `artuga calibrate-extrinsic`.

use super::inputs::{length_m, matrix_json, read_board, read_camera, read_image};
use artuga::designs::board::CircleBoard;
use artuga::error::Error;
use artuga::estimation::board_detect::{
    BoardDetectorConfig, detect_board as find_board, perspective_bias,
};
use artuga::estimation::calibrate::extrinsic::{
    board_pose, calibrate_extrinsic as solve_extrinsic,
};
use artuga::estimation::calibrate::rigid::{Observed, fit_transform, parse_observations};
use artuga::estimation::calibrate::{self, INTRINSIC_NAMES, Model, homography};
use artuga::model::camera::Camera;
use clap::Args;
use nalgebra::{Isometry3, Point2, Point3};
use std::path::{Path, PathBuf};

/// `artuga detect-board IMG... --board board.json [--json]`.
#[derive(Debug, Args)]
pub struct DetectBoardArgs {
    /// Images: PNG, JPEG, TIFF, PGM (8- or 16-bit gray or colour).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// The board: board.json or board.yaml as written by `artuga make board`.
    #[arg(long)]
    pub board: PathBuf,
    /// Camera file: with it, centres are corrected for the perspective bias through the lens.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Report the raw blob centroids (OpenCV's kind of centre), without the perspective correction.
    #[arg(long)]
    pub raw: bool,
    /// One JSON array on stdout, one object per image.
    #[arg(long)]
    pub json: bool,
}

/// `artuga calibrate IMG... --board board.json [--model M] --out cam.yaml`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Images of the board (15-25 views, tilted, covering the image edges).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// The board: board.json or board.yaml as written by `artuga make board`.
    #[arg(long)]
    pub board: PathBuf,
    /// Distortion model: pinhole-k5 (k1 k2 p1 p2 k3, OpenCV's default) or pinhole-k3 (k1 k2 k3).
    #[arg(long, default_value = "pinhole-k5")]
    pub model: String,
    /// Output camera file, OpenCV YAML; a ROS camera_info YAML (`.ros.yaml`), the report
    /// (`.report.json`) and the coverage heat map (`.coverage.png`) are written beside it.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `artuga calibrate-extrinsic --camera-a A --camera-b B --images-a … --images-b … --board B`.
#[derive(Debug, Args)]
pub struct CalibrateExtrinsicArgs {
    /// The board: board.json or board.yaml (two cameras from board images).
    #[arg(long)]
    pub board: Option<PathBuf>,
    /// Camera file of the first camera (e.g. the visual one).
    #[arg(long)]
    pub camera_a: Option<PathBuf>,
    /// Camera file of the second camera (e.g. the thermal one).
    #[arg(long)]
    pub camera_b: Option<PathBuf>,
    /// The first camera's images, in pair order.
    #[arg(long, num_args = 1..)]
    pub images_a: Vec<PathBuf>,
    /// The second camera's images, taken at the same times, same order.
    #[arg(long, num_args = 1..)]
    pub images_b: Vec<PathBuf>,
    /// Marker mode (the ArTuga at several positions, paper §3.2.1): the visual camera's
    /// `artuga detect --json --camera C --length L` report, one entry per position.
    #[arg(long)]
    pub visual: Option<PathBuf>,
    /// Marker mode: the thermal camera's report, same positions in the same order.
    #[arg(long)]
    pub thermal: Option<PathBuf>,
    /// Marker mode: the LiDAR's `artuga lidar detect --json` report, same positions.
    #[arg(long)]
    pub lidar: Option<PathBuf>,
    /// Marker mode: the marker id to use [default: each entry's only detection].
    #[arg(long)]
    pub id: Option<usize>,
    /// Marker mode: marker side (outer edge of the black border), metres or with a unit.
    #[arg(long, default_value = "0.22")]
    pub length: String,
    /// Output JSON: M_{b,a} (board mode) or every sensor's M_{reference,sensor} (marker mode),
    /// with the residuals.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The centres with their perspective bias removed: through the camera and the board's pose
/// when a camera is given, else through a homography fitted to the centres (two rounds).
fn corrected(
    board: &CircleBoard,
    centres: &[Point2<f64>],
    camera: Option<&Camera>,
) -> Option<Vec<Point2<f64>>> {
    let plane: Vec<Point2<f64>> = board
        .object_points_m()
        .iter()
        .map(|p| Point2::new(p.x, p.y))
        .collect();
    let mut out = centres.to_vec();
    match camera {
        Some(camera) => {
            let (pose, _) = board_pose(camera, board, centres)?;
            let bias = perspective_bias(board, &|p| {
                camera.project(&pose.transform_point(&Point3::new(p.x, p.y, 0.0)))
            });
            for (o, b) in out.iter_mut().zip(bias) {
                *o -= b;
            }
        }
        None => {
            for _ in 0..2 {
                let h = homography::fit_homography(&plane, &out)?;
                let bias = perspective_bias(board, &|p| homography::apply(&h, p));
                out = centres.iter().zip(bias).map(|(c, b)| c - b).collect();
            }
        }
    }
    Some(out)
}

fn points_json(points: &[Point2<f64>]) -> serde_json::Value {
    serde_json::Value::Array(
        points
            .iter()
            .map(|p| serde_json::json!([p.x, p.y]))
            .collect(),
    )
}

/// `artuga detect-board`.
pub fn detect_board(args: DetectBoardArgs) -> Result<(), Error> {
    let board = read_board(&args.board)?;
    let camera = args
        .camera
        .as_deref()
        .map(|p| read_camera("camera", p))
        .transpose()?;
    let config = BoardDetectorConfig::default();
    let mut reports = Vec::new();
    let (mut unreadable, mut found_any) = (0, false);
    for path in &args.images {
        let Some(gray) = read_image(path) else {
            unreadable += 1;
            reports.push(
                serde_json::json!({"image": path.display().to_string(), "error": "unreadable"}),
            );
            continue;
        };
        if let Some(c) = &camera
            && (c.width, c.height) != (gray.width, gray.height)
        {
            return Err(Error::invalid(
                "camera",
                format!(
                    "the camera is {}x{} px but {} is {}x{} px",
                    c.width,
                    c.height,
                    path.display(),
                    gray.width,
                    gray.height
                ),
            ));
        }
        let start = std::time::Instant::now();
        let found = find_board(&gray, &board, &config);
        let time_ms = start.elapsed().as_secs_f64() * 1e3;
        let mut report = serde_json::json!({
            "image": path.display().to_string(),
            "width": gray.width,
            "height": gray.height,
            "time_ms": time_ms,
            "cols": board.cols(),
            "rows": board.rows(),
            "found": found.is_some(),
        });
        match &found {
            Some(f) => {
                found_any = true;
                let centres = if args.raw {
                    None
                } else {
                    corrected(&board, &f.centres, camera.as_ref())
                };
                report["dark_discs"] = f.dark_discs.into();
                report["perspective_corrected"] = centres.is_some().into();
                report["centres"] = points_json(centres.as_deref().unwrap_or(&f.centres));
                report["raw_centres"] = points_json(&f.centres);
                if !args.json {
                    println!(
                        "{}: board {}x{} found ({} discs), {:.1} ms",
                        path.display(),
                        board.cols(),
                        board.rows(),
                        if f.dark_discs { "dark" } else { "light" },
                        time_ms
                    );
                }
            }
            None => {
                if !args.json {
                    println!(
                        "{}: board {}x{} not found",
                        path.display(),
                        board.cols(),
                        board.rows()
                    );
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
    if !found_any {
        return Err(Error::invalid(
            "images",
            format!(
                "the {}x{} board was found in none of the {} image(s); check --board (cols = circles per row, rows = rows)",
                board.cols(),
                board.rows(),
                args.images.len()
            ),
        ));
    }
    Ok(())
}

/// Per image, the board's centres (empty when it was not found), and the images' size.
type Views = (Vec<Vec<Point2<f64>>>, (u32, u32));

/// Reads images of one size and finds the board in each: (views, size), warnings on stderr.
fn board_views(board: &CircleBoard, images: &[PathBuf]) -> Result<Views, Error> {
    let config = BoardDetectorConfig::default();
    let mut size = None;
    let mut views = Vec::new();
    for path in images {
        let Some(gray) = read_image(path) else {
            views.push(Vec::new());
            continue;
        };
        match size {
            None => size = Some((gray.width, gray.height)),
            Some((w, h)) if (w, h) != (gray.width, gray.height) => {
                return Err(Error::invalid(
                    "images",
                    format!(
                        "{} is {}x{} px but the first image is {w}x{h} px; one calibration is for one camera at one resolution",
                        path.display(),
                        gray.width,
                        gray.height
                    ),
                ));
            }
            _ => {}
        }
        match find_board(&gray, board, &config) {
            Some(f) => views.push(f.centres),
            None => {
                eprintln!(
                    "warning: {}: board {}x{} not found; view skipped",
                    path.display(),
                    board.cols(),
                    board.rows()
                );
                views.push(Vec::new());
            }
        }
    }
    let size = size.ok_or_else(|| Error::invalid("images", "none of the images could be read"))?;
    if views.iter().all(|v| v.is_empty()) {
        return Err(Error::invalid(
            "images",
            format!(
                "the {}x{} board was found in none of the {} image(s)",
                board.cols(),
                board.rows(),
                images.len()
            ),
        ));
    }
    Ok((views, size))
}

/// `path` with its extension replaced by `suffix` (e.g. `cam.yaml` → `cam.report.json`).
fn beside(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "camera".into());
    path.with_file_name(format!("{stem}{suffix}"))
}

/// `artuga calibrate`.
pub fn calibrate(args: CalibrateArgs) -> Result<(), Error> {
    let board = read_board(&args.board)?;
    let model = Model::parse(&args.model)?;
    let outputs = [
        args.out.clone(),
        beside(&args.out, ".ros.yaml"),
        beside(&args.out, ".report.json"),
        beside(&args.out, ".coverage.png"),
    ];
    if !args.force
        && let Some(existing) = outputs.iter().find(|p| p.exists())
    {
        return Err(Error::invalid(
            "out",
            format!("{} exists; use --force to overwrite", existing.display()),
        ));
    }
    let (views, (width, height)) = board_views(&board, &args.images)?;
    let result = calibrate::calibrate(&board, &views, width, height, model)?;
    let c = &result.camera;
    let names: Vec<String> = args
        .images
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let coverage = calibrate::coverage_fraction(&views, width, height);
    let report = serde_json::json!({
        "camera": {"width": c.width, "height": c.height, "fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy,
                   "distortion": c.distortion, "distortion_order": "k1, k2, p1, p2, k3"},
        "model": model,
        "rms_px": result.rms_px,
        "std_dev": INTRINSIC_NAMES.iter().zip(result.std_dev).map(|(n, s)| (n.to_string(), serde_json::json!(s))).collect::<serde_json::Map<_, _>>(),
        "views": result.views.iter().map(|v| serde_json::json!({
            "image": names[v.index], "rms_px": v.rms_px,
            "rvec": [v.camera_from_board.rvec().x, v.camera_from_board.rvec().y, v.camera_from_board.rvec().z],
            "tvec": [v.camera_from_board.tvec().x, v.camera_from_board.tvec().y, v.camera_from_board.tvec().z]})).collect::<Vec<_>>(),
        "rejected": result.rejected.iter().map(|(i, rms)| serde_json::json!({"image": names[*i], "rms_px": rms, "reason": "RMS above 3 x the median"})).collect::<Vec<_>>(),
        "not_found": views.iter().enumerate().filter(|(_, v)| v.is_empty()).map(|(i, _)| names[i].clone()).collect::<Vec<_>>(),
        "coverage_fraction": coverage,
        "board": {"cols": board.cols(), "rows": board.rows(), "spacing_m": board.spacing_mm() / 1000.0},
    });
    let stem = args
        .out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "camera".into());
    let mut report_bytes = serde_json::to_vec_pretty(&report).expect("JSON");
    report_bytes.push(b'\n');
    let contents: [Vec<u8>; 4] = [
        artuga::formats::camera_file::to_opencv_yaml(&c).into_bytes(),
        artuga::formats::camera_file::to_ros_yaml(&c, &stem).into_bytes(),
        report_bytes,
        calibrate::coverage_png(&views, width, height),
    ];
    for (path, bytes) in outputs.iter().zip(&contents) {
        artuga::output::write_atomic(path, bytes)?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report).expect("JSON"));
    } else {
        println!(
            "calibrated {}x{} from {} view(s) ({} rejected, {} without the board): RMS {:.3} px",
            width,
            height,
            result.views.len(),
            result.rejected.len(),
            views.iter().filter(|v| v.is_empty()).count(),
            result.rms_px
        );
        println!(
            "  fx {:.2} ± {:.2}, fy {:.2} ± {:.2}, cx {:.2} ± {:.2}, cy {:.2} ± {:.2} px",
            c.fx,
            result.std_dev[0],
            c.fy,
            result.std_dev[1],
            c.cx,
            result.std_dev[2],
            c.cy,
            result.std_dev[3]
        );
        println!("  distortion k1 k2 p1 p2 k3 = {:?}", c.distortion);
        println!(
            "  coverage: {:.0} % of the image's 16 x 12 cells",
            100.0 * coverage
        );
        for p in &outputs {
            println!("  wrote {}", p.display());
        }
    }
    if coverage < 0.5 {
        eprintln!(
            "warning: the board points cover {:.0} % of the image; add views near the edges and corners (see {})",
            100.0 * coverage,
            outputs[3].display()
        );
    }
    Ok(())
}

/// `artuga calibrate-extrinsic`.
pub fn calibrate_extrinsic(args: CalibrateExtrinsicArgs) -> Result<(), Error> {
    if args.visual.is_some() || args.thermal.is_some() || args.lidar.is_some() {
        return calibrate_sensors(&args);
    }
    let need = |field: &str, v: &Option<PathBuf>| {
        v.clone().ok_or_else(|| {
            Error::invalid(
                field,
                "required with board images (or give --visual/--thermal/--lidar marker reports)",
            )
        })
    };
    let board = read_board(&need("board", &args.board)?)?;
    let a = read_camera("camera-a", &need("camera-a", &args.camera_a)?)?;
    let b = read_camera("camera-b", &need("camera-b", &args.camera_b)?)?;
    if args.images_a.is_empty() {
        return Err(Error::invalid("images-a", "at least one image per camera"));
    }
    if args.images_a.len() != args.images_b.len() {
        return Err(Error::invalid(
            "images-b",
            format!(
                "{} images for camera a but {} for camera b; give them in pairs taken at the same time",
                args.images_a.len(),
                args.images_b.len()
            ),
        ));
    }
    let (views_a, size_a) = board_views(&board, &args.images_a)?;
    let (views_b, size_b) = board_views(&board, &args.images_b)?;
    for (field, camera, size) in [("camera-a", &a, size_a), ("camera-b", &b, size_b)] {
        if (camera.width, camera.height) != size {
            return Err(Error::invalid(
                field,
                format!(
                    "the camera is {}x{} px but its images are {}x{} px",
                    camera.width, camera.height, size.0, size.1
                ),
            ));
        }
    }
    let e = solve_extrinsic(&board, &a, &views_a, &b, &views_b)?;
    let m = e.b_from_a.to_homogeneous();
    let rvec = e.b_from_a.rotation.scaled_axis();
    let t = e.b_from_a.translation.vector;
    let report = serde_json::json!({
        "transform": "M_{b,a}: X_b = M_{b,a} X_a (camera a's frame to camera b's), metres",
        "matrix": (0..4).map(|r| (0..4).map(|c| m[(r, c)]).collect::<Vec<f64>>()).collect::<Vec<_>>(),
        "rvec": [rvec.x, rvec.y, rvec.z],
        "tvec": [t.x, t.y, t.z],
        "rms_px": e.rms_px,
        "rms_a_px": e.rms_a_px,
        "rms_b_px": e.rms_b_px,
        "pairs_used": e.pairs.iter().map(|&i| serde_json::json!([args.images_a[i].display().to_string(), args.images_b[i].display().to_string()])).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&report).expect("JSON");
    match &args.out {
        Some(path) => {
            artuga::output::write_atomic(path, format!("{text}\n").as_bytes())?;
            println!(
                "M_b,a from {} pair(s): t = ({:.4}, {:.4}, {:.4}) m, RMS {:.3} px; wrote {}",
                e.pairs.len(),
                t.x,
                t.y,
                t.z,
                e.rms_px,
                path.display()
            );
        }
        None => println!("{text}"),
    }
    Ok(())
}

/// `artuga calibrate-extrinsic --visual V --thermal T --lidar L`: every given sensor's
/// M_{reference,sensor}, the reference being the first given of visual, thermal, LiDAR.
fn calibrate_sensors(args: &CalibrateExtrinsicArgs) -> Result<(), Error> {
    let side_m = length_m(&args.length)?;
    let mut sensors: Vec<(&str, Vec<Option<Observed>>)> = Vec::new();
    for (name, path) in [
        ("visual", &args.visual),
        ("thermal", &args.thermal),
        ("lidar", &args.lidar),
    ] {
        if let Some(path) = path {
            let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
                path: path.display().to_string(),
                source,
            })?;
            let what = format!("{name} ({})", path.display());
            sensors.push((name, parse_observations(&text, &what, args.id)?));
        }
    }
    if sensors.len() < 2 {
        return Err(Error::invalid(
            "visual",
            "marker mode needs the reports of at least two of --visual, --thermal, --lidar",
        ));
    }
    let positions = sensors[0].1.len();
    if let Some((name, obs)) = sensors.iter().find(|(_, o)| o.len() != positions) {
        return Err(Error::invalid(
            *name,
            format!(
                "{} entries but the {} report has {positions}; give one entry per marker position, in the same order",
                obs.len(),
                sensors[0].0
            ),
        ));
    }
    let reference = sensors[0].0;
    let mut transforms = serde_json::Map::new();
    let mut lines = Vec::new();
    transforms.insert(
        reference.into(),
        serde_json::json!({"ref_from_sensor": matrix_json(&Isometry3::identity())}),
    );
    // Every pair (a, b) with a before b; the reference's pairs give M_{ref,sensor}.
    for i in 0..sensors.len() {
        for j in i + 1..sensors.len() {
            let (a, b) = (&sensors[i], &sensors[j]);
            let pairs: Vec<(Observed, Observed)> =
                a.1.iter()
                    .zip(&b.1)
                    .filter_map(|(p, q)| Some(((*p)?, (*q)?)))
                    .collect();
            // Fit M_{a,b} (b's frame into a's): pairs are (b's view, a's view).
            let swapped: Vec<(Observed, Observed)> = pairs.iter().map(|(p, q)| (*q, *p)).collect();
            let fit = fit_transform(&swapped, side_m).map_err(|e| {
                Error::invalid(
                    format!("{}/{}", a.0, b.0),
                    format!("{} positions seen by both: {e}", pairs.len()),
                )
            })?;
            let rot: Vec<f64> = fit
                .rotation_residuals_deg
                .iter()
                .flatten()
                .copied()
                .collect();
            let entry = serde_json::json!({
                "transform": format!("M_{{{},{}}}: X_{} = M X_{} (metres)", a.0, b.0, a.0, b.0),
                "matrix": matrix_json(&fit.b_from_a),
                "positions": pairs.len(),
                "rms_m": fit.rms_m,
                "max_m": fit.centre_residuals_m.iter().copied().fold(0.0, f64::max),
                "centre_residuals_m": fit.centre_residuals_m,
                "rotation_rms_deg": if rot.is_empty() { serde_json::Value::Null } else {
                    serde_json::json!((rot.iter().map(|r| r * r).sum::<f64>() / rot.len() as f64).sqrt())
                },
            });
            lines.push(format!(
                "M_{},{} from {} positions: t = ({:.4}, {:.4}, {:.4}) m, centre RMS {:.4} m",
                a.0,
                b.0,
                pairs.len(),
                fit.b_from_a.translation.x,
                fit.b_from_a.translation.y,
                fit.b_from_a.translation.z,
                fit.rms_m
            ));
            if i == 0 {
                let mut e = entry.clone();
                e["ref_from_sensor"] = matrix_json(&fit.b_from_a);
                transforms.insert(b.0.into(), e);
            } else {
                transforms.insert(format!("{}_from_{}", a.0, b.0), entry);
            }
        }
    }
    let report = serde_json::json!({
        "reference": reference,
        "note": "each sensor's ref_from_sensor maps its frame into the reference's; the file's sensor entries are what artuga fuse takes",
        "sensors": transforms,
    });
    let text = format!("{}\n", serde_json::to_string_pretty(&report).expect("JSON"));
    match &args.out {
        Some(path) => {
            artuga::output::write_atomic(path, text.as_bytes())?;
            for l in lines {
                println!("{l}");
            }
            println!("wrote {}", path.display());
        }
        None => print!("{text}"),
    }
    Ok(())
}

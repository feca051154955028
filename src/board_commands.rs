//! `artuga detect-board`, `artuga calibrate`, `artuga calibrate-extrinsic`: flags → library
//! calls → reports, files and exit codes.

use crate::cli::{CalibrateArgs, CalibrateExtrinsicArgs, DetectBoardArgs};
use artuga::designs::board::CircleBoard;
use artuga::error::Error;
use artuga::estimation::board_detect::{
    BoardDetectorConfig, detect_board as find_board, perspective_bias,
};
use artuga::estimation::calibrate::extrinsic::{
    board_pose, calibrate_extrinsic as solve_extrinsic,
};
use artuga::estimation::calibrate::{self, INTRINSIC_NAMES, Model, homography};
use artuga::model::camera::Camera;
use artuga::model::image::Gray8;
use nalgebra::{Point2, Point3};
use std::path::{Path, PathBuf};

fn read_text(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.display().to_string(),
        source,
    })
}

fn read_board(path: &Path) -> Result<CircleBoard, Error> {
    artuga::designs::board::description::parse(&path.display().to_string(), &read_text(path)?)
}

fn read_camera(field: &str, path: &Path) -> Result<Camera, Error> {
    Camera::parse_yaml(&path.display().to_string(), &read_text(path)?)
        .map_err(|e| Error::invalid(field, e.to_string()))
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

/// Reads an image, reporting a failure on stderr.
fn read_image(path: &Path) -> Option<Gray8> {
    match artuga::formats::image::read_gray(path) {
        Ok(g) => Some(g),
        Err(e) => {
            eprintln!("error: {e}");
            None
        }
    }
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
        c.to_opencv_yaml().into_bytes(),
        c.to_ros_yaml(&stem).into_bytes(),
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
        return crate::sensor_commands::calibrate_sensors(&args);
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
pub fn track(args: crate::cli::TrackArgs) -> Result<(), Error> {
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
        let camera = Camera::parse_yaml_for_image(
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

/// `artuga experiment …`.
pub fn experiment(command: crate::cli::ExperimentCommand) -> Result<(), Error> {
    use artuga::simulation::experiment::{ArrayExperiment, array, boxplot, markdown};
    use std::io::IsTerminal;
    let crate::cli::ExperimentCommand::Array {
        images,
        camera,
        seed,
        out,
        force,
    } = command
    else {
        return crate::sensor_commands::experiment(command);
    };
    let mut config = ArrayExperiment {
        images,
        seed,
        ..ArrayExperiment::default()
    };
    if let Some(path) = &camera {
        config.camera = read_camera("camera", path)?;
    }
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join("experiment-array"));
    artuga::output::check_target(&dir, force)?;
    let terminal = std::io::stderr().is_terminal();
    let results = array(&config, &mut |done, total| {
        if terminal {
            eprint!("\r[{done}/{total}] positions");
        }
    })?;
    if terminal {
        eprintln!();
    }
    let md = markdown(&results, &config);
    let json = serde_json::to_vec_pretty(&results).expect("JSON");
    let svg = artuga::output::export::svg::to_svg(&boxplot(&results));
    crate::sensor_commands::write_experiment(&dir, force, &md, json, "boxplot.svg", svg)
}

/// `artuga fuse`.
pub fn fuse(args: crate::cli::FuseArgs) -> Result<(), Error> {
    use artuga::estimation::fusion::{
        Characterisation, SENSORS, SensorEstimate, Weights, fuse as solve,
    };
    let bad = |m: String| Error::invalid("input", format!("{}: {m}", args.input.display()));
    let characterisation =
        |v: &serde_json::Value, what: &str| -> Result<[Characterisation; 3], Error> {
            let mut out = Vec::new();
            for s in SENSORS {
                let c: Characterisation = serde_json::from_value(v[s].clone()).map_err(|e| {
                    Error::invalid(
                        "weights",
                        format!("{what}: {s}: {e} (keys mean_xy, sd_xy, mean_z, sd_z, metres)"),
                    )
                })?;
                out.push(c);
            }
            Ok([out[0], out[1], out[2]])
        };
    let weights = match args.weights.as_str() {
        "paper" => Weights::paper(),
        "table1" => Weights::Equation3(Weights::paper_table()),
        path => {
            let text = read_text(Path::new(path))?;
            let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                Error::invalid(
                    "weights",
                    format!(
                        "{path}: not valid JSON (line {}, column {}): {e}",
                        e.line(),
                        e.column()
                    ),
                )
            })?;
            if let Some(bands) = v["by_altitude"].as_array() {
                let mut table = Vec::new();
                for (k, b) in bands.iter().enumerate() {
                    let a = b["altitude_m"].as_f64().ok_or_else(|| {
                        Error::invalid(
                            "weights",
                            format!("{path}: by_altitude[{k}]: missing altitude_m"),
                        )
                    })?;
                    table.push((
                        a,
                        characterisation(b, &format!("{path}: by_altitude[{k}]"))?,
                    ));
                }
                table.sort_by(|x, y| x.0.total_cmp(&y.0));
                Weights::ByAltitude(table)
            } else {
                let c = characterisation(&v["characterisation"], path)?;
                match v["method"].as_str().unwrap_or("equation3") {
                    "equation3" => Weights::Equation3(c),
                    "inverse-variance" => Weights::InverseVariance(c),
                    other => {
                        return Err(Error::invalid(
                            "weights",
                            format!(
                                "{path}: method '{other}'; allowed: equation3, inverse-variance"
                            ),
                        ));
                    }
                }
            }
        }
    };
    let text = read_text(&args.input)?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        bad(format!(
            "not valid JSON (line {}, column {}): {e}",
            e.line(),
            e.column()
        ))
    })?;
    let single = !value.is_array();
    let items = if single {
        vec![value]
    } else {
        value.as_array().cloned().unwrap_or_default()
    };
    let mut out = Vec::new();
    for (n, item) in items.iter().enumerate() {
        let mut estimates = Vec::new();
        for s in SENSORS {
            let e = &item[s];
            let position = match &e["position"] {
                serde_json::Value::Null => None,
                p => {
                    let xyz: Vec<f64> = p
                        .as_array()
                        .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                        .unwrap_or_default();
                    if xyz.len() != 3 || xyz.iter().any(|x| !x.is_finite()) {
                        return Err(bad(format!(
                            "[{n}].{s}.position must be [x, y, z] (metres) or null"
                        )));
                    }
                    Some(Point3::new(xyz[0], xyz[1], xyz[2]))
                }
            };
            let ref_from_sensor = match &e["ref_from_sensor"] {
                serde_json::Value::Null => nalgebra::Isometry3::identity(),
                m => {
                    let rows: Vec<Vec<f64>> = serde_json::from_value(m.clone()).map_err(|_| {
                        bad(format!("[{n}].{s}.ref_from_sensor must be a 4x4 matrix"))
                    })?;
                    if rows.len() != 4 || rows.iter().any(|r| r.len() != 4) {
                        return Err(bad(format!(
                            "[{n}].{s}.ref_from_sensor must be a 4x4 matrix"
                        )));
                    }
                    let r = nalgebra::Matrix3::from_fn(|i, j| rows[i][j]);
                    if ((r.transpose() * r) - nalgebra::Matrix3::identity()).norm() > 1e-6
                        || r.determinant() < 0.0
                    {
                        return Err(bad(format!(
                            "[{n}].{s}.ref_from_sensor: its rotation part is not a rotation"
                        )));
                    }
                    nalgebra::Isometry3::from_parts(
                        nalgebra::Translation3::new(rows[0][3], rows[1][3], rows[2][3]),
                        nalgebra::UnitQuaternion::from_matrix(&r),
                    )
                }
            };
            estimates.push(SensorEstimate {
                position,
                ref_from_sensor,
            });
        }
        let estimates: [SensorEstimate; 3] = estimates.try_into().expect("three sensors");
        let fused = solve(&estimates, &weights)?;
        out.push(match fused {
            Some(f) => serde_json::json!({
                "position": [f.position.x, f.position.y, f.position.z],
                "contributed": SENSORS.iter().zip(f.contributed).filter(|(_, c)| *c).map(|(s, _)| *s).collect::<Vec<_>>(),
                "weights": SENSORS.iter().zip(f.weights).map(|(s, w)| (s.to_string(), serde_json::json!({"xy": w.0, "z": w.1}))).collect::<serde_json::Map<_, _>>(),
            }),
            None => serde_json::json!({"position": null, "contributed": []}),
        });
    }
    let result = if single {
        out.remove(0)
    } else {
        serde_json::Value::Array(out)
    };
    println!("{}", serde_json::to_string_pretty(&result).expect("JSON"));
    Ok(())
}

//! `artuga detect-board`, `artuga calibrate`, `artuga calibrate-extrinsic`.

use super::inputs::{
    IMAGES, each_input, json_text, length_m, print_json, read_any_board, read_camera, read_text,
};
use artuga::designs::board::{AprilGrid, Board, Charuco, Checkerboard};
use artuga::error::Error;
use artuga::estimation::board_detect::{BoardDetectorConfig, detect_board as find_board};
use artuga::estimation::calibrate::extrinsic::calibrate_extrinsic as solve_extrinsic;
use artuga::estimation::calibrate::report::{
    AprilGridReport, BoardReport, CalibrationReport, CharucoReport, CheckerReport, ExtrinsicReport,
    SensorsReport,
};
use artuga::estimation::calibrate::rigid::{
    calibrate_sensors as solve_sensors, parse_observations,
};
use artuga::estimation::calibrate::{self, Model, unbiased_centres};
use artuga::formats::image::read_gray;
use clap::Args;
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
    /// Overwrite existing output files (without it, only an earlier calibrate's files at this
    /// --out, known by its report, are replaced).
    #[arg(long)]
    pub force: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// The camera_name in the ROS camera_info file (letters, digits, underscores, starting
    /// with a letter) [default: --out's file stem, other characters made `_`].
    #[arg(long)]
    pub camera_name: Option<String>,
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

/// `artuga detect-board`.
pub fn detect_board(args: DetectBoardArgs) -> Result<(), Error> {
    let board = match read_any_board(&args.board)? {
        Board::Circles(b) => b,
        Board::Checker(b) => return detect_checker(&args, &b),
        Board::AprilGrid(b) => return detect_aprilgrid(&args, &b),
        Board::Charuco(b) => return detect_charuco(&args, &b),
    };
    let camera = args
        .camera
        .as_deref()
        .map(|p| read_camera("camera", p))
        .transpose()?;
    let config = BoardDetectorConfig::default();
    let mut found_any = false;
    let reports = each_input(
        &IMAGES,
        &args.images,
        |path| Ok(read_gray(path)?),
        |path, gray| {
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
            let corrected = match &found {
                Some(f) if !args.raw => unbiased_centres(&board, &f.centres, camera.as_ref()),
                _ => None,
            };
            found_any |= found.is_some();
            if !args.json {
                match &found {
                    Some(f) => println!(
                        "{}: board {}x{} found ({} discs), {:.1} ms",
                        path.display(),
                        board.cols(),
                        board.rows(),
                        if f.dark_discs { "dark" } else { "light" },
                        time_ms
                    ),
                    None => println!(
                        "{}: board {}x{} not found",
                        path.display(),
                        board.cols(),
                        board.rows()
                    ),
                }
            }
            Ok(BoardReport::new(
                path.display().to_string(),
                (gray.width, gray.height),
                time_ms,
                &board,
                found.as_ref().map(|f| (f, corrected.as_deref())),
            ))
        },
    )?;
    if args.json {
        print_json(&reports);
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

/// `artuga detect-board` for a checkerboard: its inner corners, sub-pixel, OpenCV's order.
fn detect_checker(args: &DetectBoardArgs, board: &Checkerboard) -> Result<(), Error> {
    let (iw, ih) = board.inner();
    detect_each(
        args,
        &format!("the checkerboard ({iw}x{ih} inner corners)"),
        |path, gray, time_ms, found: &Option<_>| {
            let what = if found.is_some() {
                "found"
            } else {
                "not found"
            };
            let line = format!(
                "{}: checkerboard {iw}x{ih} inner corners {what}, {time_ms:.1} ms",
                path.display()
            );
            let report = CheckerReport::new(
                path.display().to_string(),
                (gray.width, gray.height),
                time_ms,
                board,
                found.as_ref(),
            );
            (found.is_some(), line, report)
        },
        |gray| artuga::estimation::checker_detect::detect_checkerboard(gray, board),
    )
}

/// `artuga detect-board` for an AprilGrid: its tags, each with its four grid points.
fn detect_aprilgrid(args: &DetectBoardArgs, board: &AprilGrid) -> Result<(), Error> {
    let (tc, tr, least) = (board.cols(), board.rows(), board.min_tags_per_view());
    detect_each(
        args,
        &format!("the {tc}x{tr} AprilGrid (at least {least} tags)"),
        |path, gray, time_ms, tags: &Vec<_>| {
            let report = AprilGridReport::new(
                path.display().to_string(),
                (gray.width, gray.height),
                time_ms,
                board,
                tags,
            );
            let line = format!(
                "{}: AprilGrid {tc}x{tr}: {} of {} tags{}, {time_ms:.1} ms",
                path.display(),
                tags.len(),
                board.count(),
                if report.found {
                    ""
                } else {
                    " (too few for a view)"
                }
            );
            (report.found, line, report)
        },
        |gray| artuga::estimation::aprilgrid_detect::grid_tags(gray, board),
    )
}

/// `artuga detect-board` for a ChArUco board: its markers and its ChArUco corners with their
/// ids (partial views too).
fn detect_charuco(args: &DetectBoardArgs, board: &Charuco) -> Result<(), Error> {
    let (sx, sy) = (board.cols(), board.rows());
    detect_each(
        args,
        &format!("the {sx}x{sy} ChArUco board (two rows and columns of corners)"),
        |path, gray, time_ms, found: &artuga::estimation::charuco_detect::CharucoDetection| {
            let report = CharucoReport::new(
                path.display().to_string(),
                (gray.width, gray.height),
                time_ms,
                board,
                found,
            );
            let line = format!(
                "{}: ChArUco {sx}x{sy}: {} of {} corners, {} of {} markers{}, {time_ms:.1} ms",
                path.display(),
                found.corner_ids.len(),
                board.corner_count(),
                found.markers.len(),
                board.marker_count(),
                if report.found {
                    ""
                } else {
                    " (too few for a view)"
                }
            );
            (report.found, line, report)
        },
        |gray| artuga::estimation::charuco_detect::detect_charuco(gray, board),
    )
}

/// The loop of `detect-board` for a pattern: per image, `find` timed, `report` turns its
/// result into (counts as found, text line, JSON entry); an error unless found in one image.
fn detect_each<F, R: serde::Serialize>(
    args: &DetectBoardArgs,
    what: &str,
    mut report: impl FnMut(&Path, &artuga::model::image::Gray8, f64, &F) -> (bool, String, R),
    mut find: impl FnMut(&artuga::model::image::Gray8) -> F,
) -> Result<(), Error> {
    let mut found_any = false;
    let reports = each_input(
        &IMAGES,
        &args.images,
        |path| Ok(read_gray(path)?),
        |path, gray| {
            let start = std::time::Instant::now();
            let found = find(&gray);
            let time_ms = start.elapsed().as_secs_f64() * 1e3;
            let (ok, line, entry) = report(path, &gray, time_ms, &found);
            found_any |= ok;
            if !args.json {
                println!("{line}");
            }
            Ok(entry)
        },
    )?;
    if args.json {
        print_json(&reports);
    }
    if !found_any {
        return Err(Error::invalid(
            "images",
            format!(
                "{what} was found in none of the {} image(s); check --board",
                args.images.len()
            ),
        ));
    }
    Ok(())
}

/// Reads images of one size and finds the board in each ([`calibrate::views_of`]):
/// (views, size), the unreadable images and the views without the board on stderr.
fn board_views(board: &Board, images: &[PathBuf]) -> Result<calibrate::Views, Error> {
    calibrate::views_of(
        board,
        images.iter().map(|path| {
            (
                path.display().to_string(),
                read_gray(path).map_err(|e| e.to_string()),
            )
        }),
        |line| eprintln!("{line}"),
    )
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
    let board = read_any_board(&args.board)?;
    let model = Model::parse(&args.model)?;
    if let Some(name) = &args.camera_name {
        artuga::formats::camera_file::check_ros_camera_name(name)
            .map_err(|why| Error::invalid("camera-name", why))?;
    }
    let outputs = [
        args.out.clone(),
        beside(&args.out, ".ros.yaml"),
        beside(&args.out, ".report.json"),
        beside(&args.out, ".coverage.png"),
    ];
    // A rerun replaces an earlier calibrate's four files, known by its report beside them;
    // anything else there is left alone unless --force.
    let earlier_calibrate = std::fs::read(&outputs[2])
        .ok()
        .and_then(|bytes| serde_json::from_slice::<serde_json::Value>(&bytes).ok())
        .is_some_and(|report| {
            ["board", "camera", "model", "views", "rms_px"]
                .iter()
                .all(|key| report.get(key).is_some())
        });
    if !args.force
        && !earlier_calibrate
        && let Some(existing) = outputs.iter().find(|p| p.exists())
    {
        return Err(Error::invalid(
            "out",
            format!(
                "{} exists and is not an earlier calibrate's (no report of one at {}); choose another --out, or use --force to overwrite",
                existing.display(),
                outputs[2].display()
            ),
        ));
    }
    let (views, (width, height)) = board_views(&board, &args.images)?;
    let result = calibrate::calibrate_board(&board, &views, width, height, model)?;
    let c = &result.camera;
    let names: Vec<String> = args
        .images
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let coverage = calibrate::coverage_fraction(&views, width, height);
    let report = CalibrationReport::of(&result, &board, &names, &views, coverage);
    let stem = args.camera_name.clone().unwrap_or_else(|| {
        args.out
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "camera".into())
    });
    let report_bytes = format!("{}\n", json_text(&report)).into_bytes();
    let contents: [Vec<u8>; 4] = [
        artuga::formats::camera_file::to_opencv_yaml(c).into_bytes(),
        artuga::formats::camera_file::to_ros_yaml(c, &stem).into_bytes(),
        report_bytes,
        calibrate::coverage_png(&views, width, height),
    ];
    for (path, bytes) in outputs.iter().zip(&contents) {
        artuga::output::write_atomic(path, bytes)?;
    }
    if args.json {
        print_json(&report);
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
    let board = read_any_board(&need("board", &args.board)?)?;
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
    let names = |paths: &[PathBuf]| -> Vec<String> {
        paths.iter().map(|p| p.display().to_string()).collect()
    };
    let report = ExtrinsicReport::new(&e, &names(&args.images_a), &names(&args.images_b));
    let t = e.b_from_a.translation.vector;
    let text = json_text(&report);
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
    let mut sensors = Vec::new();
    for (name, path) in [
        ("visual", &args.visual),
        ("thermal", &args.thermal),
        ("lidar", &args.lidar),
    ] {
        if let Some(path) = path {
            let text = read_text(path)?;
            let what = format!("{name} ({})", path.display());
            sensors.push((name.to_string(), parse_observations(&text, &what, args.id)?));
        }
    }
    let calibration = solve_sensors(&sensors, side_m)?;
    let text = format!("{}\n", json_text(&SensorsReport::from(&calibration)));
    match &args.out {
        Some(path) => {
            artuga::output::write_atomic(path, text.as_bytes())?;
            for p in &calibration.pairs {
                let t = p.fit.b_from_a.translation;
                println!(
                    "M_{},{} from {} positions: t = ({:.4}, {:.4}, {:.4}) m, centre RMS {:.4} m",
                    p.a, p.b, p.positions, t.x, t.y, t.z, p.fit.rms_m
                );
            }
            println!("wrote {}", path.display());
        }
        None => print!("{text}"),
    }
    Ok(())
}

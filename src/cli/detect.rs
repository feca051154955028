//! `artuga detect`: markers in images, with poses and thermal temperatures.

use super::inputs::{CameraFile, IMAGES, each_input, length_m, print_json};
use super::log::{
    LogFlags, OutMcap, camera_info_topic, csv_out, csv_rows, each_message_in_threads,
    message_error, print_json_line, wrong_type,
};
use artuga::error::Error;
use artuga::formats::log::{OwnedRecord, Record, messages};
use artuga::sensing::detect::DetectorConfig;
use artuga::sensing::detect::report::{Found, ImageReport, draw, measure};
use clap::Args;
use std::path::{Path, PathBuf};

/// `artuga detect IMG... --dict D [--camera C --length L] [--json] [--draw DIR]`, or
/// `artuga detect FLIGHT.mcap --topic T …`.
#[derive(Debug, Args)]
pub struct DetectArgs {
    /// Images: PNG, JPEG, TIFF, PGM (8- or 16-bit gray or colour); or one recorded flight
    /// (.mcap, ROS 1 .bag, rosbag2 .db3 or bag folder) with --topic.
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// A recorded flight's topic, window and output.
    #[command(flatten)]
    pub log: LogFlags,
    /// Dictionary name or dictionary file (artuga .txt or OpenCV .yml).
    #[arg(long)]
    pub dict: String,
    /// Camera file (OpenCV YAML or ROS camera_info YAML): with --length, poses are estimated
    /// (with a log: the topic's camera_info beside it when the log has one, else this file).
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Marker side (outer edge of the black border): metres (0.22) or with a unit (22cm).
    #[arg(long)]
    pub length: Option<String>,
    /// Black border width in cells, 1 to 16 (a border one cell wider is read too).
    #[arg(long, default_value_t = 1, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=16))]
    pub border: usize,
    /// Also find inverted markers (light border on dark; black-hot thermal images).
    #[arg(long)]
    pub inverted: bool,
    /// Print one JSON array, one object per image.
    #[arg(long)]
    pub json: bool,
    /// Write each image with its detections drawn into this folder.
    #[arg(long, value_name = "DIR")]
    pub draw: Option<PathBuf>,
    /// With a recorded flight: also write the detections into this MCAP file, as JSON
    /// foxglove.ImageAnnotations (outline and id per marker) on TOPIC/detections at each
    /// image's log time, to play back over the flight in Foxglove (written when all is read).
    #[arg(long, value_name = "MCAP")]
    pub out_mcap: Option<PathBuf>,
    /// 16-bit radiometric thermal images (PNG, TIFF) with this temperature scale: artuga,
    /// flir-tlinear-0.01, flir-tlinear-0.1, flir-tlinear-0.04, flir-tlinear-0.4, or
    /// linear:K_PER_COUNT:OFFSET_K; --json then gives each marker's hot and cold cells in °C.
    #[arg(long, value_name = "SCALE")]
    pub radiometric: Option<String>,
    /// Palette-coloured thermal images: white-hot, black-hot, ironbow, jet; each colour is
    /// mapped back to its temperature order (nearest palette colour) before detection.
    #[arg(long, value_name = "NAME")]
    pub palette: Option<String>,
}

/// `artuga detect`.
pub fn run(args: DetectArgs) -> Result<(), Error> {
    let dictionary = artuga::model::dictionary::resolve(&args.dict)?;
    let side_m = args.length.as_deref().map(length_m).transpose()?;
    let camera_file = args.camera.as_deref().map(CameraFile::read).transpose()?;
    let log_path = args.log.log_input(&args.images)?.map(Path::to_path_buf);
    if camera_file.is_some() != side_m.is_some() && !(log_path.is_some() && side_m.is_some()) {
        return Err(Error::invalid(
            "length",
            "poses need both --camera and --length (the marker side)",
        ));
    }
    let mut config = DetectorConfig {
        inverted: args.inverted,
        ..DetectorConfig::default()
    };
    config.decode.border_cells = args.border.max(1);
    let thermal = thermal_input(&args)?;
    if let Some(path) = &log_path {
        return run_log(
            &args,
            path,
            &dictionary,
            &config,
            side_m,
            camera_file,
            &thermal,
        );
    }
    OutMcap::new(args.out_mcap.as_deref(), false)?;
    if let Some(dir) = &args.draw {
        artuga::output::check_folder("draw", dir)?;
    }
    let reports = each_input(
        &IMAGES,
        &args.images,
        |path| Ok(read_thermal(path, &thermal)?),
        |path, (gray, counts)| {
            let camera = match &camera_file {
                Some(file) => Some(file.for_image(gray.width, gray.height)?),
                None => None,
            };
            let radiometric = match (&counts, &thermal) {
                (Some(c), ThermalInput::Radiometric(scale)) => Some((c, scale)),
                _ => None,
            };
            let start = std::time::Instant::now();
            let found = measure(
                &gray,
                &dictionary,
                &config,
                camera.as_ref().zip(side_m),
                radiometric,
            );
            let time_ms = start.elapsed().as_secs_f64() * 1e3;
            if let Some(dir) = &args.draw {
                let stem = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "image".into());
                let png = draw(&gray, &found, camera.as_ref(), side_m.unwrap_or(0.0));
                artuga::output::write_atomic(&dir.join(format!("{stem}.detections.png")), &png)?;
            }
            if !args.json {
                print_text(path, &found, time_ms);
            }
            Ok(ImageReport {
                image: path.display().to_string(),
                width: gray.width,
                height: gray.height,
                time_ms,
                detections: found.iter().map(Found::report).collect(),
            })
        },
    )?;
    if args.json {
        print_json(&reports);
    }
    Ok(())
}

/// The text report of one image: a line for the image, one per marker.
fn print_text(path: &Path, found: &[Found], time_ms: f64) {
    println!(
        "{}: {} marker(s) in {:.1} ms",
        path.display(),
        found.len(),
        time_ms
    );
    for f in found {
        let d = &f.detection;
        let c: Vec<String> = d
            .corners
            .iter()
            .map(|p| format!("({:.2}, {:.2})", p.x, p.y))
            .collect();
        print!(
            "  id {} corners {} hamming {}",
            d.id,
            c.join(" "),
            d.hamming
        );
        if let Some(p) = &f.pose {
            let t = p.best.camera_from_marker.tvec();
            print!(
                " tvec ({:.4}, {:.4}, {:.4}) m, error {:.2} px",
                t.x, t.y, t.z, p.best.reprojection_error_px
            );
        }
        if let Some(t) = &f.temperatures {
            print!(
                " hot {:.2} °C cold {:.2} °C contrast {:.2} K",
                t.hot_c, t.cold_c, t.contrast_k
            );
        }
        println!();
    }
}

/// How `artuga detect` reads its images.
enum ThermalInput {
    /// Any image as gray (colour to luma, 16-bit stretched).
    Gray,
    /// A 16-bit radiometric frame with its temperature scale.
    Radiometric(artuga::formats::radiometric::RadiometricScale),
    /// A palette-coloured image.
    Palette(artuga::formats::palette::Palette),
}

fn thermal_input(args: &DetectArgs) -> Result<ThermalInput, Error> {
    use artuga::formats::{palette::Palette, radiometric::RadiometricScale};
    match (&args.radiometric, &args.palette) {
        (Some(_), Some(_)) => Err(Error::invalid(
            "palette",
            "a radiometric frame has no palette; give --radiometric or --palette, not both",
        )),
        (Some(scale), None) => Ok(ThermalInput::Radiometric(RadiometricScale::parse(scale)?)),
        (None, Some(name)) => Ok(ThermalInput::Palette(Palette::parse(name)?)),
        (None, None) => Ok(ThermalInput::Gray),
    }
}

/// The detector's 8-bit view of an image and, for a radiometric frame, its counts.
fn read_thermal(
    path: &Path,
    input: &ThermalInput,
) -> Result<
    (
        artuga::model::image::Gray8,
        Option<artuga::model::image::Gray16>,
    ),
    artuga::formats::image::ImageError,
> {
    match input {
        ThermalInput::Gray => Ok((artuga::formats::image::read_gray(path)?, None)),
        ThermalInput::Palette(p) => Ok((artuga::formats::image::read_palette(path, *p)?, None)),
        ThermalInput::Radiometric(scale) => {
            let counts = artuga::formats::image::read_radiometric(path)?;
            let gray = artuga::formats::radiometric::detector_view(&counts, scale);
            Ok((gray, Some(counts)))
        }
    }
}

/// The detector's view of a decoded frame (as [`read_thermal`] gives it of a file).
fn view_of(
    image: image::DynamicImage,
    input: &ThermalInput,
) -> Result<
    (
        artuga::model::image::Gray8,
        Option<artuga::model::image::Gray16>,
    ),
    String,
> {
    match input {
        ThermalInput::Gray => Ok((artuga::formats::image::from_dynamic(image), None)),
        ThermalInput::Palette(p) => {
            let rgb = image.to_rgb8();
            let (width, height) = rgb.dimensions();
            Ok((
                artuga::model::image::Gray8 {
                    width,
                    height,
                    data: p.levels(rgb.as_raw()),
                },
                None,
            ))
        }
        ThermalInput::Radiometric(scale) => match image {
            image::DynamicImage::ImageLuma16(img) => {
                let counts = artuga::model::image::Gray16 {
                    width: img.width(),
                    height: img.height(),
                    data: img.into_raw(),
                };
                let gray = artuga::formats::radiometric::detector_view(&counts, scale);
                Ok((gray, Some(counts)))
            }
            other => Err(format!(
                "a radiometric frame must be 16-bit gray (mono16); this one is {:?}",
                other.color()
            )),
        },
    }
}

/// The CSV header of `detect` over a log.
const CSV_HEADER: [&str; 17] = [
    "time_s",
    "stamp_ns",
    "topic",
    "id",
    "hamming",
    "x0",
    "y0",
    "x1",
    "y1",
    "x2",
    "y2",
    "x3",
    "y3",
    "tx_m",
    "ty_m",
    "tz_m",
    "reprojection_error_px",
];

/// `artuga detect FLIGHT --topic T`: one report per image message.
fn run_log(
    args: &DetectArgs,
    path: &Path,
    dictionary: &artuga::model::dictionary::Dictionary,
    config: &DetectorConfig,
    side_m: Option<f64>,
    camera_file: Option<CameraFile>,
    thermal: &ThermalInput,
) -> Result<(), Error> {
    if args.draw.is_some() {
        return Err(Error::invalid(
            "draw",
            "not with a recorded flight; allowed: --draw with image files",
        ));
    }
    let mut annotations = OutMcap::new(args.out_mcap.as_deref(), true)?;
    let topic = args.log.topic.clone().unwrap_or_default();
    let info_topic = match (&camera_file, side_m) {
        (None, Some(_)) => {
            let t = camera_info_topic(path, &topic)?;
            if t.is_none() {
                return Err(Error::invalid(
                    "camera",
                    format!(
                        "poses need a camera: the log has no camera_info beside {topic}; give --camera"
                    ),
                ));
            }
            t
        }
        _ => None,
    };
    let selection = args
        .log
        .selection(&info_topic.iter().cloned().collect::<Vec<_>>());
    let mut log_camera: Option<artuga::model::camera::Camera> = None;
    let mut first_stamp: Option<i64> = None;
    let mut csv = csv_out(args.log.csv, &CSV_HEADER)?;
    let name = path.display().to_string();
    // On the reading thread: the camera_info, and each frame with the camera known then.
    let prepare = |record: Record<'_>| {
        if Some(record.topic) == info_topic.as_deref() {
            let info = messages::camera_info(record.wire, record.data, record.type_name)
                .map_err(|e| message_error(path, &record, e))?;
            log_camera = Some(info.camera);
            return Ok(None);
        }
        match messages::ros1_name(record.type_name).as_str() {
            messages::IMAGE | messages::COMPRESSED_IMAGE => {
                Ok(Some((record.to_owned_record(), log_camera)))
            }
            _ => Err(wrong_type(
                &record,
                "sensor_msgs/Image or sensor_msgs/CompressedImage",
            )),
        }
    };
    // On a detector thread: decoding and detection.
    let work = |(owned, log_camera): (OwnedRecord, Option<artuga::model::camera::Camera>)| {
        let record = owned.record();
        let frame = if messages::ros1_name(record.type_name) == messages::IMAGE {
            messages::image(record.wire, record.data, record.type_name)
        } else {
            messages::compressed_image(record.wire, record.data, record.type_name)
        }
        .map_err(|e| message_error(path, &record, e))?;
        let (gray, counts) = view_of(frame.image, thermal).map_err(|reason| {
            message_error(
                path,
                &record,
                artuga::formats::log::wire::WireError {
                    message: record.type_name.to_string(),
                    field: "encoding".into(),
                    reason,
                },
            )
        })?;
        let camera = match (&camera_file, log_camera) {
            (Some(file), _) => Some(file.for_image(gray.width, gray.height)?),
            (None, Some(c)) if (c.width, c.height) == (gray.width, gray.height) => Some(c),
            (None, Some(c)) => {
                return Err(message_error(
                    path,
                    &record,
                    artuga::formats::log::wire::WireError {
                        message: record.type_name.to_string(),
                        field: "width".into(),
                        reason: format!(
                            "{}x{} px, but the camera_info is {}x{}; allowed: the camera's size",
                            gray.width, gray.height, c.width, c.height
                        ),
                    },
                ));
            }
            // No camera_info yet: the image is reported without poses.
            (None, None) => None,
        };
        let radiometric = match (&counts, thermal) {
            (Some(c), ThermalInput::Radiometric(scale)) => Some((c, scale)),
            _ => None,
        };
        let start = std::time::Instant::now();
        let found = measure(
            &gray,
            dictionary,
            config,
            camera.as_ref().zip(side_m),
            radiometric,
        );
        let time_ms = start.elapsed().as_secs_f64() * 1e3;
        Ok((
            owned,
            frame.header.stamp_ns,
            (gray.width, gray.height),
            found,
            time_ms,
        ))
    };
    // Back on the reading thread, in message order: the output.
    let emit = |(owned, stamp_ns, (width, height), found, time_ms): (
        OwnedRecord,
        i64,
        (u32, u32),
        Vec<Found>,
        f64,
    )| {
        let first = *first_stamp.get_or_insert(stamp_ns);
        let time_s = (stamp_ns - first) as f64 * 1e-9;
        if let Some(w) = &mut annotations {
            let markers: Vec<(usize, [[f64; 2]; 4])> = found
                .iter()
                .map(|f| (f.detection.id, f.detection.corners.map(|p| [p.x, p.y])))
                .collect();
            w.image_annotations(
                &format!("{}/detections", owned.topic),
                owned.log_time_ns,
                stamp_ns,
                &markers,
            )?;
        }
        let report = artuga::formats::log::Stamped {
            topic: owned.topic.clone(),
            log_time_ns: owned.log_time_ns,
            stamp_ns,
            time_s,
            report: ImageReport {
                image: name.clone(),
                width,
                height,
                time_ms,
                detections: found.iter().map(Found::report).collect(),
            },
        };
        if let Some(w) = &mut csv {
            let fixed = vec![
                format!("{time_s:.9}"),
                report.stamp_ns.to_string(),
                report.topic.clone(),
            ];
            let blank = report.report.detections.is_empty().then(|| {
                let mut row = fixed.clone();
                row.resize(CSV_HEADER.len(), String::new());
                row
            });
            let rows = report.report.detections.iter().map(|d| {
                let mut row = fixed.clone();
                row.push(d.id.to_string());
                row.push(d.hamming.to_string());
                for c in &d.corners {
                    row.push(format!("{:.4}", c[0]));
                    row.push(format!("{:.4}", c[1]));
                }
                match &d.pose {
                    Some(p) => {
                        for v in p.best.tvec {
                            row.push(format!("{v:.6}"));
                        }
                        row.push(format!("{:.4}", p.best.reprojection_error_px));
                    }
                    None => row.resize(CSV_HEADER.len(), String::new()),
                }
                row
            });
            csv_rows(w, blank.into_iter().chain(rows))
        } else if args.json {
            print_json_line(&report)
        } else {
            print_text(
                Path::new(&format!("{}@{:.3}s", owned.topic, time_s)),
                &found,
                time_ms,
            );
            Ok(())
        }
    };
    each_message_in_threads(
        path,
        &selection,
        args.log.window.threads(),
        prepare,
        work,
        emit,
    )?;
    if let Some(w) = annotations {
        w.finish()?;
    }
    Ok(())
}

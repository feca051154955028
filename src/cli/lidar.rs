//! `artuga lidar detect`: the ArTuga in point clouds.

use super::inputs::{CLOUDS, each_input, length_m, print_json};
use super::log::{
    LogFlags, OutMcap, csv_out, csv_rows, each_message_in_threads, message_error, print_json_line,
    wrong_type,
};
use artuga::error::Error;
use artuga::formats::log::{OwnedRecord, Record, messages};
use artuga::model::lidar_sensors;
use artuga::sensing::lidar::report::{CloudReport, LidarDetectionReport};
use artuga::sensing::lidar::{LidarConfig, LidarDetection, LidarDetector};
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

/// `artuga lidar …`.
#[derive(Debug, Subcommand)]
pub enum LidarCommand {
    /// Find ArTuga markers in point clouds (centre, normal, 6-DoF pose, id when readable).
    #[command(
        after_help = "Frames: centre, normal and pose are in the cloud's own frame (the sensor's: for an Ouster, x forward, y left, z up), metres; the pose is M_sensor,marker with the marker frame of DESIGN.md (centre, x right, y up as printed, z out of the face)."
    )]
    Detect(LidarDetectArgs),
}

/// `artuga lidar detect CLOUD… --dict D --length L [--json] [--min-intensity X]`.
#[derive(Debug, Args)]
pub struct LidarDetectArgs {
    /// Point clouds: PCD, PLY or CSV, organised or not; a point at NaN or (0, 0, 0) is no
    /// return. The return strength is the field `intensity` as the drivers write it (Ouster:
    /// signal, photon counts; Velodyne, Hesai: calibrated reflectivity 0-255, 0-100 diffuse;
    /// Livox: reflectivity 0-150 diffuse, 151-255 retroreflective), or `signal`, or without
    /// either `reflectivity` (Livox CustomMsg); the threshold adapts to the units.
    /// Or one recorded flight (.mcap, ROS 1 .bag, rosbag2 .db3 or bag folder) with --topic
    /// (sensor_msgs/PointCloud2).
    #[arg(required = true)]
    pub clouds: Vec<PathBuf>,
    /// A recorded flight's topic, window and output.
    #[command(flatten)]
    pub log: LogFlags,
    /// Dictionary name or dictionary file (artuga .txt or OpenCV .yml).
    #[arg(long, default_value = "4x4_50")]
    pub dict: String,
    /// Marker side (outer edge of the black border): metres (0.22) or with a unit (22cm).
    #[arg(long, default_value = "0.22", allow_hyphen_values = true)]
    pub length: String,
    /// Intensity threshold of the high-pass filter (sensor units) [default: Otsu's].
    #[arg(long, allow_hyphen_values = true)]
    pub min_intensity: Option<f32>,
    /// The sensor that made the clouds, from `render lidar`'s catalogue: os0-32, os0-64,
    /// os0-128, os1-32, os1-64, os1-128, os2-32, os2-64, os2-128, vlp-16, vlp-32c, hdl-32e,
    /// pandar-xt32, pandar-qt64, avia, mid-360. With it, a marker must hold enough of the
    /// returns the sensor's beams give a marker of --length at its range, and its id is read
    /// only where the beam layout's rows resolve the cells; the report says both (--json:
    /// `sensor`) [default: none, the density is judged from the returns alone].
    #[arg(long)]
    pub sensor: Option<String>,
    /// Measurements per rotation of an Ouster --sensor (512, 1024, 2048) for unorganised
    /// clouds [default: 1024]; an organised cloud's own width is taken when the sensor offers
    /// it. The other sensors have one mode.
    #[arg(long)]
    pub columns: Option<usize>,
    /// Seed of the RANSAC plane fit.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON array, one object per cloud.
    #[arg(long)]
    pub json: bool,
    /// With a recorded flight: also write the detections into this MCAP file, as JSON
    /// foxglove.SceneUpdate on TOPIC/detections at each scan's log time (a box of the marker's
    /// side at its pose, in the cloud's frame, labelled with its id), to play back over the
    /// flight in Foxglove (written when all is read).
    #[arg(long, value_name = "MCAP")]
    pub out_mcap: Option<PathBuf>,
}

/// `artuga lidar detect`.
pub fn run(args: LidarDetectArgs) -> Result<(), Error> {
    let dictionary = artuga::model::dictionary::resolve(&args.dict)?;
    let sensor = lidar_sensors::chosen(args.sensor.as_deref(), args.columns, ("sensor", "columns"))
        .map_err(|(field, message)| Error::invalid(field, message))?;
    let config = LidarConfig {
        side_m: length_m(&args.length)?,
        min_intensity: args.min_intensity,
        seed: args.seed,
        sensor,
        ..LidarConfig::default()
    };
    let detector = LidarDetector::new(&dictionary, config)?;
    if let Some(path) = args.log.log_input(&args.clouds)? {
        return run_log(&args, path, &detector);
    }
    OutMcap::new(args.out_mcap.as_deref(), false)?;
    let reports = each_input(
        &CLOUDS,
        &args.clouds,
        |path| {
            let cloud = artuga::formats::cloud::read(path)?;
            let start = std::time::Instant::now();
            let found = detector
                .detect(&cloud)
                .map_err(|source| Error::LidarCloud {
                    cloud: path.display().to_string(),
                    source,
                })?;
            Ok((cloud, found, start.elapsed().as_secs_f64() * 1e3))
        },
        |path, (cloud, found, time_ms)| {
            let points = cloud.returns().count();
            if !args.json {
                print_text(path, &found, points, time_ms);
            }
            Ok(CloudReport {
                cloud: path.display().to_string(),
                points,
                time_ms,
                detections: found.iter().map(LidarDetectionReport::from).collect(),
            })
        },
    )?;
    if args.json {
        print_json(&reports);
    }
    Ok(())
}

/// The text report of one cloud: a line for the cloud, one per marker.
fn print_text(path: &Path, found: &[LidarDetection], points: usize, time_ms: f64) {
    println!(
        "{}: {} marker(s) among {points} returns in {time_ms:.2} ms",
        path.display(),
        found.len()
    );
    for d in found {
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
        if let Some(e) = d.evidence.sensor {
            let cells = |rows: f64| rows / e.cell_m;
            println!(
                "    sensor: {} of {} expected returns at {:.2} m; rows {:.2} cells apart (beam layout), {:.2} measured: id {}",
                d.evidence.returns,
                e.expected_returns,
                e.range_m,
                cells(e.rows_m),
                cells(d.evidence.rows_m),
                if e.id_readable {
                    "readable"
                } else {
                    "not readable"
                }
            );
        }
    }
}

/// The CSV header of `lidar detect` over a log.
const CSV_HEADER: [&str; 11] = [
    "time_s",
    "stamp_ns",
    "topic",
    "id",
    "x_m",
    "y_m",
    "z_m",
    "nx",
    "ny",
    "nz",
    "confidence",
];

/// `artuga lidar detect FLIGHT --topic T`: one report per PointCloud2 message.
fn run_log(args: &LidarDetectArgs, path: &Path, detector: &LidarDetector) -> Result<(), Error> {
    let selection = args.log.selection(&[]);
    let mut scenes = OutMcap::new(args.out_mcap.as_deref(), true)?;
    let side_m = length_m(&args.length)?;
    let mut first_stamp: Option<i64> = None;
    let mut csv = csv_out(args.log.csv, &CSV_HEADER)?;
    let name = path.display().to_string();
    let prepare = |record: Record<'_>| {
        if messages::ros1_name(record.type_name) != messages::POINT_CLOUD2 {
            return Err(wrong_type(&record, "sensor_msgs/PointCloud2"));
        }
        Ok(Some(record.to_owned_record()))
    };
    // On a detector thread: decoding and detection.
    let work = |owned: OwnedRecord| {
        let record = owned.record();
        let scan = messages::point_cloud2(record.wire, record.data, record.type_name)
            .map_err(|e| message_error(path, &record, e))?;
        let start = std::time::Instant::now();
        let found = detector
            .detect(&scan.cloud)
            .map_err(|source| Error::LidarCloud {
                cloud: format!("{name}: {} at {} ns", record.topic, record.log_time_ns),
                source,
            })?;
        let time_ms = start.elapsed().as_secs_f64() * 1e3;
        let points = scan.cloud.returns().count();
        let stamp = (scan.header.stamp_ns, scan.header.frame_id);
        Ok((owned, stamp, points, found, time_ms))
    };
    // Back on the reading thread, in message order: the output.
    let emit = |(owned, (stamp_ns, frame_id), points, found, time_ms): (
        OwnedRecord,
        (i64, String),
        usize,
        Vec<LidarDetection>,
        f64,
    )| {
        let first = *first_stamp.get_or_insert(stamp_ns);
        let time_s = (stamp_ns - first) as f64 * 1e-9;
        if let Some(w) = &mut scenes {
            let entities: Vec<_> = found
                .iter()
                .enumerate()
                .map(|(k, d)| marker_entity(k, d, side_m))
                .collect();
            w.scene_update(
                &format!("{}/detections", owned.topic),
                owned.log_time_ns,
                stamp_ns,
                &frame_id,
                &entities,
            )?;
        }
        if let Some(w) = &mut csv {
            let fixed = vec![
                format!("{time_s:.9}"),
                stamp_ns.to_string(),
                owned.topic.clone(),
            ];
            let blank = found.is_empty().then(|| {
                let mut row = fixed.clone();
                row.resize(CSV_HEADER.len(), String::new());
                row
            });
            let rows = found.iter().map(|d| {
                let mut row = fixed.clone();
                row.push(d.id.map_or(String::new(), |i| i.to_string()));
                for v in [
                    d.centre.x, d.centre.y, d.centre.z, d.normal.x, d.normal.y, d.normal.z,
                ] {
                    row.push(format!("{v:.6}"));
                }
                row.push(format!("{:.3}", LidarDetectionReport::from(d).confidence));
                row
            });
            csv_rows(w, blank.into_iter().chain(rows))
        } else if args.json {
            print_json_line(&artuga::formats::log::Stamped {
                topic: owned.topic.clone(),
                log_time_ns: owned.log_time_ns,
                stamp_ns,
                time_s,
                report: CloudReport {
                    cloud: name.clone(),
                    points,
                    time_ms,
                    detections: found.iter().map(LidarDetectionReport::from).collect(),
                },
            })
        } else {
            print_text(
                Path::new(&format!("{}@{:.3}s", owned.topic, time_s)),
                &found,
                points,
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
    if let Some(w) = scenes {
        w.finish()?;
    }
    Ok(())
}

/// A LiDAR detection as a scene entity: a box of the marker's side, 5 mm thick, at its pose
/// (the square fit's; without one, its face turned to the normal), labelled with its id (`?`
/// when unread); `k`: its place among the scan's detections.
pub fn marker_entity(
    k: usize,
    d: &LidarDetection,
    side_m: f64,
) -> artuga::formats::log::write::SceneEntity {
    use nalgebra::{UnitQuaternion, Vector3};
    let rotation = match &d.sensor_from_marker {
        Some(pose) => pose.rotation,
        None => UnitQuaternion::rotation_between(&Vector3::z(), &d.normal).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        }),
    };
    let centre = d.centre;
    let q = rotation.coords;
    artuga::formats::log::write::SceneEntity {
        id: format!("marker {k}"),
        shape: artuga::formats::log::write::Shape::Cube,
        position: [centre.x, centre.y, centre.z],
        orientation: [q[0], q[1], q[2], q[3]],
        size: [side_m, side_m, 0.005],
        label: d.id.map_or("id ?".to_string(), |id| format!("id {id}")),
    }
}

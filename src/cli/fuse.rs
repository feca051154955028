//! `artuga fuse`: the late fusion of the three sensors.

use super::inputs::{print_json, read_text};
use artuga::error::Error;
use artuga::estimation::fusion::{FusedReport, Weights, for_each_input, fuse};
use clap::Args;
use std::path::{Path, PathBuf};

/// `artuga fuse INPUT.json [--weights paper|table1|FILE]`, or `artuga fuse FLIGHT.mcap
/// --visual-topic T --thermal-topic T --lidar-topic T …`.
#[derive(Debug, Args)]
pub struct FuseArgs {
    /// JSON: one object (or an array of them) with "visual", "thermal", "lidar" entries, each
    /// {"position": [x, y, z] or null, "ref_from_sensor": 4x4 (optional, identity)}; or a
    /// recorded flight (.mcap, ROS 1 .bag, rosbag2 .db3 or bag folder) with at least one of the
    /// --*-topic flags.
    pub input: PathBuf,
    /// The flight's fusion: its topics, detectors, alignment and outputs.
    #[command(flatten)]
    pub flight: FlightArgs,
    /// paper (the published weights), table1 (eq. 3 on the paper's Table 1), or a JSON file:
    /// {"method": "equation3"|"inverse-variance", "characterisation": {sensor: {mean_xy, sd_xy,
    /// mean_z, sd_z}}} or {"by_altitude": [{"altitude_m", "visual": {…}, "thermal": {…}, "lidar": {…}}]}.
    #[arg(long, default_value = "paper")]
    pub weights: String,
}

/// `artuga fuse`.
pub fn run(args: FuseArgs) -> Result<(), Error> {
    let weights = match args.weights.as_str() {
        "paper" => Weights::paper(),
        "table1" => Weights::Equation3(Weights::paper_table()),
        path => Weights::parse_file(path, &read_text(Path::new(path))?)?,
    };
    if args.flight.is_given() || artuga::formats::log::is_log_path(&args.input) {
        return run_flight(&args.input, &args.flight, &weights);
    }
    // Two passes over the file, one entry in memory at a time (a log of any length): the
    // first checks every entry and its fusion, so that an error is one line and no half
    // report reaches the output; the second prints.
    let name = args.input.display().to_string();
    let open = || {
        std::fs::File::open(&args.input).map_err(|source| Error::Read {
            path: name.clone(),
            source,
        })
    };
    let single = for_each_input(&name, open()?, |_, estimates| {
        fuse(&estimates, &weights).map(|_| ())
    })?;
    if single {
        let mut report = None;
        for_each_input(&name, open()?, |_, estimates| {
            report = Some(FusedReport::from(fuse(&estimates, &weights)?.as_ref()));
            Ok(())
        })?;
        print_json(&report);
        return Ok(());
    }
    use serde::ser::{SerializeSeq, Serializer};
    use std::io::Write;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let written = (|| -> Result<(), Box<dyn std::error::Error>> {
        let mut json = serde_json::Serializer::pretty(&mut out);
        let mut seq = json.serialize_seq(None)?;
        let mut failed = None;
        for_each_input(&name, open()?, |_, estimates| {
            let report = FusedReport::from(fuse(&estimates, &weights)?.as_ref());
            if failed.is_none() {
                // Through a JSON value, as `print_json` prints (its keys in order).
                let value = serde_json::to_value(&report).expect("reports serialise to JSON");
                failed = seq.serialize_element(&value).err();
            }
            Ok(())
        })?;
        if let Some(e) = failed {
            return Err(e.into());
        }
        seq.end()?;
        writeln!(out)?;
        out.flush()?;
        Ok(())
    })();
    written.map_err(|e| match e.downcast::<Error>() {
        Ok(e) => *e,
        Err(e) => Error::invalid("output", e.to_string()),
    })?;
    Ok(())
}

/// `artuga fuse FLIGHT …`: the flags of a recorded flight's fusion.
#[derive(Debug, Args, Default)]
pub struct FlightArgs {
    /// With a recorded flight: the visual camera's image topic.
    #[arg(long, value_name = "TOPIC")]
    pub visual_topic: Option<String>,
    /// With a recorded flight: the thermal camera's image topic (white-hot, or --palette).
    #[arg(long, value_name = "TOPIC")]
    pub thermal_topic: Option<String>,
    /// With a recorded flight: the LiDAR's PointCloud2 topic.
    #[arg(long, value_name = "TOPIC")]
    pub lidar_topic: Option<String>,
    /// With a recorded flight: dictionary name or file [default: 4x4_50].
    #[arg(long)]
    pub dict: Option<String>,
    /// With a recorded flight: the marker id to follow [default: the first detected].
    #[arg(long)]
    pub id: Option<usize>,
    /// With a recorded flight: marker side, metres (0.22) or with a unit [default: 0.22].
    #[arg(long, allow_hyphen_values = true)]
    pub length: Option<String>,
    /// With a recorded flight: the visual camera file, when the log has no camera_info beside
    /// the visual topic.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// With a recorded flight: the thermal camera file, when the log has no camera_info beside
    /// the thermal topic.
    #[arg(long)]
    pub thermal_camera: Option<PathBuf>,
    /// With a recorded flight: the rig file of `calibrate-extrinsic` (its
    /// sensors.<name>.ref_from_sensor) [default: the log's /tf_static when it links the
    /// sensors' frames, else identity].
    #[arg(long)]
    pub extrinsics: Option<PathBuf>,
    /// With a recorded flight: the largest stamp difference (s) between a sensor's message and
    /// a time of the track for it to count [default: 0.1, half the cameras' 5 Hz period, so
    /// every time of a 10 Hz LiDAR has the nearest camera frames].
    #[arg(long, value_name = "SECONDS")]
    pub tolerance: Option<f64>,
    /// With a recorded flight: the sensor whose stamps make the track's times (visual, thermal,
    /// lidar) [default: the topic with the most messages].
    #[arg(long)]
    pub reference: Option<String>,
    /// The window and the threads.
    #[command(flatten)]
    pub window: super::log::LogWindow,
    /// With a recorded flight: print CSV (time, fused x y z, contributing sensors, each
    /// sensor's x y z) instead of JSON lines.
    #[arg(long)]
    pub csv: bool,
    /// With a recorded flight: write an SVG plot here (x, y, z against time per sensor and
    /// fused; detection rate per second).
    #[arg(long, value_name = "SVG")]
    pub plot: Option<PathBuf>,
    /// With a recorded flight: also write the fused track into this MCAP file, as JSON
    /// foxglove.SceneUpdate on /artuga/fused at each time of the track (a ball of the marker's
    /// side at the fused position, in the reference sensor's frame, labelled with the
    /// contributing sensors; none where no sensor saw the marker), to play back over the
    /// flight in Foxglove.
    #[arg(long, value_name = "MCAP")]
    pub out_mcap: Option<PathBuf>,
}

impl FlightArgs {
    /// Whether any flight flag was given.
    fn is_given(&self) -> bool {
        self.visual_topic.is_some()
            || self.thermal_topic.is_some()
            || self.lidar_topic.is_some()
            || self.dict.is_some()
            || self.id.is_some()
            || self.length.is_some()
            || self.camera.is_some()
            || self.thermal_camera.is_some()
            || self.extrinsics.is_some()
            || self.tolerance.is_some()
            || self.reference.is_some()
            || self.window.start.is_some()
            || self.window.end.is_some()
            || self.window.threads.is_some()
            || self.csv
            || self.plot.is_some()
            || self.out_mcap.is_some()
    }
}

/// The rig file's `sensors.<name>.ref_from_sensor` (absent: none for that sensor).
fn rig_extrinsics(path: &Path) -> Result<[Option<[[f64; 4]; 4]>; 3], Error> {
    let name = path.display().to_string();
    let value: serde_json::Value =
        serde_json::from_str(&read_text(path)?).map_err(|e| Error::json(&name, e))?;
    let mut out = [None; 3];
    for (k, s) in artuga::estimation::fusion::SENSORS.iter().enumerate() {
        if let Some(m) = value.pointer(&format!("/sensors/{s}/ref_from_sensor"))
            && !m.is_null()
        {
            out[k] = Some(serde_json::from_value(m.clone()).map_err(|_| {
                Error::invalid(
                    "extrinsics",
                    format!("{name}: sensors.{s}.ref_from_sensor must be a 4x4 matrix"),
                )
            })?);
        }
    }
    Ok(out)
}

/// root_from_frame for every frame of a transform tree (parent_from_child edges).
fn tf_tree(
    transforms: &[artuga::formats::log::messages::Transform],
) -> std::collections::BTreeMap<String, (String, nalgebra::Isometry3<f64>)> {
    use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
    let parent_of: std::collections::BTreeMap<&str, (&str, Isometry3<f64>)> = transforms
        .iter()
        .map(|t| {
            let [x, y, z, w] = t.rotation_xyzw;
            let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
            let [tx, ty, tz] = t.translation;
            (
                t.child.as_str(),
                (
                    t.parent.as_str(),
                    Isometry3::from_parts(Translation3::new(tx, ty, tz), q),
                ),
            )
        })
        .collect();
    let mut out = std::collections::BTreeMap::new();
    let frames: Vec<&str> = parent_of
        .keys()
        .copied()
        .chain(parent_of.values().map(|(p, _)| *p))
        .collect();
    for f in frames {
        let (mut at, mut pose) = (f, Isometry3::identity());
        let mut steps = 0;
        while let Some((parent, m)) = parent_of.get(at) {
            pose = m * pose;
            at = parent;
            steps += 1;
            if steps > 64 {
                break;
            }
        }
        out.insert(f.to_string(), (at.to_string(), pose));
    }
    out
}

/// `artuga fuse FLIGHT`: detect in every message of the three topics, align, fuse.
fn run_flight(path: &Path, args: &FlightArgs, weights: &Weights) -> Result<(), Error> {
    use super::log::{
        LogFlags, camera_info_topic, each_message_in_threads, message_error, print_json_line,
    };
    use artuga::estimation::flight::{Observation, fuse_flight, plot_svg};
    use artuga::formats::log::{OwnedRecord, Record, messages};
    use artuga::sensing::detect::DetectorConfig;
    use artuga::sensing::detect::report::measure;
    use artuga::sensing::lidar::{LidarConfig, LidarDetector};
    let topics = [
        args.visual_topic.clone(),
        args.thermal_topic.clone(),
        args.lidar_topic.clone(),
    ];
    if topics.iter().all(Option::is_none) {
        return Err(Error::invalid(
            "visual-topic",
            "a recorded flight needs at least one of --visual-topic, --thermal-topic, --lidar-topic",
        ));
    }
    let flags = LogFlags {
        topic: topics.iter().flatten().next().cloned(),
        window: args.window.clone(),
        csv: args.csv,
    };
    flags.log_input(std::slice::from_ref(&path.to_path_buf()))?;
    let mut scenes = super::log::OutMcap::new(args.out_mcap.as_deref(), true)?;
    let tolerance_s = args.tolerance.unwrap_or(0.1);
    if !(tolerance_s.is_finite() && tolerance_s > 0.0) {
        return Err(Error::invalid(
            "tolerance",
            format!("{tolerance_s}; allowed: seconds > 0"),
        ));
    }
    let dictionary = artuga::model::dictionary::resolve(args.dict.as_deref().unwrap_or("4x4_50"))?;
    let side_m = super::inputs::length_m(args.length.as_deref().unwrap_or("0.22"))?;
    let files = [&args.camera, &args.thermal_camera].map(|f| {
        f.as_deref()
            .map(super::inputs::CameraFile::read)
            .transpose()
    });
    let [visual_file, thermal_file] = files;
    let camera_files = [visual_file?, thermal_file?];
    let mut info_topics: [Option<String>; 2] = [None, None];
    for k in 0..2 {
        if let Some(t) = &topics[k]
            && camera_files[k].is_none()
        {
            info_topics[k] = camera_info_topic(path, t)?;
            if info_topics[k].is_none() {
                return Err(Error::invalid(
                    if k == 0 { "camera" } else { "thermal-camera" },
                    format!(
                        "the log has no camera_info beside {t}; give --{}",
                        if k == 0 { "camera" } else { "thermal-camera" }
                    ),
                ));
            }
        }
    }
    let info = artuga::formats::log::info(path)?;
    let has_tf = info.topics.iter().any(|t| t.topic.topic == "/tf_static");
    let mut extra: Vec<String> = info_topics.iter().flatten().cloned().collect();
    for t in topics.iter().flatten().skip(1) {
        extra.push(t.clone());
    }
    if has_tf && args.extrinsics.is_none() {
        extra.push("/tf_static".into());
    }
    let selection = flags.selection(&extra);
    let reference = match args.reference.as_deref() {
        Some(name) => {
            let k = artuga::estimation::fusion::SENSORS
                .iter()
                .position(|s| *s == name)
                .ok_or_else(|| {
                    Error::invalid(
                        "reference",
                        format!("'{name}'; allowed: visual, thermal, lidar"),
                    )
                })?;
            if topics[k].is_none() {
                return Err(Error::invalid(
                    "reference",
                    format!("{name} has no topic; give --{name}-topic"),
                ));
            }
            k
        }
        None => (0..3)
            .filter(|k| topics[*k].is_some())
            .max_by_key(|k| {
                let count = info
                    .topics
                    .iter()
                    .find(|t| Some(&t.topic.topic) == topics[*k].as_ref())
                    .map_or(0, |t| t.topic.count);
                (count, 3 - k)
            })
            .unwrap_or(0),
    };
    let detector = LidarDetector::new(
        &dictionary,
        LidarConfig {
            side_m,
            ..LidarConfig::default()
        },
    )?;
    let config = DetectorConfig::default();
    let mut cameras: [Option<artuga::model::camera::Camera>; 2] = [None, None];
    let mut frames: [Option<String>; 3] = [None, None, None];
    let mut transforms = Vec::new();
    let mut series: [Vec<Observation>; 3] = Default::default();
    let pick_id = args.id;
    type Camera = Option<artuga::model::camera::Camera>;
    // On the reading thread: transforms and camera_info, and each sensor message (its sensor,
    // and for a camera the camera known then).
    let prepare = |record: Record<'_>| {
        if record.topic == "/tf_static" {
            transforms.extend(
                messages::tf_message(record.wire, record.data, record.type_name)
                    .map_err(|e| message_error(path, &record, e))?,
            );
            return Ok(None);
        }
        for k in 0..2 {
            if info_topics[k].as_deref() == Some(record.topic) {
                let info = messages::camera_info(record.wire, record.data, record.type_name)
                    .map_err(|e| message_error(path, &record, e))?;
                cameras[k] = Some(info.camera);
                return Ok(None);
            }
        }
        let Some(k) = topics
            .iter()
            .position(|t| t.as_deref() == Some(record.topic))
        else {
            return Ok(None);
        };
        let type_name = messages::ros1_name(record.type_name);
        if k < 2 && type_name != messages::IMAGE && type_name != messages::COMPRESSED_IMAGE {
            return Err(super::log::wrong_type(
                &record,
                "sensor_msgs/Image or sensor_msgs/CompressedImage",
            ));
        }
        if k == 2 && type_name != messages::POINT_CLOUD2 {
            return Err(super::log::wrong_type(&record, "sensor_msgs/PointCloud2"));
        }
        let camera: Camera = if k < 2 { cameras[k] } else { None };
        Ok(Some((k, record.to_owned_record(), camera)))
    };
    // On a detector thread: decoding and detection, the observation of the followed marker.
    let work = |(k, owned, log_camera): (usize, OwnedRecord, Camera)| {
        let record = owned.record();
        if k < 2 {
            let frame = if messages::ros1_name(record.type_name) == messages::IMAGE {
                messages::image(record.wire, record.data, record.type_name)
            } else {
                messages::compressed_image(record.wire, record.data, record.type_name)
            }
            .map_err(|e| message_error(path, &record, e))?;
            let gray = artuga::formats::image::from_dynamic(frame.image);
            let camera = match (&camera_files[k], log_camera) {
                (Some(f), _) => Some(f.for_image(gray.width, gray.height)?),
                (None, c) => c.filter(|c| (c.width, c.height) == (gray.width, gray.height)),
            };
            let found = measure(
                &gray,
                &dictionary,
                &config,
                camera.as_ref().zip(Some(side_m)),
                None,
            );
            let hit = found
                .iter()
                .filter(|f| pick_id.is_none_or(|id| f.detection.id == id))
                .find_map(|f| f.pose.as_ref().map(|p| (p, f.detection.confidence)));
            let observation = Observation {
                stamp_ns: frame.header.stamp_ns,
                position: hit.map(|(p, _)| {
                    let t = p.best.camera_from_marker.tvec();
                    [t.x, t.y, t.z]
                }),
                confidence: hit.map_or(1.0, |(_, c)| c.clamp(0.0, 1.0)),
            };
            return Ok((k, frame.header.frame_id, observation));
        }
        let scan = messages::point_cloud2(record.wire, record.data, record.type_name)
            .map_err(|e| message_error(path, &record, e))?;
        let found = detector
            .detect(&scan.cloud)
            .map_err(|source| Error::LidarCloud {
                cloud: format!(
                    "{}: {} at {} ns",
                    path.display(),
                    record.topic,
                    record.log_time_ns
                ),
                source,
            })?;
        let hit = found
            .iter()
            .find(|d| pick_id.is_none_or(|id| d.id == Some(id)))
            .map(|d| {
                let r = artuga::sensing::lidar::report::LidarDetectionReport::from(d);
                ([d.centre.x, d.centre.y, d.centre.z], r.confidence)
            });
        let observation = Observation {
            stamp_ns: scan.header.stamp_ns,
            position: hit.map(|(p, _)| p),
            confidence: hit.map_or(1.0, |(_, c)| c),
        };
        Ok((2, scan.header.frame_id, observation))
    };
    // Back on the reading thread, in message order: each sensor's series.
    let emit = |(k, frame_id, observation): (usize, String, Observation)| {
        frames[k].get_or_insert(frame_id);
        series[k].push(observation);
        Ok(())
    };
    each_message_in_threads(path, &selection, args.window.threads(), prepare, work, emit)?;
    // The extrinsics: the rig file, else the log's transform tree (each sensor's frame in the
    // root of the first sensor's frame), else the identity.
    let ref_from_sensor = match &args.extrinsics {
        Some(rig) => rig_extrinsics(rig)?,
        None if !transforms.is_empty() => {
            let tree = tf_tree(&transforms);
            let mut out = [None; 3];
            let root = frames
                .iter()
                .flatten()
                .find_map(|f| tree.get(f).map(|(root, _)| root.clone()));
            for k in 0..3 {
                if let Some(f) = &frames[k]
                    && let Some((r, pose)) = tree.get(f)
                    && Some(r) == root.as_ref()
                {
                    out[k] = Some(artuga::model::transform::matrix_rows(pose));
                }
            }
            out
        }
        None => [None; 3],
    };
    let track = fuse_flight(
        &mut series,
        reference,
        &ref_from_sensor,
        weights,
        (tolerance_s * 1e9).round() as i64,
    )?;
    if let Some(plot) = &args.plot {
        artuga::output::write_atomic(plot, plot_svg(&track).as_bytes())?;
    }
    if let Some(mut w) = scenes.take() {
        let frame_id = frames[reference].clone().unwrap_or_default();
        for s in &track {
            let entities: Vec<_> = s
                .fused
                .position
                .map(|p| artuga::formats::log::write::SceneEntity {
                    id: "fused".into(),
                    shape: artuga::formats::log::write::Shape::Sphere,
                    position: p,
                    orientation: [0.0, 0.0, 0.0, 1.0],
                    size: [side_m; 3],
                    label: format!("fused ({})", s.fused.contributed.join(" ")),
                })
                .into_iter()
                .collect();
            w.scene_update(
                "/artuga/fused",
                u64::try_from(s.stamp_ns).unwrap_or(0),
                s.stamp_ns,
                &frame_id,
                &entities,
            )?;
        }
        w.finish()?;
    }
    if args.csv {
        let mut w = csv::Writer::from_writer(std::io::stdout());
        let csv_error = |e: csv::Error| Error::invalid("output", e.to_string());
        let mut header = vec!["time_s", "stamp_ns", "x_m", "y_m", "z_m", "contributed"];
        for s in artuga::estimation::fusion::SENSORS {
            for a in ["x", "y", "z"] {
                header.push(match (s, a) {
                    ("visual", "x") => "visual_x_m",
                    ("visual", "y") => "visual_y_m",
                    ("visual", "z") => "visual_z_m",
                    ("thermal", "x") => "thermal_x_m",
                    ("thermal", "y") => "thermal_y_m",
                    ("thermal", "z") => "thermal_z_m",
                    ("lidar", "x") => "lidar_x_m",
                    ("lidar", "y") => "lidar_y_m",
                    _ => "lidar_z_m",
                });
            }
        }
        w.write_record(&header).map_err(csv_error)?;
        let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6}"));
        for s in &track {
            let mut row = vec![format!("{:.9}", s.time_s), s.stamp_ns.to_string()];
            for a in 0..3 {
                row.push(num(s.fused.position.map(|p| p[a])));
            }
            row.push(s.fused.contributed.join(" "));
            for name in artuga::estimation::fusion::SENSORS {
                let p = s.sensors.get(name).and_then(|x| x.position);
                for a in 0..3 {
                    row.push(num(p.map(|p| p[a])));
                }
            }
            w.write_record(&row).map_err(csv_error)?;
        }
        w.flush()
            .map_err(|e| Error::invalid("output", e.to_string()))?;
    } else {
        for s in &track {
            print_json_line(s)?;
        }
    }
    Ok(())
}

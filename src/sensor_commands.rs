//! The CLI of the multimodal pipeline: extrinsics between the three sensors from marker
//! reports, LiDAR scans, and the TriOPS experiments. Flags in, library calls, files out.

use crate::cli::CalibrateExtrinsicArgs;
use artuga::error::Error;
use artuga::estimation::calibrate::rigid::{Observed, fit_transform, parse_observations};
use nalgebra::Isometry3;

fn matrix_json(m: &Isometry3<f64>) -> serde_json::Value {
    let h = m.to_homogeneous();
    serde_json::json!(
        (0..4)
            .map(|r| (0..4).map(|c| h[(r, c)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>()
    )
}

/// `artuga calibrate-extrinsic --visual V --thermal T --lidar L`: every given sensor's
/// M_{reference,sensor}, the reference being the first given of visual, thermal, LiDAR.
pub fn calibrate_sensors(args: &CalibrateExtrinsicArgs) -> Result<(), Error> {
    let side_m = crate::length_m(&args.length)?;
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

/// `artuga render lidar`: an OS1-64 scan of the design lying on the ground, the sensor looking
/// down from `--distance` above its face (the TriOPS mount), written as a cloud file with the
/// truth beside it.
pub fn render_lidar(
    args: &crate::cli::RenderArgs,
    kit: bool,
    params: &artuga::designs::artuga::ArtugaParams,
) -> Result<(), Error> {
    use artuga::formats::cloud::Encoding;
    use artuga::model::target::Target;
    use artuga::simulation::render::KitTarget;
    use artuga::simulation::render::lidar::{
        LidarModel, LidarScene, LidarTarget, looking_down, simulate,
    };
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    if !(args.distance.is_finite() && args.distance > 0.0 && args.distance <= 200.0) {
        return Err(Error::invalid(
            "distance",
            format!("{} m; allowed: above 0 and at most 200 m", args.distance),
        ));
    }
    let encoding = match args.encoding.as_str() {
        "ascii" => Encoding::Ascii,
        "binary" => Encoding::Binary,
        other => {
            return Err(Error::invalid(
                "encoding",
                format!("'{other}'; allowed: ascii, binary"),
            ));
        }
    };
    // The format is checked before any work (and again by the writer).
    artuga::formats::cloud::CloudFormat::of_path(&args.out)?;
    let mut model = LidarModel::os1_64(args.columns);
    model.rate_hz = args.rate_hz;
    if let Some(h) = args.half_fov_deg {
        if !(h.is_finite() && h > 0.0 && h <= 90.0) {
            return Err(Error::invalid(
                "half-fov-deg",
                format!("{h}; allowed: above 0 and at most 90 degrees"),
            ));
        }
        model = model.with_uniform_fov(h);
    }
    let (target, half_m, depth_m): (Box<dyn Target>, [f64; 2], f64) = if kit {
        let kit = artuga::designs::artuga::Kit::new(params)?;
        let bed = [kit.stack.bed_mm.0 / 2000.0, kit.stack.bed_mm.1 / 2000.0];
        (
            Box::new(KitTarget::new(&kit)),
            bed,
            artuga::simulation::render::lidar::KIT_FACE_HEIGHT_M,
        )
    } else {
        let m = params.marker()?;
        let h = m.extent_mm() / 2000.0;
        (Box::new(m), [h, h], 0.001)
    };
    let world_from_target = Isometry3::from_parts(
        Translation3::new(args.x, args.y, depth_m),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), (args.yaw + args.roll).to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), args.tilt.to_radians()),
    );
    let scene = LidarScene {
        targets: vec![LidarTarget {
            target: target.as_ref(),
            world_from_target,
            half_extent_m: half_m,
            depth_m,
            slab_albedo: 0.1,
            white_is_retroreflective: false,
        }],
        occluders: vec![],
        ground_albedo: Some(args.ground_albedo),
    };
    let pose = looking_down(0.0, 0.0, depth_m + args.distance);
    let frame = simulate(&model, &scene, &pose, args.seed)
        .map_err(|e| Error::invalid("scene", e.to_string()))?;
    let mut truth = frame.truth.to_json();
    truth["sensor"] = serde_json::json!({
        "model": "Ouster OS1-64",
        "columns": model.columns,
        "rate_hz": model.rate_hz,
        "frame": "sensor frame (x forward, y left, z up), metres; organised rows = beams",
        "world_from_sensor": matrix_json(&pose),
    });
    let truth_path = args.out.with_extension("truth.json");
    let bytes = artuga::formats::cloud::to_bytes(
        &frame.cloud,
        artuga::formats::cloud::CloudFormat::of_path(&args.out)?,
        encoding,
    )?;
    let mut truth_bytes = serde_json::to_vec_pretty(&truth).expect("JSON");
    truth_bytes.push(b'\n');
    artuga::output::write_atomic(&args.out, &bytes)?;
    artuga::output::write_atomic(&truth_path, &truth_bytes)?;
    println!(
        "wrote {} ({} returns of {}) and {}",
        args.out.display(),
        frame.cloud.returns().count(),
        frame.cloud.points.len(),
        truth_path.display()
    );
    Ok(())
}

/// A progress bar on stderr when it is a terminal (hidden otherwise, so logs stay clean).
fn progress_bar(what: &'static str) -> impl FnMut(usize, usize) {
    let bar =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} samples, {eta} left")
            .expect("template")
            .progress_chars("=> "),
    );
    bar.set_message(what);
    move |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        if done == total {
            bar.finish_and_clear();
        }
    }
}

/// `artuga experiment cage | altitude`.
pub fn experiment(command: crate::cli::ExperimentCommand) -> Result<(), Error> {
    use crate::cli::ExperimentCommand;
    use artuga::simulation::experiment::triops;
    let (dir, force, md, json, svg) = match command {
        ExperimentCommand::Cage {
            samples,
            altitude,
            seed,
            out,
            force,
        } => {
            if !(altitude.is_finite() && (0.5..=20.0).contains(&altitude)) {
                return Err(Error::invalid(
                    "altitude",
                    format!("{altitude} m; allowed: 0.5..=20 m"),
                ));
            }
            let config = triops::CageConfig {
                samples,
                altitude_m: altitude,
                seed,
                ..triops::CageConfig::default()
            };
            let dir = out.unwrap_or_else(|| "out/experiment-cage".into());
            artuga::output::check_target(&dir, force)?;
            let result = triops::cage(&config, &mut progress_bar("cage"))?;
            let md = triops::cage_markdown(&result, &config);
            let json = serde_json::to_vec_pretty(&result).expect("JSON");
            let svg = artuga::output::export::svg::to_svg(&triops::cage_plot(&result));
            (dir, force, md, json, svg)
        }
        ExperimentCommand::Altitude {
            samples,
            altitudes,
            lighting_samples,
            seed,
            out,
            force,
        } => {
            let mut config = triops::AltitudeConfig {
                samples_per_altitude: samples,
                lighting_samples,
                seed,
                ..triops::AltitudeConfig::default()
            };
            if let Some(a) = altitudes {
                config.altitudes_m = a;
            }
            let dir = out.unwrap_or_else(|| "out/experiment-altitude".into());
            artuga::output::check_target(&dir, force)?;
            let result = triops::altitude(&config, &mut progress_bar("altitude"))?;
            let md = triops::altitude_markdown(&result);
            let json = serde_json::to_vec_pretty(&result).expect("JSON");
            let svg = artuga::output::export::svg::to_svg(&triops::altitude_plot(&result));
            (dir, force, md, json, svg)
        }
        ExperimentCommand::Array { .. } => {
            unreachable!("the array experiment is handled by board_commands")
        }
    };
    write_experiment(&dir, force, &md, json, "plot.svg", svg)
}

/// Writes an experiment's report into `dir` (`results.md`, `results.json` and the plot as
/// `plot_name`) and prints the markdown.
pub fn write_experiment(
    dir: &std::path::Path,
    force: bool,
    md: &str,
    mut json: Vec<u8>,
    plot_name: &str,
    svg: String,
) -> Result<(), Error> {
    use artuga::output::{FileRole, Format, OutputFile};
    json.push(b'\n');
    let file = |path: &str, bytes: Vec<u8>, format| OutputFile {
        path: path.into(),
        bytes,
        format,
        role: FileRole::Report,
        material: None,
        units: Some("m".into()),
    };
    let files = [
        file("results.md", md.as_bytes().to_vec(), Format::Txt),
        file("results.json", json, Format::Json),
        file(plot_name, svg.into_bytes(), Format::Svg),
    ];
    artuga::output::write_all(dir, &files, force)?;
    println!("{md}");
    println!(
        "wrote results.md, results.json, {plot_name} to {}",
        dir.display()
    );
    Ok(())
}

//! `artuga experiment array | cage | altitude`: the papers' experiments in simulation.

use super::Failure;
use super::inputs::{progress_bar, read_camera};
use artuga::error::Error;
use clap::Subcommand;
use std::path::PathBuf;

/// `artuga experiment …`.
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The spatial-array paper's grid (Tab. 1) in darkness: both trackers, beside the paper's figures.
    Array {
        /// Images per position (100 is the paper's).
        #[arg(long, default_value_t = 100)]
        images: usize,
        /// Camera file [default: 752x480, 64 deg horizontal field of view].
        #[arg(long)]
        camera: Option<PathBuf>,
        /// Noise seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Error terms on: `all` (the camera stands still; of the terms, intrinsics and
        /// reference apply), `none` (the exact simulation), or a comma-separated list of
        /// intrinsics, reference.
        #[arg(long, default_value = "all")]
        budget: String,
        /// Output folder [default: out/experiment-array].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write into a folder whatever it holds (without it, only an earlier run of this
        /// experiment there, known from its manifest.json, is replaced).
        #[arg(long)]
        force: bool,
    },
    /// The ArTuga paper's cage (Table 1): TriOPS 1 m above the marker at many floor positions;
    /// per sensor and fused, the xOy and z errors beside the paper's.
    Cage {
        /// Marker positions (the paper's "more than 400").
        #[arg(long, default_value_t = 400)]
        samples: usize,
        /// Rig height above the floor (m).
        #[arg(long, default_value_t = 1.0)]
        altitude: f64,
        /// Seed of positions and noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Error terms on: `all` (the cage stands still in a lab, so every term but motion and
        /// outdoors), `none` (the exact simulation), or a comma-separated list of intrinsics,
        /// extrinsics, reference, motion, thermal, outdoors, lidar.
        #[arg(long, default_value = "all")]
        budget: String,
        /// Output folder [default: out/experiment-cage].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write into a folder whatever it holds (without it, only an earlier run of this
        /// experiment there, known from its manifest.json, is replaced).
        #[arg(long)]
        force: bool,
    },
    /// A synthetic flight of the TriOPS rig descending over the ArTuga kit, recorded as MCAP
    /// (ROS 2: visual and thermal 5 Hz, OS1-64 10 Hz, camera_info, /tf_static) with a stretch
    /// of sun glare and one of darkness; the truth beside it (FLIGHT.truth.json).
    Flight {
        /// Altitude at the start (m).
        #[arg(long, default_value_t = 10.0)]
        from: f64,
        /// Altitude at the end (m).
        #[arg(long, default_value_t = 1.0)]
        to: f64,
        /// Duration (s).
        #[arg(long, default_value_t = 20.0)]
        seconds: f64,
        /// Noise seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The MCAP file to write (and FLIGHT.truth.json beside it).
        #[arg(long)]
        out: PathBuf,
    },
    /// The ArTuga paper's Fig. 14: detection (and id) rate versus altitude per sensor and for
    /// TriOPS, plus the dark and sun-glare scenes (section 4.3.2).
    Altitude {
        /// Samples per altitude (40 over the 20 default altitudes: 800 in all, as the paper's).
        #[arg(long, default_value_t = 40)]
        samples: usize,
        /// Altitudes (m), comma-separated [default: 0.5, 1.0, ... 10.0].
        #[arg(long, value_delimiter = ',')]
        altitudes: Option<Vec<f64>>,
        /// Samples per lighting case and altitude (dark, sun glare at 1, 1.5, 2.5, 5.5 m).
        #[arg(long, default_value_t = 10)]
        lighting_samples: usize,
        /// Seed of positions and noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Error terms on: `all`, `none` (the exact simulation), or a comma-separated list of
        /// intrinsics, extrinsics, reference, motion, thermal, outdoors, lidar.
        #[arg(long, default_value = "all")]
        budget: String,
        /// Output folder [default: out/experiment-altitude].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write into a folder whatever it holds (without it, only an earlier run of this
        /// experiment there, known from its manifest.json, is replaced).
        #[arg(long)]
        force: bool,
    },
}

/// `artuga experiment …`.
pub fn run(command: ExperimentCommand) -> Result<(), Failure> {
    use artuga::simulation::experiment::{ArrayExperiment, array, boxplot, markdown, triops};
    let svg = |d: &artuga::output::drawing::Drawing| artuga::output::export::svg::to_svg(d);
    let (kind, dir, force, md, json, plot_name, plot) = match command {
        ExperimentCommand::Flight {
            from,
            to,
            seconds,
            seed,
            out,
        } => {
            if out.extension().and_then(|e| e.to_str()) != Some("mcap") {
                return Err(Error::invalid(
                    "out",
                    format!("'{}'; allowed: a .mcap path", out.display()),
                )
                .into());
            }
            let config = artuga::simulation::experiment::flight::FlightConfig {
                from_m: from,
                to_m: to,
                seconds,
                seed,
                ..Default::default()
            };
            // The MCAP streams into a temporary beside `out` (a 10-minute flight is 4.5 GB),
            // renamed into place once it is whole; the truth follows it.
            let flight = artuga::output::write_atomic_with(&out, |file| {
                artuga::simulation::experiment::flight::flight(
                    &config,
                    std::io::BufWriter::new(file),
                    &mut progress("flight", "frames"),
                )
            })?;
            let truth = out.with_extension("truth.json");
            let json = serde_json::to_vec_pretty(&flight.truth).expect("JSON");
            artuga::output::write_atomic(&truth, &json).map_err(Error::from)?;
            eprintln!(
                "{}: {} messages over {seconds} s; truth in {}",
                out.display(),
                flight.messages,
                truth.display()
            );
            return Ok(());
        }
        ExperimentCommand::Array {
            images,
            camera,
            seed,
            budget,
            out,
            force,
        } => {
            let mut config = ArrayExperiment {
                images,
                seed,
                budget: artuga::simulation::budget::ErrorBudget::parse(&budget)?.stationary(),
                ..ArrayExperiment::default()
            };
            if let Some(path) = &camera {
                config.camera = read_camera("camera", path)?;
            }
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join("experiment-array"));
            check_rerun(&dir, force, "array", "boxplot.svg")?;
            let results = array(&config, &mut progress("array", "positions"))?;
            let md = markdown(&results, &config);
            let json = serde_json::to_vec_pretty(&results).expect("JSON");
            (
                "array",
                dir,
                force,
                md,
                json,
                "boxplot.svg",
                svg(&boxplot(&results)),
            )
        }
        ExperimentCommand::Cage {
            samples,
            altitude,
            seed,
            budget,
            out,
            force,
        } => {
            if !(altitude.is_finite() && (0.5..=20.0).contains(&altitude)) {
                return Err(Error::invalid(
                    "altitude",
                    format!("{altitude} m; allowed: 0.5..=20 m"),
                )
                .into());
            }
            let config = triops::CageConfig {
                samples,
                altitude_m: altitude,
                seed,
                budget: artuga::simulation::budget::ErrorBudget::parse(&budget)?.stationary(),
                ..triops::CageConfig::default()
            };
            let dir = out.unwrap_or_else(|| "out/experiment-cage".into());
            check_rerun(&dir, force, "cage", "plot.svg")?;
            let result = triops::cage(&config, &mut progress("cage", "samples"))?;
            let md = triops::cage_markdown(&result, &config);
            let json = serde_json::to_vec_pretty(&result).expect("JSON");
            (
                "cage",
                dir,
                force,
                md,
                json,
                "plot.svg",
                svg(&triops::cage_plot(&result)),
            )
        }
        ExperimentCommand::Altitude {
            samples,
            altitudes,
            lighting_samples,
            seed,
            budget,
            out,
            force,
        } => {
            let mut config = triops::AltitudeConfig {
                samples_per_altitude: samples,
                lighting_samples,
                seed,
                budget: artuga::simulation::budget::ErrorBudget::parse(&budget)?,
                ..triops::AltitudeConfig::default()
            };
            if let Some(a) = altitudes {
                config.altitudes_m = a;
            }
            let dir = out.unwrap_or_else(|| "out/experiment-altitude".into());
            check_rerun(&dir, force, "altitude", "plot.svg")?;
            let result = triops::altitude(&config, &mut progress("altitude", "samples"))?;
            let md = triops::altitude_markdown(&result);
            let json = serde_json::to_vec_pretty(&result).expect("JSON");
            (
                "altitude",
                dir,
                force,
                md,
                json,
                "plot.svg",
                svg(&triops::altitude_plot(&result)),
            )
        }
    };
    Ok(write_experiment(
        kind, &dir, force, &md, json, plot_name, plot,
    )?)
}

/// A progress callback of the experiments, drawn as [`progress_bar`] (hidden off a terminal).
fn progress(what: &str, unit: &str) -> impl FnMut(usize, usize) {
    let bar = progress_bar(what, unit);
    move |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        super::inputs::show_progress(&bar);
        if done == total {
            bar.finish_and_clear();
        }
    }
}

/// The files of an experiment's folder: `results.md`, `results.json`, the plot as
/// `plot_name`, and a `manifest.json` listing them (kind `experiment-<kind>`), so that a rerun
/// into the same folder replaces them and nothing else.
fn experiment_files(
    kind: &str,
    md: &str,
    json: Vec<u8>,
    plot_name: &str,
    svg: String,
) -> Vec<artuga::output::OutputFile> {
    use artuga::output::{FileRole, Format, OutputFile};
    let file = |path: &str, bytes: Vec<u8>, format| OutputFile {
        path: path.into(),
        bytes,
        format,
        role: FileRole::Report,
        material: None,
        units: Some("m".into()),
    };
    let mut files = vec![
        file("results.md", md.as_bytes().to_vec(), Format::Txt),
        file("results.json", json, Format::Json),
        file(plot_name, svg.into_bytes(), Format::Svg),
    ];
    let manifest = serde_json::json!({
        "designs": [{ "kind": format!("experiment-{kind}"), "folder": "." }],
        "files": files
            .iter()
            .map(|f| serde_json::json!({ "path": f.path, "format": f.format, "role": f.role }))
            .collect::<Vec<_>>(),
    });
    let mut bytes = serde_json::to_vec_pretty(&manifest).expect("JSON");
    bytes.push(b'\n');
    files.push(OutputFile {
        units: None,
        ..file("manifest.json", bytes, Format::Json)
    });
    files
}

/// Before the experiment runs: `dir` may take its files (new or empty, an earlier run of the
/// same experiment, or `--force`).
fn check_rerun(
    dir: &std::path::Path,
    force: bool,
    kind: &str,
    plot_name: &str,
) -> Result<(), Error> {
    let files = experiment_files(kind, "", Vec::new(), plot_name, String::new());
    Ok(artuga::output::check_writable(dir, &files, force)?)
}

/// Writes an experiment's report into `dir` (`results.md`, `results.json`, the plot as
/// `plot_name` and their `manifest.json`) and prints the markdown.
pub fn write_experiment(
    kind: &str,
    dir: &std::path::Path,
    force: bool,
    md: &str,
    mut json: Vec<u8>,
    plot_name: &str,
    svg: String,
) -> Result<(), Error> {
    json.push(b'\n');
    let files = experiment_files(kind, md, json, plot_name, svg);
    artuga::output::write_all(dir, &files, force)?;
    println!("{md}");
    println!(
        "wrote results.md, results.json, {plot_name} and manifest.json to {}",
        dir.display()
    );
    Ok(())
}

//! `artuga envelope DESIGN`: will this marker work on my drone? Detection, id and position
//! error versus altitude per sensor and fused, under day, dark and glare, from the simulation
//! ([`artuga::simulation::experiment::envelope`]), for a kit, a printed marker, a calibration
//! board (per camera: detection, points found, board pose error) or the spatial array (per
//! distance: the tracker's pose rate and error, average and joint); `envelope.json`,
//! `envelope.svg`, `results.md` and `manifest.json` in the output folder.

use super::Failure;
use super::inputs::{progress_bar, read_camera, read_text, show_progress};
use artuga::designs::artuga::ArtugaParams;
use artuga::designs::template::{self as config, DesignKind};
use artuga::error::Error;
use artuga::simulation::budget::ErrorBudget;
use artuga::simulation::experiment::envelope::board::BoardDesign;
use artuga::simulation::experiment::envelope::{self as env, EnvelopeConfig, EnvelopeDesign};
use artuga::simulation::experiment::triops::{Lighting, Rig};
use clap::Args;
use std::path::{Path, PathBuf};

/// What `envelope` simulates, for the errors that refuse the rest.
const SUPPORTED: &str = "an ArTuga kit (artuga make artuga, or the default kit's manifest), a printed marker (artuga make marker), a calibration board (artuga make board) or the spatial array (artuga make array)";

/// `artuga envelope DESIGN …`.
#[derive(Debug, Args)]
pub struct EnvelopeArgs {
    /// The design: a manifest.json written by `artuga make` (its ArTuga kit when it holds one,
    /// else its first design; --kind picks), a template (TOML or JSON, `design = "artuga"`,
    /// `"marker"`, `"board"` or `"array"`), or `default` (the paper's kit: 4x4_50 id 0, 220 mm;
    /// with --kind, the default kit's marker, board or array).
    pub design: String,
    /// Which design of the manifest (or of `default`): artuga, marker, board or array.
    #[arg(long)]
    pub kind: Option<String>,
    /// Sensors, comma-separated: visual, thermal, lidar [default: all three for a kit; visual
    /// for a printed marker and the array; visual and thermal for a heated board (a board has
    /// no LiDAR envelope)].
    #[arg(long, value_delimiter = ',')]
    pub sensors: Option<Vec<String>>,
    /// A camera file (OpenCV or ROS YAML) in place of a preset, as SENSOR=FILE (visual=cam.yaml,
    /// thermal=th.yaml); repeat for both. The rig's extrinsics stay TriOPS's. The array's
    /// preset is the array paper's camera (752x480 px, 64 deg), as `experiment array`.
    #[arg(long, value_name = "SENSOR=FILE")]
    pub camera: Vec<String>,
    /// The LiDAR model in place of TriOPS's OS1-64, from `render lidar`'s catalogue: os0-32,
    /// os0-64, os0-128, os1-32, os1-64, os1-128, os2-32, os2-64, os2-128, vlp-16, vlp-32c,
    /// hdl-32e, pandar-xt32, pandar-qt64, avia, mid-360; mounted where TriOPS's is (a kit's
    /// envelope only: the other designs have no LiDAR envelope).
    #[arg(long, value_name = "NAME")]
    pub lidar: Option<String>,
    /// Measurements per rotation of an Ouster --lidar (512, 1024, 2048) [default: 1024]; the
    /// other models have one mode.
    #[arg(long, value_name = "N")]
    pub lidar_columns: Option<usize>,
    /// Altitudes of the rig above the ground (m; for the array, the camera's distance from
    /// it): FROM:TO:STEP, or one altitude [default: 0.5:12:0.5; the array 0.5:4:0.5].
    #[arg(long)]
    pub altitudes: Option<String>,
    /// Lightings, comma-separated: day, dark, glare [default: all three].
    #[arg(long, value_delimiter = ',')]
    pub lighting: Option<Vec<String>>,
    /// Samples per altitude and lighting (random position within 15 % of the altitude of the
    /// nadir, random yaw).
    #[arg(long, default_value_t = 20)]
    pub samples: usize,
    /// Seed of positions and noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads [default: every core]; the results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also recommend a marker size for this altitude (m): the smallest tried at which every
    /// chosen sensor detects in >= 99 % of the samples (a kit or a printed marker; refused for
    /// a board or the array, whose scale is not searched).
    #[arg(long, value_name = "A")]
    pub for_altitude: Option<f64>,
    /// The simulation's error budget: on (every term, at its sources' magnitudes; also
    /// `all`), off (an exact rig; also `none`), or a comma-separated list of intrinsics,
    /// extrinsics, reference, motion, thermal, outdoors, lidar.
    #[arg(long, default_value = "on")]
    pub budget: String,
    /// Output folder [default: out/envelope].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into a folder whatever it holds (without it, only an earlier envelope there,
    /// known from its manifest.json, is replaced).
    #[arg(long)]
    pub force: bool,
}

/// Reads `--altitudes`: FROM:TO:STEP (inclusive) or one altitude, each 0.1..=100 m.
pub fn altitudes(text: &str) -> Result<Vec<f64>, Error> {
    let bad = || {
        Error::invalid(
            "altitudes",
            format!(
                "'{text}'; allowed: FROM:TO:STEP in metres with 0.1 <= FROM <= TO <= 100 and STEP > 0, at most 1000 altitudes (e.g. 0.5:12:0.5), or one altitude"
            ),
        )
    };
    let parts: Vec<f64> = text
        .split(':')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    let in_range = |a: f64| a.is_finite() && (0.1..=100.0).contains(&a);
    match parts.as_slice() {
        [a] if in_range(*a) => Ok(vec![*a]),
        [from, to, step] if in_range(*from) && in_range(*to) && from <= to && *step > 0.0 => {
            let n = ((to - from) / step + 1e-9).floor();
            if !(n.is_finite() && n < 1000.0) {
                return Err(bad());
            }
            Ok((0..=n as usize)
                .map(|i| ((from + i as f64 * step) * 1e6).round() / 1e6)
                .collect())
        }
        _ => Err(bad()),
    }
}

/// Reads `--sensors` into (visual, thermal, LiDAR).
pub fn sensors(names: &[String]) -> Result<[bool; 3], Error> {
    let mut on = [false; 3];
    for name in names {
        match name.trim() {
            "visual" => on[0] = true,
            "thermal" => on[1] = true,
            "lidar" => on[2] = true,
            other => {
                return Err(Error::invalid(
                    "sensors",
                    format!("'{other}'; allowed: visual, thermal, lidar"),
                ));
            }
        }
    }
    if !on.iter().any(|s| *s) {
        return Err(Error::invalid(
            "sensors",
            "none given; allowed: visual, thermal, lidar",
        ));
    }
    Ok(on)
}

fn lightings(names: &[String]) -> Result<Vec<Lighting>, Error> {
    let mut out = Vec::new();
    for name in names {
        let l = match name.trim() {
            "day" => Lighting::Day,
            "dark" => Lighting::Dark,
            "glare" => Lighting::SunGlare,
            other => {
                return Err(Error::invalid(
                    "lighting",
                    format!("'{other}'; allowed: day, dark, glare"),
                ));
            }
        };
        if !out.contains(&l) {
            out.push(l);
        }
    }
    Ok(out)
}

/// The design of `DESIGN` (and `--kind`).
pub fn design(text_or_path: &str, kind: Option<&str>) -> Result<EnvelopeDesign, Error> {
    if text_or_path == "default" {
        return match kind {
            Some("marker") => Ok(EnvelopeDesign::Printed(ArtugaParams::default())),
            Some("board") => Ok(EnvelopeDesign::Board(Box::new(BoardDesign::circles(
                artuga::designs::board::make::BoardParams::default().board()?,
            )))),
            Some("array") => Ok(EnvelopeDesign::Array(Box::default())),
            Some("artuga") | None => Ok(EnvelopeDesign::Kit(ArtugaParams::default())),
            Some(other) => Err(Error::invalid(
                "kind",
                format!("'{other}'; allowed: artuga, marker, board, array"),
            )),
        };
    }
    let path = Path::new(text_or_path);
    let text = read_text(path)?;
    let name = path.display().to_string();
    let value: Option<serde_json::Value> = serde_json::from_str(&text).ok();
    if value.as_ref().is_some_and(|v| v.get("designs").is_some()) {
        use artuga::designs::manifest::{ManifestDesign, read};
        let held: Vec<String> = value
            .as_ref()
            .and_then(|v| v["designs"].as_array().cloned())
            .unwrap_or_default()
            .iter()
            .filter_map(|d| d["kind"].as_str().map(String::from))
            .collect();
        let pick = kind.or_else(|| held.iter().any(|k| k == "artuga").then_some("artuga"));
        return match read(&name, &text, pick)? {
            ManifestDesign::Artuga(p) => Ok(EnvelopeDesign::Kit(p)),
            ManifestDesign::Marker(p) => Ok(EnvelopeDesign::Printed(p)),
            ManifestDesign::Board(b) => {
                Ok(EnvelopeDesign::Board(Box::new(BoardDesign::circles(b))))
            }
            // A grid board's kit was made when its manifest holds the kit's numbers.
            ManifestDesign::GridBoard(p) => Ok(EnvelopeDesign::Board(Box::new(
                BoardDesign::of_params(&p, p.bed.is_some())?,
            ))),
            ManifestDesign::Array(spec) => Ok(EnvelopeDesign::Array(Box::new(spec))),
        };
    }
    if let Some(kind) = kind {
        return Err(Error::invalid(
            "kind",
            format!("'{kind}' picks a design of a manifest.json; {name} is a template"),
        ));
    }
    match config::design_of(&name, &text)? {
        DesignKind::Artuga => Ok(EnvelopeDesign::Kit(config::parse(&name, &text)?)),
        DesignKind::Kit => Ok(EnvelopeDesign::Kit(ArtugaParams::default())),
        DesignKind::Marker => {
            let m: artuga::designs::marker::MarkerParams = config::parse(&name, &text)?;
            Ok(EnvelopeDesign::Printed(ArtugaParams {
                dict: m.dict,
                id: m.id,
                size: m.size,
                border: m.border,
                quiet_zone: m.quiet_zone,
                ..ArtugaParams::default()
            }))
        }
        DesignKind::Board => {
            let p: artuga::designs::board::make::BoardParams = config::parse(&name, &text)?;
            // Its kit is made with the cutting files (dxf) or the models (stl).
            let heated = p
                .format
                .resolve(&artuga::designs::board::make::BOARD_FORMATS)
                .map_err(|e| Error::invalid("format", e.to_string()))?
                .iter()
                .any(|f| f == "dxf" || f == "stl");
            Ok(EnvelopeDesign::Board(Box::new(BoardDesign::of_params(
                &p, heated,
            )?)))
        }
        DesignKind::Array => Ok(EnvelopeDesign::Array(Box::new(config::parse(
            &name, &text,
        )?))),
        DesignKind::Sheet => Err(unsupported(&name, "a sheet of markers")),
    }
}

fn unsupported(name: &str, what: &str) -> Error {
    Error::invalid(
        "design",
        format!(
            "{name} is {what}, which envelope does not simulate (not one object a sensor sees; run it on one of its markers); allowed: {SUPPORTED}"
        ),
    )
}

/// The rig: TriOPS with the cameras of `--camera` and the LiDAR of `--lidar` in place of its
/// presets.
fn rig(cameras: &[String], lidar: Option<&str>, columns: Option<usize>) -> Result<Rig, Error> {
    let mut rig = Rig::triops();
    let chosen = artuga::model::lidar_sensors::chosen(lidar, columns, ("lidar", "lidar-columns"))
        .map_err(|(field, why)| Error::invalid(field, why))?;
    if let Some(model) = chosen {
        rig.lidar = model;
    }
    for c in cameras {
        let Some((sensor, file)) = c.split_once('=') else {
            return Err(Error::invalid(
                "camera",
                format!(
                    "'{c}'; allowed: SENSOR=FILE with SENSOR visual or thermal (e.g. visual=cam.yaml)"
                ),
            ));
        };
        match sensor.trim() {
            "visual" => rig.visual = read_camera("camera", Path::new(file))?,
            "thermal" => rig.thermal = read_camera("camera", Path::new(file))?,
            other => {
                return Err(Error::invalid(
                    "camera",
                    format!(
                        "'{other}={file}'; allowed sensors: visual, thermal (the LiDAR is a model: --lidar NAME)"
                    ),
                ));
            }
        }
    }
    Ok(rig)
}

/// The library configuration of the flags.
pub fn config(args: &EnvelopeArgs) -> Result<EnvelopeConfig, Error> {
    let design = design(&args.design, args.kind.as_deref())?;
    let array = matches!(design, EnvelopeDesign::Array(_));
    let sensors = match (&args.sensors, &design) {
        (Some(names), _) => sensors(names)?,
        (None, EnvelopeDesign::Printed(_) | EnvelopeDesign::Array(_)) => [true, false, false],
        (None, EnvelopeDesign::Board(b)) => [true, b.heated(), false],
        (None, EnvelopeDesign::Kit(_)) => [true; 3],
    };
    if let Some(name) = &args.lidar
        && !sensors[2]
    {
        return Err(Error::invalid(
            "lidar",
            format!(
                "'{name}' given, but the LiDAR is not among the sensors; allowed: --lidar with a kit and the LiDAR in --sensors (the default for a kit)"
            ),
        ));
    }
    let lighting = match &args.lighting {
        Some(names) => names.clone(),
        None => ["day", "dark", "glare"].map(String::from).to_vec(),
    };
    let altitudes_text = match &args.altitudes {
        Some(a) => a.as_str(),
        None if array => "0.5:4:0.5",
        None => "0.5:12:0.5",
    };
    // `on` and `off` are kept as the words for every term and none.
    let budget = match args.budget.as_str() {
        "on" => ErrorBudget::default(),
        "off" => ErrorBudget::none(),
        other => ErrorBudget::parse(other)?,
    }
    .seeded(args.seed);
    let mut rig = rig(&args.camera, args.lidar.as_deref(), args.lidar_columns)?;
    // The array is seen by the array paper's camera unless a visual camera file is given.
    if array
        && !args
            .camera
            .iter()
            .any(|c| c.trim_start().starts_with("visual="))
    {
        rig.visual = artuga::simulation::experiment::array::ArrayExperiment::default().camera;
    }
    Ok(EnvelopeConfig {
        design,
        rig,
        sensors,
        altitudes_m: altitudes(altitudes_text)?,
        lightings: lightings(&lighting)?,
        samples: args.samples,
        seed: args.seed,
        threads: args.threads.unwrap_or(0),
        for_altitude_m: args.for_altitude,
        budget,
    })
}

/// The envelope's files: `envelope.json`, `envelope.svg`, `results.md` and a `manifest.json`
/// listing them (kind `envelope`), so that a rerun into the same folder replaces them.
fn files(md: &str, json: Vec<u8>, svg: String) -> Vec<artuga::output::OutputFile> {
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
        file("envelope.json", json, Format::Json),
        file("envelope.svg", svg.into_bytes(), Format::Svg),
        file("results.md", md.as_bytes().to_vec(), Format::Txt),
    ];
    let manifest = serde_json::json!({
        "designs": [{ "kind": "envelope", "folder": "." }],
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

/// A progress bar callable from the worker threads.
pub fn progress(what: &str) -> impl Fn(usize, usize) + Sync {
    let bar = progress_bar(what, "samples");
    move |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        show_progress(&bar);
        if done >= total {
            bar.finish_and_clear();
        }
    }
}

/// `artuga envelope`.
pub fn run(args: EnvelopeArgs) -> Result<(), Failure> {
    let config = config(&args)?;
    let dir = args.out.clone().unwrap_or_else(|| "out/envelope".into());
    artuga::output::check_writable(&dir, &files("", Vec::new(), String::new()), args.force)
        .map_err(Error::from)?;
    let result = env::envelope(&config, &progress("envelope"))?;
    let md = env::markdown(&result);
    let mut json = serde_json::to_vec_pretty(&result).expect("JSON");
    json.push(b'\n');
    let svg = artuga::output::export::svg::to_svg(&env::plot(&result));
    artuga::output::write_all(&dir, &files(&md, json, svg), args.force).map_err(Error::from)?;
    println!("{md}");
    println!(
        "wrote envelope.json, envelope.svg, results.md and manifest.json to {}",
        dir.display()
    );
    Ok(())
}

//! The `artuga` binary: flags → library parameters → files and an exit code.

mod board_commands;
mod cli;
mod sensor_commands;

use artuga::designs::template::{self as config, DesignKind};
use artuga::designs::{self as make, Made};
use artuga::error::Error;
use clap::Parser;
use cli::{Cli, Command, DetectArgs, DictCommand, MakeArgs, MakeDesign, RenderArgs};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    // A closed pipe (`artuga detect … --json | head`) ends the program quietly, as for other
    // command-line tools, instead of a panic in `println!`: restore SIGPIPE's default action,
    // which Rust's runtime sets to "ignore".
    #[cfg(unix)]
    // SAFETY: called first, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
                || matches!(
                    e.kind(),
                    ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
                )
            {
                let _ = e.print();
                return if e.use_stderr() {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            // One line: clap's first line names the flag and the problem.
            let text = e.to_string();
            eprintln!("{}", text.lines().next().unwrap_or("error: bad arguments"));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Make(args) => run_make(*args),
        Command::Dict { command } => run_dict(command),
        Command::Detect(args) => run_detect(args),
        Command::DetectBoard(args) => board_commands::detect_board(args),
        Command::Calibrate(args) => board_commands::calibrate(args),
        Command::Track(args) => board_commands::track(args),
        Command::Lidar {
            command: cli::LidarCommand::Detect(args),
        } => run_lidar_detect(args),
        Command::Fuse(args) => board_commands::fuse(args),
        Command::Experiment { command } => board_commands::experiment(command),
        Command::CalibrateExtrinsic(args) => board_commands::calibrate_extrinsic(args),
        Command::Render(args) => run_render(*args),
    }
}

/// Reads the template, if any, checking that it describes `expected` (when given).
fn template(
    args: &MakeArgs,
    expected: Option<DesignKind>,
) -> Result<Option<(String, String, DesignKind)>, Error> {
    let Some(path) = &args.config else {
        return Ok(None);
    };
    let text = config::read(path)?;
    let kind = config::design_of(path, &text)?;
    if let Some(expected) = expected
        && expected != kind
    {
        return Err(Error::invalid(
            "config",
            format!(
                "{path} describes a {kind:?} design (key 'design'); use it with the matching make command or plain 'artuga make --config'"
            ),
        ));
    }
    Ok(Some((path.clone(), text, kind)))
}

fn marker_params(
    args: &MakeArgs,
    flags: Option<&cli::MarkerArgs>,
) -> Result<make::marker::MarkerParams, Error> {
    let mut p = match template(args, Some(DesignKind::Marker))? {
        Some((path, text, _)) => config::parse(&path, &text)?,
        None => make::marker::MarkerParams::default(),
    };
    if let Some(f) = flags {
        overlay(&mut p.id, &f.id);
        overlay_print(&mut p, &f.print);
    }
    Ok(p)
}

fn artuga_params(
    args: &MakeArgs,
    flags: Option<&cli::ArtugaArgs>,
) -> Result<artuga::designs::artuga::ArtugaParams, Error> {
    let mut p = match template(args, Some(DesignKind::Artuga))? {
        Some((path, text, _)) => config::parse(&path, &text)?,
        None => artuga::designs::artuga::ArtugaParams::default(),
    };
    if let Some(f) = flags {
        overlay(&mut p.id, &f.id);
        overlay_print(&mut p, &f.print);
        for (value, flag) in [
            (&mut p.kerf_cork, &f.kerf_cork),
            (&mut p.kerf_aluminium, &f.kerf_aluminium),
        ] {
            if flag.is_some() {
                *value = flag.clone();
            }
        }
        overlay(&mut p.fit, &f.fit);
        overlay(&mut p.tape_inset, &f.tape_inset);
        overlay(&mut p.cork_thickness, &f.cork_thickness);
        overlay(&mut p.aluminium_thickness, &f.aluminium_thickness);
        overlay(&mut p.tape_thickness, &f.tape_thickness);
        overlay(&mut p.tape_roll_width, &f.tape_roll_width);
        overlay(&mut p.bed, &f.bed);
        overlay(&mut p.bed_temperature, &f.bed_temperature);
        overlay(&mut p.ambient_temperature, &f.ambient_temperature);
        overlay(&mut p.camera_netd, &f.camera_netd);
        overlay(&mut p.sheet, &f.sheet);
        overlay(&mut p.min_feature, &f.min_feature);
        p.strict |= f.strict;
    }
    Ok(p)
}

fn board_params(
    args: &MakeArgs,
    flags: Option<&cli::BoardArgs>,
) -> Result<make::board::make::BoardParams, Error> {
    let mut p = match template(args, Some(DesignKind::Board))? {
        Some((path, text, _)) => config::parse(&path, &text)?,
        None => make::board::make::BoardParams::default(),
    };
    if let Some(f) = flags {
        overlay(&mut p.cols, &f.cols);
        overlay(&mut p.rows, &f.rows);
        overlay(&mut p.spacing, &f.spacing);
        overlay(&mut p.diameter, &f.diameter);
        overlay(&mut p.margin, &f.margin);
        p.allow_even_rows |= f.allow_even_rows;
        if let Some(format) = &f.format {
            p.format = artuga::output::artifact::FormatList::Text(format.clone());
        }
        overlay(&mut p.page, &f.page);
        overlay(&mut p.dpi, &f.dpi);
        for (value, flag) in [
            (&mut p.kerf_cork, &f.kerf_cork),
            (&mut p.kerf_aluminium, &f.kerf_aluminium),
        ] {
            if flag.is_some() {
                *value = flag.clone();
            }
        }
        overlay(&mut p.fit, &f.fit);
        overlay(&mut p.cork_thickness, &f.cork_thickness);
        overlay(&mut p.aluminium_thickness, &f.aluminium_thickness);
        overlay(&mut p.bed, &f.bed);
        overlay(&mut p.bed_temperature, &f.bed_temperature);
        overlay(&mut p.sheet, &f.sheet);
        overlay(&mut p.min_feature, &f.min_feature);
        p.strict |= f.strict;
    }
    Ok(p)
}

fn sheet_params(
    args: &MakeArgs,
    flags: Option<&cli::SheetArgs>,
) -> Result<make::sheet::SheetParams, Error> {
    let mut p = match template(args, Some(DesignKind::Sheet))? {
        Some((path, text, _)) => config::parse(&path, &text)?,
        None => make::sheet::SheetParams::default(),
    };
    if let Some(f) = flags {
        overlay(&mut p.ids, &f.ids);
        overlay_print(&mut p, &f.print);
    }
    Ok(p)
}

/// Lays the flags given on the command line over a design's parameters.
fn overlay_print(design: &mut impl make::PrintDesign, flags: &cli::PrintArgs) {
    let fields = design.print_fields();
    overlay(fields.dict, &flags.dict);
    overlay(fields.size, &flags.size);
    overlay(fields.border, &flags.border);
    overlay(fields.quiet_zone, &flags.quiet_zone);
    overlay(fields.page, &flags.page);
    overlay(fields.dpi, &flags.dpi);
    if let Some(format) = &flags.format {
        *fields.format = artuga::output::artifact::FormatList::Text(format.clone());
    }
}

fn overlay<T: Clone>(value: &mut T, flag: &Option<T>) {
    if let Some(v) = flag {
        *value = v.clone();
    }
}

fn run_make(args: MakeArgs) -> Result<(), Error> {
    let kind = match &args.design {
        Some(MakeDesign::Marker(_)) => Some(DesignKind::Marker),
        Some(MakeDesign::Sheet(_)) => Some(DesignKind::Sheet),
        Some(MakeDesign::Artuga(_)) => Some(DesignKind::Artuga),
        Some(MakeDesign::Board(_)) => Some(DesignKind::Board),
        Some(MakeDesign::Array(_)) => Some(DesignKind::Array),
        None => template(&args, None)?.map(|t| t.2),
    };
    let (made, default_dir): (Made, PathBuf) = match kind {
        Some(DesignKind::Marker) => {
            let flags = match &args.design {
                Some(MakeDesign::Marker(f)) => Some(f),
                _ => None,
            };
            let p = marker_params(&args, flags)?;
            let made = make::marker::make(&p)?;
            let dir = PathBuf::from("out").join(format!("marker-{}-{}", dict_label(&made), p.id));
            (made, dir)
        }
        Some(DesignKind::Sheet) => {
            let flags = match &args.design {
                Some(MakeDesign::Sheet(f)) => Some(f),
                _ => None,
            };
            let p = sheet_params(&args, flags)?;
            let made = make::sheet::make(&p)?;
            let dir = PathBuf::from("out").join(format!("sheet-{}", dict_label(&made)));
            (made, dir)
        }
        Some(DesignKind::Artuga) => {
            let flags = match &args.design {
                Some(MakeDesign::Artuga(f)) => Some(f.as_ref()),
                _ => None,
            };
            let p = artuga_params(&args, flags)?;
            let made = make::artuga::make::make(&p)?;
            let dir = PathBuf::from("out").join(format!("artuga-{}-{}", dict_label(&made), p.id));
            (made, dir)
        }
        Some(DesignKind::Board) => {
            let flags = match &args.design {
                Some(MakeDesign::Board(f)) => Some(f.as_ref()),
                _ => None,
            };
            let p = board_params(&args, flags)?;
            let made = make::board::make::make(&p)?;
            let dir = PathBuf::from("out").join(format!("board-{}x{}", p.cols, p.rows));
            (made, dir)
        }
        Some(DesignKind::Array) => {
            let mut spec: artuga::designs::array::ArraySpec =
                match template(&args, Some(DesignKind::Array))? {
                    Some((path, text, _)) => config::parse(&path, &text)?,
                    None => artuga::designs::array::ArraySpec::default(),
                };
            if let Some(MakeDesign::Array(f)) = &args.design {
                overlay(&mut spec.footprint, &f.footprint);
                overlay(&mut spec.height, &f.height);
                overlay(&mut spec.dict, &f.dict);
                overlay(&mut spec.max_entrance, &f.max_entrance);
                if let Some(format) = &f.format {
                    spec.format = artuga::output::artifact::FormatList::Text(format.clone());
                }
            }
            (
                make::array::make::make(&spec)?,
                PathBuf::from("out").join("array"),
            )
        }
        Some(DesignKind::Kit) | None => (make::default_kit::make()?, PathBuf::from("out")),
    };
    let made = made.with_manifest();
    let dir = args.out.clone().unwrap_or(default_dir);
    artuga::output::write_all(&dir, &made.files, args.force)?;
    for line in make::artuga::make::summary(&made) {
        eprintln!("{line}");
    }
    println!("wrote {} files to {}", made.files.len(), dir.display());
    for f in &made.files {
        println!("  {}", Path::new(&f.path).display());
    }
    Ok(())
}

/// The dictionary name recorded in a design entry, for default folder names.
fn dict_label(made: &Made) -> String {
    made.designs
        .first()
        .and_then(|d| d["parameters"]["dictionary"].as_str())
        .unwrap_or("custom")
        .to_string()
}

fn run_dict(command: DictCommand) -> Result<(), Error> {
    use artuga::model::dictionary;
    match command {
        DictCommand::List { json } => {
            let all = dictionary::builtin_all();
            if json {
                let rows: Vec<_> = all
                    .iter()
                    .map(|d| {
                        serde_json::json!({"name": d.name(), "bits": d.bits(), "codes": d.len(),
                            "min_distance": d.min_distance(), "correctable_bits": d.correctable_bits()})
                    })
                    .collect();
                println!("{}", serde_json::to_string_pretty(&rows).expect("JSON"));
            } else {
                println!(
                    "{:<18} {:>4} {:>6} {:>13} {:>12}",
                    "name", "bits", "codes", "min_distance", "correctable"
                );
                for d in all {
                    println!(
                        "{:<18} {:>4} {:>6} {:>13} {:>12}",
                        d.name(),
                        d.bits(),
                        d.len(),
                        d.min_distance(),
                        d.correctable_bits()
                    );
                }
            }
        }
        DictCommand::Show { dict, id, json } => {
            let d = artuga::model::dictionary::resolve(&dict)?;
            let bits = d.bits();
            match id {
                Some(id) => {
                    let code = d.code(id).ok_or_else(|| {
                        Error::invalid(
                            "id",
                            format!(
                                "{id} is not in dictionary {}; allowed 0..={}",
                                d.name(),
                                d.len() - 1
                            ),
                        )
                    })?;
                    let rows: Vec<String> = (0..bits)
                        .map(|r| {
                            (0..bits)
                                .map(|c| if code.cell(bits, r, c) { '1' } else { '0' })
                                .collect()
                        })
                        .collect();
                    if json {
                        let v = serde_json::json!({"dictionary": d.name(), "id": id, "bits": bits, "rows": rows});
                        println!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
                    } else {
                        println!(
                            "{} id {}: {}x{} bits, row-major from the top-left, 1 = white (border not shown)",
                            d.name(),
                            id,
                            bits,
                            bits
                        );
                        for row in rows {
                            let spaced: Vec<String> = row.chars().map(String::from).collect();
                            println!("{}", spaced.join(" "));
                        }
                    }
                }
                None => {
                    let codes: Vec<String> =
                        d.codes().iter().map(|c| c.to_bit_string(bits)).collect();
                    if json {
                        let v = serde_json::json!({"name": d.name(), "bits": bits, "min_distance": d.min_distance(), "codes": codes});
                        println!("{}", serde_json::to_string(&v).expect("JSON"));
                    } else {
                        println!(
                            "# {}: {} codes of {}x{} bits, minimum distance {}",
                            d.name(),
                            d.len(),
                            bits,
                            bits,
                            d.min_distance()
                        );
                        for (i, c) in codes.iter().enumerate() {
                            println!("{i:>5} {c}");
                        }
                    }
                }
            }
        }
        DictCommand::Generate {
            bits,
            count,
            seed,
            out,
            name,
            force,
        } => {
            if out.exists() && !force {
                return Err(Error::invalid(
                    "out",
                    format!(
                        "{} already exists; pass --force to overwrite",
                        out.display()
                    ),
                ));
            }
            let name = name.unwrap_or_else(|| {
                out.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "generated".into())
            });
            let config = dictionary::generate::GenerateConfig::new(&name, bits, count, seed);
            let d = dictionary::generate::generate(&config)?;
            let source = format!(
                "artuga {} dict generate --bits {bits} --count {count} --seed {seed}",
                env!("CARGO_PKG_VERSION")
            );
            artuga::output::write_atomic(
                &out,
                dictionary::format::write_text(&d, &source).as_bytes(),
            )?;
            println!(
                "generated {} codes of {}x{} bits with minimum distance {} (rotations included) -> {}",
                d.len(),
                bits,
                bits,
                d.min_distance(),
                out.display()
            );
        }
    }
    Ok(())
}

/// Reads `--length`: metres as a bare number, or a length with a unit.
pub(crate) fn length_m(text: &str) -> Result<f64, Error> {
    let bare: Result<f64, _> = text.trim().parse();
    let metres = match bare {
        Ok(v) => v,
        Err(_) => artuga::model::units::parse_length_mm("length", text)? / 1000.0,
    };
    if !(metres.is_finite() && metres > 0.0) {
        return Err(Error::invalid(
            "length",
            format!(
                "'{text}' must be a positive length (metres, e.g. 0.22, or with a unit, e.g. 22cm)"
            ),
        ));
    }
    Ok(metres)
}

fn run_detect(args: DetectArgs) -> Result<(), Error> {
    use artuga::sensing::detect::{DetectorConfig, detect, report};
    use std::io::IsTerminal;
    let dictionary = artuga::model::dictionary::resolve(&args.dict)?;
    let side_m = args.length.as_deref().map(length_m).transpose()?;
    let camera_text = match &args.camera {
        Some(path) => Some((
            path.display().to_string(),
            std::fs::read_to_string(path).map_err(|source| Error::Read {
                path: path.display().to_string(),
                source,
            })?,
        )),
        None => None,
    };
    if camera_text.is_some() != side_m.is_some() {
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
    let progress = args.images.len() > 1 && std::io::stderr().is_terminal();
    let mut reports = Vec::new();
    let mut failures = 0;
    for (n, path) in args.images.iter().enumerate() {
        if progress {
            eprint!("\r[{}/{}] {}", n + 1, args.images.len(), path.display());
        }
        let (gray, counts) = match read_thermal(path, &thermal) {
            Ok(g) => g,
            // One image: its own error is the one line (no summary after it).
            Err(e) if args.images.len() == 1 => return Err(e.into()),
            Err(e) => {
                eprintln!("error: {e}");
                failures += 1;
                reports.push(serde_json::json!({"image": path.display().to_string(), "error": e.to_string()}));
                continue;
            }
        };
        let camera = match &camera_text {
            Some((name, text)) => match artuga::model::camera::Camera::parse_yaml_for_image(
                name,
                text,
                gray.width,
                gray.height,
            ) {
                Ok(c) => Some(c),
                Err(e) => return Err(Error::invalid("camera", e.to_string())),
            },
            None => None,
        };
        let start = std::time::Instant::now();
        let found = detect(&gray, &dictionary, &config);
        let temperatures: Vec<_> = found
            .iter()
            .map(|d| match (&counts, &thermal) {
                (Some(c), ThermalInput::Radiometric(scale)) => {
                    artuga::sensing::detect::radiometric::marker_temperatures(
                        c,
                        scale,
                        d,
                        &dictionary,
                        config.decode.border_cells,
                    )
                }
                _ => None,
            })
            .collect();
        let with_pose: Vec<_> = found
            .into_iter()
            .map(|d| {
                let pose = match (&camera, side_m) {
                    (Some(c), Some(s)) => artuga::sensing::pose::estimate_square(c, &d.corners, s),
                    _ => None,
                };
                (d, pose)
            })
            .collect();
        let time_ms = start.elapsed().as_secs_f64() * 1e3;
        if let Some(dir) = &args.draw {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "image".into());
            let png = report::draw(&gray, &with_pose, camera.as_ref(), side_m.unwrap_or(0.0));
            artuga::output::write_atomic(&dir.join(format!("{stem}.detections.png")), &png)?;
        }
        if !args.json {
            println!(
                "{}: {} marker(s) in {:.1} ms",
                path.display(),
                with_pose.len(),
                time_ms
            );
            for ((d, pose), t) in with_pose.iter().zip(&temperatures) {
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
                if let Some(p) = pose {
                    let t = p.best.camera_from_marker.tvec();
                    print!(
                        " tvec ({:.4}, {:.4}, {:.4}) m, error {:.2} px",
                        t.x, t.y, t.z, p.best.reprojection_error_px
                    );
                }
                if let Some(t) = t {
                    print!(
                        " hot {:.2} °C cold {:.2} °C contrast {:.2} K",
                        t.hot_c, t.cold_c, t.contrast_k
                    );
                }
                println!();
            }
        }
        reports.push(serde_json::json!({
            "image": path.display().to_string(),
            "width": gray.width,
            "height": gray.height,
            "time_ms": time_ms,
            "detections": with_pose.iter().zip(&temperatures).map(|((d, p), t)| {
                let mut v = report::detection_json(d, p.as_ref());
                if let Some(t) = t {
                    v["temperatures"] = serde_json::to_value(t).expect("JSON");
                }
                v
            }).collect::<Vec<_>>(),
        }));
    }
    if progress {
        eprintln!();
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports).expect("JSON"));
    }
    if failures == args.images.len() {
        return Err(Error::invalid(
            "images",
            format!("none of the {} image(s) could be read", failures),
        ));
    }
    Ok(())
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

fn run_lidar_detect(args: cli::LidarDetectArgs) -> Result<(), Error> {
    use artuga::sensing::lidar::{LidarConfig, LidarDetector};
    use std::io::IsTerminal;
    let dictionary = artuga::model::dictionary::resolve(&args.dict)?;
    let config = LidarConfig {
        side_m: length_m(&args.length)?,
        min_intensity: args.min_intensity,
        seed: args.seed,
        ..LidarConfig::default()
    };
    let detector = LidarDetector::new(&dictionary, config)?;
    let progress = args.clouds.len() > 1 && std::io::stderr().is_terminal();
    let mut reports = Vec::new();
    let mut failures = 0;
    for (n, path) in args.clouds.iter().enumerate() {
        if progress {
            eprint!("\r[{}/{}] {}", n + 1, args.clouds.len(), path.display());
        }
        let name = path.display().to_string();
        let result = artuga::formats::cloud::read(path)
            .map_err(Error::from)
            .and_then(|cloud| {
                let start = std::time::Instant::now();
                let found = detector.detect(&cloud).map_err(|e| Error::Invalid {
                    field: name.clone(),
                    message: e.to_string(),
                })?;
                Ok((cloud, found, start.elapsed().as_secs_f64() * 1e3))
            });
        let (cloud, found, time_ms) = match result {
            Ok(r) => r,
            Err(e) if args.clouds.len() == 1 => return Err(e),
            Err(e) => {
                eprintln!("error: {e}");
                failures += 1;
                reports.push(serde_json::json!({"cloud": name, "error": e.to_string()}));
                continue;
            }
        };
        let points = cloud.returns().count();
        if !args.json {
            println!(
                "{name}: {} marker(s) among {points} returns in {time_ms:.2} ms",
                found.len()
            );
            for d in &found {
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
            }
        }
        reports.push(serde_json::json!({
            "cloud": name,
            "points": points,
            "time_ms": time_ms,
            "detections": found.iter().map(lidar_detection_json).collect::<Vec<_>>(),
        }));
    }
    if progress {
        eprintln!();
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports).expect("JSON"));
    }
    if failures == args.clouds.len() {
        return Err(Error::invalid(
            "clouds",
            format!("none of the {failures} cloud(s) could be searched"),
        ));
    }
    Ok(())
}

fn lidar_detection_json(d: &artuga::sensing::lidar::LidarDetection) -> serde_json::Value {
    let pose = d.sensor_from_marker.map(|p| {
        let m = p.to_homogeneous();
        (0..4)
            .map(|r| (0..4).map(|c| m[(r, c)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    });
    serde_json::json!({
        "id": d.id,
        "hamming": d.hamming,
        "centre": [d.centre.x, d.centre.y, d.centre.z],
        "normal": [d.normal.x, d.normal.y, d.normal.z],
        "pose": pose,
        "points_on_marker": d.points_on_marker,
        "bright_points": d.bright_points,
        "agreement": d.agreement,
        "centre_extremes": [d.centre_extremes.x, d.centre_extremes.y, d.centre_extremes.z],
    })
}

/// The design a render shows, from a manifest: whether it is an ArTuga kit, and its
/// parameters. For a kit these include the as-built stack (cork, aluminium and tape
/// thickness, tape inset, fit, bed size and temperature, ambient, camera NETD), which drive the
/// thermal and LiDAR models; for a plain marker only the code and geometry are set.
fn design_from_manifest(
    path: &Path,
) -> Result<(bool, artuga::designs::artuga::ArtugaParams), Error> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: name.clone(),
        source,
    })?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| Error::Config {
        path: name.clone(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    let design = v["designs"]
        .as_array()
        .and_then(|d| {
            d.iter()
                .find(|d| d["kind"] == "marker" || d["kind"] == "artuga")
        })
        .ok_or_else(|| {
            Error::invalid("design", format!("{name} holds no marker or artuga design"))
        })?;
    let p = &design["parameters"];
    let missing =
        |key: &str| Error::invalid("design", format!("{name}: parameters.{key} is missing"));
    let count = |key: &str| {
        p[key]
            .as_u64()
            .map(|v| v as usize)
            .ok_or_else(|| missing(key))
    };
    let number = |key: &str| p[key].as_f64().ok_or_else(|| missing(key));
    let mm = |key: &str| number(key).map(|v| format!("{v}mm"));
    let dict = p["dictionary"]
        .as_str()
        .ok_or_else(|| missing("dictionary"))?;
    let kit = design["kind"] == "artuga";
    let mut params = artuga::designs::artuga::ArtugaParams {
        dict: dict.to_string(),
        id: count("id")?,
        size: mm("side_mm")?,
        border: count("border_cells")?,
        quiet_zone: count("quiet_zone_cells")?,
        ..Default::default()
    };
    if kit {
        let bed = p["bed_mm"]
            .as_array()
            .and_then(|b| Some((b.first()?.as_f64()?, b.get(1)?.as_f64()?)))
            .ok_or_else(|| missing("bed_mm"))?;
        params.cork_thickness = mm("cork_thickness_mm")?;
        params.aluminium_thickness = mm("aluminium_thickness_mm")?;
        params.tape_thickness = mm("tape_thickness_mm")?;
        params.tape_inset = mm("tape_inset_mm")?;
        params.fit = mm("fit_mm")?;
        params.bed = format!("{}x{}mm", bed.0, bed.1);
        params.bed_temperature = number("bed_temperature_c")?;
        params.ambient_temperature = number("ambient_temperature_c")?;
        params.camera_netd = number("camera_netd_k")?;
    }
    Ok((kit, params))
}

fn run_render(args: RenderArgs) -> Result<(), Error> {
    use artuga::model::camera::{Camera, CameraFromTarget};
    use artuga::model::target::Target;
    use artuga::simulation::render::{
        KitTarget, Renderer, thermal::ThermalScene, visual::VisualScene,
    };
    use nalgebra::UnitQuaternion;
    let (kit, params) = match &args.design {
        Some(path) => design_from_manifest(path)?,
        None => (
            args.kit,
            artuga::designs::artuga::ArtugaParams {
                dict: args.dict.clone().unwrap_or_else(|| "4x4_50".into()),
                id: args.id.unwrap_or(0),
                size: args.size.clone().unwrap_or_else(|| "220mm".into()),
                ..Default::default()
            },
        ),
    };
    let modality = args.which.clone().unwrap_or_else(|| args.modality.clone());
    let thermal = match modality.as_str() {
        "visual" => false,
        "thermal" => true,
        "lidar" => return sensor_commands::render_lidar(&args, kit, &params),
        other => {
            return Err(Error::invalid(
                "modality",
                format!("'{other}' is not a modality; allowed: visual, thermal, lidar"),
            ));
        }
    };
    let camera = match &args.camera {
        Some(path) => {
            let name = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
                path: name.clone(),
                source,
            })?;
            Camera::parse_yaml(&name, &text).map_err(|e| Error::invalid("camera", e.to_string()))?
        }
        None if thermal => Camera::thermal_preset(),
        None => Camera::visual_preset(),
    };
    if !(args.distance.is_finite() && args.distance > 0.0) {
        return Err(Error::invalid(
            "distance",
            format!("{} m must be a positive distance in metres", args.distance),
        ));
    }
    let pose = CameraFromTarget::frontal(args.x, args.y, args.distance).rotated_in_target(
        UnitQuaternion::from_euler_angles(
            args.tilt.to_radians(),
            args.yaw.to_radians(),
            args.roll.to_radians(),
        ),
    );
    let renderer = Renderer::new(camera).map_err(|e| Error::invalid("camera", e.to_string()))?;
    let target: Box<dyn Target> = if kit {
        Box::new(KitTarget::new(&artuga::designs::artuga::Kit::new(&params)?))
    } else {
        Box::new(params.marker()?)
    };
    let scene_text = match &args.scene {
        Some(path) => Some((
            path.display().to_string(),
            config::read(&path.display().to_string())?,
        )),
        None => None,
    };
    let (png, truth) = if thermal {
        let mut scene = match (&scene_text, kit) {
            (Some((path, text)), _) => config::parse::<ThermalScene>(path, text)?,
            // The kit's own stack and ambient (from its manifest, or the defaults).
            (None, true) => ThermalScene::for_stack(
                &artuga::designs::artuga::Stack::new(&params)?,
                params.ambient_temperature,
            ),
            (None, false) => ThermalScene::default(),
        };
        if let Some(b) = args.blur {
            scene.blur_sigma_px = b;
        }
        if let Some(n) = args.noise {
            scene.netd_k = n;
        }
        let (image, truth) = renderer
            .thermal(target.as_ref(), &pose, &scene, args.seed)
            .map_err(|e| Error::invalid("scene", e.to_string()))?;
        (image.to_png(), truth)
    } else {
        let mut scene = match &scene_text {
            Some((path, text)) => config::parse::<VisualScene>(path, text)?,
            None => VisualScene::default(),
        };
        overlay(&mut scene.blur_sigma_px, &args.blur);
        overlay(&mut scene.noise_sigma, &args.noise);
        overlay(&mut scene.illumination, &args.illumination);
        overlay(&mut scene.clutter, &args.clutter);
        let (image, truth) = renderer
            .visual(target.as_ref(), &pose, &scene, args.seed)
            .map_err(|e| Error::invalid("scene", e.to_string()))?;
        (image.to_png(), truth)
    };
    let truth_path = args.out.with_extension("truth.json");
    let mut truth_json = serde_json::to_vec_pretty(&truth.to_json()).expect("JSON");
    truth_json.push(b'\n');
    artuga::output::write_atomic(&args.out, &png)?;
    artuga::output::write_atomic(&truth_path, &truth_json)?;
    println!("wrote {} and {}", args.out.display(), truth_path.display());
    Ok(())
}

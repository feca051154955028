//! `artuga detect`: markers in images, with poses and thermal temperatures.

use super::inputs::length_m;
use artuga::error::Error;
use clap::Args;
use std::path::{Path, PathBuf};

/// `artuga detect IMG... --dict D [--camera C --length L] [--json] [--draw DIR]`.
#[derive(Debug, Args)]
pub struct DetectArgs {
    /// Images: PNG, JPEG, TIFF, PGM (8- or 16-bit gray or colour).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// Dictionary name or dictionary file (artuga .txt or OpenCV .yml).
    #[arg(long)]
    pub dict: String,
    /// Camera file (OpenCV YAML or ROS camera_info YAML): with --length, poses are estimated.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Marker side (outer edge of the black border): metres (0.22) or with a unit (22cm).
    #[arg(long)]
    pub length: Option<String>,
    /// Black border width in cells [default: 1].
    #[arg(long, default_value_t = 1)]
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

pub fn run(args: DetectArgs) -> Result<(), Error> {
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
            Some((name, text)) => match artuga::formats::camera_file::parse_for_image(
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

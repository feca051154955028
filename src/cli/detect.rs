//! `artuga detect`: markers in images, with poses and thermal temperatures.

use super::inputs::{CameraFile, IMAGES, each_input, length_m, print_json};
use artuga::error::Error;
use artuga::sensing::detect::DetectorConfig;
use artuga::sensing::detect::report::{Found, ImageReport, draw, measure};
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
    if camera_file.is_some() != side_m.is_some() {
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

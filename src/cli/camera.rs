//! `artuga camera preset`: the papers' cameras written as camera files, which `detect`,
//! `detect-board`, `calibrate-extrinsic`, `track` and `render --camera` read.

use artuga::error::Error;
use artuga::model::camera::Camera;
use clap::{Args, Subcommand};
use std::path::PathBuf;

/// `artuga camera …`.
#[derive(Debug, Subcommand)]
pub enum CameraCommand {
    /// Write a preset camera (the renderer's default for its modality) as a camera file.
    Preset(PresetArgs),
}

/// `artuga camera preset visual|thermal --out FILE [--format opencv|ros]`.
#[derive(Debug, Args)]
pub struct PresetArgs {
    /// visual (1440x1080, 45 deg horizontal field of view) or thermal (the paper's FLIR Boson
    /// 640: 640x512, 50 deg); both ideal pinholes, no distortion.
    #[arg(value_name = "PRESET")]
    pub preset: String,
    /// The camera file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// opencv (OpenCV FileStorage YAML, as calibrate writes) or ros (camera_info YAML).
    #[arg(long, default_value = "opencv")]
    pub format: String,
    /// ros: the camera_name (letters, digits, underscores, starting with a letter)
    /// [default: the preset's name].
    #[arg(long)]
    pub camera_name: Option<String>,
}

/// `artuga camera`.
pub fn run(command: CameraCommand) -> Result<(), Error> {
    let CameraCommand::Preset(args) = command;
    let camera = match args.preset.as_str() {
        "visual" => Camera::visual_preset(),
        "thermal" => Camera::thermal_preset(),
        other => {
            return Err(Error::invalid(
                "preset",
                format!("'{other}'; allowed: visual, thermal"),
            ));
        }
    };
    let text = match args.format.as_str() {
        "opencv" => artuga::formats::camera_file::to_opencv_yaml(&camera),
        "ros" => {
            let name = args.camera_name.as_deref().unwrap_or(&args.preset);
            artuga::formats::camera_file::check_ros_camera_name(name)
                .map_err(|why| Error::invalid("camera-name", why))?;
            artuga::formats::camera_file::to_ros_yaml(&camera, name)
        }
        other => {
            return Err(Error::invalid(
                "format",
                format!("'{other}'; allowed: opencv, ros"),
            ));
        }
    };
    artuga::output::write_atomic(&args.out, text.as_bytes())?;
    println!(
        "wrote {} ({} camera: {}x{} px, fx = fy = {:.1} px)",
        args.out.display(),
        args.preset,
        camera.width,
        camera.height,
        camera.fx
    );
    Ok(())
}

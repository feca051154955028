//! The command line: one file per command, each turning its flags into one library call and
//! its result into files, a report and an exit code; [`inputs`] holds what they share.

pub mod board;
pub mod camera;
pub mod detect;
pub mod dict;
pub mod experiment;
pub mod fuse;
pub mod inputs;
pub mod lidar;
pub mod make;
pub mod render;
pub mod track;

use clap::{Parser, Subcommand};

/// artuga: design fiducial markers, write the files to fabricate them, detect them back.
#[derive(Debug, Parser)]
#[command(name = "artuga", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write print and fabrication files (no design: the default kit into out/).
    Make(Box<make::MakeArgs>),
    /// Find markers in images (ids, sub-pixel corners, and poses with a calibrated camera).
    Detect(detect::DetectArgs),
    /// Find the asymmetric circle board in images (centres in OpenCV's order).
    DetectBoard(board::DetectBoardArgs),
    /// Weighted-average late fusion of the visual, thermal and LiDAR positions (eq. 1-3).
    Fuse(fuse::FuseArgs),
    /// The papers' experiments in simulation.
    Experiment {
        #[command(subcommand)]
        command: experiment::ExperimentCommand,
    },
    /// The camera's pose in the spatial array's frame from the markers it sees.
    Track(track::TrackArgs),
    /// The ArTuga marker in LiDAR point clouds.
    Lidar {
        /// The LiDAR command.
        #[command(subcommand)]
        command: lidar::LidarCommand,
    },
    /// Calibrate a camera (intrinsics and distortion) from images of the circle board.
    Calibrate(board::CalibrateArgs),
    /// Calibrate the transform between two calibrated cameras from simultaneous board images.
    CalibrateExtrinsic(board::CalibrateExtrinsicArgs),
    /// Render a design as a camera would see it, with its exact ground truth.
    Render(Box<render::RenderArgs>),
    /// Write the papers' preset cameras as camera files (OpenCV or ROS YAML).
    Camera {
        /// The camera command.
        #[command(subcommand)]
        command: camera::CameraCommand,
    },
    /// List, show and generate dictionaries.
    Dict {
        /// The dictionary command.
        #[command(subcommand)]
        command: dict::DictCommand,
    },
}

/// Why a command failed: the library's error, or the simulator's (a camera or scene the
/// renderers refuse), with the exit code each gives.
pub type Failure = artuga::simulation::SimulationError;

/// Runs one command.
pub fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Make(args) => make::run(*args)?,
        Command::Dict { command } => dict::run(command)?,
        Command::Detect(args) => detect::run(args)?,
        Command::DetectBoard(args) => board::detect_board(args)?,
        Command::Calibrate(args) => board::calibrate(args)?,
        Command::Track(args) => track::run(args)?,
        Command::Lidar {
            command: lidar::LidarCommand::Detect(args),
        } => lidar::run(args)?,
        Command::Fuse(args) => fuse::run(args)?,
        Command::Experiment { command } => experiment::run(command)?,
        Command::CalibrateExtrinsic(args) => board::calibrate_extrinsic(args)?,
        Command::Render(args) => render::run(*args)?,
        Command::Camera { command } => camera::run(command)?,
    }
    Ok(())
}

//! The command line: one file per command, each turning its flags into one library call and
//! its result into files, a report and an exit code; [`inputs`] holds what they share.

pub mod board;
pub mod camera;
pub mod detect;
pub mod dict;
pub mod envelope;
pub mod experiment;
pub mod fuse;
pub mod inputs;
pub mod lidar;
pub mod log;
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

/// The frames of `detect`'s output (DESIGN.md's conventions).
const FRAMES_DETECT: &str = "Frames: corners in pixels (OpenCV: x right, y down, integer coordinates at pixel centres), top-left, top-right, bottom-right, bottom-left of the printed marker; a pose (rvec, tvec) is M_camera,marker: the marker frame (centre, x right, y up as printed, z out of the face) in the camera frame (x right, y down, z forward), metres.";

/// The frames of `track`'s output.
const FRAMES_TRACK: &str = "Frames: camera_position and camera_rotation are M_g,camera: the camera frame (OpenCV: x right, y down, z forward) in the array's frame g (footprint centre on the ground, x/y along the footprint, z up), metres.";

/// The one pose convention of every render.
const FRAMES_RENDER: &str = "Frames (every design and camera modality): the design's frame (a marker's or board's centre, x right, y up as printed, z out of the face; the array's g: footprint centre on the ground, z up) faces the camera with its origin at (--x, --y, --distance) in the camera frame (OpenCV: x right, y down, z forward), then turns about its own axes: --tilt about x, --yaw about y, --roll about z. The truth's rvec/tvec (camera_from_array for the array) is that pose. render lidar: the same pose in the frame of a camera mounted with the sensor and looking where it looks (camera z = the sensor's forward x, which looks down; camera x = the sensor's -y; camera y = its -z), so one set of flags puts the design at the same place before the camera and the LiDAR of a rig. The design lies on the ground and the pose places the sensor: unturned, it looks straight down from --distance above the design's origin (a face; the array's footprint centre); a turn tilts the sensor, and one that would put it below the design is refused. The truth gives sensor_from_design and each marker's centre, normal and corners in the sensor frame.";

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write print and fabrication files (no design: the default kit into out/).
    Make(Box<make::MakeArgs>),
    /// Find markers in images (ids, sub-pixel corners, and poses with a calibrated camera).
    #[command(after_help = FRAMES_DETECT)]
    Detect(detect::DetectArgs),
    /// Find a calibration board in images (board.json's pattern: circle grid, checkerboard,
    /// AprilGrid or ChArUco; its points in OpenCV's or Kalibr's order).
    DetectBoard(board::DetectBoardArgs),
    /// Weighted-average late fusion of the visual, thermal and LiDAR positions (eq. 1-3).
    Fuse(fuse::FuseArgs),
    /// The papers' experiments in simulation.
    Experiment {
        #[command(subcommand)]
        command: experiment::ExperimentCommand,
    },
    /// Will this marker work on my drone? Detection, id and position error versus altitude
    /// per sensor and fused, under day, dark and glare, simulated (envelope.json, envelope.svg).
    Envelope(Box<envelope::EnvelopeArgs>),
    /// The camera's pose in the spatial array's frame from the markers it sees.
    #[command(after_help = FRAMES_TRACK)]
    Track(track::TrackArgs),
    /// The ArTuga marker in LiDAR point clouds.
    Lidar {
        /// The LiDAR command.
        #[command(subcommand)]
        command: lidar::LidarCommand,
    },
    /// Recorded flights: ROS 2 MCAP and ROS 1 bags (detect, lidar detect and fuse read them too).
    Log {
        /// The log command.
        #[command(subcommand)]
        command: log::LogCommand,
    },
    /// Calibrate a camera (intrinsics and distortion) from images of a calibration board (any
    /// pattern `make board` writes; partial AprilGrid and ChArUco views count).
    Calibrate(board::CalibrateArgs),
    /// Extrinsics: two cameras from simultaneous board images, or the visual, thermal and LiDAR
    /// from their reports of one marker.
    CalibrateExtrinsic(board::CalibrateExtrinsicArgs),
    /// Render a design as a camera or a LiDAR sees it (image or point cloud), with its truth.
    #[command(after_help = FRAMES_RENDER)]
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
        Command::Log { command } => log::run(command)?,
        Command::Experiment { command } => experiment::run(command)?,
        Command::Envelope(args) => envelope::run(*args)?,
        Command::CalibrateExtrinsic(args) => board::calibrate_extrinsic(args)?,
        Command::Render(args) => render::run(*args)?,
        Command::Camera { command } => camera::run(command)?,
    }
    Ok(())
}

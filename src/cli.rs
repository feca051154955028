//! Command-line flags (clap derive). Only the binary uses these; the library has none.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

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
    Make(Box<MakeArgs>),
    /// Find markers in images (ids, sub-pixel corners, and poses with a calibrated camera).
    Detect(DetectArgs),
    /// Find the asymmetric circle board in images (centres in OpenCV's order).
    DetectBoard(DetectBoardArgs),
    /// Weighted-average late fusion of the visual, thermal and LiDAR positions (eq. 1-3).
    Fuse(FuseArgs),
    /// The papers' experiments in simulation.
    Experiment {
        #[command(subcommand)]
        command: ExperimentCommand,
    },
    /// The camera's pose in the spatial array's frame from the markers it sees.
    Track(TrackArgs),
    /// The ArTuga marker in LiDAR point clouds.
    Lidar {
        /// The LiDAR command.
        #[command(subcommand)]
        command: LidarCommand,
    },
    /// Calibrate a camera (intrinsics and distortion) from images of the circle board.
    Calibrate(CalibrateArgs),
    /// Calibrate the transform between two calibrated cameras from simultaneous board images.
    CalibrateExtrinsic(CalibrateExtrinsicArgs),
    /// Render a design as a camera would see it, with its exact ground truth.
    Render(Box<RenderArgs>),
    /// List, show and generate dictionaries.
    Dict {
        /// The dictionary command.
        #[command(subcommand)]
        command: DictCommand,
    },
}

/// `artuga make [DESIGN] [--config FILE] [--out DIR] [--force]`.
#[derive(Debug, Args)]
pub struct MakeArgs {
    /// The design; without one, the template given by --config, or the default kit.
    #[command(subcommand)]
    pub design: Option<MakeDesign>,
    /// A TOML template whose keys are this command's flags (flags given override it).
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<String>,
    /// Output folder (default: out/ for the kit, out/<design-name>/ for one design).
    #[arg(long, global = true, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write into a folder that already holds files.
    #[arg(long, global = true)]
    pub force: bool,
}

/// The designs `make` writes.
#[derive(Debug, Subcommand)]
pub enum MakeDesign {
    /// One printed marker (SVG, PDF, PNG).
    Marker(MarkerArgs),
    /// Several markers on 1:1 pages with cut guides.
    Sheet(SheetArgs),
    /// The ArTuga fabrication kit: aluminium, cork and tape cut files, models, DRC, BOM.
    Artuga(Box<ArtugaArgs>),
    /// The asymmetric circle calibration board: print files, board.json/yaml, heated-bed kit.
    Board(Box<BoardArgs>),
    /// The spatial marker array: pose table, body and plate models, film cut files, visibility.
    Array(ArrayArgs),
}

/// Flags shared by every printed design; each is also a template key of the same name.
#[derive(Debug, Args)]
pub struct PrintArgs {
    /// Dictionary name (see `artuga dict list`) or dictionary file path [default: 4x4_50].
    #[arg(long)]
    pub dict: Option<String>,
    /// Outer edge of the black border with a unit: mm, cm, m, in
    /// [default: 220mm for a marker, 50mm on a sheet].
    #[arg(long, allow_hyphen_values = true)]
    pub size: Option<String>,
    /// Black border width in cells [default: 1].
    #[arg(long)]
    pub border: Option<usize>,
    /// White quiet zone in cells [default: 1].
    #[arg(long)]
    pub quiet_zone: Option<usize>,
    /// Formats, comma-separated: svg, pdf, png [default: svg,pdf,png for a marker, pdf,svg on a sheet].
    #[arg(long)]
    pub format: Option<String>,
    /// PDF page: A4, A3, A2, A1, A0, Letter, WxHmm, auto, fit [default: A4].
    #[arg(long)]
    pub page: Option<String>,
    /// PNG resolution in dots per inch [default: 300].
    #[arg(long)]
    pub dpi: Option<f64>,
}

/// Flags of `make marker`.
#[derive(Debug, Args)]
pub struct MarkerArgs {
    /// Marker id [default: 0].
    #[arg(long)]
    pub id: Option<usize>,
    /// The flags every printed design has.
    #[command(flatten)]
    pub print: PrintArgs,
}

/// Flags of `make sheet`.
#[derive(Debug, Args)]
pub struct SheetArgs {
    /// Ids, e.g. 0-11 or 0,3,5-9 [default: 0-11].
    #[arg(long)]
    pub ids: Option<String>,
    /// The flags every printed design has.
    #[command(flatten)]
    pub print: PrintArgs,
}

/// Flags of `make artuga`; each is also a template key of the same name.
#[derive(Debug, Args)]
pub struct ArtugaArgs {
    /// Marker id [default: 0].
    #[arg(long)]
    pub id: Option<usize>,
    /// The flags every printed design has (formats here: svg, dxf, pdf, stl, png; page: auto).
    #[command(flatten)]
    pub print: PrintArgs,
    /// Kerf of the cork cutter; given, cork parts grow by kerf/2 [default: nominal, 0.3mm assumed].
    #[arg(long, allow_hyphen_values = true)]
    pub kerf_cork: Option<String>,
    /// Kerf of the aluminium cutter; given, parts grow by kerf/2 [default: nominal, 0.1mm assumed].
    #[arg(long, allow_hyphen_values = true)]
    pub kerf_aluminium: Option<String>,
    /// Inward move of every aluminium edge for a slip fit [default: 0mm].
    #[arg(long, allow_hyphen_values = true)]
    pub fit: Option<String>,
    /// How far the tape stays inside its aluminium piece [default: 0.5mm].
    #[arg(long, allow_hyphen_values = true)]
    pub tape_inset: Option<String>,
    /// Cork thickness [default: 6mm].
    #[arg(long, allow_hyphen_values = true)]
    pub cork_thickness: Option<String>,
    /// Aluminium thickness [default: 6mm].
    #[arg(long, allow_hyphen_values = true)]
    pub aluminium_thickness: Option<String>,
    /// Tape thickness, for the models [default: 0.2mm].
    #[arg(long, allow_hyphen_values = true)]
    pub tape_thickness: Option<String>,
    /// Tape roll width; wider tape areas are cut into strips [default: 100mm].
    #[arg(long, allow_hyphen_values = true)]
    pub tape_roll_width: Option<String>,
    /// Heated bed size WxH [default: 300x300mm].
    #[arg(long)]
    pub bed: Option<String>,
    /// Bed set-point in degrees Celsius [default: 90].
    #[arg(long, allow_hyphen_values = true)]
    pub bed_temperature: Option<f64>,
    /// Still air and surroundings in degrees Celsius, for the thermal-contrast rule [default: 20].
    #[arg(long, allow_hyphen_values = true)]
    pub ambient_temperature: Option<f64>,
    /// The thermal camera's NETD in kelvin, for the thermal-contrast rule [default: 0.04].
    #[arg(long, allow_hyphen_values = true)]
    pub camera_netd: Option<f64>,
    /// Stock sheet size WxH for nesting [default: 600x400mm].
    #[arg(long)]
    pub sheet: Option<String>,
    /// The shop's minimum feature [default: 1mm].
    #[arg(long, allow_hyphen_values = true)]
    pub min_feature: Option<String>,
    /// Treat design-rule warnings as errors.
    #[arg(long)]
    pub strict: bool,
}

/// Flags of `make board`; each is also a template key of the same name.
#[derive(Debug, Args)]
pub struct BoardArgs {
    /// Circles per row (OpenCV's pattern width) [default: 4].
    #[arg(long)]
    pub cols: Option<usize>,
    /// Rows (OpenCV's pattern height), odd [default: 11].
    #[arg(long)]
    pub rows: Option<usize>,
    /// Centre spacing, OpenCV's square size (half the distance between neighbours in a row) [default: 30mm].
    #[arg(long, allow_hyphen_values = true)]
    pub spacing: Option<String>,
    /// Circle diameter [default: 12mm].
    #[arg(long, allow_hyphen_values = true)]
    pub diameter: Option<String>,
    /// Plain border around the outer circles [default: 20mm].
    #[arg(long, allow_hyphen_values = true)]
    pub margin: Option<String>,
    /// Accept an even row count (OpenCV may then return the board in either order).
    #[arg(long)]
    pub allow_even_rows: bool,
    /// Formats: svg, pdf, png (print), dxf, stl (kit) [default: all].
    #[arg(long)]
    pub format: Option<String>,
    /// Page of the SVG/PDF print: auto, A4..A0, Letter, WxHmm [default: auto].
    #[arg(long)]
    pub page: Option<String>,
    /// PNG resolution in dpi [default: 300].
    #[arg(long)]
    pub dpi: Option<f64>,
    /// Kerf of the cork cutter; given, files are compensated [default: nominal, 0.3mm assumed].
    #[arg(long, allow_hyphen_values = true)]
    pub kerf_cork: Option<String>,
    /// Kerf of the aluminium cutter; given, files are compensated [default: nominal, 0.1mm assumed].
    #[arg(long, allow_hyphen_values = true)]
    pub kerf_aluminium: Option<String>,
    /// Radial clearance taken off every disc [default: 0mm].
    #[arg(long, allow_hyphen_values = true)]
    pub fit: Option<String>,
    /// Cork thickness [default: 6mm].
    #[arg(long, allow_hyphen_values = true)]
    pub cork_thickness: Option<String>,
    /// Disc thickness [default: 6mm].
    #[arg(long, allow_hyphen_values = true)]
    pub aluminium_thickness: Option<String>,
    /// Heated bed size WxH [default: 400x400mm].
    #[arg(long)]
    pub bed: Option<String>,
    /// Bed set-point in degrees Celsius [default: 90].
    #[arg(long, allow_hyphen_values = true)]
    pub bed_temperature: Option<f64>,
    /// Aluminium stock sheet WxH [default: 300x200mm].
    #[arg(long)]
    pub sheet: Option<String>,
    /// The shop's minimum feature [default: 1mm].
    #[arg(long, allow_hyphen_values = true)]
    pub min_feature: Option<String>,
    /// Treat design-rule warnings as errors.
    #[arg(long)]
    pub strict: bool,
}

/// Flags of `make array`; the markers come from a template (`--config`, `[[marker]]` tables).
#[derive(Debug, Args)]
pub struct ArrayArgs {
    /// Footprint of the envelope WxD [default: 500x500mm].
    #[arg(long)]
    pub footprint: Option<String>,
    /// Height of the envelope [default: 126mm].
    #[arg(long, allow_hyphen_values = true)]
    pub height: Option<String>,
    /// Dictionary of the markers [default: 4x4_50].
    #[arg(long)]
    pub dict: Option<String>,
    /// Formats: svg, pdf, dxf (per-face film and print), stl [default: all].
    #[arg(long)]
    pub format: Option<String>,
    /// Largest entrance angle in degrees at which a marker counts as visible [default: 75].
    #[arg(long, allow_hyphen_values = true)]
    pub max_entrance: Option<f64>,
}

/// `artuga detect-board IMG... --board board.json [--json]`.
#[derive(Debug, Args)]
pub struct DetectBoardArgs {
    /// Images: PNG, JPEG, TIFF, PGM (8- or 16-bit gray or colour).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// The board: board.json or board.yaml as written by `artuga make board`.
    #[arg(long)]
    pub board: PathBuf,
    /// Camera file: with it, centres are corrected for the perspective bias through the lens.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Report the raw blob centroids (OpenCV's kind of centre), without the perspective correction.
    #[arg(long)]
    pub raw: bool,
    /// One JSON array on stdout, one object per image.
    #[arg(long)]
    pub json: bool,
}

/// `artuga fuse INPUT.json [--weights paper|table1|FILE]`.
#[derive(Debug, Args)]
pub struct FuseArgs {
    /// JSON: one object (or an array of them) with "visual", "thermal", "lidar" entries, each
    /// {"position": [x, y, z] or null, "ref_from_sensor": 4x4 (optional, identity)}.
    pub input: PathBuf,
    /// paper (the published weights), table1 (eq. 3 on the paper's Table 1), or a JSON file:
    /// {"method": "equation3"|"inverse-variance", "characterisation": {sensor: {mean_xy, sd_xy,
    /// mean_z, sd_z}}} or {"by_altitude": [{"altitude_m", "visual": {…}, "thermal": {…}, "lidar": {…}}]}.
    #[arg(long, default_value = "paper")]
    pub weights: String,
}

/// `artuga experiment …`.
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The spatial-array paper's grid (Tab. 1) in darkness: both trackers, beside the paper's figures.
    Array {
        /// Images per position [default: 100, the paper's].
        #[arg(long, default_value_t = 100)]
        images: usize,
        /// Camera file [default: 752x480, 64 deg horizontal field of view].
        #[arg(long)]
        camera: Option<PathBuf>,
        /// Noise seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output folder [default: out/experiment-array].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write into a folder that holds files.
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
        /// Output folder [default: out/experiment-cage].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write into a folder that holds files.
        #[arg(long)]
        force: bool,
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
        /// Output folder [default: out/experiment-altitude].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write into a folder that holds files.
        #[arg(long)]
        force: bool,
    },
}

/// `artuga track IMG... --array array.json --camera cam.yaml [--method joint|average] [--json]`.
#[derive(Debug, Args)]
pub struct TrackArgs {
    /// Images: PNG, JPEG, TIFF, PGM.
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// The array: our array.json or an ArUco MarkerMap YAML (aruco_bc_markers, metres).
    #[arg(long)]
    pub array: PathBuf,
    /// Camera file (OpenCV YAML or ROS camera_info YAML).
    #[arg(long)]
    pub camera: PathBuf,
    /// joint (one PnP over all corners, default) or average (the paper's mean with the 15 % check).
    #[arg(long, default_value = "joint")]
    pub method: String,
    /// The average method's sanity fraction [default: 0.15].
    #[arg(long, default_value_t = 0.15)]
    pub sanity: f64,
    /// Dictionary, when the array file does not name one ArUco/OpenCV knows.
    #[arg(long)]
    pub dict: Option<String>,
    /// One JSON array on stdout, one object per image.
    #[arg(long)]
    pub json: bool,
}

/// `artuga calibrate IMG... --board board.json [--model M] --out cam.yaml`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Images of the board (15-25 views, tilted, covering the image edges).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// The board: board.json or board.yaml as written by `artuga make board`.
    #[arg(long)]
    pub board: PathBuf,
    /// Distortion model: pinhole-k5 (k1 k2 p1 p2 k3, OpenCV's default) or pinhole-k3 (k1 k2 k3).
    #[arg(long, default_value = "pinhole-k5")]
    pub model: String,
    /// Output camera file, OpenCV YAML; a ROS camera_info YAML (`.ros.yaml`), the report
    /// (`.report.json`) and the coverage heat map (`.coverage.png`) are written beside it.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `artuga calibrate-extrinsic --camera-a A --camera-b B --images-a … --images-b … --board B`.
#[derive(Debug, Args)]
pub struct CalibrateExtrinsicArgs {
    /// The board: board.json or board.yaml (two cameras from board images).
    #[arg(long)]
    pub board: Option<PathBuf>,
    /// Camera file of the first camera (e.g. the visual one).
    #[arg(long)]
    pub camera_a: Option<PathBuf>,
    /// Camera file of the second camera (e.g. the thermal one).
    #[arg(long)]
    pub camera_b: Option<PathBuf>,
    /// The first camera's images, in pair order.
    #[arg(long, num_args = 1..)]
    pub images_a: Vec<PathBuf>,
    /// The second camera's images, taken at the same times, same order.
    #[arg(long, num_args = 1..)]
    pub images_b: Vec<PathBuf>,
    /// Marker mode (the ArTuga at several positions, paper §3.2.1): the visual camera's
    /// `artuga detect --json --camera C --length L` report, one entry per position.
    #[arg(long)]
    pub visual: Option<PathBuf>,
    /// Marker mode: the thermal camera's report, same positions in the same order.
    #[arg(long)]
    pub thermal: Option<PathBuf>,
    /// Marker mode: the LiDAR's `artuga lidar detect --json` report, same positions.
    #[arg(long)]
    pub lidar: Option<PathBuf>,
    /// Marker mode: the marker id to use [default: each entry's only detection].
    #[arg(long)]
    pub id: Option<usize>,
    /// Marker mode: marker side (outer edge of the black border), metres or with a unit.
    #[arg(long, default_value = "0.22")]
    pub length: String,
    /// Output JSON: M_{b,a} (board mode) or every sensor's M_{reference,sensor} (marker mode),
    /// with the residuals.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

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

/// `artuga render (--design MANIFEST | --dict D --id N --size S [--kit]) --distance M --out IMG`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// visual, thermal or lidar (the same as --modality; `artuga render lidar …`).
    #[arg(value_name = "MODALITY")]
    pub which: Option<String>,
    /// A `manifest.json` written by `artuga make` (its first marker or ArTuga design).
    #[arg(long)]
    pub design: Option<PathBuf>,
    /// Dictionary (without --design) [default: 4x4_50].
    #[arg(long)]
    pub dict: Option<String>,
    /// Marker id (without --design) [default: 0].
    #[arg(long)]
    pub id: Option<usize>,
    /// Marker side with a unit (without --design) [default: 220mm].
    #[arg(long)]
    pub size: Option<String>,
    /// Render the ArTuga fabrication stack (aluminium, cork, tape) instead of a printed marker.
    #[arg(long)]
    pub kit: bool,
    /// Camera file (OpenCV or ROS YAML); default: the preset of the modality.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// visual (1440x1080, 45 deg), thermal (640x512, 50 deg) or lidar (Ouster OS1-64 looking
    /// down, a cloud file) [default: visual].
    #[arg(long, default_value = "visual")]
    pub modality: String,
    /// Distance of the marker centre along the optical axis (metres); lidar: the sensor's
    /// height above the marker's face.
    #[arg(long)]
    pub distance: f64,
    /// LiDAR: measurements per rotation (512, 1024, 2048).
    #[arg(long, default_value_t = 1024)]
    pub columns: usize,
    /// LiDAR: rotation rate (10 or 20 Hz).
    #[arg(long, default_value_t = 10.0)]
    pub rate_hz: f64,
    /// LiDAR: spread the 64 beams uniformly over +-this many degrees [default: the OS1-64
    /// calibration table, +21.02 to -21.41].
    #[arg(long)]
    pub half_fov_deg: Option<f64>,
    /// LiDAR: ground albedo at 865 nm (0..=1).
    #[arg(long, default_value_t = 0.3)]
    pub ground_albedo: f64,
    /// LiDAR: ascii or binary (PCD and PLY; CSV is text).
    #[arg(long, default_value = "binary")]
    pub encoding: String,
    /// Sideways offset of the marker centre (metres, camera x: right).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub x: f64,
    /// Vertical offset of the marker centre (metres, camera y: down).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub y: f64,
    /// Turn about the marker's vertical axis (degrees).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub yaw: f64,
    /// Tilt about the marker's horizontal axis (degrees).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub tilt: f64,
    /// Roll in the marker's plane (degrees).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub roll: f64,
    /// A TOML scene (the visual or thermal scene's fields, kebab-case) to start from.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Gaussian blur sigma (px).
    #[arg(long)]
    pub blur: Option<f64>,
    /// Noise sigma (gray levels; NETD in kelvin for thermal).
    #[arg(long)]
    pub noise: Option<f64>,
    /// Illumination level (visual; 1 = normal, 0.2 = dark).
    #[arg(long)]
    pub illumination: Option<f64>,
    /// Random background shapes (visual).
    #[arg(long)]
    pub clutter: Option<u32>,
    /// Seed of the noise and clutter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output PNG (lidar: .pcd, .ply or .csv); the ground truth goes beside it as
    /// <name>.truth.json.
    #[arg(long)]
    pub out: PathBuf,
}

/// Dictionary commands.
#[derive(Debug, Subcommand)]
pub enum DictCommand {
    /// Every predefined dictionary with its bits, size and minimum distance.
    List {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The bit grid of one code, or every code of a dictionary.
    Show {
        /// Dictionary name or file path.
        dict: String,
        /// The id to show; without it, every code.
        id: Option<usize>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Generate a dictionary that maximises the minimum distance (rotations included).
    Generate {
        /// Marker side in bits (2..=8).
        #[arg(long)]
        bits: usize,
        /// Number of codes.
        #[arg(long)]
        count: usize,
        /// Seed of the random search.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// File to write (artuga's dictionary format).
        #[arg(long)]
        out: PathBuf,
        /// Name written in the file [default: the file's stem].
        #[arg(long)]
        name: Option<String>,
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
}

/// `artuga lidar …`.
#[derive(Debug, Subcommand)]
pub enum LidarCommand {
    /// Find ArTuga markers in point clouds (centre, normal, 6-DoF pose, id when readable).
    Detect(LidarDetectArgs),
}

/// `artuga lidar detect CLOUD… --dict D --length L [--json] [--min-intensity X]`.
#[derive(Debug, Args)]
pub struct LidarDetectArgs {
    /// Point clouds: PCD, PLY or CSV (x, y, z, intensity; organised or not).
    #[arg(required = true)]
    pub clouds: Vec<PathBuf>,
    /// Dictionary name or dictionary file (artuga .txt or OpenCV .yml).
    #[arg(long, default_value = "4x4_50")]
    pub dict: String,
    /// Marker side (outer edge of the black border): metres (0.22) or with a unit (22cm).
    #[arg(long, default_value = "0.22", allow_hyphen_values = true)]
    pub length: String,
    /// Intensity threshold of the high-pass filter (sensor units) [default: Otsu's].
    #[arg(long, allow_hyphen_values = true)]
    pub min_intensity: Option<f32>,
    /// Seed of the RANSAC plane fit.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print one JSON array, one object per cloud.
    #[arg(long)]
    pub json: bool,
}

//! The ArTuga marker in a LiDAR point cloud: the paper's method (§3.1) and a full 6-DoF pose.
//!
//! **Input.** A [`PointCloud`] in the sensor's frame (metres), organised or not; only
//! positions and `intensity` (the return strength) are used — no ring field, so solid-state
//! scanners work as well as spinning ones.
//!
//! **The paper's method** (stages in [`detect`]):
//! 1. *Intensity high-pass filter*: the threshold is Otsu's (IEEE SMC 1979) on a 1024-bin
//!    histogram of the returns' intensities, repeated on the brighter class while a split
//!    cuts one mode rather than separating the retroreflective from the diffuse (recursive
//!    Otsu, Cheriet et al. 1998; see `detect::recursive_otsu`), or `min_intensity` when
//!    given. The retroreflective tape returns far more signal than cork or ground (Ouster:
//!    ~6000 counts against 0–1000); on a real scene whose diffuse surfaces fill the whole
//!    scale (a 64-beam scanner's 0–255) the first split alone would call 60 % of the returns
//!    bright. Only the bright returns are clustered and tested: the rest of the cloud is read
//!    once more, to gather the returns around the few candidates that pass.
//! 2. *Euclidean clustering* of the bright points on a voxel hash (voxel side
//!    [`CLUSTER_VOXEL_CELLS`] marker cells; 26-connected voxels join): any two bright points
//!    closer than a voxel side end up in one cluster, so the quiet-zone frame and the white
//!    data cells (at most two cells of cork apart) form one cluster. A voxel hash is O(n) and
//!    needs no dependency; the bright points are a few hundred per marker, so a k-d tree's
//!    per-query cost would buy nothing (clustering is under 1 % of a detection's time on a
//!    65 536-point frame; the square fit is most of it, `benches/lidar.rs`).
//! 3. *Plane fit* per cluster: RANSAC (Fischler & Bolles 1981) with a seeded ChaCha8 RNG, then
//!    a least-squares refit (PCA of the inliers, twice). The normal is turned towards the sensor.
//! 4. *Projection into the plane* of every return in a slab around it (bright and dark: the
//!    cork returns carry the black cells).
//! 5. *Centre as the paper computes it*: the centroid of the bright inliers' extremes, i.e. the
//!    mid-point of their minimum and maximum per sensor axis ([`LidarDetection::centre_extremes`]).
//!
//! **Beyond the paper.**
//! - *Square fit*: the marker square (in-plane position and rotation, 3 DoF) is first found as
//!   the minimum-area rectangle around the bright points (the quiet-zone frame's outline),
//!   then refined by Levenberg–Marquardt on the points' bright/dark labels against the known
//!   layout rendered with soft edges (logistic edge profile about half the point spacing wide):
//!   the bright quiet zone, the dark border, the dark background, and — once the code is
//!   read — the data cells. Together with the plane this is the full pose
//!   [`LidarDetection::sensor_from_marker`] (marker frame of DESIGN.md: x right, y up, z out
//!   of the face, origin at the centre of the marker's face).
//! - *ID decoding*, in two steps.
//!   - *Vote*: every data cell is read by a tent-weighted vote of the returns inside it (1 at
//!     the cell's centre, 0 on its edges). A cell with no return makes the vote unreadable.
//!     Otherwise the code is looked up with the dictionary's [`Lookup`] (all four rotations,
//!     error correction), which also fixes the quarter turn of the square. The camera's bit
//!     reader (`detect::decode`) samples a dense image bilinearly; LiDAR returns are sparse
//!     and irregular, so a rasterised image would need hole filling that invents values —
//!     the vote uses measured returns only.
//!   - *Soft decision with the fit*, when the vote fails: with the square known, the fit's cost
//!     is a quadratic in the data cells' bits, so every code and turn of the dictionary is
//!     scored at once from all the returns, including the ones on cells' edges that the vote
//!     weighs least. The 8 best are each fitted with their full layout and the lowest fitted
//!     cost wins if it beats the runner-up by the equivalent of 1.5 returns. This matters at
//!     3–4 m, where the OS1-64's beam rows fall about one per cell: over 40 random poses
//!     each, ids are read at 3.5 m in 25 poses and at 4 m in none (rows 49 mm apart, 1.3 cells:
//!     beyond the density at which the code is read, below; 5 before that rule).
//!     A soft-decoded code must not contradict the cells' votes: where cells have returns,
//!     it differs from their vote in at most the error correction's bits. Where the rows are
//!     more than 3/4 of a cell apart, no bit is corrected (by the vote or the soft decision).
//!   - The code is read only where the scan's rows are at most `ID_MAX_ROW_CELLS` (1.2)
//!     cells apart (the larger sampling step and the widest gap across the square's axes):
//!     sparser rows see whole rows of cells only at their edges, and the sparser sensors of
//!     `render lidar --sensor` (an HDL-32E at 2 m, a VLP-32C at 4 m) gave wrong ids there.
//!   - Otherwise `id` is `None` ("not dense enough", as at 5.5 m in the paper's Fig. 12).
//! - *Rejection* (issue 15: real scans hold road signs, tape on equipment and hole boards):
//!   a cluster is a marker only when
//!   - its bright returns are planar and their outline is a square (not a strip) whose side is
//!     the quiet-zone frame's for the given `side_m`, within twice the sampling step (the
//!     outline of returns sampled every s falls short by less than 2 s) and the range noise
//!     (`plane_tolerance_m`);
//!   - the scan can show the layout: along the rows the returns are at most a cell apart and
//!     the rows at most two cells (otherwise nothing tells a marker from a bright patch);
//!   - after the square fit its quiet zone reads bright and its border dark
//!     ([`LidarConfig`]), each side of the frame and its corners bright (a disc has no
//!     surface at the corners of its square);
//!   - its data cells hold cork: cells with returns on the plane that read dark, as many as
//!     the code's black cells (with an id), or at least half the fewest black and white cells
//!     of any code of the dictionary (without); a hole, through which the beam goes on,
//!     gives no return on the plane;
//!   - the returns on it lie on the plane (median distance at most `plane_tolerance_m`).
//!
//!   Each detection reports these as [`LidarEvidence`] and a `confidence` (id-less ones at
//!   most half), which `fuse` uses as the LiDAR's weight. Ground, walls, uniformly bright
//!   objects (road signs), tape strips and squares of another size are not markers.
//!
//! **Sensor model** (`lidar detect --sensor NAME`, [`LidarConfig::sensor`]; the catalogue of
//! `render lidar`, [`crate::model::lidar_sensors`]): without one, the density is judged from
//! the returns alone (the rules above). With one, the detector also casts the model's rays of
//! one frame at each candidate's square (its plane and fitted square, `side_m`'s quiet-zone
//! outline): the rays that meet it within the sensor's range are the returns the sensor gives
//! a marker there, and their rows' spacing is the density the beam layout allows. A
//! candidate is then a marker only if it lies within the sensor's range and holds at least
//! [`MIN_EXPECTED_SHARE`] of those returns ("enough returns for its range"), and its code is
//! read only where the model's rows, as well as the measured ones, are at most
//! [`ID_MAX_ROW_CELLS`] cells apart. Both are reported ([`SensorEvidence`]).
//!
//! **No returns**: a point at NaN or at (0, 0, 0) is no return (both conventions appear in
//! real files), organised or not ([`crate::formats::cloud::CloudPoint::is_return`]).
//!
//! Every random process takes [`LidarConfig::seed`]; the same cloud gives the same answer.

mod detect;
mod plane;
pub mod report;
mod sampling;
mod square;

use crate::formats::cloud::{CloudError, PointCloud};
use crate::model::dictionary::Dictionary;
use crate::model::lidar::{LidarModel, ScanPattern};
use nalgebra::{Isometry3, Point3, Unit, Vector3};
use thiserror::Error;

/// Voxel side of the clustering, in marker cells (2.1 × 36.7 mm ≈ 77 mm for the 220 mm ArTuga):
/// wider than the gap across two black cells (73 mm) and than an OS1-64's beam spacing up to
/// ~6 m (0.7° × 6 m = 73 mm).
pub const CLUSTER_VOXEL_CELLS: f64 = 2.1;

/// Why a cloud could not be searched.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LidarError {
    /// The cloud's shape or values are invalid.
    #[error(transparent)]
    Cloud(#[from] CloudError),
    /// Every return has intensity 0 (e.g. a file without an intensity field).
    #[error("cloud: every intensity is 0; the detector needs the return strength")]
    ZeroIntensity,
    /// A setting is out of range.
    #[error("{field}: {value} is out of range; allowed {allowed}")]
    Invalid {
        /// The setting (kebab-case, as the CLI flag).
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
}

/// Settings of the LiDAR detector.
#[derive(Debug, Clone, PartialEq)]
pub struct LidarConfig {
    /// Marker side: the outer edge of the black border (m). The ArTuga's is 0.22.
    pub side_m: f64,
    /// Black border width in cells (1 for the ArTuga).
    pub border_cells: usize,
    /// Bright (tape) quiet-zone frame width in cells around the border (1 for the ArTuga); at
    /// least 1, since the frame is what makes the border visible to a LiDAR.
    pub quiet_zone_cells: usize,
    /// Intensity threshold of the high-pass filter (sensor units); `None`: Otsu's.
    pub min_intensity: Option<f32>,
    /// Points farther than this from the marker plane are not on the marker (m). The default
    /// 0.05 is ~3σ of an OS1-64's range noise at high signal (±1.5 cm).
    pub plane_tolerance_m: f64,
    /// Fewest bright points a cluster needs to be considered.
    pub min_points: usize,
    /// Bits corrected when decoding: this fraction of the dictionary's ⌊(d−1)/2⌋, rounded down.
    pub error_correction_rate: f64,
    /// Seed of the RANSAC sampler.
    pub seed: u64,
    /// The sensor that made the clouds (a model of [`crate::model::lidar_sensors`], `lidar
    /// detect --sensor NAME`), or `None`: the density is then judged from the returns alone.
    /// With a sensor, a candidate must also hold enough of the returns the sensor's beams give
    /// on a marker of `side_m` at its pose ([`MIN_EXPECTED_SHARE`]) and lie within the
    /// sensor's range, and its id is read only where the model's rows, too, are close enough
    /// for it (module docs, *Sensor model*). A spinning model takes the column count of an
    /// organised cloud it offers (an Ouster's 512, 1024 or 2048), else its own `columns`.
    pub sensor: Option<LidarModel>,
}

/// Smallest share of the returns a sensor's beams give on the marker square
/// ([`LidarConfig::sensor`]) that a candidate must hold: fewer, and the sensor cannot have
/// seen a marker there (a bright patch sampled more sparsely than the beams allow: an object
/// at another range than it seems, or a decimated or merged cloud). A marker loses returns
/// to the cork's low signal at range, to range noise and the halo moving a few off the plane,
/// and, on a non-repetitive scanner, to the frame's phase in its pattern. Over the 5 120
/// simulated scans of the README's sensor table (16 models, 1-10 m, `cargo run --release
/// --example lidar_sensor_table 40 --sensor`) every marker found held at least 0.59 of them
/// (the Livox Avia's rosette; the HDL-32E 0.73, every other model 0.95 or more); 0.35 leaves
/// a margin of 0.24 below that for real drop-outs and still rejects a scan with every other
/// row and every other column missing (a quarter).
pub const MIN_EXPECTED_SHARE: f64 = 0.35;

impl Default for LidarConfig {
    fn default() -> LidarConfig {
        LidarConfig {
            side_m: 0.22,
            border_cells: 1,
            quiet_zone_cells: 1,
            min_intensity: None,
            plane_tolerance_m: 0.05,
            min_points: 8,
            error_correction_rate: 1.0,
            seed: 0,
            sensor: None,
        }
    }
}

/// One marker found in a cloud. Positions and directions are in the cloud's (sensor) frame,
/// metres.
#[derive(Debug, Clone, PartialEq)]
pub struct LidarDetection {
    /// The dictionary id, or `None` when the marker was found but its code is not readable
    /// (too few returns on a cell, or no code within the error correction).
    pub id: Option<usize>,
    /// Bits corrected when the id was read: the vote's cells against the code. `None` without
    /// an id, and for an id decoded by soft decision when some cell had no return to vote.
    pub hamming: Option<u32>,
    /// Centre of the marker's face, from the square fit (m).
    pub centre: Point3<f64>,
    /// Unit normal of the face, pointing out of it (towards the sensor).
    pub normal: Unit<Vector3<f64>>,
    /// The marker's pose (marker frame: x right, y up, z = `normal`, origin = `centre`), or
    /// `None` when the square fit did not converge (`centre` is then the outline's centre).
    /// When `id` is `None` the code does not say which way is up: x and y are then known only
    /// up to a quarter turn about z.
    pub sensor_from_marker: Option<Isometry3<f64>>,
    /// Returns within the plane slab inside the marker's outline (bright and dark).
    pub points_on_marker: usize,
    /// Bright returns in the marker's cluster (the high-pass filtered points).
    pub bright_points: usize,
    /// The paper's centre: the mid-point of the filtered points' minimum and maximum per axis.
    pub centre_extremes: Point3<f64>,
    /// Share (0..1) of the returns on the known part of the layout that read as expected
    /// (bright quiet zone, dark border; the data cells once decoded).
    pub agreement: f64,
    /// How much the detection is to be trusted (0..1): `agreement` × the share of the grid's
    /// cells (quiet zone included) that hold a return × 1 with an id, 0.5 without (the code,
    /// which nothing else carries, is half of the evidence). `fuse` weighs the LiDAR by it.
    pub confidence: f64,
    /// What makes it a marker.
    pub evidence: LidarEvidence,
}

/// The evidence that a detection is an ArTuga and not some other retroreflector: every
/// reported detection passed the tests these numbers stand for (module docs, *Rejection*).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarEvidence {
    /// The marker side (the black border's outer edge) measured from the bright outline (m);
    /// within the sampling step and range noise of [`LidarConfig::side_m`].
    pub side_m: f64,
    /// Median distance of the returns on the marker from its plane (m); at most
    /// [`LidarConfig::plane_tolerance_m`].
    pub planarity_m: f64,
    /// Data cells that read dark with returns on the plane (cork; with an id: the code's black
    /// cells that read dark).
    pub dark_cells: usize,
    /// Returns on the marker's square (its plane, inside the quiet zone's outer edge).
    pub returns: usize,
    /// The spacing of the scan's rows on the marker measured from its returns (m): the larger
    /// sampling step and the widest gap across the square's axes.
    pub rows_m: f64,
    /// What the sensor model says of this pose, with [`LidarConfig::sensor`].
    pub sensor: Option<SensorEvidence>,
}

/// What the sensor model ([`LidarConfig::sensor`]) expects of a marker at a detection's pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorEvidence {
    /// The rays of one frame that meet the marker's square within the sensor's range: the
    /// returns it gives there when every ray returns. The detection held at least
    /// [`MIN_EXPECTED_SHARE`] of them ([`LidarEvidence::returns`]).
    pub expected_returns: usize,
    /// The rows' spacing on the marker from the beam layout (m), measured as
    /// [`LidarEvidence::rows_m`] is from the returns.
    pub rows_m: f64,
    /// Range of the marker's centre (m).
    pub range_m: f64,
    /// The code's cell for [`LidarConfig::side_m`] (m).
    pub cell_m: f64,
    /// Whether the code is readable at this pose: the rows, by the model and as measured, at
    /// most [`ID_MAX_ROW_CELLS`] cells apart (the id is read only then).
    pub id_readable: bool,
}

/// Largest spacing of the scan's rows (the larger sampling step, and the widest gap across
/// the square's axes), in cells, at which the code is read. Up to it the OS1-64's ids are read
/// to 3.5 m (rows 42 mm apart, 1.15 cells: `tests/lidar.rs`); beyond it rows of cells go
/// unseen in their interior, and over 2 240 scans of 16 sensor models the sparser scans gave
/// wrong ids from the vote itself (an HDL-32E at 2 m, rows 46 mm = 1.27 cells; a VLP-32C at
/// 4 m).
pub const ID_MAX_ROW_CELLS: f64 = 1.2;

/// The detector for one dictionary and configuration; build once, run on many clouds.
#[derive(Debug, Clone)]
pub struct LidarDetector {
    dictionary: Dictionary,
    config: LidarConfig,
    /// The fewest black and the fewest white data cells of any code of the dictionary.
    cell_extremes: (usize, usize),
}

impl LidarDetector {
    /// A detector for markers of `dictionary` with `config`; checks the settings.
    pub fn new(dictionary: &Dictionary, config: LidarConfig) -> Result<LidarDetector, LidarError> {
        fn invalid(
            field: &'static str,
            value: f64,
            allowed: &'static str,
        ) -> Result<LidarDetector, LidarError> {
            Err(LidarError::Invalid {
                field,
                value,
                allowed,
            })
        }
        if !(config.side_m.is_finite() && config.side_m > 0.0 && config.side_m <= 100.0) {
            return invalid("length", config.side_m, "a side above 0 and at most 100 m");
        }
        if !(1..=8).contains(&config.border_cells) {
            return invalid("border", config.border_cells as f64, "1..=8 cells");
        }
        if !(1..=8).contains(&config.quiet_zone_cells) {
            return invalid("quiet-zone", config.quiet_zone_cells as f64, "1..=8 cells");
        }
        if let Some(t) = config.min_intensity
            && !t.is_finite()
        {
            return invalid("min-intensity", f64::from(t), "a finite intensity");
        }
        if !(config.plane_tolerance_m.is_finite()
            && config.plane_tolerance_m > 0.0
            && config.plane_tolerance_m <= config.side_m)
        {
            return invalid(
                "plane-tolerance",
                config.plane_tolerance_m,
                "above 0 and at most the marker side (m)",
            );
        }
        if !(3..=1_000_000).contains(&config.min_points) {
            return invalid("min-points", config.min_points as f64, "3..=1000000");
        }
        if !(config.error_correction_rate.is_finite()
            && (0.0..=1.0).contains(&config.error_correction_rate))
        {
            return invalid(
                "error-correction-rate",
                config.error_correction_rate,
                "0..=1",
            );
        }
        if let Some(model) = &config.sensor {
            check_sensor(model).map_err(|allowed| LidarError::Invalid {
                field: "sensor",
                value: model.grid().0 as f64,
                allowed,
            })?;
        }
        let n = dictionary.bits() * dictionary.bits();
        let (mut black, mut white) = (n, n);
        for code in dictionary.codes() {
            let ones = (0..n)
                .filter(|&k| {
                    code.cell(
                        dictionary.bits(),
                        k / dictionary.bits(),
                        k % dictionary.bits(),
                    )
                })
                .count();
            black = black.min(n - ones);
            white = white.min(ones);
        }
        Ok(LidarDetector {
            dictionary: dictionary.clone(),
            config,
            cell_extremes: (black, white),
        })
    }

    /// The settings.
    pub fn config(&self) -> &LidarConfig {
        &self.config
    }

    /// The markers in `cloud`, best supported first. Errors only for an invalid cloud
    /// (shape, non-finite values, no returns) or one whose every intensity is 0.
    pub fn detect(&self, cloud: &PointCloud) -> Result<Vec<LidarDetection>, LidarError> {
        detect::run(self, cloud)
    }
}

/// The checks the detector needs of a sensor model to cast its rays (the simulator's
/// `LidarModel::validate` checks every field): `Err` holds what is allowed.
fn check_sensor(model: &LidarModel) -> Result<(), &'static str> {
    let finite = |v: f64| v.is_finite();
    if !(finite(model.min_range_m)
        && finite(model.max_range_m)
        && model.min_range_m >= 0.0
        && model.max_range_m > model.min_range_m
        && finite(model.beam_origin_m)
        && finite(model.lidar_origin_z_m))
    {
        return Err("a model with finite ranges, the maximum above the minimum");
    }
    match model.pattern {
        ScanPattern::Spinning => {
            let beams = model.altitudes_deg.len();
            if !(1..=256).contains(&beams)
                || model.azimuths_deg.len() != beams
                || !(1..=65_536).contains(&model.columns)
                || !model
                    .altitudes_deg
                    .iter()
                    .chain(&model.azimuths_deg)
                    .all(|a| a.is_finite() && a.abs() <= 180.0)
            {
                return Err(
                    "1..=256 beams with finite angles, one azimuth offset each, 1..=65536 columns",
                );
            }
        }
        ScanPattern::Rosette {
            half_fov_deg,
            prism_hz,
            points,
            phase_s,
        } => {
            if !((1..=2_000_000).contains(&points)
                && half_fov_deg.iter().chain(&prism_hz).all(|v| v.is_finite())
                && phase_s.is_finite()
                && model.rate_hz.is_finite()
                && model.rate_hz > 0.0)
            {
                return Err("1..=2000000 points a frame, finite angles and rates");
            }
        }
        ScanPattern::Band {
            elevation_deg,
            points,
            phase,
        } => {
            if !((1..=2_000_000).contains(&points)
                && elevation_deg.iter().all(|v| v.is_finite())
                && phase.is_finite())
            {
                return Err("1..=2000000 points a frame, finite angles");
            }
        }
    }
    Ok(())
}

/// Shorthand: [`LidarDetector::new`] then [`LidarDetector::detect`].
pub fn detect(
    cloud: &PointCloud,
    dictionary: &Dictionary,
    config: &LidarConfig,
) -> Result<Vec<LidarDetection>, LidarError> {
    LidarDetector::new(dictionary, config.clone())?.detect(cloud)
}

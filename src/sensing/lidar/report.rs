//! What `artuga lidar detect --json` reports per cloud: the report types it serialises.

use super::{ID_MAX_ROW_CELLS, LidarDetection, MIN_EXPECTED_SHARE};
use crate::model::transform::matrix_rows;
use serde::Serialize;

/// One ArTuga found in a cloud (sensor frame, metres).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LidarDetectionReport {
    /// The id, or null when the code could not be read.
    pub id: Option<usize>,
    /// Bits corrected, when the id was read.
    pub hamming: Option<u32>,
    /// The marker's centre from the square fit.
    pub centre: [f64; 3],
    /// The face's normal (towards the sensor).
    pub normal: [f64; 3],
    /// M_{sensor,marker} as a 4 × 4 matrix, row by row; null without a square fit.
    pub pose: Option<[[f64; 4]; 4]>,
    /// Returns on the marker's plane inside its square.
    pub points_on_marker: usize,
    /// Returns that passed the intensity filter.
    pub bright_points: usize,
    /// How well the returns agree with the fitted layout (0..1).
    pub agreement: f64,
    /// The paper's centre: the mid-point of the filtered points' extremes.
    pub centre_extremes: [f64; 3],
    /// How much to trust it (0..1; id-less detections at most half): `fuse`'s LiDAR weight.
    pub confidence: f64,
    /// The marker side measured from the bright outline (m).
    pub side_m: f64,
    /// Median distance of the returns on the marker from its plane (m).
    pub planarity_m: f64,
    /// Data cells read dark with returns on the plane (the cork).
    pub dark_cells: usize,
    /// Returns on the marker's square.
    pub returns: usize,
    /// With `--sensor`: what the sensor model expects of a marker at this pose (absent
    /// without it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor: Option<SensorReport>,
}

/// What the sensor model (`--sensor`) expects of a marker at a detection's pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorReport {
    /// Range of the marker's centre (m).
    pub range_m: f64,
    /// Rays of one frame that meet the marker's square within the sensor's range.
    pub expected_returns: usize,
    /// `returns` over `expected_returns`: a marker needs at least `min_share`.
    pub returns_share: f64,
    /// The smallest share of the expected returns a marker must hold.
    pub min_share: f64,
    /// The rows' spacing on the marker from the sensor's beam layout (m).
    pub rows_m: f64,
    /// The rows' spacing measured from the returns (m).
    pub measured_rows_m: f64,
    /// The code's cell (m): the id is read where both spacings are at most
    /// `id_max_row_cells` of it.
    pub cell_m: f64,
    /// The largest row spacing, in cells, at which the id is read.
    pub id_max_row_cells: f64,
    /// Whether the id is readable at this pose (both spacings within the limit).
    pub id_readable: bool,
    /// Why, in words.
    pub id_readable_reason: String,
}

impl From<&LidarDetection> for LidarDetectionReport {
    fn from(d: &LidarDetection) -> LidarDetectionReport {
        LidarDetectionReport {
            id: d.id,
            hamming: d.hamming,
            centre: [d.centre.x, d.centre.y, d.centre.z],
            normal: [d.normal.x, d.normal.y, d.normal.z],
            pose: d.sensor_from_marker.as_ref().map(matrix_rows),
            points_on_marker: d.points_on_marker,
            bright_points: d.bright_points,
            agreement: d.agreement,
            centre_extremes: [
                d.centre_extremes.x,
                d.centre_extremes.y,
                d.centre_extremes.z,
            ],
            confidence: d.confidence,
            side_m: d.evidence.side_m,
            planarity_m: d.evidence.planarity_m,
            dark_cells: d.evidence.dark_cells,
            returns: d.evidence.returns,
            sensor: d.evidence.sensor.map(|e| {
                let cell_m = e.cell_m;
                let limit = ID_MAX_ROW_CELLS * cell_m;
                let says = |what: &str, rows: f64| {
                    format!(
                        "{what} rows {:.0} mm apart = {:.2} cells ({} {ID_MAX_ROW_CELLS})",
                        rows * 1e3,
                        rows / cell_m,
                        if rows <= limit { "<=" } else { ">" }
                    )
                };
                SensorReport {
                    range_m: e.range_m,
                    expected_returns: e.expected_returns,
                    returns_share: d.evidence.returns as f64 / e.expected_returns.max(1) as f64,
                    min_share: MIN_EXPECTED_SHARE,
                    rows_m: e.rows_m,
                    measured_rows_m: d.evidence.rows_m,
                    cell_m,
                    id_max_row_cells: ID_MAX_ROW_CELLS,
                    id_readable: e.id_readable,
                    id_readable_reason: format!(
                        "{} at {:.2} m: the sensor's {}, the measured {}",
                        if e.id_readable {
                            "readable"
                        } else {
                            "not readable"
                        },
                        e.range_m,
                        says("beam layout's", e.rows_m),
                        says("", d.evidence.rows_m).trim_start()
                    ),
                }
            }),
        }
    }
}

/// One cloud's entry in `artuga lidar detect --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CloudReport {
    /// The cloud's path as given.
    pub cloud: String,
    /// Its returns (points with a range).
    pub points: usize,
    /// Detection time (ms).
    pub time_ms: f64,
    /// The markers found.
    pub detections: Vec<LidarDetectionReport>,
}

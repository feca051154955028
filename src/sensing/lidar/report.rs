//! What `artuga lidar detect --json` reports per cloud: the report types it serialises.

use super::LidarDetection;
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

//! What `artuga detect-board`, `calibrate` and `calibrate-extrinsic` report: the types their
//! `--json` output and report files serialise.

use super::extrinsic::Extrinsic;
use super::rigid::SensorsCalibration;
use super::{Calibration, INTRINSIC_NAMES, Model};
use crate::designs::board::{Board, CircleBoard};
use crate::estimation::board_detect::BoardDetection;
use crate::model::transform::matrix_rows;
use nalgebra::Point2;
use serde::Serialize;
use std::collections::BTreeMap;

fn points(points: &[Point2<f64>]) -> Vec<[f64; 2]> {
    points.iter().map(|p| [p.x, p.y]).collect()
}

/// The board's centres in one image, when it was found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoardFound {
    /// Dark discs on a light board (print, visual) or light on dark (white-hot thermal).
    pub dark_discs: bool,
    /// Whether `centres` are corrected for the circles' perspective bias.
    pub perspective_corrected: bool,
    /// The centres (px), OpenCV's order; corrected unless `--raw` or no correction applied.
    pub centres: Vec<[f64; 2]>,
    /// The blob centroids as found (OpenCV's kind of centre).
    pub raw_centres: Vec<[f64; 2]>,
}

/// One image's entry in `artuga detect-board --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoardReport {
    /// The image's path as given.
    pub image: String,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Detection time (ms).
    pub time_ms: f64,
    /// Circles per row.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// Whether the board was found.
    pub found: bool,
    /// Its centres, when found.
    #[serde(flatten)]
    pub centres: Option<BoardFound>,
}

impl BoardReport {
    /// The report of one image: `found` with its corrected centres (`None`: report the raw
    /// ones as they are).
    pub fn new(
        image: String,
        (width, height): (u32, u32),
        time_ms: f64,
        board: &CircleBoard,
        found: Option<(&BoardDetection, Option<&[Point2<f64>]>)>,
    ) -> BoardReport {
        BoardReport {
            image,
            width,
            height,
            time_ms,
            cols: board.cols(),
            rows: board.rows(),
            found: found.is_some(),
            centres: found.map(|(f, corrected)| BoardFound {
                dark_discs: f.dark_discs,
                perspective_corrected: corrected.is_some(),
                centres: points(corrected.unwrap_or(&f.centres)),
                raw_centres: points(&f.centres),
            }),
        }
    }
}

/// One image's entry in `artuga detect-board --json` for a checkerboard.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckerReport {
    /// The image's path as given.
    pub image: String,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Detection time (ms).
    pub time_ms: f64,
    /// `checkerboard`.
    pub pattern: &'static str,
    /// Inner corners per row (OpenCV's pattern width).
    pub cols: usize,
    /// Inner corners per column (OpenCV's pattern height).
    pub rows: usize,
    /// Whether every inner corner was found.
    pub found: bool,
    /// The inner corners (px), OpenCV's order, when found.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corners: Option<Vec<[f64; 2]>>,
}

impl CheckerReport {
    /// The report of one image.
    pub fn new(
        image: String,
        (width, height): (u32, u32),
        time_ms: f64,
        board: &crate::designs::board::Checkerboard,
        found: Option<&crate::estimation::checker_detect::CheckerDetection>,
    ) -> CheckerReport {
        let (cols, rows) = board.inner();
        CheckerReport {
            image,
            width,
            height,
            time_ms,
            pattern: "checkerboard",
            cols,
            rows,
            found: found.is_some(),
            corners: found.map(|f| points(&f.corners)),
        }
    }
}

/// One tag of an AprilGrid in `artuga detect-board --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridTagReport {
    /// The tag's id.
    pub id: usize,
    /// Its grid points (indices into the board's object points), Kalibr's order:
    /// bottom-left, bottom-right, top-right, top-left as printed.
    pub point_ids: [usize; 4],
    /// Its corners (px), in the order of `point_ids`.
    pub corners: [[f64; 2]; 4],
}

/// One image's entry in `artuga detect-board --json` for an AprilGrid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AprilGridReport {
    /// The image's path as given.
    pub image: String,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Detection time (ms).
    pub time_ms: f64,
    /// `aprilgrid`.
    pub pattern: &'static str,
    /// Tags along x (Kalibr's tagCols).
    pub tag_cols: usize,
    /// Tags along y (Kalibr's tagRows).
    pub tag_rows: usize,
    /// The fewest tags for a view (Kalibr's `max(tagRows, tagCols) + 1`).
    pub min_tags: usize,
    /// Whether the view counts (at least `min_tags` tags seen).
    pub found: bool,
    /// The tags seen, by increasing id (also when too few for a view).
    pub tags: Vec<GridTagReport>,
}

impl AprilGridReport {
    /// The report of one image.
    pub fn new(
        image: String,
        (width, height): (u32, u32),
        time_ms: f64,
        board: &crate::designs::board::AprilGrid,
        tags: &[crate::estimation::aprilgrid_detect::GridTag],
    ) -> AprilGridReport {
        AprilGridReport {
            image,
            width,
            height,
            time_ms,
            pattern: "aprilgrid",
            tag_cols: board.cols(),
            tag_rows: board.rows(),
            min_tags: board.min_tags_per_view(),
            found: tags.len() >= board.min_tags_per_view(),
            tags: tags
                .iter()
                .map(|t| GridTagReport {
                    id: t.id,
                    point_ids: t.point_ids,
                    corners: t.corners.map(|p| [p.x, p.y]),
                })
                .collect(),
        }
    }
}

/// One marker of a ChArUco board in `artuga detect-board --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CharucoMarkerReport {
    /// The marker's id.
    pub id: usize,
    /// Its corners (px): top-left, top-right, bottom-right, bottom-left as printed (OpenCV's).
    pub corners: [[f64; 2]; 4],
}

/// One image's entry in `artuga detect-board --json` for a ChArUco board (OpenCV's
/// `CharucoDetector::detectBoard`: `charucoCorners`, `charucoIds`, `markerCorners`,
/// `markerIds`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CharucoReport {
    /// The image's path as given.
    pub image: String,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Detection time (ms).
    pub time_ms: f64,
    /// `charuco`.
    pub pattern: &'static str,
    /// Squares per row (OpenCV's squaresX).
    pub squares_x: usize,
    /// Rows of squares (OpenCV's squaresY).
    pub squares_y: usize,
    /// Whether the corners found make a view (two rows and two columns of corners at least).
    pub found: bool,
    /// The ChArUco corners' ids, increasing (OpenCV's `charucoIds`).
    pub charuco_ids: Vec<usize>,
    /// Their positions (px), in the order of `charuco_ids`.
    pub charuco_corners: Vec<[f64; 2]>,
    /// The board's markers seen, by increasing id.
    pub markers: Vec<CharucoMarkerReport>,
}

impl CharucoReport {
    /// The report of one image.
    pub fn new(
        image: String,
        (width, height): (u32, u32),
        time_ms: f64,
        board: &crate::designs::board::Charuco,
        found: &crate::estimation::charuco_detect::CharucoDetection,
    ) -> CharucoReport {
        CharucoReport {
            image,
            width,
            height,
            time_ms,
            pattern: "charuco",
            squares_x: board.cols(),
            squares_y: board.rows(),
            found: found.is_view(board),
            charuco_ids: found.corner_ids.clone(),
            charuco_corners: points(&found.corners),
            markers: found
                .markers
                .iter()
                .map(|m| CharucoMarkerReport {
                    id: m.id,
                    corners: m.corners.map(|p| [p.x, p.y]),
                })
                .collect(),
        }
    }
}

/// The calibrated camera in a report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CameraReport {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Focal length in x (px).
    pub fx: f64,
    /// Focal length in y (px).
    pub fy: f64,
    /// Principal point x (px).
    pub cx: f64,
    /// Principal point y (px).
    pub cy: f64,
    /// k1, k2, p1, p2, k3.
    pub distortion: [f64; 5],
    /// The order of `distortion`.
    pub distortion_order: &'static str,
}

/// One view used by the calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewReport {
    /// The image.
    pub image: String,
    /// Its RMS reprojection error (px).
    pub rms_px: f64,
    /// M_{camera,board}'s rotation vector.
    pub rvec: [f64; 3],
    /// M_{camera,board}'s translation (m).
    pub tvec: [f64; 3],
}

/// A view the calibration dropped.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RejectedView {
    /// The image.
    pub image: String,
    /// Its RMS reprojection error (px).
    pub rms_px: f64,
    /// Why it was dropped.
    pub reason: &'static str,
}

/// The board a calibration used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoardSummary {
    /// The pattern when it is not the circle board (`checkerboard`, `aprilgrid`, `charuco`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pattern: Option<&'static str>,
    /// Circles per row, a checkerboard's or ChArUco board's inner corners per row, or an
    /// AprilGrid's grid points per row (2·tagCols).
    pub cols: usize,
    /// Rows, a checkerboard's or ChArUco board's inner corners per column, or an AprilGrid's
    /// rows of grid points (2·tagRows).
    pub rows: usize,
    /// Centre spacing, the checkerboard's or ChArUco board's square, or the AprilGrid's tag
    /// size (m).
    pub spacing_m: f64,
}

impl From<&Board> for BoardSummary {
    fn from(board: &Board) -> BoardSummary {
        let (cols, rows) = board.pattern_size();
        BoardSummary {
            pattern: match board {
                Board::Circles(_) => None,
                Board::Checker(_) => Some("checkerboard"),
                Board::AprilGrid(_) => Some("aprilgrid"),
                Board::Charuco(_) => Some("charuco"),
            },
            cols,
            rows,
            spacing_m: board.spacing_mm() / 1000.0,
        }
    }
}

/// `artuga calibrate`'s report (`--json` and `<out>.report.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// The camera.
    pub camera: CameraReport,
    /// The distortion model.
    pub model: Model,
    /// Overall RMS reprojection error (px).
    pub rms_px: f64,
    /// Standard deviation of each intrinsic, by name.
    pub std_dev: BTreeMap<String, f64>,
    /// The views used.
    pub views: Vec<ViewReport>,
    /// The views dropped (RMS above 3 × the median).
    pub rejected: Vec<RejectedView>,
    /// The images where the board was not found.
    pub not_found: Vec<String>,
    /// Share of the image's 16 × 12 cells the board's points fell in.
    pub coverage_fraction: f64,
    /// The board.
    pub board: BoardSummary,
}

impl CalibrationReport {
    /// The report of `result` over the views of `images` (empty views: board not found).
    pub fn new(
        result: &Calibration,
        board: &CircleBoard,
        images: &[String],
        views: &[Vec<Point2<f64>>],
        coverage_fraction: f64,
    ) -> CalibrationReport {
        let board = Board::Circles(board.clone());
        CalibrationReport::of(result, &board, images, views, coverage_fraction)
    }

    /// [`CalibrationReport::new`] for a board of any pattern.
    pub fn of(
        result: &Calibration,
        board: &Board,
        images: &[String],
        views: &[Vec<Point2<f64>>],
        coverage_fraction: f64,
    ) -> CalibrationReport {
        let c = &result.camera;
        CalibrationReport {
            camera: CameraReport {
                width: c.width,
                height: c.height,
                fx: c.fx,
                fy: c.fy,
                cx: c.cx,
                cy: c.cy,
                distortion: c.distortion,
                distortion_order: "k1, k2, p1, p2, k3",
            },
            model: result.model,
            rms_px: result.rms_px,
            std_dev: INTRINSIC_NAMES
                .iter()
                .zip(result.std_dev)
                .map(|(n, s)| (n.to_string(), s))
                .collect(),
            views: result
                .views
                .iter()
                .map(|v| {
                    let (r, t) = (v.camera_from_board.rvec(), v.camera_from_board.tvec());
                    ViewReport {
                        image: images[v.index].clone(),
                        rms_px: v.rms_px,
                        rvec: [r.x, r.y, r.z],
                        tvec: [t.x, t.y, t.z],
                    }
                })
                .collect(),
            rejected: result
                .rejected
                .iter()
                .map(|&(i, rms_px)| RejectedView {
                    image: images[i].clone(),
                    rms_px,
                    reason: "RMS above 3 x the median",
                })
                .collect(),
            not_found: views
                .iter()
                .zip(images)
                .filter(|(v, _)| v.is_empty())
                .map(|(_, name)| name.clone())
                .collect(),
            coverage_fraction,
            board: BoardSummary::from(board),
        }
    }
}

/// `artuga calibrate-extrinsic`'s report between two cameras (board mode).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExtrinsicReport {
    /// The transform's frames and units.
    pub transform: &'static str,
    /// M_{b,a} as a 4 × 4 matrix, row by row.
    pub matrix: [[f64; 4]; 4],
    /// Its rotation vector.
    pub rvec: [f64; 3],
    /// Its translation (m).
    pub tvec: [f64; 3],
    /// RMS reprojection error over both cameras (px).
    pub rms_px: f64,
    /// Camera a's (px).
    pub rms_a_px: f64,
    /// Camera b's (px).
    pub rms_b_px: f64,
    /// The image pairs used, (a, b).
    pub pairs_used: Vec<[String; 2]>,
}

impl ExtrinsicReport {
    /// The report of `e` over the image pairs (`images_a[i]`, `images_b[i]`).
    pub fn new(e: &Extrinsic, images_a: &[String], images_b: &[String]) -> ExtrinsicReport {
        let r = e.b_from_a.rotation.scaled_axis();
        let t = e.b_from_a.translation.vector;
        ExtrinsicReport {
            transform: "M_{b,a}: X_b = M_{b,a} X_a (camera a's frame to camera b's), metres",
            matrix: matrix_rows(&e.b_from_a),
            rvec: [r.x, r.y, r.z],
            tvec: [t.x, t.y, t.z],
            rms_px: e.rms_px,
            rms_a_px: e.rms_a_px,
            rms_b_px: e.rms_b_px,
            pairs_used: e
                .pairs
                .iter()
                .map(|&i| [images_a[i].clone(), images_b[i].clone()])
                .collect(),
        }
    }
}

/// One fitted pair of sensors in marker mode: M_{a,b} and its residuals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairReport {
    /// The transform's frames and units.
    pub transform: String,
    /// M_{a,b} as a 4 × 4 matrix, row by row.
    pub matrix: [[f64; 4]; 4],
    /// Marker positions both sensors saw.
    pub positions: usize,
    /// RMS of the centre residuals (m).
    pub rms_m: f64,
    /// Largest centre residual (m).
    pub max_m: f64,
    /// Per position, the centre residual (m).
    pub centre_residuals_m: Vec<f64>,
    /// RMS of the rotation residuals where both gave a pose (degrees).
    pub rotation_rms_deg: Option<f64>,
}

/// A sensor's entry in marker mode's `sensors` (a pair `a_from_b` has no `ref_from_sensor`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorEntry {
    /// The fit of this pair (none for the reference itself).
    #[serde(flatten)]
    pub fit: Option<PairReport>,
    /// M_{reference,sensor}, what `artuga fuse` takes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ref_from_sensor: Option<[[f64; 4]; 4]>,
}

/// `artuga calibrate-extrinsic`'s report between sensors that saw the marker (marker mode).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorsReport {
    /// The reference sensor: the first given of visual, thermal, LiDAR.
    pub reference: String,
    /// How to read the sensor entries.
    pub note: &'static str,
    /// Each sensor's entry, and each pair's `a_from_b` among the others.
    pub sensors: BTreeMap<String, SensorEntry>,
}

impl From<&SensorsCalibration> for SensorsReport {
    fn from(c: &SensorsCalibration) -> SensorsReport {
        let mut sensors = BTreeMap::new();
        sensors.insert(
            c.reference.clone(),
            SensorEntry {
                fit: None,
                ref_from_sensor: Some(matrix_rows(&nalgebra::Isometry3::identity())),
            },
        );
        for pair in &c.pairs {
            let rot: Vec<f64> = pair
                .fit
                .rotation_residuals_deg
                .iter()
                .flatten()
                .copied()
                .collect();
            let fit = PairReport {
                transform: format!(
                    "M_{{{},{}}}: X_{} = M X_{} (metres)",
                    pair.a, pair.b, pair.a, pair.b
                ),
                matrix: matrix_rows(&pair.fit.b_from_a),
                positions: pair.positions,
                rms_m: pair.fit.rms_m,
                max_m: pair
                    .fit
                    .centre_residuals_m
                    .iter()
                    .copied()
                    .fold(0.0, f64::max),
                centre_residuals_m: pair.fit.centre_residuals_m.clone(),
                rotation_rms_deg: (!rot.is_empty())
                    .then(|| (rot.iter().map(|r| r * r).sum::<f64>() / rot.len() as f64).sqrt()),
            };
            if pair.a == c.reference {
                sensors.insert(
                    pair.b.clone(),
                    SensorEntry {
                        fit: Some(fit),
                        ref_from_sensor: Some(matrix_rows(&pair.fit.b_from_a)),
                    },
                );
            } else {
                sensors.insert(
                    format!("{}_from_{}", pair.a, pair.b),
                    SensorEntry {
                        fit: Some(fit),
                        ref_from_sensor: None,
                    },
                );
            }
        }
        SensorsReport {
            reference: c.reference.clone(),
            note: "each sensor's ref_from_sensor maps its frame into the reference's; the file's sensor entries are what artuga fuse takes",
            sensors,
        }
    }
}

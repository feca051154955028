//! What `artuga detect` reports per image: the report types its `--json` serialises, and
//! pictures of the detections.

use super::Detection;
use super::DetectorConfig;
use super::radiometric::{MarkerTemperatures, marker_temperatures};
use crate::formats::radiometric::RadiometricScale;
use crate::model::camera::Camera;
use crate::model::dictionary::Dictionary;
use crate::model::image::Gray8;
use crate::model::image::Gray16;
use crate::sensing::pose::{PoseEstimate, PoseSolution, estimate_square};
use nalgebra::{Point2, Point3};
use serde::Serialize;

/// One pose solution as `--json` reports it: OpenCV's `rvec`/`tvec` of M_{camera,marker}
/// (metres) and the RMS reprojection error of the four corners.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolutionReport {
    /// Rotation vector (axis × angle, radians).
    pub rvec: [f64; 3],
    /// Translation (m).
    pub tvec: [f64; 3],
    /// RMS reprojection error of the corners (px).
    pub reprojection_error_px: f64,
}

impl From<&PoseSolution> for SolutionReport {
    fn from(s: &PoseSolution) -> SolutionReport {
        let (r, t) = (s.camera_from_marker.rvec(), s.camera_from_marker.tvec());
        SolutionReport {
            rvec: [r.x, r.y, r.z],
            tvec: [t.x, t.y, t.z],
            reprojection_error_px: s.reprojection_error_px,
        }
    }
}

/// The frame statement every reported pose carries.
pub const POSE_FRAME: &str =
    "M_{camera,marker}: OpenCV rvec/tvec, metres; marker frame x right, y up, z out of the face";

/// A marker's pose: the better IPPE solution, the mirrored one and their ambiguity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseReport {
    /// The solution with the smaller reprojection error.
    #[serde(flatten)]
    pub best: SolutionReport,
    /// The mirrored solution, when there is one.
    pub alternative: Option<SolutionReport>,
    /// best error / alternative error (0..1; near 1 = ambiguous).
    pub ambiguity: f64,
    /// The frames and units ([`POSE_FRAME`]).
    pub frame: &'static str,
}

impl From<&PoseEstimate> for PoseReport {
    fn from(p: &PoseEstimate) -> PoseReport {
        PoseReport {
            best: (&p.best).into(),
            alternative: p.alternative.as_ref().map(SolutionReport::from),
            ambiguity: p.ambiguity,
            frame: POSE_FRAME,
        }
    }
}

/// One detected marker as `artuga detect --json` reports it (`pose` is null without a camera
/// and a marker length; `temperatures` only for radiometric frames).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectionReport {
    /// Dictionary id.
    pub id: usize,
    /// Sub-pixel corners (px), OpenCV's order: top-left, top-right, bottom-right, bottom-left.
    pub corners: Vec<[f64; 2]>,
    /// Bits corrected.
    pub hamming: u32,
    /// The decoder's confidence (0..1).
    pub confidence: f64,
    /// The weakest data cell's distance from the marker's threshold, as a fraction of its
    /// contrast (about 0.5 when sharp and clean).
    pub margin: f64,
    /// Data cells too close to the threshold to count (decoded as erasures).
    pub erasures: u32,
    /// RMS distance (px) of the edge points from the fitted sides (null when unrefined).
    pub edge_residual_px: Option<f64>,
    /// Whether the marker was read light-on-dark.
    pub inverted: bool,
    /// The pose, with a camera and the marker's side.
    pub pose: Option<PoseReport>,
    /// The hot and cold cells' temperatures (radiometric frames).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub temperatures: Option<MarkerTemperatures>,
}

impl DetectionReport {
    /// The report of `d`, with its pose when one was estimated.
    pub fn new(d: &Detection, pose: Option<&PoseEstimate>) -> DetectionReport {
        DetectionReport {
            id: d.id,
            corners: d.corners.iter().map(|c| [c.x, c.y]).collect(),
            hamming: d.hamming,
            confidence: d.confidence,
            margin: d.margin,
            erasures: d.erasures,
            edge_residual_px: d.edge_residual_px,
            inverted: d.inverted,
            pose: pose.map(PoseReport::from),
            temperatures: None,
        }
    }
}

/// One image's entry in `artuga detect --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImageReport {
    /// The image's path as given.
    pub image: String,
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// Detection (and pose) time (ms).
    pub time_ms: f64,
    /// The markers found.
    pub detections: Vec<DetectionReport>,
}

/// A marker found in one image, with what the camera and a radiometric frame tell of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The detection.
    pub detection: Detection,
    /// Its pose, given a camera and the marker's side.
    pub pose: Option<PoseEstimate>,
    /// Its hot and cold cells' temperatures, given the frame's radiometric counts.
    pub temperatures: Option<MarkerTemperatures>,
}

impl Found {
    /// The detection's report.
    pub fn report(&self) -> DetectionReport {
        DetectionReport {
            temperatures: self.temperatures,
            ..DetectionReport::new(&self.detection, self.pose.as_ref())
        }
    }
}

/// What `artuga detect` does to one image: the markers of `dictionary` ([`super::detect`]),
/// each one's pose when a camera and the marker side (m) are given ([`estimate_square`]), and
/// its temperatures when the frame's radiometric counts and scale are given
/// ([`marker_temperatures`]).
pub fn measure<'a>(
    image: impl Into<crate::model::image::GrayRef<'a>>,
    dictionary: &Dictionary,
    config: &DetectorConfig,
    camera: Option<(&Camera, f64)>,
    radiometric: Option<(&Gray16, &RadiometricScale)>,
) -> Vec<Found> {
    super::detect(image, dictionary, config)
        .into_iter()
        .map(|detection| Found {
            temperatures: radiometric.and_then(|(counts, scale)| {
                marker_temperatures(
                    counts,
                    scale,
                    &detection,
                    dictionary,
                    config.decode.border_cells,
                )
            }),
            pose: camera.and_then(|(c, side_m)| estimate_square(c, &detection.corners, side_m)),
            detection,
        })
        .collect()
}

/// A 3 × 5 pixel font for the digits of ids.
const DIGITS: [[u8; 5]; 10] = [
    [0b111, 0b101, 0b101, 0b101, 0b111],
    [0b010, 0b110, 0b010, 0b010, 0b111],
    [0b111, 0b001, 0b111, 0b100, 0b111],
    [0b111, 0b001, 0b111, 0b001, 0b111],
    [0b101, 0b101, 0b111, 0b001, 0b001],
    [0b111, 0b100, 0b111, 0b001, 0b111],
    [0b111, 0b100, 0b111, 0b101, 0b111],
    [0b111, 0b001, 0b010, 0b010, 0b010],
    [0b111, 0b101, 0b111, 0b101, 0b111],
    [0b111, 0b101, 0b111, 0b001, 0b111],
];

struct Canvas {
    width: i64,
    height: i64,
    rgb: Vec<u8>,
}

impl Canvas {
    fn dot(&mut self, x: i64, y: i64, colour: [u8; 3]) {
        if x >= 0 && y >= 0 && x < self.width && y < self.height {
            let i = 3 * (y * self.width + x) as usize;
            self.rgb[i..i + 3].copy_from_slice(&colour);
        }
    }

    fn line(&mut self, a: Point2<f64>, b: Point2<f64>, colour: [u8; 3], thick: i64) {
        let steps = ((b - a).norm().ceil() as i64).clamp(1, 100_000);
        for s in 0..=steps {
            let p = a + (b - a) * (s as f64 / steps as f64);
            for dy in -thick / 2..=thick / 2 {
                for dx in -thick / 2..=thick / 2 {
                    self.dot(p.x.round() as i64 + dx, p.y.round() as i64 + dy, colour);
                }
            }
        }
    }

    fn text(&mut self, at: Point2<f64>, number: usize, scale: i64, colour: [u8; 3]) {
        let digits: Vec<usize> = number
            .to_string()
            .bytes()
            .map(|b| (b - b'0') as usize)
            .collect();
        for (k, d) in digits.iter().enumerate() {
            for (row, bits) in DIGITS[*d].iter().enumerate() {
                for col in 0..3 {
                    if bits >> (2 - col) & 1 == 1 {
                        for sy in 0..scale {
                            for sx in 0..scale {
                                self.dot(
                                    at.x as i64 + (k as i64 * 4 + col) * scale + sx,
                                    at.y as i64 + row as i64 * scale + sy,
                                    colour,
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The image with each detection drawn: green outline, red dot on corner 0 (the printed
/// top-left), the id in blue at the centre, and the pose axes (x red, y green, z blue, half a
/// side long) when known. PNG bytes.
pub fn draw(image: &Gray8, found: &[Found], camera: Option<&Camera>, side_m: f64) -> Vec<u8> {
    let mut canvas = Canvas {
        width: image.width as i64,
        height: image.height as i64,
        rgb: image.data.iter().flat_map(|&v| [v, v, v]).collect(),
    };
    let thick = ((image.width.max(image.height) / 600) as i64).max(1);
    for Found {
        detection: d, pose, ..
    } in found
    {
        for k in 0..4 {
            canvas.line(d.corners[k], d.corners[(k + 1) % 4], [0, 220, 0], thick);
        }
        let c0 = d.corners[0];
        for dy in -2 * thick..=2 * thick {
            for dx in -2 * thick..=2 * thick {
                canvas.dot(
                    c0.x.round() as i64 + dx,
                    c0.y.round() as i64 + dy,
                    [230, 0, 0],
                );
            }
        }
        let scale = ((d.side_px() / 40.0) as i64).clamp(1, 8);
        canvas.text(d.centre(), d.id, scale, [0, 80, 255]);
        if let (Some(pose), Some(camera)) = (pose, camera) {
            let m = pose.best.camera_from_marker;
            let h = side_m / 2.0;
            let origin = camera.project(&m.transform_point(&Point3::origin()));
            for (axis, colour) in [
                (Point3::new(h, 0.0, 0.0), [230, 0, 0]),
                (Point3::new(0.0, h, 0.0), [0, 200, 0]),
                (Point3::new(0.0, 0.0, h), [0, 0, 255]),
            ] {
                if let (Some(o), Some(e)) = (origin, camera.project(&m.transform_point(&axis))) {
                    canvas.line(o, e, colour, thick);
                }
            }
        }
    }
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, image.width, image.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().expect("png header");
        writer.write_image_data(&canvas.rgb).expect("png data");
    }
    bytes
}

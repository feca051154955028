//! What `artuga detect` reports per image: the JSON objects, and pictures of the detections.

use super::Detection;
use crate::model::camera::Camera;
use crate::model::image::Gray8;
use crate::sensing::pose::{PoseEstimate, PoseSolution};
use nalgebra::{Point2, Point3};

fn solution_json(s: &PoseSolution) -> serde_json::Value {
    let r = s.camera_from_marker.rvec();
    let t = s.camera_from_marker.tvec();
    serde_json::json!({
        "rvec": [r.x, r.y, r.z],
        "tvec": [t.x, t.y, t.z],
        "reprojection_error_px": s.reprojection_error_px,
    })
}

/// The JSON of one detection (`pose` is null without a camera and marker length).
pub fn detection_json(d: &Detection, pose: Option<&PoseEstimate>) -> serde_json::Value {
    let pose = pose.map(|p| {
        let mut v = solution_json(&p.best);
        v["alternative"] = p.alternative.as_ref().map_or(serde_json::Value::Null, solution_json);
        v["ambiguity"] = serde_json::json!(p.ambiguity);
        v["frame"] = serde_json::json!("M_{camera,marker}: OpenCV rvec/tvec, metres; marker frame x right, y up, z out of the face");
        v
    });
    serde_json::json!({
        "id": d.id,
        "corners": d.corners.iter().map(|c| [c.x, c.y]).collect::<Vec<_>>(),
        "hamming": d.hamming,
        "confidence": d.confidence,
        "inverted": d.inverted,
        "pose": pose,
    })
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
pub fn draw(
    image: &Gray8,
    detections: &[(Detection, Option<PoseEstimate>)],
    camera: Option<&Camera>,
    side_m: f64,
) -> Vec<u8> {
    let mut canvas = Canvas {
        width: image.width as i64,
        height: image.height as i64,
        rgb: image.data.iter().flat_map(|&v| [v, v, v]).collect(),
    };
    let thick = ((image.width.max(image.height) / 600) as i64).max(1);
    for (d, pose) in detections {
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

//! What the commands share: reading inputs (text, cameras, boards, images, lengths), the
//! per-input loop and JSON output.

use artuga::designs::board::CircleBoard;
use artuga::error::Error;
use artuga::model::camera::Camera;
use artuga::model::image::Gray8;
use nalgebra::Isometry3;
use std::path::Path;

pub fn read_text(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.display().to_string(),
        source,
    })
}

pub fn read_board(path: &Path) -> Result<CircleBoard, Error> {
    artuga::designs::board::description::parse(&path.display().to_string(), &read_text(path)?)
}

pub fn read_camera(field: &str, path: &Path) -> Result<Camera, Error> {
    artuga::formats::camera_file::parse(&path.display().to_string(), &read_text(path)?)
        .map_err(|e| Error::invalid(field, e.to_string()))
}

/// Reads an image, reporting a failure on stderr.
pub fn read_image(path: &Path) -> Option<Gray8> {
    match artuga::formats::image::read_gray(path) {
        Ok(g) => Some(g),
        Err(e) => {
            eprintln!("error: {e}");
            None
        }
    }
}

/// Reads `--length`: metres as a bare number, or a length with a unit.
pub fn length_m(text: &str) -> Result<f64, Error> {
    let bare: Result<f64, _> = text.trim().parse();
    let metres = match bare {
        Ok(v) => v,
        Err(_) => artuga::model::units::parse_length_mm("length", text)? / 1000.0,
    };
    if !(metres.is_finite() && metres > 0.0) {
        return Err(Error::invalid(
            "length",
            format!(
                "'{text}' must be a positive length (metres, e.g. 0.22, or with a unit, e.g. 22cm)"
            ),
        ));
    }
    Ok(metres)
}

pub fn matrix_json(m: &Isometry3<f64>) -> serde_json::Value {
    let h = m.to_homogeneous();
    serde_json::json!(
        (0..4)
            .map(|r| (0..4).map(|c| h[(r, c)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>()
    )
}

/// Lays a flag, when given, over a value.
pub fn overlay<T: Clone>(value: &mut T, flag: &Option<T>) {
    if let Some(v) = flag {
        *value = v.clone();
    }
}

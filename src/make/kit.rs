//! `artuga make` with no design: the default kit written into `out/`.
//!
//! For now the kit is the ArTuga paper's marker (`4x4_50` id 0, 220 mm) as print files in
//! `artuga/`; the fabrication layers, the circle board and the spatial array join it as their
//! issues land.

use super::{Made, marker};
use crate::error::Error;

/// The default kit's marker parameters: 4x4_50 id 0, 220 mm, page chosen to fit (A2).
pub fn default_marker() -> marker::MarkerParams {
    marker::MarkerParams {
        page: "auto".to_string(),
        ..marker::MarkerParams::default()
    }
}

/// Builds the default kit.
pub fn make() -> Result<Made, Error> {
    let artuga = marker::make(&default_marker())?.in_folder("artuga");
    Ok(Made {
        files: artuga.files,
        designs: artuga.designs,
    })
}

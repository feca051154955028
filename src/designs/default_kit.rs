//! `artuga make` with no design: the default kit written into `out/`.
//!
//! The ArTuga paper's marker (`4x4_50` id 0, 220 mm) as print files in `marker/` and as the
//! multi-material fabrication kit in `artuga/`, and the 4 × 11 asymmetric circle board (30 mm
//! spacing, 12 mm circles) with its heated-bed kit in `board/`, and the spatial-array paper's
//! array (nine markers on a 500 × 500 × 126 mm body) with its pose table in `array/`.

use super::{Made, marker};
use crate::designs::artuga::ArtugaParams;
use crate::designs::{array, artuga, board};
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
    let print = marker::make(&default_marker())?.in_folder("marker");
    let kit = artuga::make::make(&ArtugaParams::default())?.in_folder("artuga");
    let board = board::make::make(&board::make::BoardParams::default())?.in_folder("board");
    let array = array::make::make(&array::ArraySpec::default())?.in_folder("array");
    let mut artifacts = print.artifacts;
    let mut designs = print.designs;
    for part in [kit, board, array] {
        artifacts.extend(part.artifacts);
        designs.extend(part.designs);
    }
    Ok(Made { artifacts, designs })
}

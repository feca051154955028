//! `artuga make` with no design: the default kit written into `out/`.
//!
//! For now: the ArTuga paper's marker (`4x4_50` id 0, 220 mm) as print files in `marker/` and
//! as the multi-material fabrication kit in `artuga/`; the circle board and the spatial array
//! join it as their issues land.

use super::{Made, marker};
use crate::error::Error;
use crate::fabrication::ArtugaParams;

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
    let kit = super::artuga::make(&ArtugaParams::default())?.in_folder("artuga");
    let mut files = print.files;
    files.extend(kit.files);
    let mut designs = print.designs;
    designs.extend(kit.designs);
    Ok(Made { files, designs })
}

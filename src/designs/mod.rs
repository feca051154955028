//! `artuga make`: designs → artifacts → files in memory and a manifest
//! ([`Made::files`]), ready for [`crate::output::write_all`].
//!
//! Each design has one parameter struct that is both its template's serde type (kebab-case
//! keys, unknown keys refused, the defaults as serde defaults) and, with the `cli` feature, its
//! command-line flags (`clap::Args`, the same names), so a saved template and a command line
//! say the same thing. [`template`] reads templates; [`marker`], [`sheet`], [`artuga`],
//! [`board`] and [`array`](mod@array) build the artifacts, [`default_kit`] all of them.

pub mod array;
pub mod artuga;
pub mod board;
pub mod default_kit;
pub mod marker;
pub mod sheet;
pub mod template;

use crate::error::Error;
use crate::output::OutputFile;
use crate::output::artifact::{self, Artifact};

/// The output of a `make`: the artifacts and the description of the design(s) they came from.
#[derive(Debug, Clone)]
pub struct Made {
    /// What the design(s) produced, in the order of the files; paths relative to the output
    /// folder.
    pub artifacts: Vec<Artifact>,
    /// One entry per design: `{"kind", "folder", "parameters"}`.
    pub designs: Vec<serde_json::Value>,
}

impl Made {
    /// The files: every artifact serialised, in order, then `manifest.json` (the designs and,
    /// per file, path, format, role, material, units and byte length); see
    /// [`artifact::to_files`].
    pub fn files(&self) -> Result<Vec<OutputFile>, Error> {
        Ok(artifact::to_files(&self.artifacts, &self.designs)?)
    }

    /// The same artifacts under `folder/`, for combining designs into a kit.
    pub fn in_folder(mut self, folder: &str) -> Made {
        for a in &mut self.artifacts {
            a.path = format!("{folder}/{}", a.path);
        }
        for d in &mut self.designs {
            d["folder"] = serde_json::Value::String(folder.to_string());
        }
        self
    }
}

pub(crate) fn default_dict() -> String {
    "4x4_50".to_string()
}
pub(crate) fn one() -> usize {
    1
}
pub(crate) fn default_page() -> String {
    "A4".to_string()
}
pub(crate) fn default_dpi() -> f64 {
    300.0
}

/// Validates a raster resolution.
pub(crate) fn check_dpi(dpi: f64) -> Result<f64, Error> {
    if dpi.is_finite() && (10.0..=4800.0).contains(&dpi) {
        Ok(dpi)
    } else {
        Err(Error::invalid(
            "dpi",
            format!("{dpi} is out of range; allowed 10..=4800"),
        ))
    }
}

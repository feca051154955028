//! `artuga make`: designs → files in memory → a manifest, ready for [`crate::output::write_all`].
//!
//! Each design has one parameter struct that is both its template's serde type (kebab-case
//! keys, unknown keys refused, the defaults as serde defaults) and, with the `cli` feature, its
//! command-line flags (`clap::Args`, the same names), so a saved template and a command line
//! say the same thing. [`template`] reads templates; [`marker`], [`sheet`], [`artuga`],
//! [`board`] and [`array`](mod@array) build the files, [`default_kit`] all of them.

pub mod array;
pub mod artuga;
pub mod board;
pub mod default_kit;
pub mod marker;
pub mod sheet;
pub mod template;

use crate::error::Error;
use crate::output::{FileRole, Format, OutputFile};

/// The output of a `make`: the files and the description of the design(s) they came from.
#[derive(Debug, Clone)]
pub struct Made {
    /// The files, paths relative to the output folder.
    pub files: Vec<OutputFile>,
    /// One entry per design: `{"kind", "folder", "parameters"}`.
    pub designs: Vec<serde_json::Value>,
}

impl Made {
    /// Appends `manifest.json`: the designs and, per file, path, format, role, material, units.
    pub fn with_manifest(mut self) -> Made {
        let files: Vec<serde_json::Value> = self
            .files
            .iter()
            .map(|f| {
                serde_json::json!({
                    "path": f.path,
                    "format": f.format,
                    "role": f.role,
                    "material": f.material,
                    "units": f.units,
                    "bytes": f.bytes.len(),
                })
            })
            .collect();
        let manifest = serde_json::json!({
            "generator": format!("artuga {}", env!("CARGO_PKG_VERSION")),
            "designs": self.designs,
            "files": files,
        });
        let mut bytes = serde_json::to_vec_pretty(&manifest).expect("a JSON value serialises");
        bytes.push(b'\n');
        self.files.push(OutputFile {
            path: "manifest.json".to_string(),
            bytes,
            format: Format::Json,
            role: FileRole::Report,
            material: None,
            units: None,
        });
        self
    }

    /// The same files under `folder/`, for combining designs into a kit.
    pub fn in_folder(mut self, folder: &str) -> Made {
        for f in &mut self.files {
            f.path = format!("{folder}/{}", f.path);
        }
        for d in &mut self.designs {
            d["folder"] = serde_json::Value::String(folder.to_string());
        }
        self
    }
}

/// An output file of a design (`units` as the manifest states them).
pub(crate) fn file(
    path: String,
    bytes: Vec<u8>,
    format: Format,
    role: FileRole,
    material: Option<&str>,
    units: &str,
) -> OutputFile {
    OutputFile {
        path,
        bytes,
        format,
        role,
        material: material.map(str::to_string),
        units: Some(units.to_string()),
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

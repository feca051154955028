//! `artuga make`: designs → artifacts → files in memory and a manifest
//! ([`Made::files`]), ready for [`crate::output::write_all`].
//!
//! Each design has one parameter struct that is both its template's serde type (kebab-case
//! keys, unknown keys refused, the defaults as serde defaults) and, with the `cli` feature, its
//! command-line flags (`clap::Args`, the same names), so a saved template and a command line
//! say the same thing. [`template`] reads templates; [`marker`], [`sheet`], [`artuga`],
//! [`board`] and [`array`](mod@array) build the artifacts, [`default_kit`] all of them.

/// Declares a printed design's parameter struct (marker, sheet, ArTuga kit) with the print
/// group's fields written once here: `design` (the template's design key), `dict`, then the
/// design's `head` fields, `size`, `border`, `quiet-zone`, the `middle` fields, `format`,
/// `page`, `dpi`, and the `tail` fields, in that order (serde's error for an unknown key lists
/// them so). Each design gives the group's docs that differ (what the size, quiet zone, formats,
/// page and resolution are for it) and, in its own module, the serde default functions
/// `default_size`, `default_formats`, `default_page`, `default_dpi` (`default_dict` and `one`
/// come from this module). Every field is a template key and, with the `cli` feature, a flag.
macro_rules! printed_design {
    (
        $(#[$meta:meta])*
        pub struct $name:ident for $kind:literal {
            head { $($head:tt)* }
            size: $size_doc:literal,
            quiet_zone: $quiet_doc:literal,
            middle { $($middle:tt)* }
            format: $format_doc:literal,
            page: $page_doc:literal,
            dpi: $dpi_doc:literal,
            tail { $($tail:tt)* }
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, ::serde::Serialize, ::serde::Deserialize)]
        #[cfg_attr(feature = "cli", derive(clap::Args))]
        #[serde(rename_all = "kebab-case", deny_unknown_fields)]
        pub struct $name {
            #[doc = concat!("Which design a template describes (`\"", $kind, "\"`); ignored here.")]
            #[serde(default, skip_serializing)]
            #[cfg_attr(feature = "cli", arg(skip))]
            pub design: Option<String>,
            /// Dictionary name (see `artuga dict list`) or dictionary file path.
            #[serde(default = "default_dict")]
            #[cfg_attr(feature = "cli", arg(long))]
            pub dict: String,
            $($head)*
            #[doc = $size_doc]
            #[serde(default = "default_size")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub size: String,
            /// Black border width in cells.
            #[serde(default = "one")]
            #[cfg_attr(feature = "cli", arg(long))]
            pub border: usize,
            #[doc = $quiet_doc]
            #[serde(default = "one")]
            #[cfg_attr(feature = "cli", arg(long))]
            pub quiet_zone: usize,
            $($middle)*
            #[doc = $format_doc]
            #[serde(default = "default_formats")]
            #[cfg_attr(feature = "cli", arg(long))]
            pub format: $crate::output::artifact::FormatList,
            #[doc = $page_doc]
            #[serde(default = "default_page")]
            #[cfg_attr(feature = "cli", arg(long))]
            pub page: String,
            #[doc = $dpi_doc]
            #[serde(default = "default_dpi")]
            #[cfg_attr(feature = "cli", arg(long))]
            pub dpi: f64,
            $($tail)*
        }

        impl Default for $name {
            fn default() -> $name {
                ::toml::from_str("").expect("every field has a default")
            }
        }
    };
}

pub mod array;
pub mod artuga;
pub mod board;
pub mod default_kit;
pub mod manifest;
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

/// A design `make` writes from its parameters (a template's or the flags').
pub trait Design: serde::de::DeserializeOwned + serde::Serialize + Default {
    /// The template's `design` key.
    const KIND: template::DesignKind;
    /// Its files.
    fn make(&self) -> Result<Made, Error>;
    /// Its default output folder, under `out/`.
    fn folder(&self, made: &Made) -> String;
}

impl Design for marker::MarkerParams {
    const KIND: template::DesignKind = template::DesignKind::Marker;
    fn make(&self) -> Result<Made, Error> {
        marker::make(self)
    }
    fn folder(&self, made: &Made) -> String {
        format!("marker-{}-{}", dict_label(made), self.id)
    }
}

impl Design for sheet::SheetParams {
    const KIND: template::DesignKind = template::DesignKind::Sheet;
    fn make(&self) -> Result<Made, Error> {
        sheet::make(self)
    }
    fn folder(&self, made: &Made) -> String {
        format!("sheet-{}", dict_label(made))
    }
}

impl Design for artuga::ArtugaParams {
    const KIND: template::DesignKind = template::DesignKind::Artuga;
    fn make(&self) -> Result<Made, Error> {
        artuga::make::make(self)
    }
    fn folder(&self, made: &Made) -> String {
        format!("artuga-{}-{}", dict_label(made), self.id)
    }
}

impl Design for board::make::BoardParams {
    const KIND: template::DesignKind = template::DesignKind::Board;
    fn make(&self) -> Result<Made, Error> {
        board::make::make(self)
    }
    fn folder(&self, _: &Made) -> String {
        if self.pattern == "checkerboard" {
            return format!(
                "checkerboard-{}",
                self.squares
                    .as_deref()
                    .unwrap_or("10x7")
                    .to_ascii_lowercase()
            );
        }
        if self.pattern == "aprilgrid" {
            return format!(
                "aprilgrid-{}",
                self.tags.as_deref().unwrap_or("6x6").to_ascii_lowercase()
            );
        }
        if self.pattern == "charuco" {
            return format!(
                "charuco-{}",
                self.squares
                    .as_deref()
                    .unwrap_or("5x7")
                    .to_ascii_lowercase()
            );
        }
        format!("board-{}x{}", self.cols, self.rows)
    }
}

impl Design for array::ArraySpec {
    const KIND: template::DesignKind = template::DesignKind::Array;
    fn make(&self) -> Result<Made, Error> {
        array::make::make(self)
    }
    fn folder(&self, _: &Made) -> String {
        // Not "array": that is the default kit's folder for its array (out/array).
        format!("array-{}", crate::output::file_name_part(&self.dict))
    }
}

/// The dictionary name recorded in a design entry, for default folder names.
fn dict_label(made: &Made) -> String {
    made.designs
        .first()
        .and_then(|d| d["parameters"]["dictionary"].as_str())
        .map_or_else(|| "custom".to_string(), crate::output::file_name_part)
}

/// What `make` builds from a design's parameters given as a JSON object with a template's
/// keys (kebab-case; `source` names them in errors): the files and their default folder under
/// `out/` (`out` itself for the default kit, which takes no parameters).
pub fn make_from_value(
    kind: template::DesignKind,
    source: &str,
    params: serde_json::Value,
) -> Result<(Made, String), Error> {
    use template::DesignKind as K;
    fn build<T: Design>(source: &str, params: serde_json::Value) -> Result<(Made, String), Error> {
        let params: T = serde_path_to_error::deserialize(params).map_err(|e| {
            let path = e.path().to_string();
            let field = if path == "." {
                "parameters".to_string()
            } else {
                path
            };
            Error::invalid(field, format!("{source}: {}", e.into_inner()))
        })?;
        let made = params.make()?;
        let folder = params.folder(&made);
        Ok((made, folder))
    }
    match kind {
        K::Marker => build::<marker::MarkerParams>(source, params),
        K::Sheet => build::<sheet::SheetParams>(source, params),
        K::Artuga => build::<artuga::ArtugaParams>(source, params),
        K::Board => build::<board::make::BoardParams>(source, params),
        K::Array => build::<array::ArraySpec>(source, params),
        K::Kit => {
            if params.as_object().is_some_and(|o| !o.is_empty()) {
                return Err(Error::invalid(
                    "parameters",
                    format!("{source}: the default kit takes no parameters"),
                ));
            }
            Ok((default_kit::make()?, String::new()))
        }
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

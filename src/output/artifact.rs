//! The seam between designs and files: what a design produces ([`Artifact`]s: drawings, pages,
//! meshes, tables) and the one function that turns them into [`OutputFile`]s, [`to_files`].
//!
//! Designs build artifacts and never call an exporter; [`to_files`] serialises each artifact
//! with the exporter of its [`Content`] (SVG, DXF, PNG, PDF, STL, or bytes already written),
//! in order, and appends `manifest.json`, which lists every file with its byte length.

use crate::output::drawing::Drawing;
use crate::output::export;
use crate::output::export::png::PngError;
use crate::output::solid::Mesh;
use crate::output::{FileRole, Format, OutputFile};

/// A drawing with a resolution it can be rasterised at (checked when made).
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    drawing: Drawing,
    dpi: f64,
}

impl Raster {
    /// The drawing at `dpi`, or why it cannot be rasterised (the error the PNG writer gives).
    pub fn new(drawing: Drawing, dpi: f64) -> Result<Raster, PngError> {
        export::png::check_size(&drawing, dpi)?;
        Ok(Raster { drawing, dpi })
    }

    /// The drawing.
    pub fn drawing(&self) -> &Drawing {
        &self.drawing
    }

    /// The resolution (dots per inch).
    pub fn dpi(&self) -> f64 {
        self.dpi
    }
}

/// What an artifact holds, before it is serialised.
#[derive(Debug, Clone, PartialEq)]
pub enum Content {
    /// A drawing, written as SVG.
    Svg(Drawing),
    /// A drawing, written as DXF (AutoCAD R2000).
    Dxf(Drawing),
    /// A drawing rasterised to PNG.
    Png(Raster),
    /// Print pages, written as one PDF.
    Pdf {
        /// The document's title.
        title: String,
        /// The pages, in order.
        pages: Vec<Drawing>,
    },
    /// A mesh, written as binary STL.
    Stl {
        /// The mesh (mm).
        mesh: Mesh,
        /// The solid's name in the STL header.
        name: String,
    },
    /// Bytes already serialised: tables and reports (JSON, YAML, CSV).
    Bytes {
        /// The file's contents.
        bytes: Vec<u8>,
        /// Their format.
        format: Format,
    },
}

impl Content {
    /// A value as JSON, pretty-printed with a final newline.
    pub fn json(value: &impl serde::Serialize) -> Content {
        Content::Bytes {
            bytes: json_bytes(value),
            format: Format::Json,
        }
    }

    /// The file format it is written in.
    pub fn format(&self) -> Format {
        match self {
            Content::Svg(_) => Format::Svg,
            Content::Dxf(_) => Format::Dxf,
            Content::Png(_) => Format::Png,
            Content::Pdf { .. } => Format::Pdf,
            Content::Stl { .. } => Format::Stl,
            Content::Bytes { format, .. } => *format,
        }
    }

    /// The units of its coordinates: drawings and meshes are in mm, rasters in px; bytes have
    /// none of their own (their artifact states them).
    pub fn units(&self) -> Option<&'static str> {
        match self {
            Content::Svg(_) | Content::Dxf(_) | Content::Pdf { .. } | Content::Stl { .. } => {
                Some("mm")
            }
            Content::Png(_) => Some("px"),
            Content::Bytes { .. } => None,
        }
    }

    /// The file's bytes, written by the exporter of its format.
    fn to_bytes(&self) -> Result<Vec<u8>, PngError> {
        Ok(match self {
            Content::Svg(drawing) => export::svg::to_svg(drawing).into_bytes(),
            Content::Dxf(drawing) => export::dxf::to_dxf(drawing),
            Content::Png(raster) => export::png::to_png(&raster.drawing, raster.dpi)?,
            Content::Pdf { title, pages } => export::pdf::to_pdf(title, pages),
            Content::Stl { mesh, name } => export::stl::to_stl(mesh, name),
            Content::Bytes { bytes, .. } => bytes.clone(),
        })
    }
}

/// A value as JSON, pretty-printed with a final newline.
fn json_bytes(value: &impl serde::Serialize) -> Vec<u8> {
    let mut bytes = serde_json::to_vec_pretty(value).expect("the value serialises as JSON");
    bytes.push(b'\n');
    bytes
}

/// One file a design produces: where it goes, what it holds, and what the manifest says of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Artifact {
    /// Path relative to the output folder (`/`-separated).
    pub path: String,
    /// What the file holds.
    pub content: Content,
    /// What it is for.
    pub role: FileRole,
    /// The material it is for, where there is one.
    pub material: Option<String>,
    /// Units of its coordinates (`mm`, `px`, `m` …), where it has any.
    pub units: Option<String>,
}

impl Artifact {
    /// An artifact with no material and the units of its content ([`Content::units`]).
    pub fn new(path: impl Into<String>, content: Content, role: FileRole) -> Artifact {
        Artifact {
            path: path.into(),
            units: content.units().map(str::to_string),
            content,
            role,
            material: None,
        }
    }

    /// The same, for a material.
    pub fn material(mut self, material: &str) -> Artifact {
        self.material = Some(material.to_string());
        self
    }

    /// The same, with these units.
    pub fn units(mut self, units: &str) -> Artifact {
        self.units = Some(units.to_string());
        self
    }
}

/// The files of `artifacts`, in their order, then `manifest.json`: the generator, `designs`
/// (one entry per design, as the designs describe themselves) and, per file, path, format, role,
/// material, units and byte length.
pub fn to_files(
    artifacts: &[Artifact],
    designs: &[serde_json::Value],
) -> Result<Vec<OutputFile>, PngError> {
    let mut files = artifacts
        .iter()
        .map(|a| {
            Ok(OutputFile {
                path: a.path.clone(),
                bytes: a.content.to_bytes()?,
                format: a.content.format(),
                role: a.role,
                material: a.material.clone(),
                units: a.units.clone(),
            })
        })
        .collect::<Result<Vec<_>, PngError>>()?;
    let listed: Vec<serde_json::Value> = files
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
        "designs": designs,
        "files": listed,
    });
    files.push(OutputFile {
        path: "manifest.json".to_string(),
        bytes: json_bytes(&manifest),
        format: Format::Json,
        role: FileRole::Report,
        material: None,
        units: None,
    });
    Ok(files)
}

/// Why a format list was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FormatError {
    /// A format the design cannot be written in.
    #[error("format: '{item}' is not a format of this design; allowed: {allowed}")]
    Unknown {
        /// The format as given (lower case).
        item: String,
        /// The design's formats, comma-separated.
        allowed: String,
    },
    /// An empty list.
    #[error("format: no format given; allowed: {allowed}")]
    None {
        /// The design's formats, comma-separated.
        allowed: String,
    },
}

/// A list of formats, written `"svg,pdf"` or `["svg", "pdf"]` in a template.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum FormatList {
    /// Comma-separated.
    Text(String),
    /// A TOML array.
    List(Vec<String>),
}

/// A list as given on a command line (`--format svg,pdf`).
impl From<String> for FormatList {
    fn from(text: String) -> FormatList {
        FormatList::Text(text)
    }
}

impl FormatList {
    /// The formats, checked against `allowed`, in the order given, without repeats.
    pub fn resolve(&self, allowed: &[&str]) -> Result<Vec<String>, FormatError> {
        let items: Vec<String> = match self {
            FormatList::Text(t) => t
                .split(',')
                .map(|s| s.trim().to_ascii_lowercase())
                .collect(),
            FormatList::List(l) => l.iter().map(|s| s.trim().to_ascii_lowercase()).collect(),
        };
        let mut out: Vec<String> = Vec::new();
        for item in items.into_iter().filter(|s| !s.is_empty()) {
            if !allowed.contains(&item.as_str()) {
                return Err(FormatError::Unknown {
                    item,
                    allowed: allowed.join(", "),
                });
            }
            if !out.contains(&item) {
                out.push(item);
            }
        }
        if out.is_empty() {
            return Err(FormatError::None {
                allowed: allowed.join(", "),
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Region;
    use crate::output::drawing::{Item, Role, Tone};

    fn square(mm: f64) -> Drawing {
        let mut d = Drawing::new(mm, mm, "square");
        d.layer("print", Role::Print).items.push(Item::Region {
            region: Region::rectangle(0.0, 0.0, mm, mm),
            fill: Tone::Black,
        });
        d
    }

    #[test]
    fn a_raster_is_refused_when_made_with_the_png_writers_error() {
        let d = square(100.0);
        let error = Raster::new(d.clone(), 10_000.0).unwrap_err();
        assert_eq!(error, export::png::to_png(&d, 10_000.0).unwrap_err());
        assert!(Raster::new(d, 300.0).is_ok());
    }

    #[test]
    fn files_keep_the_artifacts_order_and_the_manifest_lists_them_last() {
        let d = square(20.0);
        let artifacts = vec![
            Artifact::new(
                "a.png",
                Content::Png(Raster::new(d.clone(), 72.0).unwrap()),
                FileRole::Print,
            ),
            Artifact::new("b/c.svg", Content::Svg(d.clone()), FileRole::Cut).material("cork"),
            Artifact::new("t.json", Content::json(&[1, 2]), FileRole::Table).units("m"),
            Artifact::new(
                "p.pdf",
                Content::Pdf {
                    title: "p".into(),
                    pages: vec![d.clone()],
                },
                FileRole::Print,
            ),
        ];
        let designs = [serde_json::json!({"kind": "test"})];
        let files = to_files(&artifacts, &designs).unwrap();
        let paths: Vec<&str> = files.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(
            paths,
            ["a.png", "b/c.svg", "t.json", "p.pdf", "manifest.json"]
        );
        assert_eq!(files[0].bytes, export::png::to_png(&d, 72.0).unwrap());
        assert_eq!(files[1].bytes, export::svg::to_svg(&d).into_bytes());
        assert_eq!(files[2].bytes, b"[\n  1,\n  2\n]\n");
        assert_eq!(files[3].bytes, export::pdf::to_pdf("p", &[d]));
        let units: Vec<Option<&str>> = files.iter().map(|f| f.units.as_deref()).collect();
        assert_eq!(units, [Some("px"), Some("mm"), Some("m"), Some("mm"), None]);
        assert_eq!(files[1].material.as_deref(), Some("cork"));
        let manifest: serde_json::Value = serde_json::from_slice(&files[4].bytes).unwrap();
        assert_eq!(manifest["designs"][0]["kind"], "test");
        for (entry, file) in manifest["files"].as_array().unwrap().iter().zip(&files) {
            assert_eq!(entry["path"], file.path.as_str());
            assert_eq!(entry["bytes"], file.bytes.len());
        }
        assert_eq!(manifest["files"].as_array().unwrap().len(), 4);
        assert_eq!(manifest["files"][0]["format"], "png");
    }
}

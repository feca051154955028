//! The ArTuga marker as built: pieces of aluminium, cork and tape on a heated bed, their cut
//! geometry (kerf, fit, inset), nesting on stock sheets, the design-rule check and the bill of
//! materials.
//!
//! **Frames and units.** Pieces live in the *plate frame*: millimetres, origin at the marker
//! centre, x right, y up (the marker frame of [`crate::model::marker`]); z is up out of the plate,
//! with the heated bed's top at z = 0. Drawings of the plate put its lower-left corner (the
//! quiet zone's) at the drawing origin.
//!
//! **Kerf.** Cut files are nominal unless a kerf is given for that material; then every part
//! grows by kerf/2 (holes shrink by kerf/2) so that the part comes out nominal after the beam
//! has burnt its kerf. `fit` moves every aluminium edge inward for a slip fit into its cork
//! neighbours; `tape-inset` keeps the tape that far inside its aluminium piece.

pub mod artifacts;
pub mod drc;
pub mod make;
pub mod nesting;
pub mod pieces;
pub mod polygon;

use crate::designs::{default_dict, one};
use crate::error::Error;
use crate::model::dictionary::resolve as resolve_dictionary;
use crate::model::marker::Marker;
use crate::model::units::{
    display_mm, format_mm, parse_clearance_mm, parse_length_mm, parse_size_mm,
};
use crate::output::artifact::FormatList;
use pieces::{Material, Piece};
use serde::Deserialize;

printed_design! {
    /// Parameters of the ArTuga kit: the keys of a `design = "artuga"` template and, with the `cli`
    /// feature, the flags of `artuga make artuga` (the same names, kebab-case). A key left out takes
    /// its serde default, which `artuga make artuga --help` shows (the default kit is the paper's
    /// marker, 4x4_50 id 0, 220 mm).
    pub struct ArtugaParams for "artuga" {
        head {
            /// Marker id.
            #[serde(default)]
            #[cfg_attr(feature = "cli", arg(long))]
            pub id: usize,
        }
        size: " Outer edge of the black border with a unit: mm, cm, m, in.",
        quiet_zone: " Aluminium quiet-zone frame around the border, in cells.",
        middle {
            /// Kerf of the cork cutter; given, cork parts grow by kerf/2; not given, the cork files are
            /// nominal and 0.3 mm is assumed for gaps and rules.
            #[serde(default)]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub kerf_cork: Option<String>,
            /// Kerf of the aluminium cutter; given, parts grow by kerf/2; not given, the files are
            /// nominal and 0.1 mm (fibre laser) is assumed.
            #[serde(default)]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub kerf_aluminium: Option<String>,
            /// Inward move of every aluminium edge for a slip fit into its cork neighbours.
            #[serde(default = "zero")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub fit: String,
            /// How far the tape stays inside its aluminium piece.
            #[serde(default = "default_inset")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub tape_inset: String,
            /// Cork thickness.
            #[serde(default = "six")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub cork_thickness: String,
            /// Aluminium thickness (the default is flush with the cork).
            #[serde(default = "six")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub aluminium_thickness: String,
            /// Tape thickness, for the models.
            #[serde(default = "default_tape_thickness")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub tape_thickness: String,
            /// Tape roll width; wider tape areas are cut into strips.
            #[serde(default = "default_roll")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub tape_roll_width: String,
            /// Heated bed size WxH.
            #[serde(default = "default_bed")]
            #[cfg_attr(feature = "cli", arg(long))]
            pub bed: String,
            /// Bed set-point in degrees Celsius (cork's service limit is about 105 °C).
            #[serde(default = "default_bed_temperature")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub bed_temperature: f64,
            /// Still air and surroundings in degrees Celsius, for the thermal-contrast rule.
            #[serde(default = "default_ambient_temperature")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub ambient_temperature: f64,
            /// The thermal camera's NETD in kelvin, for the thermal-contrast rule (the paper's FLIR Boson 640:
            /// NETD < 40 mK, SENSORS.md).
            #[serde(default = "default_camera_netd")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub camera_netd: f64,
            /// Stock sheet size WxH for nesting.
            #[serde(default = "default_sheet")]
            #[cfg_attr(feature = "cli", arg(long))]
            pub sheet: String,
            /// The shop's minimum feature.
            #[serde(default = "default_min_feature")]
            #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
            pub min_feature: String,
        }
        format: " Formats, comma-separated: svg, dxf, pdf, stl, png (previews).",
        page: " PDF page: auto (the smallest A-size holding the 1:1 plate; beyond A0, fit), A4, A3, A2, A1, A0, Letter, WxHmm.",
        dpi: " Preview PNG resolution in dots per inch.",
        tail {
            /// Treat design-rule warnings as errors.
            #[serde(default)]
            #[cfg_attr(feature = "cli", arg(long))]
            pub strict: bool,
        }
    }
}

fn default_size() -> String {
    "220mm".into()
}
fn zero() -> String {
    "0mm".into()
}
fn default_inset() -> String {
    "0.5mm".into()
}
fn six() -> String {
    "6mm".into()
}
fn default_tape_thickness() -> String {
    "0.2mm".into()
}
fn default_roll() -> String {
    "100mm".into()
}
fn default_bed() -> String {
    "300x300mm".into()
}
fn default_bed_temperature() -> f64 {
    90.0
}
fn default_ambient_temperature() -> f64 {
    20.0
}
fn default_camera_netd() -> f64 {
    0.04
}
fn default_sheet() -> String {
    "600x400mm".into()
}
fn default_min_feature() -> String {
    "1mm".into()
}
fn default_formats() -> FormatList {
    FormatList::Text("svg,dxf,pdf,stl,png".into())
}
fn default_page() -> String {
    "auto".into()
}
fn default_dpi() -> f64 {
    100.0
}

/// The formats the kit can be written in.
pub const KIT_FORMATS: [&str; 5] = ["svg", "dxf", "pdf", "stl", "png"];

/// Kerf assumed for cork when none is given (CO₂ laser on cork, 0.25–0.4 mm).
pub const DEFAULT_KERF_CORK_MM: f64 = 0.3;
/// Kerf assumed for aluminium when none is given (fibre laser, ~0.08 mm).
pub const DEFAULT_KERF_ALUMINIUM_MM: f64 = 0.1;

/// The validated numbers of a kit's stack: cutters, materials, bed, stock (the design itself is
/// the kit's [`pieces::Plate`]).
#[derive(Debug, Clone)]
pub struct Stack {
    /// Whether the aluminium is covered by retroreflective tape (bright to a LiDAR); without,
    /// its top is painted matte white (the same LWIR emissivity, 0.95) and the kit has no tape
    /// layer.
    pub tape: bool,
    /// Cork kerf (mm) and whether the cut files compensate it.
    pub kerf_cork_mm: (f64, bool),
    /// Aluminium kerf (mm) and whether the cut files compensate it.
    pub kerf_aluminium_mm: (f64, bool),
    /// Aluminium slip-fit clearance per edge (mm).
    pub fit_mm: f64,
    /// Tape inset (mm).
    pub tape_inset_mm: f64,
    /// Cork thickness (mm).
    pub cork_thickness_mm: f64,
    /// Aluminium thickness (mm).
    pub aluminium_thickness_mm: f64,
    /// Tape thickness (mm).
    pub tape_thickness_mm: f64,
    /// Tape roll width (mm).
    pub roll_width_mm: f64,
    /// Heated bed (mm).
    pub bed_mm: (f64, f64),
    /// Bed set-point (°C).
    pub bed_temperature_c: f64,
    /// Still air and surroundings (°C).
    pub ambient_c: f64,
    /// The thermal camera's NETD (K).
    pub camera_netd_k: f64,
    /// Stock sheet (mm).
    pub sheet_mm: (f64, f64),
    /// Minimum feature (mm).
    pub min_feature_mm: f64,
    /// Half-side of the aluminium bridge square at checkerboard vertices (mm): the larger kerf (at least
    /// 0.05 mm, at most a quarter cell).
    pub corner_gap_mm: f64,
}

/// The stack's keys as given (a kit's parameters: [`ArtugaParams`], or a board's), before
/// [`Stack::build`] checks them; each error names its key.
#[derive(Debug, Clone, Copy)]
pub struct StackInput<'a> {
    /// `kerf-cork`.
    pub kerf_cork: &'a Option<String>,
    /// `kerf-aluminium`.
    pub kerf_aluminium: &'a Option<String>,
    /// `fit`.
    pub fit: &'a str,
    /// With tape: `tape-inset`, `tape-thickness`, `tape-roll-width`; `None`: painted aluminium.
    pub tape: Option<(&'a str, &'a str, &'a str)>,
    /// `cork-thickness`.
    pub cork_thickness: &'a str,
    /// `aluminium-thickness`.
    pub aluminium_thickness: &'a str,
    /// `bed`.
    pub bed: &'a str,
    /// `bed-temperature` (°C).
    pub bed_temperature: f64,
    /// `ambient-temperature` (°C).
    pub ambient_temperature: f64,
    /// `camera-netd` (K).
    pub camera_netd: f64,
    /// `sheet`.
    pub sheet: &'a str,
    /// `min-feature`.
    pub min_feature: &'a str,
    /// The flag that makes the cells larger, for the advice in range errors (`--size`).
    pub enlarge: &'a str,
}

fn range_error(field: &str, value: f64, allowed: &str) -> Error {
    Error::invalid(
        field,
        format!(
            "{} mm is out of range; allowed {allowed}",
            display_mm(value)
        ),
    )
}

/// A cutter's kerf (mm) and whether the cut files compensate it: given, 0 ≤ kerf < 5 mm and
/// compensated; not given, `assumed` for the gaps and rules, and nominal files. Shared by the
/// ArTuga kit and the board's heated-bed kit.
pub(crate) fn kerf_mm(
    field: &str,
    given: &Option<String>,
    assumed: f64,
) -> Result<(f64, bool), Error> {
    match given {
        None => Ok((assumed, false)),
        Some(text) => {
            let k = parse_clearance_mm(field, text)?;
            if k >= 5.0 {
                return Err(range_error(field, k, "0 ≤ kerf < 5 mm"));
            }
            Ok((k, true))
        }
    }
}

/// The narrowest tape roll (mm): retroreflective tape is sold from about 6 mm wide.
pub const MIN_ROLL_WIDTH_MM: f64 = 1.0;

/// A plate's thickness (mm): 0 < thickness ≤ 100 mm.
pub(crate) fn thickness_mm(field: &str, text: &str) -> Result<f64, Error> {
    let t = parse_length_mm(field, text)?;
    if t > 100.0 {
        return Err(range_error(field, t, "0 < thickness ≤ 100 mm"));
    }
    Ok(t)
}

impl ArtugaParams {
    /// The printed marker of these parameters (dictionary, id, side, border, quiet zone), as a
    /// plain marker without the stack.
    pub fn marker(&self) -> Result<Marker, Error> {
        let dictionary = resolve_dictionary(&self.dict)?;
        let side = parse_length_mm("size", &self.size)?;
        Ok(Marker::new(
            dictionary,
            self.id,
            side,
            self.border,
            self.quiet_zone,
        )?)
    }
}

impl Stack {
    /// Validates an ArTuga kit's parameters into numbers; every error names its field.
    pub fn new(p: &ArtugaParams) -> Result<Stack, Error> {
        Stack::build(
            &StackInput {
                kerf_cork: &p.kerf_cork,
                kerf_aluminium: &p.kerf_aluminium,
                fit: &p.fit,
                tape: Some((&p.tape_inset, &p.tape_thickness, &p.tape_roll_width)),
                cork_thickness: &p.cork_thickness,
                aluminium_thickness: &p.aluminium_thickness,
                bed: &p.bed,
                bed_temperature: p.bed_temperature,
                ambient_temperature: p.ambient_temperature,
                camera_netd: p.camera_netd,
                sheet: &p.sheet,
                min_feature: &p.min_feature,
                enlarge: "--size",
            },
            p.marker()?.cell_mm(),
        )
    }

    /// Validates a stack's keys for a design whose characteristic cell is `cell` mm (the fit,
    /// the tape inset and the corner bridges are bounded by it); every error names its key.
    pub fn build(p: &StackInput, cell: f64) -> Result<Stack, Error> {
        let kerf_cork_mm = kerf_mm("kerf-cork", p.kerf_cork, DEFAULT_KERF_CORK_MM)?;
        let kerf_aluminium_mm = kerf_mm(
            "kerf-aluminium",
            p.kerf_aluminium,
            DEFAULT_KERF_ALUMINIUM_MM,
        )?;
        let fit_mm = parse_clearance_mm("fit", p.fit)?;
        if fit_mm >= cell / 4.0 {
            return Err(range_error(
                "fit",
                fit_mm,
                &format!(
                    "0 ≤ fit < a quarter cell ({} mm; or a larger {})",
                    display_mm(cell / 4.0),
                    p.enlarge
                ),
            ));
        }
        let (tape_inset, tape_thickness, tape_roll_width) = p.tape.unwrap_or(("0mm", "0mm", "0mm"));
        let tape_inset_mm = parse_clearance_mm("tape-inset", tape_inset)?;
        if tape_inset_mm >= cell / 2.0 {
            return Err(range_error(
                "tape-inset",
                tape_inset_mm,
                &format!(
                    "0 ≤ inset < half a cell ({} mm; or a larger {})",
                    display_mm(cell / 2.0),
                    p.enlarge
                ),
            ));
        }
        let cork_thickness_mm = thickness_mm("cork-thickness", p.cork_thickness)?;
        let aluminium_thickness_mm = thickness_mm("aluminium-thickness", p.aluminium_thickness)?;
        let (tape_thickness_mm, roll_width_mm) = match p.tape {
            Some(_) => (
                thickness_mm("tape-thickness", tape_thickness)?,
                parse_length_mm("tape-roll-width", tape_roll_width)?,
            ),
            None => (0.0, f64::INFINITY),
        };
        let bed_mm = parse_size_mm("bed", p.bed)?;
        let sheet_mm = parse_size_mm("sheet", p.sheet)?;
        let min_feature_mm = parse_length_mm("min-feature", p.min_feature)?;
        // A roll narrower than the smallest feature cannot be laid, and each millimetre less
        // is more strips (the strip count is the plate over the roll width).
        let narrowest_roll_mm = min_feature_mm.max(MIN_ROLL_WIDTH_MM);
        if roll_width_mm < narrowest_roll_mm {
            return Err(range_error(
                "tape-roll-width",
                roll_width_mm,
                &format!(
                    "≥ {} mm (the larger of {MIN_ROLL_WIDTH_MM} mm and min-feature)",
                    display_mm(narrowest_roll_mm)
                ),
            ));
        }
        if !p.bed_temperature.is_finite() || !(-40.0..=300.0).contains(&p.bed_temperature) {
            return Err(Error::invalid(
                "bed-temperature",
                format!(
                    "{} °C is out of range; allowed -40..=300 °C",
                    p.bed_temperature
                ),
            ));
        }
        if !p.ambient_temperature.is_finite() || !(-40.0..=60.0).contains(&p.ambient_temperature) {
            return Err(Error::invalid(
                "ambient-temperature",
                format!(
                    "{} °C is out of range; allowed -40..=60 °C",
                    p.ambient_temperature
                ),
            ));
        }
        if !p.camera_netd.is_finite() || !(0.001..=1.0).contains(&p.camera_netd) {
            return Err(Error::invalid(
                "camera-netd",
                format!(
                    "{} K is out of range; allowed 0.001..=1 K (FLIR Boson 640: 0.04)",
                    p.camera_netd
                ),
            ));
        }
        // A kerf of half a cell or more is a design-rule error (`kerf-feature`); the geometry
        // is still built, with the gap held below a quarter cell, so that the rule can say so.
        let corner_gap_mm = kerf_cork_mm
            .0
            .max(kerf_aluminium_mm.0)
            .max(0.05)
            .min(cell / 4.0);
        Ok(Stack {
            tape: p.tape.is_some(),
            kerf_cork_mm,
            kerf_aluminium_mm,
            fit_mm,
            tape_inset_mm,
            cork_thickness_mm,
            aluminium_thickness_mm,
            tape_thickness_mm,
            roll_width_mm,
            bed_mm,
            bed_temperature_c: p.bed_temperature,
            ambient_c: p.ambient_temperature,
            camera_netd_k: p.camera_netd,
            sheet_mm,
            min_feature_mm,
            corner_gap_mm,
        })
    }

    /// Kerf (mm) of a material's cutter; tape is plotted with a blade (no kerf).
    pub fn kerf_mm(&self, material: Material) -> f64 {
        match material {
            Material::Cork => self.kerf_cork_mm.0,
            Material::Aluminium => self.kerf_aluminium_mm.0,
            Material::Tape => 0.0,
        }
    }

    /// Outward move of the cut path of a material's parts: kerf/2 when compensated, minus the
    /// fit for aluminium.
    pub fn cut_offset_mm(&self, material: Material) -> f64 {
        match material {
            Material::Cork => {
                if self.kerf_cork_mm.1 {
                    self.kerf_cork_mm.0 / 2.0
                } else {
                    0.0
                }
            }
            Material::Aluminium => {
                let k = if self.kerf_aluminium_mm.1 {
                    self.kerf_aluminium_mm.0 / 2.0
                } else {
                    0.0
                };
                k - self.fit_mm
            }
            Material::Tape => 0.0,
        }
    }
}

/// One material's pieces with their cut outlines.
#[derive(Debug, Clone)]
pub struct Layer {
    /// The material.
    pub material: Material,
    /// Nominal pieces, numbered.
    pub pieces: Vec<Piece>,
    /// Per piece, the outline to cut (kerf, fit applied), same order as `pieces`.
    pub cut: Vec<Vec<crate::model::geometry::Region>>,
}

/// The whole kit: stack, plate, the layers, nesting and rule findings.
#[derive(Debug, Clone)]
pub struct Kit {
    /// Validated numbers.
    pub stack: Stack,
    /// The design as two tones on a grid.
    pub plate: pieces::Plate,
    /// The marker of an ArTuga kit; `None` for a board's kit.
    pub marker: Option<Marker>,
    /// Aluminium, cork, and tape when the stack has it (in that order).
    pub layers: Vec<Layer>,
    /// Per layer, per piece, its sheet placement.
    pub placements: Vec<Vec<nesting::Placement>>,
    /// Design-rule findings.
    pub findings: Vec<drc::Finding>,
}

impl Kit {
    /// Builds the ArTuga kit (geometry, nesting, DRC). Errors are bad input; DRC errors are
    /// findings.
    pub fn new(params: &ArtugaParams) -> Result<Kit, Error> {
        let marker = params.marker()?;
        let mut kit = Kit::of_plate(Stack::new(params)?, pieces::Plate::of_marker(&marker))?;
        kit.marker = Some(marker);
        Ok(kit)
    }

    /// Builds the kit of any plate on a stack (geometry, nesting, DRC): a board's kit.
    pub fn of_plate(stack: Stack, plate: pieces::Plate) -> Result<Kit, Error> {
        let (aluminium, cork) = pieces::plate_pieces(&plate, stack.corner_gap_mm);
        let tape = stack
            .tape
            .then(|| pieces::tape_pieces(&aluminium, stack.tape_inset_mm, stack.roll_width_mm));
        let mut materials = vec![(Material::Aluminium, aluminium), (Material::Cork, cork)];
        materials.extend(tape.map(|t| (Material::Tape, t)));
        let layers: Vec<Layer> = materials
            .into_iter()
            .map(|(material, pieces)| {
                let offset = stack.cut_offset_mm(material);
                let cut = pieces
                    .iter()
                    .map(|p| polygon::offset(std::slice::from_ref(&p.region), offset))
                    .collect();
                Layer {
                    material,
                    pieces,
                    cut,
                }
            })
            .collect();
        let mut placements = Vec::new();
        for layer in &layers {
            let gap = (2.0 * stack.kerf_mm(layer.material)).max(2.0);
            let (w, h) = stack.sheet_mm;
            let placed = nesting::pack(&layer.cut, w, h, gap).map_err(|i| {
                let (x0, y0, x1, y1) = nesting::bounds(&layer.cut[i]);
                Error::invalid(
                    "sheet",
                    format!(
                        "{} x {} mm is smaller than {} piece {} ({} x {} mm plus {} mm gaps); choose a larger sheet",
                        format_mm(w),
                        format_mm(h),
                        layer.material.name(),
                        layer.pieces[i].code(),
                        format_mm(x1 - x0),
                        format_mm(y1 - y0),
                        format_mm(gap)
                    ),
                )
            })?;
            placements.push(placed);
        }
        let mut kit = Kit {
            stack,
            plate,
            marker: None,
            layers,
            placements,
            findings: Vec::new(),
        };
        kit.findings = drc::check(&kit);
        Ok(kit)
    }

    /// The layer of a material (an empty one for tape when the stack has none).
    pub fn layer(&self, material: Material) -> &Layer {
        static NO_TAPE: Layer = Layer {
            material: Material::Tape,
            pieces: Vec::new(),
            cut: Vec::new(),
        };
        self.layers
            .iter()
            .find(|l| l.material == material)
            .unwrap_or(&NO_TAPE)
    }

    /// The materials the kit has, in the order files list them.
    pub fn materials(&self) -> Vec<Material> {
        self.layers.iter().map(|l| l.material).collect()
    }

    /// Number of stock sheets a material needs.
    pub fn sheet_count(&self, material: Material) -> usize {
        let Some(i) = self.layers.iter().position(|l| l.material == material) else {
            return 0;
        };
        self.placements[i]
            .iter()
            .map(|p| p.sheet + 1)
            .max()
            .unwrap_or(0)
    }
}

/// The marker entry's parameters in a manifest (`designs[].parameters` of kind `marker` or
/// `artuga`), as [`ArtugaParams::from_manifest`] reads them back.
#[derive(Debug, Deserialize)]
struct MarkerEntry {
    dictionary: String,
    id: usize,
    side_mm: f64,
    border_cells: usize,
    quiet_zone_cells: usize,
}

/// The as-built stack of an `artuga` entry in a manifest.
#[derive(Debug, Deserialize)]
struct StackEntry {
    cork_thickness_mm: f64,
    aluminium_thickness_mm: f64,
    tape_thickness_mm: f64,
    tape_inset_mm: f64,
    fit_mm: f64,
    bed_mm: [f64; 2],
    bed_temperature_c: f64,
    ambient_temperature_c: f64,
    camera_netd_k: f64,
}

/// One design of a manifest.
#[derive(Debug, Deserialize)]
struct ManifestDesign {
    kind: String,
    #[serde(default)]
    parameters: serde_json::Value,
}

/// The designs of a manifest (its files are not needed here).
#[derive(Debug, Deserialize)]
struct Manifest {
    designs: Vec<ManifestDesign>,
}

impl ArtugaParams {
    /// The first marker or ArTuga design of a `manifest.json` written by `artuga make`
    /// (`name` names the file in errors): whether it is an ArTuga kit, and its parameters.
    /// For a kit these include the as-built stack (cork, aluminium and tape thickness, tape
    /// inset, fit, bed size and temperature, ambient, camera NETD), which drive the thermal and
    /// LiDAR models; for a plain marker only the code and geometry are set.
    pub fn from_manifest(name: &str, text: &str) -> Result<(bool, ArtugaParams), Error> {
        let manifest: Manifest = serde_json::from_str(text).map_err(|e| Error::json(name, e))?;
        let design = manifest
            .designs
            .into_iter()
            .find(|d| d.kind == "marker" || d.kind == "artuga")
            .ok_or_else(|| {
                Error::invalid("design", format!("{name} holds no marker or artuga design"))
            })?;
        ArtugaParams::from_manifest_entry(name, &design.kind, &design.parameters)
    }

    /// One `marker` or `artuga` entry of a manifest (its `kind` and `parameters`), as
    /// [`ArtugaParams::from_manifest`] reads it.
    pub fn from_manifest_entry(
        name: &str,
        kind: &str,
        parameters: &serde_json::Value,
    ) -> Result<(bool, ArtugaParams), Error> {
        let bad = |e: serde_path_to_error::Error<serde_json::Error>| {
            let at = e.path().to_string();
            let at = if at == "." {
                String::new()
            } else {
                format!(".{at}")
            };
            Error::invalid(
                "design",
                format!("{name}: parameters{at}: {}", e.into_inner()),
            )
        };
        let marker: MarkerEntry = serde_path_to_error::deserialize(parameters).map_err(bad)?;
        let mm = |v: f64| format!("{v}mm");
        let mut params = ArtugaParams {
            dict: marker.dictionary,
            id: marker.id,
            size: mm(marker.side_mm),
            border: marker.border_cells,
            quiet_zone: marker.quiet_zone_cells,
            ..Default::default()
        };
        let kit = kind == "artuga";
        if kit {
            let s: StackEntry = serde_path_to_error::deserialize(parameters).map_err(bad)?;
            params.cork_thickness = mm(s.cork_thickness_mm);
            params.aluminium_thickness = mm(s.aluminium_thickness_mm);
            params.tape_thickness = mm(s.tape_thickness_mm);
            params.tape_inset = mm(s.tape_inset_mm);
            params.fit = mm(s.fit_mm);
            params.bed = format!("{}x{}mm", s.bed_mm[0], s.bed_mm[1]);
            params.bed_temperature = s.bed_temperature_c;
            params.ambient_temperature = s.ambient_temperature_c;
            params.camera_netd = s.camera_netd_k;
        }
        Ok((kit, params))
    }
}

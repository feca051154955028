//! `artuga make board`: the calibration boards — the asymmetric circle board (print files, the
//! board description `board.json` / `board.yaml`, `kalibr_target.yaml` and its heated-bed
//! fabrication kit), the checkerboard, Kalibr's AprilGrid and OpenCV's ChArUco board (print
//! and description files, and their heated multimodal kit: aluminium where the board is white,
//! cork where it is black, as the ArTuga kit is built).

use crate::designs::artuga::pieces::Plate;
use crate::designs::artuga::{
    DEFAULT_KERF_ALUMINIUM_MM, DEFAULT_KERF_CORK_MM, Kit, Stack, StackInput, kerf_mm, thickness_mm,
};
use crate::designs::artuga::{artifacts as kit_files, drc};
use crate::designs::board::heated::BoardKit;
use crate::designs::board::{
    AprilGrid, Charuco, Checkerboard, CircleBoard, description as board_files,
};
use crate::designs::{Made, check_dpi};
use crate::error::Error;
use crate::model::units::{format_mm, parse_clearance_mm, parse_length_mm, parse_size_mm};
use crate::output::artifact::{Artifact, Content, FormatList, Raster};
use crate::output::print::{PageSpec, print_page};
use crate::output::{FileRole, Format};
use serde::{Deserialize, Serialize};

/// Parameters of a circle board: the keys of a `design = "board"` template and, with the `cli`
/// feature, the flags of `artuga make board` (the same names, kebab-case). A key left out takes
/// its serde default, which `artuga make board --help` shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct BoardParams {
    /// Which design a template describes (`"board"`); ignored here.
    #[serde(default, skip_serializing)]
    #[cfg_attr(feature = "cli", arg(skip))]
    pub design: Option<String>,
    /// Pattern: acircles (the asymmetric circle grid, with its heated kit), checkerboard,
    /// aprilgrid (Kalibr's) or charuco (OpenCV's CharucoBoard).
    #[serde(default = "default_pattern")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub pattern: String,
    /// Checkerboard: squares COLSxROWS (OpenCV's pattern size is the inner corners,
    /// (cols - 1) x (rows - 1)); one side even, one odd [default: 10x7]. ChArUco: OpenCV's
    /// size, squaresX x squaresY [default: 5x7].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub squares: Option<String>,
    /// Checkerboard: the side of a square [default: 23.1mm]. ChArUco: squareLength
    /// [default: 40mm].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub square: Option<String>,
    /// ChArUco: the side of a marker's black square, smaller than the square (OpenCV's
    /// markerLength) [default: 20mm].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub marker: Option<String>,
    /// ChArUco: the markers' predefined dictionary (OpenCV's name, lower case, without DICT_),
    /// with at least a code per white square [default: 6x6_250].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub dict: Option<String>,
    /// ChArUco: OpenCV's legacy layout (setLegacyPattern(true), before OpenCV 4.6; differs for
    /// an even row count).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub legacy: bool,
    /// AprilGrid: tags COLSxROWS (Kalibr's tagCols x tagRows), at most 587 (tag36h11's ids)
    /// [default: 6x6].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub tags: Option<String>,
    /// AprilGrid: the side of a tag's black square, edge to edge (Kalibr's tagSize)
    /// [default: 88mm].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub tag: Option<String>,
    /// Circles per row (OpenCV's pattern width).
    #[serde(default = "default_cols")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub cols: usize,
    /// Rows (OpenCV's pattern height); odd unless allow-even-rows.
    #[serde(default = "default_rows")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub rows: usize,
    /// Circle board: centre spacing, OpenCV's square size (half the distance between
    /// neighbours in a row) [default: 30mm]. AprilGrid: Kalibr's tagSpacing, the gap between
    /// tags over the tag size, 0 < spacing < 1 [default: 0.3].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub spacing: Option<String>,
    /// Circle diameter (the default is OpenCV's gen_pattern radius, spacing/5).
    #[serde(default = "default_diameter")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub diameter: String,
    /// Plain border around the outer circles' edges.
    #[serde(default = "default_margin")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub margin: String,
    /// Accept an even row count (OpenCV may then return the board in either order).
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub allow_even_rows: bool,
    /// Formats, comma-separated: svg, pdf, png (print), dxf, stl (kit).
    #[serde(default = "default_formats")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub format: FormatList,
    /// Page of the SVG/PDF print: auto (the smallest A-size holding the 1:1 board; beyond A0, fit), A4, A3, A2, A1,
    /// A0, Letter, WxHmm.
    #[serde(default = "default_page")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub page: String,
    /// PNG resolution in dots per inch.
    #[serde(default = "default_dpi")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub dpi: f64,
    /// Kerf of the cork cutter; given, the files are compensated; not given, they are nominal and
    /// 0.3 mm is assumed for the rules.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub kerf_cork: Option<String>,
    /// Kerf of the aluminium cutter; given, the files are compensated; not given, they are nominal
    /// and 0.1 mm is assumed.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub kerf_aluminium: Option<String>,
    /// Circle board: radial clearance taken off every disc for a slip fit. Grid patterns: inward
    /// move of every aluminium edge for a slip fit into its cork neighbours.
    #[serde(default = "zero")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub fit: String,
    /// Cork thickness.
    #[serde(default = "six")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub cork_thickness: String,
    /// Disc thickness (the default is flush with the cork).
    #[serde(default = "six")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub aluminium_thickness: String,
    /// Heated bed size WxH [default: 400x400mm for acircles (it fits a silicone heater pad under
    /// the default board, 262 x 352 mm); for the grid patterns, the plate rounded up to 10 mm].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub bed: Option<String>,
    /// Bed set-point in degrees Celsius.
    #[serde(default = "default_bed_temperature")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub bed_temperature: f64,
    /// Stock sheet WxH for nesting [default: 300x200mm for acircles' discs; for the grid
    /// patterns, the plate plus 10 mm a side, rounded up to 10 mm: their white area is one
    /// aluminium piece].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub sheet: Option<String>,
    /// Grid patterns' kit: cover the aluminium with retroreflective tape (bright to a LiDAR);
    /// without, its top is painted matte white.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub tape: bool,
    /// Grid patterns' kit with tape: how far the tape stays inside its aluminium piece
    /// [default: 0.5mm].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub tape_inset: Option<String>,
    /// Grid patterns' kit with tape: tape thickness, for the models [default: 0.2mm].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub tape_thickness: Option<String>,
    /// Grid patterns' kit with tape: roll width; wider areas are cut into strips
    /// [default: 100mm].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub tape_roll_width: Option<String>,
    /// Grid patterns' kit: still air and surroundings in degrees Celsius, for the
    /// thermal-contrast rule [default: 20].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub ambient_temperature: Option<f64>,
    /// Grid patterns' kit: the thermal camera's NETD in kelvin, for the thermal-contrast rule
    /// [default: 0.04, the paper's FLIR Boson 640].
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub camera_netd: Option<f64>,
    /// The shop's minimum feature.
    #[serde(default = "default_min_feature")]
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true))]
    pub min_feature: String,
    /// Treat design-rule warnings as errors.
    #[serde(default)]
    #[cfg_attr(feature = "cli", arg(long))]
    pub strict: bool,
}

fn default_pattern() -> String {
    "acircles".into()
}
fn default_cols() -> usize {
    4
}
fn default_rows() -> usize {
    11
}
fn default_diameter() -> String {
    "12mm".into()
}
fn default_margin() -> String {
    "20mm".into()
}
fn default_formats() -> FormatList {
    FormatList::Text("svg,pdf,png,dxf,stl".into())
}
fn default_page() -> String {
    "auto".into()
}
fn default_dpi() -> f64 {
    300.0
}
fn zero() -> String {
    "0mm".into()
}
fn six() -> String {
    "6mm".into()
}
fn default_bed_temperature() -> f64 {
    90.0
}
fn default_min_feature() -> String {
    "1mm".into()
}

impl Default for BoardParams {
    fn default() -> BoardParams {
        toml::from_str("").expect("every field has a default")
    }
}

/// The circle board's heated bed when none is given.
const CIRCLE_BED: &str = "400x400mm";
/// The circle board's aluminium sheet for the discs when none is given.
const CIRCLE_SHEET: &str = "300x200mm";

/// The formats a board can be written in.
pub const BOARD_FORMATS: [&str; 5] = ["svg", "pdf", "png", "dxf", "stl"];

impl BoardParams {
    /// The board these parameters describe.
    pub fn board(&self) -> Result<CircleBoard, Error> {
        CircleBoard::new(
            self.cols,
            self.rows,
            parse_length_mm("spacing", self.spacing.as_deref().unwrap_or("30mm"))?,
            parse_length_mm("diameter", &self.diameter)?,
            parse_clearance_mm("margin", &self.margin)?,
            self.allow_even_rows,
        )
    }

    /// The board and its kit numbers, every error naming its field.
    pub fn kit(&self) -> Result<BoardKit, Error> {
        let board = self.board()?;
        let fit_mm = parse_clearance_mm("fit", &self.fit)?;
        if fit_mm >= board.diameter_mm() / 4.0 {
            return Err(Error::invalid(
                "fit",
                format!(
                    "{} mm is out of range; allowed 0 ≤ fit < a quarter of the diameter ({} mm)",
                    format_mm(fit_mm),
                    format_mm(board.diameter_mm() / 4.0)
                ),
            ));
        }
        if !self.bed_temperature.is_finite() || !(-40.0..=300.0).contains(&self.bed_temperature) {
            return Err(Error::invalid(
                "bed-temperature",
                format!(
                    "{} °C is out of range; allowed -40..=300 °C",
                    self.bed_temperature
                ),
            ));
        }
        Ok(BoardKit {
            kerf_cork_mm: kerf_mm("kerf-cork", &self.kerf_cork, DEFAULT_KERF_CORK_MM)?,
            kerf_aluminium_mm: kerf_mm(
                "kerf-aluminium",
                &self.kerf_aluminium,
                DEFAULT_KERF_ALUMINIUM_MM,
            )?,
            fit_mm,
            cork_thickness_mm: thickness_mm("cork-thickness", &self.cork_thickness)?,
            aluminium_thickness_mm: thickness_mm("aluminium-thickness", &self.aluminium_thickness)?,
            bed_mm: parse_size_mm("bed", self.bed.as_deref().unwrap_or(CIRCLE_BED))?,
            bed_temperature_c: self.bed_temperature,
            sheet_mm: parse_size_mm("sheet", self.sheet.as_deref().unwrap_or(CIRCLE_SHEET))?,
            min_feature_mm: parse_length_mm("min-feature", &self.min_feature)?,
            allow_even_rows: self.allow_even_rows,
            board,
        })
    }
}

/// The patterns `--pattern` takes.
pub const PATTERNS: [&str; 4] = ["acircles", "checkerboard", "aprilgrid", "charuco"];

/// `COLSxROWS` of the flag `flag` (e.g. `10x7`).
fn parse_grid(flag: &str, text: &str, what: &str) -> Result<(usize, usize), Error> {
    text.split_once(['x', 'X'])
        .and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?)))
        .ok_or_else(|| {
            Error::invalid(
                flag,
                format!("'{text}' is not COLSxROWS; allowed e.g. {what}"),
            )
        })
}

impl BoardParams {
    /// The checkerboard of `--squares`, `--square` and `--margin`.
    pub fn checkerboard(&self) -> Result<Checkerboard, Error> {
        let (cols, rows) = parse_grid(
            "squares",
            self.squares.as_deref().unwrap_or("10x7"),
            "10x7 (squares per row x rows)",
        )?;
        Checkerboard::new(
            cols,
            rows,
            parse_length_mm("square", self.square.as_deref().unwrap_or("23.1mm"))?,
            parse_clearance_mm("margin", &self.margin)?,
        )
    }

    /// The AprilGrid of `--tags`, `--tag`, `--spacing` (a ratio here) and `--margin`.
    pub fn aprilgrid(&self) -> Result<AprilGrid, Error> {
        let (cols, rows) = parse_grid(
            "tags",
            self.tags.as_deref().unwrap_or("6x6"),
            "6x6 (Kalibr's tagCols x tagRows)",
        )?;
        let spacing = self.spacing.as_deref().unwrap_or("0.3");
        let ratio = spacing.trim().parse::<f64>().map_err(|_| {
            Error::invalid(
                "spacing",
                format!(
                    "'{spacing}' is not a number; an AprilGrid's spacing is Kalibr's tagSpacing, the gap between tags over the tag size: allowed 0 < spacing < 1, e.g. 0.3"
                ),
            )
        })?;
        AprilGrid::new(
            cols,
            rows,
            parse_length_mm("tag", self.tag.as_deref().unwrap_or("88mm"))?,
            ratio,
            parse_clearance_mm("margin", &self.margin)?,
        )
    }

    /// The ChArUco board of `--squares`, `--square`, `--marker`, `--dict`, `--legacy` and
    /// `--margin`.
    pub fn charuco(&self) -> Result<Charuco, Error> {
        let (cols, rows) = parse_grid(
            "squares",
            self.squares.as_deref().unwrap_or("5x7"),
            "5x7 (OpenCV's squaresX x squaresY)",
        )?;
        Charuco::new(
            cols,
            rows,
            parse_length_mm("square", self.square.as_deref().unwrap_or("40mm"))?,
            parse_length_mm("marker", self.marker.as_deref().unwrap_or("20mm"))?,
            self.dict.as_deref().unwrap_or("6x6_250"),
            self.legacy,
            parse_clearance_mm("margin", &self.margin)?,
        )
    }

    /// Refuses the flags of the other patterns than `pattern` (each named with its own), and the
    /// tape's flags without `--tape`.
    fn refuse_others(&self, pattern: &str) -> Result<(), Error> {
        const GRIDS: &str = "checkerboard or aprilgrid or charuco";
        let flags: [(&str, bool, &str); 13] = [
            ("squares", self.squares.is_some(), "checkerboard or charuco"),
            ("square", self.square.is_some(), "checkerboard or charuco"),
            ("marker", self.marker.is_some(), "charuco"),
            ("dict", self.dict.is_some(), "charuco"),
            ("legacy", self.legacy, "charuco"),
            ("tags", self.tags.is_some(), "aprilgrid"),
            ("tag", self.tag.is_some(), "aprilgrid"),
            ("spacing", self.spacing.is_some(), "acircles or aprilgrid"),
            ("tape", self.tape, GRIDS),
            ("tape-inset", self.tape_inset.is_some(), GRIDS),
            ("tape-thickness", self.tape_thickness.is_some(), GRIDS),
            ("tape-roll-width", self.tape_roll_width.is_some(), GRIDS),
            (
                "ambient-temperature",
                self.ambient_temperature.is_some(),
                GRIDS,
            ),
        ];
        let netd = ("camera-netd", self.camera_netd.is_some(), GRIDS);
        for (flag, given, owner) in flags.into_iter().chain([netd]) {
            if given && !owner.split(" or ").any(|o| o == pattern) {
                return Err(Error::invalid(
                    flag,
                    format!(
                        "is a flag of --pattern {owner}, not of {pattern}; give --pattern {owner}, or leave it out"
                    ),
                ));
            }
        }
        if !self.tape {
            for (flag, given) in [
                ("tape-inset", self.tape_inset.is_some()),
                ("tape-thickness", self.tape_thickness.is_some()),
                ("tape-roll-width", self.tape_roll_width.is_some()),
            ] {
                if given {
                    return Err(Error::invalid(
                        flag,
                        "is a flag of the kit with tape; add --tape, or leave it out",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The heated kit of a grid pattern (checkerboard, AprilGrid, ChArUco): its plate, stack,
    /// pieces and design-rule findings.
    pub fn grid_kit(&self) -> Result<Kit, Error> {
        match self.pattern.as_str() {
            "checkerboard" => self.kit_of(&self.checkerboard()?.drawing(), &CHECKER_KIT),
            "aprilgrid" => self.kit_of(&self.aprilgrid()?.drawing(), &APRILGRID_KIT),
            "charuco" => self.kit_of(&self.charuco()?.drawing(), &CHARUCO_KIT),
            other => Err(Error::invalid(
                "pattern",
                format!("'{other}' has no grid kit; allowed: checkerboard, aprilgrid, charuco"),
            )),
        }
    }

    /// The kit of a grid pattern's printed `drawing`.
    fn kit_of(
        &self,
        drawing: &crate::output::drawing::Drawing,
        names: &KitNames,
    ) -> Result<Kit, Error> {
        let field = names.enlarge.trim_start_matches('-');
        let plate =
            Plate::from_drawing(drawing, names.product, "board", field).ok_or_else(|| {
                Error::invalid(
                    "pattern",
                    "this board is not a rectilinear two-tone design; it has no kit",
                )
            })?;
        Kit::of_plate(self.grid_stack(&plate, names.enlarge)?, plate)
    }

    /// The stack of a grid pattern's kit for `plate` (whose features the flag `enlarge` makes
    /// larger): the bed and the sheet default to the plate's size (see their flags).
    fn grid_stack(&self, plate: &Plate, enlarge: &str) -> Result<Stack, Error> {
        let up = |v: f64| (v / 10.0).ceil() * 10.0;
        let (w, h) = plate.size_mm;
        let bed = format!("{}x{}mm", up(w), up(h));
        let sheet = format!("{}x{}mm", up(w + 20.0), up(h + 20.0));
        Stack::build(
            &StackInput {
                kerf_cork: &self.kerf_cork,
                kerf_aluminium: &self.kerf_aluminium,
                fit: &self.fit,
                tape: self.tape.then(|| {
                    (
                        self.tape_inset.as_deref().unwrap_or("0.5mm"),
                        self.tape_thickness.as_deref().unwrap_or("0.2mm"),
                        self.tape_roll_width.as_deref().unwrap_or("100mm"),
                    )
                }),
                cork_thickness: &self.cork_thickness,
                aluminium_thickness: &self.aluminium_thickness,
                bed: self.bed.as_deref().unwrap_or(&bed),
                bed_temperature: self.bed_temperature,
                ambient_temperature: self.ambient_temperature.unwrap_or(20.0),
                camera_netd: self.camera_netd.unwrap_or(0.04),
                sheet: self.sheet.as_deref().unwrap_or(&sheet),
                min_feature: &self.min_feature,
                enlarge,
            },
            plate.cell_mm,
        )
    }
}

/// Builds the board's artifacts, or fails on bad input or on design-rule errors (and, with
/// `strict`, warnings): then nothing is produced.
pub fn make(params: &BoardParams) -> Result<Made, Error> {
    match params.pattern.as_str() {
        "acircles" => {}
        "checkerboard" => return make_checker(params),
        "aprilgrid" => return make_aprilgrid(params),
        "charuco" => return make_charuco(params),
        other => {
            return Err(Error::invalid(
                "pattern",
                format!(
                    "'{other}' is not a pattern; allowed: {}",
                    PATTERNS.join(", ")
                ),
            ));
        }
    }
    params.refuse_others("acircles")?;
    let formats = params.format.resolve(&BOARD_FORMATS)?;
    let page = PageSpec::parse(&params.page)?;
    let dpi = check_dpi(params.dpi)?;
    let kit = params.kit()?;
    let findings = kit.check();
    let blocking = drc::blocking(&findings, params.strict);
    if let Some(first) = blocking.first() {
        return Err(Error::invalid(
            first.field,
            format!("design rule {}: {}", first.rule, first.message),
        ));
    }
    let board = &kit.board;
    let has = |f: &str| formats.iter().any(|x| x == f);
    let stem = format!("board-{}x{}", board.cols(), board.rows());
    let mut artifacts = print_and_tables(
        board.drawing(),
        &board.caption(),
        &stem,
        &formats,
        &page,
        dpi,
        [
            board_files::to_json(board),
            board_files::to_yaml(board),
            board_files::to_kalibr(board),
        ],
    )?;
    let cork = kit.cork_drawing();
    let sheets = kit.disc_sheets();
    if has("dxf") {
        artifacts.push(
            Artifact::new("cork.dxf", Content::Dxf(cork.clone()), FileRole::Cut).material("cork"),
        );
        for (i, s) in sheets.iter().enumerate() {
            artifacts.push(
                Artifact::new(
                    format!("aluminium-sheet{}.dxf", i + 1),
                    Content::Dxf(s.clone()),
                    FileRole::Cut,
                )
                .material("aluminium"),
            );
        }
    }
    if has("svg") {
        artifacts
            .push(Artifact::new("cork.svg", Content::Svg(cork), FileRole::Cut).material("cork"));
        for (i, s) in sheets.into_iter().enumerate() {
            artifacts.push(
                Artifact::new(
                    format!("aluminium-sheet{}.svg", i + 1),
                    Content::Svg(s),
                    FileRole::Cut,
                )
                .material("aluminium"),
            );
        }
    }
    if has("stl") {
        let (cork_mesh, discs, bed) = (kit.cork_mesh(), kit.disc_mesh(), kit.bed_mesh());
        let mut assembly = cork_mesh.clone();
        assembly.append(&discs);
        assembly.append(&bed);
        for (name, mesh, material) in [
            ("cork.stl", cork_mesh, Some("cork")),
            ("aluminium.stl", discs, Some("aluminium")),
            ("bed.stl", bed, None),
            ("assembly.stl", assembly, None),
        ] {
            let stl = Content::Stl {
                mesh,
                name: name.to_string(),
            };
            artifacts.push(Artifact {
                material: material.map(str::to_string),
                ..Artifact::new(name, stl, FileRole::Model)
            });
        }
    }
    artifacts
        .push(Artifact::new("bom.json", Content::json(&kit.bom()), FileRole::Report).units("mm"));
    let (w, h) = board.extent_mm();
    let entry = serde_json::json!({
        "kind": "board",
        "folder": ".",
        "parameters": {
            "pattern": "asymmetric_circles",
            "cols": board.cols(),
            "rows": board.rows(),
            "spacing_mm": board.spacing_mm(),
            "diameter_mm": board.diameter_mm(),
            "margin_mm": board.margin_mm(),
            "extent_mm": [w, h],
            "frame": board_files::FRAME,
            "kerf_cork_mm": kit.kerf_cork_mm.0,
            "kerf_cork_compensated": kit.kerf_cork_mm.1,
            "kerf_aluminium_mm": kit.kerf_aluminium_mm.0,
            "kerf_aluminium_compensated": kit.kerf_aluminium_mm.1,
            "fit_mm": kit.fit_mm,
            "cork_thickness_mm": kit.cork_thickness_mm,
            "aluminium_thickness_mm": kit.aluminium_thickness_mm,
            "bed_mm": [kit.bed_mm.0, kit.bed_mm.1],
            "bed_temperature_c": kit.bed_temperature_c,
            "formats": formats,
        },
        "findings": findings,
    });
    Ok(Made {
        artifacts,
        designs: vec![entry],
    })
}

/// A board's print files (`<stem>.svg`, `.pdf` on one 1:1 page with `caption`, `.png` at
/// `dpi`, as `formats` asks) and its three description files, in this order: `board.json`,
/// `board.yaml`, `kalibr_target.yaml`.
fn print_and_tables(
    design: crate::output::drawing::Drawing,
    caption: &[String],
    stem: &str,
    formats: &[String],
    page: &PageSpec,
    dpi: f64,
    [json, yaml, kalibr]: [Vec<u8>; 3],
) -> Result<Vec<Artifact>, Error> {
    print_and_named_tables(
        design,
        caption,
        stem,
        formats,
        page,
        dpi,
        vec![
            ("board.json", json),
            ("board.yaml", yaml),
            ("kalibr_target.yaml", kalibr),
        ],
    )
}

/// [`print_and_tables`] with the description files named: (path, bytes), JSON when the path
/// ends in `.json`, else YAML.
fn print_and_named_tables(
    design: crate::output::drawing::Drawing,
    caption: &[String],
    stem: &str,
    formats: &[String],
    page: &PageSpec,
    dpi: f64,
    tables: Vec<(&str, Vec<u8>)>,
) -> Result<Vec<Artifact>, Error> {
    let has = |f: &str| formats.iter().any(|x| x == f);
    let mut artifacts = Vec::new();
    if has("svg") || has("pdf") {
        let sheet = print_page(&design, caption, page)?;
        if has("svg") {
            artifacts.push(Artifact::new(
                format!("{stem}.svg"),
                Content::Svg(sheet.clone()),
                FileRole::Print,
            ));
        }
        if has("pdf") {
            artifacts.push(Artifact::new(
                format!("{stem}.pdf"),
                Content::Pdf {
                    title: design.title.clone(),
                    pages: vec![sheet],
                },
                FileRole::Print,
            ));
        }
    }
    if has("png") {
        artifacts.push(Artifact::new(
            format!("{stem}.png"),
            Content::Png(Raster::new(design, dpi)?),
            FileRole::Print,
        ));
    }
    for (path, bytes) in tables {
        let format = if path.ends_with(".json") {
            Format::Json
        } else {
            Format::Yaml
        };
        artifacts.push(
            Artifact::new(path, Content::Bytes { bytes, format }, FileRole::Table).units("m"),
        );
    }
    Ok(artifacts)
}

/// The checkerboard's files: print (SVG, PDF, PNG at 1:1), `board.json`, `board.yaml`,
/// `kalibr_target.yaml`, its heated kit ([`grid_board`]) and the manifest entry.
fn make_checker(params: &BoardParams) -> Result<Made, Error> {
    params.refuse_others("checkerboard")?;
    let board = params.checkerboard()?;
    let (w, h) = board.extent_mm();
    grid_board(
        params,
        (board.drawing(), board.caption()),
        &format!("checkerboard-{}x{}", board.cols(), board.rows()),
        vec![
            ("board.json", board_files::checker_to_json(&board)),
            ("board.yaml", board_files::checker_to_yaml(&board)),
            ("kalibr_target.yaml", board_files::checker_to_kalibr(&board)),
        ],
        serde_json::json!({
            "pattern": "checkerboard",
            "squares": [board.cols(), board.rows()],
            "inner_corners": [board.inner().0, board.inner().1],
            "square_mm": board.square_mm(),
            "margin_mm": board.margin_mm(),
            "extent_mm": [w, h],
            "frame": board_files::CHECKER_FRAME,
        }),
        &CHECKER_KIT,
    )
}

/// The AprilGrid's files: print (SVG, PDF, PNG at 1:1), `board.json`, `board.yaml`,
/// `kalibr_target.yaml`, its heated kit ([`grid_board`]) and the manifest entry.
fn make_aprilgrid(params: &BoardParams) -> Result<Made, Error> {
    params.refuse_others("aprilgrid")?;
    let board = params.aprilgrid()?;
    let (w, h) = board.extent_mm();
    grid_board(
        params,
        (board.drawing(), board.caption()),
        &format!("aprilgrid-{}x{}", board.cols(), board.rows()),
        vec![
            ("board.json", board_files::aprilgrid_to_json(&board)),
            ("board.yaml", board_files::aprilgrid_to_yaml(&board)),
            (
                "kalibr_target.yaml",
                board_files::aprilgrid_to_kalibr(&board),
            ),
        ],
        serde_json::json!({
            "pattern": "aprilgrid",
            "tags": [board.cols(), board.rows()],
            "tag_mm": board.tag_mm(),
            "tag_spacing": board.spacing(),
            "dictionary": crate::designs::board::aprilgrid::DICTIONARY,
            "margin_mm": board.margin_mm(),
            "extent_mm": [w, h],
            "frame": board_files::APRILGRID_FRAME,
        }),
        &APRILGRID_KIT,
    )
}

/// The ChArUco board's files: print (SVG, PDF, PNG at 1:1), `board.json`, `board.yaml`,
/// `opencv_board.json` (OpenCV's CharucoBoard parameters; no `kalibr_target.yaml`: Kalibr has
/// no ChArUco target), its heated kit ([`grid_board`]) and the manifest entry.
fn make_charuco(params: &BoardParams) -> Result<Made, Error> {
    params.refuse_others("charuco")?;
    let board = params.charuco()?;
    let (w, h) = board.extent_mm();
    grid_board(
        params,
        (board.drawing(), board.caption()),
        &format!("charuco-{}x{}", board.cols(), board.rows()),
        vec![
            ("board.json", board_files::charuco_to_json(&board)),
            ("board.yaml", board_files::charuco_to_yaml(&board)),
            ("opencv_board.json", board_files::charuco_to_opencv(&board)),
        ],
        serde_json::json!({
            "pattern": "charuco",
            "squares": [board.cols(), board.rows()],
            "inner_corners": [board.inner().0, board.inner().1],
            "square_mm": board.square_mm(),
            "marker_mm": board.marker_mm(),
            "dictionary": board.dictionary().name(),
            "legacy": board.legacy(),
            "markers": board.marker_count(),
            "margin_mm": board.margin_mm(),
            "extent_mm": [w, h],
            "frame": board_files::CHARUCO_FRAME,
        }),
        &CHARUCO_KIT,
    )
}

/// What a grid pattern's kit is called: its product name in the kit's texts and the flag that
/// makes its features larger.
struct KitNames {
    product: &'static str,
    enlarge: &'static str,
}

/// The checkerboard's kit names.
const CHECKER_KIT: KitNames = KitNames {
    product: "Checkerboard",
    enlarge: "--square",
};

/// The AprilGrid's kit names.
const APRILGRID_KIT: KitNames = KitNames {
    product: "AprilGrid",
    enlarge: "--tag",
};

/// The ChArUco board's kit names (its smallest features are its markers' cells).
const CHARUCO_KIT: KitNames = KitNames {
    product: "ChArUco",
    enlarge: "--marker",
};

/// A grid pattern's board ([`print_and_tables`]) and, when dxf or stl is asked (the default),
/// its heated multimodal kit: the board's plate (its white as aluminium, its black as cork,
/// [`Plate::from_drawing`]) built as the ArTuga kit is ([`Kit::of_plate`]: bridges where
/// squares meet at a corner, kerf, fit, nesting, design rules, bill of materials, cut files,
/// models and previews). The manifest entry holds `parameters` with the formats and the stack.
fn grid_board(
    params: &BoardParams,
    (drawing, caption): (crate::output::drawing::Drawing, Vec<String>),
    stem: &str,
    tables: Vec<(&str, Vec<u8>)>,
    mut parameters: serde_json::Value,
    names: &KitNames,
) -> Result<Made, Error> {
    let formats = params.format.resolve(&BOARD_FORMATS)?;
    let page = PageSpec::parse(&params.page)?;
    let dpi = check_dpi(params.dpi)?;
    let has = |f: &str| formats.iter().any(|x| x == f);
    let kit = if has("dxf") || has("stl") {
        let field = names.enlarge.trim_start_matches('-');
        let plate =
            Plate::from_drawing(&drawing, names.product, "board", field).ok_or_else(|| {
                Error::invalid(
                    "pattern",
                    "this board is not a rectilinear two-tone design; it has no kit",
                )
            })?;
        let kit = Kit::of_plate(params.grid_stack(&plate, names.enlarge)?, plate)?;
        if let Some(first) = drc::blocking(&kit.findings, params.strict).first() {
            return Err(Error::invalid(
                first.field,
                format!("design rule {}: {}", first.rule, first.message),
            ));
        }
        Some(kit)
    } else {
        None
    };
    let mut artifacts =
        print_and_named_tables(drawing, &caption, stem, &formats, &page, dpi, tables)?;
    parameters["formats"] = serde_json::json!(formats);
    let mut findings = serde_json::json!([]);
    if let Some(kit) = &kit {
        artifacts.extend(kit_files::kit_artifacts(kit, &formats, &page, dpi)?);
        let s = &kit.stack;
        parameters["kit"] = serde_json::json!({
            "plate_mm": [kit.plate.size_mm.0, kit.plate.size_mm.1],
            "materials": kit.materials(),
            "tape": s.tape,
            "camera_netd_k": s.camera_netd_k,
            "kerf_cork_mm": s.kerf_cork_mm.0,
            "kerf_cork_compensated": s.kerf_cork_mm.1,
            "kerf_aluminium_mm": s.kerf_aluminium_mm.0,
            "kerf_aluminium_compensated": s.kerf_aluminium_mm.1,
            "fit_mm": s.fit_mm,
            "cork_thickness_mm": s.cork_thickness_mm,
            "aluminium_thickness_mm": s.aluminium_thickness_mm,
            "bed_mm": [s.bed_mm.0, s.bed_mm.1],
            "bed_temperature_c": s.bed_temperature_c,
            "ambient_temperature_c": s.ambient_c,
            "sheet_mm": [s.sheet_mm.0, s.sheet_mm.1],
            "min_feature_mm": s.min_feature_mm,
            "corner_gap_mm": s.corner_gap_mm,
        });
        if s.tape {
            parameters["kit"]["tape_inset_mm"] = serde_json::json!(s.tape_inset_mm);
            parameters["kit"]["tape_thickness_mm"] = serde_json::json!(s.tape_thickness_mm);
            parameters["kit"]["tape_roll_width_mm"] = serde_json::json!(s.roll_width_mm);
        }
        findings = serde_json::to_value(&kit.findings).expect("findings are JSON");
    }
    let entry = serde_json::json!({
        "kind": "board",
        "folder": ".",
        "parameters": parameters,
        "findings": findings,
    });
    Ok(Made {
        artifacts,
        designs: vec![entry],
    })
}

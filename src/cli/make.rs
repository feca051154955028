//! `artuga make`: a design's parameters (template, then flags) → files in the output folder.

use super::inputs::overlay;
use artuga::designs::template::{self as config, DesignKind};
use artuga::designs::{self as make, Made};
use artuga::error::Error;
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

/// `artuga make [DESIGN] [--config FILE] [--out DIR] [--force]`.
#[derive(Debug, Args)]
pub struct MakeArgs {
    /// The design; without one, the template given by --config, or the default kit.
    #[command(subcommand)]
    pub design: Option<MakeDesign>,
    /// A TOML template whose keys are this command's flags (flags given override it).
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<String>,
    /// Output folder (default: out/ for the kit, out/<design-name>/ for one design).
    #[arg(long, global = true, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write into a folder that already holds files.
    #[arg(long, global = true)]
    pub force: bool,
}

/// The designs `make` writes.
#[derive(Debug, Subcommand)]
pub enum MakeDesign {
    /// One printed marker (SVG, PDF, PNG).
    Marker(MarkerArgs),
    /// Several markers on 1:1 pages with cut guides.
    Sheet(SheetArgs),
    /// The ArTuga fabrication kit: aluminium, cork and tape cut files, models, DRC, BOM.
    Artuga(Box<ArtugaArgs>),
    /// The asymmetric circle calibration board: print files, board.json/yaml, heated-bed kit.
    Board(Box<BoardArgs>),
    /// The spatial marker array: pose table, body and plate models, film cut files, visibility.
    Array(ArrayArgs),
}

/// Flags shared by every printed design; each is also a template key of the same name.
#[derive(Debug, Args)]
pub struct PrintArgs {
    /// Dictionary name (see `artuga dict list`) or dictionary file path [default: 4x4_50].
    #[arg(long)]
    pub dict: Option<String>,
    /// Outer edge of the black border with a unit: mm, cm, m, in
    /// [default: 220mm for a marker, 50mm on a sheet].
    #[arg(long, allow_hyphen_values = true)]
    pub size: Option<String>,
    /// Black border width in cells [default: 1].
    #[arg(long)]
    pub border: Option<usize>,
    /// White quiet zone in cells [default: 1].
    #[arg(long)]
    pub quiet_zone: Option<usize>,
    /// Formats, comma-separated: svg, pdf, png [default: svg,pdf,png for a marker, pdf,svg on a sheet].
    #[arg(long)]
    pub format: Option<String>,
    /// PDF page: A4, A3, A2, A1, A0, Letter, WxHmm, auto, fit [default: A4].
    #[arg(long)]
    pub page: Option<String>,
    /// PNG resolution in dots per inch [default: 300].
    #[arg(long)]
    pub dpi: Option<f64>,
}

/// Flags of `make marker`.
#[derive(Debug, Args)]
pub struct MarkerArgs {
    /// Marker id [default: 0].
    #[arg(long)]
    pub id: Option<usize>,
    /// The flags every printed design has.
    #[command(flatten)]
    pub print: PrintArgs,
}

/// Flags of `make sheet`.
#[derive(Debug, Args)]
pub struct SheetArgs {
    /// Ids, e.g. 0-11 or 0,3,5-9 [default: 0-11].
    #[arg(long)]
    pub ids: Option<String>,
    /// The flags every printed design has.
    #[command(flatten)]
    pub print: PrintArgs,
}

/// Flags of `make artuga`; each is also a template key of the same name.
#[derive(Debug, Args)]
pub struct ArtugaArgs {
    /// Marker id [default: 0].
    #[arg(long)]
    pub id: Option<usize>,
    /// The flags every printed design has (formats here: svg, dxf, pdf, stl, png; page: auto).
    #[command(flatten)]
    pub print: PrintArgs,
    /// Kerf of the cork cutter; given, cork parts grow by kerf/2 [default: nominal, 0.3mm assumed].
    #[arg(long, allow_hyphen_values = true)]
    pub kerf_cork: Option<String>,
    /// Kerf of the aluminium cutter; given, parts grow by kerf/2 [default: nominal, 0.1mm assumed].
    #[arg(long, allow_hyphen_values = true)]
    pub kerf_aluminium: Option<String>,
    /// Inward move of every aluminium edge for a slip fit [default: 0mm].
    #[arg(long, allow_hyphen_values = true)]
    pub fit: Option<String>,
    /// How far the tape stays inside its aluminium piece [default: 0.5mm].
    #[arg(long, allow_hyphen_values = true)]
    pub tape_inset: Option<String>,
    /// Cork thickness [default: 6mm].
    #[arg(long, allow_hyphen_values = true)]
    pub cork_thickness: Option<String>,
    /// Aluminium thickness [default: 6mm].
    #[arg(long, allow_hyphen_values = true)]
    pub aluminium_thickness: Option<String>,
    /// Tape thickness, for the models [default: 0.2mm].
    #[arg(long, allow_hyphen_values = true)]
    pub tape_thickness: Option<String>,
    /// Tape roll width; wider tape areas are cut into strips [default: 100mm].
    #[arg(long, allow_hyphen_values = true)]
    pub tape_roll_width: Option<String>,
    /// Heated bed size WxH [default: 300x300mm].
    #[arg(long)]
    pub bed: Option<String>,
    /// Bed set-point in degrees Celsius [default: 90].
    #[arg(long, allow_hyphen_values = true)]
    pub bed_temperature: Option<f64>,
    /// Still air and surroundings in degrees Celsius, for the thermal-contrast rule [default: 20].
    #[arg(long, allow_hyphen_values = true)]
    pub ambient_temperature: Option<f64>,
    /// The thermal camera's NETD in kelvin, for the thermal-contrast rule [default: 0.04].
    #[arg(long, allow_hyphen_values = true)]
    pub camera_netd: Option<f64>,
    /// Stock sheet size WxH for nesting [default: 600x400mm].
    #[arg(long)]
    pub sheet: Option<String>,
    /// The shop's minimum feature [default: 1mm].
    #[arg(long, allow_hyphen_values = true)]
    pub min_feature: Option<String>,
    /// Treat design-rule warnings as errors.
    #[arg(long)]
    pub strict: bool,
}

/// Flags of `make board`; each is also a template key of the same name.
#[derive(Debug, Args)]
pub struct BoardArgs {
    /// Circles per row (OpenCV's pattern width) [default: 4].
    #[arg(long)]
    pub cols: Option<usize>,
    /// Rows (OpenCV's pattern height), odd [default: 11].
    #[arg(long)]
    pub rows: Option<usize>,
    /// Centre spacing, OpenCV's square size (half the distance between neighbours in a row) [default: 30mm].
    #[arg(long, allow_hyphen_values = true)]
    pub spacing: Option<String>,
    /// Circle diameter [default: 12mm].
    #[arg(long, allow_hyphen_values = true)]
    pub diameter: Option<String>,
    /// Plain border around the outer circles [default: 20mm].
    #[arg(long, allow_hyphen_values = true)]
    pub margin: Option<String>,
    /// Accept an even row count (OpenCV may then return the board in either order).
    #[arg(long)]
    pub allow_even_rows: bool,
    /// Formats: svg, pdf, png (print), dxf, stl (kit) [default: all].
    #[arg(long)]
    pub format: Option<String>,
    /// Page of the SVG/PDF print: auto, A4..A0, Letter, WxHmm [default: auto].
    #[arg(long)]
    pub page: Option<String>,
    /// PNG resolution in dpi [default: 300].
    #[arg(long)]
    pub dpi: Option<f64>,
    /// Kerf of the cork cutter; given, files are compensated [default: nominal, 0.3mm assumed].
    #[arg(long, allow_hyphen_values = true)]
    pub kerf_cork: Option<String>,
    /// Kerf of the aluminium cutter; given, files are compensated [default: nominal, 0.1mm assumed].
    #[arg(long, allow_hyphen_values = true)]
    pub kerf_aluminium: Option<String>,
    /// Radial clearance taken off every disc [default: 0mm].
    #[arg(long, allow_hyphen_values = true)]
    pub fit: Option<String>,
    /// Cork thickness [default: 6mm].
    #[arg(long, allow_hyphen_values = true)]
    pub cork_thickness: Option<String>,
    /// Disc thickness [default: 6mm].
    #[arg(long, allow_hyphen_values = true)]
    pub aluminium_thickness: Option<String>,
    /// Heated bed size WxH [default: 400x400mm].
    #[arg(long)]
    pub bed: Option<String>,
    /// Bed set-point in degrees Celsius [default: 90].
    #[arg(long, allow_hyphen_values = true)]
    pub bed_temperature: Option<f64>,
    /// Aluminium stock sheet WxH [default: 300x200mm].
    #[arg(long)]
    pub sheet: Option<String>,
    /// The shop's minimum feature [default: 1mm].
    #[arg(long, allow_hyphen_values = true)]
    pub min_feature: Option<String>,
    /// Treat design-rule warnings as errors.
    #[arg(long)]
    pub strict: bool,
}

/// Flags of `make array`; the markers come from a template (`--config`, `[[marker]]` tables).
#[derive(Debug, Args)]
pub struct ArrayArgs {
    /// Footprint of the envelope WxD [default: 500x500mm].
    #[arg(long)]
    pub footprint: Option<String>,
    /// Height of the envelope [default: 126mm].
    #[arg(long, allow_hyphen_values = true)]
    pub height: Option<String>,
    /// Dictionary of the markers [default: 4x4_50].
    #[arg(long)]
    pub dict: Option<String>,
    /// Formats: svg, pdf, dxf (per-face film and print), stl [default: all].
    #[arg(long)]
    pub format: Option<String>,
    /// Largest entrance angle in degrees at which a marker counts as visible [default: 75].
    #[arg(long, allow_hyphen_values = true)]
    pub max_entrance: Option<f64>,
}

/// Reads the template, if any, checking that it describes `expected` (when given).
fn template(
    args: &MakeArgs,
    expected: Option<DesignKind>,
) -> Result<Option<(String, String, DesignKind)>, Error> {
    let Some(path) = &args.config else {
        return Ok(None);
    };
    let text = config::read(path)?;
    let kind = config::design_of(path, &text)?;
    if let Some(expected) = expected
        && expected != kind
    {
        return Err(Error::invalid(
            "config",
            format!(
                "{path} describes a {kind:?} design (key 'design'); use it with the matching make command or plain 'artuga make --config'"
            ),
        ));
    }
    Ok(Some((path.clone(), text, kind)))
}

fn marker_params(
    args: &MakeArgs,
    flags: Option<&MarkerArgs>,
) -> Result<make::marker::MarkerParams, Error> {
    let mut p = match template(args, Some(DesignKind::Marker))? {
        Some((path, text, _)) => config::parse(&path, &text)?,
        None => make::marker::MarkerParams::default(),
    };
    if let Some(f) = flags {
        overlay(&mut p.id, &f.id);
        overlay_print(&mut p, &f.print);
    }
    Ok(p)
}

fn artuga_params(
    args: &MakeArgs,
    flags: Option<&ArtugaArgs>,
) -> Result<artuga::designs::artuga::ArtugaParams, Error> {
    let mut p = match template(args, Some(DesignKind::Artuga))? {
        Some((path, text, _)) => config::parse(&path, &text)?,
        None => artuga::designs::artuga::ArtugaParams::default(),
    };
    if let Some(f) = flags {
        overlay(&mut p.id, &f.id);
        overlay_print(&mut p, &f.print);
        for (value, flag) in [
            (&mut p.kerf_cork, &f.kerf_cork),
            (&mut p.kerf_aluminium, &f.kerf_aluminium),
        ] {
            if flag.is_some() {
                *value = flag.clone();
            }
        }
        overlay(&mut p.fit, &f.fit);
        overlay(&mut p.tape_inset, &f.tape_inset);
        overlay(&mut p.cork_thickness, &f.cork_thickness);
        overlay(&mut p.aluminium_thickness, &f.aluminium_thickness);
        overlay(&mut p.tape_thickness, &f.tape_thickness);
        overlay(&mut p.tape_roll_width, &f.tape_roll_width);
        overlay(&mut p.bed, &f.bed);
        overlay(&mut p.bed_temperature, &f.bed_temperature);
        overlay(&mut p.ambient_temperature, &f.ambient_temperature);
        overlay(&mut p.camera_netd, &f.camera_netd);
        overlay(&mut p.sheet, &f.sheet);
        overlay(&mut p.min_feature, &f.min_feature);
        p.strict |= f.strict;
    }
    Ok(p)
}

fn board_params(
    args: &MakeArgs,
    flags: Option<&BoardArgs>,
) -> Result<make::board::make::BoardParams, Error> {
    let mut p = match template(args, Some(DesignKind::Board))? {
        Some((path, text, _)) => config::parse(&path, &text)?,
        None => make::board::make::BoardParams::default(),
    };
    if let Some(f) = flags {
        overlay(&mut p.cols, &f.cols);
        overlay(&mut p.rows, &f.rows);
        overlay(&mut p.spacing, &f.spacing);
        overlay(&mut p.diameter, &f.diameter);
        overlay(&mut p.margin, &f.margin);
        p.allow_even_rows |= f.allow_even_rows;
        if let Some(format) = &f.format {
            p.format = artuga::output::artifact::FormatList::Text(format.clone());
        }
        overlay(&mut p.page, &f.page);
        overlay(&mut p.dpi, &f.dpi);
        for (value, flag) in [
            (&mut p.kerf_cork, &f.kerf_cork),
            (&mut p.kerf_aluminium, &f.kerf_aluminium),
        ] {
            if flag.is_some() {
                *value = flag.clone();
            }
        }
        overlay(&mut p.fit, &f.fit);
        overlay(&mut p.cork_thickness, &f.cork_thickness);
        overlay(&mut p.aluminium_thickness, &f.aluminium_thickness);
        overlay(&mut p.bed, &f.bed);
        overlay(&mut p.bed_temperature, &f.bed_temperature);
        overlay(&mut p.sheet, &f.sheet);
        overlay(&mut p.min_feature, &f.min_feature);
        p.strict |= f.strict;
    }
    Ok(p)
}

fn sheet_params(
    args: &MakeArgs,
    flags: Option<&SheetArgs>,
) -> Result<make::sheet::SheetParams, Error> {
    let mut p = match template(args, Some(DesignKind::Sheet))? {
        Some((path, text, _)) => config::parse(&path, &text)?,
        None => make::sheet::SheetParams::default(),
    };
    if let Some(f) = flags {
        overlay(&mut p.ids, &f.ids);
        overlay_print(&mut p, &f.print);
    }
    Ok(p)
}

/// Lays the flags given on the command line over a design's parameters.
fn overlay_print(design: &mut impl make::PrintDesign, flags: &PrintArgs) {
    let fields = design.print_fields();
    overlay(fields.dict, &flags.dict);
    overlay(fields.size, &flags.size);
    overlay(fields.border, &flags.border);
    overlay(fields.quiet_zone, &flags.quiet_zone);
    overlay(fields.page, &flags.page);
    overlay(fields.dpi, &flags.dpi);
    if let Some(format) = &flags.format {
        *fields.format = artuga::output::artifact::FormatList::Text(format.clone());
    }
}
pub fn run(args: MakeArgs) -> Result<(), Error> {
    let kind = match &args.design {
        Some(MakeDesign::Marker(_)) => Some(DesignKind::Marker),
        Some(MakeDesign::Sheet(_)) => Some(DesignKind::Sheet),
        Some(MakeDesign::Artuga(_)) => Some(DesignKind::Artuga),
        Some(MakeDesign::Board(_)) => Some(DesignKind::Board),
        Some(MakeDesign::Array(_)) => Some(DesignKind::Array),
        None => template(&args, None)?.map(|t| t.2),
    };
    let (made, default_dir): (Made, PathBuf) = match kind {
        Some(DesignKind::Marker) => {
            let flags = match &args.design {
                Some(MakeDesign::Marker(f)) => Some(f),
                _ => None,
            };
            let p = marker_params(&args, flags)?;
            let made = make::marker::make(&p)?;
            let dir = PathBuf::from("out").join(format!("marker-{}-{}", dict_label(&made), p.id));
            (made, dir)
        }
        Some(DesignKind::Sheet) => {
            let flags = match &args.design {
                Some(MakeDesign::Sheet(f)) => Some(f),
                _ => None,
            };
            let p = sheet_params(&args, flags)?;
            let made = make::sheet::make(&p)?;
            let dir = PathBuf::from("out").join(format!("sheet-{}", dict_label(&made)));
            (made, dir)
        }
        Some(DesignKind::Artuga) => {
            let flags = match &args.design {
                Some(MakeDesign::Artuga(f)) => Some(f.as_ref()),
                _ => None,
            };
            let p = artuga_params(&args, flags)?;
            let made = make::artuga::make::make(&p)?;
            let dir = PathBuf::from("out").join(format!("artuga-{}-{}", dict_label(&made), p.id));
            (made, dir)
        }
        Some(DesignKind::Board) => {
            let flags = match &args.design {
                Some(MakeDesign::Board(f)) => Some(f.as_ref()),
                _ => None,
            };
            let p = board_params(&args, flags)?;
            let made = make::board::make::make(&p)?;
            let dir = PathBuf::from("out").join(format!("board-{}x{}", p.cols, p.rows));
            (made, dir)
        }
        Some(DesignKind::Array) => {
            let mut spec: artuga::designs::array::ArraySpec =
                match template(&args, Some(DesignKind::Array))? {
                    Some((path, text, _)) => config::parse(&path, &text)?,
                    None => artuga::designs::array::ArraySpec::default(),
                };
            if let Some(MakeDesign::Array(f)) = &args.design {
                overlay(&mut spec.footprint, &f.footprint);
                overlay(&mut spec.height, &f.height);
                overlay(&mut spec.dict, &f.dict);
                overlay(&mut spec.max_entrance, &f.max_entrance);
                if let Some(format) = &f.format {
                    spec.format = artuga::output::artifact::FormatList::Text(format.clone());
                }
            }
            (
                make::array::make::make(&spec)?,
                PathBuf::from("out").join("array"),
            )
        }
        Some(DesignKind::Kit) | None => (make::default_kit::make()?, PathBuf::from("out")),
    };
    let made = made.with_manifest();
    let dir = args.out.clone().unwrap_or(default_dir);
    artuga::output::write_all(&dir, &made.files, args.force)?;
    for line in make::artuga::make::summary(&made) {
        eprintln!("{line}");
    }
    println!("wrote {} files to {}", made.files.len(), dir.display());
    for f in &made.files {
        println!("  {}", Path::new(&f.path).display());
    }
    Ok(())
}

/// The dictionary name recorded in a design entry, for default folder names.
fn dict_label(made: &Made) -> String {
    made.designs
        .first()
        .and_then(|d| d["parameters"]["dictionary"].as_str())
        .unwrap_or("custom")
        .to_string()
}

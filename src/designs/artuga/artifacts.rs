//! The kit's artifacts: cut drawings per material and per stock sheet, labels, the PDF (assembly,
//! templates, bill of materials), STL models, sensor previews, `bom.json` and `drc.json`.

use super::pieces::{Material, Piece, x_range, y_range};
use super::{Kit, polygon};
use crate::error::Error;
use crate::model::geometry::{Point, Region};
use crate::model::units::format_mm;
use crate::output::FileRole;
use crate::output::artifact::{Artifact, Content, Raster};
use crate::output::drawing::{Drawing, Item, Layer as DrawingLayer, Role, Tone};
use crate::output::print::{PageSpec, print_page};
use crate::output::solid::{self, Mesh};

/// Thickness of the heated-bed plate in the models (mm).
pub const BED_MODEL_THICKNESS_MM: f64 = 3.0;

/// The three materials in the order files list them.
pub const MATERIALS: [Material; 3] = [Material::Aluminium, Material::Cork, Material::Tape];

/// Label text height on a piece: a fifth of a cell, between 1.5 and 6 mm.
fn label_size(kit: &Kit) -> f64 {
    (kit.plate.cell_mm * 0.2).clamp(1.5, 6.0)
}

fn label(at: Point, size_mm: f64, text: String) -> Item {
    Item::Text {
        at: Point::new(at.x - 0.9 * size_mm, at.y - 0.35 * size_mm),
        size_mm,
        text,
    }
}

/// A plate-sized drawing; `shift` maps the plate frame (centred) to the drawing (lower-left).
fn plate_canvas(kit: &Kit, title: &str) -> (Drawing, (f64, f64)) {
    let (w, h) = kit.plate.size_mm;
    let mut d = Drawing::new(w, h, title);
    d.description = format!(
        "{} kit for {}; plate {} x {} mm; mm, origin at the plate's lower-left corner",
        kit.plate.product,
        kit.plate.title,
        format_mm(w),
        format_mm(h)
    );
    (d, (w / 2.0, h / 2.0))
}

/// One material's cut file at assembly positions: cut outlines and engraved labels.
pub fn material_drawing(kit: &Kit, material: Material) -> Drawing {
    let layer = kit.layer(material);
    let (mut d, shift) = plate_canvas(
        kit,
        &format!("{} cut file, {}", material.name(), kit.plate.title),
    );
    let size = label_size(kit);
    d.layers.push(DrawingLayer {
        name: "cut".into(),
        role: Role::Cut,
        items: layer
            .cut
            .iter()
            .flatten()
            .map(|r| Item::Region {
                region: r.translated(shift.0, shift.1),
                fill: Tone::Black,
            })
            .collect(),
    });
    d.layers.push(DrawingLayer {
        name: "labels".into(),
        role: Role::Engrave,
        items: layer
            .pieces
            .iter()
            .map(|p| {
                label(
                    Point::new(p.label_at.x + shift.0, p.label_at.y + shift.1),
                    size,
                    p.code(),
                )
            })
            .collect(),
    });
    d
}

/// Every piece outlined with its label and the cells it covers, for the person assembling.
pub fn labels_drawing(kit: &Kit) -> Drawing {
    let (mut d, shift) = plate_canvas(kit, &format!("piece labels, {}", kit.plate.title));
    let size = label_size(kit);
    let mut outlines = Vec::new();
    let mut texts = Vec::new();
    for material in kit.materials() {
        for p in &kit.layer(material).pieces {
            let region = p.region.translated(shift.0, shift.1);
            // Drawn lines (not hairlines): this sheet is read by a person, printed or on screen.
            let (width_mm, dash_mm) = if material == Material::Tape {
                (0.15, Some(1.0))
            } else {
                (0.3, None)
            };
            for ring in std::iter::once(&region.outer).chain(region.holes.iter()) {
                outlines.push(Item::Line {
                    points: ring.clone(),
                    closed: true,
                    width_mm,
                    dash_mm,
                });
            }
            if material != Material::Tape {
                let at = Point::new(p.label_at.x + shift.0, p.label_at.y + shift.1);
                texts.push(label(at, size, p.code()));
                texts.push(Item::Text {
                    at: Point::new(at.x - 0.9 * size, at.y - 1.2 * size),
                    size_mm: size * 0.45,
                    text: p.cells_text(&kit.plate),
                });
            }
        }
    }
    d.layers.push(DrawingLayer {
        name: "outlines".into(),
        role: Role::Label,
        items: outlines,
    });
    d.layers.push(DrawingLayer {
        name: "labels".into(),
        role: Role::Label,
        items: texts,
    });
    d
}

/// The stock sheets of one material, each with its placed cut outlines and labels.
pub fn sheet_drawings(kit: &Kit, material: Material) -> Vec<Drawing> {
    let Some(index) = kit.layers.iter().position(|l| l.material == material) else {
        return Vec::new();
    };
    let layer = &kit.layers[index];
    let placements = &kit.placements[index];
    let (w, h) = kit.stack.sheet_mm;
    let size = label_size(kit);
    (0..kit.sheet_count(material))
        .map(|sheet| {
            let mut d = Drawing::new(
                w,
                h,
                &format!(
                    "{} sheet {} of {}",
                    material.name(),
                    sheet + 1,
                    kit.sheet_count(material)
                ),
            );
            d.description = format!(
                "{} stock sheet {} x {} mm; mm, origin at the sheet's lower-left corner",
                material.name(),
                format_mm(w),
                format_mm(h)
            );
            let mut cut = Vec::new();
            let mut labels = Vec::new();
            for ((piece, outline), place) in layer.pieces.iter().zip(&layer.cut).zip(placements) {
                if place.sheet != sheet {
                    continue;
                }
                cut.extend(outline.iter().map(|r| Item::Region {
                    region: place.apply_region(r),
                    fill: Tone::Black,
                }));
                labels.push(label(place.apply(piece.label_at), size, piece.code()));
            }
            d.layers.push(DrawingLayer {
                name: "cut".into(),
                role: Role::Cut,
                items: cut,
            });
            d.layers.push(DrawingLayer {
                name: "labels".into(),
                role: Role::Engrave,
                items: labels,
            });
            d
        })
        .collect()
}

/// How a sensor sees the plate: grey levels of bare aluminium, cork, tape and the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Modality {
    /// Visual camera: tape white, cork painted black, bare aluminium mid-grey, ground grey.
    Visual,
    /// Thermal camera, white-hot: taped aluminium hot, bare aluminium (low emissivity) and
    /// cork near ambient.
    Thermal,
    /// LiDAR intensity: retroreflective tape saturates; cork and (specular) bare aluminium dim.
    Lidar,
}

impl Modality {
    /// File-name word.
    pub fn name(self) -> &'static str {
        match self {
            Modality::Visual => "visual",
            Modality::Thermal => "thermal",
            Modality::Lidar => "lidar",
        }
    }

    /// (ground, bare aluminium, cork, tape) grey levels.
    fn levels(self) -> (u8, u8, u8, u8) {
        match self {
            Modality::Visual => (128, 170, 25, 230),
            Modality::Thermal => (50, 80, 60, 235),
            Modality::Lidar => (60, 20, 40, 255),
        }
    }
}

/// The as-built stack seen in one modality, with one cell of ground around the plate.
pub fn preview_drawing(kit: &Kit, modality: Modality) -> Drawing {
    let margin = kit.plate.cell_mm;
    let (w, h) = kit.plate.size_mm;
    let (ew, eh) = (w + 2.0 * margin, h + 2.0 * margin);
    let (ground, bare, cork, tape) = modality.levels();
    // Without tape the aluminium's top is painted matte white: white to the camera, as hot as
    // tape to the thermal camera (the same emissivity), diffuse and dimmer to the LiDAR.
    let aluminium = match (kit.stack.tape, modality) {
        (true, _) => bare,
        (false, Modality::Lidar) => 120,
        (false, _) => tape,
    };
    let mut d = Drawing::new(
        ew,
        eh,
        &format!("{} preview, {}", modality.name(), kit.plate.title),
    );
    let mut items = vec![Item::Region {
        region: Region::rectangle(0.0, 0.0, ew, eh),
        fill: Tone::Grey(ground),
    }];
    for (material, level) in [
        (Material::Aluminium, aluminium),
        (Material::Cork, cork),
        (Material::Tape, tape),
    ] {
        items.extend(kit.layer(material).pieces.iter().map(|p| Item::Region {
            region: p.region.translated(ew / 2.0, eh / 2.0),
            fill: Tone::Grey(level),
        }));
    }
    d.layers.push(DrawingLayer {
        name: "stack".into(),
        role: Role::Print,
        items,
    });
    d
}

/// The bill of materials as JSON.
pub fn bom(kit: &Kit) -> serde_json::Value {
    let s = &kit.stack;
    let size = |r: &Region| {
        let (x0, x1) = x_range(r);
        let (y0, y1) = y_range(r);
        [x1 - x0, y1 - y0]
    };
    let (sw, sh) = s.sheet_mm;
    let materials: Vec<serde_json::Value> = kit
        .materials()
        .into_iter()
        .enumerate()
        .map(|(index, m)| {
            let layer = kit.layer(m);
            let sheets = kit.sheet_count(m);
            let use_per_sheet: Vec<f64> = (0..sheets)
                .map(|sheet| {
                    let used: f64 = layer
                        .cut
                        .iter()
                        .zip(&kit.placements[index])
                        .filter(|(_, p)| p.sheet == sheet)
                        .map(|(c, _)| polygon::area(c))
                        .sum();
                    (used / (sw * sh) * 1e4).round() / 1e4
                })
                .collect();
            let thickness = match m {
                Material::Aluminium => s.aluminium_thickness_mm,
                Material::Cork => s.cork_thickness_mm,
                Material::Tape => s.tape_thickness_mm,
            };
            let all: Vec<Region> = layer.pieces.iter().map(|p| p.region.clone()).collect();
            let (x0, y0, x1, y1) = super::nesting::bounds(&all);
            serde_json::json!({
                "material": m,
                "thickness_mm": thickness,
                "pieces": layer.pieces.len(),
                "area_mm2": polygon::area(&all),
                "bounding_mm": [x1 - x0, y1 - y0],
                "kerf_mm": s.kerf_mm(m),
                "cut_offset_mm": s.cut_offset_mm(m),
                "sheets": sheets,
                "sheet_mm": [sw, sh],
                "sheet_use": use_per_sheet,
                "piece_list": layer.pieces.iter().map(|p| serde_json::json!({
                    "code": p.code(),
                    "cells": p.cells_text(&kit.plate),
                    "size_mm": size(&p.region),
                    "area_mm2": p.region.area(),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let tape = kit.layer(Material::Tape);
    let tape_length: f64 = tape.pieces.iter().map(|p| size(&p.region)[0]).sum();
    let cork_area: f64 = kit
        .layer(Material::Cork)
        .pieces
        .iter()
        .map(|p| p.region.area())
        .sum();
    let (w, h) = kit.plate.size_mm;
    let mut bom = serde_json::json!({
        kit.plate.noun.clone(): kit.plate.title,
        "plate_mm": [w, h],
        "bed_mm": [s.bed_mm.0, s.bed_mm.1],
        "bed_temperature_c": s.bed_temperature_c,
        "materials": materials,
    });
    if s.tape {
        bom["tape"] = serde_json::json!({"roll_width_mm": s.roll_width_mm, "strips": tape.pieces.len(), "length_mm": tape_length});
        bom["paint"] =
            serde_json::json!({"what": "cork top faces, matte black", "area_mm2": cork_area});
    } else {
        let aluminium_area: f64 = kit
            .layer(Material::Aluminium)
            .pieces
            .iter()
            .map(|p| p.region.area())
            .sum();
        bom["paint"] = serde_json::json!({
            "what": "cork top faces, matte black; aluminium top faces, matte white (LWIR emissivity > 0.9)",
            "area_mm2": cork_area,
            "aluminium_area_mm2": aluminium_area,
        });
    }
    bom["frame"] = serde_json::json!(format!(
        "plate frame: mm, origin at the {} centre, x right, y up; z up from the bed top",
        kit.plate.noun
    ));
    bom
}

/// The bill of materials as text lines (the PDF's last page).
fn bom_lines(kit: &Kit, bom: &serde_json::Value) -> Vec<String> {
    let s = &kit.stack;
    let mut lines = vec![
        format!(
            "Bill of materials: {} {}, plate {} x {} mm",
            kit.plate.product,
            kit.plate.title,
            format_mm(kit.plate.size_mm.0),
            format_mm(kit.plate.size_mm.1)
        ),
        format!(
            "Heated bed {} x {} mm at {} C (cork is rated to ~105 C)",
            format_mm(s.bed_mm.0),
            format_mm(s.bed_mm.1),
            s.bed_temperature_c
        ),
        String::new(),
    ];
    for m in bom["materials"].as_array().into_iter().flatten() {
        lines.push(format!(
            "{}: {} mm thick, {} pieces, {} mm2, on {} sheet(s) of {} x {} mm, kerf {} mm, cut offset {} mm",
            m["material"].as_str().unwrap_or(""),
            format_mm(m["thickness_mm"].as_f64().unwrap_or(0.0)),
            m["pieces"],
            format_mm(m["area_mm2"].as_f64().unwrap_or(0.0)),
            m["sheets"],
            format_mm(s.sheet_mm.0),
            format_mm(s.sheet_mm.1),
            format_mm(m["kerf_mm"].as_f64().unwrap_or(0.0)),
            format_mm(m["cut_offset_mm"].as_f64().unwrap_or(0.0)),
        ));
        for p in m["piece_list"].as_array().into_iter().flatten() {
            let size = p["size_mm"].as_array().cloned().unwrap_or_default();
            lines.push(format!(
                "    {}  {} x {} mm  {}",
                p["code"].as_str().unwrap_or(""),
                format_mm(size.first().and_then(|v| v.as_f64()).unwrap_or(0.0)),
                format_mm(size.get(1).and_then(|v| v.as_f64()).unwrap_or(0.0)),
                p["cells"].as_str().unwrap_or("")
            ));
        }
    }
    lines.push(String::new());
    if s.tape {
        lines.push(format!(
            "Tape: {} strips, {} mm of {} mm wide retroreflective tape",
            bom["tape"]["strips"],
            format_mm(bom["tape"]["length_mm"].as_f64().unwrap_or(0.0)),
            format_mm(s.roll_width_mm)
        ));
    }
    lines.push(format!(
        "Paint: {} mm2 of cork top faces, matte black",
        format_mm(bom["paint"]["area_mm2"].as_f64().unwrap_or(0.0))
    ));
    if let Some(area) = bom["paint"]["aluminium_area_mm2"].as_f64() {
        lines.push(format!(
            "Paint: {} mm2 of aluminium top faces, matte white (LWIR emissivity > 0.9; bare aluminium, 0.03-0.09, reads cold)",
            format_mm(area)
        ));
    }
    lines
}

/// Appends text-only pages (`title`, `lines`: see [`text_pages`]) to the end of the kit's PDF
/// among `artifacts` (`make artuga --envelope`'s table); false when there is no PDF (a kit
/// made without the `pdf` format).
pub fn append_pdf_pages(artifacts: &mut [Artifact], title: &str, lines: &[String]) -> bool {
    for a in artifacts.iter_mut() {
        if let Content::Pdf { pages, .. } = &mut a.content {
            pages.extend(text_pages(title, lines));
            return true;
        }
    }
    false
}

/// A text-only A4 page (portrait), lines from the top; continues on more pages if needed.
fn text_pages(title: &str, lines: &[String]) -> Vec<Drawing> {
    let (w, h, margin, pitch, size) = (210.0, 297.0, 15.0, 4.2, 3.0);
    let per_page = ((h - 2.0 * margin) / pitch) as usize;
    lines
        .chunks(per_page.max(1))
        .map(|chunk| {
            let mut d = Drawing::new(w, h, title);
            let items = chunk
                .iter()
                .enumerate()
                .map(|(i, t)| Item::Text {
                    at: Point::new(margin, h - margin - i as f64 * pitch),
                    size_mm: size,
                    text: t.clone(),
                })
                .collect();
            d.layers.push(DrawingLayer {
                name: "text".into(),
                role: Role::Label,
                items,
            });
            d
        })
        .collect()
}

/// The solid model of one material (mm; plate frame, bed top at z = 0).
pub fn material_mesh(kit: &Kit, material: Material) -> Mesh {
    let s = &kit.stack;
    let (z0, z1) = match material {
        Material::Aluminium => (0.0, s.aluminium_thickness_mm),
        Material::Cork => (0.0, s.cork_thickness_mm),
        Material::Tape => (
            s.aluminium_thickness_mm,
            s.aluminium_thickness_mm + s.tape_thickness_mm,
        ),
    };
    let mut mesh = Mesh::new();
    if material == Material::Tape {
        // The tape as laid: strips butt against each other, so the model extrudes the tape
        // area of each aluminium piece whole (a solid per strip would share faces with its
        // neighbours and not be a closed manifold).
        for p in &kit.layer(Material::Aluminium).pieces {
            for region in polygon::offset(std::slice::from_ref(&p.region), -s.tape_inset_mm) {
                mesh.append(&solid::extrude(&region, z0, z1));
            }
        }
    } else {
        for p in &kit.layer(material).pieces {
            mesh.append(&solid::extrude(&p.region, z0, z1));
        }
    }
    mesh
}

/// The heated-bed plate under the stack.
pub fn bed_mesh(kit: &Kit) -> Mesh {
    let (w, h) = kit.stack.bed_mm;
    solid::cuboid(
        -w / 2.0,
        -h / 2.0,
        -BED_MODEL_THICKNESS_MM,
        w / 2.0,
        h / 2.0,
        0.0,
    )
}

/// Every artifact of the kit for the chosen formats (checked against [`super::KIT_FORMATS`]).
pub fn kit_artifacts(
    kit: &Kit,
    formats: &[String],
    page: &PageSpec,
    dpi: f64,
) -> Result<Vec<Artifact>, Error> {
    let has = |f: &str| formats.iter().any(|x| x == f);
    let cut = |path: String, content: Content, material: Material| {
        Artifact::new(path, content, FileRole::Cut).material(material.name())
    };
    let mut artifacts = Vec::new();
    for material in kit.materials() {
        let drawing = material_drawing(kit, material);
        let sheets = sheet_drawings(kit, material);
        let name = material.name();
        if has("svg") {
            artifacts.push(cut(
                format!("{name}.svg"),
                Content::Svg(drawing.clone()),
                material,
            ));
            for (i, s) in sheets.iter().enumerate() {
                artifacts.push(cut(
                    format!("{name}-sheet{}.svg", i + 1),
                    Content::Svg(s.clone()),
                    material,
                ));
            }
        }
        if has("dxf") {
            artifacts.push(cut(format!("{name}.dxf"), Content::Dxf(drawing), material));
            for (i, s) in sheets.into_iter().enumerate() {
                artifacts.push(cut(
                    format!("{name}-sheet{}.dxf", i + 1),
                    Content::Dxf(s),
                    material,
                ));
            }
        }
    }
    if has("svg") {
        artifacts.push(Artifact::new(
            "labels.svg",
            Content::Svg(labels_drawing(kit)),
            FileRole::Label,
        ));
    }
    let bom = bom(kit);
    if has("pdf") {
        let legend = vec![
            format!(
                "{} assembly, {}: AL = aluminium ({}), CK = cork (paint matte black).",
                kit.plate.product,
                kit.plate.title,
                if kit.stack.tape {
                    "covered by tape TP"
                } else {
                    "paint matte white"
                }
            ),
            "Lay every piece flush on the heated bed as drawn. 1:1 - print at 100 % / actual size."
                .to_string(),
        ];
        let mut pages = vec![print_page(&labels_drawing(kit), &legend, page)?];
        for material in kit.materials() {
            let caption = vec![format!(
                "{} template 1:1: red = cut outline (offset {} mm from nominal), black = labels. Print at 100 %.",
                material.name(),
                format_mm(kit.stack.cut_offset_mm(material))
            )];
            pages.push(print_page(
                &material_drawing(kit, material),
                &caption,
                page,
            )?);
        }
        pages.extend(text_pages("bill of materials", &bom_lines(kit, &bom)));
        artifacts.push(Artifact::new(
            format!("{}-kit.pdf", kit.plate.stem),
            Content::Pdf {
                title: format!("{} kit {}", kit.plate.product, kit.plate.title),
                pages,
            },
            FileRole::Print,
        ));
    }
    if has("stl") {
        let stl = |mesh, name: &str| Content::Stl {
            mesh,
            name: name.to_string(),
        };
        let mut assembly = bed_mesh(kit);
        for material in kit.materials() {
            let mesh = material_mesh(kit, material);
            assembly.append(&mesh);
            artifacts.push(
                Artifact::new(
                    format!("{}.stl", material.name()),
                    stl(mesh, material.name()),
                    FileRole::Model,
                )
                .material(material.name()),
            );
        }
        artifacts.push(Artifact::new(
            "bed.stl",
            stl(bed_mesh(kit), "heated bed"),
            FileRole::Model,
        ));
        artifacts.push(Artifact::new(
            "assembly.stl",
            stl(assembly, "assembly"),
            FileRole::Model,
        ));
    }
    if has("png") {
        for modality in [Modality::Visual, Modality::Thermal, Modality::Lidar] {
            artifacts.push(Artifact::new(
                format!("preview-{}.png", modality.name()),
                Content::Png(Raster::new(preview_drawing(kit, modality), dpi)?),
                FileRole::Report,
            ));
        }
    }
    artifacts.push(Artifact::new("bom.json", Content::json(&bom), FileRole::Report).units("mm"));
    artifacts.push(
        Artifact::new(
            "drc.json",
            Content::json(&serde_json::json!({"findings": kit.findings})),
            FileRole::Report,
        )
        .units("mm"),
    );
    Ok(artifacts)
}

/// Pieces of a layer (re-exported for tests).
pub fn pieces(kit: &Kit, material: Material) -> &[Piece] {
    &kit.layer(material).pieces
}

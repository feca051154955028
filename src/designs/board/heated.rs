//! The board as built (the ArTuga paper, §3.2.1): a heated bed, a cork plate painted white with
//! one through-pocket per circle, and an aluminium disc painted black in each pocket, resting on
//! the bed. Hot discs, cooler cork: the same pattern to the thermal and the visual camera.
//!
//! Cut files: the cork plate (outline + one DXF CIRCLE per pocket) and the discs nested on the
//! aluminium stock (DXF CIRCLEs), kerf-compensated when the kerf is given (pockets shrink and
//! discs and the outline grow by kerf/2) and with the disc's fit taken off its radius. Models:
//! cork plate, discs and bed as STL (mm). A bill of materials with the paint instructions, and
//! design rules: the bed holds the plate, the cork web between pockets and the disc diameter
//! are at least the shop's minimum feature once the kerf is taken, and the row count is odd.

use super::CircleBoard;
use crate::designs::artuga::drc::{Finding, Severity};
use crate::model::geometry::{Point, Region};
use crate::model::units::format_mm;
use crate::output::drawing::{Drawing, Item, Role, Tone};
use crate::output::solid::{Mesh, cuboid, extrude};

/// The numbers of a board kit (mm, °C).
#[derive(Debug, Clone, PartialEq)]
pub struct BoardKit {
    /// The board.
    pub board: CircleBoard,
    /// Cork cutter kerf, and whether the files are compensated for it.
    pub kerf_cork_mm: (f64, bool),
    /// Aluminium cutter kerf, and whether the files are compensated for it.
    pub kerf_aluminium_mm: (f64, bool),
    /// Radial clearance taken off each disc.
    pub fit_mm: f64,
    /// Cork plate thickness.
    pub cork_thickness_mm: f64,
    /// Disc thickness.
    pub aluminium_thickness_mm: f64,
    /// Heated bed (width, height).
    pub bed_mm: (f64, f64),
    /// Bed set-point.
    pub bed_temperature_c: f64,
    /// Aluminium stock sheet (width, height).
    pub sheet_mm: (f64, f64),
    /// The shop's minimum feature.
    pub min_feature_mm: f64,
    /// Whether even row counts were allowed (reported by the design rules).
    pub allow_even_rows: bool,
}

/// Sides of the polygons that stand for circles in the STL models.
const CIRCLE_SIDES: usize = 96;

impl BoardKit {
    fn compensation(kerf: (f64, bool)) -> f64 {
        if kerf.1 { kerf.0 / 2.0 } else { 0.0 }
    }

    /// Radius of a pocket's cut path (cut inside the hole).
    pub fn pocket_cut_radius_mm(&self) -> f64 {
        self.board.diameter_mm() / 2.0 - Self::compensation(self.kerf_cork_mm)
    }

    /// Radius of a disc as it comes out (nominal minus the fit).
    pub fn disc_radius_mm(&self) -> f64 {
        self.board.diameter_mm() / 2.0 - self.fit_mm
    }

    /// Radius of a disc's cut path.
    pub fn disc_cut_radius_mm(&self) -> f64 {
        self.disc_radius_mm() + Self::compensation(self.kerf_aluminium_mm)
    }

    /// The cork plate's cut file: outline (kerf-compensated outward) and the pockets.
    pub fn cork_drawing(&self) -> Drawing {
        let (w, h) = self.board.extent_mm();
        let grow = Self::compensation(self.kerf_cork_mm);
        let margin = 5.0 + grow;
        let mut d = Drawing::new(w + 2.0 * margin, h + 2.0 * margin, "cork plate");
        d.description = format!(
            "Cork plate {} x {} x {} mm with {} through-pockets of {} mm; paint the top white (matte).",
            format_mm(w),
            format_mm(h),
            format_mm(self.cork_thickness_mm),
            self.board.count(),
            format_mm(self.board.diameter_mm())
        );
        let cut = &mut d.layer("cut", Role::Cut).items;
        cut.push(Item::Region {
            region: Region::rectangle(margin - grow, margin - grow, w + 2.0 * grow, h + 2.0 * grow),
            fill: Tone::White,
        });
        for c in self.board.centres_drawing_mm() {
            cut.push(Item::Circle {
                centre: Point::new(c.x + margin, c.y + margin),
                radius_mm: self.pocket_cut_radius_mm(),
                fill: Tone::White,
            });
        }
        d.layer("engrave", Role::Engrave).items.push(Item::Text {
            at: Point::new(margin + 2.0, margin + 2.0),
            size_mm: 3.0,
            text: format!(
                "artuga board {}x{} s{} d{} (bottom)",
                self.board.cols(),
                self.board.rows(),
                format_mm(self.board.spacing_mm()),
                format_mm(self.board.diameter_mm())
            ),
        });
        d
    }

    /// The discs nested in rows on as many aluminium sheets as needed, one drawing per sheet.
    pub fn disc_sheets(&self) -> Vec<Drawing> {
        let r = self.disc_cut_radius_mm();
        let gap = (2.0 * self.kerf_aluminium_mm.0)
            .max(self.min_feature_mm)
            .max(2.0);
        let pitch = 2.0 * r + gap;
        let (sw, sh) = self.sheet_mm;
        let per_row = ((sw - gap) / pitch).floor().max(0.0) as usize;
        let per_col = ((sh - gap) / pitch).floor().max(0.0) as usize;
        let per_sheet = (per_row * per_col).max(1);
        let sheets = self.board.count().div_ceil(per_sheet);
        (0..sheets)
            .map(|s| {
                let mut d = Drawing::new(sw, sh, &format!("aluminium discs, sheet {}", s + 1));
                d.description = format!(
                    "Aluminium discs of {} mm (cut path radius {} mm), {} mm thick; paint the top black (matte, emissivity > 0.9).",
                    format_mm(2.0 * self.disc_radius_mm()),
                    format_mm(r),
                    format_mm(self.aluminium_thickness_mm)
                );
                let cut = &mut d.layer("cut", Role::Cut).items;
                let first = s * per_sheet;
                for k in first..(first + per_sheet).min(self.board.count()) {
                    let i = k - first;
                    let (col, row) = (i % per_row.max(1), i / per_row.max(1));
                    cut.push(Item::Circle {
                        centre: Point::new(
                            gap + r + col as f64 * pitch,
                            sh - gap - r - row as f64 * pitch,
                        ),
                        radius_mm: r,
                        fill: Tone::Black,
                    });
                }
                d
            })
            .collect()
    }

    /// Number of discs that fit one aluminium sheet (0 when a disc does not fit at all).
    fn discs_per_sheet(&self) -> usize {
        let r = self.disc_cut_radius_mm();
        let gap = (2.0 * self.kerf_aluminium_mm.0)
            .max(self.min_feature_mm)
            .max(2.0);
        let pitch = 2.0 * r + gap;
        let (sw, sh) = self.sheet_mm;
        (((sw - gap) / pitch).floor().max(0.0) * ((sh - gap) / pitch).floor().max(0.0)) as usize
    }

    fn circle_ring(centre: Point, r: f64) -> Vec<Point> {
        (0..CIRCLE_SIDES)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / CIRCLE_SIDES as f64;
                Point::new(centre.x + r * t.cos(), centre.y + r * t.sin())
            })
            .collect()
    }

    /// The cork plate as a solid on the bed (z from 0), mm.
    pub fn cork_mesh(&self) -> Mesh {
        let (w, h) = self.board.extent_mm();
        let r = self.board.diameter_mm() / 2.0;
        let region = Region {
            outer: Region::rectangle(0.0, 0.0, w, h).outer,
            holes: self
                .board
                .centres_drawing_mm()
                .into_iter()
                .map(|c| {
                    let mut ring = Self::circle_ring(c, r);
                    ring.reverse();
                    ring
                })
                .collect(),
        };
        extrude(&region, 0.0, self.cork_thickness_mm)
    }

    /// The discs in their pockets, mm.
    pub fn disc_mesh(&self) -> Mesh {
        let mut mesh = Mesh::new();
        for c in self.board.centres_drawing_mm() {
            let region = Region {
                outer: Self::circle_ring(c, self.disc_radius_mm()),
                holes: Vec::new(),
            };
            mesh.append(&extrude(&region, 0.0, self.aluminium_thickness_mm));
        }
        mesh
    }

    /// The bed under the plate (centred, 3 mm thick, below z = 0).
    pub fn bed_mesh(&self) -> Mesh {
        let (w, h) = self.board.extent_mm();
        let (bw, bh) = self.bed_mm;
        let (x0, y0) = ((w - bw) / 2.0, (h - bh) / 2.0);
        cuboid(x0, y0, -3.0, x0 + bw, y0 + bh, 0.0)
    }

    /// The design rules (see the module doc).
    pub fn check(&self) -> Vec<Finding> {
        let mut out = Vec::new();
        let (w, h) = self.board.extent_mm();
        let (bw, bh) = self.bed_mm;
        let fits = (w <= bw && h <= bh) || (h <= bw && w <= bh);
        if !fits {
            out.push(Finding {
                rule: "bed-size",
                severity: Severity::Error,
                field: "bed",
                message: format!(
                    "the plate is {} x {} mm but the bed is {} x {} mm; use a larger bed (e.g. a silicone heater pad) or a smaller spacing",
                    format_mm(w),
                    format_mm(h),
                    format_mm(bw),
                    format_mm(bh)
                ),
            });
        }
        let pitch = self.board.spacing_mm() * std::f64::consts::SQRT_2;
        let web = pitch - self.board.diameter_mm() - self.kerf_cork_mm.0;
        if web < self.min_feature_mm {
            out.push(Finding {
                rule: "circle-gap",
                severity: Severity::Error,
                field: "diameter",
                message: format!(
                    "the cork between neighbouring pockets is {} mm after the {} mm kerf, below the minimum feature {} mm; use a smaller diameter or a larger spacing",
                    format_mm(web),
                    format_mm(self.kerf_cork_mm.0),
                    format_mm(self.min_feature_mm)
                ),
            });
        }
        let margin_web = self.board.margin_mm() - self.kerf_cork_mm.0;
        if margin_web < self.min_feature_mm {
            out.push(Finding {
                rule: "margin",
                severity: Severity::Error,
                field: "margin",
                message: format!(
                    "the cork between the outer pockets and the plate edge is {} mm after the kerf, below the minimum feature {} mm",
                    format_mm(margin_web),
                    format_mm(self.min_feature_mm)
                ),
            });
        }
        if 2.0 * self.disc_radius_mm() < self.min_feature_mm.max(2.0 * self.kerf_aluminium_mm.0) {
            out.push(Finding {
                rule: "min-feature",
                severity: Severity::Error,
                field: "diameter",
                message: format!(
                    "discs of {} mm are below what the shop cuts ({} mm)",
                    format_mm(2.0 * self.disc_radius_mm()),
                    format_mm(self.min_feature_mm)
                ),
            });
        }
        if self.discs_per_sheet() == 0 {
            out.push(Finding {
                rule: "sheet-size",
                severity: Severity::Error,
                field: "sheet",
                message: "a disc does not fit the aluminium sheet".to_string(),
            });
        }
        if self.board.rows().is_multiple_of(2) {
            out.push(Finding {
                rule: "even-rows",
                severity: Severity::Warning,
                field: "rows",
                message: format!(
                    "{} rows (allowed by --allow-even-rows): OpenCV's asymmetric-grid detector may return this board in either order",
                    self.board.rows()
                ),
            });
        }
        if self.aluminium_thickness_mm < self.cork_thickness_mm - 0.5 {
            out.push(Finding {
                rule: "flush",
                severity: Severity::Warning,
                field: "aluminium-thickness",
                message: format!(
                    "discs of {} mm sit {} mm below the {} mm cork: the pocket walls shade them at oblique views",
                    format_mm(self.aluminium_thickness_mm),
                    format_mm(self.cork_thickness_mm - self.aluminium_thickness_mm),
                    format_mm(self.cork_thickness_mm)
                ),
            });
        }
        if self.bed_temperature_c > 105.0 {
            out.push(Finding {
                rule: "bed-temperature",
                severity: Severity::Warning,
                field: "bed-temperature",
                message: format!(
                    "{} °C is above cork's service limit (~105 °C)",
                    self.bed_temperature_c
                ),
            });
        }
        out
    }

    /// The bill of materials and instructions as JSON.
    pub fn bom(&self) -> serde_json::Value {
        let (w, h) = self.board.extent_mm();
        let r = self.board.diameter_mm() / 2.0;
        let pocket_area = std::f64::consts::PI * r * r * self.board.count() as f64;
        let disc_area =
            std::f64::consts::PI * self.disc_radius_mm().powi(2) * self.board.count() as f64;
        serde_json::json!({
            "design": "circle board",
            "pattern": {"cols": self.board.cols(), "rows": self.board.rows(),
                "spacing_mm": self.board.spacing_mm(), "diameter_mm": self.board.diameter_mm()},
            "materials": [
                {"material": "cork", "thickness_mm": self.cork_thickness_mm, "pieces": 1,
                 "size_mm": [w, h], "area_mm2": w * h - pocket_area,
                 "pockets": self.board.count(), "pocket_cut_radius_mm": self.pocket_cut_radius_mm(),
                 "kerf_mm": self.kerf_cork_mm.0, "compensated": self.kerf_cork_mm.1},
                {"material": "aluminium", "thickness_mm": self.aluminium_thickness_mm,
                 "pieces": self.board.count(), "disc_diameter_mm": 2.0 * self.disc_radius_mm(),
                 "cut_radius_mm": self.disc_cut_radius_mm(), "area_mm2": disc_area,
                 "fit_mm": self.fit_mm, "kerf_mm": self.kerf_aluminium_mm.0,
                 "compensated": self.kerf_aluminium_mm.1,
                 "sheets": self.board.count().div_ceil(self.discs_per_sheet().max(1)),
                 "sheet_mm": [self.sheet_mm.0, self.sheet_mm.1]},
                {"material": "heated bed", "size_mm": [self.bed_mm.0, self.bed_mm.1],
                 "set_point_c": self.bed_temperature_c},
                {"material": "paint", "items": [
                    "cork top: white, matte (light to the visual camera; the cork stays cooler)",
                    "disc tops: black, matte, LWIR emissivity > 0.9 (bare aluminium, 0.03-0.09, would look cold to the thermal camera)"]},
            ],
            "assembly": [
                "Cut the cork plate and the discs from the DXF files (CIRCLE entities; units mm).",
                "Paint the cork top white and the disc tops black before assembly; keep the disc bottoms bare for contact.",
                "Lay the plate on the bed, engraved side down, and press a disc into every pocket so that it touches the bed.",
                "Heat the bed to the set-point and wait for a steady state (about 15 min) before calibrating.",
            ],
        })
    }
}

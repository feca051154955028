//! Design-rule check: what a shop, the heated bed or the sensors would reject.
//!
//! Each rule has an id, a severity and a one-line message. Errors stop `make` (nothing is
//! written); warnings are reported and written to `drc.json` (`--strict` turns them into
//! errors); notes say what was done about a condition (e.g. tape split into strips).

use super::Kit;
use super::pieces::Material;
use crate::model::units::format_mm;

/// Cork's service limit (°C): expanded cork is rated to about 105 °C (max ~120 °C).
pub const CORK_LIMIT_C: f64 = 105.0;
/// Bed set-point above which cork is near its limit (°C).
pub const CORK_CAUTION_C: f64 = 100.0;
/// Minimum share of an aluminium piece the tape must cover; bare aluminium (LWIR emissivity
/// 0.03–0.09) reads cold to a thermal camera.
pub const MIN_TAPE_COVERAGE: f64 = 0.8;
/// Largest thickness difference between aluminium and cork that still counts as flush (mm).
pub const FLUSH_TOLERANCE_MM: f64 = 0.05;
/// The predicted thermal contrast (tape minus cork, as the camera reads them) the kit must
/// give, in multiples of the camera's NETD: ten NETDs keep the marker's cells apart by a
/// signal-to-noise ratio of 10 per pixel.
pub const MIN_CONTRAST_NETDS: f64 = 10.0;

/// How serious a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// Information: a condition the kit already handles.
    Note,
    /// The kit can be built but will work worse than it should.
    Warning,
    /// The kit cannot be built as designed.
    Error,
}

/// One finding.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Finding {
    /// Rule id: `min-feature`, `kerf-feature`, `bed-size`, `tape-roll`, `bare-aluminium`,
    /// `bed-temperature`, `bed-ambient`, `thermal-contrast`, `flush`, `small-piece`.
    pub rule: &'static str,
    /// Severity.
    pub severity: Severity,
    /// The field of the design it concerns.
    pub field: &'static str,
    /// One line saying what is wrong and what would be right.
    pub message: String,
}

fn finding(
    rule: &'static str,
    severity: Severity,
    field: &'static str,
    message: String,
) -> Finding {
    Finding {
        rule,
        severity,
        field,
        message,
    }
}

/// Runs every rule.
pub fn check(kit: &Kit) -> Vec<Finding> {
    let s = &kit.stack;
    let plate = &kit.plate;
    let cell = plate.cell_mm;
    let mut out = Vec::new();
    if cell < s.min_feature_mm {
        out.push(finding(
            "min-feature",
            Severity::Error,
            plate.size_field,
            format!(
                "cell {} mm is below the shop's minimum feature {} mm; make the {} larger",
                format_mm(cell),
                format_mm(s.min_feature_mm),
                plate.noun
            ),
        ));
    }
    let kerf = s.kerf_cork_mm.0.max(s.kerf_aluminium_mm.0);
    if cell < 2.0 * kerf {
        out.push(finding(
            "kerf-feature",
            Severity::Error,
            plate.size_field,
            format!(
                "cell {} mm is below twice the kerf ({} mm); the beam would burn whole cells",
                format_mm(cell),
                format_mm(2.0 * kerf)
            ),
        ));
    }
    let (pw, ph) = plate.size_mm;
    let (bw, bh) = s.bed_mm;
    let fits = |a: f64, b: f64| a <= bw + 1e-9 && b <= bh + 1e-9;
    if !(fits(pw, ph) || fits(ph, pw)) {
        out.push(finding(
            "bed-size",
            Severity::Error,
            "bed",
            format!(
                "plate {} x {} mm is larger than the heated bed {} x {} mm; choose a larger bed or a smaller {}",
                format_mm(pw),
                format_mm(ph),
                format_mm(bw),
                format_mm(bh),
                plate.noun
            ),
        ));
    }
    let tape = kit.layer(Material::Tape);
    let aluminium = kit.layer(Material::Aluminium);
    // The tape rules (a kit without tape has its aluminium painted instead).
    for piece in aluminium.pieces.iter().filter(|_| s.tape) {
        let strips: Vec<_> = tape
            .pieces
            .iter()
            .filter(|t| t.cells == piece.cells)
            .collect();
        let (x0, x1) = super::pieces::x_range(&piece.region);
        let (y0, y1) = super::pieces::y_range(&piece.region);
        if (x1 - x0).min(y1 - y0) > s.roll_width_mm + 1e-9 {
            out.push(finding(
                "tape-roll",
                Severity::Note,
                "tape-roll-width",
                format!(
                    "tape on {} is wider than the {} mm roll: cut into {} strips",
                    piece.code(),
                    format_mm(s.roll_width_mm),
                    strips.len()
                ),
            ));
        }
        let covered: f64 = strips.iter().map(|t| t.region.area()).sum();
        let coverage = covered / piece.region.area();
        if coverage < MIN_TAPE_COVERAGE {
            out.push(finding(
                "bare-aluminium",
                Severity::Warning,
                "tape-inset",
                format!(
                    "tape covers only {:.0} % of {} (below {:.0} %); bare aluminium (emissivity 0.03-0.09) reads cold to a thermal camera",
                    coverage * 100.0,
                    piece.code(),
                    MIN_TAPE_COVERAGE * 100.0
                ),
            ));
        }
    }
    if s.bed_temperature_c > CORK_LIMIT_C {
        out.push(finding(
            "bed-temperature",
            Severity::Error,
            "bed-temperature",
            format!(
                "{} °C is above cork's service limit (~{CORK_LIMIT_C} °C)",
                s.bed_temperature_c
            ),
        ));
    } else if s.bed_temperature_c > CORK_CAUTION_C {
        out.push(finding(
            "bed-temperature",
            Severity::Warning,
            "bed-temperature",
            format!("{} °C is at cork's service limit (~{CORK_LIMIT_C} °C); keep the bed at or below {CORK_CAUTION_C} °C", s.bed_temperature_c),
        ));
    }
    if s.bed_temperature_c <= s.ambient_c {
        out.push(finding(
            "bed-ambient",
            Severity::Error,
            "bed-temperature",
            format!(
                "bed {} °C is not above the ambient {} °C: tape and cork read alike, the thermal camera sees no marker; set the bed above ambient",
                s.bed_temperature_c, s.ambient_c
            ),
        ));
    } else {
        let p = crate::model::heat::predict(
            s.bed_temperature_c,
            s.ambient_c,
            s.cork_thickness_mm,
            s.aluminium_thickness_mm,
            s.tape_thickness_mm,
        );
        let needed = MIN_CONTRAST_NETDS * s.camera_netd_k;
        if p.contrast_k < needed {
            out.push(finding(
                "thermal-contrast",
                Severity::Warning,
                "bed-temperature",
                format!(
                    "predicted thermal contrast {:.2} K (tape {:.2} °C, cork {:.2} °C at {} °C ambient) is below {MIN_CONTRAST_NETDS} x the camera's NETD ({} K = {:.2} K); raise the bed temperature or use thicker cork",
                    p.contrast_k,
                    p.tape_apparent_c,
                    p.cork_apparent_c,
                    s.ambient_c,
                    s.camera_netd_k,
                    needed
                ),
            ));
        }
    }
    let mismatch = (s.aluminium_thickness_mm - s.cork_thickness_mm).abs();
    if mismatch > FLUSH_TOLERANCE_MM {
        out.push(finding(
            "flush",
            Severity::Warning,
            "aluminium-thickness",
            format!(
                "aluminium {} mm and cork {} mm differ by {} mm; both stand on the bed, so the top is not flush",
                format_mm(s.aluminium_thickness_mm),
                format_mm(s.cork_thickness_mm),
                format_mm(mismatch)
            ),
        ));
    }
    for layer in &kit.layers {
        for piece in &layer.pieces {
            let (x0, x1) = super::pieces::x_range(&piece.region);
            let (y0, y1) = super::pieces::y_range(&piece.region);
            let smallest = (x1 - x0).min(y1 - y0);
            if smallest < s.min_feature_mm {
                out.push(finding(
                    "small-piece",
                    Severity::Warning,
                    "min-feature",
                    format!(
                        "{} piece {} is {} mm across, below the minimum feature {} mm",
                        layer.material.name(),
                        piece.code(),
                        format_mm(smallest),
                        format_mm(s.min_feature_mm)
                    ),
                ));
            }
        }
    }
    out
}

/// The findings that stop the build: errors, and warnings too when `strict`.
pub fn blocking(findings: &[Finding], strict: bool) -> Vec<&Finding> {
    findings
        .iter()
        .filter(|f| f.severity == Severity::Error || (strict && f.severity == Severity::Warning))
        .collect()
}

//! `artuga make artuga`: the multi-material fabrication kit of the ArTuga marker.

use crate::designs::artuga::{ArtugaParams, KIT_FORMATS, Kit, artifacts as files, drc};
use crate::designs::{Made, check_dpi};
use crate::error::Error;
use crate::output::print::PageSpec;

/// Builds the kit's artifacts, or fails on bad input or on design-rule errors (and, with
/// `strict`, warnings): then nothing is produced.
pub fn make(params: &ArtugaParams) -> Result<Made, Error> {
    let formats = params.format.resolve(&KIT_FORMATS)?;
    let page = PageSpec::parse(&params.page)?;
    let dpi = check_dpi(params.dpi)?;
    let kit = Kit::new(params)?;
    let blocking = drc::blocking(&kit.findings, params.strict);
    if let Some(first) = blocking.first() {
        let more = blocking.len() - 1;
        let tail = if more > 0 {
            format!(" (and {more} more)")
        } else {
            String::new()
        };
        let severity = serde_json::to_value(first.severity).expect("JSON");
        return Err(Error::invalid(
            first.field,
            format!(
                "design rule {} ({}): {}{tail}",
                first.rule,
                severity.as_str().unwrap_or(""),
                first.message
            ),
        ));
    }
    let artifacts = files::kit_artifacts(&kit, &formats, &page, dpi)?;
    let s = &kit.stack;
    let marker = kit.marker.as_ref().expect("an ArTuga kit has its marker");
    let mut entry = crate::designs::marker::design_entry(
        marker,
        "artuga",
        serde_json::json!({
            "plate_mm": kit.plate.size_mm.0,
            "kerf_cork_mm": s.kerf_cork_mm.0,
            "kerf_cork_compensated": s.kerf_cork_mm.1,
            "kerf_aluminium_mm": s.kerf_aluminium_mm.0,
            "kerf_aluminium_compensated": s.kerf_aluminium_mm.1,
            "fit_mm": s.fit_mm,
            "tape_inset_mm": s.tape_inset_mm,
            "cork_thickness_mm": s.cork_thickness_mm,
            "aluminium_thickness_mm": s.aluminium_thickness_mm,
            "tape_thickness_mm": s.tape_thickness_mm,
            "tape_roll_width_mm": s.roll_width_mm,
            "bed_mm": [s.bed_mm.0, s.bed_mm.1],
            "bed_temperature_c": s.bed_temperature_c,
            "ambient_temperature_c": s.ambient_c,
            "camera_netd_k": s.camera_netd_k,
            "thermal_prediction": crate::model::heat::predict(
                s.bed_temperature_c,
                s.ambient_c,
                s.cork_thickness_mm,
                s.aluminium_thickness_mm,
                s.tape_thickness_mm,
            ),
            "sheet_mm": [s.sheet_mm.0, s.sheet_mm.1],
            "min_feature_mm": s.min_feature_mm,
            "corner_gap_mm": s.corner_gap_mm,
            "formats": formats,
        }),
    );
    entry["findings"] = serde_json::to_value(&kit.findings).expect("JSON");
    Ok(Made {
        artifacts,
        designs: vec![entry],
    })
}

/// The human summary of the design-rule check, one line per finding (for stderr).
pub fn summary(made: &Made) -> Vec<String> {
    made.designs
        .iter()
        .flat_map(|d| d["findings"].as_array().cloned().unwrap_or_default())
        .map(|f| {
            format!(
                "drc {} {}: {}",
                f["severity"].as_str().unwrap_or(""),
                f["rule"].as_str().unwrap_or(""),
                f["message"].as_str().unwrap_or("")
            )
        })
        .collect()
}

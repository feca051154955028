//! Serialisers: each file format is one module that only writes a [`crate::output::drawing::Drawing`]
//! (or several, one per page; SVG, PDF, PNG, DXF) or a [`crate::output::solid::Mesh`] (STL) into bytes.
//! They make no design decisions.

pub mod dxf;
pub mod pdf;
pub mod png;
pub mod stl;
pub mod svg;

/// Formats a coordinate with at most 4 decimals (0.1 µm in mm), trailing zeros removed,
/// so that files are compact and byte-identical across runs.
pub(crate) fn num(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn numbers_are_compact_and_never_negative_zero() {
        assert_eq!(super::num(12.0), "12");
        assert_eq!(super::num(-0.00001), "0");
        assert_eq!(super::num(36.666666), "36.6667");
    }
}

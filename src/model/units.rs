//! Physical lengths as users type them (`220mm`, `22cm`, `0.22m`, `8.66in`).
//!
//! Designs are in millimetres inside the crate; this module is the one place that turns a
//! user's length with a unit into millimetres, and says clearly what was wrong otherwise.

use thiserror::Error;

/// Why a length could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LengthError {
    /// The text has no unit or an unknown one.
    #[error(
        "{field}: '{text}' has no known unit; write a number followed by mm, cm, m or in (e.g. 220mm)"
    )]
    Unit {
        /// The field or flag being read.
        field: String,
        /// The text as given.
        text: String,
    },
    /// The number part is not a number.
    #[error(
        "{field}: '{text}' is not a number with a unit; write e.g. 220mm, 22cm, 0.22m or 8.66in"
    )]
    Number {
        /// The field or flag being read.
        field: String,
        /// The text as given.
        text: String,
    },
    /// The length is beyond what a workshop makes or a sensor sees.
    #[error("{field}: '{text}' is too large; allowed up to {MAX_LENGTH_M} m")]
    TooLarge {
        /// The field or flag being read.
        field: String,
        /// The text as given.
        text: String,
    },
    /// The length is zero, negative or not finite.
    #[error("{field}: '{text}' must be a positive length (greater than 0)")]
    NotPositive {
        /// The field or flag being read.
        field: String,
        /// The text as given.
        text: String,
    },
}

/// The longest length any field accepts (m): a marker, kit, board, array or tape roll larger
/// than this is not made in a workshop, and a value beyond it is a typo or hostile input that
/// would otherwise become a huge allocation or a non-finite coordinate downstream.
pub const MAX_LENGTH_M: f64 = 10.0;

/// Millimetres per unit for every unit we accept.
const UNITS: [(&str, f64); 4] = [("mm", 1.0), ("cm", 10.0), ("in", 25.4), ("m", 1000.0)];

/// Parses a positive length with a unit (`mm`, `cm`, `m`, `in`) into millimetres.
///
/// `field` names the flag or config field in the error message.
///
/// ```
/// assert_eq!(artuga::model::units::parse_length_mm("size", "22cm").unwrap(), 220.0);
/// assert!(artuga::model::units::parse_length_mm("size", "220").is_err());
/// ```
pub fn parse_length_mm(field: &str, text: &str) -> Result<f64, LengthError> {
    let trimmed = text.trim();
    let (number, scale) = UNITS
        .iter()
        .find_map(|(unit, scale)| trimmed.strip_suffix(unit).map(|n| (n.trim(), *scale)))
        .ok_or_else(|| LengthError::Unit {
            field: field.to_string(),
            text: text.to_string(),
        })?;
    let value: f64 = number.parse().map_err(|_| LengthError::Number {
        field: field.to_string(),
        text: text.to_string(),
    })?;
    let mm = value * scale;
    if !mm.is_finite() || mm <= 0.0 {
        return Err(LengthError::NotPositive {
            field: field.to_string(),
            text: text.to_string(),
        });
    }
    if mm > MAX_LENGTH_M * 1000.0 {
        return Err(LengthError::TooLarge {
            field: field.to_string(),
            text: text.to_string(),
        });
    }
    Ok(mm)
}

/// Like [`parse_length_mm`] but also accepts zero (`0`, `0mm`), for clearances such as kerf.
pub fn parse_clearance_mm(field: &str, text: &str) -> Result<f64, LengthError> {
    let trimmed = text.trim();
    if trimmed == "0" {
        return Ok(0.0);
    }
    match parse_length_mm(field, text) {
        Err(LengthError::NotPositive { .. })
            if trimmed
                .trim_end_matches(|c: char| c.is_ascii_alphabetic())
                .trim()
                .parse::<f64>()
                == Ok(0.0) =>
        {
            Ok(0.0)
        }
        other => other,
    }
}

/// Parses `WxH` with a unit (`300x300mm`, `30cmx30cm`) into millimetres.
pub fn parse_size_mm(field: &str, text: &str) -> Result<(f64, f64), LengthError> {
    let bad = || LengthError::Number {
        field: field.to_string(),
        text: text.to_string(),
    };
    let (w, h) = text.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let unit: String = h
        .trim()
        .chars()
        .skip_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    let w_text = if w.trim().ends_with(|c: char| c.is_ascii_alphabetic()) {
        w.trim().to_string()
    } else {
        format!("{}{unit}", w.trim())
    };
    let width = parse_length_mm(field, &w_text).map_err(|_| bad())?;
    let height = parse_length_mm(field, h).map_err(|_| bad())?;
    Ok((width, height))
}

/// A length in mm for a message: as [`format_mm`] where that shows it (0.001 mm to 10⁹ mm), and
/// in scientific notation with 3 significant digits where it would read 0 or run to many digits
/// (`1e-300` → `1e-300`, not `0`; `1e300` → `1e300`, not 301 digits).
pub fn display_mm(mm: f64) -> String {
    if mm != 0.0 && mm.is_finite() && !(0.0005..1e9).contains(&mm.abs()) {
        let s = format!("{mm:.2e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        format!("{mantissa}e{exponent}")
    } else {
        format_mm(mm)
    }
}

/// Formats millimetres compactly (up to 3 decimals, trailing zeros removed).
pub fn format_mm(mm: f64) -> String {
    let s = format!("{mm:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_lengths_stay_short_and_never_read_zero() {
        assert_eq!(display_mm(1e-300), "1e-300");
        assert_eq!(display_mm(1e300), "1e300");
        assert_eq!(display_mm(0.000167), "1.67e-4");
        assert_eq!(display_mm(0.5), "0.5");
        assert_eq!(display_mm(220.0), "220");
        assert_eq!(display_mm(0.0), "0");
    }

    #[test]
    fn every_unit_converts_to_millimetres() {
        assert_eq!(parse_length_mm("size", "220mm").unwrap(), 220.0);
        assert_eq!(parse_length_mm("size", "22cm").unwrap(), 220.0);
        assert_eq!(parse_length_mm("size", "0.22m").unwrap(), 220.0);
        assert!((parse_length_mm("size", "1in").unwrap() - 25.4).abs() < 1e-12);
        assert_eq!(parse_length_mm("size", " 50 mm ").unwrap(), 50.0);
    }

    #[test]
    fn missing_unit_non_numeric_and_non_positive_are_refused() {
        assert!(matches!(
            parse_length_mm("size", "220"),
            Err(LengthError::Unit { .. })
        ));
        assert!(matches!(
            parse_length_mm("size", "abcmm"),
            Err(LengthError::Number { .. })
        ));
        assert!(matches!(
            parse_length_mm("size", "0mm"),
            Err(LengthError::NotPositive { .. })
        ));
        assert!(matches!(
            parse_length_mm("size", "-5cm"),
            Err(LengthError::NotPositive { .. })
        ));
        assert!(matches!(
            parse_length_mm("size", "infmm"),
            Err(LengthError::NotPositive { .. })
        ));
        let message = parse_length_mm("size", "220").unwrap_err().to_string();
        assert!(message.starts_with("size:"), "{message}");
    }

    #[test]
    fn clearances_accept_zero_and_sizes_take_one_unit() {
        assert_eq!(parse_clearance_mm("kerf", "0").unwrap(), 0.0);
        assert_eq!(parse_clearance_mm("kerf", "0mm").unwrap(), 0.0);
        assert_eq!(parse_clearance_mm("kerf", "0.3mm").unwrap(), 0.3);
        assert!(parse_clearance_mm("kerf", "-0.3mm").is_err());
        assert_eq!(parse_size_mm("bed", "300x200mm").unwrap(), (300.0, 200.0));
        assert_eq!(parse_size_mm("bed", "30cmx0.2m").unwrap(), (300.0, 200.0));
        assert!(parse_size_mm("bed", "300").is_err());
    }

    #[test]
    fn millimetres_format_compactly() {
        assert_eq!(format_mm(220.0), "220");
        assert_eq!(format_mm(36.666666), "36.667");
        assert_eq!(format_mm(0.5), "0.5");
    }
}

//! Templates: TOML files whose keys are the CLI flags of one design (`design = "marker"`).

use crate::error::Error;
use serde::de::DeserializeOwned;

/// Which design a template describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignKind {
    /// `artuga make marker`.
    Marker,
    /// `artuga make sheet`.
    Sheet,
    /// `artuga make artuga` (the fabrication kit).
    Artuga,
    /// `artuga make board` (the circle calibration board).
    Board,
    /// `artuga make array` (the spatial marker array).
    Array,
    /// `artuga make` (the default kit).
    Kit,
}

impl DesignKind {
    /// The designs by their template names.
    pub const NAMES: [(&'static str, DesignKind); 6] = [
        ("marker", DesignKind::Marker),
        ("sheet", DesignKind::Sheet),
        ("artuga", DesignKind::Artuga),
        ("board", DesignKind::Board),
        ("array", DesignKind::Array),
        ("kit", DesignKind::Kit),
    ];

    /// The design a template's `design` key names.
    pub fn from_name(name: &str) -> Option<DesignKind> {
        Self::NAMES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, k)| *k)
    }
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

fn config_error(path: &str, text: &str, error: &toml::de::Error) -> Error {
    let (line, column) = error.span().map_or((1, 1), |s| line_column(text, s.start));
    Error::Config {
        path: path.to_string(),
        line,
        column,
        message: error.message().trim().replace('\n', "; "),
    }
}

/// Reads a template file's text.
pub fn read(path: &str) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_string(),
        source,
    })
}

/// Whether a template is JSON (its first non-blank character is `{`) rather than TOML.
fn is_json(text: &str) -> bool {
    text.trim_start().starts_with('{')
}

/// A JSON template as a TOML table (same keys), or its parse error with line and column.
fn json_table(path: &str, text: &str) -> Result<toml::Table, Error> {
    serde_json::from_str::<toml::Table>(text).map_err(|e| Error::json(path, e))
}

/// A template's error at the first place `key` appears in its text (line and column).
fn error_at(path: &str, text: &str, key: &str, message: String) -> Error {
    let (line, column) = line_column(text, text.find(key).unwrap_or(0));
    Error::Config {
        path: path.to_string(),
        line,
        column,
        message,
    }
}

/// The `design` key of a template (`marker` when absent).
pub fn design_of(path: &str, text: &str) -> Result<DesignKind, Error> {
    let table: toml::Table = if is_json(text) {
        json_table(path, text)?
    } else {
        toml::from_str(text).map_err(|e| config_error(path, text, &e))?
    };
    match table.get("design") {
        None => Ok(DesignKind::Marker),
        Some(toml::Value::String(s)) if s == "kit" => match table.keys().find(|k| *k != "design") {
            // The default kit is fixed: a key beside `design` would be silently ignored.
            Some(key) => Err(error_at(
                path,
                text,
                key,
                format!(
                    "{key}: design = \"kit\" (the default kit) takes no other keys; to set parameters, use design = \"artuga\", \"board\", \"array\" or \"marker\""
                ),
            )),
            None => Ok(DesignKind::Kit),
        },
        Some(toml::Value::String(s)) if DesignKind::from_name(s).is_some() => {
            Ok(DesignKind::from_name(s).expect("checked"))
        }
        Some(other) => Err(error_at(
            path,
            text,
            "design",
            format!(
                "design = {other} is not a design; allowed: \"marker\", \"sheet\", \"artuga\", \"board\", \"array\", \"kit\""
            ),
        )),
    }
}

/// Parses a template into a design's parameters (unknown keys are errors, with line and column).
/// JSON templates (a `{ … }` object with the same keys) are read too.
pub fn parse<T: DeserializeOwned>(path: &str, text: &str) -> Result<T, Error> {
    if is_json(text) {
        return serde_json::from_str(text).map_err(|e| Error::json(path, e));
    }
    toml::from_str(text).map_err(|e| config_error(path, text, &e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::designs::marker::MarkerParams;

    #[test]
    fn a_type_error_names_line_and_column() {
        let text = "design = \"marker\"\ndict = \"4x4_50\"\nid = \"seven\"\n";
        let error = parse::<MarkerParams>("t.toml", text)
            .unwrap_err()
            .to_string();
        assert!(error.starts_with("t.toml: line 3, column 6:"), "{error}");
        assert!(!error.contains('\n'));
    }

    #[test]
    fn an_unknown_key_is_refused() {
        let error = parse::<MarkerParams>("t.toml", "colour = 3\n")
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("line 1, column 1") && error.contains("colour"),
            "{error}"
        );
    }

    #[test]
    fn json_templates_read_like_toml() {
        let text = r#"{"design": "marker", "dict": "4x4_50", "id": 3, "size": "50mm"}"#;
        assert_eq!(design_of("t.json", text).unwrap(), DesignKind::Marker);
        let p: MarkerParams = parse("t.json", text).unwrap();
        assert_eq!((p.id, p.size.as_str()), (3, "50mm"));
        let e = parse::<MarkerParams>("t.json", "{\"colour\": 1}")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.json: line 1") && e.contains("colour"),
            "{e}"
        );
    }

    #[test]
    fn the_design_key_selects_the_design() {
        assert_eq!(
            design_of("t", "design = \"sheet\"\n").unwrap(),
            DesignKind::Sheet
        );
        assert_eq!(design_of("t", "id = 3\n").unwrap(), DesignKind::Marker);
        assert!(design_of("t", "design = \"boat\"\n").is_err());
        assert!(design_of("t", "design = \n").is_err());
    }
}

//! The one parser for dictionary files: artuga's text format and OpenCV's dictionary YAML.
//!
//! **artuga text format** (`dictionaries/*.txt`): `# key: value` header lines — `name`, `bits`
//! (marker side in cells), `codes` (number of codes), `min_distance` (minimum Hamming distance
//! including rotations, see [`super::min_distance`]) and optionally `max_correction_bits` —
//! then one code per line, id 0 first, `bits²` characters `0`/`1`, row-major from the top-left
//! cell, 1 = white. Other lines starting with `#` are comments; blank lines are ignored.
//!
//! **OpenCV YAML** (as `cv::aruco::Dictionary::writeDictionary` writes it): `nmarkers`,
//! `markersize`, optional `maxCorrectionBits`, and `marker_<i>: "0101…"` per code in the same
//! bit order.

use super::{Code, Dictionary};
use thiserror::Error;

/// Why a dictionary could not be read or built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DictionaryError {
    /// A line of a dictionary file is malformed.
    #[error("{source_name}: line {line}, column {column}: {reason}")]
    Syntax {
        /// File name (or dictionary name) being read.
        source_name: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// The file is well-formed but its contents are inconsistent.
    #[error("{source_name}: {reason}")]
    Invalid {
        /// File name (or dictionary name) being read.
        source_name: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
}

fn syntax(source_name: &str, line: usize, column: usize, reason: String) -> DictionaryError {
    DictionaryError::Syntax {
        source_name: source_name.to_string(),
        line,
        column,
        reason,
    }
}

/// Parses a bit string of `expected` characters `0`/`1` into a code.
fn parse_bits(
    source_name: &str,
    line: usize,
    first_column: usize,
    text: &str,
    expected: usize,
) -> Result<Code, DictionaryError> {
    let mut cells = Vec::with_capacity(expected);
    for (i, ch) in text.chars().enumerate() {
        match ch {
            '0' => cells.push(false),
            '1' => cells.push(true),
            other => {
                return Err(syntax(
                    source_name,
                    line,
                    first_column + i,
                    format!("unexpected character '{other}' in a code; allowed: 0 and 1"),
                ));
            }
        }
    }
    if cells.len() != expected {
        return Err(syntax(
            source_name,
            line,
            first_column,
            format!(
                "a code has {} bits; expected {expected} (bits × bits)",
                cells.len()
            ),
        ));
    }
    Ok(Code::from_cells(&cells))
}

fn parse_number<T: std::str::FromStr>(
    source_name: &str,
    line: usize,
    column: usize,
    key: &str,
    value: &str,
) -> Result<T, DictionaryError> {
    value.trim().parse().map_err(|_| {
        syntax(
            source_name,
            line,
            column,
            format!(
                "{key} must be a non-negative integer, found '{}'",
                value.trim()
            ),
        )
    })
}

/// Column (1-based) of `part` inside `line` (both slices of the same text).
fn column_of(line: &str, part: &str) -> usize {
    part.as_ptr() as usize - line.as_ptr() as usize + 1
}

/// Parses artuga's text format. `source_name` names the file in error messages.
pub fn parse_text(source_name: &str, text: &str) -> Result<Dictionary, DictionaryError> {
    let mut name = None;
    let mut bits: Option<usize> = None;
    let mut count: Option<usize> = None;
    let mut stated_distance: Option<u32> = None;
    let mut max_correction: Option<u32> = None;
    let mut codes = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        let line = raw.trim_end_matches('\r');
        let content = line.trim();
        if content.is_empty() {
            continue;
        }
        if let Some(comment) = content.strip_prefix('#') {
            let Some((key, value)) = comment.split_once(':') else {
                continue;
            };
            let key = key.trim();
            let column = column_of(line, value);
            match key {
                "name" => name = Some(value.trim().to_string()),
                "bits" => bits = Some(parse_number(source_name, line_no, column, key, value)?),
                "codes" => count = Some(parse_number(source_name, line_no, column, key, value)?),
                "min_distance" => {
                    stated_distance = Some(parse_number(source_name, line_no, column, key, value)?)
                }
                "max_correction_bits" => {
                    max_correction = Some(parse_number(source_name, line_no, column, key, value)?)
                }
                _ => {}
            }
            continue;
        }
        let Some(bits) = bits else {
            return Err(syntax(
                source_name,
                line_no,
                1,
                "a code comes before the '# bits: N' header line".to_string(),
            ));
        };
        if bits == 0 || bits > super::MAX_BITS {
            return Err(DictionaryError::Invalid {
                source_name: source_name.to_string(),
                reason: format!(
                    "bits {bits} is out of range; allowed 1..={}",
                    super::MAX_BITS
                ),
            });
        }
        codes.push(parse_bits(
            source_name,
            line_no,
            column_of(line, content),
            content,
            bits * bits,
        )?);
    }
    let bits = bits.ok_or_else(|| DictionaryError::Invalid {
        source_name: source_name.to_string(),
        reason: "missing header line '# bits: N'".to_string(),
    })?;
    if let Some(count) = count
        && count != codes.len()
    {
        return Err(DictionaryError::Invalid {
            source_name: source_name.to_string(),
            reason: format!(
                "header says codes: {count} but the file holds {}",
                codes.len()
            ),
        });
    }
    let name = name.unwrap_or_else(|| stem(source_name));
    let dictionary = Dictionary::new(&name, bits, codes)
        .map_err(|e| rename(e, source_name))?
        .with_max_correction_bits(max_correction);
    if let Some(stated) = stated_distance
        && stated != dictionary.min_distance()
    {
        return Err(DictionaryError::Invalid {
            source_name: source_name.to_string(),
            reason: format!(
                "header says min_distance: {stated} but the codes have minimum distance {}",
                dictionary.min_distance()
            ),
        });
    }
    Ok(dictionary)
}

/// Parses OpenCV's dictionary YAML (`nmarkers`, `markersize`, `maxCorrectionBits`,
/// `marker_<i>: "…"`). The dictionary is named after the file's stem.
pub fn parse_opencv_yaml(source_name: &str, text: &str) -> Result<Dictionary, DictionaryError> {
    let mut count: Option<usize> = None;
    let mut bits: Option<usize> = None;
    let mut max_correction: Option<u32> = None;
    let mut markers: Vec<(usize, usize, usize, String)> = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        let line = raw.trim_end_matches('\r');
        let content = line.trim();
        if content.is_empty()
            || content.starts_with('#')
            || content.starts_with('%')
            || content == "---"
        {
            continue;
        }
        let Some((key, value)) = content.split_once(':') else {
            return Err(syntax(
                source_name,
                line_no,
                column_of(line, content),
                "expected 'key: value' (nmarkers, markersize, maxCorrectionBits or marker_<i>)"
                    .to_string(),
            ));
        };
        let key = key.trim();
        let column = column_of(line, value);
        match key {
            "nmarkers" => count = Some(parse_number(source_name, line_no, column, key, value)?),
            "markersize" => bits = Some(parse_number(source_name, line_no, column, key, value)?),
            "maxCorrectionBits" => {
                max_correction = Some(parse_number(source_name, line_no, column, key, value)?)
            }
            _ => {
                if let Some(i) = key.strip_prefix("marker_") {
                    let id: usize = parse_number(
                        source_name,
                        line_no,
                        column_of(line, key),
                        "marker index",
                        i,
                    )?;
                    let unquoted = value.trim().trim_matches('"');
                    markers.push((id, line_no, column_of(line, unquoted), unquoted.to_string()));
                }
                // Other keys (OpenCV may add some) are ignored.
            }
        }
    }
    let bits = bits.ok_or_else(|| DictionaryError::Invalid {
        source_name: source_name.to_string(),
        reason: "missing 'markersize'".to_string(),
    })?;
    if bits == 0 || bits > super::MAX_BITS {
        return Err(DictionaryError::Invalid {
            source_name: source_name.to_string(),
            reason: format!(
                "markersize {bits} is out of range; allowed 1..={}",
                super::MAX_BITS
            ),
        });
    }
    let count = count.ok_or_else(|| DictionaryError::Invalid {
        source_name: source_name.to_string(),
        reason: "missing 'nmarkers'".to_string(),
    })?;
    // Every marker must be listed, so a count beyond the listed ones is refused before it
    // becomes an allocation (a hostile `nmarkers: 18446744073709551615` would otherwise ask
    // for exabytes).
    if count > markers.len() {
        return Err(DictionaryError::Invalid {
            source_name: source_name.to_string(),
            reason: format!(
                "nmarkers: {count} but the file lists {} markers; allowed: the number of marker_<i> lines",
                markers.len()
            ),
        });
    }
    let mut codes: Vec<Option<Code>> = vec![None; count];
    for (id, line_no, column, text) in &markers {
        let code = parse_bits(source_name, *line_no, *column, text, bits * bits)?;
        let slot = codes.get_mut(*id).ok_or_else(|| {
            syntax(
                source_name,
                *line_no,
                1,
                format!(
                    "marker_{id} is beyond nmarkers: {count}; allowed marker_0..marker_{}",
                    count.saturating_sub(1)
                ),
            )
        })?;
        *slot = Some(code);
    }
    let codes = codes
        .into_iter()
        .enumerate()
        .map(|(id, c)| {
            c.ok_or_else(|| DictionaryError::Invalid {
                source_name: source_name.to_string(),
                reason: format!("marker_{id} is missing (nmarkers: {count})"),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Dictionary::new(&stem(source_name), bits, codes)
        .map_err(|e| rename(e, source_name))?
        .with_max_correction_bits(max_correction))
}

/// Parses the ArUco library's custom dictionary format (`Dictionary::loadFromFile`: a line
/// `name NAME`, a line `nbits N` with N = bits² cells, then one code per line, id 0 first, N
/// characters `0`/`1` row-major from the top-left cell, 1 = white; blank lines are skipped).
pub fn parse_aruco_text(source_name: &str, text: &str) -> Result<Dictionary, DictionaryError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let mut header = |key: &str| -> Result<(usize, String), DictionaryError> {
        let (number, line) = lines.next().ok_or_else(|| DictionaryError::Invalid {
            source_name: source_name.to_string(),
            reason: format!("missing the '{key}' line (ArUco dictionary: name, nbits, codes)"),
        })?;
        let mut tokens = line.split_whitespace();
        match (tokens.next(), tokens.next()) {
            (Some(k), Some(v)) if k == key => Ok((number, v.to_string())),
            _ => Err(syntax(
                source_name,
                number,
                1,
                format!("expected '{key} <value>' (ArUco dictionary: name, nbits, codes)"),
            )),
        }
    };
    let (_, name) = header("name")?;
    let (nbits_line, nbits) = header("nbits")?;
    let cells: usize = nbits
        .parse()
        .ok()
        .filter(|&n: &usize| (1..=super::MAX_BITS * super::MAX_BITS).contains(&n))
        .ok_or_else(|| {
            syntax(
                source_name,
                nbits_line,
                7,
                format!(
                    "nbits '{nbits}' is out of range; allowed 1..={}",
                    super::MAX_BITS * super::MAX_BITS
                ),
            )
        })?;
    let bits = (1..=super::MAX_BITS)
        .find(|b| b * b == cells)
        .ok_or_else(|| {
            syntax(
                source_name,
                nbits_line,
                7,
                format!("nbits {cells} is not a square number of cells; allowed 1, 4, 9, …, 64"),
            )
        })?;
    let codes = lines
        .map(|(number, line)| parse_bits(source_name, number, 1, line.trim(), cells))
        .collect::<Result<Vec<_>, _>>()?;
    Dictionary::new(&name, bits, codes).map_err(|e| rename(e, source_name))
}

/// Parses any of the formats: OpenCV YAML when the text has `markersize`/`nmarkers` keys, the
/// ArUco library's when it starts with a `name` line followed by an `nbits` line, else
/// artuga's text format.
pub fn parse_any(source_name: &str, text: &str) -> Result<Dictionary, DictionaryError> {
    let mut first = text.lines().filter(|l| !l.trim().is_empty());
    if let (Some(a), Some(b)) = (first.next(), first.next())
        && a.trim_start().starts_with("name ")
        && b.trim_start().starts_with("nbits ")
    {
        return parse_aruco_text(source_name, text);
    }
    let looks_like_yaml = text.lines().any(|l| {
        let l = l.trim_start();
        l.starts_with("markersize:") || l.starts_with("nmarkers:") || l.starts_with("%YAML")
    });
    if looks_like_yaml {
        parse_opencv_yaml(source_name, text)
    } else {
        parse_text(source_name, text)
    }
}

/// Writes a dictionary in artuga's text format (the format [`parse_text`] reads).
pub fn write_text(dictionary: &Dictionary, source: &str) -> String {
    let mut out = String::new();
    out.push_str("# artuga dictionary\n");
    out.push_str(&format!("# name: {}\n", dictionary.name()));
    out.push_str(&format!("# bits: {}\n", dictionary.bits()));
    out.push_str(&format!("# codes: {}\n", dictionary.len()));
    out.push_str(&format!("# min_distance: {}\n", dictionary.min_distance()));
    out.push_str(&format!(
        "# max_correction_bits: {}\n",
        dictionary.correctable_bits()
    ));
    out.push_str(&format!("# source: {source}\n"));
    out.push_str("# One code per line, id 0 first: bits*bits characters '0'/'1', row-major from the top-left\n");
    out.push_str("# cell (top row first), 1 = white, as cv2.aruco.generateImageMarker draws the id inside its border.\n");
    for code in dictionary.codes() {
        out.push_str(&code.to_bit_string(dictionary.bits()));
        out.push('\n');
    }
    out
}

fn stem(source_name: &str) -> String {
    std::path::Path::new(source_name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| source_name.to_string())
}

fn rename(error: DictionaryError, source_name: &str) -> DictionaryError {
    match error {
        DictionaryError::Invalid { reason, .. } => DictionaryError::Invalid {
            source_name: source_name.to_string(),
            reason,
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_format_round_trips() {
        let text = "# name: tiny\n# bits: 2\n# codes: 2\n1000\n1100\n";
        let dictionary = parse_text("tiny.txt", text).unwrap();
        assert_eq!(dictionary.name(), "tiny");
        assert_eq!(dictionary.len(), 2);
        let again = parse_text("again.txt", &write_text(&dictionary, "test")).unwrap();
        assert_eq!(again.codes(), dictionary.codes());
        assert_eq!(again.min_distance(), dictionary.min_distance());
    }

    #[test]
    fn a_bad_character_is_reported_with_line_and_column() {
        let text = "# bits: 2\n1000\n10x0\n";
        let error = parse_text("bad.txt", text).unwrap_err();
        assert_eq!(
            error,
            DictionaryError::Syntax {
                source_name: "bad.txt".into(),
                line: 3,
                column: 3,
                reason: "unexpected character 'x' in a code; allowed: 0 and 1".into()
            }
        );
    }

    #[test]
    fn a_wrong_header_distance_or_count_is_refused() {
        assert!(parse_text("d.txt", "# bits: 2\n# min_distance: 3\n1000\n1100\n").is_err());
        assert!(parse_text("c.txt", "# bits: 2\n# codes: 3\n1000\n1100\n").is_err());
        assert!(parse_text("w.txt", "# bits: 2\n100\n").is_err());
    }

    #[test]
    fn opencv_yaml_is_read_in_marker_order() {
        let yaml = "%YAML:1.0\nnmarkers: 2\nmarkersize: 2\nmaxCorrectionBits: 0\nmarker_1: \"1100\"\nmarker_0: \"1000\"\n";
        let dictionary = parse_any("mine.yml", yaml).unwrap();
        assert_eq!(dictionary.name(), "mine");
        assert_eq!(dictionary.code(0).unwrap().to_bit_string(2), "1000");
        assert_eq!(dictionary.code(1).unwrap().to_bit_string(2), "1100");
        assert_eq!(dictionary.max_correction_bits(), Some(0));
        let missing = parse_any("m.yml", "nmarkers: 2\nmarkersize: 2\nmarker_0: \"1000\"\n");
        assert!(missing.is_err());
    }
}

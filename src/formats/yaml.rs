//! The YAML subset OpenCV FileStorage and ROS files use: block mappings, flow sequences, tags
//! and comments, read line by line with each value's line kept for error messages (OpenCV's
//! `%YAML:1.0` header is not valid YAML 1.2 for general-purpose parsers).

use crate::model::camera::CameraError;

/// A value of the YAML subset camera files use.
#[derive(Debug, Clone)]
pub(crate) enum Value {
    /// A scalar (unquoted), possibly empty (null).
    Scalar(String),
    /// A flow sequence `[a, b, …]`: items with their lines.
    Sequence(Vec<(String, usize)>),
    /// A block mapping.
    Map(Vec<Entry>),
}

#[derive(Debug, Clone)]
pub(crate) struct Entry {
    pub(crate) key: String,
    pub(crate) line: usize,
    pub(crate) value: Value,
}

pub(crate) struct Line<'a> {
    pub(crate) number: usize,
    pub(crate) indent: usize,
    pub(crate) text: &'a str,
}

/// The line without its comment (`#` at the start or after a blank, outside quotes).
pub(crate) fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    let mut previous_blank = true;
    for (i, c) in line.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '"' || c == '\'' => quote = Some(c),
            None if c == '#' && previous_blank => return &line[..i],
            None => {}
        }
        previous_blank = c == ' ' || c == '\t';
    }
    line
}

pub(crate) fn unquote(s: &str) -> String {
    let s = s.trim();
    for q in ['"', '\''] {
        if s.len() >= 2 && s.starts_with(q) && s.ends_with(q) {
            return s[1..s.len() - 1].to_string();
        }
    }
    s.to_string()
}

pub(crate) struct Reader<'a> {
    pub(crate) source_name: &'a str,
    pub(crate) lines: Vec<Line<'a>>,
    pub(crate) at: usize,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(source_name: &'a str, text: &'a str) -> Reader<'a> {
        let lines = text
            .lines()
            .enumerate()
            .filter_map(|(i, raw)| {
                let content = strip_comment(raw.trim_end_matches('\r'));
                let text = content.trim_end();
                let trimmed = text.trim_start();
                if trimmed.is_empty()
                    || trimmed.starts_with('%')
                    || trimmed == "---"
                    || trimmed == "..."
                {
                    return None;
                }
                Some(Line {
                    number: i + 1,
                    indent: text.len() - trimmed.len(),
                    text: trimmed,
                })
            })
            .collect();
        Reader {
            source_name,
            lines,
            at: 0,
        }
    }

    pub(crate) fn error(&self, line: usize, reason: impl Into<String>) -> CameraError {
        CameraError::Syntax {
            source_name: self.source_name.to_string(),
            line,
            reason: reason.into(),
        }
    }

    pub(crate) fn document(&mut self) -> Result<Vec<Entry>, CameraError> {
        let Some(first) = self.lines.first() else {
            return Ok(Vec::new());
        };
        let indent = first.indent;
        let entries = self.map(indent, "")?;
        if let Some(line) = self.lines.get(self.at) {
            return Err(self.error(line.number, "unexpected indentation"));
        }
        Ok(entries)
    }

    pub(crate) fn map(&mut self, indent: usize, parent: &str) -> Result<Vec<Entry>, CameraError> {
        let mut entries: Vec<Entry> = Vec::new();
        while let Some(line) = self.lines.get(self.at) {
            if line.indent < indent {
                break;
            }
            let number = line.number;
            if line.indent > indent {
                return Err(self.error(number, "unexpected indentation"));
            }
            let text = line.text;
            if text.starts_with("- ") || text == "-" {
                return Err(self.error(
                    number,
                    "block sequences ('- item') are not supported; write [a, b, …]",
                ));
            }
            let colon = text
                .char_indices()
                .find(|&(i, c)| c == ':' && text[i + 1..].chars().next().is_none_or(|n| n == ' '))
                .map(|(i, _)| i);
            let Some(colon) = colon else {
                return Err(self.error(number, format!("expected 'key: value', found '{text}'")));
            };
            let key = unquote(&text[..colon]);
            let label = if parent.is_empty() {
                key.clone()
            } else {
                format!("{parent}: {key}")
            };
            if entries.iter().any(|e| e.key == key) {
                return Err(self.error(number, format!("{label}: duplicate key")));
            }
            let mut rest = text[colon + 1..].trim();
            if rest.starts_with('!') {
                // A tag such as `!!opencv-matrix`: the structure follows.
                rest = rest.split_once(' ').map_or("", |(_, r)| r.trim());
            }
            self.at += 1;
            let value = if rest.is_empty() {
                match self.lines.get(self.at) {
                    Some(next) if next.indent > indent => {
                        Value::Map(self.map(next.indent, &label)?)
                    }
                    _ => Value::Scalar(String::new()),
                }
            } else if rest.starts_with('[') {
                Value::Sequence(self.sequence(&label, number, rest)?)
            } else if rest.starts_with('{') {
                return Err(self.error(
                    number,
                    format!("{label}: flow mappings {{…}} are not supported; use one key per line"),
                ));
            } else {
                Value::Scalar(unquote(rest))
            };
            entries.push(Entry {
                key,
                line: number,
                value,
            });
        }
        Ok(entries)
    }

    /// A flow sequence starting with `first` (on line `line`), continued on following lines
    /// until its `]`.
    pub(crate) fn sequence(
        &mut self,
        key: &str,
        line: usize,
        first: &str,
    ) -> Result<Vec<(String, usize)>, CameraError> {
        let mut items = Vec::new();
        let mut current = String::new();
        let mut current_line = line;
        let mut piece = &first[1..];
        let mut piece_line = line;
        loop {
            for c in piece.chars() {
                match c {
                    ',' | ']' => {
                        let item = current.trim();
                        if !item.is_empty() {
                            items.push((item.to_string(), current_line));
                        } else if c == ',' {
                            return Err(
                                self.error(piece_line, format!("{key}: empty item in [ … ]"))
                            );
                        }
                        current.clear();
                        if c == ']' {
                            return Ok(items);
                        }
                    }
                    '[' | '{' => {
                        return Err(self.error(
                            piece_line,
                            format!("{key}: nested sequences are not supported"),
                        ));
                    }
                    c => {
                        if current.trim().is_empty() {
                            current_line = piece_line;
                        }
                        current.push(c);
                    }
                }
            }
            current.push(' ');
            let next = self
                .lines
                .get(self.at)
                .filter(|next| !next.text.contains(':'));
            let Some(next) = next else {
                return Err(self.error(line, format!("{key}: '[' is never closed by ']'")));
            };
            piece = next.text;
            piece_line = next.number;
            self.at += 1;
        }
    }
}

/// A number as OpenCV and ROS write them; YAML's `.nan`/`.inf` become NaN/∞ (refused later by
/// the range checks, with the key's name).
pub(crate) fn parse_number(text: &str) -> Option<f64> {
    let t = text.trim();
    let lower = t.to_ascii_lowercase();
    match lower.as_str() {
        ".nan" => return Some(f64::NAN),
        ".inf" | "+.inf" => return Some(f64::INFINITY),
        "-.inf" => return Some(f64::NEG_INFINITY),
        _ => {}
    }
    t.parse::<f64>().ok()
}

//! The YAML that OpenCV's `cv::FileStorage` writes (and ROS's camera files use), read into a
//! tree whose every node keeps its line and column for error messages.
//!
//! What FileStorage writes, and so what is read: a `%YAML:1.0` (OpenCV ≤ 4) or `%YAML 1.2`
//! (OpenCV 5) header and `---`; block mappings (`key: value`, nested by indentation); block
//! sequences (`- item`, the item on the same line or, for a nested mapping or sequence, on the
//! following lines after a lone `-`); flow sequences `[ a, b ]` and flow mappings
//! `{ id:0, corners:[ … ] }` (OpenCV writes no blank after a flow key's colon), nested, and
//! wrapped over as many lines as FileStorage likes; a value on the line after its key (`key:`
//! then `[]`); tags (`!!opencv-matrix`, whose `rows`/`cols`/`dt`/`data` follow as a mapping);
//! plain, `"double"` (with `\` escapes) and `'single'` quoted scalars; `.Nan`, `.Inf`; `#`
//! comments. Not read: block scalars (`|`, `>`: FileStorage writes them only for base64 data,
//! which it writes only when asked) and anchors/aliases (it writes none).
//!
//! A general-purpose YAML crate is not used because OpenCV's files are not valid YAML for
//! them: `%YAML:1.0` is a malformed directive for YAML 1.1/1.2 parsers, and `{ id:0 }` is a
//! mapping whose key is the string `id:0` with a null value. Duplicate keys are refused
//! (found with a hash set, so a file of n keys is read in O(n)); nesting is limited to
//! [`MAX_DEPTH`] levels so that hostile input cannot exhaust the stack.

use std::collections::HashSet;

/// The deepest nesting read (OpenCV's files nest 3–4 levels).
pub const MAX_DEPTH: usize = 64;

/// Why a YAML text could not be read.
#[derive(Debug, Clone, PartialEq)]
pub struct YamlError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
    /// What is wrong (naming the key) and what is allowed.
    pub reason: String,
}

/// A value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A scalar (quotes removed, escapes resolved); empty for a null.
    Scalar(String),
    /// A sequence (block or flow).
    Sequence(Vec<Node>),
    /// A mapping (block or flow), in file order, keys unique.
    Map(Vec<Entry>),
}

/// A value with where it starts (for a quoted scalar, its first character inside the quotes).
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// The value.
    pub value: Value,
}

/// A key of a mapping and its value.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The key (unquoted).
    pub key: String,
    /// The key's line.
    pub line: usize,
    /// The key's column.
    pub column: usize,
    /// The value.
    pub node: Node,
}

impl Node {
    /// The scalar's text, if this is a scalar.
    pub fn scalar(&self) -> Option<&str> {
        match &self.value {
            Value::Scalar(s) => Some(s),
            _ => None,
        }
    }

    /// The sequence's items, if this is a sequence.
    pub fn items(&self) -> Option<&[Node]> {
        match &self.value {
            Value::Sequence(items) => Some(items),
            _ => None,
        }
    }

    /// The mapping's entries, if this is a mapping.
    pub fn entries(&self) -> Option<&[Entry]> {
        match &self.value {
            Value::Map(entries) => Some(entries),
            _ => None,
        }
    }

    /// The entry `key` of a mapping.
    pub fn get(&self, key: &str) -> Option<&Entry> {
        find(self.entries()?, key)
    }
}

/// The entry `key` among `entries`.
pub fn find<'e>(entries: &'e [Entry], key: &str) -> Option<&'e Entry> {
    entries.iter().find(|e| e.key == key)
}

/// Reads a document. Its top level must be a mapping (FileStorage always writes one); an
/// empty document is an empty mapping.
///
/// ```
/// let text = "%YAML:1.0\nm: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: d\n   data: [ 1.,\n       2. ]\nlist:\n   - { id:3, xy:[ 4, 5 ] }\n";
/// let entries = artuga::formats::yaml::parse(text).unwrap();
/// let m = artuga::formats::yaml::find(&entries, "m").unwrap();
/// assert_eq!(m.node.get("data").unwrap().node.items().unwrap().len(), 2);
/// ```
pub fn parse(text: &str) -> Result<Vec<Entry>, YamlError> {
    let mut reader = Reader::new(text);
    let Some(first) = reader.lines.first() else {
        return Ok(Vec::new());
    };
    let (indent, number) = (first.indent, first.number);
    let node = reader.block(indent, "", 0)?;
    if let Some(line) = reader.lines.get(reader.at) {
        return Err(reader.error(line.number, line.indent + 1, "unexpected indentation"));
    }
    match node.value {
        Value::Map(entries) => Ok(entries),
        _ => Err(reader.error(number, indent + 1, "expected 'key: value' at the top level")),
    }
}

/// A number as OpenCV and ROS write them (`1.`, `.5`, `1e-3`); YAML's `.nan`/`.inf` become
/// NaN/∞ (for the readers' range checks to refuse with the key's name).
pub fn parse_number(text: &str) -> Option<f64> {
    let t = text.trim();
    match t.to_ascii_lowercase().as_str() {
        ".nan" => return Some(f64::NAN),
        ".inf" | "+.inf" => return Some(f64::INFINITY),
        "-.inf" => return Some(f64::NEG_INFINITY),
        _ => {}
    }
    t.parse::<f64>().ok()
}

/// One line with content: comment removed, blanks trimmed.
struct Line<'a> {
    number: usize,
    /// Leading blanks (characters).
    indent: usize,
    text: &'a str,
}

/// The line without its comment (`#` at the start or after a blank, outside quotes; a quote
/// opens only where a scalar can start).
fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    let mut previous = ' ';
    for (i, c) in line.char_indices() {
        match quote {
            Some('"') if c == '\\' && previous == '\\' => {
                // An escaped backslash: it escapes nothing after it.
                previous = ' ';
                continue;
            }
            Some('"') if c == '"' && previous == '\\' => {}
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if (c == '"' || c == '\'') && " \t[{,:-".contains(previous) => quote = Some(c),
            None if c == '#' && (previous == ' ' || previous == '\t') => return &line[..i],
            None => {}
        }
        previous = c;
    }
    line
}

struct Reader<'a> {
    lines: Vec<Line<'a>>,
    at: usize,
}

fn plain_key_end(text: &str) -> Option<usize> {
    // The mapping colon of a block line: the first ':' followed by a blank or the end, outside
    // quotes and brackets. A line starting with a flow collection or a quote-less '-' item is
    // not a key line.
    if text.starts_with(['[', '{']) {
        return None;
    }
    let mut quote: Option<char> = None;
    let mut previous = ' ';
    let bytes: Vec<(usize, char)> = text.char_indices().collect();
    for (k, &(i, c)) in bytes.iter().enumerate() {
        match quote {
            Some('"') if c == '"' && previous == '\\' => {}
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if (c == '"' || c == '\'') && k == 0 => quote = Some(c),
            None if c == ':' => {
                let next = bytes.get(k + 1).map(|&(_, n)| n);
                if next.is_none_or(|n| n == ' ' || n == '\t') {
                    return Some(i);
                }
            }
            None => {}
        }
        previous = c;
    }
    None
}

fn is_item(text: &str) -> bool {
    text == "-" || text.starts_with("- ") || text.starts_with("-\t")
}

impl<'a> Reader<'a> {
    fn new(text: &'a str) -> Reader<'a> {
        let lines = text
            .lines()
            .enumerate()
            .filter_map(|(i, raw)| {
                let content = strip_comment(raw.trim_end_matches('\r')).trim_end();
                let trimmed = content.trim_start();
                if trimmed.is_empty()
                    || (i == 0 || trimmed.len() == content.len()) && trimmed.starts_with('%')
                    || trimmed == "---"
                    || trimmed == "..."
                {
                    return None;
                }
                Some(Line {
                    number: i + 1,
                    indent: content.chars().count() - trimmed.chars().count(),
                    text: trimmed,
                })
            })
            .collect();
        Reader { lines, at: 0 }
    }

    fn error(&self, line: usize, column: usize, reason: impl Into<String>) -> YamlError {
        YamlError {
            line,
            column,
            reason: reason.into(),
        }
    }

    fn too_deep(&self, line: usize, column: usize, label: &str) -> YamlError {
        self.error(
            line,
            column,
            format!("{label}: nested deeper than {MAX_DEPTH} levels"),
        )
    }

    /// The node starting at the current line, whose indentation is `indent`.
    fn block(&mut self, indent: usize, label: &str, depth: usize) -> Result<Node, YamlError> {
        let Some(line) = self.lines.get(self.at) else {
            return Ok(Node {
                line: 0,
                column: 0,
                value: Value::Scalar(String::new()),
            });
        };
        let (number, text) = (line.number, line.text);
        if depth > MAX_DEPTH {
            return Err(self.too_deep(number, indent + 1, label));
        }
        if is_item(text) {
            self.sequence(indent, label, depth)
        } else if plain_key_end(text).is_some() {
            self.map(indent, label, depth)
        } else {
            self.at += 1;
            let node = self.inline(text, number, indent + 1, label, depth)?;
            Ok(node)
        }
    }

    /// A value written after a key or a `- ` on line `number` from column `column`, and any
    /// lines a flow collection in it continues on.
    fn inline(
        &mut self,
        text: &'a str,
        number: usize,
        column: usize,
        label: &str,
        depth: usize,
    ) -> Result<Node, YamlError> {
        let mut flow = Flow {
            reader: self,
            text,
            pos: 0,
            line: number,
            column,
        };
        flow.blanks();
        let node = flow.value(label, depth, Context::Block)?;
        flow.blanks_on_line();
        if flow.pos < flow.text.len() {
            let (l, c) = (flow.line, flow.column);
            let rest = &flow.text[flow.pos..];
            return Err(self.error(
                l,
                c,
                format!("{label}: unexpected '{rest}' after the value"),
            ));
        }
        Ok(node)
    }

    fn map(&mut self, indent: usize, parent: &str, depth: usize) -> Result<Node, YamlError> {
        let mut entries: Vec<Entry> = Vec::new();
        let mut keys: HashSet<String> = HashSet::new();
        let start = self.lines.get(self.at).map_or(0, |l| l.number);
        while let Some(line) = self.lines.get(self.at) {
            if line.indent < indent {
                break;
            }
            let (number, text) = (line.number, line.text);
            if line.indent > indent {
                return Err(self.error(number, line.indent + 1, "unexpected indentation"));
            }
            let Some(colon) = plain_key_end(text) else {
                return Err(self.error(
                    number,
                    indent + 1,
                    format!("expected 'key: value', found '{text}'"),
                ));
            };
            let key = unquote_key(&text[..colon]);
            let label = if parent.is_empty() {
                key.clone()
            } else {
                format!("{parent}: {key}")
            };
            if !keys.insert(key.clone()) {
                return Err(self.error(number, indent + 1, format!("{label}: duplicate key")));
            }
            let after = &text[colon + 1..];
            let mut rest = after.trim_start();
            let mut rest_column =
                indent + 1 + text[..colon + 1].chars().count() + after.len() - rest.len();
            if rest.starts_with('!') {
                // A tag such as `!!opencv-matrix`: the structure follows.
                let (tag, r) = rest.split_once([' ', '\t']).unwrap_or((rest, ""));
                if tag == "!!binary" {
                    return Err(self.error(
                        number,
                        rest_column,
                        format!("{label}: base64 data (!!binary) is not supported; write the file without FileStorage's BASE64 flag"),
                    ));
                }
                let trimmed = r.trim_start();
                rest_column += tag.chars().count() + (r.len() - trimmed.len());
                if !r.is_empty() {
                    rest_column += 1;
                }
                rest = trimmed;
            }
            self.at += 1;
            let node = if rest.is_empty() {
                match self.lines.get(self.at) {
                    Some(next) if next.indent > indent => {
                        let next_indent = next.indent;
                        self.block(next_indent, &label, depth + 1)?
                    }
                    // YAML lets a block sequence sit at its key's indentation.
                    Some(next) if next.indent == indent && is_item(next.text) => {
                        self.sequence(indent, &label, depth + 1)?
                    }
                    _ => Node {
                        line: number,
                        column: rest_column,
                        value: Value::Scalar(String::new()),
                    },
                }
            } else if rest.starts_with(['|', '>']) {
                return Err(self.error(
                    number,
                    rest_column,
                    format!("{label}: block scalars ('|', '>') are not supported; write the value on one line"),
                ));
            } else {
                self.inline(rest, number, rest_column, &label, depth + 1)?
            };
            entries.push(Entry {
                key,
                line: number,
                column: indent + 1,
                node,
            });
        }
        Ok(Node {
            line: start,
            column: indent + 1,
            value: Value::Map(entries),
        })
    }

    fn sequence(&mut self, indent: usize, label: &str, depth: usize) -> Result<Node, YamlError> {
        let mut items = Vec::new();
        let start = self.lines.get(self.at).map_or(0, |l| l.number);
        while let Some(line) = self.lines.get(self.at) {
            if line.indent < indent || (line.indent == indent && !is_item(line.text)) {
                break;
            }
            let number = line.number;
            if line.indent > indent {
                return Err(self.error(number, line.indent + 1, "unexpected indentation"));
            }
            let item_label = format!("{label}[{}]", items.len());
            let after = &line.text[1..];
            let rest = after.trim_start();
            if rest.is_empty() {
                self.at += 1;
                let node = match self.lines.get(self.at) {
                    Some(next) if next.indent > indent => {
                        let next_indent = next.indent;
                        self.block(next_indent, &item_label, depth + 1)?
                    }
                    _ => Node {
                        line: number,
                        column: indent + 2,
                        value: Value::Scalar(String::new()),
                    },
                };
                items.push(node);
            } else {
                // `- key: value` or `- - x`: the item is a block that starts after the dash, so
                // the line is read again as if it started there.
                let item_indent = indent + 1 + (after.chars().count() - rest.chars().count());
                self.lines[self.at].indent = item_indent;
                self.lines[self.at].text = rest;
                items.push(self.block(item_indent, &item_label, depth + 1)?);
            }
        }
        Ok(Node {
            line: start,
            column: indent + 1,
            value: Value::Sequence(items),
        })
    }
}

/// A key as written, quotes removed.
fn unquote_key(s: &str) -> String {
    let s = s.trim();
    for q in ['"', '\''] {
        if s.len() >= 2 && s.starts_with(q) && s.ends_with(q) {
            return s[1..s.len() - 1].to_string();
        }
    }
    s.to_string()
}

/// Where a scalar ends.
#[derive(Clone, Copy, PartialEq)]
enum Context {
    /// A block value: the rest of the line.
    Block,
    /// Inside `[ … ]`: at `,` or `]`.
    Sequence,
    /// A key inside `{ … }`: at `:`, `,` or `}`.
    Key,
    /// A value inside `{ … }`: at `,` or `}`.
    MapValue,
}

/// A cursor over a value that may continue on the following lines (flow collections).
struct Flow<'r, 'a> {
    reader: &'r mut Reader<'a>,
    text: &'a str,
    pos: usize,
    line: usize,
    column: usize,
}

impl Flow<'_, '_> {
    fn peek(&self) -> Option<char> {
        self.text[self.pos..].chars().next()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.pos += c.len_utf8();
        self.column += 1;
        Some(c)
    }

    fn blanks_on_line(&mut self) {
        while matches!(self.peek(), Some(' ' | '\t')) {
            self.bump();
        }
    }

    /// Blanks, and line ends (inside a flow collection, where a line break is a blank).
    fn blanks(&mut self) -> bool {
        loop {
            self.blanks_on_line();
            if self.pos < self.text.len() {
                return true;
            }
            if !self.next_line() {
                return false;
            }
        }
    }

    fn next_line(&mut self) -> bool {
        let Some(next) = self.reader.lines.get(self.reader.at) else {
            return false;
        };
        self.text = next.text;
        self.pos = 0;
        self.line = next.number;
        self.column = next.indent + 1;
        self.reader.at += 1;
        true
    }

    fn error(&self, reason: String) -> YamlError {
        self.reader.error(self.line, self.column, reason)
    }

    fn value(&mut self, label: &str, depth: usize, context: Context) -> Result<Node, YamlError> {
        if depth > MAX_DEPTH {
            return Err(self.reader.too_deep(self.line, self.column, label));
        }
        let (line, column) = (self.line, self.column);
        match self.peek() {
            Some('[') => {
                self.bump();
                let items = self.sequence(label, depth, (line, column))?;
                Ok(Node {
                    line,
                    column,
                    value: Value::Sequence(items),
                })
            }
            Some('{') => {
                self.bump();
                let entries = self.map(label, depth, (line, column))?;
                Ok(Node {
                    line,
                    column,
                    value: Value::Map(entries),
                })
            }
            Some(q @ ('"' | '\'')) => {
                self.bump();
                let text = self.quoted(q, label, (line, column))?;
                let column = column + 1;
                Ok(Node {
                    line,
                    column,
                    value: Value::Scalar(text),
                })
            }
            _ => {
                let start = self.pos;
                while let Some(c) = self.peek() {
                    let ends = match context {
                        Context::Block => false,
                        Context::Sequence => c == ',' || c == ']',
                        Context::Key => c == ':' || c == ',' || c == '}',
                        Context::MapValue => c == ',' || c == '}',
                    };
                    if ends || (context != Context::Block && (c == '[' || c == '{')) {
                        break;
                    }
                    self.bump();
                }
                Ok(Node {
                    line,
                    column,
                    value: Value::Scalar(self.text[start..self.pos].trim_end().to_string()),
                })
            }
        }
    }

    fn quoted(&mut self, q: char, label: &str, open: (usize, usize)) -> Result<String, YamlError> {
        let mut out = String::new();
        loop {
            let Some(c) = self.bump() else {
                return Err(self.reader.error(
                    open.0,
                    open.1,
                    format!("{label}: the string is not closed by {q} on its line"),
                ));
            };
            match c {
                c if c == q => {
                    if q == '\'' && self.peek() == Some('\'') {
                        self.bump();
                        out.push('\'');
                        continue;
                    }
                    return Ok(out);
                }
                '\\' if q == '"' => {
                    let Some(e) = self.bump() else {
                        return Err(self.error(format!("{label}: '\\' at the end of the line")));
                    };
                    match e {
                        'n' => out.push('\n'),
                        't' => out.push('\t'),
                        'r' => out.push('\r'),
                        '0' => out.push('\0'),
                        'x' | 'u' | 'U' => {
                            let digits = match e {
                                'x' => 2,
                                'u' => 4,
                                _ => 8,
                            };
                            let hex: String = (0..digits).filter_map(|_| self.bump()).collect();
                            let ch = u32::from_str_radix(&hex, 16).ok().and_then(char::from_u32);
                            let Some(ch) = ch.filter(|_| hex.len() == digits) else {
                                return Err(self.error(format!(
                                    "{label}: '\\{e}{hex}' is not a valid escape"
                                )));
                            };
                            out.push(ch);
                        }
                        other => out.push(other),
                    }
                }
                c => out.push(c),
            }
        }
    }

    /// Whether the cursor is at the start of a line that is a block `key: value` (inside
    /// `[ … ]` that means the `]` was forgotten, since OpenCV writes no single-pair mappings
    /// there).
    fn at_block_key(&self) -> bool {
        self.pos == 0 && plain_key_end(self.text).is_some()
    }

    /// An error at `at`: where the collection opened.
    fn unclosed(&self, at: (usize, usize), label: &str, open: char, close: char) -> YamlError {
        self.reader.error(
            at.0,
            at.1,
            format!("{label}: '{open}' is never closed by '{close}'"),
        )
    }

    fn sequence(
        &mut self,
        label: &str,
        depth: usize,
        open: (usize, usize),
    ) -> Result<Vec<Node>, YamlError> {
        let mut items = Vec::new();
        loop {
            if !self.blanks() || self.at_block_key() {
                return Err(self.unclosed(open, label, '[', ']'));
            }
            if self.peek() == Some(']') {
                self.bump();
                return Ok(items);
            }
            if self.peek() == Some(',') {
                return Err(self.error(format!("{label}: empty item in [ … ]")));
            }
            let item_label = format!("{label}[{}]", items.len());
            items.push(self.value(&item_label, depth + 1, Context::Sequence)?);
            if !self.blanks() || self.at_block_key() {
                return Err(self.unclosed(open, label, '[', ']'));
            }
            match self.bump() {
                Some(',') => {}
                Some(']') => return Ok(items),
                other => {
                    return Err(self.error(format!(
                        "{label}: expected ',' or ']' in [ … ], found '{}'",
                        other.unwrap_or(' ')
                    )));
                }
            }
        }
    }

    fn map(
        &mut self,
        label: &str,
        depth: usize,
        open: (usize, usize),
    ) -> Result<Vec<Entry>, YamlError> {
        let mut entries: Vec<Entry> = Vec::new();
        let mut keys: HashSet<String> = HashSet::new();
        loop {
            if !self.blanks() {
                return Err(self.unclosed(open, label, '{', '}'));
            }
            if self.peek() == Some('}') {
                self.bump();
                return Ok(entries);
            }
            let (line, column) = (self.line, self.column);
            let key_node = self.value(label, depth + 1, Context::Key)?;
            let Value::Scalar(key) = key_node.value else {
                return Err(self.reader.error(
                    line,
                    column,
                    format!("{label}: a key in {{ … }} must be a scalar"),
                ));
            };
            let key_label = if label.is_empty() {
                key.clone()
            } else {
                format!("{label}: {key}")
            };
            if !keys.insert(key.clone()) {
                return Err(self
                    .reader
                    .error(line, column, format!("{key_label}: duplicate key")));
            }
            self.blanks();
            let node = if self.peek() == Some(':') {
                self.bump();
                self.blanks();
                self.value(&key_label, depth + 1, Context::MapValue)?
            } else {
                Node {
                    line: self.line,
                    column: self.column,
                    value: Value::Scalar(String::new()),
                }
            };
            entries.push(Entry {
                key,
                line,
                column,
                node,
            });
            if !self.blanks() {
                return Err(self.unclosed(open, label, '{', '}'));
            }
            match self.bump() {
                Some(',') => {}
                Some('}') => return Ok(entries),
                other => {
                    return Err(self.error(format!(
                        "{key_label}: expected ',' or '}}' in {{ … }}, found '{}'",
                        other.unwrap_or(' ')
                    )));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbers(node: &Node) -> Vec<f64> {
        node.items()
            .unwrap()
            .iter()
            .map(|n| parse_number(n.scalar().unwrap()).unwrap())
            .collect()
    }

    #[test]
    fn reads_what_opencv_5_filestorage_writes() {
        // As cv2.FileStorage (OpenCV 5.1) wrote it: wrapped flow sequences, flow mappings
        // with 'key:value', a lone '-' before a nested block, a value on the next line.
        let text = "%YAML 1.2\n---\naruco_bc_markers:\n   - { id:0, corners:[ [ 0.19703269207045113, -0.044999999999999998,\n       0.11250961894323341 ], [ 0.39406538414090225,\n       -0.044999999999999998, 0.11250961894323341 ], [\n       0.59, -0.04, 0.11 ],\n       [ 0.78, -0.04, 0.11 ] ] }\nmarkers:\n   -\n      id: 0\n      name: a b\n      M: !!opencv-matrix\n         rows: 1\n         cols: 2\n         dt: d\n         data: [ 1., 0. ]\n      inner:\n         - 1.5\n         - x\nseqseq:\n   -\n      - 1\n      - 2\n   - [ 3, 4 ]\nemptyseq:\n   []\nfm: { a:1, b:\"q\\\"uote\\\\ z\" }\nnan: .Nan\ncolon: \"a:b\"\nhash: \"#x\"\n";
        let doc = parse(text).unwrap();
        let markers = find(&doc, "aruco_bc_markers")
            .unwrap()
            .node
            .items()
            .unwrap();
        let m0 = &markers[0];
        assert_eq!(m0.get("id").unwrap().node.scalar(), Some("0"));
        let corners = m0.get("corners").unwrap().node.items().unwrap();
        assert_eq!(corners.len(), 4);
        assert_eq!(
            numbers(&corners[0]),
            [0.19703269207045113, -0.045, 0.11250961894323341]
        );
        assert_eq!(numbers(&corners[2]), [0.59, -0.04, 0.11]);
        assert_eq!((corners[2].line, corners[3].line), (6, 8));
        let block = &find(&doc, "markers").unwrap().node.items().unwrap()[0];
        assert_eq!(block.get("name").unwrap().node.scalar(), Some("a b"));
        let m = &block.get("M").unwrap().node;
        assert_eq!(numbers(&m.get("data").unwrap().node), [1.0, 0.0]);
        let inner = block.get("inner").unwrap().node.items().unwrap();
        assert_eq!(inner[1].scalar(), Some("x"));
        let seqseq = find(&doc, "seqseq").unwrap().node.items().unwrap();
        assert_eq!(numbers(&seqseq[0]), [1.0, 2.0]);
        assert_eq!(numbers(&seqseq[1]), [3.0, 4.0]);
        assert_eq!(
            find(&doc, "emptyseq").unwrap().node.items().unwrap().len(),
            0
        );
        let fm = &find(&doc, "fm").unwrap().node;
        assert_eq!(fm.get("b").unwrap().node.scalar(), Some("q\"uote\\ z"));
        assert!(
            parse_number(find(&doc, "nan").unwrap().node.scalar().unwrap())
                .unwrap()
                .is_nan()
        );
        assert_eq!(find(&doc, "colon").unwrap().node.scalar(), Some("a:b"));
        assert_eq!(find(&doc, "hash").unwrap().node.scalar(), Some("#x"));
    }

    #[test]
    fn reads_opencv_4_headers_ros_layouts_and_pyyaml_block_items() {
        let text = "%YAML:1.0\n# comment\nlist:\n- id: 1\n  xy: [1, 2]  # trailing\n- id: 2\n  xy: [3, 4]\n'quoted key': 'it''s'\n";
        let doc = parse(text).unwrap();
        let list = find(&doc, "list").unwrap().node.items().unwrap();
        assert_eq!(list.len(), 2);
        assert_eq!(numbers(&list[1].get("xy").unwrap().node), [3.0, 4.0]);
        assert_eq!(
            find(&doc, "quoted key").unwrap().node.scalar(),
            Some("it's")
        );
    }

    #[test]
    fn errors_name_the_line_column_and_key() {
        for (text, line, column, words) in [
            ("a: 1\na: 2\n", 2, 1, "a: duplicate key"),
            ("m:\n  data: [1, 2\n", 2, 9, "never closed"),
            ("m: { x:1, x:2 }\n", 1, 11, "m: x: duplicate key"),
            ("m: [1,, 2]\n", 1, 7, "empty item"),
            ("a: 1\n   b: 2\n", 2, 4, "unexpected indentation"),
            ("a: \"open\n", 1, 4, "not closed"),
            ("a: [1] x\n", 1, 8, "unexpected 'x'"),
            ("d: !!binary |\n  AAAA\n", 1, 4, "base64"),
        ] {
            let e = parse(text).unwrap_err();
            assert_eq!((e.line, e.column), (line, column), "{text:?}: {e:?}");
            assert!(e.reason.contains(words), "{text:?}: {e:?}");
        }
    }

    #[test]
    fn deep_nesting_is_refused_not_a_stack_overflow() {
        let flow = format!("a: {}1{}\n", "[".repeat(100_000), "]".repeat(100_000));
        assert!(parse(&flow).unwrap_err().reason.contains("nested deeper"));
        let block: String = (0..10_000)
            .map(|i| format!("{}k{i}:\n", " ".repeat(i)))
            .collect();
        assert!(parse(&block).unwrap_err().reason.contains("nested deeper"));
        let items: String = (0..10_000)
            .map(|i| format!("{}-\n", " ".repeat(i)))
            .collect();
        assert!(
            parse(&format!("a:\n{items}"))
                .unwrap_err()
                .reason
                .contains("nested deeper")
        );
    }
}

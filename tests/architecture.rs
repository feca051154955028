//! Architecture check: no import circle among the library's modules.
//!
//! Run it with `cargo test --test architecture`. It needs nothing but the standard
//! library: it reads the source text, it does not compile or expand anything.
//!
//! # What is read
//!
//! The library is every file reachable from `src/lib.rs` through `mod name;`
//! declarations (`src/foo.rs` or `src/foo/mod.rs` is `crate::foo`, `src/foo/bar.rs`
//! is `crate::foo::bar`; both the `foo.rs` + `foo/` and the `foo/mod.rs` layouts
//! work). The binary (`src/main.rs` and whatever only it declares, such as
//! `src/cli.rs` or a `src/cli/` folder) is not reachable from `src/lib.rs` and so is
//! not part of the graph. An inline `mod x { … }` is folded into the file holding
//! it (its `self::`/`super::` paths still resolve from `…::x`). `#[path]` on a
//! module is not supported and makes the check fail.
//!
//! # What is an edge
//!
//! A module (a file) refers to another when its code names it through
//! * a `use` or `pub use` declaration starting with `crate::`, `self::`, `super::`
//!   or with the name of a child module (`use thermal::Palette;` in
//!   `render/mod.rs`), with nested braces (`use crate::{a::X, b::{c, d}}`), `self`
//!   in braces, `as` renames and globs;
//! * a path in the code, in types, expressions and macro bodies alike:
//!   `crate::a::b::f(…)`, `super::x::Y`, `$crate::a::T`, `child::f()`, or a path
//!   through a module imported by `use` (`use crate::make; make::config::X`);
//! * `crate::name!` for a `#[macro_export]` macro goes to the file defining it.
//!
//! A path resolves to its longest prefix that is a module:
//! `crate::render::thermal::predict` is `crate::render::thermal`,
//! `crate::render::Gray16` is `crate::render` (even when `render` only re-exports
//! it: a re-export is a reference). The name shown on an edge is the first segment
//! after the module. A private `use` of a module itself (`use crate::make;`,
//! `use crate::make::{self, …}`) is not an edge, only an alias; the paths through
//! it are. A `pub use` of a module is an edge.
//!
//! Not edges: `mod child;` declarations, comments (doc comments and their
//! intra-doc links such as ``[`crate::x`]`` included), string and char literals,
//! attributes (`#[…]`), visibility restrictions (`pub(in crate::x)`), and
//! everything compiled only for unit tests: an item, field, statement or module
//! under an attribute like `#[cfg(test)]` or `#[cfg(all(test, …))]` (any `cfg`
//! that is false whenever `test` is off), or a file or inline module starting with
//! `#![cfg(test)]`. Unit tests may reach anywhere; integration tests under `tests/`
//! are not read at all.
//!
//! # The checks
//!
//! 1. `no_file_level_import_circle`: the graph among files has no cycle. An edge
//!    from a file to a module that *contains* it (`render/thermal.rs` naming
//!    `super::Renderer`, defined in `render/mod.rs`) does not count here: a folder
//!    module's own file is where its children's shared types live, and a child
//!    naming them is how Rust modules share a type, not an upward import (the
//!    same rule as cargo-modules' "owns" edges and coderipper's MOD-002). Every
//!    other edge counts: siblings, cousins, a parent naming its child, and any
//!    file naming a module in another folder.
//! 2. `no_folder_level_import_circle`: for every module with a folder (the crate
//!    root included), each of its immediate children stands for itself and all its
//!    descendants; the graph among those children has no cycle. This catches
//!    `a/x.rs → b/y.rs` together with `b/z.rs → a/w.rs`, which no file-level cycle
//!    shows. References from or to the folder module's own file do not count at
//!    its level (they are file-level edges, and edges of the level above).
//!
//! A failure prints every strongly connected component with more than one node,
//! as a few chains `a → b → c → a` that together use every edge inside it, each
//! arrow labelled with the names referenced, then every edge inside the component
//! with the names and the lines they are on.
//!
//! The remaining tests check the checker itself on small made-up crates: the
//! exact edges found for many `use` and path forms (with comments, strings and
//! test-only code that must add nothing), a planted cycle found, a cross-folder
//! cycle found at folder level only.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fmt::Write as _;

// ---------------------------------------------------------------------------
// Lexer: source text to token trees, without comments; literals kept opaque.
// ---------------------------------------------------------------------------

#[derive(Clone, Debug)]
enum Tok {
    Ident(String),
    PathSep,
    Punct(char),
    Literal,
    Lifetime,
    Group(char, Vec<Tt>),
}

#[derive(Clone, Debug)]
struct Tt {
    tok: Tok,
    line: usize,
}

fn is_ident_start(c: char) -> bool {
    c == '_' || c.is_alphabetic()
}

fn is_ident_char(c: char) -> bool {
    c == '_' || c.is_alphanumeric()
}

/// Splits Rust source into token trees: `( )`, `[ ]` and `{ }` become groups;
/// comments vanish; string, char and number literals become `Literal`.
fn lex(src: &str) -> Result<Vec<Tt>, String> {
    let c: Vec<char> = src.chars().collect();
    let at = |k: usize| c.get(k).copied().unwrap_or('\0');
    let mut i = 0;
    let mut line = 1;
    let mut stack: Vec<(char, usize, Vec<Tt>)> = vec![(' ', 1, Vec::new())];
    while i < c.len() {
        let ch = c[i];
        let start = line;
        let tok = if ch == '\n' {
            line += 1;
            i += 1;
            continue;
        } else if ch.is_whitespace() {
            i += 1;
            continue;
        } else if ch == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
            continue;
        } else if ch == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            loop {
                if i >= c.len() {
                    return Err(format!("line {start}: unterminated block comment"));
                }
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if c[i] == '\n' {
                        line += 1;
                    }
                    i += 1;
                }
            }
            continue;
        } else if ch == '"' {
            i = skip_quoted(&c, i, &mut line)?;
            Tok::Literal
        } else if ch == '\'' {
            if at(i + 1) == '\\' {
                i = skip_char_literal(&c, i, start)?;
                Tok::Literal
            } else if at(i + 2) == '\'' {
                i += 3;
                Tok::Literal
            } else {
                i += 1;
                while is_ident_char(at(i)) {
                    i += 1;
                }
                Tok::Lifetime
            }
        } else if ch.is_ascii_digit() {
            while is_ident_char(at(i)) || (at(i) == '.' && at(i + 1).is_ascii_digit()) {
                i += 1;
            }
            Tok::Literal
        } else if is_ident_start(ch) || (ch == '$' && is_ident_start(at(i + 1))) {
            let begin = i;
            i += 1;
            while is_ident_char(at(i)) {
                i += 1;
            }
            let word: String = c[begin..i].iter().collect();
            let raw_string_next = at(i) == '"' || (at(i) == '#' && matches!(at(i + 1), '"' | '#'));
            if word == "r" && at(i) == '#' && is_ident_start(at(i + 1)) {
                let begin = i;
                i += 1;
                while is_ident_char(at(i)) {
                    i += 1;
                }
                Tok::Ident(c[begin - 1..i].iter().collect())
            } else if matches!(word.as_str(), "r" | "br" | "cr") && raw_string_next {
                i = skip_raw_string(&c, i, &mut line)?;
                Tok::Literal
            } else if matches!(word.as_str(), "b" | "c") && at(i) == '"' {
                i = skip_quoted(&c, i, &mut line)?;
                Tok::Literal
            } else if word == "b" && at(i) == '\'' {
                if at(i + 1) == '\\' {
                    i = skip_char_literal(&c, i, start)?;
                } else {
                    i += 3;
                }
                Tok::Literal
            } else if word == "$crate" {
                Tok::Ident("crate".to_string())
            } else {
                Tok::Ident(word)
            }
        } else if ch == ':' && at(i + 1) == ':' {
            i += 2;
            Tok::PathSep
        } else if matches!(ch, '(' | '[' | '{') {
            stack.push((ch, line, Vec::new()));
            i += 1;
            continue;
        } else if matches!(ch, ')' | ']' | '}') {
            let (open, open_line, inner) = stack.pop().unwrap();
            let expected = match open {
                '(' => ')',
                '[' => ']',
                '{' => '}',
                _ => return Err(format!("line {line}: unmatched '{ch}'")),
            };
            if ch != expected {
                return Err(format!(
                    "line {line}: '{ch}' closes '{open}' opened on line {open_line}"
                ));
            }
            i += 1;
            stack.last_mut().unwrap().2.push(Tt {
                tok: Tok::Group(open, inner),
                line: open_line,
            });
            continue;
        } else {
            i += 1;
            Tok::Punct(ch)
        };
        stack.last_mut().unwrap().2.push(Tt { tok, line: start });
    }
    if stack.len() != 1 {
        let (open, open_line, _) = stack.last().unwrap();
        return Err(format!("line {open_line}: '{open}' is never closed"));
    }
    Ok(stack.pop().unwrap().2)
}

/// `i` is at an opening `"`; returns the index after the closing one.
fn skip_quoted(c: &[char], mut i: usize, line: &mut usize) -> Result<usize, String> {
    let start = *line;
    i += 1;
    while i < c.len() {
        match c[i] {
            '\\' => {
                if c.get(i + 1) == Some(&'\n') {
                    *line += 1;
                }
                i += 2;
            }
            '"' => return Ok(i + 1),
            ch => {
                if ch == '\n' {
                    *line += 1;
                }
                i += 1;
            }
        }
    }
    Err(format!("line {start}: unterminated string"))
}

/// `i` is at the `'` of a char literal whose next char is `\`.
fn skip_char_literal(c: &[char], i: usize, line: usize) -> Result<usize, String> {
    let mut k = i + 3; // past the quote, the backslash and the escaped char
    while k < c.len() && c[k] != '\'' && c[k] != '\n' {
        k += 1;
    }
    if c.get(k) == Some(&'\'') {
        Ok(k + 1)
    } else {
        Err(format!("line {line}: unterminated char literal"))
    }
}

/// `i` is after the `r` of a raw string (at `#` or `"`).
fn skip_raw_string(c: &[char], mut i: usize, line: &mut usize) -> Result<usize, String> {
    let start = *line;
    let mut hashes = 0;
    while c.get(i) == Some(&'#') {
        hashes += 1;
        i += 1;
    }
    if c.get(i) != Some(&'"') {
        return Err(format!("line {start}: malformed raw string"));
    }
    i += 1;
    while i < c.len() {
        if c[i] == '"' && (1..=hashes).all(|h| c.get(i + h) == Some(&'#')) {
            return Ok(i + 1 + hashes);
        }
        if c[i] == '\n' {
            *line += 1;
        }
        i += 1;
    }
    Err(format!("line {start}: unterminated raw string"))
}

// ---------------------------------------------------------------------------
// Attributes and `cfg`.
// ---------------------------------------------------------------------------

fn ident(t: Option<&Tt>) -> Option<&str> {
    match t.map(|t| &t.tok) {
        Some(Tok::Ident(s)) => Some(s),
        _ => None,
    }
}

fn group(t: Option<&Tt>, delim: char) -> Option<&[Tt]> {
    match t.map(|t| &t.tok) {
        Some(Tok::Group(d, inner)) if *d == delim => Some(inner),
        _ => None,
    }
}

fn is_punct(t: Option<&Tt>, p: char) -> bool {
    matches!(t.map(|t| &t.tok), Some(Tok::Punct(q)) if *q == p)
}

/// Splits a token list at its top-level commas.
fn split_commas(toks: &[Tt]) -> Vec<&[Tt]> {
    toks.split(|t| matches!(t.tok, Tok::Punct(','))).collect()
}

/// The value of a `cfg` predicate in a build without `test`: `Some(false)` when it
/// is surely off, `Some(true)` when surely on, `None` when it depends on something
/// else (features, targets…), which counts as on.
fn cfg_without_test(pred: &[Tt]) -> Option<bool> {
    let name = ident(pred.first())?;
    let args = || {
        group(pred.get(1), '(')
            .map(|inner| {
                split_commas(inner)
                    .into_iter()
                    .filter(|p| !p.is_empty())
                    .map(cfg_without_test)
                    .collect::<Vec<_>>()
            })
            .unwrap_or_default()
    };
    match name {
        "test" if pred.len() == 1 => Some(false),
        "not" => args().first().copied().flatten().map(|v| !v),
        "all" => {
            let a = args();
            if a.contains(&Some(false)) {
                Some(false)
            } else if a.iter().all(|v| *v == Some(true)) {
                Some(true)
            } else {
                None
            }
        }
        "any" => {
            let a = args();
            if a.contains(&Some(true)) {
                Some(true)
            } else if a.iter().all(|v| *v == Some(false)) {
                Some(false)
            } else {
                None
            }
        }
        _ => None,
    }
}

enum Attr {
    TestOnly,
    MacroExport,
    Path,
    Other,
}

fn attribute(body: &[Tt]) -> Attr {
    match ident(body.first()) {
        Some("cfg") => match group(body.get(1), '(') {
            Some(pred) if cfg_without_test(pred) == Some(false) => Attr::TestOnly,
            _ => Attr::Other,
        },
        Some("macro_export") => Attr::MacroExport,
        Some("path") => Attr::Path,
        _ => Attr::Other,
    }
}

/// Index just past the item, field, statement or arm starting at `i` (after its
/// attributes), for skipping what a test-only attribute switches off.
fn item_end(toks: &[Tt], mut i: usize) -> usize {
    // Further attributes belong to the same item.
    while is_punct(toks.get(i), '#') && group(toks.get(i + 1), '[').is_some() {
        i += 2;
    }
    if group(toks.get(i), '{').is_some() {
        return i + 1; // a block statement
    }
    // Visibility and qualifiers, then the keyword that says how the item ends.
    let mut k = i;
    let mut saw_const = false;
    loop {
        match ident(toks.get(k)) {
            Some("pub") => {
                k += 1;
                if group(toks.get(k), '(').is_some() {
                    k += 1;
                }
            }
            Some("const") => {
                saw_const = true;
                k += 1;
            }
            Some("async" | "unsafe" | "extern" | "default" | "safe") => {
                k += 1;
                if matches!(toks.get(k).map(|t| &t.tok), Some(Tok::Literal)) {
                    k += 1; // extern "C"
                }
            }
            _ => break,
        }
    }
    let word = ident(toks.get(k));
    let macro_call = word.is_some()
        && (is_punct(toks.get(k + 1), '!')
            || matches!(toks.get(k + 1).map(|t| &t.tok), Some(Tok::PathSep)));
    let braced = matches!(
        word,
        Some("fn" | "mod" | "impl" | "trait" | "struct" | "enum" | "union" | "macro_rules")
    ) || (k > i && group(toks.get(k), '{').is_some()) // extern "C" { … }
        || (macro_call && !saw_const);
    let until_semicolon =
        saw_const || matches!(word, Some("use" | "static" | "let" | "type" | "crate"));
    let mut j = k;
    while j < toks.len() {
        match &toks[j].tok {
            Tok::Punct(';') => return j + 1,
            Tok::Punct(',') if !braced && !until_semicolon => return j + 1,
            Tok::Group('{', _) if braced => {
                return if is_punct(toks.get(j + 1), ';') {
                    j + 2
                } else {
                    j + 1
                };
            }
            _ => j += 1,
        }
    }
    j
}

// ---------------------------------------------------------------------------
// The crate: modules, files and the references found in them.
// ---------------------------------------------------------------------------

type ModPath = Vec<String>;

#[derive(Debug)]
struct RawRef {
    file: String,
    scope: ModPath,
    segs: Vec<String>,
    line: usize,
    /// `None` for a path in code; for a `use` leaf, whether it is a glob and
    /// whether the `use` is `pub`.
    use_leaf: Option<(bool, bool)>,
}

#[derive(Default, Debug)]
struct Crate {
    /// Every module (inline ones too) → the file it lives in.
    modules: BTreeMap<ModPath, String>,
    /// Every file → its module.
    files: BTreeMap<String, ModPath>,
    /// Per module: name brought in by `use` → the path it stands for.
    aliases: BTreeMap<ModPath, BTreeMap<String, Vec<String>>>,
    /// `#[macro_export]` macro name → the file defining it.
    macros: BTreeMap<String, String>,
    refs: Vec<RawRef>,
}

/// Reads a file by its path relative to the package root (`src/lib.rs`).
type Reader<'a> = &'a dyn Fn(&str) -> Option<String>;

struct Ctx<'a> {
    file: &'a str,
    scope: ModPath,
    /// The folder where `mod x;` looks for `x.rs` and `x/mod.rs`.
    child_dir: String,
}

/// (from file, to file) → name referenced → lines it is referenced on.
type Edges = BTreeMap<(String, String), BTreeMap<String, BTreeSet<usize>>>;

impl Crate {
    /// Reads the library: `src/lib.rs` and every file its modules declare.
    fn load(read: Reader) -> Result<Crate, String> {
        let mut krate = Crate::default();
        krate.load_file("src/lib.rs", vec!["crate".to_string()], "src", read)?;
        Ok(krate)
    }

    fn load_file(
        &mut self,
        file: &str,
        scope: ModPath,
        child_dir: &str,
        read: Reader,
    ) -> Result<(), String> {
        let src = read(file).ok_or_else(|| format!("{file}: cannot be read"))?;
        let toks = lex(&src).map_err(|e| format!("{file}: {e}"))?;
        self.files.insert(file.to_string(), scope.clone());
        self.modules.insert(scope.clone(), file.to_string());
        let ctx = Ctx {
            file,
            scope,
            child_dir: child_dir.to_string(),
        };
        self.walk(&toks, &ctx, read)
            .map_err(|e| format!("{file}: {e}"))
    }

    fn walk(&mut self, toks: &[Tt], ctx: &Ctx, read: Reader) -> Result<(), String> {
        let mut i = 0;
        let mut public = false;
        let mut macro_export = false;
        while i < toks.len() {
            let was_public = std::mem::take(&mut public);
            match &toks[i].tok {
                Tok::Punct('#') => {
                    let inner = is_punct(toks.get(i + 1), '!');
                    let g = i + 1 + usize::from(inner);
                    let Some(body) = group(toks.get(g), '[') else {
                        i += 1;
                        continue;
                    };
                    i = g + 1;
                    match attribute(body) {
                        Attr::TestOnly if inner => return Ok(()),
                        Attr::TestOnly => {
                            i = item_end(toks, i);
                            macro_export = false;
                        }
                        Attr::MacroExport => macro_export = true,
                        Attr::Path => {
                            return Err(format!(
                                "line {}: #[path] is not supported by this check",
                                toks[g].line
                            ));
                        }
                        Attr::Other => public = was_public,
                    }
                }
                Tok::Ident(w) if w == "pub" => {
                    public = true;
                    // `pub(crate)`, `pub(in crate::x)`: not a reference.
                    i += if group(toks.get(i + 1), '(').is_some() {
                        2
                    } else {
                        1
                    };
                }
                Tok::Ident(w) if w == "mod" => {
                    let Some(name) = ident(toks.get(i + 1)) else {
                        i += 1;
                        continue;
                    };
                    let mut path = ctx.scope.clone();
                    path.push(name.to_string());
                    let dir = format!("{}/{name}", ctx.child_dir);
                    if is_punct(toks.get(i + 2), ';') {
                        let flat = format!("{}/{name}.rs", ctx.child_dir);
                        let nested = format!("{dir}/mod.rs");
                        let file = match (read(&flat).is_some(), read(&nested).is_some()) {
                            (true, false) => flat,
                            (false, true) => nested,
                            (true, true) => {
                                return Err(format!("mod {name}: both {flat} and {nested} exist"));
                            }
                            (false, false) => {
                                return Err(format!("mod {name}: neither {flat} nor {nested}"));
                            }
                        };
                        self.load_file(&file, path, &dir, read)?;
                        i += 3;
                    } else if let Some(body) = group(toks.get(i + 2), '{') {
                        self.modules.insert(path.clone(), ctx.file.to_string());
                        let inner = Ctx {
                            file: ctx.file,
                            scope: path,
                            child_dir: dir,
                        };
                        self.walk(body, &inner, read)?;
                        i += 3;
                    } else {
                        i += 1;
                    }
                }
                // `use<'a>` in `impl Trait + use<'a>` is not a declaration.
                Tok::Ident(w) if w == "use" && !is_punct(toks.get(i + 1), '<') => {
                    let end = toks[i..]
                        .iter()
                        .position(|t| matches!(t.tok, Tok::Punct(';')))
                        .map_or(toks.len(), |p| i + p);
                    let mut leaves = Vec::new();
                    use_tree(&toks[i + 1..end], &[], &mut leaves);
                    for leaf in leaves {
                        if let Some(alias) = &leaf.alias {
                            self.aliases
                                .entry(ctx.scope.clone())
                                .or_default()
                                .insert(alias.clone(), leaf.segs.clone());
                        }
                        self.refs.push(RawRef {
                            file: ctx.file.to_string(),
                            scope: ctx.scope.clone(),
                            segs: leaf.segs,
                            line: leaf.line,
                            use_leaf: Some((leaf.glob, was_public)),
                        });
                    }
                    i = end + 1;
                }
                Tok::Ident(w) if w == "macro_rules" => {
                    if macro_export
                        && is_punct(toks.get(i + 1), '!')
                        && let Some(name) = ident(toks.get(i + 2))
                    {
                        self.macros.insert(name.to_string(), ctx.file.to_string());
                    }
                    macro_export = false;
                    i += 1;
                }
                Tok::Group(_, inner) => {
                    self.walk(inner, ctx, read)?;
                    i += 1;
                }
                Tok::Ident(first)
                    if matches!(toks.get(i + 1).map(|t| &t.tok), Some(Tok::PathSep))
                        && !(i > 0 && matches!(toks[i - 1].tok, Tok::PathSep)) =>
                {
                    let mut segs = vec![first.clone()];
                    let mut j = i + 1;
                    while matches!(toks.get(j).map(|t| &t.tok), Some(Tok::PathSep))
                        && let Some(s) = ident(toks.get(j + 1))
                    {
                        segs.push(s.to_string());
                        j += 2;
                    }
                    self.refs.push(RawRef {
                        file: ctx.file.to_string(),
                        scope: ctx.scope.clone(),
                        segs,
                        line: toks[i].line,
                        use_leaf: None,
                    });
                    i = j;
                }
                _ => i += 1,
            }
        }
        Ok(())
    }

    /// The absolute path (`crate::…`) a path written in module `scope` stands for,
    /// or `None` when it is outside the crate.
    fn absolute(&self, scope: &[String], segs: &[String], depth: usize) -> Option<Vec<String>> {
        let first = segs.first()?;
        match first.as_str() {
            "crate" => Some(segs.to_vec()),
            "self" | "super" => {
                let mut base = scope.to_vec();
                let mut k = 0;
                while k < segs.len() && matches!(segs[k].as_str(), "self" | "super") {
                    if segs[k] == "super" {
                        base.pop();
                        if base.is_empty() {
                            return None;
                        }
                    }
                    k += 1;
                }
                base.extend_from_slice(&segs[k..]);
                Some(base)
            }
            name => {
                let mut child = scope.to_vec();
                child.push(name.to_string());
                if self.modules.contains_key(&child) {
                    child.extend_from_slice(&segs[1..]);
                    return Some(child);
                }
                let target = self.aliases.get(scope)?.get(name)?;
                if depth > 8 || target.first() == Some(first) && target.len() == 1 {
                    return None;
                }
                let mut abs = self.absolute(scope, target, depth + 1)?;
                abs.extend_from_slice(&segs[1..]);
                Some(abs)
            }
        }
    }

    /// The graph among files, with the names each edge references.
    fn edges(&self) -> Edges {
        let mut edges = Edges::new();
        for r in &self.refs {
            let Some(abs) = self.absolute(&r.scope, &r.segs, 0) else {
                continue;
            };
            let (to, name) = if abs.len() == 2 && self.macros.contains_key(&abs[1]) {
                (self.macros[&abs[1]].clone(), format!("{}!", abs[1]))
            } else {
                // In code the last segment is an item, never a module: `dictionary::builtin(…)`
                // calls the function `builtin` even beside a module `dictionary::builtin`.
                let longest = abs.len() - usize::from(r.use_leaf.is_none());
                let Some(k) = (1..=longest)
                    .rev()
                    .find(|k| self.modules.contains_key(&abs[..*k]))
                else {
                    continue;
                };
                let name = match (abs.get(k), r.use_leaf) {
                    (Some(name), _) => name.clone(),
                    (None, Some((true, _))) => "*".to_string(),
                    // A private `use` of a module: an alias, the paths through it count.
                    (None, Some((false, false))) => continue,
                    // A `pub use` of a module re-exports it.
                    (None, _) => abs[k - 1].clone(),
                };
                (self.modules[&abs[..k]].clone(), name)
            };
            if to != r.file {
                edges
                    .entry((r.file.clone(), to))
                    .or_default()
                    .entry(name)
                    .or_default()
                    .insert(r.line);
            }
        }
        edges
    }
}

struct UseLeaf {
    segs: Vec<String>,
    /// The name the leaf brings into scope (`None` for a glob).
    alias: Option<String>,
    glob: bool,
    line: usize,
}

/// The leaves of a `use` tree (the tokens between `use` and `;`).
fn use_tree(toks: &[Tt], prefix: &[String], out: &mut Vec<UseLeaf>) {
    let mut segs = prefix.to_vec();
    let mut alias = None;
    let mut glob = false;
    let mut self_import = false;
    let mut line = toks.first().map_or(0, |t| t.line);
    let mut i = 0;
    while i < toks.len() {
        match &toks[i].tok {
            Tok::PathSep if i == 0 && segs.is_empty() => segs.push("::".to_string()),
            Tok::Ident(s) if s == "self" && !segs.is_empty() => self_import = true,
            Tok::Ident(s) if s == "as" => {
                alias = ident(toks.get(i + 1)).map(str::to_string);
                i += 1;
            }
            Tok::Ident(s) => {
                segs.push(s.clone());
                line = toks[i].line;
            }
            Tok::Punct('*') => glob = true,
            Tok::Group('{', inner) => {
                for part in split_commas(inner) {
                    if !part.is_empty() {
                        use_tree(part, &segs, out);
                    }
                }
                return;
            }
            _ => {}
        }
        i += 1;
    }
    if segs.len() > prefix.len() || glob || self_import {
        let alias = if glob {
            None
        } else {
            alias.or_else(|| segs.last().cloned())
        };
        out.push(UseLeaf {
            segs,
            alias,
            glob,
            line,
        });
    }
}

// ---------------------------------------------------------------------------
// Graphs: strongly connected components, cycles, reports.
// ---------------------------------------------------------------------------

type Adjacency = BTreeMap<String, BTreeSet<String>>;

/// Tarjan's strongly connected components with more than one node, each sorted.
fn cyclic_components(adj: &Adjacency) -> Vec<Vec<String>> {
    struct State<'a> {
        adj: &'a Adjacency,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a str) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        s.on_stack.insert(v);
        for w in s.adj.get(v).into_iter().flatten() {
            let w = w.as_str();
            if !s.index.contains_key(w) {
                visit(s, w);
                let low = s.low[v].min(s.low[w]);
                s.low.insert(v, low);
            } else if s.on_stack.contains(w) {
                let low = s.low[v].min(s.index[w]);
                s.low.insert(v, low);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = s.stack.pop().unwrap();
                s.on_stack.remove(w);
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.out.push(comp);
            }
        }
    }
    let mut s = State {
        adj,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    let nodes: BTreeSet<&str> = adj
        .iter()
        .flat_map(|(k, vs)| std::iter::once(k.as_str()).chain(vs.iter().map(String::as_str)))
        .collect();
    for v in nodes {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    s.out.sort();
    s.out
}

/// Cycles inside a component that together use every edge inside it: for each
/// edge not yet used, the edge followed by a shortest way back.
fn covering_cycles(comp: &[String], adj: &Adjacency) -> Vec<Vec<String>> {
    let inside: BTreeSet<&str> = comp.iter().map(String::as_str).collect();
    let succ = |u: &str| -> Vec<&str> {
        adj.get(u)
            .into_iter()
            .flatten()
            .map(String::as_str)
            .filter(|v| inside.contains(v))
            .collect()
    };
    let mut used: BTreeSet<(&str, &str)> = BTreeSet::new();
    let mut cycles = Vec::new();
    for &u in &inside {
        for v in succ(u) {
            if used.contains(&(u, v)) {
                continue;
            }
            // Shortest way v ⇝ u.
            let mut parent: BTreeMap<&str, &str> = BTreeMap::new();
            let mut queue = VecDeque::from([v]);
            let mut seen = BTreeSet::from([v]);
            while let Some(x) = queue.pop_front() {
                if x == u {
                    break;
                }
                for y in succ(x) {
                    if seen.insert(y) {
                        parent.insert(y, x);
                        queue.push_back(y);
                    }
                }
            }
            let mut back = vec![u];
            let mut x = u;
            while x != v {
                x = parent[x];
                back.push(x);
            }
            back.reverse(); // v … u
            let mut cycle = vec![u.to_string()];
            let mut prev = u;
            for x in back {
                used.insert((prev, x));
                cycle.push(x.to_string());
                prev = x;
            }
            cycles.push(cycle);
        }
    }
    cycles
}

/// `Gray16 (l. 12, 40)`.
fn names_with_lines(names: &BTreeMap<String, BTreeSet<usize>>) -> String {
    names
        .iter()
        .map(|(name, lines)| {
            let lines: Vec<String> = lines.iter().map(usize::to_string).collect();
            format!("{name} (l. {})", lines.join(", "))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// At most a few names, for an arrow in a chain.
fn short_names<'a>(names: impl IntoIterator<Item = &'a String>) -> String {
    let names: BTreeSet<&String> = names.into_iter().collect();
    let mut shown: Vec<&str> = names.iter().take(6).map(|s| s.as_str()).collect();
    let more = format!("+{} more", names.len().saturating_sub(6));
    if names.len() > 6 {
        shown.push(&more);
    }
    shown.join(", ")
}

fn write_chain(out: &mut String, cycle: &[String], label: impl Fn(&str, &str) -> String) {
    let width = cycle.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    let _ = writeln!(out, "    {}", cycle[0]);
    for pair in cycle.windows(2) {
        let _ = writeln!(
            out,
            "      → {:<width$}  ({})",
            pair[1],
            label(&pair[0], &pair[1])
        );
    }
}

/// The file-level cycles, or `None` when there are none.
/// The folder a file's module owns: `src/a/b/mod.rs` and `src/a/b.rs` own `src/a/b`,
/// `src/lib.rs` owns `src`.
fn module_dir(file: &str) -> String {
    if let Some(dir) = file.strip_suffix("/mod.rs") {
        return dir.to_string();
    }
    if file == "src/lib.rs" {
        return "src".to_string();
    }
    file.strip_suffix(".rs").unwrap_or(file).to_string()
}

/// Whether the module of file `outer` contains the module of file `inner` (strictly).
fn contains(outer: &str, inner: &str) -> bool {
    let (o, i) = (module_dir(outer), module_dir(inner));
    i.len() > o.len() && i.starts_with(&o) && i.as_bytes()[o.len()] == b'/'
}

fn file_level_report(edges: &Edges) -> Option<String> {
    let mut adj = Adjacency::new();
    for (from, to) in edges.keys() {
        // A child naming its enclosing module's items is not an import that runs up
        // (see the module doc); the folder-level check still sees every folder.
        if contains(to, from) {
            continue;
        }
        adj.entry(from.clone()).or_default().insert(to.clone());
    }
    let comps = cyclic_components(&adj);
    if comps.is_empty() {
        return None;
    }
    let mut out = format!(
        "{} import circle(s) among files (strongly connected components):\n",
        comps.len()
    );
    for (n, comp) in comps.iter().enumerate() {
        let _ = writeln!(
            out,
            "\n[{}] {} files: {}\n  cycles (together they use every edge below):",
            n + 1,
            comp.len(),
            comp.join(", ")
        );
        for cycle in covering_cycles(comp, &adj) {
            write_chain(&mut out, &cycle, |a, b| {
                short_names(edges[&(a.to_string(), b.to_string())].keys())
            });
        }
        let _ = writeln!(out, "  edges inside:");
        for ((from, to), names) in edges {
            if comp.contains(from) && comp.contains(to) {
                let _ = writeln!(out, "    {from} -> {to}: {}", names_with_lines(names));
            }
        }
    }
    Some(out)
}

/// The folder-level cycles, or `None` when there are none.
fn folder_level_report(krate: &Crate, edges: &Edges) -> Option<String> {
    let file_modules: BTreeSet<&ModPath> = krate.files.values().collect();
    let mut out = String::new();
    let mut count = 0;
    for (folder, folder_file) in &krate.modules {
        if krate.files.get(folder_file) != Some(folder)
            || !file_modules
                .iter()
                .any(|m| m.len() > folder.len() && m.starts_with(folder))
        {
            continue; // an inline module, or a module without a folder
        }
        let child_of = |file: &str| -> Option<String> {
            let m = &krate.files[file];
            (m.len() > folder.len() && m.starts_with(folder)).then(|| m[..=folder.len()].join("::"))
        };
        let mut adj = Adjacency::new();
        // (child a, child b) → file edges behind a → b.
        let mut behind: BTreeMap<(String, String), Vec<(&String, &String)>> = BTreeMap::new();
        for (from, to) in edges.keys() {
            if let (Some(a), Some(b)) = (child_of(from), child_of(to))
                && a != b
            {
                adj.entry(a.clone()).or_default().insert(b.clone());
                behind.entry((a, b)).or_default().push((from, to));
            }
        }
        for comp in cyclic_components(&adj) {
            count += 1;
            let _ = writeln!(
                out,
                "\n[{count}] in {} ({folder_file}), {} of its children: {}\n  cycles (together they use every edge below):",
                folder.join("::"),
                comp.len(),
                comp.join(", ")
            );
            for cycle in covering_cycles(&comp, &adj) {
                write_chain(&mut out, &cycle, |a, b| {
                    short_names(
                        behind[&(a.to_string(), b.to_string())]
                            .iter()
                            .flat_map(|&(f, t)| edges[&(f.clone(), t.clone())].keys()),
                    )
                });
            }
            let _ = writeln!(out, "  edges inside:");
            for ((a, b), files) in &behind {
                if comp.contains(a) && comp.contains(b) {
                    let _ = writeln!(out, "    {a} -> {b}:");
                    for &(from, to) in files {
                        let names = &edges[&(from.clone(), to.clone())];
                        let _ = writeln!(out, "      {from} -> {to}: {}", names_with_lines(names));
                    }
                }
            }
        }
    }
    (count > 0).then(|| {
        format!(
            "{count} import circle(s) among the children of a folder module (strongly connected components):\n{out}"
        )
    })
}

// ---------------------------------------------------------------------------
// The checks on the library.
// ---------------------------------------------------------------------------

fn library() -> Crate {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let read = |rel: &str| std::fs::read_to_string(root.join(rel)).ok();
    let krate = Crate::load(&read).unwrap_or_else(|e| panic!("cannot read the library: {e}"));
    assert!(
        krate.files.len() > 1 && !krate.refs.is_empty(),
        "the library looks empty: {:?}",
        krate.files.keys()
    );
    krate
}

#[test]
fn no_file_level_import_circle() {
    let krate = library();
    let edges = krate.edges();
    println!(
        "{} library files, {} file-level edges",
        krate.files.len(),
        edges.len()
    );
    if let Some(report) = file_level_report(&edges) {
        panic!("\n{report}");
    }
}

#[test]
fn no_folder_level_import_circle() {
    let krate = library();
    if let Some(report) = folder_level_report(&krate, &krate.edges()) {
        panic!("\n{report}");
    }
}

// ---------------------------------------------------------------------------
// The checker's own tests, on made-up crates.
// ---------------------------------------------------------------------------

fn fake(files: &[(&str, &str)]) -> Crate {
    let files: BTreeMap<String, String> = files
        .iter()
        .map(|(p, s)| (p.to_string(), s.to_string()))
        .collect();
    let read = move |rel: &str| files.get(rel).cloned();
    Crate::load(&read).unwrap_or_else(|e| panic!("{e}"))
}

/// The edges as `from -> to: name` lines.
fn edge_lines(krate: &Crate) -> BTreeSet<String> {
    krate
        .edges()
        .iter()
        .flat_map(|((from, to), names)| names.keys().map(move |n| format!("{from} -> {to}: {n}")))
        .collect()
}

#[test]
fn parser_finds_exactly_the_references_written() {
    let krate = fake(&[
        (
            "src/lib.rs",
            "//! Crate docs naming [`crate::b::Doc`].\n\
             pub mod a;\npub mod b;\npub(crate) mod c;\npub mod d;\n\
             pub use a::Thing;\n\
             #[macro_export]\n#[doc(hidden)]\nmacro_rules! here { () => { $crate::d::D } }\n",
        ),
        // mod.rs layout; nested braces, `self` in braces with `as`, alias paths.
        (
            "src/a/mod.rs",
            "pub mod x;\n\
             use crate::{b::B, c::{self as cc, C1}};\n\
             use self::x::X;\n\
             use std::fmt::{self, Write};\n\
             pub struct Thing;\npub struct Y;\n\
             fn f() -> fmt::Result { cc::inner::g(); x::h(); crate::c::inner(); Ok(()) }\n",
        ),
        (
            "src/a/x.rs",
            "use super::super::b::B2;\n\
             pub struct X;\n\
             pub fn h() -> super::Y { super::Y }\n",
        ),
        // An inline module folded into its file; `super` counts from the inline module.
        (
            "src/b.rs",
            "pub struct B; pub struct B2;\n\
             mod inline {\n    use super::super::c::C2;\n    pub fn h() { let _ = crate::a::x::X; }\n}\n\
             crate::here!();\n",
        ),
        // foo.rs + foo/ layout; comments, strings, chars, lifetimes, test-only code.
        (
            "src/c.rs",
            "pub mod inner;\npub use inner::inner;\n\
             // crate::a::LineComment\n\
             /* crate::a::Block /* nested */ crate::a::StillBlock */\n\
             /// Doc link [`crate::a::Doc`] and [`super::a::Doc2`].\n\
             pub struct C1; pub struct C2;\n\
             const S: &str = \"crate::a::Str \\\" crate::a::Escaped\";\n\
             const R: &str = r#\"crate::a::Raw \" crate::a::RawToo\"#;\n\
             const K: [char; 3] = ['\"', '\\'', '{'];\n\
             const BC: u8 = b'\"';\n\
             fn lt<'a>(s: &'a str) -> &'a str { s }\n\
             #[serde(with = \"crate::a::Attr\")]\npub struct Attributed;\n\
             pub(in crate::c) fn restricted() {}\n\
             #[cfg(test)]\nmod tests { use crate::a::TestOnly; }\n\
             #[cfg(test)]\npub(crate) fn helper<A, B>() { let _ = crate::a::TestFn; }\n\
             #[cfg(all(test, feature = \"x\"))]\nuse crate::a::TestAll;\n\
             #[cfg(any(test, feature = \"x\"))]\nuse crate::d::AnyTest;\n\
             #[cfg(not(test))]\nfn real() { let _ = crate::b::Real; }\n\
             pub struct Fields {\n    #[cfg(test)]\n    probe: crate::a::TestField,\n    kept: crate::d::Kept,\n}\n",
        ),
        ("src/c/inner.rs", "pub fn g() {}\npub fn inner() {}\n"),
        (
            "src/d.rs",
            "#![cfg(test)]\nuse crate::a::WholeFileTestOnly;\npub struct D;\n",
        ),
    ]);
    let expected: BTreeSet<String> = [
        "src/lib.rs -> src/a/mod.rs: Thing",
        "src/lib.rs -> src/d.rs: D",
        "src/a/mod.rs -> src/b.rs: B",
        "src/a/mod.rs -> src/c.rs: C1",
        "src/a/mod.rs -> src/c/inner.rs: g",
        "src/a/mod.rs -> src/c.rs: inner",
        "src/c.rs -> src/c/inner.rs: inner",
        "src/a/mod.rs -> src/a/x.rs: X",
        "src/a/mod.rs -> src/a/x.rs: h",
        "src/a/x.rs -> src/b.rs: B2",
        "src/a/x.rs -> src/a/mod.rs: Y",
        "src/b.rs -> src/c.rs: C2",
        "src/b.rs -> src/a/x.rs: X",
        "src/b.rs -> src/lib.rs: here!",
        "src/c.rs -> src/b.rs: Real",
        "src/c.rs -> src/d.rs: AnyTest",
        "src/c.rs -> src/d.rs: Kept",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    let found = edge_lines(&krate);
    assert_eq!(
        found,
        expected,
        "\nmissing: {:#?}\ninvented: {:#?}",
        expected.difference(&found).collect::<Vec<_>>(),
        found.difference(&expected).collect::<Vec<_>>()
    );
    assert_eq!(
        krate
            .modules
            .keys()
            .map(|m| m.join("::"))
            .collect::<Vec<_>>(),
        [
            "crate",
            "crate::a",
            "crate::a::x",
            "crate::b",
            "crate::b::inline",
            "crate::c",
            "crate::c::inner",
            "crate::d"
        ]
    );
}

#[test]
fn checker_passes_a_clean_crate_and_finds_a_planted_cycle() {
    let clean = [
        ("src/lib.rs", "pub mod a;\npub mod b;\npub mod c;\n"),
        ("src/a.rs", "use crate::b::B;\npub struct A;\n"),
        (
            "src/b.rs",
            "pub struct B;\npub fn f() -> crate::c::C { crate::c::C }\n",
        ),
        (
            "src/c.rs",
            "pub struct C;\n#[cfg(test)]\nmod tests { use crate::a::A; }\n",
        ),
    ];
    let krate = fake(&clean);
    let edges = krate.edges();
    assert_eq!(edges.len(), 2);
    assert_eq!(file_level_report(&edges), None);
    assert_eq!(folder_level_report(&krate, &edges), None);

    let mut planted = clean;
    planted[3] = (
        "src/c.rs",
        "pub struct C;\npub fn g() { let _ = super::a::A; }\n",
    );
    let krate = fake(&planted);
    let report = file_level_report(&krate.edges()).expect("the planted cycle is found");
    assert!(
        report.contains("[1] 3 files: src/a.rs, src/b.rs, src/c.rs"),
        "{report}"
    );
    assert!(
        report.contains(
            "    src/a.rs\n      → src/b.rs  (B)\n      → src/c.rs  (C)\n      → src/a.rs  (A)\n"
        ),
        "{report}"
    );
    assert!(
        report.contains("    src/c.rs -> src/a.rs: A (l. 2)"),
        "{report}"
    );
    let folders = folder_level_report(&krate, &krate.edges()).expect("also among crate's children");
    assert!(
        folders.contains("crate::a, crate::b, crate::c"),
        "{folders}"
    );
}

#[test]
fn folder_level_finds_a_cycle_no_file_shows() {
    let krate = fake(&[
        ("src/lib.rs", "pub mod a;\npub mod b;\n"),
        ("src/a/mod.rs", "pub mod w;\npub mod x;\n"),
        ("src/a/w.rs", "pub struct W;\n"),
        ("src/a/x.rs", "pub fn x() { let _ = crate::b::y::Y; }\n"),
        ("src/b.rs", "pub mod y;\npub mod z;\n"),
        ("src/b/y.rs", "pub struct Y;\n"),
        ("src/b/z.rs", "use crate::a::w::W;\n"),
    ]);
    let edges = krate.edges();
    assert_eq!(file_level_report(&edges), None);
    let report = folder_level_report(&krate, &edges).expect("a ⇄ b is found");
    assert!(
        report.contains("[1] in crate (src/lib.rs), 2 of its children: crate::a, crate::b"),
        "{report}"
    );
    assert!(
        report.contains("      src/a/x.rs -> src/b/y.rs: Y (l. 1)"),
        "{report}"
    );
    assert!(
        report.contains("      src/b/z.rs -> src/a/w.rs: W (l. 1)"),
        "{report}"
    );
    assert!(!report.contains("[2]"), "{report}");
}

#[test]
fn a_child_naming_its_parent_is_no_circle_but_two_siblings_are() {
    let parent_child = fake(&[
        ("src/lib.rs", "pub mod render;\n"),
        (
            "src/render/mod.rs",
            "pub mod thermal;\npub use thermal::Palette;\npub struct Gray16;\n",
        ),
        (
            "src/render/thermal.rs",
            "use super::Gray16;\npub struct Palette;\n",
        ),
    ]);
    let edges = parent_child.edges();
    assert!(
        edges.contains_key(&(
            "src/render/thermal.rs".to_string(),
            "src/render/mod.rs".to_string()
        )),
        "the child's edge is read"
    );
    assert_eq!(file_level_report(&edges), None);
    let siblings = fake(&[
        ("src/lib.rs", "pub mod render;\n"),
        ("src/render/mod.rs", "pub mod thermal;\npub mod visual;\n"),
        (
            "src/render/thermal.rs",
            "use super::visual::Glare;\npub struct Palette;\n",
        ),
        (
            "src/render/visual.rs",
            "use super::thermal::Palette;\npub struct Glare;\n",
        ),
    ]);
    let report = file_level_report(&siblings.edges()).expect("thermal ⇄ visual");
    assert!(
        report.contains("src/render/thermal.rs -> src/render/visual.rs: Glare (l. 1)"),
        "{report}"
    );
    assert!(
        report.contains("src/render/visual.rs -> src/render/thermal.rs: Palette (l. 1)"),
        "{report}"
    );
    assert!(contains("src/render/mod.rs", "src/render/thermal.rs"));
    assert!(contains("src/lib.rs", "src/render/mod.rs"));
    assert!(!contains("src/render/thermal.rs", "src/render/mod.rs"));
    assert!(!contains("src/render.rs", "src/renderer/x.rs"));
}

//! Golden outputs of the real binary: every case runs `artuga` in a temporary folder and
//! compares its exit code, stdout, stderr and every file it wrote (SHA-256 of the bytes) with
//! `tests/data/golden/<case>.txt`, recorded on the pre-refactor code (see that folder's
//! README.md). A mismatch names the case, the stream or file, the expected and the actual hash,
//! shows a line diff of the stored text, and leaves the actual outputs in
//! `$CARGO_TARGET_TMPDIR/golden-actual/<case>/`.
//!
//! `REGENERATE=1 cargo test --release --test golden` rewrites the golden files (justify it in
//! the commit message).
//!
//! Normalisations, the only run- or place-dependent parts of the outputs (found by running
//! every case twice, in different temporary folders, and comparing everything):
//! - the temporary folder's path is replaced by `<TMP>` in the command line, stdout and stderr
//!   (it appears where an absolute `--out` is given: `make --out`'s "wrote … to" line); the
//!   real-data folder (which `detect`, `detect-board` and `lidar detect` echo in their
//!   reports) by `<REALDATA>` and this checkout (template and camera paths) by `<REPO>`;
//! - the value of every `"time_ms"` key in the JSON that `detect`, `detect-board`, `track` and
//!   `lidar detect` print is replaced by the string `"<TIME>"` in the text itself (so key
//!   order and number formatting stay compared byte for byte), and the result must still parse
//!   as JSON with no numeric `time_ms` left;
//! - in the text (non-JSON) reports of those commands the number before ` ms` is replaced by
//!   `<TIME>`.
//!
//! Nothing else is normalised: every file the commands write is hashed as written (checked
//! byte-identical across two runs in different folders: PDFs carry no creation date, manifests
//! and reports carry relative paths only).
//!
//! Real photos (other people's data, never copied here) are read from `$ARTUGA_REALDATA` or
//! `../shared/realdata` beside the checkout; when absent, the real-data cases print one loud
//! line to stderr and are skipped, and everything else still runs. For those cases only hashes
//! are stored, never our output text.

use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

const BIN: &str = env!("CARGO_BIN_EXE_artuga");
const REPO: &str = env!("CARGO_MANIFEST_DIR");
/// Stdout and stderr up to this size (after normalisation, UTF-8) are stored verbatim too.
const VERBATIM_LIMIT: usize = 4096;

/// Every case, in the order of the tests below: a golden file without a case here is stale,
/// and a case not listed here is refused.
const CASES: &[&str] = &[
    // make: the default kit
    "make_default_kit",
    "make_default_kit_into_out",
    // make: one design each
    "make_artuga_default",
    "make_artuga_kerf_fit_inset_sheet",
    "make_marker_svg_pdf_png",
    "make_marker_apriltag_letter",
    "make_sheet",
    "make_board_default",
    "make_board_5x9_kerf",
    "make_array",
    "make_config_artuga_220",
    "make_config_board_4x11",
    "make_config_sheet_a4",
    "make_config_artuga_kit_220",
    "make_config_array_paper",
    "make_marker_config_override",
    // render and detect
    "render_marker_view",
    "detect_marker_view_json",
    "detect_marker_view_pose_json",
    "detect_marker_view_text_draw",
    "make_artuga_for_render",
    "render_kit_thermal",
    "detect_kit_thermal_json",
    "camera_preset_thermal",
    "make_board_for_render",
    "render_board_thermal",
    "render_array_view",
    // circle board
    "inputs_board_views",
    "make_board_for_views",
    "detect_board_views_json",
    "detect_board_views_text",
    "calibrate_board_views",
    "calibrate_board_views_k3_json",
    // LiDAR
    "render_lidar_kit",
    "lidar_detect_kit_json",
    "lidar_detect_kit_text",
    // tracking
    "inputs_array_views",
    "make_array_for_track",
    "track_joint_json",
    "track_average_json",
    "track_joint_text",
    // fusion and extrinsics
    "fuse_paper",
    "fuse_table1",
    "calibrate_extrinsic_markers",
    // dictionaries
    "dict_list",
    "dict_show_4x4_50_7",
    "dict_show_4x4_50_json",
    "dict_generate_5_20_seed1",
    // experiments
    "experiment_cage_small",
    "experiment_altitude_small",
    "experiment_array_small",
    // errors
    "error_marker_size_units",
    "error_detect_missing_image",
    "error_unknown_dictionary",
    "error_board_even_rows",
    "error_make_refuses_non_empty_folder",
    "error_fuse_bad_position",
    "error_unknown_subcommand",
    "error_unknown_flag",
    // help and version
    "version",
    "help",
    "help_make",
    "help_make_marker",
    "help_make_sheet",
    "help_make_artuga",
    "help_make_board",
    "help_make_array",
    "help_detect",
    "help_detect_board",
    "help_fuse",
    "help_experiment",
    "help_experiment_array",
    "help_experiment_cage",
    "help_experiment_altitude",
    "help_envelope",
    "help_track",
    "help_lidar",
    "help_lidar_detect",
    "help_calibrate",
    "help_calibrate_extrinsic",
    "help_render",
    "help_camera",
    "help_camera_preset",
    "help_dict",
    "help_dict_list",
    "help_dict_show",
    "help_dict_generate",
    // real photos
    "real_detect_opencv_contrib_aruco",
    "real_detect_ubiquity_pose",
    "real_detect_kerbaljeb",
    "real_detect_aprilgrid",
    "make_board_7x13_for_acircles",
    "make_board_5x5_for_acircles",
    "real_detect_board_acircles_7x13",
    "real_detect_board_acircles_5x5",
    "real_lidar_pjlab",
];

fn golden_dir() -> PathBuf {
    PathBuf::from(REPO).join("tests/data/golden")
}

fn regenerate() -> bool {
    std::env::var("REGENERATE").is_ok_and(|v| !v.is_empty() && v != "0")
}

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The real photos' folder, when present.
fn realdata() -> Option<PathBuf> {
    let dir = std::env::var_os("ARTUGA_REALDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(REPO).join("../shared/realdata"));
    // As tests/realdata.rs: the folder counts only with its README.md (an empty folder, as
    // .ci/run gives to check the repository alone, is "absent").
    dir.canonicalize()
        .ok()
        .filter(|d| d.join("README.md").is_file())
}

/// How a case's stdout is normalised before hashing.
#[derive(Clone, Copy, PartialEq)]
enum Out {
    /// As printed (only the folder paths replaced).
    Plain,
    /// JSON with `time_ms` values: each replaced by "<TIME>".
    TimedJson,
    /// A text report with "<number> ms" timings: the numbers replaced by <TIME>.
    TimedText,
}

/// Every file under `dir` (relative path with `/` → SHA-256 of its bytes).
fn snapshot(dir: &Path) -> BTreeMap<String, String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path
                    .strip_prefix(root)
                    .unwrap()
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join("/");
                out.insert(rel, sha256(&std::fs::read(&path).unwrap()));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Replaces the number before every " ms" (a timing) by `<TIME>`.
fn mask_ms(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(" ms") {
        let after = rest[i + 3..].chars().next();
        let head = &rest[..i];
        let start = head
            .char_indices()
            .rev()
            .take_while(|(_, c)| c.is_ascii_digit() || *c == '.')
            .last()
            .map(|(k, _)| k);
        match start {
            Some(k) if !after.is_some_and(|c| c.is_alphanumeric()) => {
                out.push_str(&head[..k]);
                out.push_str("<TIME>");
            }
            _ => out.push_str(head),
        }
        out.push_str(" ms");
        rest = &rest[i + 3..];
    }
    out.push_str(rest);
    out
}

/// Replaces the value of every `"time_ms"` key by the string "<TIME>", in the text itself; the
/// result must parse as JSON and hold no numeric `time_ms`.
fn mask_time_ms(text: &str) -> String {
    let key = "\"time_ms\":";
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(key) {
        out.push_str(&rest[..i + key.len()]);
        rest = &rest[i + key.len()..];
        let spaces = rest.len() - rest.trim_start_matches(' ').len();
        out.push_str(&rest[..spaces]);
        rest = &rest[spaces..];
        let end = rest
            .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
            .unwrap_or(rest.len());
        assert!(end > 0, "time_ms without a number in {text}");
        out.push_str("\"<TIME>\"");
        rest = &rest[end..];
    }
    out.push_str(rest);
    let v: serde_json::Value = serde_json::from_str(&out)
        .unwrap_or_else(|e| panic!("stdout is not JSON after masking time_ms ({e}): {out}"));
    fn no_timing(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Object(m) => m
                .iter()
                .all(|(k, v)| (k != "time_ms" || v == "<TIME>") && no_timing(v)),
            serde_json::Value::Array(a) => a.iter().all(no_timing),
            _ => true,
        }
    }
    assert!(no_timing(&v), "a time_ms was left: {out}");
    out
}

/// The stored form of one stream: its hash line, and the text when short.
fn stream_block(name: &str, bytes: &[u8], verbatim: bool) -> (String, String) {
    let hash = format!("{name}: {}\n", sha256(bytes));
    let text = match std::str::from_utf8(bytes) {
        Ok(t) if verbatim && bytes.len() < VERBATIM_LIMIT => {
            let mut block = format!("--- {name} ({} bytes) ---\n", bytes.len());
            for line in t.split_inclusive('\n') {
                block.push_str("| ");
                block.push_str(line.strip_suffix('\n').unwrap_or(line));
                block.push('\n');
            }
            if !t.is_empty() && !t.ends_with('\n') {
                block.push_str("\\ no newline at end\n");
            }
            block
        }
        Ok(_) if verbatim => format!("--- {name}: {} bytes, hash only ---\n", bytes.len()),
        _ => String::new(),
    };
    (hash, text)
}

/// The lines of a golden file, keyed: `exit`, `stdout`, `stderr`, `command` and one entry per
/// file (`file <path>` → hash), plus the verbatim text blocks.
fn parse_golden(text: &str) -> (BTreeMap<String, String>, String) {
    let mut keyed = BTreeMap::new();
    let mut verbatim = String::new();
    let mut in_text = false;
    for line in text.lines() {
        if line.starts_with("--- ") {
            in_text = true;
        }
        if in_text {
            verbatim.push_str(line);
            verbatim.push('\n');
        } else if line.starts_with('#') {
            continue;
        } else if let Some((hash, path)) = line
            .split_once("  ")
            .filter(|(h, _)| h.len() == 64 || *h == "deleted")
        {
            keyed.insert(format!("file {path}"), hash.to_string());
        } else if let Some((k, v)) = line.split_once(": ") {
            keyed.insert(k.to_string(), v.to_string());
        }
    }
    (keyed, verbatim)
}

/// A line diff (longest common subsequence) of two short texts: changed lines with two lines
/// of context, at most `limit` lines.
fn diff(expected: &str, actual: &str, limit: usize) -> String {
    let a: Vec<&str> = expected.lines().collect();
    let b: Vec<&str> = actual.lines().collect();
    let mut lcs = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for i in (0..a.len()).rev() {
        for j in (0..b.len()).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    // (marker, line): ' ' kept, '-' expected only, '+' actual only.
    let (mut i, mut j) = (0, 0);
    let mut ops = Vec::new();
    while i < a.len() || j < b.len() {
        if i < a.len() && j < b.len() && a[i] == b[j] {
            ops.push((' ', a[i]));
            i += 1;
            j += 1;
        } else if i < a.len() && (j == b.len() || lcs[i + 1][j] >= lcs[i][j + 1]) {
            ops.push(('-', a[i]));
            i += 1;
        } else {
            ops.push(('+', b[j]));
            j += 1;
        }
    }
    let near = |k: usize| {
        ops[k.saturating_sub(2)..(k + 3).min(ops.len())]
            .iter()
            .any(|(m, _)| *m != ' ')
    };
    let mut out = Vec::new();
    let mut skipped = false;
    for (k, (marker, line)) in ops.iter().enumerate() {
        if near(k) {
            if skipped && !out.is_empty() {
                out.push("  …".to_string());
            }
            skipped = false;
            out.push(format!("{marker} {line}"));
        } else {
            skipped = true;
        }
    }
    let more = out.len().saturating_sub(limit);
    out.truncate(limit);
    if more > 0 {
        out.push(format!("… {more} more diff lines"));
    }
    out.join("\n")
}

static SEEN: Mutex<Option<HashSet<String>>> = Mutex::new(None);

/// One temporary folder in which a test's cases run one after another.
struct Session {
    dir: tempfile::TempDir,
    /// The folder's path as given to the binary, and as the OS may print it.
    tmp_forms: Vec<String>,
    real: Option<PathBuf>,
    failures: Vec<String>,
}

/// One run of the binary.
struct Case<'a> {
    name: &'a str,
    args: Vec<String>,
    out: Out,
    /// Reads other people's data: hashes only, no verbatim text.
    real: bool,
}

impl Session {
    fn new() -> Session {
        let dir = tempfile::tempdir().unwrap();
        let mut tmp_forms = vec![dir.path().display().to_string()];
        let canonical = dir.path().canonicalize().unwrap().display().to_string();
        if !tmp_forms.contains(&canonical) {
            tmp_forms.push(canonical);
        }
        // Longest first, so that a path that contains another is replaced whole.
        tmp_forms.sort_by_key(|s| std::cmp::Reverse(s.len()));
        Session {
            dir,
            tmp_forms,
            real: realdata(),
            failures: Vec::new(),
        }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn tmp(&self) -> String {
        self.dir.path().display().to_string()
    }

    /// A file of the real-data folder, as an argument.
    fn real(&self, rel: &str) -> String {
        let dir = self.real.as_ref().expect("real data present");
        dir.join(rel).display().to_string()
    }

    fn write(&self, rel: &str, bytes: &[u8]) {
        let path = self.path().join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(path, bytes).unwrap();
    }

    /// Replaces the run-dependent folder paths by placeholders.
    fn normalise_paths(&self, text: &str) -> String {
        let mut pairs: Vec<(String, &str)> = self
            .tmp_forms
            .iter()
            .map(|t| (t.clone(), "<TMP>"))
            .collect();
        if let Some(r) = &self.real {
            pairs.push((r.display().to_string(), "<REALDATA>"));
        }
        pairs.push((REPO.to_string(), "<REPO>"));
        pairs.sort_by_key(|(p, _)| std::cmp::Reverse(p.len()));
        let mut out = text.to_string();
        for (p, placeholder) in pairs {
            out = out.replace(&p, placeholder);
        }
        out
    }

    fn run(&mut self, name: &str, args: &[&str], out: Out) {
        self.case(Case {
            name,
            args: args.iter().map(|s| s.to_string()).collect(),
            out,
            real: false,
        });
    }

    fn run_real(&mut self, name: &str, args: &[String], out: Out) {
        self.case(Case {
            name,
            args: args.to_vec(),
            out,
            real: true,
        });
    }

    fn case(&mut self, case: Case) {
        claim(case.name);
        let before = snapshot(self.path());
        let output = Command::new(BIN)
            .args(&case.args)
            .current_dir(self.path())
            .output()
            .expect("the binary runs");
        let after = snapshot(self.path());
        let mut stdout = self.normalise_paths(&String::from_utf8_lossy(&output.stdout));
        match case.out {
            Out::Plain => {}
            Out::TimedJson => stdout = mask_time_ms(&stdout),
            Out::TimedText => stdout = mask_ms(&stdout),
        }
        let stdout = if std::str::from_utf8(&output.stdout).is_ok() {
            stdout.into_bytes()
        } else {
            output.stdout.clone()
        };
        let stderr = self
            .normalise_paths(&String::from_utf8_lossy(&output.stderr))
            .into_bytes();
        let command = self.normalise_paths(&format!("artuga {}", case.args.join(" ")));
        let mut text = format!(
            "# golden output of one artuga run; see README.md in this folder\ncase: {}\ncommand: {command}\nexit: {}\n",
            case.name,
            output
                .status
                .code()
                .map_or("signal".to_string(), |c| c.to_string())
        );
        let (out_hash, out_text) = stream_block("stdout", &stdout, !case.real);
        let (err_hash, err_text) = stream_block("stderr", &stderr, !case.real);
        text.push_str(&out_hash);
        text.push_str(&err_hash);
        let mut written = Vec::new();
        for (path, hash) in &after {
            if before.get(path) != Some(hash) {
                text.push_str(&format!("{hash}  {path}\n"));
                written.push(path.clone());
            }
        }
        for path in before.keys().filter(|p| !after.contains_key(*p)) {
            text.push_str(&format!("deleted  {path}\n"));
        }
        text.push_str(&out_text);
        text.push_str(&err_text);
        self.compare(case.name, &text, &stdout, &stderr, &written);
    }

    /// Records the hashes of inputs the test itself made (with the library), so that a change
    /// of the inputs shows as such and not as a change of the command that reads them.
    fn inputs(&mut self, name: &str, files: &[&str]) {
        claim(name);
        let mut text = format!(
            "# golden inputs made by the test with the library; see README.md in this folder\ncase: {name}\n"
        );
        let mut sorted = files.to_vec();
        sorted.sort();
        for f in &sorted {
            let bytes = std::fs::read(self.path().join(f)).unwrap();
            text.push_str(&format!("{}  {f}\n", sha256(&bytes)));
        }
        let files: Vec<String> = sorted.iter().map(|s| s.to_string()).collect();
        self.compare(name, &text, b"", b"", &files);
    }

    fn compare(
        &mut self,
        name: &str,
        actual: &str,
        stdout: &[u8],
        stderr: &[u8],
        files: &[String],
    ) {
        let path = golden_dir().join(format!("{name}.txt"));
        if regenerate() {
            std::fs::create_dir_all(golden_dir()).unwrap();
            if std::fs::read_to_string(&path).ok().as_deref() != Some(actual) {
                std::fs::write(&path, actual).unwrap();
            }
            return;
        }
        let expected = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) => {
                self.failures.push(format!(
                    "case {name}: no golden file {} ({e}); record it with REGENERATE=1",
                    path.display()
                ));
                return;
            }
        };
        if expected == actual {
            return;
        }
        // Keep what this run produced, for a look.
        let keep = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join("golden-actual")
            .join(name);
        let _ = std::fs::remove_dir_all(&keep);
        std::fs::create_dir_all(&keep).unwrap();
        std::fs::write(keep.join("golden.txt"), actual).unwrap();
        std::fs::write(keep.join("stdout"), stdout).unwrap();
        std::fs::write(keep.join("stderr"), stderr).unwrap();
        for f in files {
            let to = keep.join("files").join(f);
            std::fs::create_dir_all(to.parent().unwrap()).unwrap();
            let _ = std::fs::copy(self.path().join(f), to);
        }
        let (want, want_text) = parse_golden(&expected);
        let (got, got_text) = parse_golden(actual);
        let mut lines = vec![format!(
            "case {name} differs from {} (actual outputs kept in {}):",
            path.display(),
            keep.display()
        )];
        for key in want
            .keys()
            .chain(got.keys().filter(|k| !want.contains_key(*k)))
        {
            match (want.get(key), got.get(key)) {
                (Some(a), Some(b)) if a == b => {}
                (Some(a), Some(b)) => lines.push(format!("  {key}: expected {a}, actual {b}")),
                (Some(a), None) => lines.push(format!("  {key}: expected {a}, actual: absent")),
                (None, Some(b)) => lines.push(format!("  {key}: expected: absent, actual {b}")),
                (None, None) => unreachable!(),
            }
        }
        if want_text != got_text {
            lines.push(format!(
                "  stored text (- expected, + actual):\n{}",
                diff(&want_text, &got_text, 60)
            ));
        }
        self.failures.push(lines.join("\n"));
    }

    /// Fails with every mismatch of this test's cases.
    fn finish(self) {
        assert!(
            self.failures.is_empty(),
            "{} golden case(s) differ:\n{}",
            self.failures.len(),
            self.failures.join("\n\n")
        );
    }
}

/// Marks a case name as used: it must be listed in `CASES`, once.
fn claim(name: &str) {
    assert!(CASES.contains(&name), "case {name} is not listed in CASES");
    let mut seen = SEEN.lock().unwrap();
    assert!(
        seen.get_or_insert_with(HashSet::new)
            .insert(name.to_string()),
        "case {name} used twice"
    );
}

fn repo(rel: &str) -> String {
    format!("{REPO}/{rel}")
}

fn camera_yaml(camera: &artuga::model::camera::Camera) -> Vec<u8> {
    artuga::formats::camera_file::to_opencv_yaml(camera).into_bytes()
}

#[test]
fn golden_files_and_cases_agree() {
    let mut stale = Vec::new();
    let mut names = Vec::new();
    for entry in std::fs::read_dir(golden_dir()).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if let Some(case) = name.strip_suffix(".txt") {
            names.push(case.to_string());
            if !CASES.contains(&case) {
                stale.push(name);
            }
        }
    }
    let missing: Vec<&&str> = CASES
        .iter()
        .filter(|c| !names.contains(&c.to_string()))
        .collect();
    if regenerate() {
        for name in &stale {
            std::fs::remove_file(golden_dir().join(name)).unwrap();
        }
        return;
    }
    assert!(
        stale.is_empty(),
        "golden files of no case (remove them, or run REGENERATE=1): {stale:?}"
    );
    assert!(
        missing.is_empty(),
        "cases without a golden file (record them with REGENERATE=1): {missing:?}"
    );
    let mut unique = HashSet::new();
    assert!(
        CASES.iter().all(|c| unique.insert(c)),
        "a case is listed twice"
    );
}

/// Case 1: plain `artuga make`, the default kit (marker, ArTuga kit, board, array, manifest),
/// into an absolute `--out` (the path shows in stdout only, as `<TMP>`).
#[test]
fn make_default_kit() {
    let mut s = Session::new();
    let out = format!("{}/kit", s.tmp());
    s.run("make_default_kit", &["make", "--out", &out], Out::Plain);
    s.finish();
}

/// Case 1 again: plain `artuga make` writes the default kit into `out/` of the current folder.
#[test]
fn make_default_kit_into_out() {
    let mut s = Session::new();
    s.run("make_default_kit_into_out", &["make"], Out::Plain);
    s.finish();
}

/// Case 2: one design each, default and non-default flags, and templates.
#[test]
fn make_designs() {
    let mut s = Session::new();
    s.run(
        "make_artuga_default",
        &["make", "artuga", "--out", "artuga"],
        Out::Plain,
    );
    s.run(
        "make_artuga_kerf_fit_inset_sheet",
        &[
            "make",
            "artuga",
            "--id",
            "3",
            "--size",
            "180mm",
            "--kerf-cork",
            "0.3mm",
            "--kerf-aluminium",
            "0.1mm",
            "--fit",
            "0.1mm",
            "--tape-inset",
            "0.5mm",
            "--sheet",
            "600x400mm",
            "--tape-roll-width",
            "60mm",
            "--out",
            "artuga-kerf",
        ],
        Out::Plain,
    );
    s.run(
        "make_marker_svg_pdf_png",
        &[
            "make",
            "marker",
            "--dict",
            "4x4_50",
            "--id",
            "7",
            "--size",
            "50mm",
            "--format",
            "svg,pdf,png",
            "--out",
            "marker",
        ],
        Out::Plain,
    );
    s.run(
        "make_marker_apriltag_letter",
        &[
            "make",
            "marker",
            "--dict",
            "apriltag_36h11",
            "--id",
            "12",
            "--size",
            "3in",
            "--border",
            "2",
            "--quiet-zone",
            "2",
            "--format",
            "pdf,svg",
            "--page",
            "Letter",
            "--out",
            "my-tag",
        ],
        Out::Plain,
    );
    s.run(
        "make_sheet",
        &[
            "make",
            "sheet",
            "--dict",
            "5x5_100",
            "--ids",
            "0,3,10-14",
            "--size",
            "30mm",
            "--format",
            "pdf,svg,png",
            "--dpi",
            "100",
            "--out",
            "sheet",
        ],
        Out::Plain,
    );
    s.run(
        "make_board_default",
        &["make", "board", "--out", "board"],
        Out::Plain,
    );
    s.run(
        "make_board_5x9_kerf",
        &[
            "make",
            "board",
            "--cols",
            "5",
            "--rows",
            "9",
            "--spacing",
            "25mm",
            "--diameter",
            "10mm",
            "--margin",
            "15mm",
            "--kerf-cork",
            "0.3mm",
            "--fit",
            "0.05mm",
            "--dpi",
            "100",
            "--out",
            "board-5x9",
        ],
        Out::Plain,
    );
    s.run(
        "make_array",
        &["make", "array", "--out", "array"],
        Out::Plain,
    );
    let template = repo("templates/artuga-220.toml");
    s.run(
        "make_config_artuga_220",
        &["make", "--config", &template, "--out", "t-marker"],
        Out::Plain,
    );
    let template = repo("templates/board-4x11.toml");
    s.run(
        "make_config_board_4x11",
        &["make", "--config", &template, "--out", "t-board"],
        Out::Plain,
    );
    let template = repo("templates/sheet-a4-50mm.toml");
    s.run(
        "make_config_sheet_a4",
        &["make", "--config", &template, "--out", "t-sheet"],
        Out::Plain,
    );
    let template = repo("templates/artuga-kit-220.toml");
    s.run(
        "make_config_artuga_kit_220",
        &["make", "--config", &template, "--out", "t-kit"],
        Out::Plain,
    );
    let template = repo("templates/array-paper.toml");
    s.run(
        "make_config_array_paper",
        &["make", "--config", &template, "--out", "t-array"],
        Out::Plain,
    );
    // A flag overrides the template's key.
    let template = repo("templates/artuga-220.toml");
    s.run(
        "make_marker_config_override",
        &[
            "make",
            "marker",
            "--config",
            &template,
            "--id",
            "3",
            "--size",
            "8cm",
            "--out",
            "t-override",
        ],
        Out::Plain,
    );
    s.finish();
}

/// Case 3: `render` a marker view and a kit thermal view, `detect` them (JSON, with a camera
/// and a length for the pose, and the text report with drawn detections).
#[test]
fn render_and_detect() {
    let mut s = Session::new();
    s.run(
        "render_marker_view",
        &[
            "render",
            "--dict",
            "4x4_50",
            "--id",
            "7",
            "--size",
            "220mm",
            "--distance",
            "1.5",
            "--yaw",
            "30",
            "--tilt",
            "20",
            "--blur",
            "0.8",
            "--noise",
            "3",
            "--out",
            "view.png",
        ],
        Out::Plain,
    );
    s.run(
        "detect_marker_view_json",
        &["detect", "view.png", "--dict", "4x4_50", "--json"],
        Out::TimedJson,
    );
    s.write(
        "visual.yaml",
        &camera_yaml(&artuga::model::camera::Camera::visual_preset()),
    );
    s.run(
        "detect_marker_view_pose_json",
        &[
            "detect",
            "view.png",
            "--dict",
            "4x4_50",
            "--camera",
            "visual.yaml",
            "--length",
            "0.22",
            "--json",
        ],
        Out::TimedJson,
    );
    s.run(
        "detect_marker_view_text_draw",
        &[
            "detect",
            "view.png",
            "--dict",
            "4x4_50",
            "--camera",
            "visual.yaml",
            "--length",
            "22cm",
            "--draw",
            "drawn",
        ],
        Out::TimedText,
    );
    s.run(
        "make_artuga_for_render",
        &["make", "artuga", "--format", "svg", "--out", "kit"],
        Out::Plain,
    );
    s.run(
        "render_kit_thermal",
        &[
            "render",
            "--design",
            "kit/manifest.json",
            "--kit",
            "--modality",
            "thermal",
            "--distance",
            "2",
            "--out",
            "hot.png",
        ],
        Out::Plain,
    );
    s.run(
        "detect_kit_thermal_json",
        &["detect", "hot.png", "--dict", "4x4_50", "--json"],
        Out::TimedJson,
    );
    // Every design kind renders from its manifest through a camera file at a pose.
    s.run(
        "camera_preset_thermal",
        &["camera", "preset", "thermal", "--out", "thermal.yaml"],
        Out::Plain,
    );
    s.run(
        "make_board_for_render",
        &["make", "board", "--format", "svg", "--out", "board"],
        Out::Plain,
    );
    s.run(
        "render_board_thermal",
        &[
            "render",
            "thermal",
            "--design",
            "board/manifest.json",
            "--camera",
            "thermal.yaml",
            "--distance",
            "1",
            "--tilt",
            "20",
            "--yaw",
            "-10",
            "--out",
            "board.png",
        ],
        Out::Plain,
    );
    s.run(
        "render_array_view",
        &[
            "render",
            "--kind",
            "array",
            "--distance",
            "1.2",
            "--tilt",
            "35",
            "--yaw",
            "10",
            "--out",
            "array.png",
        ],
        Out::Plain,
    );
    s.finish();
}

/// The circle board seen by a distorted thermal camera (the paper's 640 × 512 preset, heated
/// as-built board, NETD 0.2 K) from 8 of the calibration poses: library renders, as inputs.
fn board_views(s: &Session) -> Vec<String> {
    use artuga::designs::board::{BoardTarget, CircleBoard};
    use artuga::model::camera::Camera;
    use artuga::simulation::render::{Renderer, ThermalImage, ThermalScene};
    let preset = Camera::thermal_preset();
    let camera = Camera {
        cx: preset.cx + 7.3,
        cy: preset.cy - 4.1,
        fy: preset.fy * 1.002,
        distortion: [-0.2, 0.1, 0.0, 0.0, 0.0],
        ..preset
    };
    let renderer = Renderer::new(camera).unwrap();
    let target = BoardTarget {
        board: CircleBoard::new(4, 11, 30.0, 12.0, 20.0, false).unwrap(),
        as_built: true,
    };
    let scene = ThermalScene {
        netd_k: 0.2,
        ..ThermalScene::default()
    };
    let mut names = Vec::new();
    for (k, pose) in artuga::estimation::calibrate::calibration_poses(8, 1.0)
        .iter()
        .enumerate()
    {
        let (image, _) = renderer.thermal(&target, pose, &scene, k as u64).unwrap();
        let ThermalImage::Display(gray) = image else {
            panic!("an 8-bit display image expected")
        };
        let name = format!("views/board-{k}.png");
        s.write(&name, &gray.to_png());
        names.push(name);
    }
    s.write("thermal.yaml", &camera_yaml(&camera));
    names
}

/// Case 4: `detect-board` and `calibrate` on rendered views of the default board.
#[test]
fn board_views_detect_and_calibrate() {
    let mut s = Session::new();
    let views = board_views(&s);
    let mut inputs: Vec<&str> = views.iter().map(String::as_str).collect();
    inputs.push("thermal.yaml");
    s.inputs("inputs_board_views", &inputs);
    s.run(
        "make_board_for_views",
        &["make", "board", "--format", "svg", "--out", "b"],
        Out::Plain,
    );
    let mut args = vec!["detect-board"];
    args.extend(views.iter().map(String::as_str));
    args.extend(["--board", "b/board.json", "--json"]);
    s.run("detect_board_views_json", &args, Out::TimedJson);
    let mut args = vec!["detect-board"];
    args.extend(views.iter().take(3).map(String::as_str));
    args.extend(["--board", "b/board.yaml", "--camera", "thermal.yaml"]);
    s.run("detect_board_views_text", &args, Out::TimedText);
    let mut args = vec!["calibrate"];
    args.extend(views.iter().map(String::as_str));
    args.extend(["--board", "b/board.json", "--out", "cam.yaml"]);
    s.run("calibrate_board_views", &args, Out::Plain);
    let mut args = vec!["calibrate"];
    args.extend(views.iter().map(String::as_str));
    args.extend([
        "--board",
        "b/board.json",
        "--model",
        "pinhole-k3",
        "--out",
        "k3/cam.yaml",
        "--json",
    ]);
    s.run("calibrate_board_views_k3_json", &args, Out::Plain);
    s.finish();
}

/// Case 5: a simulated OS1-64 scan of the kit, and the LiDAR detector on it.
#[test]
fn lidar_scan_and_detect() {
    let mut s = Session::new();
    s.run(
        "render_lidar_kit",
        &[
            "render",
            "lidar",
            "--kit",
            "--distance",
            "2",
            "--out",
            "scan.pcd",
        ],
        Out::Plain,
    );
    s.run(
        "lidar_detect_kit_json",
        &[
            "lidar", "detect", "scan.pcd", "--dict", "4x4_50", "--length", "0.22", "--json",
        ],
        Out::TimedJson,
    );
    s.run(
        "lidar_detect_kit_text",
        &["lidar", "detect", "scan.pcd", "--length", "22cm"],
        Out::TimedText,
    );
    s.finish();
}

/// The default array seen by the paper's camera (752 × 480, 64°) from three viewpoints at
/// 1 m: library renders, as inputs.
fn array_views(s: &Session) -> Vec<String> {
    use artuga::designs::array::visibility::viewpoint;
    use artuga::designs::array::{ArraySpec, MarkerArray, look_at};
    use artuga::model::camera::Camera;
    use artuga::simulation::render::{Renderer, VisualScene};
    let array = MarkerArray::new(&ArraySpec::default()).unwrap();
    let camera = Camera::from_hfov(752, 480, 64.0).unwrap();
    let renderer = Renderer::new(camera).unwrap();
    let scene = VisualScene {
        noise_sigma: 1.0,
        ..VisualScene::default()
    };
    let target = nalgebra::Point3::new(0.0, 0.0, 0.06);
    let mut names = Vec::new();
    for (k, (elevation, azimuth)) in [(45.0, 23.0), (60.0, 131.0), (75.0, 275.0)]
        .into_iter()
        .enumerate()
    {
        let c = viewpoint(1.0, elevation, azimuth) + target.coords;
        let planes = array.placed(&look_at(&c, &target), &|_, _| 1.0);
        let (image, _) = renderer.visual_planes(&planes, &scene, k as u64).unwrap();
        let name = format!("views/array-{k}.png");
        s.write(&name, &image.to_png());
        names.push(name);
    }
    s.write("paper.yaml", &camera_yaml(&camera));
    names
}

/// Case 6: `track` on renders of the default array, both methods.
#[test]
fn track_the_array() {
    let mut s = Session::new();
    let views = array_views(&s);
    let mut inputs: Vec<&str> = views.iter().map(String::as_str).collect();
    inputs.push("paper.yaml");
    s.inputs("inputs_array_views", &inputs);
    s.run(
        "make_array_for_track",
        &["make", "array", "--format", "stl", "--out", "a"],
        Out::Plain,
    );
    for (name, method, json) in [
        ("track_joint_json", "joint", true),
        ("track_average_json", "average", true),
        ("track_joint_text", "joint", false),
    ] {
        let mut args = vec!["track"];
        args.extend(views.iter().map(String::as_str));
        args.extend([
            "--array",
            if json {
                "a/array.json"
            } else {
                "a/markermap.yml"
            },
            "--camera",
            "paper.yaml",
            "--method",
            method,
        ]);
        if json {
            args.push("--json");
        }
        s.run(name, &args, if json { Out::TimedJson } else { Out::Plain });
    }
    s.finish();
}

/// Case 7 and 8: `fuse` with both published weightings, and `calibrate-extrinsic` in marker
/// mode on hand-made reports (a camera report with rvec/tvec poses, a LiDAR report with 4 × 4
/// poses, one centre-only entry and one without the marker).
#[test]
fn fuse_and_extrinsics() {
    let mut s = Session::new();
    s.write(
        "in.json",
        br#"[{"visual": {"position": [1, 0, 1]}, "thermal": {"position": [0, 1, 0]}, "lidar": {"position": [0, 0, 2]}},
 {"visual": {"position": null}, "thermal": {"position": [0.21, -0.1, 1.5]}, "lidar": {"position": [0.2, -0.08, 1.52],
  "ref_from_sensor": [[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}},
 {"visual": {"position": [0.01, 0.02, 3.0]}, "thermal": {"position": null}, "lidar": {"position": null}}]
"#,
    );
    s.run(
        "fuse_paper",
        &["fuse", "in.json", "--weights", "paper"],
        Out::Plain,
    );
    s.run(
        "fuse_table1",
        &["fuse", "in.json", "--weights", "table1"],
        Out::Plain,
    );
    s.write("visual.json", VISUAL_REPORT.as_bytes());
    s.write("lidar.json", LIDAR_REPORT.as_bytes());
    s.run(
        "calibrate_extrinsic_markers",
        &[
            "calibrate-extrinsic",
            "--visual",
            "visual.json",
            "--lidar",
            "lidar.json",
            "--out",
            "rig.json",
        ],
        Out::Plain,
    );
    s.finish();
}
/// A camera report of six marker positions (rvec/tvec, as `detect --json --camera … --length …` gives).
const VISUAL_REPORT: &str = r#"[{"image": "0.png", "detections": [{"id": 0, "pose": {"rvec": [2.9, 0.0, 0.0], "tvec": [-0.2, 0.0, 1.0]}}]},
 {"image": "1.png", "detections": [{"id": 0, "pose": {"rvec": [2.85, 0.1, 0.2], "tvec": [-0.12, 0.099166, 1.05]}}]},
 {"image": "2.png", "detections": [{"id": 0, "pose": {"rvec": [2.8, 0.2, 0.4], "tvec": [-0.04, -0.025554, 1.1]}}]},
 {"image": "3.png", "detections": [{"id": 0, "pose": {"rvec": [2.75, 0.3, 0.6], "tvec": [0.04, -0.092581, 1.15]}}]},
 {"image": "4.png", "detections": [{"id": 0, "pose": {"rvec": [2.7, 0.4, 0.8], "tvec": [0.12, 0.049411, 1.2]}}]},
 {"image": "5.png", "detections": [{"id": 0, "pose": {"rvec": [2.65, 0.5, 1.0], "tvec": [0.2, 0.079849, 1.25]}}]}]
"#;

/// The LiDAR report of the same positions through a known transform, centres moved by up to
/// 1.5 mm: four 4 × 4 poses, one marker without an id or pose, one cloud without the marker.
const LIDAR_REPORT: &str = r#"[{"cloud": "0.pcd", "detections": [{"id": 0, "centre": [-0.012993104026333344, -0.3450361487905077, 0.9893271671895811], "pose": [0.26232771308310476, 0.9206279504244856, 0.289185663278453, -0.012993104026333344, 0.9578850453953757, -0.28470181333543587, 0.03743150132459691, -0.3450361487905077, 0.11679216907176139, 0.26718730205742414, -0.9565409216875083, 0.9893271671895811, 0, 0, 0, 1]}]},
 {"cloud": "1.pcd", "detections": [{"id": 0, "centre": [-0.09039727083822778, -0.24851958816715988, 1.044010508028335], "pose": [0.16685693584122052, 0.9181844447207588, 0.35929944118313145, -0.09039727083822778, 0.9566423508901374, -0.2389938834465913, 0.16648524306528928, -0.24851958816715988, 0.2387345292266499, 0.31594184456628854, -0.9182519128251139, 1.044010508028335, 0, 0, 0, 1]}]},
 {"cloud": "2.pcd", "detections": [{"id": 0, "centre": [0.0472577776994556, -0.21070926367489035, 1.1066998685966505], "pose": [0.06241201630794599, 0.9143040889925084, 0.400190920776516, 0.0472577776994556, 0.9328956385383502, -0.19594440668832117, 0.3021779559856824, -0.21070926367489035, 0.354697713294715, 0.3544768290581782, -0.8651795824245733, 1.1066998685966505, 0, 0, 0, 1]}]},
 {"cloud": "3.pcd", "detections": [{"id": 0, "centre": [0.1304617715947997, -0.15561595273832335, 1.1688792113490316], "pose": [-0.044829820675534024, 0.9108396814588585, 0.41031861017765753, 0.1304617715947997, 0.8853758116153021, -0.1540154362927695, 0.43862161094740076, -0.15561595273832335, 0.4627093681618566, 0.3829495006700921, -0.7995309378327908, 1.1688792113490316, 0, 0, 0, 1]}]},
 {"cloud": "4.pcd", "detections": []},
 {"cloud": "5.pcd", "detections": [{"id": null, "centre": [0.0005557855366635708, 0.03152179358492247, 1.283212373779204], "pose": null}]}]
"#;

/// Case 8: the dictionary commands.
#[test]
fn dictionaries() {
    let mut s = Session::new();
    s.run("dict_list", &["dict", "list"], Out::Plain);
    s.run(
        "dict_show_4x4_50_7",
        &["dict", "show", "4x4_50", "7"],
        Out::Plain,
    );
    s.run(
        "dict_show_4x4_50_json",
        &["dict", "show", "4x4_50", "--json"],
        Out::Plain,
    );
    s.run(
        "dict_generate_5_20_seed1",
        &[
            "dict", "generate", "--bits", "5", "--count", "20", "--seed", "1", "--out", "x.txt",
        ],
        Out::Plain,
    );
    s.finish();
}

/// Case 9: the papers' experiments at their smallest.
#[test]
fn experiments() {
    let mut s = Session::new();
    s.run(
        "experiment_cage_small",
        &[
            "experiment",
            "cage",
            "--samples",
            "4",
            "--seed",
            "2",
            "--out",
            "cage",
        ],
        Out::Plain,
    );
    s.run(
        "experiment_altitude_small",
        &[
            "experiment",
            "altitude",
            "--samples",
            "2",
            "--altitudes",
            "1,5.5",
            "--lighting-samples",
            "1",
            "--seed",
            "3",
            "--out",
            "altitude",
        ],
        Out::Plain,
    );
    s.run(
        "experiment_array_small",
        &[
            "experiment",
            "array",
            "--images",
            "1",
            "--seed",
            "1",
            "--out",
            "array",
        ],
        Out::Plain,
    );
    s.finish();
}

/// Case 10: bad input: exit code and the one stderr line.
#[test]
fn errors() {
    let mut s = Session::new();
    s.run(
        "error_marker_size_units",
        &["make", "marker", "--size", "5parsecs", "--out", "m"],
        Out::Plain,
    );
    s.run(
        "error_detect_missing_image",
        &["detect", "missing.png", "--dict", "4x4_50"],
        Out::Plain,
    );
    s.run(
        "error_unknown_dictionary",
        &["make", "marker", "--dict", "9x9_50", "--out", "m"],
        Out::Plain,
    );
    s.run(
        "error_board_even_rows",
        &["make", "board", "--rows", "10", "--out", "b"],
        Out::Plain,
    );
    s.write("full/keep.txt", b"already here\n");
    s.run(
        "error_make_refuses_non_empty_folder",
        &["make", "marker", "--size", "50mm", "--out", "full"],
        Out::Plain,
    );
    s.write("bad.json", br#"{"visual": {"position": [1, 0]}}"#);
    s.run("error_fuse_bad_position", &["fuse", "bad.json"], Out::Plain);
    s.run("error_unknown_subcommand", &["frobnicate"], Out::Plain);
    s.run(
        "error_unknown_flag",
        &["make", "marker", "--sise", "5mm"],
        Out::Plain,
    );
    s.finish();
}

/// `--version` and every command's `--help`: the flags' names, defaults and documentation.
#[test]
fn help_texts() {
    let mut s = Session::new();
    s.run("version", &["--version"], Out::Plain);
    for command in [
        "",
        "make",
        "make marker",
        "make sheet",
        "make artuga",
        "make board",
        "make array",
        "detect",
        "detect-board",
        "fuse",
        "experiment",
        "experiment array",
        "experiment cage",
        "experiment altitude",
        "envelope",
        "track",
        "lidar",
        "lidar detect",
        "calibrate",
        "calibrate-extrinsic",
        "render",
        "camera",
        "camera preset",
        "dict",
        "dict list",
        "dict show",
        "dict generate",
    ] {
        let name = ["help", command]
            .iter()
            .filter(|w| !w.is_empty())
            .map(|w| w.replace([' ', '-'], "_"))
            .collect::<Vec<_>>()
            .join("_");
        let mut args: Vec<&str> = command.split_whitespace().collect();
        args.push("--help");
        s.run(&name, &args, Out::Plain);
    }
    s.finish();
}

/// Cases 3-5 on real photos and scans (other people's data, read in place; hashes only).
#[test]
fn real_data() {
    let mut s = Session::new();
    if s.real.is_none() {
        // Straight to the process's stderr, past the test harness's capture: one loud line.
        writeln!(
            std::io::stderr(),
            "REAL DATA ABSENT: golden real-photo cases did NOT run (set ARTUGA_REALDATA or put ../shared/realdata beside the repo)"
        )
        .unwrap();
        return;
    }
    let detect = |images: &[String], rest: &[&str]| -> Vec<String> {
        let mut args = vec!["detect".to_string()];
        args.extend(images.iter().cloned());
        args.extend(rest.iter().map(|r| r.to_string()));
        args
    };
    let images = [
        s.real("opencv_contrib_aruco/singlemarkersoriginal.jpg"),
        s.real("opencv_contrib_aruco/img_00.jpg"),
    ];
    s.run_real(
        "real_detect_opencv_contrib_aruco",
        &detect(&images, &["--dict", "6x6_250", "--json"]),
        Out::TimedJson,
    );
    let camera = repo("tests/data/ubiquity_camera.yml");
    s.run_real(
        "real_detect_ubiquity_pose",
        &detect(
            &[s.real("ubiquity_fiducials/tag_01_d7_14cm.png")],
            &[
                "--dict", "5x5_1000", "--camera", &camera, "--length", "0.145", "--json",
            ],
        ),
        Out::TimedJson,
    );
    let images = [
        s.real("kerbaljeb_ece499/WIN_20210715_15_36_15_Pro.jpg"),
        s.real("kerbaljeb_ece499/WIN_20210721_10_02_10_Pro.jpg"),
    ];
    s.run_real(
        "real_detect_kerbaljeb",
        &detect(&images, &["--dict", "4x4_1000", "--json"]),
        Out::TimedJson,
    );
    s.run_real(
        "real_detect_aprilgrid",
        &detect(
            &[s.real("aprilgrid_rs/EuRoC.png")],
            &["--dict", "apriltag_36h11", "--json"],
        ),
        Out::TimedJson,
    );
    // OpenCV's printed boards: 7 × 13 (acircles1) and 5 × 5 (acircles4) circles.
    for (make, detect_case, cols, rows, image) in [
        (
            "make_board_7x13_for_acircles",
            "real_detect_board_acircles_7x13",
            "7",
            "13",
            "acircles1.png",
        ),
        (
            "make_board_5x5_for_acircles",
            "real_detect_board_acircles_5x5",
            "5",
            "5",
            "acircles4.png",
        ),
    ] {
        let out = format!("board-{cols}x{rows}");
        s.run(
            make,
            &[
                "make",
                "board",
                "--cols",
                cols,
                "--rows",
                rows,
                "--spacing",
                "20mm",
                "--diameter",
                "10mm",
                "--margin",
                "5mm",
                "--format",
                "svg",
                "--out",
                &out,
            ],
            Out::Plain,
        );
        s.run_real(
            detect_case,
            &[
                "detect-board".to_string(),
                s.real(&format!("cloudcv_acircles/{image}")),
                "--board".to_string(),
                format!("{out}/board.json"),
                "--json".to_string(),
            ],
            Out::TimedJson,
        );
    }
    s.run_real(
        "real_lidar_pjlab",
        &[
            "lidar".to_string(),
            "detect".to_string(),
            s.real("pjlab_lidar/factory_1.pcd"),
            s.real("pjlab_lidar/factory_10.pcd"),
            "--json".to_string(),
        ],
        Out::TimedJson,
    );
    s.finish();
}

//! The README is executed: every fenced `sh` block of `README.md`, in order, runs as a bash
//! script (`set -euo pipefail`) in one temporary folder that holds a fresh copy of the
//! repository's data (`templates/`, `dictionaries/`, `docs/`, `tests/data/`, an empty `out/`),
//! with the built `artuga` first on the `PATH`, as `cargo install --path .` would put it. A
//! command that exits non-zero fails the test, naming the block's line and the command. It
//! then runs the set-up's make and every block a second time in the same folder, as a newcomer
//! trying things again would.
//!
//! Blocks fenced `text` (the set-up: `cargo run --release -- make`, `./scripts/test`,
//! `cargo install`; commands that need data of your own) are not run; the set-up's `make` is
//! run first as
//! `artuga make`, since every later block starts from the default kit in `out/`. The README's
//! pictures must be byte for byte the files those commands write ([`PICTURES`]). A block in
//! another shell language (`bash`, `shell`, `console`, `zsh`) is an error, so that no command
//! is left untested by a spelling.

use std::path::{Path, PathBuf};
use std::process::Command;

const REPO: &str = env!("CARGO_MANIFEST_DIR");

/// The README's pictures (in `docs/`) and the file the set-up's make or a README command
/// writes that each must equal.
const PICTURES: [(&str, &str); 12] = [
    (
        "docs/checkerboard-10x7.png",
        "out/checkerboard-10x7/checkerboard-10x7.png",
    ),
    ("docs/checker-kit-thermal.png", "out/checker-th.png"),
    ("docs/marker-4x4_50-0.png", "out/marker/marker-4x4_50-0.png"),
    (
        "docs/kit-preview-visual.png",
        "out/artuga/preview-visual.png",
    ),
    (
        "docs/kit-preview-thermal.png",
        "out/artuga/preview-thermal.png",
    ),
    ("docs/kit-preview-lidar.png", "out/artuga/preview-lidar.png"),
    ("docs/board-4x11.png", "out/board/board-4x11.png"),
    (
        "docs/aprilgrid-6x6.png",
        "out/aprilgrid-6x6/aprilgrid-6x6.png",
    ),
    ("docs/charuco-5x7.png", "out/charuco-5x7/charuco-5x7.png"),
    ("docs/array-view.png", "out/array-view.png"),
    ("docs/cage-plot.svg", "out/cage/plot.svg"),
    ("docs/flight-plot.svg", "out/flight-plot.svg"),
];

/// A fenced block: the line of its opening fence (1-based), its info string, its body.
struct Block {
    line: usize,
    info: String,
    body: String,
}

fn blocks(readme: &str) -> Result<Vec<Block>, String> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, line) in readme.lines().enumerate() {
        let fence = line.trim_start().strip_prefix("```");
        match (&mut open, fence) {
            (None, Some(info)) => {
                open = Some(Block {
                    line: i + 1,
                    info: info.trim().to_string(),
                    body: String::new(),
                })
            }
            (Some(_), Some(_)) => out.push(open.take().expect("open")),
            (Some(block), None) => {
                block.body.push_str(line);
                block.body.push('\n');
            }
            (None, None) => {}
        }
    }
    if let Some(block) = open {
        return Err(format!("README.md:{}: unclosed ``` block", block.line));
    }
    Ok(out)
}

/// Runs the `sh` blocks of `readme` in `dir` with `bin` first on the PATH; returns how many ran.
fn run_blocks(readme: &str, dir: &Path, bin: &Path) -> Result<usize, String> {
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut ran = 0;
    for block in blocks(readme)? {
        let language = block.info.split_whitespace().next().unwrap_or("");
        match (language, block.info.split_whitespace().nth(1)) {
            ("sh", None) => {}
            ("sh", Some(other)) => {
                return Err(format!(
                    "README.md:{}: ```sh {other}: a block not to run is ```text",
                    block.line
                ));
            }
            ("bash" | "shell" | "console" | "zsh" | "sh-session", _) => {
                return Err(format!(
                    "README.md:{}: a ```{language} block; shell blocks are ```sh (run by this test) or ```text (not run)",
                    block.line
                ));
            }
            _ => continue,
        }
        let script = format!(
            "set -euo pipefail\ntrap 'echo \"README.md block at line {}: exit $? from: $BASH_COMMAND\" >&2' ERR\n{}",
            block.line, block.body
        );
        let out = Command::new("bash")
            .arg("-c")
            .arg(&script)
            .current_dir(dir)
            .env("PATH", &path)
            .output()
            .map_err(|e| format!("bash: {e}"))?;
        if !out.status.success() {
            let tail = |b: &[u8]| {
                let text = String::from_utf8_lossy(b).into_owned();
                let lines: Vec<&str> = text.lines().collect();
                lines[lines.len().saturating_sub(15)..].join("\n")
            };
            return Err(format!(
                "README.md block at line {} failed ({}):\n--- stdout (tail) ---\n{}\n--- stderr (tail) ---\n{}",
                block.line,
                out.status,
                tail(&out.stdout),
                tail(&out.stderr)
            ));
        }
        ran += 1;
    }
    Ok(ran)
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

fn bin_dir() -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_artuga"))
        .parent()
        .expect("the binary's folder")
        .to_path_buf()
}

#[test]
fn every_readme_command_runs_as_written() {
    let readme = std::fs::read_to_string(Path::new(REPO).join("README.md")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for data in ["templates", "dictionaries", "docs", "tests/data"] {
        copy_tree(&Path::new(REPO).join(data), &dir.path().join(data));
    }
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    std::fs::write(dir.path().join("out/.gitkeep"), "").unwrap();
    // The set-up's `cargo run --release -- make`.
    let setup = Command::new(env!("CARGO_BIN_EXE_artuga"))
        .arg("make")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        setup.status.success(),
        "{}",
        String::from_utf8_lossy(&setup.stderr)
    );
    let data_before = data_files(dir.path());
    let started = std::time::Instant::now();
    let ran = run_blocks(&readme, dir.path(), &bin_dir()).unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "README: {ran} sh blocks ran in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    assert!(ran >= 8, "only {ran} sh blocks ran");
    // A newcomer runs it all again in the same folder (#21 item 5): the set-up's make and every
    // block replace what they wrote the first time.
    let again = Command::new(env!("CARGO_BIN_EXE_artuga"))
        .arg("make")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        again.status.success(),
        "the set-up's make, run again: {}",
        String::from_utf8_lossy(&again.stderr)
    );
    run_blocks(&readme, dir.path(), &bin_dir())
        .unwrap_or_else(|e| panic!("the README run a second time in the same folder: {e}"));
    // The README's pictures are what make and the README's commands wrote.
    for (picture, written) in PICTURES {
        let (a, b) = (
            std::fs::read(Path::new(REPO).join(picture)).unwrap(),
            std::fs::read(dir.path().join(written)).unwrap_or_else(|e| panic!("{written}: {e}")),
        );
        assert!(
            a == b,
            "{picture} is not what the README's commands write as {written}: copy it over"
        );
    }
    // Examples write into out/, never beside the data.
    let mut top: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    top.sort();
    assert_eq!(top, ["dictionaries", "docs", "out", "templates", "tests"]);
    // ... and the repository's data is neither added to nor changed.
    let data_after = data_files(dir.path());
    for (path, bytes) in &data_after {
        match data_before.iter().find(|(p, _)| p == path) {
            None => panic!("a README command wrote {} outside out/", path.display()),
            Some((_, before)) => assert!(
                before == bytes,
                "a README command changed {}",
                path.display()
            ),
        }
    }
    assert_eq!(
        data_before.len(),
        data_after.len(),
        "a README command removed data"
    );
}

/// Every file under the folder except `out/`, with its bytes, in path order.
fn data_files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, files: &mut Vec<(PathBuf, Vec<u8>)>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let entry = entry.unwrap();
            let path = entry.path();
            let relative = path.strip_prefix(root).unwrap().to_path_buf();
            if relative == Path::new("out") {
                continue;
            }
            if entry.file_type().unwrap().is_dir() {
                walk(root, &path, files);
            } else {
                files.push((relative, std::fs::read(&path).unwrap()));
            }
        }
    }
    let mut files = Vec::new();
    walk(dir, dir, &mut files);
    files.sort();
    files
}

#[test]
fn a_failing_command_an_unmarked_shell_block_and_a_stray_mark_fail() {
    let dir = tempfile::tempdir().unwrap();
    let run = |readme: &str| run_blocks(readme, dir.path(), &bin_dir());
    assert_eq!(
        run("```sh\ntrue\n```\n```text\nfalse\n```\n```rust\nfalse\n```\n"),
        Ok(1)
    );
    let e = run("```sh\ntrue\nfalse\ntrue\n```\n").unwrap_err();
    assert!(
        e.contains("line 1 failed") && e.contains("from: false"),
        "{e}"
    );
    // A command of a continued line fails the block too.
    let e = run("```sh\nartuga make marker \\\n    --size 5parsecs\n```\n").unwrap_err();
    assert!(e.contains("size"), "{e}");
    assert!(
        run("```bash\ntrue\n```\n")
            .unwrap_err()
            .contains("```bash block")
    );
    assert!(
        run("```sh skip\ntrue\n```\n")
            .unwrap_err()
            .contains("not to run is ```text")
    );
    assert!(run("```sh\ntrue\n").unwrap_err().contains("unclosed"));
}

//! The real binary in temporary folders: outputs, bad input (one line, exit 2, nothing
//! written) and determinism.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn artuga(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn repo(path: &str) -> String {
    format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))
}

/// Asserts a bad-input failure: exit code 2, one stderr line containing `needle`, and no
/// `out` folder created.
fn refused(args: &[&str], needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = artuga(dir.path(), args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "{args:?}: one line expected, got {stderr}"
    );
    assert!(
        stderr.contains(needle),
        "{args:?}: '{needle}' not in {stderr}"
    );
    let leftovers: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(leftovers.is_empty(), "{args:?} wrote {leftovers:?}");
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names = Vec::new();
    for entry in walk(dir) {
        names.push(entry.strip_prefix(dir).unwrap().display().to_string());
    }
    names.sort();
    names
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(walk(&path));
        } else {
            out.push(path);
        }
    }
    out
}

#[test]
fn make_marker_writes_the_print_files_and_a_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let out = artuga(
        dir.path(),
        &[
            "make", "marker", "--dict", "4x4_50", "--id", "7", "--size", "50mm", "--out", "m",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        files_in(&dir.path().join("m")),
        vec![
            "manifest.json",
            "marker-4x4_50-7.pdf",
            "marker-4x4_50-7.png",
            "marker-4x4_50-7.svg"
        ]
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("m/manifest.json")).unwrap())
            .unwrap();
    let files = manifest["files"].as_array().unwrap();
    assert_eq!(files.len(), 3);
    for f in files {
        assert_eq!(f["role"], "print");
        assert!(["svg", "pdf", "png"].contains(&f["format"].as_str().unwrap()));
    }
    let p = &manifest["designs"][0]["parameters"];
    assert_eq!(p["dictionary"], "4x4_50");
    assert_eq!(p["id"], 7);
    assert_eq!(p["side_mm"], 50.0);
}

#[test]
fn plain_make_writes_the_default_kit_into_out() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("out")).unwrap();
    std::fs::write(dir.path().join("out/.gitkeep"), "").unwrap();
    let out = artuga(dir.path(), &["make"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let files = files_in(&dir.path().join("out"));
    for expected in [
        "marker/marker-4x4_50-0.svg",
        "marker/marker-4x4_50-0.pdf",
        "marker/marker-4x4_50-0.png",
        "artuga/cork.dxf",
        "artuga/aluminium.dxf",
        "artuga/tape.svg",
        "artuga/assembly.stl",
        "artuga/bom.json",
        "board/board-4x11.pdf",
        "board/board.json",
        "board/cork.dxf",
        "manifest.json",
    ] {
        assert!(files.contains(&expected.to_string()), "{files:?}");
    }
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out/manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["designs"][0]["parameters"]["side_mm"], 220.0);
    assert_eq!(manifest["designs"][0]["folder"], "marker");
    assert_eq!(manifest["designs"][1]["kind"], "artuga");
    assert_eq!(manifest["designs"][1]["folder"], "artuga");
    assert_eq!(manifest["designs"][2]["kind"], "board");
    assert_eq!(manifest["designs"][2]["parameters"]["cols"], 4);
    assert_eq!(manifest["designs"][2]["parameters"]["rows"], 11);
    assert!(
        manifest["files"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["path"] == "artuga/cork.dxf")
    );
    // A second run replaces the files the first wrote (its manifest lists them) and keeps
    // a file of someone else's beside them.
    std::fs::write(dir.path().join("out/notes.txt"), "mine").unwrap();
    let again = artuga(dir.path(), &["make"]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert_eq!(files_in(&dir.path().join("out")).len(), files.len() + 1);
    // Without the manifest the folder is not known to be artuga's: refused, naming --force,
    // nothing written; --force writes.
    std::fs::remove_file(dir.path().join("out/manifest.json")).unwrap();
    let refused = artuga(dir.path(), &["make"]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--force"));
    assert!(!dir.path().join("out/manifest.json").exists());
    assert!(artuga(dir.path(), &["make", "--force"]).status.success());
    assert_eq!(
        std::fs::read_to_string(dir.path().join("out/notes.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn the_same_inputs_give_byte_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    for folder in ["a", "b"] {
        let out = artuga(
            dir.path(),
            &[
                "make",
                "marker",
                "--dict",
                "apriltag_36h11",
                "--id",
                "586",
                "--size",
                "80mm",
                "--out",
                folder,
            ],
        );
        assert!(out.status.success());
        let sheet = artuga(
            dir.path(),
            &[
                "make",
                "sheet",
                "--ids",
                "0-30",
                "--format",
                "pdf,svg,png",
                "--out",
                &format!("s{folder}"),
            ],
        );
        assert!(
            sheet.status.success(),
            "{}",
            String::from_utf8_lossy(&sheet.stderr)
        );
    }
    for (a, b) in [("a", "b"), ("sa", "sb")] {
        let names = files_in(&dir.path().join(a));
        assert_eq!(names, files_in(&dir.path().join(b)));
        for name in names {
            let x = std::fs::read(dir.path().join(a).join(&name)).unwrap();
            let y = std::fs::read(dir.path().join(b).join(&name)).unwrap();
            assert!(x == y, "{name} differs between runs");
        }
    }
}

#[test]
fn templates_give_the_same_design_as_flags_and_flags_override_them() {
    let dir = tempfile::tempdir().unwrap();
    let template = repo("templates/artuga-220.toml");
    assert!(
        artuga(dir.path(), &["make", "--config", &template, "--out", "t"])
            .status
            .success()
    );
    assert!(
        artuga(
            dir.path(),
            &[
                "make", "marker", "--dict", "4x4_50", "--id", "0", "--size", "220mm", "--page",
                "auto", "--out", "f"
            ]
        )
        .status
        .success()
    );
    for name in [
        "marker-4x4_50-0.svg",
        "marker-4x4_50-0.pdf",
        "marker-4x4_50-0.png",
    ] {
        assert_eq!(
            std::fs::read(dir.path().join("t").join(name)).unwrap(),
            std::fs::read(dir.path().join("f").join(name)).unwrap(),
            "{name}"
        );
    }
    let over = artuga(
        dir.path(),
        &[
            "make", "marker", "--config", &template, "--id", "3", "--out", "o",
        ],
    );
    assert!(
        over.status.success(),
        "{}",
        String::from_utf8_lossy(&over.stderr)
    );
    assert!(dir.path().join("o/marker-4x4_50-3.svg").is_file());
    let sheet = artuga(
        dir.path(),
        &[
            "make",
            "--config",
            &repo("templates/sheet-a4-50mm.toml"),
            "--out",
            "s",
        ],
    );
    assert!(
        sheet.status.success(),
        "{}",
        String::from_utf8_lossy(&sheet.stderr)
    );
    assert!(dir.path().join("s/sheet-4x4_50.pdf").is_file());
}

#[test]
fn an_unknown_dictionary_is_refused() {
    refused(
        &["make", "marker", "--dict", "4x4_51", "--out", "o"],
        "dict: unknown dictionary '4x4_51'",
    );
}

#[test]
fn an_id_beyond_the_dictionary_is_refused() {
    refused(
        &[
            "make", "marker", "--dict", "4x4_50", "--id", "50", "--out", "o",
        ],
        "id: 50 is not in dictionary 4x4_50; allowed 0..=49",
    );
    refused(&["dict", "show", "4x4_50", "50"], "id:");
}

#[test]
fn bad_sizes_are_refused() {
    refused(&["make", "marker", "--size", "0mm", "--out", "o"], "size:");
    refused(&["make", "marker", "--size", "-3cm", "--out", "o"], "size:");
    refused(&["make", "marker", "--size", "abc", "--out", "o"], "size:");
    refused(
        &["make", "marker", "--size", "220", "--out", "o"],
        "size: '220' has no known unit",
    );
    refused(
        &["make", "marker", "--size", "twomm", "--out", "o"],
        "size:",
    );
}

#[test]
fn a_page_too_small_for_the_design_is_refused() {
    refused(
        &[
            "make", "marker", "--size", "220mm", "--page", "A4", "--out", "o",
        ],
        "page: A4 (210 x 297 mm) is too small",
    );
    refused(
        &[
            "make", "marker", "--size", "50mm", "--page", "B7", "--out", "o",
        ],
        "page: 'B7' is not a page",
    );
}

#[test]
fn an_unknown_format_is_refused() {
    refused(
        &["make", "marker", "--format", "svg,tiff", "--out", "o"],
        "format: 'tiff'",
    );
}

#[test]
fn a_folder_that_holds_files_is_kept_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("o")).unwrap();
    std::fs::write(dir.path().join("o/keep.txt"), "mine").unwrap();
    let out = artuga(
        dir.path(),
        &["make", "marker", "--size", "50mm", "--out", "o"],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("out: o already holds files"));
    assert_eq!(files_in(&dir.path().join("o")), vec!["keep.txt"]);
    let forced = artuga(
        dir.path(),
        &["make", "marker", "--size", "50mm", "--out", "o", "--force"],
    );
    assert!(forced.status.success());
    assert_eq!(
        std::fs::read_to_string(dir.path().join("o/keep.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn a_malformed_dictionary_file_is_refused_with_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.txt");
    std::fs::write(&path, "# bits: 3\n101010101\n10101z101\n").unwrap();
    let out = artuga(
        dir.path(),
        &[
            "make",
            "marker",
            "--dict",
            path.to_str().unwrap(),
            "--out",
            "o",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr.contains("line 3, column 6"), "{stderr}");
    assert!(!dir.path().join("o").exists());
    let yaml = dir.path().join("cv.yml");
    std::fs::write(
        &yaml,
        "%YAML:1.0\nnmarkers: 2\nmarkersize: 2\nmarker_0: \"1000\"\nmarker_1: \"11\"\n",
    )
    .unwrap();
    let out = artuga(dir.path(), &["dict", "show", yaml.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr.contains("line 5, column 12"), "{stderr}");
}

#[test]
fn a_malformed_config_is_refused_with_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.toml"),
        "design = \"marker\"\nid = 3\nsize = 220mm\n",
    )
    .unwrap();
    let out = artuga(dir.path(), &["make", "--config", "bad.toml", "--out", "o"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("bad.toml: line 3, column"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    std::fs::write(
        dir.path().join("typo.toml"),
        "design = \"marker\"\nquietzone = 2\n",
    )
    .unwrap();
    let out = artuga(dir.path(), &["make", "--config", "typo.toml", "--out", "o"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("line 2, column 1") && stderr.contains("quietzone"),
        "{stderr}"
    );
    assert!(!dir.path().join("o").exists());
}

#[test]
fn dict_generate_writes_a_loadable_dictionary_and_reports_its_distance() {
    let dir = tempfile::tempdir().unwrap();
    let out = artuga(
        dir.path(),
        &[
            "dict",
            "generate",
            "--bits",
            "5",
            "--count",
            "100",
            "--seed",
            "1",
            "--out",
            "my5x5.txt",
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("my5x5.txt")).unwrap();
    let d = artuga::model::dictionary::format::parse_text("my5x5.txt", &text).unwrap();
    assert_eq!((d.bits(), d.len()), (5, 100));
    assert!(
        stdout.contains(&format!("minimum distance {}", d.min_distance())),
        "{stdout}"
    );
    // The generated file works as a --dict for make.
    assert!(
        artuga(
            dir.path(),
            &[
                "make",
                "marker",
                "--dict",
                "my5x5.txt",
                "--id",
                "99",
                "--size",
                "40mm",
                "--out",
                "g"
            ]
        )
        .status
        .success()
    );
    assert!(dir.path().join("g/marker-my5x5-99.svg").is_file());
    // It is not overwritten without --force.
    let again = artuga(
        dir.path(),
        &[
            "dict",
            "generate",
            "--bits",
            "5",
            "--count",
            "10",
            "--out",
            "my5x5.txt",
        ],
    );
    assert_eq!(again.status.code(), Some(2));
}

#[test]
fn dict_list_shows_every_dictionary() {
    let dir = tempfile::tempdir().unwrap();
    let out = artuga(dir.path(), &["dict", "list"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    for name in artuga::model::dictionary::BUILTIN_NAMES {
        assert!(
            stdout
                .lines()
                .any(|l| l.split_whitespace().next() == Some(name)),
            "{name}"
        );
    }
    let show = artuga(dir.path(), &["dict", "show", "4x4_50", "0"]);
    let text = String::from_utf8_lossy(&show.stdout);
    assert!(
        text.contains("1 0 1 1\n0 1 0 1\n0 0 1 1\n0 0 1 0"),
        "{text}"
    );
}

#[test]
fn clap_errors_are_one_line_with_exit_code_2() {
    refused(&["make", "marker", "--id", "seven", "--out", "o"], "--id");
    refused(&["make", "marker", "--colour", "red"], "--colour");
}

#[test]
fn make_board_writes_print_kit_and_board_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = artuga(dir.path(), &["make", "board", "--out", "b"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let files = files_in(&dir.path().join("b"));
    for expected in [
        "board-4x11.svg",
        "board-4x11.pdf",
        "board-4x11.png",
        "board.json",
        "board.yaml",
        "cork.dxf",
        "aluminium-sheet1.dxf",
        "cork.stl",
        "assembly.stl",
        "bom.json",
        "manifest.json",
    ] {
        assert!(files.contains(&expected.to_string()), "{files:?}");
    }
    let board: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("b/board.json")).unwrap()).unwrap();
    assert_eq!(board["object_points_m"].as_array().unwrap().len(), 44);
    // Row 1, column 0: (spacing, spacing, 0).
    assert_eq!(
        board["object_points_m"][4],
        serde_json::json!([0.03, 0.03, 0.0])
    );
}

#[test]
fn bad_boards_are_refused() {
    refused(
        &["make", "board", "--rows", "10", "--out", "b"],
        "rows: 10 is even",
    );
    refused(&["make", "board", "--cols", "1", "--out", "b"], "cols:");
    refused(
        &["make", "board", "--spacing", "60mm", "--out", "b"],
        "design rule bed-size",
    );
    refused(
        &[
            "make",
            "board",
            "--diameter",
            "40mm",
            "--spacing",
            "30mm",
            "--out",
            "b",
        ],
        "diameter:",
    );
    refused(
        &["detect-board", "x.png", "--board", "missing.json"],
        "missing.json",
    );
}

#[test]
fn calibration_refuses_too_few_views_and_mixed_sizes() {
    let dir = tempfile::tempdir().unwrap();
    assert!(
        artuga(
            dir.path(),
            &["make", "board", "--out", "b", "--format", "png"]
        )
        .status
        .success()
    );
    // The board's own 1:1 PNG is a fronto-parallel view: found, but one view is not enough.
    let png = "b/board-4x11.png";
    let found = artuga(
        dir.path(),
        &["detect-board", png, "--board", "b/board.json", "--json"],
    );
    assert!(
        found.status.success(),
        "{}",
        String::from_utf8_lossy(&found.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&found.stdout).unwrap();
    assert_eq!(report[0]["found"], true);
    assert_eq!(report[0]["centres"].as_array().unwrap().len(), 44);
    let out = artuga(
        dir.path(),
        &[
            "calibrate",
            png,
            png,
            "--board",
            "b/board.json",
            "--out",
            "cam.yaml",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("at least 3"), "{stderr}");
    assert!(!dir.path().join("cam.yaml").exists());
    // Images of different sizes are one camera at two resolutions: refused.
    let small = artuga::model::image::Gray8::filled(64, 48, 200).to_png();
    std::fs::write(dir.path().join("small.png"), small).unwrap();
    let out = artuga(
        dir.path(),
        &[
            "calibrate",
            png,
            "small.png",
            png,
            "--board",
            "b/board.json",
            "--out",
            "cam.yaml",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("first image is"));
    assert!(!dir.path().join("cam.yaml").exists());
    // No board in any image.
    let out = artuga(
        dir.path(),
        &["detect-board", "small.png", "--board", "b/board.json"],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("found in none"));
}

#[test]
fn the_board_template_gives_the_default_board() {
    let dir = tempfile::tempdir().unwrap();
    let template = repo("templates/board-4x11.toml");
    assert!(
        artuga(dir.path(), &["make", "--config", &template, "--out", "t"])
            .status
            .success()
    );
    assert!(
        artuga(dir.path(), &["make", "board", "--out", "f"])
            .status
            .success()
    );
    for name in ["board.json", "cork.dxf", "board-4x11.pdf", "bom.json"] {
        assert_eq!(
            std::fs::read(dir.path().join("t").join(name)).unwrap(),
            std::fs::read(dir.path().join("f").join(name)).unwrap(),
            "{name}"
        );
    }
    // A flag overrides the template.
    let out = artuga(
        dir.path(),
        &[
            "make", "board", "--config", &template, "--rows", "9", "--out", "g",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.path().join("g/board-4x9.pdf").exists());
}

/// Writes `text` as a template in a fresh folder and runs `make --config` on it there.
fn refused_array(text: &str, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.toml"), text).unwrap();
    let out = artuga(dir.path(), &["make", "--config", "a.toml", "--out", "o"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains(needle), "'{needle}' not in {stderr}");
    assert!(!dir.path().join("o").exists(), "files written");
}

#[test]
fn bad_arrays_are_refused_naming_the_marker() {
    let head = "design = \"array\"\n";
    refused_array(
        &format!("{head}[[marker]]\nid = 1\nsize = \"90mm\"\ntilt = 90\n"),
        "marker[0] (id 1).tilt",
    );
    refused_array(
        &format!(
            "{head}[[marker]]\nid = 1\nsize = \"90mm\"\nposition = [0, 0, 100]\n[[marker]]\nid = 1\nsize = \"50mm\"\nposition = [100, 0, 100]\n"
        ),
        "marker[1] (id 1).id",
    );
    refused_array(
        &format!("{head}[[marker]]\nid = 1\nsize = \"90mm\"\nposition = [400, 0, 50]\n"),
        "outside the 500 x 500 x 126 mm envelope",
    );
    refused_array(
        &format!(
            "{head}[[marker]]\nid = 1\nsize = \"90mm\"\ntilt = 60\nposition = [200, 0, 60]\n[[marker]]\nid = 2\nsize = \"90mm\"\ntilt = 60\nposition = [200, 10, 60]\n"
        ),
        "overlaps",
    );
    refused_array(&format!("{head}dict = \"5x5_9\"\n"), "unknown dictionary");
    // Seen only head-on (within 1°), the tilted markers of the default array face no viewpoint
    // of the 10° grid closely enough.
    refused_array(&format!("{head}max-entrance = 1\n"), "never-visible");
}

#[test]
fn make_array_writes_the_pose_table_and_track_needs_a_camera() {
    let dir = tempfile::tempdir().unwrap();
    let out = artuga(
        dir.path(),
        &["make", "array", "--out", "a", "--format", "stl"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let files = files_in(&dir.path().join("a"));
    for f in [
        "array.json",
        "array.csv",
        "array.yaml",
        "markermap.yml",
        "opencv_board.json",
        "body.stl",
        "assembly.stl",
        "visibility.svg",
        "visibility.json",
    ] {
        assert!(files.contains(&f.to_string()), "{f}: {files:?}");
    }
    let png = artuga::model::image::Gray8::filled(64, 48, 200).to_png();
    std::fs::write(dir.path().join("x.png"), png).unwrap();
    let out = artuga(
        dir.path(),
        &[
            "track",
            "x.png",
            "--array",
            "a/array.json",
            "--camera",
            "missing.yaml",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.yaml"));
    let out = artuga(
        dir.path(),
        &[
            "track",
            "x.png",
            "--array",
            "a/array.json",
            "--camera",
            "c.yaml",
            "--method",
            "median",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("method"));
}

#[test]
fn the_array_template_gives_the_default_array() {
    let dir = tempfile::tempdir().unwrap();
    let template = repo("templates/array-paper.toml");
    assert!(
        artuga(
            dir.path(),
            &[
                "make", "array", "--config", &template, "--out", "t", "--format", "stl"
            ]
        )
        .status
        .success()
    );
    assert!(
        artuga(
            dir.path(),
            &["make", "array", "--out", "f", "--format", "stl"]
        )
        .status
        .success()
    );
    for name in ["array.json", "markermap.yml", "body.stl"] {
        assert_eq!(
            std::fs::read(dir.path().join("t").join(name)).unwrap(),
            std::fs::read(dir.path().join("f").join(name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn fuse_weights_the_sensors_per_axis_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("in.json"),
        r#"[{"visual": {"position": [1, 0, 1]}, "thermal": {"position": [0, 1, 0]}, "lidar": {"position": [0, 0, 2]}},
            {"visual": {"position": null}, "thermal": {"position": null}, "lidar": {"position": [0.5, 0.5, 3],
             "ref_from_sensor": [[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}}]"#,
    )
    .unwrap();
    let out = artuga(dir.path(), &["fuse", "in.json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The paper's weights: x = w_V,xy, y = w_T,xy, z = w_V,z + 2 w_L,z.
    assert!((v[0]["position"][0].as_f64().unwrap() - 0.6053).abs() < 1e-9);
    assert!((v[0]["position"][1].as_f64().unwrap() - 0.3596).abs() < 1e-9);
    assert!((v[0]["position"][2].as_f64().unwrap() - (0.2518 + 2.0 * 0.578)).abs() < 1e-9);
    // The LiDAR alone, through its extrinsic.
    assert!((v[1]["position"][0].as_f64().unwrap() - 0.6).abs() < 1e-12);
    assert_eq!(v[1]["contributed"], serde_json::json!(["lidar"]));
    std::fs::write(
        dir.path().join("bad.json"),
        r#"{"visual": {"position": [1, 0]}}"#,
    )
    .unwrap();
    let out = artuga(dir.path(), &["fuse", "bad.json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("visual.position"));
}

fn json_of(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn render_renders_every_design_kind_through_a_preset_camera_file_and_the_detectors_read_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(artuga(d, &["make"]).status.success());
    for preset in ["visual", "thermal"] {
        let out = artuga(
            d,
            &[
                "camera",
                "preset",
                preset,
                "--out",
                &format!("{preset}.yaml"),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let render = |args: &[&str]| {
        let mut all = vec!["render", "--design", "out/manifest.json"];
        all.extend_from_slice(args);
        let out = artuga(d, &all);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    // The board, printed (visual) and as built (thermal): detect-board finds every circle
    // where the truth puts it.
    for (modality, camera) in [("visual", "visual.yaml"), ("thermal", "thermal.yaml")] {
        let png = format!("board-{modality}.png");
        render(&[
            modality,
            "--kind",
            "board",
            "--camera",
            camera,
            "--distance",
            "1",
            "--tilt",
            "25",
            "--yaw",
            "-15",
            "--out",
            &png,
        ]);
        let found = json_of(&artuga(
            d,
            &[
                "detect-board",
                &png,
                "--board",
                "out/board/board.json",
                "--json",
            ],
        ));
        let truth: serde_json::Value = serde_json::from_slice(
            &std::fs::read(d.join(format!("board-{modality}.truth.json"))).unwrap(),
        )
        .unwrap();
        let (centres, true_centres) = (
            found[0]["centres"].as_array().unwrap(),
            truth["centres_px"].as_array().unwrap(),
        );
        assert_eq!(centres.len(), 44, "{modality}");
        for (c, t) in centres.iter().zip(true_centres) {
            let e = (c[0].as_f64().unwrap() - t[0].as_f64().unwrap())
                .hypot(c[1].as_f64().unwrap() - t[1].as_f64().unwrap());
            assert!(e < 0.5, "{modality}: {c} vs {t}");
        }
    }
    // The array: track puts the camera where the truth's M_{c,g} does.
    render(&[
        "--kind",
        "array",
        "--camera",
        "visual.yaml",
        "--distance",
        "1.2",
        "--tilt",
        "35",
        "--yaw",
        "10",
        "--out",
        "array.png",
    ]);
    let tracked = json_of(&artuga(
        d,
        &[
            "track",
            "array.png",
            "--array",
            "out/array/array.json",
            "--camera",
            "visual.yaml",
            "--json",
        ],
    ));
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("array.truth.json")).unwrap()).unwrap();
    let m = |r: usize, c: usize| truth["camera_from_array"][r][c].as_f64().unwrap();
    // The camera in g: −Rᵀ t.
    let position: Vec<f64> = (0..3)
        .map(|c| -(0..3).map(|r| m(r, c) * m(r, 3)).sum::<f64>())
        .collect();
    for (axis, p) in position.iter().enumerate() {
        let got = tracked[0]["camera_position"][axis].as_f64().unwrap();
        assert!((got - p).abs() < 0.005, "axis {axis}: {got} vs {p}");
    }
    assert!((position.iter().map(|p| p * p).sum::<f64>().sqrt() - 1.2).abs() < 1e-9);
    // The marker and the kit, as before: detect reads the id.
    render(&[
        "--kind",
        "artuga",
        "thermal",
        "--distance",
        "2",
        "--out",
        "kit.png",
    ]);
    let found = json_of(&artuga(
        d,
        &["detect", "kit.png", "--dict", "4x4_50", "--json"],
    ));
    assert_eq!(found[0]["detections"][0]["id"], 0);
    // What does not apply is refused, naming the field and what is allowed.
    for (args, needle) in [
        (vec!["thermal", "--kind", "array"], "it is not heated"),
        (
            vec!["lidar", "--kit", "--tilt", "100", "--out", "x.pcd"],
            "below the design's face",
        ),
        (
            vec!["lidar", "--kit", "--camera", "c.yaml", "--out", "x.pcd"],
            "camera: does not apply to render lidar",
        ),
        (
            vec!["thermal", "--kit", "--clutter", "5"],
            "clutter: does not apply to render thermal",
        ),
        (
            vec!["--kind", "board", "--out", "x.pcd"],
            "out: 'x.pcd': render visual writes a PNG",
        ),
        (
            vec!["--encoding", "ascii"],
            "encoding: does not apply to render visual",
        ),
        (
            vec!["--kind", "plate"],
            "allowed: marker, artuga, board, array",
        ),
    ] {
        let mut all = vec!["render", "--distance", "1"];
        if !args.contains(&"--out") {
            all.extend(["--out", "x.png"]);
        }
        all.extend(args);
        let out = artuga(d, &all);
        assert_eq!(out.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{needle}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(!d.join("x.png").exists() && !d.join("x.pcd").exists());
    }
    assert!(
        artuga(d, &["make", "marker", "--size", "50mm", "--out", "m"])
            .status
            .success()
    );
    let marker_only = artuga(
        d,
        &[
            "render",
            "--design",
            "m/manifest.json",
            "--kind",
            "board",
            "--distance",
            "1",
            "--out",
            "y.png",
        ],
    );
    assert_eq!(marker_only.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&marker_only.stderr)
            .contains("holds no board design; it holds: marker")
    );
    assert!(
        artuga(d, &["make", "sheet", "--ids", "0-3", "--out", "sh"])
            .status
            .success()
    );
    let sheet = artuga(
        d,
        &[
            "render",
            "--design",
            "sh/manifest.json",
            "--distance",
            "1",
            "--out",
            "s.png",
        ],
    );
    assert_eq!(sheet.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&sheet.stderr);
    assert!(
        stderr.contains("is a sheet") && stderr.contains("render --dict 4x4_50 --id N --size 50mm"),
        "{stderr}"
    );
    assert_eq!(stderr.trim_end().lines().count(), 1);
    let bad = artuga(d, &["camera", "preset", "infrared", "--out", "c.yaml"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("allowed: visual, thermal"));
}

#[test]
fn every_design_makes_with_its_defaults_also_beside_the_default_kit_and_again() {
    // The defaults of every design fit together (e.g. the page holds the default size), each
    // default folder differs from the kit's, and a rerun replaces its own files.
    let dir = tempfile::tempdir().unwrap();
    assert!(artuga(dir.path(), &["make"]).status.success());
    for design in ["marker", "sheet", "artuga", "board", "array"] {
        for run in ["first", "again"] {
            let out = artuga(dir.path(), &["make", design]);
            assert!(
                out.status.success(),
                "make {design} ({run}): {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
    let mut folders: Vec<String> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    folders.sort();
    assert_eq!(
        folders,
        [
            "array",
            "array-4x4_50",
            "artuga",
            "artuga-4x4_50-0",
            "board",
            "board-4x11",
            "manifest.json",
            "marker",
            "marker-4x4_50-0",
            "sheet-4x4_50"
        ]
    );
}

/// #21 item 5 for experiments and calibrate: running the same command again into its own
/// output replaces what the earlier run wrote; a file artuga did not write stops it, naming
/// --force.
#[test]
fn experiments_and_calibrate_run_again_into_their_own_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cage = ["experiment", "cage", "--samples", "2", "--out", "cage"];
    assert!(artuga(d, &cage).status.success());
    let again = artuga(d, &cage);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert_eq!(
        files_in(&d.join("cage")),
        ["manifest.json", "plot.svg", "results.json", "results.md"]
    );
    // Another experiment's folder, or one with a file of someone else's, is not written into.
    let other = artuga(
        d,
        &["experiment", "array", "--images", "1", "--out", "cage"],
    );
    assert_eq!(other.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&other.stderr).contains("--force"));
    std::fs::create_dir(d.join("notes")).unwrap();
    std::fs::write(d.join("notes/results.md"), "my notes").unwrap();
    let foreign = artuga(
        d,
        &["experiment", "cage", "--samples", "2", "--out", "notes"],
    );
    assert_eq!(foreign.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&foreign.stderr).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(d.join("notes/results.md")).unwrap(),
        "my notes"
    );
    // dict generate: the same command again rewrites its file; another seed would change
    // the codes of markers printed from it, and is refused.
    let generate = |seed: &str| {
        artuga(
            d,
            &[
                "dict", "generate", "--bits", "4", "--count", "8", "--seed", seed, "--out",
                "my.txt",
            ],
        )
    };
    assert!(generate("1").status.success());
    let first = std::fs::read(d.join("my.txt")).unwrap();
    assert!(generate("1").status.success());
    let other = generate("2");
    assert_eq!(other.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&other.stderr).contains("not this command's dictionary"));
    assert_eq!(std::fs::read(d.join("my.txt")).unwrap(), first);
    // calibrate: the same --out again replaces its four files; a camera file of one's own at
    // --out is kept.
    assert!(artuga(d, &["make", "board", "--out", "b"]).status.success());
    let mut shots = Vec::new();
    for (k, pose) in [
        ["--tilt", "25"],
        ["--tilt", "-25"],
        ["--yaw", "25"],
        ["--yaw", "-25"],
    ]
    .iter()
    .enumerate()
    {
        let shot = format!("v{k}.png");
        let mut args = vec![
            "render",
            "--design",
            "b/manifest.json",
            "--distance",
            "1",
            "--out",
            &shot,
        ];
        args.extend(pose);
        assert!(artuga(d, &args).status.success());
        shots.push(shot);
    }
    let calibrate = |out: &str| {
        let mut args = vec!["calibrate", "--board", "b/board.json", "--out", out];
        args.extend(shots.iter().map(String::as_str));
        artuga(d, &args)
    };
    assert!(calibrate("cam.yaml").status.success());
    let again = calibrate("cam.yaml");
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    std::fs::write(d.join("own.yaml"), "mine").unwrap();
    let own = calibrate("own.yaml");
    assert_eq!(own.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&own.stderr);
    assert!(
        stderr.contains("out: own.yaml exists and is not an earlier calibrate's")
            && stderr.contains("--force"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(d.join("own.yaml")).unwrap(), "mine");
}

/// #21 item 3: the default page holds any marker: `auto` is the smallest A-size that holds
/// it, and beyond A0 a page as large as it needs (a 1 m marker failed with its defaults).
#[test]
fn a_marker_larger_than_a0_makes_with_the_default_page() {
    let dir = tempfile::tempdir().unwrap();
    let out = artuga(
        dir.path(),
        &[
            "make", "marker", "--size", "1m", "--format", "pdf", "--out", "m",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let sheet = artuga(
        dir.path(),
        &[
            "make", "sheet", "--size", "300mm", "--ids", "0-1", "--page", "auto", "--out", "s",
        ],
    );
    assert!(
        sheet.status.success(),
        "{}",
        String::from_utf8_lossy(&sheet.stderr)
    );
}

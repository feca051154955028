//! Hostile input (#16): a dictionary's name never makes a path that leaves `--out`, and the
//! temporaries are random names created exclusively (nothing planted at a predictable name is
//! followed) that never outlive the run.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Every file under `dir`, relative to it.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() && !path.is_symlink() {
                stack.push(path);
            } else {
                out.push(path.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// A copy of the built-in 4x4_50 dictionary file under another `# name:`.
fn renamed_dictionary(dir: &Path, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("dictionaries/4x4_50.txt"),
    )
    .unwrap();
    let text = text.replacen("# name: 4x4_50", &format!("# name: {name}"), 1);
    let path = dir.join("evil.txt");
    std::fs::write(&path, text).unwrap();
    path
}

fn make(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_artuga"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_dictionary_name_with_a_path_writes_inside_out() {
    for name in ["../../../../escaped", "/tmp/escaped-abs", "a/../../b"] {
        let root = tempfile::tempdir().unwrap();
        // Deep enough that "../../../.." stays inside the temporary root.
        let work = root.path().join("a/b/c/d");
        std::fs::create_dir_all(&work).unwrap();
        renamed_dictionary(&work, name);
        for kind in [
            &[
                "make", "marker", "--dict", "evil.txt", "--id", "1", "--out", "O",
            ][..],
            &[
                "make", "sheet", "--dict", "evil.txt", "--ids", "0-3", "--out", "S",
            ][..],
        ] {
            let out = make(&work, kind);
            assert!(
                out.status.success(),
                "{name}: {kind:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let all = files(root.path());
        let outside: Vec<_> = all
            .iter()
            .filter(|p| {
                !p.starts_with("a/b/c/d/O")
                    && !p.starts_with("a/b/c/d/S")
                    && *p != Path::new("a/b/c/d/evil.txt")
            })
            .collect();
        assert!(
            outside.is_empty(),
            "{name}: written outside --out: {outside:?}"
        );
        assert!(!Path::new("/tmp/escaped-abs-1.svg").exists());
        let inside = files(&work.join("O"));
        assert!(
            inside
                .iter()
                .any(|p| p.extension().is_some_and(|e| e == "svg")),
            "{name}: {inside:?}"
        );
    }
}

#[test]
fn a_symlink_at_the_old_temporary_name_is_not_followed_and_no_temporary_is_left() {
    let root = tempfile::tempdir().unwrap();
    let victim = root.path().join("victim.txt");
    std::fs::write(&victim, "keep me").unwrap();
    let out_dir = root.path().join("O");
    // A first run, to learn the file names.
    let first = make(
        root.path(),
        &[
            "make", "marker", "--dict", "4x4_50", "--id", "3", "--out", "O",
        ],
    );
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let names = files(&out_dir);
    // Plant a symlink at every name the old code used for its temporaries.
    for name in &names {
        let file = name.file_name().unwrap().to_string_lossy();
        let planted = out_dir
            .join(name.parent().unwrap())
            .join(format!(".{file}.artuga-partial"));
        std::os::unix::fs::symlink(&victim, planted).unwrap();
    }
    let again = make(
        root.path(),
        &[
            "make", "marker", "--dict", "4x4_50", "--id", "3", "--out", "O", "--force",
        ],
    );
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
    // Only the planted links carry the old temporary suffix: nothing of this run is left.
    let left: Vec<_> = files(&out_dir)
        .into_iter()
        .filter(|p| p.to_string_lossy().contains("artuga-partial"))
        .filter(|p| !out_dir.join(p).is_symlink())
        .collect();
    assert!(left.is_empty(), "temporaries left: {left:?}");
    assert_eq!(
        files(&out_dir)
            .into_iter()
            .filter(|p| !out_dir.join(p).is_symlink())
            .collect::<Vec<_>>(),
        names
    );
}

/// Runs `artuga args…` in `dir` and returns (exit code, stderr).
fn refused(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let out = make(dir, args);
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn counts_that_would_become_huge_allocations_are_refused_in_one_line() {
    let root = tempfile::tempdir().unwrap();
    let image = root.path().join("blank.png");
    std::fs::write(
        &image,
        artuga::model::image::Gray8::filled(64, 64, 200).to_png(),
    )
    .unwrap();
    let yaml = root.path().join("huge.yml");
    std::fs::write(
        &yaml,
        "%YAML:1.0\nnmarkers: 18446744073709551615\nmarkersize: 4\nmaxCorrectionBits: 0\nmarker_0: \"1000100010001000\"\n",
    )
    .unwrap();
    for (args, field) in [
        (
            vec![
                "detect",
                "blank.png",
                "--dict",
                "4x4_50",
                "--border",
                "100000",
            ],
            "--border",
        ),
        (
            vec!["detect", "blank.png", "--dict", "huge.yml"],
            "nmarkers",
        ),
        // Was a panic in the polygon clipper (1e300) and 24 GB of tape strips (1e12).
        (
            vec!["make", "artuga", "--size", "1e300mm", "--out", "K1"],
            "size",
        ),
        (
            vec!["make", "artuga", "--size", "1e12mm", "--out", "K2"],
            "size",
        ),
        (
            vec![
                "make",
                "marker",
                "--size",
                "1e308mm",
                "--quiet-zone",
                "16",
                "--page",
                "fit",
                "--format",
                "svg",
                "--out",
                "M",
            ],
            "size",
        ),
    ] {
        let (code, stderr) = refused(root.path(), &args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(field), "{args:?}: {stderr}");
    }
    for refused_out in ["K1", "K2", "M"] {
        assert!(
            !root.path().join(refused_out).exists(),
            "{refused_out} written"
        );
    }
}

/// Runs `work` on its own thread and fails if it has not finished within `limit`.
fn within<T: Send + 'static>(
    limit: std::time::Duration,
    what: &str,
    work: impl FnOnce() -> T + Send + 'static,
) -> T {
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(work());
    });
    receive
        .recv_timeout(limit)
        .unwrap_or_else(|_| panic!("{what} did not finish within {limit:?}"))
}

/// A file with 200 000 keys (#17): reading it was quadratic (a linear scan for duplicate keys
/// per key; 100 000 keys took 34 s, a 100 000-code dictionary 62 s on the 2-core machine, the
/// dictionary's distance compared every pair). Linear, each takes well under a second there;
/// the bound of 20 s is generous so that a loaded machine never fails it, while a quadratic
/// reader (about 4 × the 100 000-key times) always does.
#[test]
fn files_with_200k_keys_are_read_in_linear_time() {
    const KEYS: usize = 200_000;
    let limit = std::time::Duration::from_secs(20);
    let mut camera = String::from(
        "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 600., 0., 319.5, 0., 600., 239.5, 0., 0., 1. ]\n",
    );
    for i in 0..KEYS {
        camera.push_str(&format!("extra_{i}: {i}\n"));
    }
    let parsed = within(limit, "a camera file with 200k keys", move || {
        artuga::formats::camera_file::parse("many.yml", &camera).map(|c| c.fx)
    });
    assert_eq!(parsed, Ok(600.0));

    // 200 000 distinct 6x6 codes (a fixed xorshift sequence), OpenCV's dictionary YAML.
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut dictionary =
        format!("%YAML:1.0\nnmarkers: {KEYS}\nmarkersize: 6\nmaxCorrectionBits: 0\n");
    for i in 0..KEYS {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        dictionary.push_str(&format!("marker_{i}: \"{:036b}\"\n", state >> 28));
    }
    let read = within(limit, "a dictionary of 200k codes", move || {
        artuga::model::dictionary::format::parse_any("many.yml", &dictionary)
            .map(|d| (d.len(), d.min_distance()))
    });
    let (len, distance) = read.expect("a valid dictionary");
    assert_eq!(len, KEYS);
    assert!(
        distance <= 2,
        "200k random 36-bit codes lie close: {distance}"
    );

    // And a duplicate among many keys is still found, naming it.
    let mut duplicated: String = (0..KEYS).map(|i| format!("k{i}: {i}\n")).collect();
    duplicated.push_str("k7: again\n");
    let error = within(limit, "a duplicate among 200k keys", move || {
        artuga::formats::yaml::parse(&duplicated).map(|e| e.len())
    })
    .unwrap_err();
    assert_eq!(error.line, KEYS + 1);
    assert!(
        error.reason.contains("k7: duplicate key"),
        "{}",
        error.reason
    );
}

//! Hostile input (#16): a dictionary's name never makes a path that leaves `--out`, and the
//! temporaries are random names created exclusively (nothing planted at a predictable name is
//! followed) that never outlive the run; the LiDAR detector's time is linear in the cloud
//! however many marker-sized bright patches it holds.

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

/// `points` returns on a wall 10 m ahead, `patches` of them marker-sized bright squares
/// (8 × 8 returns 40 mm apart, 0.6 m apart on a grid): every patch passes the detector's
/// bright-only tests and becomes a candidate, which the layout test rejects (no dark border).
/// The recipe of `examples/lidar_patches.rs`, which measures the same cloud.
fn bright_patches(points: usize, patches: usize) -> artuga::formats::cloud::PointCloud {
    use artuga::formats::cloud::{CloudPoint, Fields, PointCloud};
    let per_side = (patches as f64).sqrt().ceil() as usize;
    let half = 0.3 * per_side as f64;
    let mut out = Vec::with_capacity(points);
    for k in 0..patches {
        let (cy, cz) = (
            -half + 0.6 * ((k % per_side) as f64 + 0.5),
            -half + 0.6 * ((k / per_side) as f64 + 0.5),
        );
        for i in 0..64 {
            let y = cy + 0.04 * ((i % 8) as f64 - 3.5);
            let z = cz + 0.04 * ((i / 8) as f64 - 3.5);
            out.push(CloudPoint::new(10.0, y as f32, z as f32, 5000.0));
        }
    }
    let rest = points - out.len();
    let side = (rest as f64).sqrt().ceil() as usize;
    for k in 0..rest {
        let y = -half + 2.0 * half * ((k % side) as f64 + 0.5) / side as f64;
        let z = -half + 2.0 * half * ((k / side) as f64 + 0.5) / side as f64;
        out.push(CloudPoint::new(10.0, y as f32, z as f32, 100.0));
    }
    PointCloud::unorganised(out, Fields::default())
}

/// Issue 16: the detector tested every return against every marker-sized candidate, so 1 M
/// returns in 10 000 bright patches took 29 s, 2 M 149 s and 5 M 186 s
/// (`examples/lidar_patches.rs`, release, 2 cores at load 3-6). Now the candidates sit on a
/// grid and each return meets only its cell's: 2 M returns in 10 000 patches take 2.6 s in a
/// release build. The bound, 30 s, is over 10 times that so that a loaded machine does not
/// fail it, and 5 times under what the old loop took; a debug build (unoptimised, ~20 times
/// slower) gets 20 times the bound.
#[test]
fn the_lidar_detector_is_linear_in_a_cloud_of_many_marker_sized_bright_patches() {
    use artuga::sensing::lidar::{LidarConfig, LidarDetector};
    let cloud = bright_patches(2_000_000, 10_000);
    let detector = LidarDetector::new(
        &artuga::model::dictionary::builtin("4x4_50").unwrap(),
        LidarConfig::default(),
    )
    .unwrap();
    let bound = std::time::Duration::from_secs(if cfg!(debug_assertions) { 600 } else { 30 });
    let (tx, rx) = std::sync::mpsc::channel();
    let start = std::time::Instant::now();
    std::thread::spawn(move || {
        let _ = tx.send(detector.detect(&cloud).map(|found| found.len()));
    });
    match rx.recv_timeout(bound) {
        Ok(result) => {
            println!(
                "2 M returns, 10 000 patches: {:.2} s",
                start.elapsed().as_secs_f64()
            );
            assert_eq!(
                result.unwrap(),
                0,
                "a bright patch without a border is no marker"
            );
        }
        Err(_) => panic!(
            "the LiDAR detector took over {} s on 2 M returns in 10 000 patches",
            bound.as_secs()
        ),
    }
}

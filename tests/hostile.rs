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
        // Was an abort asking for 3.2 GB at once.
        (
            vec![
                "dict",
                "generate",
                "--bits",
                "8",
                "--count",
                "100000000",
                "--out",
                "G.txt",
            ],
            "count",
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
    for refused_out in ["K1", "K2", "M", "G.txt"] {
        assert!(
            !root.path().join(refused_out).exists(),
            "{refused_out} written"
        );
    }
}

/// Every file under `dir` and its bytes.
fn contents(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    files(dir)
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(dir.join(&p)).unwrap();
            (p, bytes)
        })
        .collect()
}

/// The files a reader sees (no hidden temporaries or pending listings).
fn visible(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    contents(dir)
        .into_iter()
        .filter(|(p, _)| {
            !p.components()
                .any(|c| c.as_os_str().to_string_lossy().starts_with('.'))
        })
        .collect()
}

/// Whether strace can run here; `scripts/test` installs it, and on CI its absence fails.
fn have_strace() -> bool {
    let ok = Command::new("strace")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("CI").is_none(),
            "strace is missing on CI; scripts/test installs it"
        );
        eprintln!("SKIPPED LOUDLY: strace is not installed (apt-get install strace)");
    }
    ok
}

/// The two kits of the kill tests: an earlier run and the one that is killed (the same design
/// kind, so the second replaces the first without --force).
const EARLIER: [&str; 4] = ["make", "artuga", "--size", "220mm"];
const LATER: [&str; 4] = ["make", "artuga", "--size", "180mm"];

fn run_into(root: &Path, args: &[&str], out: &str) {
    let mut all = args.to_vec();
    all.extend(["--out", out]);
    let result = make(root, &all);
    assert!(
        result.status.success(),
        "{all:?}: {}",
        String::from_utf8_lossy(&result.stderr)
    );
}

/// A folder's files and their bytes.
type Files = std::collections::BTreeMap<PathBuf, Vec<u8>>;

/// Both kits made cleanly into `earlier` and `later` under `root`, and their files as `read`
/// gives them: what a killed or racing run must leave.
fn clean_kits(root: &Path, read: fn(&Path) -> Files) -> (Files, Files) {
    run_into(root, &EARLIER, "earlier");
    run_into(root, &LATER, "later");
    (read(&root.join("earlier")), read(&root.join("later")))
}

/// After a kill: the reader sees the earlier kit whole, or the later one whole, or no
/// `manifest.json` (not a kit); then the killed command, rerun without --force, completes and
/// leaves exactly the clean run's files (no temporaries, no pending listing).
fn check_after_kill(
    root: &Path,
    out: &str,
    earlier: &std::collections::BTreeMap<PathBuf, Vec<u8>>,
    later: &std::collections::BTreeMap<PathBuf, Vec<u8>>,
    when: &str,
) {
    let dir = root.join(out);
    let seen = visible(&dir);
    if seen.contains_key(Path::new("manifest.json")) {
        assert!(
            seen == *earlier || seen == *later,
            "{when}: manifest.json vouches for a mixed folder"
        );
    }
    run_into(root, &LATER, out);
    assert!(
        contents(&dir) == *later,
        "{when}: the rerun did not leave exactly the clean kit: {:?}",
        files(&dir)
    );
}

#[test]
fn a_make_killed_at_any_rename_leaves_a_whole_kit_or_none_and_a_rerun_completes() {
    if !have_strace() {
        return;
    }
    let root = tempfile::tempdir().unwrap();
    let root = root.path();
    let (earlier, later) = clean_kits(root, contents);
    assert_ne!(earlier, later);
    // One rename per file, and one for the pending listing.
    let renames = later.len() + 1;
    let mut at: Vec<usize> = (1..=renames + 1).step_by(7).collect();
    at.extend([2, renames - 1, renames]);
    at.sort();
    at.dedup();
    for n in at {
        let out = format!("kill-{n}");
        run_into(root, &EARLIER, &out);
        let inject = format!("inject=rename,renameat,renameat2:signal=SIGKILL:when={n}");
        let mut args = vec![
            "-f",
            "-o",
            "/dev/null",
            "-e",
            "trace=rename,renameat,renameat2",
            "-e",
            &inject,
            env!("CARGO_BIN_EXE_artuga"),
        ];
        args.extend(LATER);
        args.extend(["--out", &out]);
        let status = Command::new("strace")
            .current_dir(root)
            .args(&args)
            .output()
            .unwrap();
        if n <= renames {
            assert!(!status.status.success(), "rename {n}: not killed");
        }
        check_after_kill(root, &out, &earlier, &later, &format!("rename {n}"));
    }
}

#[test]
fn a_make_killed_at_a_random_time_leaves_a_whole_kit_or_none() {
    let root = tempfile::tempdir().unwrap();
    let root = root.path();
    let (earlier, later) = clean_kits(root, contents);
    // Delays spread over a run (about 0.2-0.5 s on this machine; the reader's check holds
    // whatever the moment, so the spread only decides how many phases are hit).
    for (k, ms) in [1u64, 10, 30, 60, 100, 150, 220, 320]
        .into_iter()
        .enumerate()
    {
        let out = format!("random-{k}");
        run_into(root, &EARLIER, &out);
        let mut child = Command::new(env!("CARGO_BIN_EXE_artuga"))
            .current_dir(root)
            .args(LATER)
            .args(["--out", &out])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(ms));
        let _ = child.kill();
        let _ = child.wait();
        check_after_kill(root, &out, &earlier, &later, &format!("kill after {ms} ms"));
    }
}

#[test]
fn two_forced_makes_into_one_folder_leave_one_whole_kit() {
    let root = tempfile::tempdir().unwrap();
    let root = root.path();
    let (earlier, later) = clean_kits(root, visible);
    for k in 0..4 {
        let out = format!("both-{k}");
        let spawn = |args: &[&str]| {
            Command::new(env!("CARGO_BIN_EXE_artuga"))
                .current_dir(root)
                .args(args)
                .args(["--out", &out, "--force"])
                .output()
        };
        let (a, b) = std::thread::scope(|s| {
            let a = s.spawn(|| spawn(&EARLIER).unwrap());
            let b = s.spawn(|| spawn(&LATER).unwrap());
            (a.join().unwrap(), b.join().unwrap())
        });
        assert!(a.status.success() && b.status.success());
        let seen = visible(&root.join(&out));
        assert!(
            seen == earlier || seen == later,
            "run {k}: two runs mixed their files"
        );
    }
}

/// The time cap of every run through [`shell`]: each takes under 10 s here, so a run that
/// hangs (the old unbounded loops) fails with timeout's exit code 124 instead of stalling the
/// suite.
const TIME_CAP_S: u32 = 300;

/// `artuga args…` in `dir` through `sh -c` with `prelude` (umask, ulimit) before it, under
/// [`TIME_CAP_S`].
fn shell(dir: &Path, prelude: &str, args: &[&str]) -> std::process::Output {
    let command = format!(
        "{prelude}; exec timeout {TIME_CAP_S} \"{}\" {}",
        env!("CARGO_BIN_EXE_artuga"),
        args.join(" ")
    );
    Command::new("sh")
        .current_dir(dir)
        .args(["-c", &command])
        .output()
        .unwrap()
}

#[test]
fn outputs_get_the_mode_the_umask_gives() {
    use std::os::unix::fs::PermissionsExt;
    let root = tempfile::tempdir().unwrap();
    for (umask, mode) in [("022", 0o644), ("077", 0o600)] {
        let out = format!("P{umask}");
        let result = shell(
            root.path(),
            &format!("umask {umask}"),
            &["make", "marker", "--out", &out],
        );
        assert!(result.status.success());
        for file in files(&root.path().join(&out)) {
            let meta = std::fs::metadata(root.path().join(&out).join(&file)).unwrap();
            assert_eq!(
                meta.permissions().mode() & 0o777,
                mode,
                "umask {umask}: {file:?}"
            );
        }
    }
}

#[test]
fn the_largest_marker_png_is_made_in_bounded_memory() {
    // 1.9 m at the marker's default resolution is 29921 px square: the whole RGBA raster
    // would take 3.6 GB and its gray copy 0.9 GB, far beyond this 600 MB address-space cap
    // (the old writer aborted on the 0.9 GB); rasterised in bands of 64 MB it needs about
    // 75 MB resident.
    let root = tempfile::tempdir().unwrap();
    let result = shell(
        root.path(),
        "ulimit -v 600000",
        &[
            "make", "marker", "--size", "1.9m", "--format", "png", "--out", "L",
        ],
    );
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let png = std::fs::read(root.path().join("L/marker-4x4_50-0.png")).unwrap();
    let header = png::Decoder::new(std::io::Cursor::new(png))
        .read_info()
        .unwrap();
    let info = header.info();
    assert_eq!((info.width, info.height), (29921, 29921));
}

#[test]
fn a_file_or_a_dangling_link_where_a_folder_goes_is_refused_in_one_line() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    std::fs::write(
        r.join("view.png"),
        artuga::model::image::Gray8::filled(64, 64, 200).to_png(),
    )
    .unwrap();
    std::fs::write(r.join("a-file"), "mine").unwrap();
    std::os::unix::fs::symlink(r.join("nowhere/at-all"), r.join("dangling")).unwrap();
    for (args, expected) in [
        (
            vec!["detect", "view.png", "--dict", "4x4_50", "--draw", "a-file"],
            "draw: a-file exists and is not a folder",
        ),
        (
            vec![
                "detect", "view.png", "--dict", "4x4_50", "--draw", "dangling",
            ],
            "draw: dangling is a symbolic link to",
        ),
        (
            vec!["make", "marker", "--out", "dangling"],
            "out: dangling is a symbolic link to",
        ),
        (
            vec!["make", "marker", "--out", "a-file"],
            "out: a-file exists and is not a folder",
        ),
    ] {
        let (code, stderr) = refused(r, &args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
    assert_eq!(std::fs::read_to_string(r.join("a-file")).unwrap(), "mine");
    assert!(!r.join("nowhere").exists());
}

#[test]
fn render_replaces_its_own_earlier_render_but_not_a_users_file() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    let render = |out: &str, force: bool| {
        let mut args = vec!["render", "--distance", "1", "--out", out];
        if force {
            args.push("--force");
        }
        refused(r, &args)
    };
    assert_eq!(render("view.png", false).0, Some(0));
    assert_eq!(render("view.png", false).0, Some(0), "a rerun replaces it");
    std::fs::write(r.join("photo.png"), "a photo").unwrap();
    let (code, stderr) = render("photo.png", false);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.starts_with("error: out: photo.png exists and is not an earlier render"));
    assert_eq!(
        std::fs::read_to_string(r.join("photo.png")).unwrap(),
        "a photo"
    );
    assert!(!r.join("photo.truth.json").exists());
    assert_eq!(render("photo.png", true).0, Some(0), "--force overwrites");
}

#[test]
fn a_full_disk_leaves_no_temporary_and_no_new_folder() {
    // `ulimit -f` (with SIGXFSZ ignored, so the write fails with EFBIG instead of killing the
    // process) stands in for a full disk: every write past the limit fails as ENOSPC would.
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    std::fs::write(
        r.join("view.png"),
        artuga::model::image::Gray8::filled(640, 480, 200).to_png(),
    )
    .unwrap();
    for (args, made) in [
        (vec!["make", "--out", "kit/new"], "kit"),
        (vec!["render", "--distance", "1", "--out", "r/v.png"], "r"),
        (
            vec!["detect", "view.png", "--dict", "4x4_50", "--draw", "d/x"],
            "d",
        ),
        (
            vec![
                "dict", "generate", "--bits", "5", "--count", "20", "--seed", "1", "--out",
                "g/d.txt",
            ],
            "g",
        ),
    ] {
        // 1 block of 512 bytes: every output of these commands is larger.
        let out = shell(r, "trap '' XFSZ; ulimit -f 1", &args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains("File too large"), "{args:?}: {stderr}");
        assert!(!stderr.contains("artuga-partial"), "{args:?}: {stderr}");
        assert!(!r.join(made).exists(), "{args:?}: {made} left behind");
    }
    let left: Vec<_> = files(r)
        .into_iter()
        .filter(|p| p != Path::new("view.png"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn tiny_sizes_and_rolls_are_refused_naming_their_flag_in_a_short_line() {
    let root = tempfile::tempdir().unwrap();
    for (args, field) in [
        // Was 6.5 GB of tape strips and growing.
        (
            vec!["make", "artuga", "--tape-roll-width", "0.0001mm"],
            "tape-roll-width",
        ),
        // Blamed tape-inset (0.5 mm against "half a cell (0 mm)").
        (vec!["make", "artuga", "--size", "0.001mm"], "size"),
        // Printed the size with 300 digits.
        (vec!["make", "marker", "--size", "1e-300mm"], "size"),
        (vec!["make", "board", "--spacing", "1e-300mm"], "spacing"),
    ] {
        let mut all = args.clone();
        all.extend(["--out", "Z"]);
        let (code, stderr) = refused(root.path(), &all);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(
            stderr.starts_with(&format!("error: {field}:")),
            "{args:?}: {stderr}"
        );
        assert!(
            stderr.len() < 240,
            "{args:?}: {} bytes: {stderr}",
            stderr.len()
        );
        assert!(!root.path().join("Z").exists());
    }
}

#[test]
fn damaged_images_are_reported_in_one_line_naming_the_damage() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path();
    // A noisy 640x480 frame, so the entropy-coded data is most of the JPEG.
    let mut img = image::GrayImage::new(640, 480);
    for (k, p) in img.pixels_mut().enumerate() {
        p.0[0] = ((k * 7919) % 251) as u8;
    }
    let mut jpeg = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 90)
        .encode_image(&img)
        .unwrap();
    std::fs::write(r.join("whole.jpg"), &jpeg).unwrap();
    std::fs::write(r.join("half.jpg"), &jpeg[..jpeg.len() / 2]).unwrap();
    std::fs::write(r.join("head.jpg"), &jpeg[..300]).unwrap();
    let pgm = [b"P5\n640 480\n255\n".as_slice(), &vec![9u8; 1000]].concat();
    std::fs::write(r.join("short.pgm"), pgm).unwrap();
    std::fs::write(r.join("empty.pgm"), b"").unwrap();
    let ok = refused(r, &["detect", "whole.jpg", "--dict", "4x4_50"]);
    assert_eq!(ok.0, Some(0), "{}", ok.1);
    for (file, says) in [
        // Decoded silently with gray in the missing half, exit 0.
        ("half.jpg", "damaged JPEG"),
        // Ended with a blank line.
        ("head.jpg", "Jpeg"),
        // Said only "failed to fill whole buffer".
        ("short.pgm", "damaged image"),
        ("empty.pgm", "damaged image"),
    ] {
        let (code, stderr) = refused(r, &["detect", file, "--dict", "4x4_50"]);
        assert_eq!(code, Some(2), "{file}: {stderr}");
        assert!(
            stderr.ends_with('\n') && !stderr.ends_with("\n\n"),
            "{file}: {stderr:?}"
        );
        assert_eq!(stderr.lines().count(), 1, "{file}: {stderr:?}");
        assert!(stderr.contains(says), "{file}: {stderr}");
    }
}

#[test]
fn fuse_streams_a_long_input_in_bounded_memory() {
    // 200 000 entries, 46 MB of JSON: the old reader held about 22x that (1.0 GB resident),
    // far beyond this 200 MB address-space cap; streamed it needs about 6 MB resident.
    let root = tempfile::tempdir().unwrap();
    let mut text = String::from("[");
    for k in 0..200_000u32 {
        let x = f64::from(k % 1000) * 1e-3;
        let entry = format!(
            "{{\"visual\": {{\"position\": [{x}, 0.25, 1.5]}}, \"thermal\": {{\"position\": [0.1, {x}, 1.52]}}, \"lidar\": {{\"position\": null}}}}"
        );
        if k > 0 {
            text.push_str(",\n");
        }
        text.push_str(&entry);
    }
    text.push(']');
    std::fs::write(root.path().join("long.json"), &text).unwrap();
    let result = shell(root.path(), "ulimit -v 200000", &["fuse", "long.json"]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let reports: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
    let reports = reports.as_array().unwrap();
    assert_eq!(reports.len(), 200_000);
    assert_eq!(
        reports[7]["contributed"],
        serde_json::json!(["visual", "thermal"])
    );
    // A bad entry near the end: one line naming it, and no half report on stdout.
    text.insert_str(text.len() - 1, ", {\"visual\": 5}");
    std::fs::write(root.path().join("long.json"), &text).unwrap();
    let result = shell(root.path(), "ulimit -v 200000", &["fuse", "long.json"]);
    assert_eq!(result.status.code(), Some(2));
    assert!(result.stdout.is_empty());
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("[200000]"), "{stderr}");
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

/// A file with 200 000 keys, and a dictionary with the most codes allowed, 100 000 (#17):
/// reading them was quadratic (a linear scan for duplicate keys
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

    // As many distinct 6x6 codes as a dictionary may hold (a fixed xorshift sequence), in
    // OpenCV's dictionary YAML; one more is refused.
    const CODES: usize = artuga::model::dictionary::MAX_CODES;
    let yaml = |count: usize| {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut text =
            format!("%YAML:1.0\nnmarkers: {count}\nmarkersize: 6\nmaxCorrectionBits: 0\n");
        for i in 0..count {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            text.push_str(&format!("marker_{i}: \"{:036b}\"\n", state >> 28));
        }
        text
    };
    let dictionary = yaml(CODES);
    let read = within(limit, "a dictionary of 100k codes", move || {
        artuga::model::dictionary::format::parse_any("many.yml", &dictionary)
            .map(|d| (d.len(), d.min_distance()))
    });
    let (len, distance) = read.expect("a valid dictionary");
    assert_eq!(len, CODES);
    assert!(
        distance <= 2,
        "100k random 36-bit codes lie close: {distance}"
    );
    let error = artuga::model::dictionary::format::parse_any("more.yml", &yaml(CODES + 1))
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("100001 codes; allowed at most 100000"),
        "{error}"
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

//! `artuga envelope` (issue #19) through the real binary, with small sample counts: the outputs,
//! determinism across thread counts, monotonicity with altitude, the paper's Fig. 14 shape
//! against the altitude experiment, the printed marker, `make artuga --envelope`, boards (the
//! circle board's outputs, determinism, fading with altitude and a reach that grows with its
//! scale as its circles' pixels say; a checkerboard's kit in both cameras), the array (outputs,
//! determinism, fading with distance, both methods), and bad input.
//!
//! Which tests depend on the error budget: none asserts a number the budget sets. The
//! determinism, output and bad-input tests hold for any budget. Monotonicity is physics (a
//! farther marker is smaller and dimmer) and must hold under any budget, with the sampling
//! tolerance below. The Fig. 14 comparison runs both with every budget term on (the envelope's
//! and the altitude experiment's default), each with its own seed.

use artuga::simulation::experiment::envelope::reach_m;
use artuga::simulation::experiment::triops;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn artuga(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// Runs `args` in `dir`; asserts success.
fn ok(dir: &Path, args: &[&str]) -> Output {
    let out = artuga(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The string `key` of every object of the JSON array `list`.
fn strings<'a>(list: &'a Value, key: &str) -> Vec<&'a str> {
    let items = list.as_array().unwrap();
    items.iter().map(|x| x[key].as_str().unwrap()).collect()
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// Per lighting name, per sensor name: the detection rates over the rows, and the altitudes.
fn rates(e: &Value, lighting: &str, sensor: &str) -> (Vec<f64>, Vec<f64>) {
    let curve = e["lightings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["lighting"] == lighting)
        .unwrap_or_else(|| panic!("no {lighting} curve"));
    let rows = curve["rows"].as_array().unwrap();
    let altitudes = rows.iter().map(|r| r["altitude_m"].as_f64().unwrap());
    let rate = rows.iter().map(|r| {
        r["sensors"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["sensor"] == sensor)
            .unwrap_or_else(|| panic!("no {sensor} row"))["detection_rate"]
            .as_f64()
            .unwrap()
    });
    (altitudes.collect(), rate.collect())
}

/// Asserts a bad-input failure: exit code 2, one stderr line containing `needle`, and nothing
/// written in the folder it ran in.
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
    let left: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(left.is_empty(), "{args:?} wrote {left:?}");
}

const SMALL: &[&str] = &[
    "envelope",
    "default",
    "--altitudes",
    "2:3:1",
    "--samples",
    "2",
    "--lighting",
    "day,glare",
    "--seed",
    "7",
];

#[test]
fn the_same_seed_gives_byte_identical_outputs_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    same_with_one_and_two_threads(dir.path(), SMALL);
    // And a different seed gives a different envelope (the seed is used).
    let mut args: Vec<&str> = SMALL
        .iter()
        .map(|a| if *a == "7" { "8" } else { a })
        .collect();
    args.extend(["--out", "t3"]);
    ok(dir.path(), &args);
    assert_ne!(
        std::fs::read(dir.path().join("t1/envelope.json")).unwrap(),
        std::fs::read(dir.path().join("t3/envelope.json")).unwrap()
    );
}

#[test]
fn the_outputs_exist_and_parse() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = SMALL.to_vec();
    args.extend(["--out", "e"]);
    let out = ok(dir.path(), &args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("wrote envelope.json, envelope.svg, results.md and manifest.json"));
    let e = json(&dir.path().join("e/envelope.json"));
    assert_eq!(e["design"], "artuga kit");
    assert_eq!(
        e["sensors"],
        serde_json::json!(["visual", "thermal", "lidar"])
    );
    let curves = e["lightings"].as_array().unwrap();
    assert_eq!(curves.len(), 2);
    assert_eq!(
        (
            curves[0]["lighting"].as_str(),
            curves[1]["lighting"].as_str()
        ),
        (Some("day"), Some("sun-glare"))
    );
    for c in curves {
        let rows = c["rows"].as_array().unwrap();
        let alts: Vec<f64> = rows
            .iter()
            .map(|r| r["altitude_m"].as_f64().unwrap())
            .collect();
        assert_eq!(alts, [2.0, 3.0]);
        for r in rows {
            assert_eq!(r["samples"], 2);
            let names = strings(&r["sensors"], "sensor");
            assert_eq!(names, ["visual", "thermal", "lidar", "fused"]);
            for s in r["sensors"].as_array().unwrap() {
                let (det, id) = (
                    s["detected"].as_u64().unwrap(),
                    s["id_read"].as_u64().unwrap(),
                );
                assert!(id <= det && det <= 2, "{s}");
                // An error is given exactly when the sensor gave a position; p95 >= median.
                let xy = &s["xy"];
                assert_eq!(xy["median_m"].is_null(), det == 0, "{s}");
                if det > 0 {
                    assert!(xy["p95_m"].as_f64().unwrap() >= xy["median_m"].as_f64().unwrap());
                }
            }
            // Fused detection is "any chosen sensor".
            let s = r["sensors"].as_array().unwrap();
            let any = s[..3]
                .iter()
                .map(|x| x["detected"].as_u64().unwrap())
                .max()
                .unwrap();
            assert!(s[3]["detected"].as_u64().unwrap() >= any);
        }
        assert_eq!(c["reach_m"].as_array().unwrap().len(), 4);
    }
    let svg = std::fs::read_to_string(dir.path().join("e/envelope.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("detection rate vs altitude"));
    assert!(svg.contains("xOy position error") && svg.contains("z position error"));
    let md = std::fs::read_to_string(dir.path().join("e/results.md")).unwrap();
    assert!(
        md.contains("| lighting | visual | thermal | lidar | fused |"),
        "{md}"
    );
    let manifest = json(&dir.path().join("e/manifest.json"));
    let files = strings(&manifest["files"], "path");
    // The manifest lists the outputs (not itself, as every experiment's).
    assert_eq!(files, ["envelope.json", "envelope.svg", "results.md"]);
    // A rerun into the same folder replaces its own files; another command's folder is refused.
    ok(dir.path(), &args);
    std::fs::create_dir(dir.path().join("other")).unwrap();
    std::fs::write(dir.path().join("other/x.txt"), "mine").unwrap();
    let mut into_other = SMALL.to_vec();
    into_other.extend(["--out", "other"]);
    let out = artuga(dir.path(), &into_other);
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.path().join("other/envelope.json").exists());
}

/// Altitude (m) above which the marker, anywhere the samples put it (within 15 % of the
/// altitude of the nadir along x and y) is inside `camera`'s view: (half-diagonal) /
/// (tan(half vertical field of view) - 0.15), with the narrower (vertical) field.
fn field_of_view_limit_m(camera: &artuga::model::camera::Camera, side_m: f64) -> f64 {
    let tan_half = (camera.height as f64 / 2.0) / camera.fy;
    (side_m * std::f64::consts::FRAC_1_SQRT_2) / (tan_half - 0.15)
}

/// Detection must not rise with altitude beyond each camera's close-range field-of-view limit
/// (the LiDAR everywhere), up to the sampling error: between two altitudes with n samples each,
/// a rise is allowed up to 3 standard deviations of the difference of two binomial rates with
/// the pair's mean rate p, 3·sqrt(2·p·(1 − p)/n), plus one sample (1/n) for the counts'
/// granularity (p = 0 or 1 leaves no variance, but a single sample may still flip).
#[test]
fn detection_does_not_rise_with_altitude_beyond_the_field_of_view_limit() {
    let dir = tempfile::tempdir().unwrap();
    let n = 5;
    ok(
        dir.path(),
        &[
            "envelope",
            "default",
            "--altitudes",
            "1:8:1",
            "--samples",
            "5",
            "--lighting",
            "day",
            "--out",
            "m",
        ],
    );
    let e = json(&dir.path().join("m/envelope.json"));
    let side = e["size_mm"].as_f64().unwrap() / 1000.0;
    let limits = [
        (
            "visual",
            field_of_view_limit_m(&artuga::model::camera::Camera::visual_preset(), side),
        ),
        (
            "thermal",
            field_of_view_limit_m(&artuga::model::camera::Camera::thermal_preset(), side),
        ),
        ("lidar", 0.0),
    ];
    for (sensor, limit) in limits {
        assert!(limit < 1.5, "{sensor}: limit {limit}");
        let (alts, r) = rates(&e, "day", sensor);
        non_increasing(sensor, &alts, &r, n, limit);
    }
    // The LiDAR is lost within the range (the paper: detected at 5.5 m, lost above): the test
    // above is not vacuous for it.
    let (_, lidar) = rates(&e, "day", "lidar");
    assert!(
        lidar[0] >= 0.99 && *lidar.last().unwrap() < 0.99,
        "{lidar:?}"
    );
}

/// Fig. 14's shape: the largest altitude at which each sensor detects in >= 99 % of the
/// samples agrees within ±1 m between `envelope` and the altitude experiment on the same kit
/// (different seeds, so the agreement is not by construction). ±1 m: two steps of the 0.5 m
/// grid, since with 5 samples a rate of 99 % means no miss, and an altitude near a sensor's
/// limit can miss once in either run.
#[test]
fn the_reach_of_each_sensor_agrees_with_the_altitude_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let samples = 5;
    let altitudes: Vec<f64> = (6..=16).map(|k| 0.5 * k as f64).collect();
    ok(
        dir.path(),
        &[
            "envelope",
            "default",
            "--altitudes",
            "3:8:0.5",
            "--samples",
            "5",
            "--lighting",
            "day",
            "--budget",
            "on",
            "--out",
            "f",
        ],
    );
    let e = json(&dir.path().join("f/envelope.json"));
    let config = triops::AltitudeConfig {
        altitudes_m: altitudes.clone(),
        samples_per_altitude: samples,
        lighting_altitudes_m: Vec::new(),
        lighting_samples: 0,
        seed: 3,
        ..triops::AltitudeConfig::default()
    };
    let measured = triops::altitude(&config, &mut |_, _| {}).unwrap();
    for (k, sensor) in triops::ROWS.iter().enumerate() {
        let (alts, env_rates) = rates(&e, "day", sensor);
        assert_eq!(alts, altitudes);
        let exp_rates: Vec<f64> = measured
            .rows
            .iter()
            .map(|r| r.detected[k] as f64 / r.samples as f64)
            .collect();
        // None (never reliable) counts as 0 m.
        let a = reach_m(&alts, &env_rates).unwrap_or(0.0);
        let b = reach_m(&altitudes, &exp_rates).unwrap_or(0.0);
        assert!(
            (a - b).abs() <= 1.0 + 1e-9,
            "{sensor}: envelope {a} m, experiment {b} m ({env_rates:?} vs {exp_rates:?})"
        );
    }
    // The shape itself: the LiDAR is lost inside the grid, the cameras reach past it.
    let (_, lidar) = rates(&e, "day", "lidar");
    let lidar_reach = reach_m(&altitudes, &lidar).unwrap_or(0.0);
    assert!(
        (4.0..=7.0).contains(&lidar_reach),
        "LiDAR reach {lidar_reach}"
    );
}

#[test]
fn a_printed_marker_is_visual_only_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &["make", "marker", "--out", "m"]);
    ok(
        dir.path(),
        &[
            "envelope",
            "m/manifest.json",
            "--altitudes",
            "2",
            "--samples",
            "2",
            "--lighting",
            "day,dark",
            "--out",
            "e",
        ],
    );
    let e = json(&dir.path().join("e/envelope.json"));
    assert_eq!(e["design"], "printed marker");
    assert_eq!(e["sensors"], serde_json::json!(["visual"]));
    let notes = e["notes"].to_string();
    assert!(notes.contains("no thermal contrast"), "{notes}");
    // In daylight at 2 m the 220 mm print is read; in the dark it is not.
    assert_eq!(rates(&e, "day", "visual").1, [1.0]);
    assert_eq!(rates(&e, "dark", "visual").1, [0.0]);
    refused(
        &[
            "envelope",
            "default",
            "--kind",
            "marker",
            "--sensors",
            "visual,thermal",
        ],
        "no thermal contrast",
    );
}

#[test]
fn the_recommended_size_is_the_smallest_tried_that_every_sensor_reads() {
    let dir = tempfile::tempdir().unwrap();
    ok(
        dir.path(),
        &[
            "envelope",
            "default",
            "--altitudes",
            "3",
            "--samples",
            "3",
            "--lighting",
            "day",
            "--sensors",
            "visual,lidar",
            "--for-altitude",
            "3",
            "--out",
            "r",
        ],
    );
    let e = json(&dir.path().join("r/envelope.json"));
    let r = &e["recommendation"];
    let trials = r["trials"].as_array().unwrap();
    let per_sensor = r["per_sensor_mm"].as_array().unwrap();
    assert_eq!(per_sensor.len(), 2);
    let best = r["recommended_mm"]
        .as_f64()
        .expect("a size reaches 99 % at 3 m");
    // Every sensor reaches it at the recommended size, and at no smaller size tried all do.
    for t in trials {
        let size = t["size_mm"].as_f64().unwrap();
        let all = t["detection_rate"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|x| x[0] != "fused")
            .all(|x| x[1].as_f64().unwrap() >= 0.99);
        if size == best {
            assert!(all, "{t}");
        }
        if size < best {
            assert!(!all || t["skipped"].is_string(), "{t}");
        }
    }
    // The per-sensor sizes are the smallest each reached at; the recommendation their largest.
    let largest = per_sensor
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(best, largest);
    let md = std::fs::read_to_string(dir.path().join("r/results.md")).unwrap();
    assert!(
        md.contains(&format!("Recommended size for 3 m\n\n{best} mm.")),
        "{md}"
    );
}

#[test]
fn make_artuga_envelope_adds_the_table_to_the_kits_pdf() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &["make", "artuga", "--out", "plain"]);
    ok(
        dir.path(),
        &[
            "make",
            "artuga",
            "--envelope",
            "--envelope-samples",
            "1",
            "--out",
            "env",
        ],
    );
    assert!(!dir.path().join("plain/envelope.json").exists());
    let e = json(&dir.path().join("env/envelope.json"));
    assert_eq!(e["samples"], 1);
    assert_eq!(e["lightings"].as_array().unwrap().len(), 3);
    let pdf = |d: &str| std::fs::read(dir.path().join(d).join("artuga-kit.pdf")).unwrap();
    let (plain, env) = (pdf("plain"), pdf("env"));
    // One more page (the envelope's table), the rest as before.
    let pages = |b: &[u8]| lopdf::Document::load_mem(b).unwrap().get_pages().len();
    assert_eq!(pages(&env), pages(&plain) + 1);
    let manifest = json(&dir.path().join("env/manifest.json"));
    assert!(
        manifest["files"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["path"] == "envelope.json")
    );
    refused(
        &["make", "artuga", "--envelope-samples", "2"],
        "envelope-samples: applies only with --envelope",
    );
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    let e = |extra: &[&str]| -> Vec<String> {
        let mut a = vec!["envelope".to_string(), "default".to_string()];
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let cases: &[(&[&str], &str)] = &[
        (
            &["--sensors", "visual,sonar"],
            "sensors: 'sonar'; allowed: visual, thermal, lidar",
        ),
        (
            &["--altitudes", "5:1:1"],
            "altitudes: '5:1:1'; allowed: FROM:TO:STEP",
        ),
        (&["--altitudes", "0:3:1"], "altitudes: '0:3:1'"),
        (&["--altitudes", "1:3:0"], "altitudes: '1:3:0'"),
        (&["--altitudes", "one"], "altitudes: 'one'"),
        (&["--samples", "0"], "samples: 0; allowed: 1..=100000"),
        (&["--camera", "visual=missing.yaml"], "missing.yaml"),
        (
            &["--camera", "visual"],
            "camera: 'visual'; allowed: SENSOR=FILE",
        ),
        (
            &["--camera", "lidar=x.yaml"],
            "allowed sensors: visual, thermal",
        ),
        (
            &["--lighting", "night"],
            "lighting: 'night'; allowed: day, dark, glare",
        ),
        (&["--budget", "maybe"], "budget: 'maybe' is not a term"),
        (&["--lidar", "vlp-17"], "lidar: 'vlp-17'; allowed: os0-32,"),
        (
            &["--lidar", "vlp-16", "--lidar-columns", "512"],
            "lidar-columns: 512; allowed: 512, 1024 or 2048, with an Ouster (--lidar os0-*",
        ),
        (
            &["--lidar-columns", "512"],
            "lidar-columns: 512; allowed: only with an Ouster --lidar",
        ),
        (
            &["--lidar", "vlp-16", "--sensors", "visual"],
            "lidar: 'vlp-16' given, but the LiDAR is not among the sensors",
        ),
        (
            &["--for-altitude", "0"],
            "for-altitude: 0 m; allowed: 0.1..=100 m",
        ),
    ];
    for (extra, needle) in cases {
        let args = e(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&args, needle);
    }
    // An unreadable camera file (not YAML a camera reads).
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.yaml");
    std::fs::write(&bad, "this: is not a camera\n").unwrap();
    let camera = format!("thermal={}", bad.display());
    refused(&["envelope", "default", "--camera", &camera], "camera");
    // Designs envelope does not simulate are named, with what it does.
    refused(&["envelope", "missing.json"], "missing.json");
    let sheet = format!(
        "{}/templates/sheet-a4-50mm.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    refused(
        &["envelope", &sheet],
        "which envelope does not simulate (not one object a sensor sees; run it on one of its markers); allowed: an ArTuga kit",
    );
    // What a board or the array is not simulated for is refused, naming the field.
    let board = ["envelope", "default", "--kind", "board"];
    let array = ["envelope", "default", "--kind", "array"];
    let cases: &[(&[&str], &[&str], &str)] = &[
        (
            &board,
            &["--sensors", "visual,lidar"],
            "sensors: 'lidar' for a board: a flat printed board has no retroreflective tape",
        ),
        (
            &board,
            &["--for-altitude", "5"],
            "for-altitude: recommends a marker size for a kit or a printed marker; a board's scale is not searched",
        ),
        (
            &array,
            &["--sensors", "thermal"],
            "sensors: the array is tracked by a visual camera",
        ),
        (
            &array,
            &["--for-altitude", "2"],
            "an array's scale is not searched",
        ),
        (
            &["envelope", "default", "--kind", "plate"],
            &[],
            "kind: 'plate'; allowed: artuga, marker, board, array",
        ),
    ];
    for (design, extra, needle) in cases {
        let args: Vec<&str> = design.iter().chain(extra.iter()).copied().collect();
        refused(&args, needle);
    }
}

/// Asserts that `rates` (over increasing altitudes or distances, from `n` samples each) never
/// rise by more than the sampling tolerance of the existing monotonicity test from one to the
/// next at or beyond `from_m`.
fn non_increasing(what: &str, alts: &[f64], rates: &[f64], n: usize, from_m: f64) {
    for i in 0..alts.len() - 1 {
        if alts[i] < from_m {
            continue;
        }
        let p = (rates[i] + rates[i + 1]) / 2.0;
        let tol = 3.0 * (2.0 * p * (1.0 - p) / n as f64).sqrt() + 1.0 / n as f64;
        assert!(
            rates[i + 1] <= rates[i] + tol + 1e-12,
            "{what}: {} at {} m, {} at {} m (tolerance {tol})",
            rates[i],
            alts[i],
            rates[i + 1],
            alts[i + 1]
        );
    }
}

/// The words of `line` (arguments without spaces).
/// Runs `args`, then the `extra` flag and value when given, with `--out out` in `dir`; asserts
/// success and returns the `envelope.json` written.
fn envelope_into(dir: &Path, out: &str, args: &[&str], extra: Option<[&str; 2]>) -> Value {
    let mut all = args.to_vec();
    all.extend(["--out", out]);
    all.extend(extra.iter().flatten());
    ok(dir, &all);
    json(&dir.join(out).join("envelope.json"))
}

fn words(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

/// Runs `args` with `--threads 1` and `--threads 2` into `t1` and `t2`; asserts the four
/// outputs are byte-identical; the envelope.
fn same_with_one_and_two_threads(dir: &Path, args: &[&str]) -> Value {
    for (threads, out) in [("1", "t1"), ("2", "t2")] {
        let mut a = args.to_vec();
        a.extend(["--threads", threads, "--out", out]);
        let stdout = String::from_utf8_lossy(&ok(dir, &a).stdout).to_string();
        assert!(stdout.contains("wrote envelope.json, envelope.svg, results.md and manifest.json"));
    }
    for file in [
        "envelope.json",
        "envelope.svg",
        "results.md",
        "manifest.json",
    ] {
        let a = std::fs::read(dir.join("t1").join(file)).unwrap();
        let b = std::fs::read(dir.join("t2").join(file)).unwrap();
        assert!(a == b, "{file} differs between 1 and 2 threads");
    }
    json(&dir.join("t1/envelope.json"))
}

#[test]
fn a_circle_board_writes_its_outputs_identically_with_one_and_two_threads_and_fades_with_altitude()
{
    let dir = tempfile::tempdir().unwrap();
    let n = 3;
    let e = same_with_one_and_two_threads(
        dir.path(),
        &words(
            "envelope default --kind board --altitudes 2:8:3 --samples 3 --lighting day --budget off --seed 3",
        ),
    );
    assert_eq!(e["design"], "asymmetric circle board");
    // The heated board: visual and thermal; the LiDAR said not to apply, not dropped silently.
    assert_eq!(e["sensors"], serde_json::json!(["visual", "thermal"]));
    assert_eq!(e["not_simulated"][0][0], "lidar");
    let rows = e["lightings"][0]["rows"].as_array().unwrap();
    for r in rows {
        for s in r["sensors"].as_array().unwrap() {
            let (det, found) = (
                s["detection_rate"].as_f64().unwrap(),
                s["points_found"].as_f64().unwrap(),
            );
            // A circle board is found whole or not at all.
            assert!((det - found).abs() < 1e-12, "{s}");
            assert_eq!(s["xy"]["median_m"].is_null(), det == 0.0, "{s}");
        }
    }
    // The board lies within the visual camera's view from 2 m (its half-diagonal, 0.22 m,
    // plus the 15 % offset is inside the 17° half field): beyond, farther cannot read better.
    for sensor in ["visual", "thermal"] {
        let (alts, r) = rates(&e, "day", sensor);
        non_increasing(sensor, &alts, &r, n, 2.0);
    }
    // Not vacuous: the visual camera reads it at 2 m and has lost it by 8 m.
    let (_, visual) = rates(&e, "day", "visual");
    assert!(visual[0] >= 0.99 && visual[2] < 0.99, "{visual:?}");
    let md = std::fs::read_to_string(dir.path().join("t1/results.md")).unwrap();
    assert!(
        md.contains("points found (%)") && md.contains("Not simulated: lidar"),
        "{md}"
    );
    let svg = std::fs::read_to_string(dir.path().join("t1/envelope.svg")).unwrap();
    assert!(svg.contains("detection rate vs altitude") && svg.contains("xOy position error"));
}

#[test]
fn a_circle_boards_reach_grows_with_its_scale_as_its_circles_pixels_say() {
    let dir = tempfile::tempdir().unwrap();
    // The default board (30 mm spacing, 12 mm circles) and the same board twice as large.
    std::fs::write(
        dir.path().join("large.toml"),
        "design = \"board\"\nspacing = \"60mm\"\ndiameter = \"24mm\"\nmargin = \"40mm\"\n",
    )
    .unwrap();
    let reach = |design: &str, out: &str| {
        let mut args = vec!["envelope", design];
        if design == "default" {
            args.extend(["--kind", "board"]);
        }
        args.extend(words(
            "--sensors visual --altitudes 2:16:2 --samples 2 --lighting day --budget off",
        ));
        args.extend(["--out", out]);
        ok(dir.path(), &args);
        let e = json(&dir.path().join(out).join("envelope.json"));
        let (alts, r) = rates(&e, "day", "visual");
        reach_m(&alts, &r).expect("read at 2 m")
    };
    let small = reach("default", "s");
    let large = reach("large.toml", "l");
    println!("circle board reach: 30 mm spacing {small} m, 60 mm spacing {large} m");
    // The blob detector needs its circles a few pixels across: at the reach the default
    // board's 12 mm circles are 2 to 8 px wide in the visual camera.
    let fx = artuga::model::camera::Camera::visual_preset().fx;
    let px = fx * 0.012 / small;
    assert!((2.0..=8.0).contains(&px), "{px} px at {small} m");
    // Twice the circles' size reaches about twice as far (at least 1.5 times, as far as the
    // 2 m grid can tell).
    assert!(large >= 1.5 * small, "{small} m, then {large} m");
}

#[test]
fn a_grid_boards_kit_is_simulated_in_both_cameras_from_its_manifest() {
    let dir = tempfile::tempdir().unwrap();
    ok(
        dir.path(),
        &words("make board --pattern checkerboard --format svg,dxf --out cb"),
    );
    ok(
        dir.path(),
        &words(
            "envelope cb/manifest.json --altitudes 1.5 --samples 2 --lighting day --budget off --out e",
        ),
    );
    let e = json(&dir.path().join("e/envelope.json"));
    assert_eq!(e["design"], "checkerboard");
    assert_eq!(e["sensors"], serde_json::json!(["visual", "thermal"]));
    for sensor in ["visual", "thermal"] {
        let (_, r) = rates(&e, "day", sensor);
        assert!(r[0] >= 0.99, "{sensor}: {r:?}");
    }
}

#[test]
fn the_array_writes_its_outputs_identically_with_one_and_two_threads_and_fades_with_distance() {
    let dir = tempfile::tempdir().unwrap();
    let n = 3;
    let e = same_with_one_and_two_threads(
        dir.path(),
        &words(
            "envelope default --kind array --altitudes 1:7:3 --samples 3 --seed 5 --lighting dark",
        ),
    );
    assert_eq!(e["design"], "spatial array");
    assert_eq!(e["sensors"], serde_json::json!(["visual"]));
    assert!(e["axis"].as_str().unwrap().contains("distance"));
    let curves = e["lightings"].as_array().unwrap();
    assert_eq!(curves.len(), 1);
    assert_eq!(curves[0]["lighting"], "dark");
    for r in curves[0]["rows"].as_array().unwrap() {
        let s = r["sensors"].as_array().unwrap();
        let names = strings(&r["sensors"], "sensor");
        assert_eq!(names, ["average", "joint"]);
        // The paper's 15 % check is counted for its method only.
        assert!(s[0]["rejected"].is_u64() && s[1].get("rejected").is_none());
    }
    // Farther, the markers are smaller and, in darkness under the camera's own light, dimmer
    // (the return falls with the distance squared; the exposure is capped): neither method
    // tracks better farther away, and both have lost the array by 7 m (the paper had no
    // estimate at 2.5 m and 10° elevation).
    for method in ["average", "joint"] {
        let (d, r) = rates(&e, "dark", method);
        non_increasing(method, &d, &r, n, 0.0);
        assert!(r[0] >= 0.99 && r[2] < 0.99, "{method}: {r:?}");
    }
    let md = std::fs::read_to_string(dir.path().join("t1/results.md")).unwrap();
    assert!(md.contains("| distance (m) | average | joint |"), "{md}");
}

/// The array by day and under sun glare. By day the sky lights every marker facing the camera
/// (its plane's sky-view factor), so the markers do not dim with distance as under the camera's
/// own light: both methods track at 1 m and neither better farther away. Under glare the sun's
/// reflection over the array blinds the visual camera, as it does over the kit (the paper's
/// section 4.3.2: the visual camera fails under intense sun reflection).
#[test]
fn the_array_is_tracked_by_day_and_lost_under_sun_glare() {
    let dir = tempfile::tempdir().unwrap();
    let args =
        "envelope default --kind array --altitudes 1:7:3 --samples 3 --seed 5 --lighting day,glare";
    let e = envelope_into(dir.path(), "a", &words(args), None);
    let lightings = strings(&e["lightings"], "lighting");
    assert_eq!(lightings, ["day", "sun-glare"]);
    for method in ["average", "joint"] {
        let (d, day) = rates(&e, "day", method);
        non_increasing(method, &d, &day, 3, 0.0);
        assert!(day[0] >= 0.99, "{method} by day: {day:?}");
        let (_, glare) = rates(&e, "sun-glare", method);
        assert!(
            glare.iter().all(|r| *r == 0.0),
            "{method} in glare: {glare:?}"
        );
    }
}

#[test]
fn a_camera_file_replaces_the_preset() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &words("camera preset thermal --out th.yaml"));
    let run = |out: &str, camera: Option<&str>| {
        let base = "envelope default --sensors visual --altitudes 2 --samples 2 --lighting day";
        envelope_into(
            dir.path(),
            out,
            &words(base),
            camera.map(|c| ["--camera", c]),
        )
    };
    let preset = run("p", None);
    let other = run("c", Some("visual=th.yaml"));
    assert_eq!(other["sensors"], serde_json::json!(["visual"]));
    // The 640 x 512 camera in the visual's place sees the marker with fewer pixels: the
    // visual errors change (same seed, same placements).
    let err = |e: &Value| e["lightings"][0]["rows"][0]["sensors"][0]["xy"].clone();
    assert_ne!(err(&preset), err(&other));
}

/// `--lidar NAME` puts that model in TriOPS's place, and the envelope follows its beams: the
/// VLP-16's 16 beams 2 degrees apart put rows 3.5 cm apart at 1 m and 10.5 cm at 3 m on the
/// 22 cm kit, where the OS1-64's 0.66 degrees put them 1.2 cm and 3.5 cm apart; a kit crossed by one
/// or two rows cannot be found. So the VLP-16 finds the kit at 1 m (six rows) and has lost it
/// by 3 m, where the OS1-64 still finds it (the README's sensor table: VLP-16 88 % at 2 m,
/// 0 from 3 m; OS1-64 to 7 m). The budget's LiDAR term is on: the VLP-16's lasers fire one
/// after the other, so its saturated film does not bloom into the next row (the model's
/// docs), which at 2 degrees would cover the black border and hide the kit at 1 m too.
#[test]
fn a_lidar_model_replaces_the_os1_64_and_a_sparser_one_loses_the_kit_nearer() {
    let dir = tempfile::tempdir().unwrap();
    let run = |out: &str, lidar: Option<&str>| {
        let base = "envelope default --sensors lidar --altitudes 1:3:2 --samples 4 --lighting day --budget lidar";
        envelope_into(dir.path(), out, &words(base), lidar.map(|l| ["--lidar", l]))
    };
    let os1 = run("os1", None);
    let vlp = run("vlp", Some("vlp-16"));
    let notes = |e: &Value| e["notes"].to_string();
    assert!(notes(&vlp).contains("Velodyne VLP-16"), "{}", notes(&vlp));
    assert!(notes(&os1).contains("OS1-64"), "{}", notes(&os1));
    let (altitudes, os1_rate) = rates(&os1, "day", "lidar");
    let (_, vlp_rate) = rates(&vlp, "day", "lidar");
    assert_eq!(altitudes, [1.0, 3.0]);
    // 4 samples each: every one found where the rows cross the kit, none where one row does.
    assert_eq!(os1_rate, [1.0, 1.0], "OS1-64");
    assert_eq!(vlp_rate, [1.0, 0.0], "VLP-16");
}

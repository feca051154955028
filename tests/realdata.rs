//! Real photos nobody on this project made (../shared/realdata, see its README): the detector
//! must find what their sources say is there. Prints found/expected and corner errors per image.

use artuga::formats::image::read_gray;
use artuga::model::dictionary::Dictionary;
use artuga::sensing::detect::{DetectorConfig, detect};
use std::path::PathBuf;

/// The project's real photos: `$ARTUGA_REALDATA`, or `../shared/realdata` beside the checkout
/// (where the project's machines and CI keep `shared/`). Missing is a failure, not a skip.
fn realdata() -> PathBuf {
    let dir = std::env::var_os("ARTUGA_REALDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/realdata"));
    assert!(
        dir.is_dir(),
        "{} is missing: the real-photo tests need the project's shared/realdata (set ARTUGA_REALDATA to its path)",
        dir.display()
    );
    dir
}

fn dictionary(name: &str, folder: &std::path::Path) -> std::sync::Arc<Dictionary> {
    if let Some(d) = artuga::model::dictionary::builtin(name) {
        return d;
    }
    let text = std::fs::read_to_string(folder.join(name)).unwrap();
    std::sync::Arc::new(artuga::model::dictionary::format::parse_any(name, &text).unwrap())
}

/// How one image went.
struct Score {
    found: usize,
    expected: usize,
    /// Worst and mean corner distance to the source's corners (px).
    worst: f64,
    mean: f64,
    /// Mean offset of our corners from the source's, along the ray from the marker's centre
    /// (px; positive = outward).
    radial: f64,
    /// Worst corner distance once that mean radial offset is taken out (px).
    worst_residual: f64,
    /// Ids found that the source does not list.
    extra: Vec<usize>,
}

fn score(
    image: &str,
    folder: &std::path::Path,
    dict: &Dictionary,
    expected: &[(usize, [[f64; 2]; 4])],
) -> Score {
    let gray = read_gray(&folder.join(image)).unwrap();
    let found = detect(&gray, dict, &DetectorConfig::default());
    let mut used = vec![false; found.len()];
    let mut pairs = Vec::new();
    for (id, corners) in expected {
        let best = found
            .iter()
            .enumerate()
            .filter(|(i, d)| d.id == *id && !used[*i])
            .map(|(i, d)| {
                let err = (0..4)
                    .map(|k| {
                        ((d.corners[k].x - corners[k][0]).powi(2)
                            + (d.corners[k].y - corners[k][1]).powi(2))
                        .sqrt()
                    })
                    .fold(0.0, f64::max);
                (i, err)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, _)) = best {
            used[i] = true;
            pairs.push((found[i].corners, *corners));
        }
    }
    let mut errors = Vec::new();
    let mut radial = Vec::new();
    for (ours, theirs) in &pairs {
        let cx = theirs.iter().map(|p| p[0]).sum::<f64>() / 4.0;
        let cy = theirs.iter().map(|p| p[1]).sum::<f64>() / 4.0;
        for k in 0..4 {
            let (ex, ey) = (ours[k].x - theirs[k][0], ours[k].y - theirs[k][1]);
            let (rx, ry) = (theirs[k][0] - cx, theirs[k][1] - cy);
            let rn = (rx * rx + ry * ry).sqrt();
            errors.push((ex, ey, rx / rn, ry / rn));
            radial.push((ex * rx + ey * ry) / rn);
        }
    }
    let mean_radial = if radial.is_empty() {
        0.0
    } else {
        radial.iter().sum::<f64>() / radial.len() as f64
    };
    let norm = |e: &(f64, f64, f64, f64)| (e.0 * e.0 + e.1 * e.1).sqrt();
    let residual = |e: &(f64, f64, f64, f64)| {
        ((e.0 - mean_radial * e.2).powi(2) + (e.1 - mean_radial * e.3).powi(2)).sqrt()
    };
    Score {
        found: pairs.len(),
        expected: expected.len(),
        worst: errors.iter().map(norm).fold(0.0, f64::max),
        mean: if errors.is_empty() {
            0.0
        } else {
            errors.iter().map(norm).sum::<f64>() / errors.len() as f64
        },
        radial: mean_radial,
        worst_residual: errors.iter().map(residual).fold(0.0, f64::max),
        extra: found
            .iter()
            .enumerate()
            .filter(|(i, _)| !used[*i])
            .map(|(_, d)| d.id)
            .collect(),
    }
}

fn report(image: &str, s: &Score) {
    println!(
        "{image}: found {}/{}, corner error worst {:.2} px, mean {:.2} px; mean radial offset {:+.2} px, worst residual {:.2} px; unexpected ids {:?}",
        s.found, s.expected, s.worst, s.mean, s.radial, s.worst_residual, s.extra
    );
}

fn expected_markers(v: &serde_json::Value) -> Vec<(usize, [[f64; 2]; 4])> {
    v["markers"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|m| {
                    let c = m["corners"].as_array().unwrap();
                    let p = |k: usize| [c[k][0].as_f64().unwrap(), c[k][1].as_f64().unwrap()];
                    (m["id"].as_u64().unwrap() as usize, [p(0), p(1), p(2), p(3)])
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The tutorial's corners are OpenCV's *unrefined* output, rounded to integers: corners of the
/// thresholded contour, which lie about half a pixel inside the gray-level edge (OpenCV 5.1's own
/// CORNER_REFINE_SUBPIX moves them outward by 0.19–0.30 px on these photos; our edge-line
/// corners lie 0.48–0.68 px outward). So the test asserts (1) every expected marker found, no
/// other; (2) our corners lie outward of the source's by a mean of 0–1 px, as that bias
/// predicts; (3) once the mean radial offset is removed, every corner is within OpenCV's own
/// tolerance of ±1 px plus the 0.5 px rounding of the source's values.
#[test]
fn opencv_tutorial_photos_give_the_expected_markers() {
    let folder = realdata().join("opencv_contrib_aruco");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("groundtruth.json")).unwrap())
            .unwrap();
    let mut failures = Vec::new();
    for (image, v) in truth.as_object().unwrap() {
        if image.starts_with('_') || v["markers"].is_null() {
            continue;
        }
        let dict = dictionary(v["dict"].as_str().unwrap(), &folder);
        let s = score(image, &folder, &dict, &expected_markers(v));
        report(image, &s);
        if s.found != s.expected
            || !s.extra.is_empty()
            || !(0.0..=1.0).contains(&s.radial)
            || s.worst_residual > 1.5
        {
            failures.push(image.clone());
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

#[test]
fn the_diamond_photo_gives_its_twelve_markers() {
    let folder = realdata().join("opencv_contrib_aruco");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("groundtruth.json")).unwrap())
            .unwrap();
    let v = &truth["diamondmarkers.png"];
    let dict = dictionary(v["dict"].as_str().unwrap(), &folder);
    let mut expected: Vec<usize> = v["expected_id_multiset"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i.as_u64().unwrap() as usize)
        .collect();
    expected.sort();
    let gray = read_gray(&folder.join("diamondmarkers.png")).unwrap();
    let mut ids: Vec<usize> = detect(&gray, &dict, &DetectorConfig::default())
        .iter()
        .map(|d| d.id)
        .collect();
    ids.sort();
    println!(
        "diamondmarkers.png: found {:?}, expected {:?}",
        ids, expected
    );
    assert_eq!(ids, expected);
}

#[test]
fn ubiquity_photos_give_their_markers_with_subpixel_corners() {
    let folder = realdata().join("ubiquity_fiducials");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("groundtruth.json")).unwrap())
            .unwrap();
    let dict = dictionary("5x5_1000", &folder);
    let mut failures = Vec::new();
    for image in ["tag_01_d7_14cm.png", "tag_245-246_d7_14cm.png"] {
        let expected = expected_markers(&truth[image]);
        let s = score(image, &folder, &dict, &expected);
        report(image, &s);
        // The source's corners are OpenCV's sub-pixel output; ±1 px is agreement (README).
        if s.found != s.expected || s.worst > 1.0 || !s.extra.is_empty() {
            failures.push(image);
        }
    }
    let gray = read_gray(&folder.join("403.jpg")).unwrap();
    let ids: Vec<usize> = detect(&gray, &dict, &DetectorConfig::default())
        .iter()
        .map(|d| d.id)
        .collect();
    println!("403.jpg: found {ids:?}, expected [403]");
    if ids != vec![403] {
        failures.push("403.jpg");
    }
    assert!(failures.is_empty(), "{failures:?}");
}

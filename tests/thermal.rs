//! The thermal path end to end: radiometric 16-bit PNG and TIFF renders of the ArTuga kit read
//! back by `artuga detect --radiometric` with the marker's temperatures, palette-coloured
//! renders read back by `--palette`, the heat model's blur and contrast driven by the kit, and
//! the design-rule check's thermal rules.

use artuga::designs::artuga::drc::Severity;
use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::formats::palette::Palette;
use artuga::formats::radiometric::RadiometricScale;
use artuga::model::camera::{Camera, CameraFromTarget};
use artuga::model::dictionary::builtin;
use artuga::model::heat::{COUNTS_PER_KELVIN, predict};
use artuga::model::image::Gray16;
use artuga::sensing::detect::{DetectorConfig, detect};
use artuga::simulation::render::{KitTarget, Renderer, ThermalImage, ThermalOutput, ThermalScene};
use nalgebra::UnitQuaternion;
use std::path::Path;
use std::process::Command;

fn kit(params: ArtugaParams) -> Kit {
    Kit::new(&params).unwrap()
}

fn pose(distance: f64, yaw_deg: f64, tilt_deg: f64) -> CameraFromTarget {
    CameraFromTarget::frontal(0.02, -0.01, distance).rotated_in_target(
        UnitQuaternion::from_euler_angles(tilt_deg.to_radians(), yaw_deg.to_radians(), 0.2),
    )
}

fn render(kit: &Kit, scene: &ThermalScene, pose: &CameraFromTarget) -> ThermalImage {
    let target = KitTarget::new(kit);
    Renderer::new(Camera::thermal_preset())
        .unwrap()
        .thermal(&target, pose, scene, 5)
        .unwrap()
        .0
}

fn radiometric(kit: &Kit, netd_k: f64, pose: &CameraFromTarget) -> (Gray16, ThermalScene) {
    let scene = ThermalScene {
        output: ThermalOutput::Radiometric16,
        netd_k,
        ..ThermalScene::for_stack(&kit.stack, 20.0)
    };
    let ThermalImage::Radiometric(g) = render(kit, &scene, pose) else {
        panic!("16-bit output expected")
    };
    (g, scene)
}

fn write_tiff(path: &Path, g: &Gray16) {
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(g.width, g.height, g.data.clone())
        .unwrap()
        .save_with_format(path, image::ImageFormat::Tiff)
        .unwrap();
}

fn artuga(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .output()
        .unwrap()
}

/// `artuga detect --json` of one image: its detections.
fn detect_json(image: &Path, extra: &[&str]) -> Vec<serde_json::Value> {
    let path = image.to_str().unwrap();
    let mut args = vec!["detect", path, "--dict", "4x4_50", "--json"];
    args.extend_from_slice(extra);
    let out = artuga(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v[0]["detections"].as_array().unwrap().clone()
}

#[test]
fn radiometric_png_and_tiff_renders_give_the_id_and_the_scene_temperatures() {
    let dir = tempfile::tempdir().unwrap();
    let kit = kit(ArtugaParams {
        id: 7,
        ..ArtugaParams::default()
    });
    for (distance, yaw, tilt) in [(1.0, 20.0, 10.0), (2.0, -30.0, 15.0), (3.5, 10.0, -20.0)] {
        // NETD 0.04 K, the paper's Boson 640.
        let (g, scene) = radiometric(&kit, 0.04, &pose(distance, yaw, tilt));
        let png = dir.path().join(format!("r{distance}.png"));
        let tif = dir.path().join(format!("r{distance}.tif"));
        std::fs::write(&png, ThermalImage::Radiometric(g.clone()).to_png()).unwrap();
        write_tiff(&tif, &g);
        for file in [&png, &tif] {
            let found = detect_json(file, &["--radiometric", "artuga"]);
            assert_eq!(found.len(), 1, "{file:?}: {found:?}");
            assert_eq!(found[0]["id"], 7);
            let t = &found[0]["temperatures"];
            let (hot, cold) = (t["hot_c"].as_f64().unwrap(), t["cold_c"].as_f64().unwrap());
            println!(
                "{distance} m {:?}: hot {hot:.3} (truth {:.3}) cold {cold:.3} (truth {:.3})",
                file.extension().unwrap(),
                scene.hot_c,
                scene.cold_c
            );
            // Cells are read over their middle half; at a distance the gaussian tails of the
            // heat blur (σ = 0.4 × 6 mm) and of the 0.5 mm bare-aluminium inset strip (24.8 °C)
            // still reach it in the smallest (foreshortened) cells: the hot cells read 0.02 K
            // low at 1 m, 0.13 K at 2 m, 0.39 K at 3.5 m (cold: 0.00 / 0.01 / 0.08 K high).
            // 0.5 K (1.2 % of the 42.6 K contrast) bounds that with the 0.01 K quantisation and
            // the NETD noise (0.04 K per pixel, averaged over 9 × ≥ 8 samples).
            assert!(
                (hot - scene.hot_c).abs() < 0.5,
                "hot {hot} vs {}",
                scene.hot_c
            );
            assert!(
                (cold - scene.cold_c).abs() < 0.5,
                "cold {cold} vs {}",
                scene.cold_c
            );
            let contrast = t["contrast_k"].as_f64().unwrap();
            assert!((contrast - (hot - cold)).abs() < 1e-9);
        }
    }
}

#[test]
fn a_low_resolution_tlinear_frame_reads_with_its_own_scale() {
    // The same render re-quantised to 0.1 K per count (FLIR TLinear low resolution).
    let dir = tempfile::tempdir().unwrap();
    let kit = kit(ArtugaParams::default());
    let (g, scene) = radiometric(&kit, 0.04, &pose(1.5, 15.0, 10.0));
    let coarse = Gray16 {
        data: g
            .data
            .iter()
            .map(|&c| (f64::from(c) / 10.0).round() as u16)
            .collect(),
        ..g
    };
    let png = dir.path().join("coarse.png");
    std::fs::write(&png, ThermalImage::Radiometric(coarse).to_png()).unwrap();
    let found = detect_json(&png, &["--radiometric", "flir-tlinear-0.1"]);
    assert_eq!(found.len(), 1);
    let hot = found[0]["temperatures"]["hot_c"].as_f64().unwrap();
    // 0.1 K counts: ±0.05 K rounding per pixel, mostly averaged out over the cells: 0.06 K.
    assert!(
        (hot - scene.hot_c).abs() < 0.06,
        "hot {hot} vs {}",
        scene.hot_c
    );
    // The linear form of the same scale reads the same.
    let again = detect_json(&png, &["--radiometric", "linear:0.1:0"]);
    assert_eq!(again, found);
}

#[test]
fn a_small_marker_a_few_hundred_counts_deep_is_found_in_a_16_bit_frame() {
    // At 6 m the plate covers ~35 × 35 px (0.4 % of the 640 × 512 frame); a 1 %/99 %
    // percentile stretch maps its cork and tape to the same level, the detector's tail stretch
    // keeps them apart. A hot spot (a 3 × 3 px lamp at 150 °C) must not set the range. The
    // radiometric view (with a scale) and a plain 16-bit file (no scale) both read it.
    let kit = kit(ArtugaParams::default());
    let scale = RadiometricScale::parse("artuga").unwrap();
    let dict = builtin("4x4_50").unwrap();
    let mut found_tail = Vec::new();
    let mut found_plain = Vec::new();
    for distance in [4.0, 5.0, 6.0, 7.0] {
        let (mut g, _) = radiometric(&kit, 0.04, &pose(distance, 10.0, 10.0));
        for y in 10..13 {
            for x in 10..13 {
                g.data[y * 640 + x] = ((150.0 + 273.15) * COUNTS_PER_KELVIN) as u16;
            }
        }
        let tail = artuga::formats::radiometric::detector_view(&g, &scale);
        let frame = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
            g.width,
            g.height,
            g.data.clone(),
        )
        .unwrap();
        let plain = artuga::formats::image::from_dynamic(image::DynamicImage::ImageLuma16(frame));
        let ids = |gray| {
            detect(gray, &dict, &DetectorConfig::default())
                .iter()
                .map(|d| d.id)
                .collect::<Vec<_>>()
        };
        found_tail.push(ids(&tail));
        found_plain.push(ids(&plain));
    }
    println!("radiometric view: {found_tail:?}; plain 16-bit file: {found_plain:?}");
    assert!(found_tail.iter().all(|ids| ids == &[0]), "{found_tail:?}");
    assert!(found_plain.iter().all(|ids| ids == &[0]), "{found_plain:?}");
}

#[test]
fn palette_coloured_renders_are_read_back_with_their_palette() {
    let dir = tempfile::tempdir().unwrap();
    let kit = kit(ArtugaParams {
        id: 23,
        ..ArtugaParams::default()
    });
    let p = pose(1.8, -25.0, 20.0);
    for palette in [
        Palette::Ironbow,
        Palette::Jet,
        Palette::BlackHot,
        Palette::WhiteHot,
    ] {
        let scene = ThermalScene {
            palette,
            netd_k: 0.04,
            ..ThermalScene::for_stack(&kit.stack, 20.0)
        };
        let image = render(&kit, &scene, &p);
        assert_eq!(
            matches!(image, ThermalImage::Colour(_)),
            !palette.is_gray(),
            "{palette:?}"
        );
        let path = dir.path().join(format!("{}.png", palette.name()));
        std::fs::write(&path, image.to_png()).unwrap();
        let found = detect_json(&path, &["--palette", palette.name()]);
        let ids: Vec<_> = found.iter().map(|d| d["id"].clone()).collect();
        assert_eq!(ids, vec![serde_json::json!(23)], "{palette:?}");
        // Read through its palette, the marker is never an inverted one (hot is white).
        assert_eq!(found[0]["inverted"], false, "{palette:?}");
    }
    // Without --palette a black-hot render holds no ordinary marker (it is inverted).
    let found = detect_json(&dir.path().join("black-hot.png"), &[]);
    assert!(found.is_empty(), "{found:?}");
}

#[test]
fn the_palette_levels_of_a_render_are_its_white_hot_levels() {
    // One table serves the renderer and the reader: an ironbow render read back through the
    // ironbow palette equals the white-hot render, pixel for pixel.
    let kit = kit(ArtugaParams::default());
    let p = pose(1.2, 30.0, -10.0);
    let base = ThermalScene {
        netd_k: 0.04,
        ..ThermalScene::for_stack(&kit.stack, 20.0)
    };
    let ThermalImage::Display(white) = render(&kit, &base, &p) else {
        panic!("gray expected")
    };
    for palette in [Palette::Ironbow, Palette::Jet] {
        let ThermalImage::Colour(rgb) = render(
            &kit,
            &ThermalScene {
                palette,
                ..base.clone()
            },
            &p,
        ) else {
            panic!("colour expected")
        };
        assert_eq!(palette.levels(&rgb.data), white.data, "{palette:?}");
    }
}

fn error_line(args: &[&str]) -> String {
    let out = artuga(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

#[test]
fn bad_thermal_flags_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let img = dir.path().join("x.png");
    std::fs::write(
        &img,
        artuga::model::image::Gray8::filled(16, 16, 9).to_png(),
    )
    .unwrap();
    let img = img.to_str().unwrap();
    let base = ["detect", img, "--dict", "4x4_50"];
    let with = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend_from_slice(extra);
        error_line(&a)
    };
    let e = with(&["--palette", "hot-pink"]);
    assert!(
        e.contains(
            "palette: 'hot-pink' is not a palette; allowed: white-hot, black-hot, ironbow, jet"
        ),
        "{e}"
    );
    for bad in [
        "linear:0.01",
        "linear:abc:0",
        "linear:0:0",
        "kelvin",
        "linear:0.01:0:0",
    ] {
        let e = with(&["--radiometric", bad]);
        assert!(
            e.starts_with(&format!("error: radiometric: '{bad}'")),
            "{e}"
        );
        assert!(e.contains("linear:K_PER_COUNT:OFFSET_K"), "{e}");
    }
    let e = with(&["--radiometric", "artuga", "--palette", "ironbow"]);
    assert!(e.contains("not both"), "{e}");
}

#[test]
fn an_8_bit_image_is_refused_as_a_radiometric_frame() {
    let dir = tempfile::tempdir().unwrap();
    let img = dir.path().join("eight.png");
    std::fs::write(
        &img,
        artuga::model::image::Gray8::filled(16, 16, 9).to_png(),
    )
    .unwrap();
    let out = artuga(&[
        "detect",
        img.to_str().unwrap(),
        "--dict",
        "4x4_50",
        "--radiometric",
        "artuga",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("a radiometric image must be 16-bit gray"),
        "{err}"
    );
    // One image, one line: its own error, no summary after it.
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// `render thermal --design manifest.json` of a kit renders that kit's stack: a thinner cork
/// layer lets its surface run warmer (closer to the bed), so the frame is brighter.
#[test]
fn a_rendered_kit_design_uses_the_kits_own_stack() {
    let dir = tempfile::tempdir().unwrap();
    let mut means = Vec::new();
    for mm in ["3mm", "12mm"] {
        let kit_dir = dir.path().join(mm);
        let made = artuga(&[
            "make",
            "artuga",
            "--cork-thickness",
            mm,
            "--aluminium-thickness",
            mm,
            "--format",
            "svg",
            "--out",
            kit_dir.to_str().unwrap(),
        ]);
        assert!(
            made.status.success(),
            "{}",
            String::from_utf8_lossy(&made.stderr)
        );
        let png = dir.path().join(format!("{mm}.png"));
        let out = artuga(&[
            "render",
            "thermal",
            "--design",
            kit_dir.join("manifest.json").to_str().unwrap(),
            "--distance",
            "1",
            "--out",
            png.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let img = image::open(&png).unwrap().to_luma8();
        let mean = img.pixels().map(|p| f64::from(p.0[0])).sum::<f64>() / img.len() as f64;
        means.push(mean);
    }
    // Measured 34.25 and 30.37 DN (the same 32.14 for both before the stack was read): the
    // cork covers about a third of the marker; a 1 DN gap is far beyond rounding.
    assert!(means[0] > means[1] + 1.0, "{means:?}");
}

/// The 10-90 % width (px) of the first rising edge from `from` along a row of a 16-bit frame.
fn edge_width_px(g: &Gray16, row: usize, from: usize, to: usize) -> f64 {
    let line: Vec<f64> = (from..to)
        .map(|x| f64::from(g.data[row * g.width as usize + x]))
        .collect();
    let (lo, hi) = (line[0], line[line.len() - 1]);
    let cross = |level: f64| {
        let target = lo + level * (hi - lo);
        let i = line.iter().position(|&v| v >= target).unwrap();
        let (a, b) = (line[i - 1], line[i]);
        (i - 1) as f64 + (target - a) / (b - a)
    };
    cross(0.9) - cross(0.1)
}

#[test]
fn the_edge_blur_is_about_one_cork_thickness_and_the_contrast_follows_the_kit() {
    // Frontal at 0.5 m (fx = 686 px): one cork thickness is 6 mm = 8.2 px, 3 mm = 4.1 px.
    let camera = Camera::thermal_preset();
    let z = 0.5;
    let mut widths = Vec::new();
    for cork in ["6mm", "3mm"] {
        // No tape inset, so the quiet zone's tape meets the cork with no strip of bare
        // aluminium (which reads cold) between them: a clean step for the blur to widen.
        let kit = kit(ArtugaParams {
            cork_thickness: cork.into(),
            aluminium_thickness: cork.into(),
            tape_inset: "0mm".into(),
            ..ArtugaParams::default()
        });
        let (g, scene) = radiometric(&kit, 0.0, &CameraFromTarget::frontal(0.0, 0.0, z));
        // Along the image's middle row, the left quiet zone (hot tape) meets the black border
        // (cold cork): find the falling edge by reading it right to left.
        let cell_px = kit.plate.cell_mm / 1000.0 * camera.fx / z;
        let border_x = camera.cx - 3.0 * cell_px;
        let row = camera.cy.round() as usize;
        let mirrored = Gray16 {
            width: g.width,
            height: g.height,
            data: g
                .data
                .chunks(g.width as usize)
                .flat_map(|r| r.iter().rev().copied())
                .collect(),
        };
        let x_m = g.width as f64 - 1.0 - border_x;
        let w = edge_width_px(
            &mirrored,
            row,
            (x_m - cell_px / 2.0) as usize,
            (x_m + cell_px / 2.0) as usize,
        );
        let thickness_px = scene.cork_thickness_mm / 1000.0 * camera.fx / z;
        println!("cork {cork}: edge 10-90 % {w:.2} px, one thickness {thickness_px:.2} px");
        // σ = 0.4 L gives 2.563 σ = 1.025 L; 10 % allows the 4 × 4 supersampling's box and the
        // quantisation of the crossings.
        assert!(
            (w / thickness_px - 1.025).abs() < 0.1,
            "{w} vs {thickness_px}"
        );
        widths.push((w, scene.hot_c - scene.cold_c));
    }
    // Thinner cork: sharper edges, less contrast (SENSORS.md).
    assert!(
        widths[1].0 < widths[0].0 && widths[1].1 < widths[0].1,
        "{widths:?}"
    );
    // The kit's scene is the prediction at its bed and ambient.
    let k = kit(ArtugaParams::default());
    let p = predict(90.0, 20.0, 6.0, 6.0, 0.2);
    let s = ThermalScene::for_stack(&k.stack, 20.0);
    assert_eq!((s.hot_c, s.cold_c), (p.tape_apparent_c, p.cork_apparent_c));
}

fn rules(p: &ArtugaParams) -> Vec<(&'static str, Severity)> {
    kit(p.clone())
        .findings
        .iter()
        .map(|f| (f.rule, f.severity))
        .collect()
}

#[test]
fn drc_warns_when_the_thermal_contrast_is_below_ten_netds() {
    let ok = ArtugaParams::default();
    assert!(!rules(&ok).iter().any(|r| r.0 == "thermal-contrast"));
    // A bed 0.5 K above ambient: 0.30 K of contrast, below 10 × 0.04 K.
    let lukewarm = ArtugaParams {
        bed_temperature: 20.5,
        ..ArtugaParams::default()
    };
    assert!(rules(&lukewarm).contains(&("thermal-contrast", Severity::Warning)));
    // A 1 K bed rise (0.60 K) passes with the Boson's NETD, not with a 0.1 K camera.
    let warm = ArtugaParams {
        bed_temperature: 21.0,
        ..ArtugaParams::default()
    };
    assert!(!rules(&warm).iter().any(|r| r.0 == "thermal-contrast"));
    let noisy = ArtugaParams {
        camera_netd: 0.1,
        ..warm
    };
    assert!(rules(&noisy).contains(&("thermal-contrast", Severity::Warning)));
}

#[test]
fn drc_refuses_a_bed_not_above_ambient() {
    let p = ArtugaParams {
        bed_temperature: 25.0,
        ambient_temperature: 25.0,
        ..ArtugaParams::default()
    };
    let found = rules(&p);
    assert!(
        found.contains(&("bed-ambient", Severity::Error)),
        "{found:?}"
    );
    assert!(!found.iter().any(|r| r.0 == "thermal-contrast"));
    assert!(
        !rules(&ArtugaParams::default())
            .iter()
            .any(|r| r.0 == "bed-ambient")
    );
}

#[test]
fn make_artuga_reports_the_thermal_findings_and_the_prediction() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("k");
    let out = artuga(&[
        "make",
        "artuga",
        "--bed-temperature",
        "24",
        "--camera-netd",
        "0.5",
        "--format",
        "svg",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("drc warning thermal-contrast: predicted thermal contrast"),
        "{err}"
    );
    let drc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("drc.json")).unwrap()).unwrap();
    assert!(drc.to_string().contains("thermal-contrast"), "{drc}");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("manifest.json")).unwrap()).unwrap();
    let design = &manifest["designs"][0];
    assert!(design["findings"].to_string().contains("thermal-contrast"));
    let p = &design["parameters"];
    assert_eq!(p["camera_netd_k"], 0.5);
    let predicted = predict(24.0, 20.0, 6.0, 6.0, 0.2);
    let contrast = p["thermal_prediction"]["contrast_k"].as_f64().unwrap();
    assert!((contrast - predicted.contrast_k).abs() < 1e-9);
    // Bed at ambient: an error, nothing written.
    let refused = artuga(&[
        "make",
        "artuga",
        "--bed-temperature",
        "15",
        "--ambient-temperature",
        "18",
        "--out",
        dir.path().join("no").to_str().unwrap(),
    ]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("design rule bed-ambient"));
    assert!(!dir.path().join("no").exists());
    // Out-of-range kit fields are one-line errors naming the field.
    for (flag, value, field) in [
        ("--camera-netd", "0", "camera-netd"),
        ("--ambient-temperature", "99", "ambient-temperature"),
    ] {
        let e = error_line(&[
            "make",
            "artuga",
            flag,
            value,
            "--out",
            dir.path().join("x").to_str().unwrap(),
        ]);
        assert!(e.contains(&format!("{field}: ")), "{e}");
    }
}

/// `artuga render thermal --kit --sun W --wind V` renders the kit outdoors by the heat model
/// (`model::heat::predict_in`, the error budget's outdoors term): the sun warms the ground
/// around the kit (air + 0.02 K per W/m2: 20 -> 38 °C at 900 W/m2) and the black cork far more
/// than the white tape, so the frame's median (the ground) rises and the marker, its contrast
/// lower, is still read at 3 m. The flags are refused, one line each, where they do not apply.
#[test]
fn a_kit_rendered_in_the_sun_reads_the_warmer_ground_and_is_still_found() {
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    // `render thermal --kit --distance 3 --out NAME EXTRA…`: its exit and stderr, and the path.
    let run = |name: &str, extra: &[&str]| {
        let path = out(name);
        let mut args = vec![
            "render",
            "thermal",
            "--kit",
            "--distance",
            "3",
            "--out",
            &path,
        ];
        args.extend_from_slice(extra);
        (artuga(&args), path)
    };
    let render = |name: &str, extra: &[&str]| {
        let (o, path) = run(name, extra);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        path
    };
    let median = |path: &str| {
        let g = artuga::formats::image::read_gray(Path::new(path)).unwrap();
        let mut v: Vec<u8> = g.data.clone();
        v.sort_unstable();
        v[v.len() / 2]
    };
    let lab = render("lab.png", &[]);
    let sun = render("sun.png", &["--sun", "900", "--wind", "2"]);
    assert!(
        median(&sun) > median(&lab) + 20,
        "ground level {} in the sun against {} in the lab",
        median(&sun),
        median(&lab)
    );
    for path in [&lab, &sun] {
        let found = detect_json(Path::new(path), &[]);
        assert!(found.iter().any(|d| d["id"] == 0), "{path}: {found:?}");
    }
    for (extra, needle) in [
        (&["--sun", "2000"][..], "sun: 2000; allowed: 0..=1400 W/m2"),
        (&["--wind=-1"][..], "wind: -1; allowed: 0..=40 m/s"),
    ] {
        let (o, path) = run("bad.png", extra);
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(e.contains(needle), "{e}");
        assert!(!Path::new(&path).exists());
    }
    // Where they do not apply: a visual render, a printed marker's thermal render.
    let path = out("bad.png");
    for (line, needle) in [
        (
            "render visual --kit",
            "sun: does not apply to render visual",
        ),
        ("render thermal", "sun: applies to a kit's thermal render"),
    ] {
        let mut args: Vec<&str> = line.split(' ').collect();
        args.extend(["--distance", "3", "--sun", "900", "--out", &path]);
        let e = error_line(&args);
        assert!(e.contains(needle), "{e}");
    }
    assert!(!Path::new(&path).exists());
}

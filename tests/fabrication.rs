//! The ArTuga kit's geometry: exact tiling, no vertex-only contacts, kerf compensation, the
//! design-rule check (one crafted bad design per rule), and bad input through the binary.

use artuga::designs::artuga::drc::Severity;
use artuga::designs::artuga::pieces::{Material, Piece, region_contains};
use artuga::designs::artuga::{ArtugaParams, Kit, polygon};
use artuga::model::geometry::{Point, Region};
use std::process::Command;

fn params(dict: &str, id: usize, size: &str) -> ArtugaParams {
    ArtugaParams {
        dict: dict.into(),
        id,
        size: size.into(),
        ..ArtugaParams::default()
    }
}

fn plate_pieces(kit: &Kit) -> Vec<&Piece> {
    kit.layer(Material::Aluminium)
        .pieces
        .iter()
        .chain(kit.layer(Material::Cork).pieces.iter())
        .collect()
}

/// Bounding box of a region grown by `m`.
fn near(region: &Region, p: Point, m: f64) -> bool {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for q in &region.outer {
        x0 = x0.min(q.x);
        y0 = y0.min(q.y);
        x1 = x1.max(q.x);
        y1 = y1.max(q.y);
    }
    p.x >= x0 - m && p.x <= x1 + m && p.y >= y0 - m && p.y <= y1 + m
}

/// Around every vertex of every piece, walks a tiny circle and names the piece under each
/// sample. A contour touches another (or itself) only at that vertex when one piece shows up
/// in two separate arcs, or when two different pieces of one material both reach the vertex
/// (pieces of one material that shared an edge would be one piece).
fn vertex_only_contacts(pieces: &[&Piece]) -> Vec<String> {
    const SAMPLES: usize = 16;
    let eps = 1e-4;
    let mut problems = Vec::new();
    for piece in pieces {
        for ring in std::iter::once(&piece.region.outer).chain(piece.region.holes.iter()) {
            for &v in ring {
                let around: Vec<&Piece> = pieces
                    .iter()
                    .copied()
                    .filter(|p| near(&p.region, v, 2.0 * eps))
                    .collect();
                let labels: Vec<Option<String>> = (0..SAMPLES)
                    .map(|k| {
                        let a = (k as f64 + 0.5) * std::f64::consts::TAU / SAMPLES as f64;
                        let s = Point::new(v.x + eps * a.cos(), v.y + eps * a.sin());
                        around
                            .iter()
                            .find(|p| region_contains(&p.region, s))
                            .map(|p| p.code())
                    })
                    .collect();
                let mut runs: Vec<Option<String>> = Vec::new();
                for l in &labels {
                    if runs.last() != Some(l) {
                        runs.push(l.clone());
                    }
                }
                if runs.len() > 1 && runs.first() == runs.last() {
                    runs.pop();
                }
                let named: Vec<&String> = runs.iter().flatten().collect();
                for (i, a) in named.iter().enumerate() {
                    if named[i + 1..].contains(a) {
                        problems.push(format!("{a} touches itself at ({:.3}, {:.3})", v.x, v.y));
                    }
                    for b in &named[i + 1..] {
                        if a != b && a[..2] == b[..2] {
                            problems.push(format!(
                                "{a} and {b} touch only at ({:.3}, {:.3})",
                                v.x, v.y
                            ));
                        }
                    }
                }
            }
        }
    }
    problems
}

#[test]
fn pieces_tile_the_plate_exactly_without_vertex_only_contacts_for_every_id() {
    let mut checked = 0;
    let mut islands = 0;
    for dict in ["4x4_50", "5x5_100", "6x6_250", "aruco_original"] {
        let d = artuga::model::dictionary::builtin(dict).unwrap();
        for id in 0..d.len() {
            let kit = Kit::new(&params(dict, id, "220mm")).unwrap();
            let e = kit.plate.size_mm.0;
            let pieces = plate_pieces(&kit);
            let regions: Vec<Region> = pieces.iter().map(|p| p.region.clone()).collect();
            let sum: f64 = regions.iter().map(Region::area).sum();
            let union = polygon::union(&regions, &[]);
            // The tolerance, 1e-6 mm² (areas are of order 1e5 mm²).
            assert!(
                (sum - e * e).abs() < 1e-6,
                "{dict} {id}: pieces add up to {sum}, plate {}",
                e * e
            );
            assert!(
                (polygon::area(&union) - e * e).abs() < 1e-6,
                "{dict} {id}: union {}",
                polygon::area(&union)
            );
            // Union = the square: one region, no holes, four corners; sum = union ⇒ no overlap.
            assert_eq!(union.len(), 1, "{dict} {id}");
            assert!(union[0].holes.is_empty(), "{dict} {id}");
            assert_eq!(union[0].outer.len(), 4, "{dict} {id}: {:?}", union[0].outer);
            let problems = vertex_only_contacts(&pieces);
            assert!(problems.is_empty(), "{dict} {id}: {problems:?}");
            islands += kit.layer(Material::Cork).pieces.len().saturating_sub(1);
            checked += 1;
        }
    }
    assert_eq!(checked, 50 + 100 + 250 + 1024);
    assert!(
        islands > 0,
        "some codes have cork islands, which must be pieces of their own"
    );
}

#[test]
fn a_cork_island_is_its_own_piece_with_its_cells() {
    // Find a 4x4_50 code whose cork has an island (FABRICATION.md: 7 of 50 codes).
    let island = (0..50)
        .map(|id| Kit::new(&params("4x4_50", id, "220mm")).unwrap())
        .find(|k| k.layer(Material::Cork).pieces.len() > 1)
        .expect("4x4_50 has codes with islands");
    let cork = &island.layer(Material::Cork).pieces;
    assert_eq!(cork[0].number, 1);
    assert!(cork[1..].iter().all(|p| {
        !p.cells.is_empty()
            && p.cells
                .iter()
                .all(|&(r, c)| (1..5).contains(&r) && (1..5).contains(&c))
    }));
}

#[test]
fn kerf_compensated_pieces_shrink_back_to_nominal_within_10_micrometres() {
    let mut p = params("4x4_50", 7, "220mm");
    p.kerf_cork = Some("0.3mm".into());
    p.kerf_aluminium = Some("0.1mm".into());
    let kit = Kit::new(&p).unwrap();
    for (material, kerf) in [(Material::Cork, 0.3), (Material::Aluminium, 0.1)] {
        let layer = kit.layer(material);
        for (piece, cut) in layer.pieces.iter().zip(&layer.cut) {
            let back = polygon::offset(cut, -kerf / 2.0);
            assert_eq!(back.len(), 1, "{}", piece.code());
            let nominal: Vec<Point> = std::iter::once(&piece.region.outer)
                .chain(&piece.region.holes)
                .flatten()
                .copied()
                .collect();
            let got: Vec<Point> = std::iter::once(&back[0].outer)
                .chain(&back[0].holes)
                .flatten()
                .copied()
                .collect();
            // Every vertex of each within 0.01 mm of a vertex of the other (the tolerance).
            for (a, b) in [(&nominal, &got), (&got, &nominal)] {
                for v in a.iter() {
                    let d = b.iter().map(|w| (v - w).norm()).fold(f64::MAX, f64::min);
                    assert!(
                        d < 0.01,
                        "{}: vertex {v:?} is {d} mm from the other outline",
                        piece.code()
                    );
                }
            }
            assert!(
                cut.iter().map(Region::area).sum::<f64>() > piece.region.area(),
                "parts grow"
            );
        }
    }
}

#[test]
fn fit_shrinks_aluminium_and_the_tape_stays_inside_its_aluminium() {
    let mut p = params("4x4_50", 3, "220mm");
    p.fit = "0.1mm".into();
    let kit = Kit::new(&p).unwrap();
    let al = kit.layer(Material::Aluminium);
    for (piece, cut) in al.pieces.iter().zip(&al.cut) {
        assert!(polygon::area(cut) < piece.region.area());
    }
    let tape: Vec<Region> = kit
        .layer(Material::Tape)
        .pieces
        .iter()
        .map(|p| p.region.clone())
        .collect();
    let cork: Vec<Region> = kit
        .layer(Material::Cork)
        .pieces
        .iter()
        .map(|p| p.region.clone())
        .collect();
    assert!(
        polygon::area(&polygon::intersection(&tape, &cork)) < 1e-9,
        "tape never overlaps cork"
    );
    for t in &kit.layer(Material::Tape).pieces {
        let (y0, y1) = artuga::designs::artuga::pieces::y_range(&t.region);
        assert!(y1 - y0 <= 100.0 + 1e-9, "strips no wider than the roll");
    }
}

fn rules(p: &ArtugaParams) -> Vec<(&'static str, Severity)> {
    Kit::new(p)
        .unwrap()
        .findings
        .iter()
        .map(|f| (f.rule, f.severity))
        .collect()
}

#[test]
fn the_default_kit_passes_with_only_notes_about_tape_strips() {
    let found = rules(&ArtugaParams::default());
    assert!(!found.is_empty());
    assert!(
        found.iter().all(|r| *r == ("tape-roll", Severity::Note)),
        "{found:?}"
    );
}

#[test]
fn drc_flags_cells_below_the_minimum_feature() {
    let mut p = params("4x4_50", 0, "5mm");
    p.tape_inset = "0.1mm".into();
    assert!(rules(&p).contains(&("min-feature", Severity::Error)));
}

#[test]
fn drc_flags_cells_below_twice_the_kerf() {
    let mut p = params("4x4_50", 0, "12mm");
    p.kerf_cork = Some("1.2mm".into());
    assert!(rules(&p).contains(&("kerf-feature", Severity::Error)));
}

#[test]
fn drc_flags_a_plate_larger_than_the_bed() {
    let p = ArtugaParams {
        bed: "235x235mm".into(),
        ..ArtugaParams::default()
    };
    assert!(rules(&p).contains(&("bed-size", Severity::Error)));
}

#[test]
fn drc_notes_tape_wider_than_the_roll() {
    let mut p = params("4x4_50", 0, "60mm");
    assert!(
        !rules(&p).iter().any(|r| r.0 == "tape-roll"),
        "80 mm plate, 100 mm roll"
    );
    p.tape_roll_width = "50mm".into();
    assert!(rules(&p).contains(&("tape-roll", Severity::Note)));
}

#[test]
fn drc_warns_about_uncovered_aluminium() {
    let p = ArtugaParams {
        tape_inset: "5mm".into(),
        ..ArtugaParams::default()
    };
    assert!(rules(&p).contains(&("bare-aluminium", Severity::Warning)));
}

#[test]
fn drc_flags_a_bed_too_hot_for_cork() {
    let mut p = ArtugaParams {
        bed_temperature: 102.0,
        ..ArtugaParams::default()
    };
    assert!(rules(&p).contains(&("bed-temperature", Severity::Warning)));
    p.bed_temperature = 110.0;
    assert!(rules(&p).contains(&("bed-temperature", Severity::Error)));
}

#[test]
fn drc_warns_when_the_top_is_not_flush() {
    let p = ArtugaParams {
        aluminium_thickness: "5mm".into(),
        ..ArtugaParams::default()
    };
    assert!(rules(&p).contains(&("flush", Severity::Warning)));
}

#[test]
fn drc_warns_about_pieces_below_the_minimum_feature() {
    // 12 mm marker: 2 mm cells; a 0.6 mm tape inset leaves 0.8 mm tape pieces.
    let mut p = params("4x4_50", 0, "12mm");
    p.tape_inset = "0.6mm".into();
    assert!(rules(&p).contains(&("small-piece", Severity::Warning)));
}

fn artuga_bin(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_artuga"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Exit code 2, one line on stderr naming `field`, nothing written.
fn refused(args: &[&str], field: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut all = vec!["make", "artuga"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", "k"]);
    let out = artuga_bin(dir.path(), &all);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    assert!(
        stderr.contains(&format!("{field}:")),
        "{args:?}: '{field}:' not in {stderr}"
    );
    assert!(!dir.path().join("k").exists(), "{args:?} wrote files");
}

#[test]
fn bad_kit_input_is_refused_with_the_field_named() {
    refused(&["--kerf-cork", "-0.3mm"], "kerf-cork");
    refused(&["--kerf-aluminium", "7mm"], "kerf-aluminium");
    refused(&["--fit", "20mm"], "fit");
    refused(&["--tape-inset", "19mm"], "tape-inset");
    refused(&["--cork-thickness", "0mm"], "cork-thickness");
    refused(&["--aluminium-thickness", "-6mm"], "aluminium-thickness");
    refused(&["--sheet", "200x200mm"], "sheet");
    refused(&["--bed", "200x200mm"], "bed");
    refused(&["--bed-temperature", "120"], "bed-temperature");
    refused(&["--format", "svg,obj"], "format");
}

#[test]
fn strict_turns_warnings_into_errors() {
    let dir = tempfile::tempdir().unwrap();
    let loose = artuga_bin(
        dir.path(),
        &[
            "make",
            "artuga",
            "--aluminium-thickness",
            "5mm",
            "--format",
            "svg",
            "--out",
            "a",
        ],
    );
    assert!(loose.status.success());
    assert!(String::from_utf8_lossy(&loose.stderr).contains("drc warning flush"));
    let strict = artuga_bin(
        dir.path(),
        &[
            "make",
            "artuga",
            "--aluminium-thickness",
            "5mm",
            "--strict",
            "--out",
            "b",
        ],
    );
    assert_eq!(strict.status.code(), Some(2));
    assert!(!dir.path().join("b").exists());
}

#[test]
fn the_kit_writes_every_file_and_the_template_matches_the_flags() {
    let dir = tempfile::tempdir().unwrap();
    let out = artuga_bin(dir.path(), &["make", "artuga", "--out", "k"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in [
        "aluminium.svg",
        "aluminium.dxf",
        "cork.svg",
        "cork.dxf",
        "tape.svg",
        "tape.dxf",
        "labels.svg",
        "cork-sheet1.dxf",
        "aluminium-sheet1.svg",
        "artuga-kit.pdf",
        "aluminium.stl",
        "cork.stl",
        "tape.stl",
        "bed.stl",
        "assembly.stl",
        "bom.json",
        "drc.json",
        "manifest.json",
        "preview-visual.png",
        "preview-thermal.png",
        "preview-lidar.png",
    ] {
        assert!(dir.path().join("k").join(name).is_file(), "{name}");
    }
    let template = format!(
        "{}/templates/artuga-kit-220.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let from_template = artuga_bin(dir.path(), &["make", "--config", &template, "--out", "t"]);
    assert!(
        from_template.status.success(),
        "{}",
        String::from_utf8_lossy(&from_template.stderr)
    );
    for name in ["cork.dxf", "artuga-kit.pdf", "assembly.stl", "bom.json"] {
        assert_eq!(
            std::fs::read(dir.path().join("k").join(name)).unwrap(),
            std::fs::read(dir.path().join("t").join(name)).unwrap(),
            "{name}"
        );
    }
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("k/manifest.json")).unwrap())
            .unwrap();
    let files = manifest["files"].as_array().unwrap();
    assert!(files.iter().any(|f| f["path"] == "cork.dxf"
        && f["role"] == "cut"
        && f["material"] == "cork"
        && f["units"] == "mm"));
    assert!(
        files
            .iter()
            .any(|f| f["path"] == "assembly.stl" && f["role"] == "model")
    );
}

//! A design read back from the `manifest.json` that `artuga make` wrote: what `artuga render`
//! renders. A manifest lists its designs (`designs[].kind`: `marker`, `artuga`, `board`,
//! `array`; the default kit's holds all four) with the parameters they were made with.

use super::array::{ArraySpec, MarkerSpec};
use super::artuga::ArtugaParams;
use super::board::CircleBoard;
use super::board::make::BoardParams;
use crate::error::Error;
use serde::Deserialize;

/// The design kinds a manifest can hold, as its `designs[].kind` names them.
pub const KINDS: [&str; 4] = ["marker", "artuga", "board", "array"];

/// One design of a manifest, rebuilt from its parameters.
#[derive(Debug, Clone)]
pub enum ManifestDesign {
    /// A printed marker.
    Marker(ArtugaParams),
    /// The ArTuga fabrication kit (the marker and its as-built stack).
    Artuga(ArtugaParams),
    /// The circle calibration board.
    Board(CircleBoard),
    /// A grid calibration board (checkerboard, AprilGrid, ChArUco), with its kit's parameters
    /// when the manifest has them.
    GridBoard(Box<BoardParams>),
    /// The spatial marker array.
    Array(ArraySpec),
}

#[derive(Debug, Deserialize)]
struct Entry {
    kind: String,
    #[serde(default)]
    parameters: serde_json::Value,
}

#[derive(Debug, Deserialize)]
struct Manifest {
    designs: Vec<Entry>,
}

#[derive(Debug, Deserialize)]
struct BoardEntry {
    cols: usize,
    rows: usize,
    spacing_mm: f64,
    diameter_mm: f64,
    margin_mm: f64,
}

/// A grid board's entry: the pattern's numbers and, when its kit was made, the kit's.
#[derive(Debug, Deserialize)]
struct GridBoardEntry {
    pattern: String,
    #[serde(default)]
    squares: Option<[usize; 2]>,
    #[serde(default)]
    square_mm: Option<f64>,
    #[serde(default)]
    tags: Option<[usize; 2]>,
    #[serde(default)]
    tag_mm: Option<f64>,
    #[serde(default)]
    tag_spacing: Option<f64>,
    #[serde(default)]
    marker_mm: Option<f64>,
    #[serde(default)]
    dictionary: Option<String>,
    #[serde(default)]
    legacy: bool,
    margin_mm: f64,
    #[serde(default)]
    kit: Option<GridKitEntry>,
}

/// A grid board's kit in its manifest entry.
#[derive(Debug, Deserialize)]
struct GridKitEntry {
    tape: bool,
    #[serde(default)]
    tape_inset_mm: Option<f64>,
    #[serde(default)]
    tape_thickness_mm: Option<f64>,
    #[serde(default)]
    tape_roll_width_mm: Option<f64>,
    kerf_cork_mm: f64,
    kerf_cork_compensated: bool,
    kerf_aluminium_mm: f64,
    kerf_aluminium_compensated: bool,
    fit_mm: f64,
    cork_thickness_mm: f64,
    aluminium_thickness_mm: f64,
    bed_mm: [f64; 2],
    bed_temperature_c: f64,
    ambient_temperature_c: f64,
    #[serde(default)]
    camera_netd_k: Option<f64>,
    sheet_mm: [f64; 2],
    min_feature_mm: f64,
}

impl GridBoardEntry {
    /// The `make board` parameters that make this board (and its kit) again.
    fn params(self) -> BoardParams {
        let mm = |v: f64| format!("{v}mm");
        let grid = |g: [usize; 2]| format!("{}x{}", g[0], g[1]);
        let charuco = self.pattern == "charuco";
        let mut p = BoardParams {
            marker: self.marker_mm.map(mm),
            dict: self.dictionary.filter(|_| charuco),
            legacy: self.legacy,
            pattern: self.pattern,
            squares: self.squares.map(grid),
            square: self.square_mm.map(mm),
            tags: self.tags.map(grid),
            tag: self.tag_mm.map(mm),
            spacing: self.tag_spacing.map(|s| s.to_string()),
            margin: mm(self.margin_mm),
            ..BoardParams::default()
        };
        if let Some(k) = self.kit {
            p.tape = k.tape;
            if k.tape {
                p.tape_inset = k.tape_inset_mm.map(mm);
                p.tape_thickness = k.tape_thickness_mm.map(mm);
                p.tape_roll_width = k.tape_roll_width_mm.map(mm);
            }
            p.kerf_cork = k.kerf_cork_compensated.then(|| mm(k.kerf_cork_mm));
            p.kerf_aluminium = k
                .kerf_aluminium_compensated
                .then(|| mm(k.kerf_aluminium_mm));
            p.fit = mm(k.fit_mm);
            p.cork_thickness = mm(k.cork_thickness_mm);
            p.aluminium_thickness = mm(k.aluminium_thickness_mm);
            p.bed = Some(format!("{}x{}mm", k.bed_mm[0], k.bed_mm[1]));
            p.bed_temperature = k.bed_temperature_c;
            p.ambient_temperature = Some(k.ambient_temperature_c);
            p.camera_netd = k.camera_netd_k;
            p.sheet = Some(format!("{}x{}mm", k.sheet_mm[0], k.sheet_mm[1]));
            p.min_feature = mm(k.min_feature_mm);
        }
        p
    }
}

#[derive(Debug, Deserialize)]
struct ArrayMarkerEntry {
    id: usize,
    dictionary: String,
    side_mm: f64,
    azimuth_deg: f64,
    tilt_deg: f64,
    position_mm: [f64; 3],
}

#[derive(Debug, Deserialize)]
struct ArrayEntry {
    envelope_mm: [f64; 3],
    plate_thickness_mm: f64,
    #[serde(default = "super::one")]
    quiet_zone_cells: usize,
    markers: Vec<ArrayMarkerEntry>,
}

/// The design of kind `kind` (one of [`KINDS`]; `None`: the first) in the manifest `text`
/// (`name` names the file in errors). A kind the manifest does not hold is refused, naming the
/// kinds it holds.
pub fn read(name: &str, text: &str, kind: Option<&str>) -> Result<ManifestDesign, Error> {
    if let Some(kind) = kind
        && !KINDS.contains(&kind)
    {
        return Err(Error::invalid(
            "kind",
            format!("'{kind}'; allowed: {}", KINDS.join(", ")),
        ));
    }
    let manifest: Manifest = serde_json::from_str(text).map_err(|e| Error::json(name, e))?;
    let held: Vec<&str> = manifest.designs.iter().map(|d| d.kind.as_str()).collect();
    let entry = match kind {
        Some(kind) => manifest.designs.iter().find(|d| d.kind == kind),
        None => manifest.designs.first(),
    }
    .ok_or_else(|| {
        Error::invalid(
            "kind",
            format!(
                "{name} holds no {} design; it holds: {}",
                kind.unwrap_or("known"),
                if held.is_empty() {
                    "nothing".to_string()
                } else {
                    held.join(", ")
                }
            ),
        )
    })?;
    let bad = |e: serde_path_to_error::Error<serde_json::Error>| {
        let at = e.path().to_string();
        Error::invalid(
            "design",
            format!("{name}: parameters.{at}: {}", e.into_inner()),
        )
    };
    let mm = |v: f64| format!("{v}mm");
    match entry.kind.as_str() {
        "marker" | "artuga" => {
            let (kit, params) =
                ArtugaParams::from_manifest_entry(name, &entry.kind, &entry.parameters)?;
            Ok(if kit {
                ManifestDesign::Artuga(params)
            } else {
                ManifestDesign::Marker(params)
            })
        }
        "board"
            if matches!(
                entry.parameters.get("pattern").and_then(|p| p.as_str()),
                Some("checkerboard" | "aprilgrid" | "charuco")
            ) =>
        {
            let b: GridBoardEntry =
                serde_path_to_error::deserialize(&entry.parameters).map_err(bad)?;
            let params = b.params();
            // Checks the numbers as `make board` did.
            match params.pattern.as_str() {
                "checkerboard" => {
                    params.checkerboard()?;
                }
                "charuco" => {
                    params.charuco()?;
                }
                _ => {
                    params.aprilgrid()?;
                }
            }
            Ok(ManifestDesign::GridBoard(Box::new(params)))
        }
        "board" => {
            let b: BoardEntry = serde_path_to_error::deserialize(&entry.parameters).map_err(bad)?;
            Ok(ManifestDesign::Board(CircleBoard::new(
                b.cols,
                b.rows,
                b.spacing_mm,
                b.diameter_mm,
                b.margin_mm,
                b.rows.is_multiple_of(2),
            )?))
        }
        "array" => {
            let a: ArrayEntry = serde_path_to_error::deserialize(&entry.parameters).map_err(bad)?;
            Ok(ManifestDesign::Array(ArraySpec {
                footprint: format!("{}x{}mm", a.envelope_mm[0], a.envelope_mm[1]),
                height: mm(a.envelope_mm[2]),
                plate_thickness: mm(a.plate_thickness_mm),
                quiet_zone: a.quiet_zone_cells,
                marker: a
                    .markers
                    .into_iter()
                    .map(|m| MarkerSpec {
                        dict: Some(m.dictionary),
                        id: m.id,
                        size: mm(m.side_mm),
                        azimuth: m.azimuth_deg,
                        tilt: m.tilt_deg,
                        position: Some(m.position_mm),
                    })
                    .collect(),
                ..ArraySpec::default()
            }))
        }
        "sheet" => {
            let p = &entry.parameters;
            Err(Error::invalid(
                "design",
                format!(
                    "{name} is a sheet: pages of markers to print and cut apart, not one object a sensor sees, so it is not rendered; allowed: {}, or one of its markers (render --dict {} --id N --size {}mm)",
                    KINDS.join(", "),
                    p["dictionary"].as_str().unwrap_or("D"),
                    p["side_mm"]
                        .as_f64()
                        .map_or("S".to_string(), |v| v.to_string()),
                ),
            ))
        }
        other => Err(Error::invalid(
            "design",
            format!(
                "{name}: design kind '{other}'; allowed: {}",
                KINDS.join(", ")
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::designs::Made;

    fn manifest(made: &Made) -> String {
        let files = made.files().unwrap();
        let m = files.iter().find(|f| f.path == "manifest.json").unwrap();
        String::from_utf8(m.bytes.clone()).unwrap()
    }

    #[test]
    fn every_kind_of_the_default_kit_reads_back_as_made() {
        let text = manifest(&crate::designs::default_kit::make().unwrap());
        assert!(matches!(
            read("m", &text, None).unwrap(),
            ManifestDesign::Marker(p) if p.size == "220mm" && p.id == 0
        ));
        assert!(matches!(
            read("m", &text, Some("artuga")).unwrap(),
            ManifestDesign::Artuga(p) if p.cork_thickness == "6mm"
        ));
        let ManifestDesign::Board(board) = read("m", &text, Some("board")).unwrap() else {
            panic!("not a board")
        };
        assert_eq!(
            board,
            CircleBoard::new(4, 11, 30.0, 12.0, 20.0, false).unwrap()
        );
        let ManifestDesign::Array(spec) = read("m", &text, Some("array")).unwrap() else {
            panic!("not an array")
        };
        let (back, made) = (
            crate::designs::array::MarkerArray::new(&spec).unwrap(),
            crate::designs::array::MarkerArray::new(&ArraySpec::default()).unwrap(),
        );
        assert_eq!(back.markers.len(), made.markers.len());
        for (a, b) in back.markers.iter().zip(&made.markers) {
            assert!(
                (a.g_from_marker.translation.vector - b.g_from_marker.translation.vector).norm()
                    < 1e-9
            );
            assert!(a.g_from_marker.rotation.angle_to(&b.g_from_marker.rotation) < 1e-9);
        }
    }

    #[test]
    fn a_kind_the_manifest_lacks_or_an_unknown_one_is_refused() {
        let made = crate::designs::marker::make(&Default::default()).unwrap();
        let text = manifest(&made);
        let e = read("m.json", &text, Some("board"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("holds no board design; it holds: marker"), "{e}");
        let e = read("m.json", &text, Some("plate"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("allowed: marker, artuga, board, array"), "{e}");
    }
}

//! The LiDARs people fly, as [`LidarModel`]s: beam tables, scan patterns, point rates, ranges,
//! noise and intensity conventions, for `render lidar --sensor NAME` and `lidar detect --sensor NAME` (one catalogue for both).
//!
//! Sources, per model (figures marked [est.] are not from a data sheet: the model needs a value
//! and this one is a reasoned guess):
//! - **Ouster OS0 / OS1 / OS2, 32 / 64 / 128 beams** (Ouster data sheets and user guide; the
//!   OS1-64 table is a real unit's calibration, SENSORS.md): vertical FOV 90° (OS0), 42.4°
//!   (OS1, +21.02° … −21.41° on the calibrated 64-beam unit; ±21.2° uniform for 32 and 128),
//!   22.5° (OS2), uniform beam spacing; 512 / 1024 / 2048 columns at 10 or 20 Hz (2048 only at
//!   10); range noise 1.5 cm at high signal; `intensity` = signal (photon counts),
//!   `reflectivity` calibrated. Ranges: OS0 0.3–50 m [est. from "35 m at 10 %"], OS1 0.8–120 m
//!   (SENSORS.md), OS2 0.8–240 m [est.]. Beam azimuth offsets: the OS1-64's alternating
//!   +1.4° / −4.2° for every model [est. for OS0 and OS2]; beam origin 15.806 mm [est. for
//!   OS0 and OS2].
//! - **Velodyne VLP-16** (VLP-16 user manual): 16 lasers at −15° … +15°, 2° apart (fired
//!   −15, 1, −13, 3, …; rows here are sorted top first), 0.2° azimuth step at 10 Hz (one
//!   firing sequence every 55.296 µs: 1808 per rotation), 100 m, ±3 cm accuracy (1σ 1.5 cm
//!   [est.: half the stated accuracy]), min range 0.5 m [est.]; `intensity` = calibrated
//!   reflectivity, 0–100 diffuse, 101–255 retroreflective.
//! - **Velodyne VLP-32C** (VLP-32C user manual's laser table): 32 lasers from −25° to +15°,
//!   densest (0.33°) around −1° … +1°, azimuth offsets ±1.4° / ±4.2°; 0.2° at 10 Hz (1808
//!   sequences), 200 m, ±3 cm; intensity as the VLP-16.
//! - **Velodyne HDL-32E** (HDL-32E user manual): 32 lasers from −30.67° to +10.67°, 1.33°
//!   apart, one firing cycle every 46.08 µs (2170 per rotation at 10 Hz, 0.166°), 100 m,
//!   ±2 cm (1σ 1 cm [est.]), min range 1 m [est.]; intensity as the VLP-16.
//! - **Hesai Pandar XT32** (PandarXT-32 user manual): 32 channels from +15° to −16°, 1°
//!   apart, 0.18° at 10 Hz (2000 columns), 0.05–120 m, ±1 cm (1σ 0.5 cm [est.]); the point's
//!   reflectivity "in percentage (0 to 255 %)" written as `intensity`: 0–100 diffuse, above
//!   it retroreflective.
//! - **Hesai Pandar QT64** (PandarQT data sheet): 64 channels over 104.2° (+52.1° … −52.1°;
//!   the real channels are spaced unevenly: here uniformly, 1.65° [est.]), 0.6° at 10 Hz (600
//!   columns), 0.1–60 m, ±3 cm (1σ 1.5 cm [est.]); intensity as the XT32.
//! - **Livox Avia** (Avia user manual): non-repetitive rosette over 70.4° × 77.2°, 240 000
//!   points/s (first return), 10 Hz frames (24 000 points), 1–450 m [est. min range], 1σ 2 cm;
//!   prism rates 210 / −133.7 Hz [est.: they set how fast the rosette fills, not its extent].
//!   `reflectivity` 0–150 diffuse (0–100 %), 151–255 retroreflective.
//! - **Livox Mid-360** (Mid-360 user manual): 360° × −7° … +52°, 200 000 points/s (20 000 per
//!   10 Hz frame), 0.1–40 m (at 10 %: [est.] of "40 m @ 10 %, 70 m @ 80 %"), 1σ 2 cm;
//!   intensity as the Avia. The pattern is [`ScanPattern::Band`] [est.].
//!
//! Checked against a copy of the cited source when this catalogue was written: the VLP-16's
//! 16 beams over 30° (2°) and ~300 000 points/s; the VLP-32C's laser table; the Pandar
//! XT32's reflectivity "in percentage (0 to 255 %)"; the Ouster families' 90° / 45° / 22.5°
//! vertical fields and 512/1024/2048 × 10/20 Hz modes; the Avia's 70.4° horizontal field.
//! The other figures (ranges, accuracies, firing periods, the QT64's and Livox's fields and
//! point rates, Livox's 0–150 / 151–255 reflectivity split) are the makers' published
//! figures as quoted from their data sheets and manuals, not re-read here: check them against
//! the current data sheet before relying on a range or an accuracy.
//!
//! **Beams** (the error budget's LiDAR term, [`BeamOptics`]): full divergence at half maximum
//! along × across the scan. Velodyne 3.0 × 1.5 mrad (read in the VLS-128 manual, F.2.3: "3.0
//! mrad (0.18 deg) horizontal, 1.5 mrad (0.09 deg) vertical"; the VLP-16's manual quotes the
//! same figures [est. for the VLP-16, VLP-32C and HDL-32E: the same laser family]), a 11 mm
//! beam at the window [est.: the VLP-16 manual's 12.7 × 9.5 mm exit spot as quoted]. Ouster
//! 0.18° = 3.1 mrad both ways [est.: the figure Ouster's data sheets quote, not re-read here],
//! 10 mm at the window [est.]. Hesai as Velodyne [est.: 905 nm edge emitters of the same
//! class]. Livox 0.03° × 0.28° = 0.52 × 4.9 mrad (the Avia's and Mid-40's quoted "0.28°
//! (vertical) × 0.03° (horizontal)" [est. for the Mid-360]), 10 mm [est.]. Blooming (the share
//! of a saturated return that reaches the adjacent measurement of the same beam, and the
//! adjacent beam's) 0.1 along the scan for every model [est.: no data sheet gives it; chosen so
//! that at close range the neighbours of saturated film read bright, as the makers' notes on
//! retroreflector blooming describe]. Across the scan 0.1 on Ouster's, whose beams are one
//! detector array read at once, so a saturated pixel spills into the pixels beside it, and 0 on
//! the Velodyne and Hesai heads, whose lasers fire one after the other (the VLP-16 manual's
//! firing sequence: 16 firings 2.304 µs apart, each into its own detector [est. for the other
//! heads]): the adjacent laser measures after the saturated return has passed, and at the
//! VLP-16's 2° a ghost one row over would widen the film by 3.5 cm at 1 m and cover the
//! ArTuga's 37 mm black border, hiding the marker at every range. Range walk of
//! saturated returns 5 mm per e-fold of overdrive on Ouster's photon-counting receivers, 2 cm
//! on the threshold-detecting Velodyne and Hesai receivers, 1 cm on Livox [est.: "a slight
//! bias on retroreflectors" (Ouster) against the few centimetres reported on retroreflective
//! signs with analogue receivers].
//!
//! The signal model behind every sensor's intensity (tape saturates, cork and ground dim, the
//! SNR that decides range noise and drop-outs) is the OS1-64's of [`crate::simulation::render::lidar`], scaled to
//! each model's range noise; only the scale a driver writes differs ([`IntensityScale`]).

use super::lidar::{BeamOptics, IntensityScale, LidarModel, ScanPattern, os1_64_azimuths_deg};

/// The names `--sensor` takes, in the order of the catalogue.
pub const NAMES: [&str; 16] = [
    "os0-32",
    "os0-64",
    "os0-128",
    "os1-32",
    "os1-64",
    "os1-128",
    "os2-32",
    "os2-64",
    "os2-128",
    "vlp-16",
    "vlp-32c",
    "hdl-32e",
    "pandar-xt32",
    "pandar-qt64",
    "avia",
    "mid-360",
];

/// The names as one line, for errors and help.
pub const NAMES_LINE: &str = "os0-32, os0-64, os0-128, os1-32, os1-64, os1-128, os2-32, os2-64, os2-128, vlp-16, vlp-32c, hdl-32e, pandar-xt32, pandar-qt64, avia, mid-360";

/// `n` elevations spread evenly from `top` to `bottom` (degrees), top first.
fn uniform(top: f64, bottom: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| top + (bottom - top) * i as f64 / (n.max(2) - 1) as f64)
        .collect()
}

/// The VLP-32C's laser table (user manual; elevation, azimuth offset in degrees) in firing
/// order.
const VLP_32C: [(f64, f64); 32] = [
    (-25.0, 1.4),
    (-1.0, -4.2),
    (-1.667, 1.4),
    (-15.639, -1.4),
    (-11.31, 1.4),
    (0.0, -1.4),
    (-0.667, 4.2),
    (-8.843, -1.4),
    (-7.254, 1.4),
    (0.333, -4.2),
    (-0.333, 1.4),
    (-6.148, -1.4),
    (-5.333, 4.2),
    (1.333, -1.4),
    (0.667, 4.2),
    (-4.0, -1.4),
    (-4.667, 1.4),
    (1.667, -4.2),
    (1.0, 1.4),
    (-3.667, -4.2),
    (-3.333, 4.2),
    (3.333, -1.4),
    (2.333, 1.4),
    (-2.667, -1.4),
    (-3.0, 1.4),
    (7.0, -1.4),
    (4.667, 1.4),
    (-2.333, -4.2),
    (-2.0, 4.2),
    (15.0, -1.4),
    (10.333, 1.4),
    (-1.333, -1.4),
];

/// A spinning head from its (elevation, azimuth offset) table, rows sorted top first.
fn spinning(
    name: &str,
    mut beams: Vec<(f64, f64)>,
    columns: usize,
    intensity: IntensityScale,
) -> LidarModel {
    beams.sort_by(|a, b| b.0.total_cmp(&a.0));
    LidarModel {
        name: name.into(),
        pattern: ScanPattern::Spinning,
        intensity,
        altitudes_deg: beams.iter().map(|b| b.0).collect(),
        azimuths_deg: beams.iter().map(|b| b.1).collect(),
        columns,
        column_modes: vec![columns],
        max_columns_per_s: columns as f64 * 10.0,
        rate_modes: vec![10.0],
        beam_origin_m: 0.0,
        lidar_origin_z_m: 0.0,
        beam: ANALOGUE,
        ..LidarModel::os1_64(1024)
    }
}

/// The Velodyne and Hesai beams and receivers (module docs).
const ANALOGUE: BeamOptics = BeamOptics {
    divergence_mrad: [3.0, 1.5],
    exit_m: 0.011,
    crosstalk: [0.1, 0.0],
    walk_m: 0.02,
};

/// Velodyne's and Hesai's calibrated 8-bit reflectivity (0–100 diffuse).
const PERCENT: IntensityScale = IntensityScale::Reflectivity { diffuse_max: 100.0 };
/// Livox's reflectivity (0–150 diffuse).
const LIVOX: IntensityScale = IntensityScale::Reflectivity { diffuse_max: 150.0 };

/// The sensor a command's flags name (`lidar detect --sensor NAME [--columns N]`, `envelope
/// --lidar NAME [--lidar-columns N]`; `flags` gives the two flags' names, without dashes):
/// `None` without a name; the flag and why otherwise, when the name is unknown or the column
/// count is not one of the named Ouster's modes (the other sensors have one mode).
pub fn chosen(
    name: Option<&str>,
    columns: Option<usize>,
    flags: (&'static str, &'static str),
) -> Result<Option<LidarModel>, (&'static str, String)> {
    let (sensor_flag, columns_flag) = flags;
    let Some(name) = name else {
        return match columns {
            Some(c) => Err((
                columns_flag,
                format!("{c}; allowed: only with an Ouster --{sensor_flag} (os0-*, os1-*, os2-*)"),
            )),
            None => Ok(None),
        };
    };
    let model = sensor(name, columns.unwrap_or(1024))
        .ok_or_else(|| (sensor_flag, format!("'{name}'; allowed: {NAMES_LINE}")))?;
    if let Some(c) = columns
        && !(model.intensity == IntensityScale::OusterSignal && model.column_modes.contains(&c))
    {
        return Err((
            columns_flag,
            format!(
                "{c}; allowed: 512, 1024 or 2048, with an Ouster (--{sensor_flag} os0-*, os1-*, os2-*); {} has one mode",
                model.name
            ),
        ));
    }
    Ok(Some(model))
}

/// The model called `name` (one of [`NAMES`], case-insensitive), with `columns` measurements
/// per rotation for an Ouster (512, 1024 or 2048; the others have one mode at 10 Hz and
/// ignore it). `None` for an unknown name.
pub fn sensor(name: &str, columns: usize) -> Option<LidarModel> {
    let lower = name.trim().to_ascii_lowercase();
    let ouster = |family: &str, beams: usize, half: f64, range: (f64, f64)| {
        let mut m = LidarModel::os1_64(columns);
        m.name = format!("Ouster {family}-{beams}");
        m.altitudes_deg = if family == "OS1" && beams == 64 {
            m.altitudes_deg
        } else {
            uniform(half, -half, beams)
        };
        m.azimuths_deg = os1_64_azimuths_deg()
            .into_iter()
            .cycle()
            .take(beams)
            .collect();
        m.min_range_m = range.0;
        m.max_range_m = range.1;
        m
    };
    let livox = |name: &str, pattern: ScanPattern, range: (f64, f64)| LidarModel {
        name: name.into(),
        pattern,
        intensity: LIVOX,
        altitudes_deg: vec![0.0],
        azimuths_deg: vec![0.0],
        columns: 1,
        column_modes: vec![],
        max_columns_per_s: f64::INFINITY,
        rate_modes: vec![10.0],
        range_sigma_m: 0.02,
        beam_origin_m: 0.0,
        lidar_origin_z_m: 0.0,
        min_range_m: range.0,
        max_range_m: range.1,
        beam: BeamOptics {
            divergence_mrad: [0.52, 4.9],
            exit_m: 0.01,
            crosstalk: [0.1, 0.1],
            walk_m: 0.01,
        },
        ..LidarModel::os1_64(1024)
    };
    Some(match lower.as_str() {
        "os0-32" => ouster("OS0", 32, 45.0, (0.3, 50.0)),
        "os0-64" => ouster("OS0", 64, 45.0, (0.3, 50.0)),
        "os0-128" => ouster("OS0", 128, 45.0, (0.3, 50.0)),
        "os1-32" => ouster("OS1", 32, 21.2, (0.8, 120.0)),
        "os1-64" => ouster("OS1", 64, 21.2, (0.8, 120.0)),
        "os1-128" => ouster("OS1", 128, 21.2, (0.8, 120.0)),
        "os2-32" => ouster("OS2", 32, 11.25, (0.8, 240.0)),
        "os2-64" => ouster("OS2", 64, 11.25, (0.8, 240.0)),
        "os2-128" => ouster("OS2", 128, 11.25, (0.8, 240.0)),
        "vlp-16" => LidarModel {
            min_range_m: 0.5,
            max_range_m: 100.0,
            ..spinning(
                "Velodyne VLP-16",
                (0..16)
                    .map(|i| {
                        let e = if i % 2 == 0 { -15 + i } else { i };
                        (f64::from(e), 0.0)
                    })
                    .collect(),
                1808,
                PERCENT,
            )
        },
        "vlp-32c" => LidarModel {
            min_range_m: 0.5,
            max_range_m: 200.0,
            ..spinning("Velodyne VLP-32C", VLP_32C.to_vec(), 1808, PERCENT)
        },
        "hdl-32e" => LidarModel {
            min_range_m: 1.0,
            max_range_m: 100.0,
            range_sigma_m: 0.01,
            ..spinning(
                "Velodyne HDL-32E",
                uniform(10.67, -30.67, 32)
                    .into_iter()
                    .map(|e| (e, 0.0))
                    .collect(),
                2170,
                PERCENT,
            )
        },
        "pandar-xt32" => LidarModel {
            min_range_m: 0.05,
            max_range_m: 120.0,
            range_sigma_m: 0.005,
            ..spinning(
                "Hesai Pandar XT32",
                uniform(15.0, -16.0, 32)
                    .into_iter()
                    .map(|e| (e, 0.0))
                    .collect(),
                2000,
                PERCENT,
            )
        },
        "pandar-qt64" => LidarModel {
            min_range_m: 0.1,
            max_range_m: 60.0,
            ..spinning(
                "Hesai Pandar QT64",
                uniform(52.1, -52.1, 64)
                    .into_iter()
                    .map(|e| (e, 0.0))
                    .collect(),
                600,
                PERCENT,
            )
        },
        "avia" => livox(
            "Livox Avia",
            ScanPattern::Rosette {
                half_fov_deg: [35.2, 38.6],
                prism_hz: [210.0, -133.7],
                points: 24_000,
                phase_s: 0.0,
            },
            (1.0, 450.0),
        ),
        "mid-360" => livox(
            "Livox Mid-360",
            ScanPattern::Band {
                elevation_deg: [-7.0, 52.0],
                points: 20_000,
                phase: 0.0,
            },
            (0.1, 40.0),
        ),
        _ => return None,
    })
}

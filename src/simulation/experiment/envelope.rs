//! The design envelope (issue #19): will this marker work on my drone? For a design and the
//! user's sensors, per altitude and per lighting (day, dark, sun glare): the detection rate, the
//! id rate and the position error (median and 95th percentile, xOy and z) per sensor and fused;
//! the largest altitude with ≥ 99 % detection; and, for a target altitude, the smallest marker
//! size that reaches it.
//!
//! **Method.** The rig is [`Rig::triops`] (or the user's cameras in its place) hanging at each
//! altitude above the design lying on the ground, as the altitude experiment
//! ([`super::triops::altitude`]) places it: the marker's centre uniformly within
//! ±[`AltitudeConfig::lateral_fraction`](super::triops::AltitudeConfig) × altitude of the nadir
//! along x and y, at a uniformly random yaw. Each sample is one [`Simulator::observe`] (every
//! sensor renders and detects, under the [`ErrorBudget`] asked for); a sensor *detects* when it
//! reports the marker, and *reads the id* when its reading carries it (the LiDAR can find the
//! marker without reading it). Errors are measured in the rig frame, as the cage experiment
//! does ([`super::triops::cage_result`]): xOy the horizontal Euclidean distance, z the absolute
//! vertical difference. The fused position is eq. 1–3 with the paper's weights
//! ([`Weights::paper`]) over the chosen sensors that detected (λ = 1 each); the fused detection
//! is "any chosen sensor detected".
//!
//! **Statistics.** Rates are counts over the samples. The median and the 95th percentile are
//! nearest-rank quantiles (the sorted errors' element at round((n − 1)·q), as the experiments'
//! box plots draw them), over the samples in which that sensor (or the fusion) gave a position.
//! With `n` samples per altitude a rate of ≥ 99 % means no miss at all below 100 samples.
//!
//! **Reach.** The largest altitude of the grid whose detection rate is ≥ 99 % ([`reach_m`]).
//!
//! **Recommended size** (`for_altitude_m`). By measurement, not by a formula: the kit is made at
//! each of [`CANDIDATE_SIZES_MM`] in turn (the other parameters unchanged, but for a heated bed
//! and stock sheet scaled with a marker larger than the design's) and simulated at the
//! target altitude in daylight with the same sample count; per sensor the smallest size with
//! ≥ 99 % detection, and the recommendation is the smallest size at which every chosen sensor
//! reaches it (the largest of theirs). Sizes whose kit cannot be made, and sensors that reach it
//! at none, are reported as such.
//!
//! **Reproducibility.** Every sample's seed is derived from (seed, size index, altitude index,
//! lighting, sample index) by SplitMix64 ([`sample_seed`]), and its placement from that seed
//! alone; samples run in parallel on a local rayon pool and are collected in order, so the
//! results are byte-identical whatever the thread count.
//!
//! **Printed marker.** A printed marker (paper) is seen by the visual camera only: it has no
//! heated bed (no thermal contrast) and no retroreflective tape (nothing the LiDAR can tell from
//! the paper), so only `visual` may be chosen and the result says so. It is rendered as the
//! printed [`crate::model::marker::Marker`] lying 1 mm above the ground, under the same lighting
//! scenes as the kit ([`super::triops::lighting_scene`]).
//!
//! **Boards and arrays.** A calibration board ([`board`]) and the spatial array ([`array`]) have
//! their own simulations, written into the same [`Envelope`] (their rows name the board's
//! cameras, or the array tracker's methods, in place of the kit's sensors).

use crate::designs::artuga::ArtugaParams;
use crate::error::Error;
use crate::estimation::fusion::{SensorEstimate, Weights, fuse};
use crate::model::camera::CameraFromTarget;
use crate::model::dictionary::Dictionary;
use crate::model::marker::Marker;
use crate::sensing::detect::{DetectorConfig, detect};
use crate::sensing::pose::estimate_square;
use crate::simulation::SimulationError;
use crate::simulation::budget::ErrorBudget;
use crate::simulation::experiment::triops::{
    AltitudeConfig, Lighting, Placement, ROWS, Rig, Simulator, lighting_scene,
};
use crate::simulation::render::Renderer;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};

pub mod array;
pub mod board;

/// Detection rate at or above which a sensor is said to work (99 %).
pub const RELIABLE: f64 = 0.99;

/// Marker sides (mm) tried for the recommended size, smallest first.
pub const CANDIDATE_SIZES_MM: [f64; 10] = [
    100.0, 150.0, 220.0, 300.0, 400.0, 500.0, 600.0, 800.0, 1000.0, 1200.0,
];

/// Most simulated views of one run (altitudes × lightings × samples, plus the size search):
/// about a day on 2 cores, and the bound that keeps the run's bookkeeping in memory.
pub const MAX_TOTAL_SAMPLES: usize = 1_000_000;

/// Height of a printed marker's face above the ground (m): a sheet lying there.
pub const PRINTED_FACE_HEIGHT_M: f64 = 0.001;

/// The default altitudes (m): 0.5 to 12 m in steps of 0.5 m.
pub fn default_altitudes() -> Vec<f64> {
    (1..=24).map(|k| 0.5 * k as f64).collect()
}

/// What is simulated.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvelopeDesign {
    /// The ArTuga fabrication kit of these parameters (visual, thermal, LiDAR).
    Kit(ArtugaParams),
    /// The printed marker of these parameters (visual only).
    Printed(ArtugaParams),
    /// A calibration board (visual; thermal when heated).
    Board(Box<board::BoardDesign>),
    /// The spatial array of these parameters (the visual camera's tracker).
    Array(Box<crate::designs::array::ArraySpec>),
}

impl EnvelopeDesign {
    /// The same design with a marker side of `size_mm`; a kit larger than the design's gets its
    /// heated bed and stock sheet scaled by the same factor (a bigger marker needs a bigger bed,
    /// and the sheet only nests the pieces), so that the size search measures the marker and
    /// not the stock.
    fn with_size(&self, size_mm: f64) -> EnvelopeDesign {
        use crate::model::units::{parse_length_mm, parse_size_mm};
        let mut d = self.clone();
        let p = match &mut d {
            EnvelopeDesign::Kit(p) | EnvelopeDesign::Printed(p) => p,
            EnvelopeDesign::Board(_) | EnvelopeDesign::Array(_) => return d,
        };
        let factor = parse_length_mm("size", &p.size).map_or(1.0, |old| (size_mm / old).max(1.0));
        let scaled = |text: &str| {
            parse_size_mm("size", text)
                .ok()
                .map(|(w, h)| format!("{}x{}mm", w * factor, h * factor))
        };
        if let (Some(bed), Some(sheet)) = (scaled(&p.bed), scaled(&p.sheet)) {
            p.bed = bed;
            p.sheet = sheet;
        }
        p.size = format!("{size_mm}mm");
        d
    }
}

/// Settings of an envelope run.
#[derive(Debug, Clone)]
pub struct EnvelopeConfig {
    /// The design.
    pub design: EnvelopeDesign,
    /// The sensors (their cameras may be the user's).
    pub rig: Rig,
    /// Which sensors are used: visual, thermal, LiDAR (at least one).
    pub sensors: [bool; 3],
    /// Altitudes of the rig above the ground (m), each 0.1..=100.
    pub altitudes_m: Vec<f64>,
    /// The lightings (each once).
    pub lightings: Vec<Lighting>,
    /// Samples per altitude and lighting (1..=100000).
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// Worker threads (0: every core).
    pub threads: usize,
    /// Target altitude for the recommended size (m), if any.
    pub for_altitude_m: Option<f64>,
    /// The error budget of the simulation.
    pub budget: ErrorBudget,
}

impl Default for EnvelopeConfig {
    fn default() -> EnvelopeConfig {
        EnvelopeConfig {
            design: EnvelopeDesign::Kit(ArtugaParams::default()),
            rig: Rig::triops(),
            sensors: [true; 3],
            altitudes_m: default_altitudes(),
            lightings: vec![Lighting::Day, Lighting::Dark, Lighting::SunGlare],
            samples: 20,
            seed: 1,
            threads: 0,
            for_altitude_m: None,
            budget: ErrorBudget::default(),
        }
    }
}

impl EnvelopeConfig {
    /// [`EnvelopeConfig::lightings`], each once, in the order given: the curves' lightings.
    pub fn lightings_once(&self) -> Vec<Lighting> {
        let mut once = Vec::new();
        for &l in &self.lightings {
            if !once.contains(&l) {
                once.push(l);
            }
        }
        once
    }
}

/// Median and 95th percentile of a set of errors (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Median (m); `None` without any error.
    pub median_m: Option<f64>,
    /// 95th percentile (m); `None` without any error.
    pub p95_m: Option<f64>,
}

impl Spread {
    /// The nearest-rank median and 95th percentile of `errors`.
    pub fn of(errors: &[f64]) -> Spread {
        let mut e: Vec<f64> = errors.iter().copied().filter(|v| v.is_finite()).collect();
        e.sort_by(f64::total_cmp);
        let q = |p: f64| (!e.is_empty()).then(|| e[((e.len() - 1) as f64 * p).round() as usize]);
        Spread {
            median_m: q(0.5),
            p95_m: q(0.95),
        }
    }
}

/// What one sensor (or the fusion) did at one altitude and lighting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorRow {
    /// `visual`, `thermal`, `lidar` or `fused`.
    pub sensor: String,
    /// Samples in which it found the marker.
    pub detected: usize,
    /// Samples in which it also read the id.
    pub id_read: usize,
    /// detected / samples.
    pub detection_rate: f64,
    /// id_read / samples.
    pub id_rate: f64,
    /// Horizontal (xOy) position error in the rig frame.
    pub xy: Spread,
    /// Vertical (z) position error in the rig frame.
    pub z: Spread,
    /// A board: the mean fraction of its points found per sample (0 where it was not found).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub points_found: Option<f64>,
    /// An array's average method: samples whose pose its 15 % check rejected.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rejected: Option<usize>,
}

/// One altitude of one lighting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnvelopeRow {
    /// Rig altitude above the ground (m).
    pub altitude_m: f64,
    /// Samples.
    pub samples: usize,
    /// The chosen sensors, in the order visual, thermal, LiDAR, then `fused`.
    pub sensors: Vec<SensorRow>,
    /// Detections of other ids or far from the marker, all chosen sensors.
    pub false_positives: usize,
}

/// The rows of one lighting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LightingCurve {
    /// The lighting.
    pub lighting: Lighting,
    /// One row per altitude, in the order asked.
    pub rows: Vec<EnvelopeRow>,
    /// Per chosen sensor and `fused`: the largest altitude with ≥ 99 % detection (`None`: none).
    pub reach_m: Vec<(String, Option<f64>)>,
}

/// One candidate size of the recommendation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SizeTrial {
    /// Marker side (mm).
    pub size_mm: f64,
    /// Detection rate per chosen sensor at the target altitude, then `fused`; empty when the
    /// kit could not be made at this size.
    pub detection_rate: Vec<(String, f64)>,
    /// Why this size was not simulated, if it was not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skipped: Option<String>,
}

/// The recommended marker size for a target altitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SizeRecommendation {
    /// The target altitude (m).
    pub altitude_m: f64,
    /// How it was found.
    pub method: String,
    /// Per chosen sensor: the smallest size (mm) with ≥ 99 % detection, `None` at none tried.
    pub per_sensor_mm: Vec<(String, Option<f64>)>,
    /// The smallest size at which every chosen sensor reaches ≥ 99 % (`None`: none tried).
    pub recommended_mm: Option<f64>,
    /// The sizes simulated, smallest first (the search stops once every sensor has reached).
    pub trials: Vec<SizeTrial>,
}

/// The envelope of a design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Envelope {
    /// `artuga kit`, `printed marker`, a board's pattern (`asymmetric circle board`,
    /// `checkerboard`, `aprilgrid`, `charuco board`) or `spatial array`.
    pub design: String,
    /// A board or an array: its geometry in words.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub geometry: Option<String>,
    /// What the rows' `altitude_m` is, when not the rig's altitude (an array: the camera's
    /// distance from the array's origin).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axis: Option<String>,
    /// The marker's dictionary (a kit or a printed marker).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dictionary: Option<String>,
    /// Marker id (a kit or a printed marker).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub id: Option<usize>,
    /// Outer edge of the black border (mm; a kit or a printed marker).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size_mm: Option<f64>,
    /// The chosen sensors.
    pub sensors: Vec<String>,
    /// Sensors this design is not simulated for, and why (a board's LiDAR, an array's thermal
    /// camera).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_simulated: Vec<(String, String)>,
    /// Samples per altitude and lighting.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// The largest horizontal offset of the marker from the nadir, as a fraction of altitude
    /// (not for an array, seen from around it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral_fraction: Option<f64>,
    /// The error budget simulated.
    pub budget: ErrorBudget,
    /// The terms that were on ([`ErrorBudget::terms`]: `none`, or their names).
    pub budget_name: String,
    /// What the numbers mean and what they do not cover.
    pub notes: Vec<String>,
    /// Per lighting, the rows.
    pub lightings: Vec<LightingCurve>,
    /// The recommended size, when a target altitude was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recommendation: Option<SizeRecommendation>,
}

/// The largest of `altitudes_m` whose rate in `rates` is ≥ 99 %, `None` when none is.
pub fn reach_m(altitudes_m: &[f64], rates: &[f64]) -> Option<f64> {
    altitudes_m
        .iter()
        .zip(rates)
        .filter(|(_, r)| **r >= RELIABLE)
        .map(|(a, _)| *a)
        .fold(None, |m: Option<f64>, a| Some(m.map_or(a, |m| m.max(a))))
}

/// SplitMix64's finaliser.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of one sample: SplitMix64 chained over (seed, size index, altitude index, lighting,
/// sample index), so that no two samples of a run share a seed stream and none depends on the
/// order the samples run in.
pub fn sample_seed(
    seed: u64,
    size: usize,
    altitude: usize,
    lighting: Lighting,
    sample: usize,
) -> u64 {
    let lighting = match lighting {
        Lighting::Day => 0u64,
        Lighting::Dark => 1,
        Lighting::SunGlare => 2,
    };
    [size as u64, altitude as u64, lighting, sample as u64]
        .iter()
        .fold(mix(seed), |h, v| mix(h ^ mix(*v)))
}

/// The name of a lighting as the CLI and the tables write it.
pub fn lighting_name(l: Lighting) -> &'static str {
    match l {
        Lighting::Day => "day",
        Lighting::Dark => "dark",
        Lighting::SunGlare => "glare",
    }
}

/// One sample's result: per sensor (visual, thermal, LiDAR) its reading (id read, rig-frame
/// position), the truth, and false positives.
#[derive(Debug, Clone, Copy)]
struct Sample {
    readings: [Option<(bool, Point3<f64>)>; 3],
    truth: Point3<f64>,
    false_positives: usize,
}

/// A printed marker seen by the visual camera alone.
struct PrintedSim {
    marker: Marker,
    dictionary: std::sync::Arc<Dictionary>,
    renderer: Renderer,
    rig: Rig,
}

impl PrintedSim {
    fn observe(&self, p: &Placement, seed: u64) -> Result<Sample, SimulationError> {
        let world_from_rig = Rig::world_from_rig(p.altitude_m);
        let world_from_target = Isometry3::from_parts(
            Translation3::new(p.x_m, p.y_m, PRINTED_FACE_HEIGHT_M),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw),
        );
        let camera_from_target = world_from_rig.inverse() * world_from_target;
        let camera = &self.rig.visual;
        let scene = lighting_scene(p.lighting, camera, &camera_from_target);
        let (gray, _) = self
            .renderer
            .visual(
                &self.marker,
                &CameraFromTarget(camera_from_target),
                &scene,
                seed,
            )
            .map_err(SimulationError::render("scene"))?;
        let id = self.marker.id();
        let found = detect(&gray, &self.dictionary, &DetectorConfig::default());
        let side_m = self.marker.side_mm() / 1000.0;
        let reading = found
            .iter()
            .find(|d| d.id == id)
            .and_then(|d| estimate_square(camera, &d.corners, side_m))
            .map(|pose| {
                (
                    true,
                    Point3::from(pose.best.camera_from_marker.0.translation.vector),
                )
            });
        Ok(Sample {
            readings: [reading, None, None],
            truth: Point3::from(camera_from_target.translation.vector),
            false_positives: found.iter().filter(|d| d.id != id).count(),
        })
    }
}

/// The simulator of a design.
enum Sim {
    Kit(Box<Simulator>),
    Printed(Box<PrintedSim>),
}

impl Sim {
    fn new(
        design: &EnvelopeDesign,
        rig: &Rig,
        budget: &ErrorBudget,
    ) -> Result<Sim, SimulationError> {
        Ok(match design {
            EnvelopeDesign::Kit(p) => {
                Sim::Kit(Box::new(Simulator::for_kit(rig.clone(), p, budget)?))
            }
            EnvelopeDesign::Board(_) | EnvelopeDesign::Array(_) => {
                return Err(Error::invalid(
                    "design",
                    "a board or an array has its own simulation (envelope::board, envelope::array)",
                )
                .into());
            }
            EnvelopeDesign::Printed(p) => {
                let marker = p.marker()?;
                Sim::Printed(Box::new(PrintedSim {
                    dictionary: marker.dictionary().clone(),
                    marker,
                    renderer: Renderer::new(rig.visual)
                        .map_err(SimulationError::render("camera"))?,
                    rig: rig.clone(),
                }))
            }
        })
    }

    fn observe(
        &self,
        p: &Placement,
        seed: u64,
        sensors: [bool; 3],
    ) -> Result<Sample, SimulationError> {
        let mut s = match self {
            Sim::Kit(sim) => {
                let o = sim.observe(p, seed)?;
                Sample {
                    readings: o
                        .readings
                        .map(|r| r.map(|r| (r.id.is_some(), r.position_rig))),
                    truth: o.truth_rig,
                    false_positives: o.false_positives,
                }
            }
            Sim::Printed(sim) => sim.observe(p, seed)?,
        };
        for (k, on) in sensors.iter().enumerate() {
            if !on {
                s.readings[k] = None;
            }
        }
        Ok(s)
    }
}

/// The placement of one sample, from its seed alone (the altitude experiment's distribution).
pub(crate) fn placement(
    seed: u64,
    altitude_m: f64,
    lighting: Lighting,
    lateral_fraction: f64,
) -> Placement {
    let mut rng = crate::simulation::render::seeded(seed, 0xE7E1);
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * crate::simulation::render::unit(&mut rng);
    let reach = lateral_fraction * altitude_m;
    Placement {
        x_m: uniform(-reach, reach),
        y_m: uniform(-reach, reach),
        yaw: uniform(-std::f64::consts::PI, std::f64::consts::PI),
        altitude_m,
        lighting,
    }
}

fn errors(est: &Point3<f64>, truth: &Point3<f64>) -> (f64, f64) {
    let d = est - truth;
    (d.x.hypot(d.y), d.z.abs())
}

/// One sensor's row over `n` samples from its hits: per sample that gave a position, whether
/// it read the id and its (xOy, z) errors (m).
pub(crate) fn sensor_row(name: &str, n: usize, hits: &[(bool, (f64, f64))]) -> SensorRow {
    let rate = |k: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
    let (xy, z): (Vec<f64>, Vec<f64>) = hits.iter().map(|h| h.1).unzip();
    let detected = hits.len();
    let id_read = hits.iter().filter(|h| h.0).count();
    SensorRow {
        sensor: name.to_string(),
        detected,
        id_read,
        detection_rate: rate(detected),
        id_rate: rate(id_read),
        xy: Spread::of(&xy),
        z: Spread::of(&z),
        points_found: None,
        rejected: None,
    }
}

/// The rows of one (altitude, lighting) from its samples.
fn row(altitude_m: f64, samples: &[Sample], sensors: [bool; 3]) -> Result<EnvelopeRow, Error> {
    let n = samples.len();
    let stats = |name: &str, hits: Vec<(bool, (f64, f64))>| sensor_row(name, n, &hits);
    let mut rows = Vec::new();
    for k in (0..3).filter(|k| sensors[*k]) {
        rows.push(stats(
            ROWS[k],
            samples
                .iter()
                .filter_map(|s| s.readings[k].map(|(id, p)| (id, errors(&p, &s.truth))))
                .collect(),
        ));
    }
    let mut fused = Vec::new();
    for s in samples {
        let estimates = std::array::from_fn(|k| SensorEstimate {
            position: s.readings[k].map(|r| r.1),
            ref_from_sensor: Isometry3::identity(),
            confidence: 1.0,
        });
        if let Some(f) = fuse(&estimates, &Weights::paper())? {
            let id = s.readings.iter().flatten().any(|r| r.0);
            fused.push((id, errors(&f.position, &s.truth)));
        }
    }
    rows.push(stats("fused", fused));
    Ok(EnvelopeRow {
        altitude_m,
        samples: n,
        sensors: rows,
        false_positives: samples.iter().map(|s| s.false_positives).sum(),
    })
}

/// Checks a configuration; the error names the field and what is allowed.
pub(crate) fn validate(config: &EnvelopeConfig) -> Result<(), Error> {
    if config.samples == 0 || config.samples > 100_000 {
        return Err(Error::invalid(
            "samples",
            format!(
                "{}; allowed: 1..=100000 per altitude and lighting",
                config.samples
            ),
        ));
    }
    if config.altitudes_m.is_empty()
        || config.altitudes_m.len() > 1000
        || config
            .altitudes_m
            .iter()
            .any(|a| !(a.is_finite() && (0.1..=100.0).contains(a)))
    {
        return Err(Error::invalid(
            "altitudes",
            "allowed: 1 to 1000 altitudes, each 0.1..=100 m",
        ));
    }
    if !config.sensors.iter().any(|s| *s) {
        return Err(Error::invalid(
            "sensors",
            "none chosen; allowed: visual, thermal, lidar",
        ));
    }
    if matches!(config.design, EnvelopeDesign::Printed(_))
        && (config.sensors[1] || config.sensors[2])
    {
        return Err(Error::invalid(
            "sensors",
            "a printed marker has no thermal contrast (no heated bed) and no retroreflective tape for the LiDAR; allowed: visual (or make the ArTuga kit: artuga make artuga)",
        ));
    }
    if config.lightings.is_empty() {
        return Err(Error::invalid(
            "lighting",
            "none chosen; allowed: day, dark, glare",
        ));
    }
    let kind = match &config.design {
        EnvelopeDesign::Board(b) => {
            board::check_sensors(b, config.sensors)?;
            Some("a board's")
        }
        EnvelopeDesign::Array(_) => {
            array::check(config)?;
            Some("an array's")
        }
        _ => None,
    };
    if let (Some(kind), Some(_)) = (kind, config.for_altitude_m) {
        return Err(Error::invalid(
            "for-altitude",
            format!(
                "recommends a marker size for a kit or a printed marker; {kind} scale is not searched (make it larger and run envelope again); allowed: omit it"
            ),
        ));
    }
    let runs = config.altitudes_m.len() * config.lightings.len().max(1)
        + usize::from(config.for_altitude_m.is_some()) * CANDIDATE_SIZES_MM.len();
    if runs.saturating_mul(config.samples) > MAX_TOTAL_SAMPLES {
        return Err(Error::invalid(
            "samples",
            format!(
                "{} per altitude and lighting make {} simulated views in all; allowed: at most {MAX_TOTAL_SAMPLES}",
                config.samples,
                runs.saturating_mul(config.samples)
            ),
        ));
    }
    if config.threads > 1024 {
        return Err(Error::invalid(
            "threads",
            format!("{}; allowed: 0 (every core) ..=1024", config.threads),
        ));
    }
    if let Some(a) = config.for_altitude_m
        && !(a.is_finite() && (0.1..=100.0).contains(&a))
    {
        return Err(Error::invalid(
            "for-altitude",
            format!("{a} m; allowed: 0.1..=100 m"),
        ));
    }
    Ok(())
}

/// One sample to simulate: size index, altitude index, altitude (m), lighting, sample index.
pub(crate) type Job = (usize, usize, f64, Lighting, usize);

/// The jobs of the curves: per lighting, per altitude, `samples` samples (size index 0).
pub(crate) fn curve_jobs(config: &EnvelopeConfig, lightings: &[Lighting]) -> Vec<Job> {
    lightings
        .iter()
        .flat_map(|&l| {
            config
                .altitudes_m
                .iter()
                .enumerate()
                .flat_map(move |(a, &alt)| (0..config.samples).map(move |i| (0usize, a, alt, l, i)))
        })
        .collect()
}

/// Runs `observe(job, seed)` for every job on `pool`, in parallel, collected in order, with the
/// job's seed ([`sample_seed`]); `progress` after each.
pub(crate) fn par_samples<T: Send>(
    pool: &rayon::ThreadPool,
    seed: u64,
    jobs: &[Job],
    observe: &(dyn Fn(&Job, u64) -> Result<T, SimulationError> + Sync),
    done: &AtomicUsize,
    total: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<T>, SimulationError> {
    use rayon::prelude::*;
    pool.install(|| {
        jobs.par_iter()
            .map(|job| {
                let &(size, a, _, lighting, i) = job;
                let s = observe(job, sample_seed(seed, size, a, lighting, i));
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                s
            })
            .collect()
    })
}

/// The local pool of `threads` workers (0: every core).
pub(crate) fn pool(threads: usize) -> Result<rayon::ThreadPool, Error> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::invalid("threads", format!("no thread pool: {e}")))
}

/// One lighting's curve from its rows (one per altitude of `altitudes_m`), with each row
/// name's reach.
pub(crate) fn curve(
    lighting: Lighting,
    altitudes_m: &[f64],
    rows: Vec<EnvelopeRow>,
) -> LightingCurve {
    let names: Vec<String> = rows
        .first()
        .map(|r| r.sensors.iter().map(|s| s.sensor.clone()).collect())
        .unwrap_or_default();
    let reach = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let rates: Vec<f64> = rows.iter().map(|r| r.sensors[k].detection_rate).collect();
            (name.clone(), reach_m(altitudes_m, &rates))
        })
        .collect();
    LightingCurve {
        lighting,
        rows,
        reach_m: reach,
    }
}

/// The row of a sensor that reads no id apart from its pose (a board's camera, an array's
/// method): every sample of `chunk` whose `error` is `Some((xOy, z))` detected it.
pub(crate) fn posed_row<S>(
    name: &str,
    chunk: &[S],
    error: impl Fn(&S) -> Option<(f64, f64)>,
) -> SensorRow {
    let hits: Vec<(bool, (f64, f64))> = chunk.iter().filter_map(error).map(|e| (true, e)).collect();
    sensor_row(name, chunk.len(), &hits)
}

/// The curves of `samples` (in [`curve_jobs`]' order: per lighting, per altitude,
/// `config.samples` each), one row per altitude from `row(altitude, its samples)`.
pub(crate) fn curves<S, E>(
    samples: &[S],
    config: &EnvelopeConfig,
    lightings: &[Lighting],
    row: impl Fn(f64, &[S]) -> Result<EnvelopeRow, E>,
) -> Result<Vec<LightingCurve>, E> {
    let mut chunks = samples.chunks(config.samples.max(1));
    let mut out = Vec::new();
    for &lighting in lightings {
        let mut rows = Vec::new();
        for &alt in &config.altitudes_m {
            rows.push(row(alt, chunks.next().unwrap_or(&[]))?);
        }
        out.push(curve(lighting, &config.altitudes_m, rows));
    }
    Ok(out)
}

/// Runs `jobs` of the marker's simulator on `pool`, in order; `progress` after each.
fn run_samples(
    pool: &rayon::ThreadPool,
    sim: &Sim,
    config: &EnvelopeConfig,
    jobs: &[Job],
    done: &AtomicUsize,
    total: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Sample>, SimulationError> {
    let lateral = AltitudeConfig::default().lateral_fraction;
    let observe = |&(_, _, altitude_m, lighting, _): &Job, seed: u64| {
        let p = placement(seed, altitude_m, lighting, lateral);
        sim.observe(&p, seed, config.sensors)
    };
    par_samples(pool, config.seed, jobs, &observe, done, total, progress)
}

/// Runs the envelope; `progress(done, total)` after each sample (from any thread).
pub fn envelope(
    config: &EnvelopeConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Envelope, SimulationError> {
    validate(config)?;
    let params = match &config.design {
        EnvelopeDesign::Board(b) => return board::envelope(config, b, progress),
        EnvelopeDesign::Array(a) => return array::envelope(config, a, progress),
        EnvelopeDesign::Kit(p) | EnvelopeDesign::Printed(p) => p,
    };
    let marker = params.marker()?;
    let sim = Sim::new(&config.design, &config.rig, &config.budget)?;
    let pool = pool(config.threads)?;
    let lightings = config.lightings_once();
    let per_run = config.altitudes_m.len() * lightings.len() * config.samples;
    let total = per_run
        + config
            .for_altitude_m
            .map_or(0, |_| CANDIDATE_SIZES_MM.len() * config.samples);
    let done = AtomicUsize::new(0);
    let jobs = curve_jobs(config, &lightings);
    let samples = run_samples(&pool, &sim, config, &jobs, &done, total, progress)?;
    let curves = curves(&samples, config, &lightings, |alt, chunk| {
        row(alt, chunk, config.sensors)
    })?;
    let recommendation = match config.for_altitude_m {
        Some(a) => Some(recommend(&pool, config, a, &done, total, progress)?),
        None => None,
    };
    // The size search may stop before its last size: the count is complete now.
    progress(total, total);
    let sensors: Vec<String> = (0..3)
        .filter(|k| config.sensors[*k])
        .map(|k| ROWS[k].to_string())
        .collect();
    let mut notes = vec![
        "detection: the sensor reported the marker; id: it also read its code (the LiDAR can find the marker without reading it); fused: any chosen sensor, position by eq. 1-3 with the paper's weights".to_string(),
        "errors in the rig frame (z vertical): xOy horizontal Euclidean, z absolute; median and 95th percentile over the samples that gave a position".to_string(),
        format!(
            "reach: the largest altitude with >= 99 % detection; with {} samples per altitude that means no miss at all{}",
            config.samples,
            if config.samples < 100 { "" } else { " but 1 in 100" }
        ),
        match &config.budget.outdoors {
            Some(o) => format!(
                "lighting changes the visual camera's scene (dark: no light; glare: sun reflected over the marker) and, with the budget's outdoors term, the sunlight on the kit the thermal camera sees ({:.0} W/m2 by day, {:.0} in glare, none in the dark); the LiDAR sees the same scene under each",
                o.day_sun_w_m2, o.glare_sun_w_m2
            ),
            None => "lighting changes the visual camera's scene only (dark: no light; glare: sun reflected over the marker); the thermal camera and the LiDAR see the same scene under each".to_string(),
        },
    ];
    if config.sensors[2] {
        notes.push(format!("LiDAR: the {} model", config.rig.lidar.name));
    }
    if config.budget == ErrorBudget::none() {
        notes.push("no error budget (--budget off): exact intrinsics, extrinsics and reference and a still rig; real errors are larger".to_string());
    }
    let design = match &config.design {
        EnvelopeDesign::Printed(_) => {
            notes.push("printed marker: visual only - paper has no thermal contrast (no heated bed) and no retroreflective tape for the LiDAR".to_string());
            "printed marker"
        }
        _ => "artuga kit",
    };
    Ok(Envelope {
        design: design.into(),
        geometry: None,
        axis: None,
        dictionary: Some(params.dict.clone()),
        id: Some(marker.id()),
        size_mm: Some(marker.side_mm()),
        sensors,
        not_simulated: Vec::new(),
        samples: config.samples,
        seed: config.seed,
        lateral_fraction: Some(AltitudeConfig::default().lateral_fraction),
        budget: config.budget.clone(),
        budget_name: config.budget.terms(),
        notes,
        lightings: curves,
        recommendation,
    })
}

/// The recommended size for `altitude_m` (see the module docs).
fn recommend(
    pool: &rayon::ThreadPool,
    config: &EnvelopeConfig,
    altitude_m: f64,
    done: &AtomicUsize,
    total: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SizeRecommendation, SimulationError> {
    let chosen: Vec<usize> = (0..3).filter(|k| config.sensors[*k]).collect();
    let mut per_sensor: Vec<Option<f64>> = vec![None; chosen.len()];
    let mut trials = Vec::new();
    for (s, &size_mm) in CANDIDATE_SIZES_MM.iter().enumerate() {
        if per_sensor.iter().all(|p| p.is_some()) {
            break;
        }
        let design = config.design.with_size(size_mm);
        let sim = match Sim::new(&design, &config.rig, &config.budget) {
            Ok(sim) => sim,
            Err(e) => {
                // This size cannot be made (a design rule, a kit limit): skipped, said so.
                done.fetch_add(config.samples, Ordering::Relaxed);
                trials.push(SizeTrial {
                    size_mm,
                    detection_rate: Vec::new(),
                    skipped: Some(e.to_string()),
                });
                continue;
            }
        };
        // Size index s + 1: never the seeds of the altitude curves (size index 0).
        let jobs: Vec<_> = (0..config.samples)
            .map(|i| (s + 1, 0usize, altitude_m, Lighting::Day, i))
            .collect();
        let samples = run_samples(pool, &sim, config, &jobs, done, total, progress)?;
        let r = row(altitude_m, &samples, config.sensors)?;
        for (j, sensor) in r.sensors.iter().take(chosen.len()).enumerate() {
            if per_sensor[j].is_none() && sensor.detection_rate >= RELIABLE {
                per_sensor[j] = Some(size_mm);
            }
        }
        trials.push(SizeTrial {
            size_mm,
            detection_rate: r
                .sensors
                .iter()
                .map(|x| (x.sensor.clone(), x.detection_rate))
                .collect(),
            skipped: None,
        });
    }
    let recommended = if per_sensor.iter().all(|p| p.is_some()) {
        per_sensor.iter().flatten().copied().reduce(f64::max)
    } else {
        None
    };
    Ok(SizeRecommendation {
        altitude_m,
        method: format!(
            "measured: the design made at each of {:?} mm in turn (its other parameters unchanged, the bed and stock sheet scaled with a larger marker) and simulated at {altitude_m} m in daylight, {} samples each; per sensor the smallest size with >= 99 % detection; recommended: the smallest at which every chosen sensor reaches it",
            CANDIDATE_SIZES_MM, config.samples
        ),
        per_sensor_mm: chosen
            .iter()
            .zip(&per_sensor)
            .map(|(k, p)| (ROWS[*k].to_string(), *p))
            .collect(),
        recommended_mm: recommended,
        trials,
    })
}

/// A percentage with one decimal.
fn pct(r: f64) -> String {
    format!("{:.1}", 100.0 * r)
}

/// Millimetres with one decimal, `-` for none.
fn mm(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{:.1}", v * 1000.0))
}

/// The design in words: a marker's dictionary, id and side, or a board's or array's geometry.
fn title(e: &Envelope) -> String {
    match (&e.dictionary, e.id, e.size_mm) {
        (Some(d), Some(id), Some(size)) => format!("{} {d} id {id}, {size} mm", e.design),
        _ => match &e.geometry {
            Some(g) => format!("{} ({g})", e.design),
            None => e.design.clone(),
        },
    }
}

/// The envelope as a short markdown table: per lighting and chosen sensor (and fused) the reach,
/// then, in daylight, per altitude the detection / id rates and the median / p95 errors.
pub fn markdown(e: &Envelope) -> String {
    let axis = if e.axis.is_some() {
        "distance"
    } else {
        "altitude"
    };
    let mut s = format!(
        "# Design envelope: {}\n\n\
         Sensors: {}; {} samples per {axis} and lighting, seed {}, error budget {}.\n\n",
        title(e),
        e.sensors.join(", "),
        e.samples,
        e.seed,
        e.budget_name
    );
    for (sensor, why) in &e.not_simulated {
        s.push_str(&format!("Not simulated: {sensor} - {why}.\n\n"));
    }
    s.push_str(&format!(
        "## Largest {axis} with >= 99 % detection (m)\n\n| lighting |"
    ));
    let names: Vec<String> = e
        .lightings
        .first()
        .map(|c| c.reach_m.iter().map(|r| r.0.clone()).collect())
        .unwrap_or_default();
    for n in &names {
        s.push_str(&format!(" {n} |"));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(names.len()));
    s.push('\n');
    for c in &e.lightings {
        s.push_str(&format!("| {} |", lighting_name(c.lighting)));
        for (_, r) in &c.reach_m {
            s.push_str(&format!(
                " {} |",
                r.map_or("none".to_string(), |a| format!("{a}"))
            ));
        }
        s.push('\n');
    }
    let first = e
        .lightings
        .first()
        .and_then(|c| c.rows.first())
        .and_then(|r| r.sensors.first());
    let second = match first {
        Some(x) if x.points_found.is_some() => "points found (%)",
        Some(x) if x.rejected.is_some() => "rejected by the 15 % check (samples)",
        _ => "id (%)",
    };
    for c in &e.lightings {
        s.push_str(&format!(
            "\n## {}: detection (%) / {second}; xOy median / p95; z median / p95 (mm)\n\n| {axis} (m) |",
            lighting_name(c.lighting)
        ));
        for n in &names {
            s.push_str(&format!(" {n} |"));
        }
        s.push_str("\n|---|");
        s.push_str(&"---|".repeat(names.len()));
        s.push('\n');
        for r in &c.rows {
            s.push_str(&format!("| {} |", r.altitude_m));
            for x in &r.sensors {
                let second = match (x.points_found, x.rejected) {
                    (Some(f), _) => pct(f),
                    (_, Some(n)) => n.to_string(),
                    // An array's joint fit has no check to reject by.
                    _ if second.starts_with("rejected") => "-".into(),
                    _ => pct(x.id_rate),
                };
                s.push_str(&format!(
                    " {} / {second}; {} / {}; {} / {} |",
                    pct(x.detection_rate),
                    mm(x.xy.median_m),
                    mm(x.xy.p95_m),
                    mm(x.z.median_m),
                    mm(x.z.p95_m)
                ));
            }
            s.push('\n');
        }
    }
    if let Some(r) = &e.recommendation {
        s.push_str(&format!(
            "\n## Recommended size for {} m\n\n{}.\n\n",
            r.altitude_m,
            match r.recommended_mm {
                Some(v) => format!("{v} mm"),
                None => "none of the sizes tried reaches 99 % with every chosen sensor".into(),
            }
        ));
        for (n, v) in &r.per_sensor_mm {
            s.push_str(&format!(
                "- {n}: {}\n",
                v.map_or("not reached at any size tried".into(), |v| format!(
                    "{v} mm"
                ))
            ));
        }
        s.push_str(&format!("\nMethod: {}.\n", r.method));
    }
    s.push_str("\nNotes:\n");
    for n in &e.notes {
        s.push_str(&format!("- {n}\n"));
    }
    s
}

/// The envelope's short table as plain text lines (for the kit's PDF): per lighting and sensor
/// the reach, and the recommended size.
pub fn summary_lines(e: &Envelope) -> Vec<String> {
    let mut lines = vec![
        format!(
            "Design envelope (simulated): {}; sensors {}.",
            title(e),
            e.sensors.join(", "),
        ),
        format!(
            "{} samples per altitude and lighting, seed {}, error budget {}.",
            e.samples, e.seed, e.budget_name
        ),
        String::new(),
        "Largest altitude with >= 99 % detection (m):".into(),
    ];
    for c in &e.lightings {
        lines.push(format!(
            "  {:<6} {}",
            lighting_name(c.lighting),
            c.reach_m
                .iter()
                .map(|(n, r)| format!("{n} {}", r.map_or("none".into(), |a| format!("{a}"))))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    if let Some(day) = e.lightings.iter().find(|c| c.lighting == Lighting::Day) {
        lines.push(String::new());
        lines.push(
            "Daylight: altitude (m), fused detection %, fused xOy / z error median (mm):".into(),
        );
        for r in &day.rows {
            if let Some(f) = r.sensors.last() {
                lines.push(format!(
                    "  {:>5}  {:>5}  {} / {}",
                    r.altitude_m,
                    pct(f.detection_rate),
                    mm(f.xy.median_m),
                    mm(f.z.median_m)
                ));
            }
        }
    }
    if let Some(r) = &e.recommendation {
        lines.push(String::new());
        lines.push(format!(
            "Recommended size for {} m: {}",
            r.altitude_m,
            r.recommended_mm
                .map_or("none of the sizes tried".into(), |v| format!("{v} mm"))
        ));
    }
    lines.push(String::new());
    lines.push(
        "Simulation: artuga envelope; real errors include terms the budget may not cover.".into(),
    );
    lines
}

/// Daylight (or the first lighting) detection counts as the altitude experiment's rows, so its
/// plot ([`super::triops::altitude_plot`]) draws the envelope's curves; sensors not chosen
/// count zero.
pub fn as_altitude_result(e: &Envelope) -> super::triops::AltitudeResult {
    use super::triops::{AltitudeResult, AltitudeRow};
    let rows_of = |c: &LightingCurve| -> Vec<AltitudeRow> {
        c.rows
            .iter()
            .map(|r| {
                let mut detected = [0; 3];
                let mut id_read = [0; 3];
                for x in &r.sensors {
                    if let Some(k) = ROWS.iter().position(|n| *n == x.sensor) {
                        detected[k] = x.detected;
                        id_read[k] = x.id_read;
                    }
                }
                let fused = r.sensors.last();
                AltitudeRow {
                    altitude_m: r.altitude_m,
                    lighting: c.lighting,
                    samples: r.samples,
                    detected,
                    id_read,
                    any: fused.map_or(0, |f| f.detected),
                    any_id: fused.map_or(0, |f| f.id_read),
                    false_positives: r.false_positives,
                }
            })
            .collect()
    };
    let day = e
        .lightings
        .iter()
        .find(|c| c.lighting == Lighting::Day)
        .or(e.lightings.first());
    AltitudeResult {
        budget: e.budget_name.clone(),
        budget_magnitudes: None,
        rows: day.map(rows_of).unwrap_or_default(),
        lighting: e
            .lightings
            .iter()
            .filter(|c| Some(*c) != day)
            .flat_map(rows_of)
            .collect(),
    }
}

/// The envelope's figure: on top, detection rate versus altitude per sensor and fused (for a
/// kit or a printed marker the altitude experiment's plot, [`super::triops::altitude_plot`], the
/// paper's Fig. 14 style; for a board or an array, per camera or method, with the fraction of
/// a board's points found dashed), daylight (or the first lighting); below it two panels of
/// position error versus altitude, xOy then z, median (solid) and 95th percentile (dashed),
/// log scale 0.1 mm … 1 m.
pub fn plot(e: &Envelope) -> crate::output::drawing::Drawing {
    use crate::output::drawing::Drawing;
    let day = e
        .lightings
        .iter()
        .find(|c| c.lighting == Lighting::Day)
        .or(e.lightings.first());
    let marker = e.dictionary.is_some();
    let axis = if e.axis.is_some() {
        "distance"
    } else {
        "altitude"
    };
    let top = if marker {
        super::triops::altitude_plot(&as_altitude_result(e))
    } else {
        let empty = LightingCurve {
            lighting: Lighting::Day,
            rows: Vec::new(),
            reach_m: Vec::new(),
        };
        rate_panel(day.unwrap_or(&empty), axis)
    };
    let xy = day.map(|c| error_panel(c, "xOy", axis, |r| r.xy));
    let z = day.map(|c| error_panel(c, "z", axis, |r| r.z));
    let panel_h = xy.as_ref().map_or(0.0, |p| p.height_mm);
    let mut d = Drawing::new(
        top.width_mm,
        top.height_mm + 2.0 * panel_h,
        "Design envelope",
    );
    d.description = if marker {
        format!(
            "Top: daylight detection rate (%) versus altitude (m) per sensor and fused (TriOPS = any chosen sensor{}). Below: xOy, then z, position error in the rig frame, median (solid) and 95th percentile (dashed) per sensor and fused, log scale 0.1 mm to 1 m.",
            if e.sensors.len() == 3 {
                String::new()
            } else {
                format!(
                    "; sensors not chosen are drawn at 0 %; chosen: {}",
                    e.sensors.join(", ")
                )
            }
        )
    } else {
        format!(
            "{}: top, detection rate (%) versus {axis} (m) per row{}; below, xOy then z position error, median (solid) and 95th percentile (dashed), log scale 0.1 mm to 1 m.",
            title(e),
            if day.is_some_and(has_points) {
                ", solid, and points found (%), dashed"
            } else {
                ""
            }
        )
    };
    d.place(&top, 0.0, 2.0 * panel_h);
    if let (Some(xy), Some(z)) = (xy, z) {
        d.place(&xy, 0.0, panel_h);
        d.place(&z, 0.0, 0.0);
    }
    d
}

/// One panel of position error versus altitude (`axis` names the error, `along` the
/// abscissa, `spread` picks the error).
fn error_panel(
    c: &LightingCurve,
    axis: &str,
    along: &str,
    spread: impl Fn(&SensorRow) -> Spread,
) -> crate::output::drawing::Drawing {
    let ticks = [
        (1e-4, "0.1 mm"),
        (1e-3, "1 mm"),
        (1e-2, "10 mm"),
        (1e-1, "100 mm"),
        (1.0, "1 m"),
    ];
    let fraction = |m: f64| ((m.max(1e-4).log10() + 4.0) / 4.0).clamp(0.0, 1.0);
    let series = |r: &SensorRow| {
        let s = spread(r);
        [s.median_m, s.p95_m]
    };
    panel(
        axis,
        c,
        &ticks,
        &fraction,
        &series,
        &format!(
            "{axis} position error vs {along} ({}): solid median, dashed 95th percentile",
            lighting_name(c.lighting)
        ),
    )
}

/// The detection rate (solid) and, for a board, the fraction of its points found (dashed)
/// versus altitude per row name.
fn rate_panel(c: &LightingCurve, along: &str) -> crate::output::drawing::Drawing {
    let ticks = [(0.0, "0 %"), (0.5, "50 %"), (0.99, "99 %")];
    let series = |r: &SensorRow| [Some(r.detection_rate), r.points_found];
    panel(
        "detection",
        c,
        &ticks,
        &|v: f64| v.clamp(0.0, 1.0),
        &series,
        &format!(
            "detection rate vs {along} ({}){}",
            lighting_name(c.lighting),
            if has_points(c) {
                ": solid detection, dashed points found"
            } else {
                ""
            }
        ),
    )
}

/// Whether the rows count a board's points found.
fn has_points(c: &LightingCurve) -> bool {
    c.rows
        .iter()
        .flat_map(|r| &r.sensors)
        .any(|s| s.points_found.is_some())
}

/// A panel of two series per row name (solid, dashed) versus altitude: `ticks` (value, label)
/// on the vertical axis, `fraction` maps a value to 0..=1 of its height.
fn panel(
    name: &str,
    c: &LightingCurve,
    ticks: &[(f64, &str)],
    fraction: &dyn Fn(f64) -> f64,
    series: &dyn Fn(&SensorRow) -> [Option<f64>; 2],
    caption: &str,
) -> crate::output::drawing::Drawing {
    use crate::model::geometry::Point;
    use crate::output::drawing::{Drawing, Item, Role};
    let (left, bottom, width, height) = (20.0, 16.0, 150.0, 60.0);
    let mut d = Drawing::new(left + width + 40.0, bottom + height + 12.0, name);
    let max_alt = c.rows.iter().map(|r| r.altitude_m).fold(1.0, f64::max);
    let x_of = |a: f64| left + width * a / max_alt;
    let y_of = |v: f64| bottom + height * fraction(v);
    let mut lines = Vec::new();
    let mut text = Vec::new();
    for &(m, label) in ticks {
        let y = y_of(m);
        lines.push(Item::Line {
            points: vec![Point::new(left, y), Point::new(left + width, y)],
            closed: false,
            width_mm: 0.1,
            dash_mm: Some(1.0),
        });
        text.push(Item::Text {
            at: Point::new(2.0, y - 1.0),
            size_mm: 2.5,
            text: label.into(),
        });
    }
    for a in (0..=(max_alt.ceil() as usize)).step_by(2) {
        text.push(Item::Text {
            at: Point::new(x_of(a as f64) - 2.0, bottom - 6.0),
            size_mm: 2.5,
            text: format!("{a} m"),
        });
    }
    // The altitude plot's line widths: visual, thermal, LiDAR, then the fusion (and any other
    // row: an array's methods).
    let widths = [0.25, 0.4, 0.55, 0.9];
    let names: Vec<String> = c
        .rows
        .first()
        .map(|r| r.sensors.iter().map(|s| s.sensor.clone()).collect())
        .unwrap_or_default();
    for (j, name) in names.iter().enumerate() {
        let w = ROWS.iter().position(|n| n == name).map_or(
            if name == "fused" {
                widths[3]
            } else {
                widths[(2 * j).min(3)]
            },
            |k| widths[k],
        );
        for (dash, second) in [(None, false), (Some(1.5), true)] {
            let points: Vec<Point> = c
                .rows
                .iter()
                .filter_map(|r| {
                    let v = series(&r.sensors[j])[usize::from(second)]?;
                    Some(Point::new(x_of(r.altitude_m), y_of(v)))
                })
                .collect();
            if points.len() > 1 {
                lines.push(Item::Line {
                    points,
                    closed: false,
                    width_mm: w,
                    dash_mm: dash,
                });
            }
        }
        let y = bottom + height - 8.0 * j as f64;
        lines.push(Item::Line {
            points: vec![
                Point::new(left + width + 3.0, y + 1.0),
                Point::new(left + width + 11.0, y + 1.0),
            ],
            closed: false,
            width_mm: w,
            dash_mm: None,
        });
        text.push(Item::Text {
            at: Point::new(left + width + 13.0, y),
            size_mm: 3.0,
            text: name.clone(),
        });
    }
    text.push(Item::Text {
        at: Point::new(left, bottom + height + 6.0),
        size_mm: 3.0,
        text: caption.to_string(),
    });
    d.layer("errors", Role::Label).items = lines;
    d.layer("errors-text", Role::Label).items = text;
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_per_coordinate_and_do_not_depend_on_order() {
        let a = sample_seed(1, 0, 2, Lighting::Day, 3);
        assert_eq!(a, sample_seed(1, 0, 2, Lighting::Day, 3));
        for other in [
            sample_seed(2, 0, 2, Lighting::Day, 3),
            sample_seed(1, 1, 2, Lighting::Day, 3),
            sample_seed(1, 0, 3, Lighting::Day, 3),
            sample_seed(1, 0, 2, Lighting::Dark, 3),
            sample_seed(1, 0, 2, Lighting::Day, 4),
            sample_seed(1, 0, 3, Lighting::Day, 2),
        ] {
            assert_ne!(a, other);
        }
    }

    #[test]
    fn quantiles_are_nearest_rank_and_reach_is_the_largest_reliable_altitude() {
        let e: Vec<f64> = (1..=20).map(|v| v as f64).collect();
        let s = Spread::of(&e);
        assert_eq!((s.median_m, s.p95_m), (Some(11.0), Some(19.0)));
        assert_eq!(Spread::of(&[]).median_m, None);
        assert_eq!(
            reach_m(&[1.0, 2.0, 3.0, 4.0], &[0.5, 1.0, 0.99, 0.98]),
            Some(3.0)
        );
        assert_eq!(reach_m(&[1.0, 2.0], &[0.5, 0.9]), None);
    }

    #[test]
    fn bad_settings_name_their_field() {
        let field = |c: EnvelopeConfig| match envelope(&c, &|_, _| {}) {
            Err(SimulationError::Artuga(Error::Invalid { field, .. })) => field,
            other => panic!("{other:?}"),
        };
        let base = EnvelopeConfig::default;
        assert_eq!(
            field(EnvelopeConfig {
                samples: 0,
                ..base()
            }),
            "samples"
        );
        // 24 altitudes x 3 lightings x 20000 samples: 1.44 million views, refused before any.
        assert_eq!(
            field(EnvelopeConfig {
                samples: 20_000,
                ..base()
            }),
            "samples"
        );
        assert_eq!(
            field(EnvelopeConfig {
                altitudes_m: vec![],
                ..base()
            }),
            "altitudes"
        );
        assert_eq!(
            field(EnvelopeConfig {
                altitudes_m: vec![f64::NAN],
                ..base()
            }),
            "altitudes"
        );
        assert_eq!(
            field(EnvelopeConfig {
                sensors: [false; 3],
                ..base()
            }),
            "sensors"
        );
        assert_eq!(
            field(EnvelopeConfig {
                design: EnvelopeDesign::Printed(ArtugaParams::default()),
                ..base()
            }),
            "sensors"
        );
    }
}

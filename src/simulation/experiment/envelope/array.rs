//! The design envelope of the spatial array: per distance, the rate at which the tracker gives
//! the camera's pose and its position error, for the paper's average method (with its 15 %
//! check) and our joint fit side by side, rendered and tracked as `artuga experiment array`
//! does ([`ArrayScene`]).
//!
//! **Method.** Each sample puts the camera at the distance asked from the array's origin, at an
//! elevation uniform in 10°…70° and an azimuth uniform in 0°…80° (the paper's measurement grid,
//! [`crate::simulation::experiment::array::GROUPS`], as ranges), looking at the origin; the
//! scene is the array experiment's (in darkness an on-camera light, auto exposure on the
//! brightest marker; see *Lighting* for day and glare), the noise seeded per sample. A method *detects* when it gives a pose
//! that passes its check; the error is the camera's position against the position as measured
//! (the budget's reference term), in the array's frame g (z up): xOy horizontal Euclidean,
//! z vertical. The budget's intrinsics and reference terms apply, as in the experiment; the
//! camera stands still.
//!
//! **Lighting.** `dark` is the paper's scene: the array seen by its retroreflective film under
//! the camera's own light. `day` lights it by an overcast sky (each marker by its plane's
//! sky-view factor, the film and print reflecting diffusely) and `glare` adds the kit's sun
//! glare over the array's origin ([`ArrayScene::position_in`]). The thermal camera (the array
//! is not heated) and the LiDAR are not simulated.

use super::{Envelope, EnvelopeConfig, EnvelopeRow, Job, curve_jobs, par_samples, pool, posed_row};
use crate::designs::array::ArraySpec;
use crate::designs::array::visibility::viewpoint;
use crate::error::Error;
use crate::simulation::SimulationError;
use crate::simulation::experiment::array::{ArrayScene, Outcome};
use std::sync::atomic::AtomicUsize;

/// The elevations (degrees) a sample's camera is drawn from: the paper's grid's range.
pub const ELEVATION_DEG: (f64, f64) = (10.0, 70.0);

/// The azimuths (degrees) a sample's camera is drawn from: the paper's grid's range.
pub const AZIMUTH_DEG: (f64, f64) = (0.0, 80.0);

/// Refuses the sensors the array is not simulated for.
pub fn check(config: &EnvelopeConfig) -> Result<(), Error> {
    if config.sensors[1] || config.sensors[2] {
        return Err(Error::invalid(
            "sensors",
            "the array is tracked by a visual camera (it is not heated, and its LiDAR returns are not simulated); allowed: visual",
        ));
    }
    Ok(())
}

/// The array's envelope (see the module docs); `progress(done, total)` after each sample.
pub fn envelope(
    config: &EnvelopeConfig,
    spec: &ArraySpec,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Envelope, SimulationError> {
    let budget = config.budget.clone().stationary();
    let world = ArrayScene::new(spec, &config.rig.visual, &budget)?;
    let markers = crate::designs::array::MarkerArray::new(spec)?.markers.len();
    let pool = pool(config.threads)?;
    let lightings = config.lightings_once();
    let jobs = curve_jobs(config, &lightings);
    let total = jobs.len();
    let observe = |&(_, _, distance_m, lighting, _): &Job, seed: u64| {
        let mut rng = crate::simulation::render::seeded(seed, 0xA77A);
        let mut uniform =
            |(lo, hi): (f64, f64)| lo + (hi - lo) * crate::simulation::render::unit(&mut rng);
        let elevation = uniform(ELEVATION_DEG);
        let azimuth = uniform(AZIMUTH_DEG);
        let at = world.position_in(&viewpoint(distance_m, elevation, azimuth), seed, lighting);
        let image = world.image(&at, seed)?;
        let error = |o: Outcome| match o {
            Outcome::Position(p) => {
                let d = p - at.measured;
                Ok((d.x.hypot(d.y), d.z.abs()))
            }
            other => Err(other == Outcome::Rejected),
        };
        Ok([error(image.average), error(image.joint)])
    };
    let done = AtomicUsize::new(0);
    let samples = par_samples(&pool, config.seed, &jobs, &observe, &done, total, progress)?;
    progress(total, total);
    let curves = super::curves(&samples, config, &lightings, |distance_m, chunk| {
        let n = chunk.len();
        let sensors = ["average", "joint"]
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let rejected = chunk.iter().filter(|s| s[k] == Err(true)).count();
                super::SensorRow {
                    rejected: (k == 0).then_some(rejected),
                    ..posed_row(name, chunk, |s| s[k].ok())
                }
            })
            .collect();
        Ok::<_, SimulationError>(EnvelopeRow {
            altitude_m: distance_m,
            samples: n,
            sensors,
            false_positives: 0,
        })
    })?;
    let notes = vec![
        "rows: the visual camera's tracker by method - average (the paper's: the markers' poses averaged, rejected by its 15 % check) and joint (one fit over every marker's corners); the same images for both, rendered and tracked as artuga experiment array does".to_string(),
        format!(
            "each sample: the camera at the row's distance (altitude_m) from the array's origin, elevation uniform in {}-{} deg, azimuth uniform in {}-{} deg, looking at the origin",
            ELEVATION_DEG.0, ELEVATION_DEG.1, AZIMUTH_DEG.0, AZIMUTH_DEG.1
        ),
        "detection: the method gave a pose (and, for the average, it passed the 15 % check); id rate: the same (the markers' ids are read to track); errors of the camera's position against the position as measured, in the array's frame g (z up): xOy horizontal Euclidean, z vertical".to_string(),
        format!(
            "reach: the largest distance with >= 99 % detection; with {} samples per distance that means no miss at all{}",
            config.samples,
            if config.samples < 100 { "" } else { " but 1 in 100" }
        ),
        "of the error budget the intrinsics term (the tracker uses the camera as calibrated) and the reference term (each position as measured) apply; the camera stands still".to_string(),
    ];
    Ok(Envelope {
        design: "spatial array".into(),
        geometry: Some(format!(
            "{markers} markers, footprint {}, height {}",
            spec.footprint, spec.height
        )),
        axis: Some("altitude_m is the camera's distance from the array's origin (m)".into()),
        dictionary: None,
        id: None,
        size_mm: None,
        sensors: vec!["visual".into()],
        not_simulated: vec![
            (
                "thermal".into(),
                "the array is not heated: no thermal contrast".into(),
            ),
            (
                "lidar".into(),
                "the array's LiDAR returns are not simulated; the paper tracks it with a camera"
                    .into(),
            ),
        ],
        samples: config.samples,
        seed: config.seed,
        lateral_fraction: None,
        budget: budget.clone(),
        budget_name: budget.terms(),
        notes,
        lightings: curves,
        recommendation: None,
    })
}

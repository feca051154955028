//! The ArTuga paper's experiments with TriOPS in simulation: the cage characterisation (§4.2,
//! Table 1) and detection versus altitude (§4.3.1, Fig. 14), with the dark and sun-glare scenes
//! of §4.3.2.
//!
//! **Rig.** [`Rig::triops`]: the paper's sensors — the visual camera (1440 × 1080, 45° HFOV),
//! the thermal camera (640 × 512, 50° HFOV), an OS1-64 at 1024 × 10 Hz — rigidly mounted and
//! facing down. The rig frame is the visual camera's (x right, y down, z forward = down when
//! hanging); the thermal camera sits 7 cm along +x, turned by a fraction of a degree, the LiDAR
//! 12 cm along +y with its spin axis horizontal so its sweep passes through the nadir
//! ([`crate::simulation::render::lidar::looking_down`]).
//!
//! **Scene.** The as-built ArTuga (the default kit: 4x4_50 id 0, 220 mm, cork 3 mm) on its
//! heated bed lying on 0.3-albedo ground, its face 2 cm above it, turned by a random yaw. Each
//! sensor renders it (visual: daylight, read noise 2 DN, blur 0.5 px; thermal: the kit's
//! conduction/convection model at 20 °C ambient, heat spread, NETD; LiDAR: the OS1-64 model
//! with its retroreflector artefacts) and detects it with its own detector; cameras estimate
//! the pose by IPPE + LM with the marker side, the LiDAR by its plane and square fit. All
//! estimates are carried into the rig frame by the known extrinsics and fused (eq. 1–3).
//!
//! **Errors** are measured in the rig frame, whose z is the vertical: the xOy error is the
//! horizontal Euclidean distance, the z error the absolute vertical difference (the paper's
//! definitions). The simulation has no calibration or reference-measurement errors, so its
//! camera errors are far below the paper's; the LiDAR's come from its sparse, noisy returns.

use crate::designs::artuga::{ArtugaParams, Kit};
use crate::error::Error;
use crate::estimation::calibrate::rigid::{Observed, fit_transform};
use crate::estimation::fusion::{Characterisation, SensorEstimate, Weights, fuse};
use crate::formats::cloud::PointCloud;
use crate::model::camera::{Camera, CameraFromTarget};
use crate::model::dictionary::Dictionary;
use crate::model::geometry::Point;
use crate::output::drawing::{Drawing, Item, Role};
use crate::sensing::detect::{DetectorConfig, detect};
use crate::sensing::lidar::{LidarConfig, LidarDetector};
use crate::sensing::pose::estimate_square;
use crate::simulation::SimulationError;
use crate::simulation::budget::{
    ErrorBudget, Extrinsics, Motion, SampleMotion, estimate_intrinsics,
};
use crate::simulation::render::lidar::{
    LidarModel, LidarScene, ScanEffects, artuga_on_ground, simulate_with,
};
use crate::simulation::render::thermal::ThermalImage;
use crate::simulation::render::{Glare, KitTarget, Renderer, ThermalScene, VisualScene};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Height of the marker's face above the ground (m): the plate on its heated bed.
pub const FACE_HEIGHT_M: f64 = 0.02;
/// Names of the rows of the result tables, in order: the sensors, then the fusion.
pub const ROWS: [&str; 3] = ["visual", "thermal", "lidar"];

/// The three sensors and where they sit on the rig.
#[derive(Debug, Clone)]
pub struct Rig {
    /// The visual camera (its frame is the rig frame).
    pub visual: Camera,
    /// The thermal camera.
    pub thermal: Camera,
    /// The LiDAR.
    pub lidar: LidarModel,
    /// M_{rig,thermal}.
    pub rig_from_thermal: Isometry3<f64>,
    /// M_{rig,lidar} (the LiDAR's sensor frame).
    pub rig_from_lidar: Isometry3<f64>,
}

impl Rig {
    /// The paper's TriOPS (see the module docs).
    pub fn triops() -> Rig {
        // LiDAR sensor axes in the rig frame: x (forward) = rig +z (down when hanging), y = rig
        // −y, z (spin axis) = rig +x.
        let r = Matrix3::new(
            0.0, 0.0, 1.0, //
            0.0, -1.0, 0.0, //
            1.0, 0.0, 0.0,
        );
        Rig {
            visual: Camera::visual_preset(),
            thermal: Camera::thermal_preset(),
            lidar: LidarModel::os1_64(1024),
            rig_from_thermal: Isometry3::from_parts(
                Translation3::new(0.07, 0.0, 0.0),
                UnitQuaternion::from_euler_angles(
                    0.3f64.to_radians(),
                    -0.4f64.to_radians(),
                    0.2f64.to_radians(),
                ),
            ),
            rig_from_lidar: Isometry3::from_parts(
                Translation3::new(0.0, 0.12, 0.0),
                UnitQuaternion::from_matrix(&r),
            ),
        }
    }

    /// M_{world,rig} of the rig hanging at `altitude_m` above the world origin, facing down
    /// (world: z up; the rig's x along the world's x).
    pub fn world_from_rig(altitude_m: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(0.0, 0.0, altitude_m),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        )
    }

    /// M_{rig,sensor} for sensor index 0 (visual), 1 (thermal), 2 (LiDAR).
    pub fn rig_from_sensor(&self, sensor: usize) -> Isometry3<f64> {
        match sensor {
            0 => Isometry3::identity(),
            1 => self.rig_from_thermal,
            _ => self.rig_from_lidar,
        }
    }
}

/// The lighting of a scene (§4.3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Lighting {
    /// A day with favourable light.
    Day,
    /// A closed locker without any light (the visual camera sees read noise only).
    Dark,
    /// Intense sunlight reflected into the visual camera over the marker.
    SunGlare,
}

/// Where the marker lies and how the rig sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Marker centre on the ground (world m) relative to the point below the rig.
    pub x_m: f64,
    /// See `x_m`.
    pub y_m: f64,
    /// Yaw of the marker about the vertical (radians).
    pub yaw: f64,
    /// Height of the rig above the ground (m).
    pub altitude_m: f64,
    /// The lighting.
    pub lighting: Lighting,
}

/// What one sensor reported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// The id read, or `None` when the marker was found but its code not read (LiDAR).
    pub id: Option<usize>,
    /// The marker centre in the rig frame (m).
    pub position_rig: Point3<f64>,
    /// M_{sensor,marker} when the sensor gives a full pose.
    pub sensor_from_marker: Option<Isometry3<f64>>,
}

/// One sample: each sensor's reading (when it found the marker) and the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Visual, thermal, LiDAR.
    pub readings: [Option<Reading>; 3],
    /// The LiDAR's centre by the paper's method (mid-point of the filtered points' extremes),
    /// in the rig frame.
    pub lidar_extremes_rig: Option<Point3<f64>>,
    /// The true marker centre in the rig frame.
    pub truth_rig: Point3<f64>,
    /// The marker centre in the rig frame as the experiment's reference measured it (the
    /// truth with the budget's [`Reference`](crate::simulation::budget::Reference) error; the
    /// truth without it).
    pub reference_rig: Point3<f64>,
    /// M_{sensor,marker} truth per sensor.
    pub truth_sensor_from_marker: [Isometry3<f64>; 3],
    /// Detections of other ids or far from the marker (false positives), all sensors.
    pub false_positives: usize,
}

/// What the rig's sensors recorded of one placement ([`Simulator::render`]).
pub struct Frames {
    /// The visual frame, when rendered.
    pub visual: Option<crate::model::image::Gray8>,
    /// The thermal frame, when rendered.
    pub thermal: Option<ThermalImage>,
    /// The LiDAR scan, when rendered.
    pub cloud: Option<PointCloud>,
    /// The true marker centre in the rig frame.
    pub truth_rig: Point3<f64>,
    /// M_{sensor,marker} truth per sensor.
    pub truth_sensor_from_marker: [Isometry3<f64>; 3],
}

/// The prepared sensors of a run: renderers, detectors and the kit. The sensors render
/// through the true rig and estimate through the rig as calibrated (the same without an
/// error budget).
pub struct Simulator {
    rig: Rig,
    estimated: Rig,
    budget: ErrorBudget,
    reference_bias_m: Vector3<f64>,
    kit: Kit,
    target: KitTarget,
    dictionary: std::sync::Arc<Dictionary>,
    visual: Renderer,
    thermal: Renderer,
    lidar: LidarDetector,
    id: usize,
    side_m: f64,
}

impl Simulator {
    /// The default ArTuga kit seen by `rig`, without error budget (exact intrinsics,
    /// extrinsics and reference).
    pub fn new(rig: Rig) -> Result<Simulator, SimulationError> {
        Simulator::for_kit(rig, &ArtugaParams::default(), &ErrorBudget::none())
    }

    /// The ArTuga kit of `params` seen by `rig` under the error budget `budget`.
    pub fn for_kit(
        rig: Rig,
        params: &ArtugaParams,
        budget: &ErrorBudget,
    ) -> Result<Simulator, SimulationError> {
        budget.validate()?;
        let params = params.clone();
        let kit = Kit::new(&params)?;
        let marker = params.marker()?;
        let target = KitTarget::new(&kit);
        let dictionary = crate::model::dictionary::builtin(&params.dict).ok_or_else(|| {
            Error::invalid("dict", format!("unknown dictionary '{}'", params.dict))
        })?;
        let side_m = marker.side_mm() / 1000.0;
        let lidar = LidarDetector::new(
            &dictionary,
            LidarConfig {
                side_m,
                ..LidarConfig::default()
            },
        )
        .map_err(Error::from)?;
        let bad_camera = SimulationError::render("camera");
        let mut estimated = rig.clone();
        if let Some(term) = &budget.intrinsics {
            estimated.visual = estimate_intrinsics(&rig.visual, false, term, budget.seed)?;
            estimated.thermal = estimate_intrinsics(&rig.thermal, true, term, budget.seed ^ 0x7E)?;
        }
        let reference_bias_m = budget
            .reference
            .map_or(Vector3::zeros(), |r| r.bias(budget.seed));
        let mut sim = Simulator {
            visual: Renderer::new(rig.visual).map_err(bad_camera)?,
            thermal: Renderer::new(rig.thermal).map_err(bad_camera)?,
            id: marker.id(),
            estimated,
            budget: budget.clone(),
            reference_bias_m,
            rig,
            kit,
            target,
            dictionary,
            lidar,
            side_m,
        };
        if let Some(term) = budget.extrinsics {
            sim.estimated = sim.calibrate_extrinsics(&term)?;
        }
        Ok(sim)
    }

    /// The rig as its extrinsics are estimated from the marker seen by every sensor (through
    /// the estimated intrinsics) at `term.positions` still positions 1 m below, as
    /// `artuga calibrate-extrinsic` estimates them: M_{thermal,visual} and M_{lidar,visual}
    /// fitted to the pairs ([`fit_transform`]), the visual camera's frame being the rig's.
    fn calibrate_extrinsics(&self, term: &Extrinsics) -> Result<Rig, SimulationError> {
        let mut rng = crate::simulation::render::seeded(self.budget.seed, 0xE1);
        let mut pairs: [Vec<(Observed, Observed)>; 2] = [Vec::new(), Vec::new()];
        for i in 0..term.positions {
            let placement = Placement {
                x_m: uniform(&mut rng, -0.2, 0.2),
                y_m: uniform(&mut rng, -0.12, 0.12),
                yaw: uniform(&mut rng, -std::f64::consts::PI, std::f64::consts::PI),
                altitude_m: 1.0,
                lighting: Lighting::Day,
            };
            let seed = self.budget.seed.wrapping_mul(0xE17).wrapping_add(i as u64);
            let o = self.observe_still(&placement, seed)?;
            let in_sensor = |k: usize| {
                o.readings[k].map(|r| match r.sensor_from_marker {
                    Some(m) => Observed::Pose(m),
                    None => Observed::Centre(
                        self.estimated.rig_from_sensor(k).inverse() * r.position_rig,
                    ),
                })
            };
            let Some(visual) = in_sensor(0) else { continue };
            for (pair, k) in pairs.iter_mut().zip([1, 2]) {
                if let Some(other) = in_sensor(k) {
                    pair.push((visual, other));
                }
            }
        }
        let mut rig = self.estimated.clone();
        let thermal = fit_transform(&pairs[0], self.side_m)?;
        rig.rig_from_thermal = thermal.b_from_a.inverse();
        let lidar = fit_transform(&pairs[1], self.side_m)?;
        rig.rig_from_lidar = lidar.b_from_a.inverse();
        Ok(rig)
    }

    /// The rig the estimates go through: intrinsics and extrinsics as calibrated under the
    /// budget (the true rig without one).
    pub fn estimated_rig(&self) -> &Rig {
        &self.estimated
    }

    /// The error budget of this simulator.
    pub fn budget(&self) -> &ErrorBudget {
        &self.budget
    }

    /// The rig.
    pub fn rig(&self) -> &Rig {
        &self.rig
    }

    /// Renders one placement with the sensors asked for (`which`: visual, thermal, LiDAR),
    /// without detecting: the frames a rig would record (moving as the budget's
    /// [`Motion`] says), and the truth.
    pub fn render(
        &self,
        p: &Placement,
        seed: u64,
        which: [bool; 3],
    ) -> Result<Frames, SimulationError> {
        self.render_with(p, seed, which, self.budget.motion.as_ref())
    }

    fn render_with(
        &self,
        p: &Placement,
        seed: u64,
        which: [bool; 3],
        motion: Option<&Motion>,
    ) -> Result<Frames, SimulationError> {
        let world_from_rig = Rig::world_from_rig(p.altitude_m);
        let world_from_target = Isometry3::from_parts(
            Translation3::new(p.x_m, p.y_m, FACE_HEIGHT_M),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw),
        );
        let rig_from_target = world_from_rig.inverse() * world_from_target;
        let sensor_from_target = |k: usize| self.rig.rig_from_sensor(k).inverse() * rig_from_target;
        // Each sensor's poses during its capture, with their weights: the still pose, or the
        // path the moving rig takes (see `SensorMotion`).
        let moving = motion.map(|m| SampleMotion::draw(m, seed));
        let path = |k: usize, focal_px: f64| -> Vec<(CameraFromTarget, f64)> {
            match (&moving, motion) {
                (Some(draw), Some(m)) => draw
                    .path(m, k, p.altitude_m, focal_px)
                    .into_iter()
                    .map(|(rig_from_rig_t, w)| {
                        let moved = rig_from_rig_t.inverse() * rig_from_target;
                        (
                            CameraFromTarget(self.rig.rig_from_sensor(k).inverse() * moved),
                            w,
                        )
                    })
                    .collect(),
                _ => vec![(CameraFromTarget(sensor_from_target(k)), 1.0)],
            }
        };
        let bad = SimulationError::render("scene");
        let visual = if which[0] {
            let scene = visual_scene(p.lighting, &self.rig.visual, &sensor_from_target(0));
            let (gray, _) = self
                .visual
                .visual_exposed(&self.target, &path(0, self.rig.visual.fx), &scene, seed)
                .map_err(bad)?;
            Some(gray)
        } else {
            None
        };
        let thermal = if which[1] {
            // Outdoors in flight (where the rig moves); the cage is in a lab.
            let mut scene = match (&self.budget.outdoors, motion) {
                (Some(o), Some(_)) => {
                    let sun = match p.lighting {
                        Lighting::Day => o.day_sun_w_m2,
                        Lighting::SunGlare => o.glare_sun_w_m2,
                        Lighting::Dark => 0.0,
                    };
                    ThermalScene::for_kit_in(&self.target, 20.0, &o.conditions(sun))
                }
                _ => ThermalScene::for_kit(&self.target, 20.0),
            };
            if let Some(optics) = &self.budget.thermal {
                optics.apply(&mut scene);
            }
            let (image, _) = self
                .thermal
                .thermal_exposed(
                    &self.target,
                    &path(1, self.rig.thermal.fx),
                    &scene,
                    seed ^ 0x7E,
                )
                .map_err(bad)?;
            Some(image)
        } else {
            None
        };
        let cloud = if which[2] {
            let bed = (
                self.kit.stack.bed_mm.0 / 1000.0,
                self.kit.stack.bed_mm.1 / 1000.0,
            );
            let lidar_scene = LidarScene {
                targets: vec![artuga_on_ground(
                    &self.target,
                    bed,
                    FACE_HEIGHT_M,
                    p.x_m,
                    p.y_m,
                    p.yaw,
                )],
                occluders: vec![],
                ground_albedo: Some(0.3),
            };
            // The LiDAR at its nadir column's capture, and (with the budget's LiDAR term) each
            // measurement from where the rig is then within the sweep.
            let rig_from_rig_t = match (&moving, motion) {
                (Some(draw), Some(m)) => draw.path(m, 2, p.altitude_m, 1.0)[0].0,
                _ => Isometry3::identity(),
            };
            let world_from_lidar = world_from_rig * rig_from_rig_t * self.rig.rig_from_lidar;
            let lidar_in_rig = self.rig.rig_from_lidar;
            let in_sweep = |dt: f64| match &moving {
                Some(draw) => {
                    lidar_in_rig.inverse()
                        * rig_from_rig_t.inverse()
                        * draw.pose_at(2, dt)
                        * lidar_in_rig
                }
                None => Isometry3::identity(),
            };
            let effects = match &self.budget.lidar {
                Some(beam) => ScanEffects {
                    footprint_rays: beam.footprint_rays,
                    blooming: beam.blooming,
                    motion: (beam.sweep_motion && moving.is_some())
                        .then_some(&in_sweep as &dyn Fn(f64) -> Isometry3<f64>),
                },
                None => ScanEffects::default(),
            };
            let frame = simulate_with(
                &self.rig.lidar,
                &lidar_scene,
                &world_from_lidar,
                &effects,
                seed ^ 0x11,
            )
            .map_err(bad)?;
            Some(frame.cloud)
        } else {
            None
        };
        Ok(Frames {
            visual,
            thermal,
            cloud,
            truth_rig: Point3::from(rig_from_target.translation.vector),
            truth_sensor_from_marker: [
                sensor_from_target(0),
                sensor_from_target(1),
                sensor_from_target(2),
            ],
        })
    }

    /// Renders and detects one placement with every sensor (moving as the budget says).
    pub fn observe(&self, p: &Placement, seed: u64) -> Result<Observation, SimulationError> {
        self.observe_with(p, seed, self.budget.motion.as_ref())
    }

    /// [`Simulator::observe`] with the rig standing still whatever the budget's motion.
    pub fn observe_still(&self, p: &Placement, seed: u64) -> Result<Observation, SimulationError> {
        self.observe_with(p, seed, None)
    }

    fn observe_with(
        &self,
        p: &Placement,
        seed: u64,
        motion: Option<&Motion>,
    ) -> Result<Observation, SimulationError> {
        let frames = self.render_with(p, seed, [true; 3], motion)?;
        let mut false_positives = 0;
        let rig = &self.estimated;
        let mut camera_reading = |k: usize, gray: &crate::model::image::Gray8, camera: &Camera| {
            let found = detect(gray, &self.dictionary, &DetectorConfig::default());
            false_positives += found.iter().filter(|d| d.id != self.id).count();
            found
                .iter()
                .find(|d| d.id == self.id)
                .and_then(|d| estimate_square(camera, &d.corners, self.side_m))
                .map(|pose| {
                    let m = pose.best.camera_from_marker.0;
                    Reading {
                        id: Some(self.id),
                        position_rig: rig.rig_from_sensor(k) * Point3::from(m.translation.vector),
                        sensor_from_marker: Some(m),
                    }
                })
        };
        let visual = frames
            .visual
            .as_ref()
            .and_then(|gray| camera_reading(0, gray, &rig.visual));
        let thermal = match &frames.thermal {
            Some(ThermalImage::Display(gray)) => camera_reading(1, gray, &rig.thermal),
            _ => None,
        };
        let cloud = frames.cloud.as_ref().expect("rendered");
        let (lidar, extremes, fp) = self.lidar_reading(cloud, &frames.truth_sensor_from_marker[2]);
        false_positives += fp;
        let reference_rig = match &self.budget.reference {
            Some(r) => r.measure(&frames.truth_rig, &self.reference_bias_m, seed),
            None => frames.truth_rig,
        };
        Ok(Observation {
            readings: [visual, thermal, lidar],
            lidar_extremes_rig: extremes,
            truth_rig: frames.truth_rig,
            reference_rig,
            truth_sensor_from_marker: frames.truth_sensor_from_marker,
            false_positives,
        })
    }

    /// The LiDAR detection nearest the truth (within half a marker side; others are false
    /// positives), its paper-method centre, and the false-positive count.
    fn lidar_reading(
        &self,
        cloud: &PointCloud,
        lidar_from_target: &Isometry3<f64>,
    ) -> (Option<Reading>, Option<Point3<f64>>, usize) {
        let Ok(found) = self.lidar.detect(cloud) else {
            return (None, None, 0);
        };
        let truth = Point3::from(lidar_from_target.translation.vector);
        let (near, far): (Vec<_>, Vec<_>) = found
            .iter()
            .partition(|d| (d.centre - truth).norm() < self.side_m / 2.0);
        let wrong_id = near
            .iter()
            .filter(|d| d.id.is_some_and(|id| id != self.id))
            .count();
        let Some(best) = near.iter().find(|d| d.id.is_none_or(|id| id == self.id)) else {
            return (None, None, far.len() + wrong_id);
        };
        let to_rig = |p: Point3<f64>| self.estimated.rig_from_lidar * p;
        (
            Some(Reading {
                id: best.id,
                position_rig: to_rig(best.centre),
                sensor_from_marker: best.sensor_from_marker,
            }),
            Some(to_rig(best.centre_extremes)),
            far.len() + wrong_id,
        )
    }
}

/// The visual scene for a lighting: daylight with read noise 2 DN and 0.5 px blur; darkness
/// (illumination 0: read noise only); or sun glare, a saturated blob three marker-widths wide
/// centred on the marker's image.
fn visual_scene(
    lighting: Lighting,
    camera: &Camera,
    camera_from_target: &Isometry3<f64>,
) -> VisualScene {
    let day = VisualScene {
        noise_sigma: 2.0,
        blur_sigma_px: 0.5,
        ..VisualScene::default()
    };
    match lighting {
        Lighting::Day => day,
        Lighting::Dark => VisualScene {
            illumination: 0.0,
            ..day
        },
        Lighting::SunGlare => {
            let centre = camera
                .project(&Point3::from(camera_from_target.translation.vector))
                .unwrap_or(nalgebra::Point2::new(camera.cx, camera.cy));
            let width_px = camera.fx * 0.22 / camera_from_target.translation.z.max(0.1);
            VisualScene {
                glare: Some(Glare {
                    peak: 4.0,
                    sigma_px: (1.5 * width_px).clamp(20.0, 5000.0),
                    centre_px: Some([centre.x, centre.y]),
                }),
                ..day
            }
        }
    }
}

/// Maximum, mean and standard deviation of a set of errors (m), as the paper's Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Figures {
    /// Largest error.
    pub max: f64,
    /// Mean error.
    pub mean: f64,
    /// Standard deviation (population).
    pub sd: f64,
    /// Samples.
    pub n: usize,
}

impl Figures {
    /// The figures of `errors`; all zero for none.
    pub fn of(errors: &[f64]) -> Figures {
        if errors.is_empty() {
            return Figures {
                max: 0.0,
                mean: 0.0,
                sd: 0.0,
                n: 0,
            };
        }
        let n = errors.len() as f64;
        let mean = errors.iter().sum::<f64>() / n;
        let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
        Figures {
            max: errors.iter().copied().fold(0.0, f64::max),
            mean,
            sd,
            n: errors.len(),
        }
    }
}

/// One row of the cage table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CageRow {
    /// Sensor or method.
    pub name: String,
    /// xOy Euclidean errors (m), one per sample where it gave a position.
    pub errors_xy_m: Vec<f64>,
    /// z absolute errors (m).
    pub errors_z_m: Vec<f64>,
    /// Figures of the xOy errors.
    pub xy: Figures,
    /// Figures of the z errors.
    pub z: Figures,
}

impl CageRow {
    fn new(name: &str, errors: Vec<(f64, f64)>) -> CageRow {
        let (xy, z): (Vec<f64>, Vec<f64>) = errors.into_iter().unzip();
        CageRow {
            name: name.into(),
            xy: Figures::of(&xy),
            z: Figures::of(&z),
            errors_xy_m: xy,
            errors_z_m: z,
        }
    }
}

/// Settings of the cage experiment.
#[derive(Debug, Clone)]
pub struct CageConfig {
    /// Marker positions (the paper: more than 400).
    pub samples: usize,
    /// Rig height above the floor (m): the paper's 1 m cage.
    pub altitude_m: f64,
    /// Half-extent of the floor grid along x and y (m): the marker stays in every sensor's view.
    pub half_extent_m: (f64, f64),
    /// Seed of positions, yaws and noise.
    pub seed: u64,
    /// The error budget; default every term but motion (the cage is still).
    pub budget: ErrorBudget,
}

impl Default for CageConfig {
    fn default() -> CageConfig {
        CageConfig {
            samples: 400,
            altitude_m: 1.0,
            half_extent_m: (0.2, 0.12),
            seed: 1,
            budget: ErrorBudget::default().stationary(),
        }
    }
}

/// The cage run's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CageResult {
    /// Samples run.
    pub samples: usize,
    /// Visual, thermal, LiDAR (square fit), LiDAR by the paper's centroid of extremes,
    /// fusion with the paper's weights, fusion with this run's eq. 3 weights.
    pub rows: Vec<CageRow>,
    /// Eq. 3 weights (xOy, z) per sensor from this run's errors.
    pub weights_eq3: [(f64, f64); 3],
    /// Samples in which each sensor found the marker.
    pub detected: [usize; 3],
    /// False positives over the run.
    pub false_positives: usize,
    /// The error-budget terms that were on ([`ErrorBudget::terms`]).
    pub budget: String,
    /// The budget's magnitudes, every term (`null` where off); always written by
    /// [`cage_result`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget_magnitudes: Option<ErrorBudget>,
    /// The calibrated focal lengths' relative errors, visual and thermal (fx / true fx − 1;
    /// 0 without the intrinsics term).
    pub focal_error: [f64; 2],
}

fn errors(est: &Point3<f64>, truth: &Point3<f64>) -> (f64, f64) {
    let d = est - truth;
    (d.x.hypot(d.y), d.z.abs())
}

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * crate::simulation::render::unit(rng)
}

/// Runs the cage experiment; `progress(done, total)` after each sample.
pub fn cage(
    config: &CageConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<CageResult, SimulationError> {
    if config.samples == 0 || config.samples > 100_000 {
        return Err(Error::invalid("samples", "1..=100000").into());
    }
    let sim = Simulator::for_kit(
        Rig::triops(),
        &ArtugaParams::default(),
        &config.budget.clone().seeded(config.seed),
    )?;
    let mut rng = crate::simulation::render::seeded(config.seed, 0xCA6E);
    let side = (config.samples as f64).sqrt().ceil() as usize;
    let mut observations = Vec::with_capacity(config.samples);
    for i in 0..config.samples {
        // A floor grid, visited in order, each position jittered by up to half a grid step.
        let (gx, gy) = (i % side, (i / side) % side);
        let step = |h: f64| 2.0 * h / side as f64;
        let (hx, hy) = config.half_extent_m;
        let x = -hx + step(hx) * (gx as f64 + uniform(&mut rng, 0.0, 1.0));
        let y = -hy + step(hy) * (gy as f64 + uniform(&mut rng, 0.0, 1.0));
        let yaw = uniform(&mut rng, -std::f64::consts::PI, std::f64::consts::PI);
        let placement = Placement {
            x_m: x,
            y_m: y,
            yaw,
            altitude_m: config.altitude_m,
            lighting: Lighting::Day,
        };
        observations.push(sim.observe(&placement, config.seed.wrapping_mul(1_000_003) + i as u64)?);
        progress(i + 1, config.samples);
    }
    Ok(cage_result(&observations, &sim))
}

/// The cage tables from observations made by `sim`: errors against the reference (the truth
/// with the budget's reference error), as the paper measured against its grid.
pub fn cage_result(observations: &[Observation], sim: &Simulator) -> CageResult {
    let per_sensor = |k: usize| -> Vec<(f64, f64)> {
        observations
            .iter()
            .filter_map(|o| o.readings[k].map(|r| errors(&r.position_rig, &o.reference_rig)))
            .collect()
    };
    let mut rows: Vec<CageRow> = (0..3)
        .map(|k| CageRow::new(ROWS[k], per_sensor(k)))
        .collect();
    rows.push(CageRow::new(
        "lidar (paper's centroid of extremes)",
        observations
            .iter()
            .filter_map(|o| o.lidar_extremes_rig.map(|p| errors(&p, &o.reference_rig)))
            .collect(),
    ));
    let characterisation: [Characterisation; 3] = std::array::from_fn(|k| Characterisation {
        mean_xy: rows[k].xy.mean,
        sd_xy: rows[k].xy.sd,
        mean_z: rows[k].z.mean,
        sd_z: rows[k].z.sd,
    });
    let eq3 = Weights::Equation3(characterisation);
    let weights_eq3 = eq3.normalised(1.0).unwrap_or([(0.0, 0.0); 3]);
    for (name, weights) in [
        ("fusion (paper's weights)", Weights::paper()),
        ("fusion (eq. 3 weights of this run)", eq3),
    ] {
        let fused: Vec<(f64, f64)> = observations
            .iter()
            .filter_map(|o| {
                let estimates = std::array::from_fn(|k| SensorEstimate {
                    position: o.readings[k].map(|r| r.position_rig),
                    ref_from_sensor: Isometry3::identity(),
                    // The paper's fusion (λ_i = 1 for every sensor that detected).
                    confidence: 1.0,
                });
                fuse(&estimates, &weights)
                    .ok()
                    .flatten()
                    .map(|f| errors(&f.position, &o.reference_rig))
            })
            .collect();
        rows.push(CageRow::new(name, fused));
    }
    CageResult {
        budget: sim.budget().terms(),
        budget_magnitudes: Some(sim.budget().clone()),
        focal_error: [
            sim.estimated_rig().visual.fx / sim.rig().visual.fx - 1.0,
            sim.estimated_rig().thermal.fx / sim.rig().thermal.fx - 1.0,
        ],
        samples: observations.len(),
        detected: std::array::from_fn(|k| {
            observations
                .iter()
                .filter(|o| o.readings[k].is_some())
                .count()
        }),
        false_positives: observations.iter().map(|o| o.false_positives).sum(),
        rows,
        weights_eq3,
    }
}

/// The paper's Table 1 (m): max xOy, max z, mean xOy, mean z, sd xOy, sd z.
pub const PAPER_TABLE_1: [(&str, [f64; 6]); 4] = [
    ("visual", [0.0057, 0.0699, 0.0056, 0.0660, 0.0004, 0.0013]),
    ("thermal", [0.0108, 0.0648, 0.0099, 0.0605, 0.0007, 0.0017]),
    ("lidar", [0.0763, 0.0291, 0.0694, 0.0247, 0.0047, 0.0017]),
    ("fusion", [0.0064, 0.0156, 0.0060, 0.0128, 0.0003, 0.0011]),
];

/// The cage results as a markdown table beside the paper's Table 1.
pub fn cage_markdown(r: &CageResult, config: &CageConfig) -> String {
    let mm = |v: f64| format!("{:.1}", v * 1000.0);
    let mut s = format!(
        "# TriOPS cage characterisation in simulation (the ArTuga paper's Table 1)\n\n\
         {} marker positions on a {:.2} × {:.2} m floor grid, random yaw, rig at {} m facing down; \
         errors in the rig frame (xOy: horizontal Euclidean, z: absolute vertical) against the \
         reference, millimetres. Error budget: {}.\n\
         Found by visual / thermal / LiDAR: {} / {} / {} of {}; false positives: {}.\n\n\
         | sensor | max xOy | max z | mean xOy | mean z | sd xOy | sd z | samples |\n\
         |---|---|---|---|---|---|---|---|\n",
        r.samples,
        2.0 * config.half_extent_m.0,
        2.0 * config.half_extent_m.1,
        config.altitude_m,
        r.budget,
        r.detected[0],
        r.detected[1],
        r.detected[2],
        r.samples,
        r.false_positives,
    );
    for row in &r.rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            row.name,
            mm(row.xy.max),
            mm(row.z.max),
            mm(row.xy.mean),
            mm(row.z.mean),
            mm(row.xy.sd),
            mm(row.z.sd),
            row.xy.n
        ));
    }
    for (name, v) in PAPER_TABLE_1 {
        s.push_str(&format!(
            "| paper: {name} | {} | {} | {} | {} | {} | {} | > 400 |\n",
            mm(v[0]),
            mm(v[1]),
            mm(v[2]),
            mm(v[3]),
            mm(v[4]),
            mm(v[5])
        ));
    }
    s.push_str("\nEq. 3 weights from this run (xOy, z): ");
    for (k, w) in r.weights_eq3.iter().enumerate() {
        s.push_str(&format!("{} {:.4} / {:.4}; ", ROWS[k], w.0, w.1));
    }
    s.push_str(
        "paper: visual 0.6053 / 0.2518; thermal 0.3596 / 0.1702; lidar 0.0351 / 0.5780.\n\n",
    );
    s.push_str(&format!(
        "What the paper's figures would take (at {} m): its camera z errors (66.0 / 60.5 mm, sd \
         1.3 / 1.7 mm) are a bias of about 6 % of the range, which a focal length 6 % off would \
         give (this run's calibration: visual {:+.4} %, thermal {:+.4} %), or a marker side 14 mm \
         off, or a height datum 6 cm off for the cameras alone (the paper's LiDAR z is 24.7 mm \
         off the other way: its fusion's z error is lower than every sensor's because the \
         signs differ). Its LiDAR xOy error (69.4 mm, sd 4.7) is a bias too: its extrinsic or \
         its centroid 7 cm off; the same centroid of extremes here is a few mm off. A camera \
         xOy error of 5.6 mm with sd 0.4 mm is the size of the reference's datum term (σ {} \
         mm per axis).\n",
        config.altitude_m,
        100.0 * r.focal_error[0],
        100.0 * r.focal_error[1],
        config
            .budget
            .reference
            .map_or("0".into(), |x| format!("{}", 1000.0 * x.datum_sigma_m)),
    ));
    s
}

/// Settings of the altitude experiment.
#[derive(Debug, Clone)]
pub struct AltitudeConfig {
    /// Altitudes (m).
    pub altitudes_m: Vec<f64>,
    /// Samples per altitude.
    pub samples_per_altitude: usize,
    /// Largest horizontal offset of the marker from the nadir, as a fraction of the altitude
    /// (a UAV hovering roughly above its target).
    pub lateral_fraction: f64,
    /// Altitudes of the dark and sun-glare cases (§4.3.2).
    pub lighting_altitudes_m: Vec<f64>,
    /// Samples per lighting case and altitude.
    pub lighting_samples: usize,
    /// Seed.
    pub seed: u64,
    /// The error budget; default every term (a UAV in flight).
    pub budget: ErrorBudget,
}

impl Default for AltitudeConfig {
    fn default() -> AltitudeConfig {
        AltitudeConfig {
            altitudes_m: (1..=20).map(|k| 0.5 * k as f64).collect(),
            samples_per_altitude: 40,
            lateral_fraction: 0.15,
            lighting_altitudes_m: vec![1.0, 1.5, 2.5, 5.5],
            lighting_samples: 10,
            seed: 1,
            budget: ErrorBudget::default(),
        }
    }
}

/// Detection counts of one altitude (and lighting).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AltitudeRow {
    /// Rig altitude (m).
    pub altitude_m: f64,
    /// The lighting.
    pub lighting: Lighting,
    /// Samples.
    pub samples: usize,
    /// Per sensor, samples in which it found the marker.
    pub detected: [usize; 3],
    /// Per sensor, samples in which it also read the id.
    pub id_read: [usize; 3],
    /// Samples in which any sensor found it (TriOPS as a whole).
    pub any: usize,
    /// Samples in which any sensor read the id.
    pub any_id: usize,
    /// False positives.
    pub false_positives: usize,
}

/// The altitude run's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AltitudeResult {
    /// Daylight, one row per altitude.
    pub rows: Vec<AltitudeRow>,
    /// Dark and sun-glare cases.
    pub lighting: Vec<AltitudeRow>,
    /// The error-budget terms that were on ([`ErrorBudget::terms`]).
    pub budget: String,
    /// The budget's magnitudes, every term (`null` where off); `None` where the rows come
    /// from elsewhere (the envelope's plot).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget_magnitudes: Option<ErrorBudget>,
}

/// Runs the altitude experiment; `progress(done, total)` after each sample.
pub fn altitude(
    config: &AltitudeConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<AltitudeResult, SimulationError> {
    if config.samples_per_altitude == 0 || config.samples_per_altitude > 100_000 {
        return Err(Error::invalid("samples", "1..=100000 per altitude").into());
    }
    if config.altitudes_m.is_empty()
        || config
            .altitudes_m
            .iter()
            .chain(&config.lighting_altitudes_m)
            .any(|a| !(a.is_finite() && (0.1..=100.0).contains(a)))
    {
        return Err(Error::invalid("altitudes", "at least one, each 0.1..=100 m").into());
    }
    let sim = Simulator::for_kit(
        Rig::triops(),
        &ArtugaParams::default(),
        &config.budget.clone().seeded(config.seed),
    )?;
    let mut rng = crate::simulation::render::seeded(config.seed, 0xA171);
    let mut cases: Vec<(f64, Lighting, usize)> = config
        .altitudes_m
        .iter()
        .map(|&a| (a, Lighting::Day, config.samples_per_altitude))
        .collect();
    for lighting in [Lighting::Dark, Lighting::SunGlare] {
        for &a in &config.lighting_altitudes_m {
            cases.push((a, lighting, config.lighting_samples));
        }
    }
    let total: usize = cases.iter().map(|c| c.2).sum();
    let mut done = 0;
    let mut rows = Vec::new();
    for (altitude_m, lighting, samples) in cases {
        let mut row = AltitudeRow {
            altitude_m,
            lighting,
            samples,
            detected: [0; 3],
            id_read: [0; 3],
            any: 0,
            any_id: 0,
            false_positives: 0,
        };
        for _ in 0..samples {
            let reach = config.lateral_fraction * altitude_m;
            let placement = Placement {
                x_m: uniform(&mut rng, -reach, reach),
                y_m: uniform(&mut rng, -reach, reach),
                yaw: uniform(&mut rng, -std::f64::consts::PI, std::f64::consts::PI),
                altitude_m,
                lighting,
            };
            let o = sim.observe(&placement, config.seed.wrapping_mul(7_919) + done as u64)?;
            for k in 0..3 {
                if let Some(r) = o.readings[k] {
                    row.detected[k] += 1;
                    row.id_read[k] += usize::from(r.id.is_some());
                }
            }
            row.any += usize::from(o.readings.iter().any(|r| r.is_some()));
            row.any_id += usize::from(o.readings.iter().flatten().any(|r| r.id.is_some()));
            row.false_positives += o.false_positives;
            done += 1;
            progress(done, total);
        }
        rows.push(row);
    }
    let (day, other): (Vec<_>, Vec<_>) =
        rows.into_iter().partition(|r| r.lighting == Lighting::Day);
    Ok(AltitudeResult {
        rows: day,
        lighting: other,
        budget: sim.budget().terms(),
        budget_magnitudes: Some(sim.budget().clone()),
    })
}

fn rate(n: usize, of: usize) -> String {
    if of == 0 {
        "–".into()
    } else {
        format!("{:.1}", 100.0 * n as f64 / of as f64)
    }
}

/// The altitude results as markdown tables (detection and id rates, %), with the paper's
/// Fig. 14 figures beside them.
pub fn altitude_markdown(r: &AltitudeResult) -> String {
    let samples: usize = r.rows.iter().map(|x| x.samples).sum();
    let mut s = format!(
        "# TriOPS detection rate versus altitude in simulation (the ArTuga paper's Fig. 14)\n\n\
         22 cm ArTuga, {samples} daylight samples; rates in % (detected / id read). Error \
         budget: {}.\n\n\
         | altitude (m) | visual | thermal | LiDAR | TriOPS | false positives |\n\
         |---|---|---|---|---|---|\n",
        r.budget
    );
    let cell = |row: &AltitudeRow, k: usize| {
        format!(
            "{} / {}",
            rate(row.detected[k], row.samples),
            rate(row.id_read[k], row.samples)
        )
    };
    for row in &r.rows {
        s.push_str(&format!(
            "| {:.1} | {} | {} | {} | {} / {} | {} |\n",
            row.altitude_m,
            cell(row, 0),
            cell(row, 1),
            cell(row, 2),
            rate(row.any, row.samples),
            rate(row.any_id, row.samples),
            row.false_positives
        ));
    }
    s.push_str(
        "\nPaper (Fig. 14, real flights, > 800 samples): TriOPS over 99.5 % up to 8 m and over \
         94 % from 8 to 10 m; cameras drop at close range (the marker exceeds their field of \
         view); the thermal camera drops above 6 m (heat diffusion); the LiDAR detects at 5.5 m \
         but cannot read the id; no false positives.\n\n\
         ## Lighting (§4.3.2)\n\n\
         | lighting | altitude (m) | visual | thermal | LiDAR | TriOPS |\n|---|---|---|---|---|---|\n",
    );
    for row in &r.lighting {
        let name = match row.lighting {
            Lighting::Dark => "dark",
            Lighting::SunGlare => "sun glare",
            Lighting::Day => "day",
        };
        s.push_str(&format!(
            "| {name} | {:.1} | {} | {} | {} | {} / {} |\n",
            row.altitude_m,
            cell(row, 0),
            cell(row, 1),
            cell(row, 2),
            rate(row.any, row.samples),
            rate(row.any_id, row.samples)
        ));
    }
    s.push_str(
        "\nPaper: in the dark locker and under intense sun reflection the visual camera fails; \
         the thermal camera and the LiDAR still detect and identify the marker.\n",
    );
    s
}

/// A line chart of the detection rate versus altitude: visual, thermal, LiDAR and TriOPS, told
/// apart by line width and by a symbol at every point (filled circle, square, triangle, open
/// circle), drawn in the legend beside their names (solid: detected; dashed: id read).
pub fn altitude_plot(r: &AltitudeResult) -> Drawing {
    let (left, bottom, width, height) = (20.0, 16.0, 150.0, 80.0);
    let mut d = Drawing::new(
        left + width + 40.0,
        bottom + height + 12.0,
        "TriOPS detection rate versus altitude",
    );
    d.description = "Detection rate (%) versus altitude (m) per sensor and for TriOPS; solid lines detected, dashed lines id read.".into();
    let max_alt = r.rows.iter().map(|x| x.altitude_m).fold(1.0, f64::max);
    let x_of = |a: f64| left + width * a / max_alt;
    let y_of = |f: f64| bottom + height * f;
    let mut lines = Vec::new();
    let mut text = Vec::new();
    let mut symbols = Vec::new();
    for k in 0..=4 {
        let y = y_of(k as f64 / 4.0);
        lines.push(Item::Line {
            points: vec![Point::new(left, y), Point::new(left + width, y)],
            closed: false,
            width_mm: 0.1,
            dash_mm: Some(1.0),
        });
        text.push(Item::Text {
            at: Point::new(4.0, y - 1.0),
            size_mm: 2.5,
            text: format!("{} %", 25 * k),
        });
    }
    for a in (0..=(max_alt.ceil() as usize)).step_by(2) {
        text.push(Item::Text {
            at: Point::new(x_of(a as f64) - 2.0, bottom - 6.0),
            size_mm: 2.5,
            text: format!("{a} m"),
        });
    }
    // (name, sensor index or None for TriOPS as a whole, line width mm); series i's symbol is
    // `symbol(i, …)`.
    let series = [
        ("visual", Some(0usize), 0.25),
        ("thermal", Some(1), 0.4),
        ("LiDAR", Some(2), 0.55),
        ("TriOPS", None, 0.9),
    ];
    let counts = |row: &AltitudeRow, k: Option<usize>| match k {
        Some(k) => (row.detected[k], row.id_read[k]),
        None => (row.any, row.any_id),
    };
    for (i, (name, k, w)) in series.iter().enumerate() {
        for (dash, pick) in [(None, 0usize), (Some(1.5), 1usize)] {
            let points: Vec<Point> = r
                .rows
                .iter()
                .map(|row| {
                    let (det, id) = counts(row, *k);
                    let n = if pick == 0 { det } else { id };
                    Point::new(
                        x_of(row.altitude_m),
                        y_of(n as f64 / row.samples.max(1) as f64),
                    )
                })
                .collect();
            symbols.extend(points.iter().flat_map(|p| symbol(i, *p)));
            if points.len() > 1 {
                lines.push(Item::Line {
                    points,
                    closed: false,
                    width_mm: *w,
                    dash_mm: dash,
                });
            }
        }
        let y = bottom + height - 8.0 * i as f64;
        lines.push(Item::Line {
            points: vec![
                Point::new(left + width + 3.0, y + 1.0),
                Point::new(left + width + 11.0, y + 1.0),
            ],
            closed: false,
            width_mm: *w,
            dash_mm: None,
        });
        symbols.extend(symbol(i, Point::new(left + width + 7.0, y + 1.0)));
        text.push(Item::Text {
            at: Point::new(left + width + 13.0, y),
            size_mm: 3.0,
            text: name.to_string(),
        });
    }
    text.push(Item::Text {
        at: Point::new(left, bottom + height + 6.0),
        size_mm: 3.0,
        text: "detection rate vs altitude: solid detected, dashed id read".into(),
    });
    d.layer("plot", Role::Label).items = lines;
    d.layer("symbols", Role::Label).items = symbols;
    d.layer("text", Role::Label).items = text;
    d
}

/// Series `i`'s symbol centred at `at`: a filled circle, a filled square, a filled triangle,
/// an open circle.
fn symbol(i: usize, at: Point) -> Vec<Item> {
    use crate::model::geometry::Region;
    use crate::output::drawing::Tone;
    let r = 0.9;
    let circle = |radius_mm, fill| Item::Circle {
        centre: at,
        radius_mm,
        fill,
    };
    match i % 4 {
        0 => vec![circle(r, Tone::Black)],
        1 => vec![Item::Region {
            region: Region::rectangle(at.x - r, at.y - r, 2.0 * r, 2.0 * r),
            fill: Tone::Black,
        }],
        2 => vec![Item::Region {
            region: Region {
                outer: vec![
                    Point::new(at.x - 1.2 * r, at.y - r),
                    Point::new(at.x + 1.2 * r, at.y - r),
                    Point::new(at.x, at.y + 1.2 * r),
                ],
                holes: Vec::new(),
            },
            fill: Tone::Black,
        }],
        _ => vec![circle(1.2 * r, Tone::Black), circle(0.7 * r, Tone::White)],
    }
}

/// `name` broken at spaces into lines of at most `max` characters (a longer word is a line).
fn wrap(name: &str, max: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in name.split_whitespace() {
        match lines.last_mut() {
            Some(line) if line.len() + 1 + word.len() <= max => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// A box plot of the cage errors per row (log scale 0.01 mm … 100 mm), xOy left (grey), z
/// right (white), with a drawn legend and every row's whole name.
pub fn cage_plot(r: &CageResult) -> Drawing {
    use crate::model::geometry::Region;
    use crate::output::drawing::Tone;
    let (left, bottom, height, slot) = (24.0, 14.0, 80.0, 22.0);
    let w = left + r.rows.len() as f64 * slot + 8.0;
    let w = w.max(150.0);
    let mut d = Drawing::new(w, bottom + height + 14.0, "TriOPS cage errors");
    d.description = "Box plots of the xOy (left) and z (right) errors per sensor and fusion, log scale; whiskers min-max.".into();
    let y_of = |e: f64| bottom + height * ((e.max(1e-5).log10() + 5.0) / 4.0).clamp(0.0, 1.0);
    let mut lines = Vec::new();
    let mut text = Vec::new();
    for (decade, label) in [
        (1e-5, "0.01 mm"),
        (1e-4, "0.1 mm"),
        (1e-3, "1 mm"),
        (1e-2, "10 mm"),
        (1e-1, "100 mm"),
    ] {
        let y = y_of(decade);
        lines.push(Item::Line {
            points: vec![Point::new(left - 2.0, y), Point::new(w - 4.0, y)],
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
    let mut shading = Vec::new();
    for (k, row) in r.rows.iter().enumerate() {
        let x0 = left + k as f64 * slot;
        for (n, line) in wrap(&row.name, 18).into_iter().take(4).enumerate() {
            text.push(Item::Text {
                at: Point::new(x0, bottom - 4.0 - 2.6 * n as f64),
                size_mm: 2.0,
                text: line,
            });
        }
        let mut xy = row.errors_xy_m.clone();
        xy.sort_by(f64::total_cmp);
        if let (Some(_), Some(_)) = (xy.first(), xy.last()) {
            let q = |p: f64| y_of(xy[((xy.len() - 1) as f64 * p).round() as usize]);
            let (q1, q3) = (q(0.25), q(0.75));
            shading.push(Item::Region {
                region: Region::rectangle(x0 + 2.0, q1, 6.0, (q3 - q1).max(0.0)),
                fill: Tone::Grey(200),
            });
        }
        for (offset, errors) in [(2.0, &row.errors_xy_m), (10.0, &row.errors_z_m)] {
            lines.extend(super::box_lines(
                errors,
                x0 + offset,
                6.0,
                (0.0, 1.0),
                &y_of,
            ));
        }
    }
    // The legend, drawn in the top margin.
    let y = bottom + height + 6.0;
    shading.push(Item::Region {
        region: Region::rectangle(left, y, 3.0, 3.0),
        fill: Tone::Grey(200),
    });
    lines.push(Item::Line {
        points: vec![
            Point::new(left, y),
            Point::new(left + 3.0, y),
            Point::new(left + 3.0, y + 3.0),
            Point::new(left, y + 3.0),
        ],
        closed: true,
        width_mm: 0.25,
        dash_mm: None,
    });
    lines.push(Item::Line {
        points: vec![
            Point::new(left + 24.0, y),
            Point::new(left + 27.0, y),
            Point::new(left + 27.0, y + 3.0),
            Point::new(left + 24.0, y + 3.0),
        ],
        closed: true,
        width_mm: 0.25,
        dash_mm: None,
    });
    for (x, label) in [
        (left + 4.5, "xOy error"),
        (left + 28.5, "z error"),
        (
            left + 46.0,
            "box: quartiles, bar: median, whiskers: min-max",
        ),
    ] {
        text.push(Item::Text {
            at: Point::new(x, y + 0.4),
            size_mm: 2.5,
            text: label.into(),
        });
    }
    d.layer("shading", Role::Label).items = shading;
    d.layer("plot", Role::Label).items = lines;
    d.layer("text", Role::Label).items = text;
    d
}

/// The visual scene of `lighting` for a target at `camera_from_target` (daylight, darkness or
/// sun glare over the target, as [`Simulator::render`] draws them), for simulations of designs
/// other than the kit (the envelope's printed marker).
pub fn lighting_scene(
    lighting: Lighting,
    camera: &Camera,
    camera_from_target: &Isometry3<f64>,
) -> VisualScene {
    visual_scene(lighting, camera, camera_from_target)
}

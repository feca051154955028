//! The design envelope of a calibration board: per altitude and lighting, per camera (visual;
//! thermal for a heated board), the rate at which the board's detector returns enough points
//! for a pose, the fraction of its points found, and the board's position error from that pose.
//!
//! **Method.** The board lies on the ground face up under the rig, placed as the kit's samples
//! are ([`super::placement`]: within ±15 % of the altitude of the nadir, at a random yaw), its
//! face [`super::PRINTED_FACE_HEIGHT_M`] above the ground. The visual camera sees the print under
//! the lighting's scene ([`lighting_scene`]); the thermal camera, placed by the rig's
//! extrinsics, sees the heated board as built (the circle board's black aluminium discs in
//! cork, a grid board's kit, white-hot) in the renderer's steady state, the same under every
//! lighting. Each image goes through the detector `artuga detect-board` and `calibrate` use
//! ([`board_points`]); a sample *detects* when the points found give a pose
//! ([`view_pose`]: the whole circle grid, or at least the calibration's minimum of a grid
//! board's points), on the camera as calibrated when the budget's intrinsics term is on
//! ([`estimate_intrinsics`]). The error is that of the board's centre in the camera's frame
//! (z along the optical axis, about vertical): xOy the lateral Euclidean distance, z the
//! absolute difference along the axis.
//!
//! **Not simulated.** A flat board gives the LiDAR nothing to tell apart (no retroreflective
//! tape, no relief above the plate), so `lidar` is refused and listed in the result's
//! `not_simulated`; so is the thermal camera for a grid board made without its heated kit. Of
//! the budget the intrinsics term applies, and the thermal term to the thermal camera (its
//! measured point spread and NETD); the board is still and its truth exact, so the motion,
//! extrinsics and reference terms do not; the result's notes say so.

use super::{
    Envelope, EnvelopeConfig, EnvelopeRow, Job, PRINTED_FACE_HEIGHT_M, curve_jobs, par_samples,
    placement, pool, posed_row,
};
use crate::designs::board::make::BoardParams;
use crate::designs::board::{Board, BoardTarget, CircleBoard};
use crate::error::Error;
use crate::estimation::board_detect::BoardDetectorConfig;
use crate::estimation::calibrate::board_points;
use crate::estimation::calibrate::extrinsic::view_pose;
use crate::model::camera::{Camera, CameraFromTarget};
use crate::model::target::Target;
use crate::simulation::SimulationError;
use crate::simulation::budget::estimate_intrinsics;
use crate::simulation::experiment::triops::{AltitudeConfig, Lighting, Rig, lighting_scene};
use crate::simulation::render::{KitTarget, Renderer, ThermalImage, ThermalScene};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::sync::atomic::AtomicUsize;

/// Why a flat board's LiDAR envelope is not simulated.
pub const NO_LIDAR: &str = "a flat printed board has no retroreflective tape and no relief for the LiDAR to tell it from the ground";

/// A board to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardDesign {
    /// The pattern and its geometry.
    pub board: Board,
    /// The heated kit the thermal camera sees, if the board was made with one.
    pub heating: Heating,
}

/// What a thermal camera sees of a board.
#[derive(Debug, Clone, PartialEq)]
pub enum Heating {
    /// Printed only: no thermal contrast.
    None,
    /// The circle board's kit (black aluminium discs in cork on a heated bed).
    CircleKit,
    /// A grid board's kit of these parameters.
    GridKit(Box<BoardParams>),
}

impl BoardDesign {
    /// The circle board, heated (its kit is part of `make board`).
    pub fn circles(board: CircleBoard) -> BoardDesign {
        BoardDesign {
            board: Board::Circles(board),
            heating: Heating::CircleKit,
        }
    }

    /// The board of `make board` parameters: the circle board with its kit, or a grid board,
    /// heated when `heated` (its kit was made).
    pub fn of_params(params: &BoardParams, heated: bool) -> Result<BoardDesign, Error> {
        let board = match params.pattern.as_str() {
            "checkerboard" => Board::Checker(params.checkerboard()?),
            "aprilgrid" => Board::AprilGrid(params.aprilgrid()?),
            "charuco" => Board::Charuco(params.charuco()?),
            _ => return Ok(BoardDesign::circles(params.board()?)),
        };
        Ok(BoardDesign {
            board,
            heating: if heated {
                Heating::GridKit(Box::new(params.clone()))
            } else {
                Heating::None
            },
        })
    }

    /// Whether the thermal camera sees it.
    pub fn heated(&self) -> bool {
        self.heating != Heating::None
    }

    /// The pattern's name as the envelope writes it.
    pub fn name(&self) -> &'static str {
        match self.board {
            Board::Circles(_) => "asymmetric circle board",
            Board::Checker(_) => "checkerboard",
            Board::AprilGrid(_) => "aprilgrid",
            Board::Charuco(_) => "charuco board",
        }
    }

    /// Its geometry in words: points, spacing and extent.
    pub fn geometry(&self) -> String {
        let (cols, rows) = self.board.pattern_size();
        let (w, h) = match &self.board {
            Board::Circles(b) => b.extent_mm(),
            Board::Checker(b) => b.extent_mm(),
            Board::AprilGrid(b) => b.extent_mm(),
            Board::Charuco(b) => b.extent_mm(),
        };
        format!(
            "{cols}x{rows} points, spacing {} mm, {w} x {h} mm{}",
            self.board.spacing_mm(),
            if self.heated() { ", heated" } else { "" }
        )
    }
}

/// Refuses the sensors a board is not simulated for, naming them and what is allowed.
pub fn check_sensors(design: &BoardDesign, sensors: [bool; 3]) -> Result<(), Error> {
    if sensors[2] {
        return Err(Error::invalid(
            "sensors",
            format!("'lidar' for a board: {NO_LIDAR}; allowed: visual, thermal"),
        ));
    }
    if sensors[1] && !design.heated() {
        return Err(Error::invalid(
            "sensors",
            "'thermal' for a grid board made without its heated kit (no thermal contrast); allowed: visual (or make its kit: make board --format dxf,stl)",
        ));
    }
    Ok(())
}

/// One camera of the board's simulation.
struct BoardCamera {
    renderer: Renderer,
    /// The camera as calibrated (the tracker's model).
    calibrated: Camera,
    /// M_{rig,camera}.
    rig_from_camera: Isometry3<f64>,
    target: Box<dyn Target + Send + Sync>,
    thermal: Option<ThermalScene>,
}

/// What one camera made of one sample: points found, and the (xOy, z) error when it gave a
/// pose.
type Reading = (usize, Option<(f64, f64)>);

impl BoardCamera {
    fn observe(
        &self,
        board: &Board,
        world_from_target: &Isometry3<f64>,
        altitude_m: f64,
        lighting: Lighting,
        seed: u64,
    ) -> Result<Reading, SimulationError> {
        let world_from_camera = Rig::world_from_rig(altitude_m) * self.rig_from_camera;
        let camera_from_target = world_from_camera.inverse() * world_from_target;
        let pose = CameraFromTarget(camera_from_target);
        let gray = match &self.thermal {
            Some(scene) => match self
                .renderer
                .thermal(self.target.as_ref(), &pose, scene, seed ^ 0x7E57)
                .map_err(SimulationError::render("scene"))?
                .0
            {
                ThermalImage::Display(g) => g,
                _ => {
                    return Err(Error::invalid(
                        "scene",
                        "an 8-bit thermal display image is needed",
                    )
                    .into());
                }
            },
            None => {
                let camera = self.renderer.camera();
                let scene = lighting_scene(lighting, camera, &camera_from_target);
                self.renderer
                    .visual(self.target.as_ref(), &pose, &scene, seed)
                    .map_err(SimulationError::render("scene"))?
                    .0
            }
        };
        let Some(points) = board_points(board, &gray, &BoardDetectorConfig::default()) else {
            return Ok((0, None));
        };
        let found = points
            .iter()
            .filter(|p| p.x.is_finite() && p.y.is_finite())
            .count();
        let error = view_pose(&self.calibrated, board, &points).map(|(estimate, _)| {
            let centre = estimate.0 * board.board_from_target() * Point3::origin();
            let truth = camera_from_target * Point3::origin();
            let d = centre - truth;
            (d.x.hypot(d.y), d.z.abs())
        });
        Ok((found, error))
    }
}

/// The cameras of the chosen sensors (visual, then thermal).
fn cameras(
    design: &BoardDesign,
    config: &EnvelopeConfig,
) -> Result<Vec<(&'static str, BoardCamera)>, SimulationError> {
    let budget = &config.budget;
    budget.validate()?;
    let printed: Box<dyn Target + Send + Sync> = match &design.board {
        Board::Circles(b) => Box::new(BoardTarget {
            board: b.clone(),
            as_built: false,
        }),
        Board::Checker(b) => {
            Box::new(crate::designs::board::checker::CheckerTarget { board: b.clone() })
        }
        Board::AprilGrid(b) => Box::new(crate::designs::board::aprilgrid::AprilGridTarget::new(
            b.clone(),
        )),
        Board::Charuco(b) => Box::new(crate::designs::board::charuco::CharucoTarget::new(
            b.clone(),
        )),
    };
    let calibrated = |camera: &Camera, thermal: bool| match &budget.intrinsics {
        Some(term) => estimate_intrinsics(camera, thermal, term, budget.seed),
        None => Ok(*camera),
    };
    let camera = |camera: &Camera,
                  rig_from_camera: Isometry3<f64>,
                  target: Box<dyn Target + Send + Sync>,
                  thermal: Option<ThermalScene>|
     -> Result<BoardCamera, SimulationError> {
        Ok(BoardCamera {
            renderer: Renderer::new(*camera).map_err(SimulationError::render("camera"))?,
            calibrated: calibrated(camera, thermal.is_some())?,
            rig_from_camera,
            target,
            thermal,
        })
    };
    let mut out = Vec::new();
    if config.sensors[0] {
        let visual = camera(&config.rig.visual, Isometry3::identity(), printed, None)?;
        out.push(("visual", visual));
    }
    if config.sensors[1] {
        let (target, scene): (Box<dyn Target + Send + Sync>, ThermalScene) = match &design.heating {
            Heating::GridKit(params) => {
                let kit = params.grid_kit()?;
                let scene = ThermalScene::for_stack(&kit.stack, kit.stack.ambient_c);
                (Box::new(KitTarget::new(&kit)), scene)
            }
            _ => match &design.board {
                Board::Circles(b) => (
                    Box::new(BoardTarget {
                        board: b.clone(),
                        as_built: true,
                    }),
                    ThermalScene::default(),
                ),
                _ => {
                    return Err(Error::invalid(
                        "sensors",
                        "'thermal' for an unheated board; allowed: visual",
                    )
                    .into());
                }
            },
        };
        let mut scene = scene;
        if let Some(optics) = &budget.thermal {
            optics.apply(&mut scene);
        }
        let rig = &config.rig;
        let thermal = camera(&rig.thermal, rig.rig_from_thermal, target, Some(scene))?;
        out.push(("thermal", thermal));
    }
    Ok(out)
}

/// The board's envelope (see the module docs); `progress(done, total)` after each sample.
pub fn envelope(
    config: &EnvelopeConfig,
    design: &BoardDesign,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Envelope, SimulationError> {
    let cameras = cameras(design, config)?;
    let pool = pool(config.threads)?;
    let lightings = config.lightings_once();
    let jobs = curve_jobs(config, &lightings);
    let total = jobs.len();
    let lateral = AltitudeConfig::default().lateral_fraction;
    let observe = |&(_, _, altitude_m, lighting, _): &Job, seed: u64| {
        let p = placement(seed, altitude_m, lighting, lateral);
        let world_from_target = Isometry3::from_parts(
            Translation3::new(p.x_m, p.y_m, PRINTED_FACE_HEIGHT_M),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw),
        );
        cameras
            .iter()
            .map(|(_, c)| {
                c.observe(
                    &design.board,
                    &world_from_target,
                    altitude_m,
                    lighting,
                    seed,
                )
            })
            .collect::<Result<Vec<Reading>, _>>()
    };
    let done = AtomicUsize::new(0);
    let samples = par_samples(&pool, config.seed, &jobs, &observe, &done, total, progress)?;
    progress(total, total);
    let points = design.board.object_points_m().len().max(1);
    let curves = super::curves(&samples, config, &lightings, |altitude_m, chunk| {
        let n = chunk.len();
        let sensors = cameras
            .iter()
            .enumerate()
            .map(|(k, (name, _))| {
                let found: usize = chunk.iter().map(|s| s[k].0).sum();
                super::SensorRow {
                    points_found: Some(found as f64 / (points * n.max(1)) as f64),
                    ..posed_row(name, chunk, |s| s[k].1)
                }
            })
            .collect();
        Ok::<_, SimulationError>(EnvelopeRow {
            altitude_m,
            samples: n,
            sensors,
            false_positives: 0,
        })
    })?;
    let mut not_simulated = vec![("lidar".to_string(), NO_LIDAR.to_string())];
    if !design.heated() {
        not_simulated.push((
            "thermal".into(),
            "made without its heated kit, the board has no thermal contrast".into(),
        ));
    }
    let notes = vec![
        "detection: the board's detector (detect-board, calibrate) returned enough points for a pose (the whole circle grid; a grid board's calibration minimum); points found: the mean fraction of the board's points per sample, 0 where it was not found; id rate: the same as detection (a board's points are identified by its pattern)".to_string(),
        "errors of the board's centre in the camera's frame from PnP on the points found (on the camera as calibrated when the budget's intrinsics term is on): xOy lateral Euclidean, z along the optical axis; median and 95th percentile over the samples with a pose".to_string(),
        format!(
            "reach: the largest altitude with >= 99 % detection; with {} samples per altitude that means no miss at all{}",
            config.samples,
            if config.samples < 100 { "" } else { " but 1 in 100" }
        ),
        "lighting changes the visual camera's scene only; the thermal camera sees the heated board in the renderer's steady state under each".to_string(),
        "of the error budget the intrinsics term applies to a board, and the thermal term (point spread, NETD) to its thermal camera; the board is still and its truth exact, so motion, extrinsics, reference and outdoors are not simulated here".to_string(),
    ];
    Ok(Envelope {
        design: design.name().into(),
        geometry: Some(design.geometry()),
        axis: None,
        dictionary: None,
        id: None,
        size_mm: None,
        sensors: cameras.iter().map(|(n, _)| n.to_string()).collect(),
        not_simulated,
        samples: config.samples,
        seed: config.seed,
        lateral_fraction: Some(lateral),
        budget: config.budget.clone(),
        budget_name: config.budget.terms(),
        notes,
        lightings: curves,
        recommendation: None,
    })
}

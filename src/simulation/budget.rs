//! The error budget of a simulated rig: the errors a real system has and an exact simulation
//! does not. Each term is switchable (`None` turns it off) and carries its magnitude with its
//! source; [`ErrorBudget::default`] has every term on, [`ErrorBudget::none`] none (the exact
//! simulation: true intrinsics and extrinsics, a perfect reference, a still rig).
//!
//! The terms, and where their magnitudes come from ([checked] = a data sheet or standard,
//! [est.] = an estimate, stated with its reasoning):
//! - [`Intrinsics`]: the cameras' intrinsics are *estimated*, by this crate's own
//!   [`calibrate`](crate::estimation::calibrate::calibrate) from rendered views of the circle
//!   board (the printed board for the visual camera, the heated one for the thermal camera),
//!   so the calibration error is the one a user of `artuga calibrate` gets from that many views.
//!   The paper does not say how many views it took; 15 is the default (OpenCV's tutorials ask
//!   for 10–20).
//! - [`Extrinsics`]: the rig's extrinsics are estimated as `artuga calibrate-extrinsic` does,
//!   from the marker seen by every sensor (through the estimated intrinsics) at a number of
//!   positions (the paper: "the ArTuga itself").
//! - [`Reference`]: what the experiment compares against is a measurement too: the cage's
//!   floor grid read by eye (σ 1 mm per reading [est.]: half a millimetre grid's line pitch
//!   and the marker's centre found by its edges) and the rig's height by a tape measure (one
//!   bias per run, σ 2 mm [est.]: an EU class II tape allows ±0.5 mm at 1 m [checked],
//!   the rest is the datum — where on the rig and the plate the tape sits), and where the
//!   grid's origin lies against the rig's axis (one bias per run, σ 3 mm per axis [est.]: a
//!   plumb line dropped 1 m from the rig onto the grid by hand).
//!   The array experiment has its own reference, from the array paper (§4.1), applied by the
//!   same term ([`ArrayReference`]): each camera position "measured externally with an
//!   accuracy of roughly 10 mm" [checked: the paper], read here as 10 mm RMS in 3D (σ 5.8 mm
//!   per axis, one draw per position), and the array's azimuth, which the paper varied "by
//!   rotating the array", set by hand to its 10° marks (σ 0.5° per setting [est.: a mark read
//!   by eye at the array's 0.35 m rim is ±3 mm]).
//! - [`Motion`]: the UAV moves. Exposure blur for the visual camera (the DFM 37UX273 is a
//!   global shutter [checked], so no rolling shutter; exposure 4 ms [est.]: daylight at f/2.8
//!   and the 5 Hz rate), its frame stamped at the exposure's start [est.: a hardware-triggered
//!   USB3 Vision camera stamps the trigger], so the image shows the rig half an exposure
//!   later than its stamp says, the microbolometer's smear (a Boson's thermal time constant is of the
//!   order of 10 ms [est.]; its image is the scene seen through an e^(−t/τ) memory), attitude
//!   jitter between the autopilot's attitude and each sensor's true pointing (σ 0.1° per axis
//!   [est.]: a vibration-damped mount and a consumer IMU's attitude error), the rate of
//!   that jitter during an exposure (σ 3°/s [est.]), and each sensor's capture time against the
//!   visual camera's that the fusion does not know (the thermal frame's stamp taken on receipt,
//!   up to 50 ms late [est.: a USB frame's transfer and the driver's queue]; the LiDAR's nadir
//!   column up to one 10 Hz sweep after the sweep's timestamp [checked: Ouster stamps a sweep
//!   at its start]) at the UAV's speed (0.5 m/s [est.]: a landing approach at hover).
//! - [`ThermalOptics`]: the thermal camera's point-spread and its NETD. The point-spread is
//!   σ 1.0 px [measured]: the 25th percentile of the edge widths in real LWIR frames, the
//!   heated checkerboard of `realdata/vimslab_thermal_checkerboard` (`benches/thermal_edges.py`:
//!   an error function fitted across each of 329 edges of 6 frames and mapped back through the
//!   same fit on synthetic boards of known blur; σ 1.05 px at the 25th percentile, 1.0–1.19 per
//!   frame, 1.72 px at the median). The sharpest quarter is taken because that board's own heat
//!   spread and uneven heating widen the rest. It is a real camera's lens, focus and processing,
//!   twice the floor of an ideal f/1.0 lens on the Boson's 12 µm pixels [checked: pixel pitch]:
//!   diffraction σ ≈ 0.42 λ N = 0.35 px at 10 µm, with the pixel's aperture σ 0.29 px, 0.45 px
//!   in all. The NETD is 0.04 K: the Boson 640's "< 40 mK" [checked].
//! - [`Outdoors`]: the thermal scene outdoors, in flight (the altitude experiment and the
//!   envelope; the cage is a lab's, in still air and out of the sun), through the heat model's
//!   [`Conditions`] ([`crate::model::heat::predict_in`]): wind of 2 m/s over the kit [est.: a
//!   light breeze, Beaufort 2, and the rotors' downwash near the pad], which raises the
//!   convection from 12 to 19.6 W/m²·K (McAdams' wind term) and cools the cork more than the
//!   aluminium; sunlight of 300 W/m² by day [est.: an overcast sky's global irradiance] and
//!   900 W/m² in the sun-glare scene [est.: a clear sky near noon, 1000 W/m² at most], absorbed
//!   by the black paint (0.95) far more than by the white tape (0.25), so the cork warms from
//!   37.8 °C to 70.3 °C in the sun-glare scene and the contrast falls from 49 K to 18 K, with
//!   the ground around the kit sunlit at air + 0.02 K per W/m²; and a bed heated 900 s before
//!   the flight [est.: switched on before take-off], by which the cork has come within
//!   e^(−900/τ) ≈ 10⁻⁵ of its steady state (τ = 80 s for 6 mm). Lateral conduction through the
//!   cork is the thermal scene's own heat spread (σ 0.4 of the cork's thickness on the plate),
//!   on with or without the budget.
//! - [`LidarBeam`]: the LiDAR's beam and receiver, per sensor model
//!   ([`BeamOptics`](crate::model::lidar::BeamOptics), sources in
//!   [`lidar_sensors`](crate::model::lidar_sensors): the OS1's 3.1 mrad divergence [est.],
//!   Velodyne's 3.0 × 1.5 mrad [checked: VLS-128 manual]): each return is the mix of its
//!   footprint (16 rays per beam), so the tape's bright region widens at its edges by the part
//!   of a footprint that still carries enough film (mixed range and intensity); saturated film
//!   blooms (10 % of its unclipped signal into the adjacent measurement [est.], and into the
//!   adjacent beam on an Ouster, whose beams are one detector array read at once; the Velodyne
//!   and Hesai lasers fire one after the other and do not spill across rows) and
//!   reads short (range walk, 5 mm per e-fold of overdrive on an Ouster, 2 cm on Velodyne and
//!   Hesai [est.]); and, with the motion term, the sweep's points are captured over its
//!   100 ms at 10 Hz (the marker's columns within a few ms of the nadir's) from the moving rig
//!   and reported without deskew ([`ScanEffects`](crate::simulation::render::lidar::ScanEffects)).
//!
//! Not in the budget yet (not modelled, so not claimed): the as-built array's tilt errors.

use crate::designs::board::{BoardTarget, CircleBoard};
use crate::error::Error;
use crate::estimation::board_detect::{BoardDetectorConfig, detect_board};
use crate::estimation::calibrate::{Model, calibrate, calibration_poses};
use crate::model::camera::Camera;
use crate::model::heat::Conditions;
use crate::simulation::SimulationError;
use crate::simulation::render::{Renderer, ThermalImage, ThermalScene, VisualScene};
use serde::Serialize;

/// Which error terms a simulation applies, and how large each is (see the module docs for
/// the sources). `None` turns a term off.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorBudget {
    /// Estimated rather than true camera intrinsics.
    pub intrinsics: Option<Intrinsics>,
    /// Estimated rather than true extrinsics between the sensors.
    pub extrinsics: Option<Extrinsics>,
    /// The reference measurement's own error (what the experiment's errors are measured
    /// against).
    pub reference: Option<Reference>,
    /// The UAV's motion: blur, smear, jitter, capture-time offsets.
    pub motion: Option<Motion>,
    /// The thermal camera's optics and noise.
    pub thermal: Option<ThermalOptics>,
    /// The kit outdoors: wind, sun, time since the bed was heated.
    pub outdoors: Option<Outdoors>,
    /// The LiDAR's footprint, blooming and motion within the sweep.
    pub lidar: Option<LidarBeam>,
    /// Seed of the budget's own draws (the calibration's renders, the reference's bias).
    pub seed: u64,
}

/// The intrinsic calibration term.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Intrinsics {
    /// Board views per camera (from [`calibration_poses`]). Allowed 5..=60.
    pub views: usize,
    /// Read noise of the visual board views (DN).
    pub visual_noise_dn: f64,
    /// NETD of the thermal board views (K).
    pub thermal_netd_k: f64,
}

/// The extrinsic calibration term.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Extrinsics {
    /// Marker positions seen by every sensor. Allowed 3..=100.
    pub positions: usize,
}

/// The reference measurement's error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reference {
    /// σ of each horizontal reading (m), per axis.
    pub grid_sigma_m: f64,
    /// σ of the height measurement (m): one bias per run.
    pub height_sigma_m: f64,
    /// σ of where the grid's origin sits against the rig's axis, per horizontal axis (m): one
    /// bias per run.
    pub datum_sigma_m: f64,
}

/// The array experiment's reference (module docs): each camera position as measured, and the
/// array turned by hand to each azimuth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArrayReference {
    /// σ of each measured position, per axis (m); one draw per camera position.
    pub position_sigma_m: f64,
    /// σ of each azimuth setting of the array (rad); one draw per camera position.
    pub azimuth_sigma_rad: f64,
}

impl Default for ArrayReference {
    fn default() -> ArrayReference {
        ArrayReference {
            position_sigma_m: 0.010 / 3f64.sqrt(),
            azimuth_sigma_rad: 0.5f64.to_radians(),
        }
    }
}

impl ArrayReference {
    /// The camera at `truth` (in the array's frame g, z up) as the experimenter recorded it,
    /// seeded by `seed`: the array stood turned by an azimuth error about g's z axis from the
    /// setting recorded, so the recorded position is the true one turned back by it, plus the
    /// measurement's own error.
    pub fn measure(&self, truth: &nalgebra::Point3<f64>, seed: u64) -> nalgebra::Point3<f64> {
        let mut g = crate::simulation::render::Gaussian::new(seed, 0xA22A);
        let turn = nalgebra::Rotation3::from_axis_angle(
            &nalgebra::Vector3::z_axis(),
            self.azimuth_sigma_rad * g.sample(),
        );
        let s = self.position_sigma_m;
        turn * truth + nalgebra::Vector3::new(s * g.sample(), s * g.sample(), s * g.sample())
    }
}

/// The UAV's motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Motion {
    /// Horizontal speed (m/s), in a random direction per sample.
    pub speed_m_s: f64,
    /// Visual exposure time (s).
    pub exposure_s: f64,
    /// The thermal detector's time constant (s).
    pub bolometer_tau_s: f64,
    /// σ of each sensor's pointing against the attitude the estimate assumes, per axis (rad).
    pub jitter_rad: f64,
    /// σ of the angular rate during a capture, per axis (rad/s).
    pub jitter_rate_rad_s: f64,
    /// Largest capture-time offset of the thermal camera and of the LiDAR after the visual
    /// camera's (s); each sample draws uniformly in 0..max.
    pub sync_offset_s: [f64; 2],
}

/// The thermal camera's optics and noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThermalOptics {
    /// Optics point-spread σ (px).
    pub psf_sigma_px: f64,
    /// NETD (K).
    pub netd_k: f64,
}

/// The thermal scene outdoors, in flight (the cage is in a lab: still air, no sun).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Outdoors {
    /// Wind over the kit (m/s).
    pub wind_m_s: f64,
    /// Sunlight on the kit in daylight (W/m²).
    pub day_sun_w_m2: f64,
    /// Sunlight on the kit in the sun-glare scene (W/m²); the dark scene has none.
    pub glare_sun_w_m2: f64,
    /// Time since the bed reached its set-point (s).
    pub heated_s: f64,
}

impl Outdoors {
    /// The heat model's conditions with `sun_w_m2` of sunlight.
    pub fn conditions(&self, sun_w_m2: f64) -> Conditions {
        Conditions {
            wind_m_s: self.wind_m_s,
            sun_w_m2,
            heated_s: Some(self.heated_s),
        }
    }
}

impl Default for Outdoors {
    fn default() -> Outdoors {
        Outdoors {
            wind_m_s: 2.0,
            day_sun_w_m2: 300.0,
            glare_sun_w_m2: 900.0,
            heated_s: 900.0,
        }
    }
}

/// The LiDAR's beam term: the sensor model's footprint and receiver
/// ([`BeamOptics`](crate::model::lidar::BeamOptics)) and the sweep's duration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LidarBeam {
    /// Rays sampling each beam's footprint. Allowed 1..=64.
    pub footprint_rays: usize,
    /// Saturated returns bloom into their neighbours and read short.
    pub blooming: bool,
    /// Each point captured at its own time in the sweep from the moving rig, no deskew (with
    /// the motion term only).
    pub sweep_motion: bool,
}

impl Default for LidarBeam {
    fn default() -> LidarBeam {
        LidarBeam {
            footprint_rays: 16,
            blooming: true,
            sweep_motion: true,
        }
    }
}

impl Default for Intrinsics {
    fn default() -> Intrinsics {
        Intrinsics {
            views: 15,
            visual_noise_dn: 2.0,
            thermal_netd_k: 0.04,
        }
    }
}

impl Default for Extrinsics {
    fn default() -> Extrinsics {
        Extrinsics { positions: 12 }
    }
}

impl Default for Reference {
    fn default() -> Reference {
        Reference {
            grid_sigma_m: 0.001,
            height_sigma_m: 0.002,
            datum_sigma_m: 0.003,
        }
    }
}

impl Default for Motion {
    fn default() -> Motion {
        Motion {
            speed_m_s: 0.5,
            exposure_s: 0.004,
            bolometer_tau_s: 0.010,
            jitter_rad: 0.1f64.to_radians(),
            jitter_rate_rad_s: 3.0f64.to_radians(),
            sync_offset_s: [0.05, 0.1],
        }
    }
}

impl Reference {
    /// The run's biases (m): the datum's along x and y, the height's along z.
    pub fn bias(&self, seed: u64) -> nalgebra::Vector3<f64> {
        let mut g = crate::simulation::render::Gaussian::new(seed, 0x7A9E);
        nalgebra::Vector3::new(
            self.datum_sigma_m * g.sample(),
            self.datum_sigma_m * g.sample(),
            self.height_sigma_m * g.sample(),
        )
    }

    /// `truth` as measured in a run of biases `bias`: plus the bias and a reading error of
    /// σ `grid_sigma_m` along x and y, seeded by `seed`.
    pub fn measure(
        &self,
        truth: &nalgebra::Point3<f64>,
        bias: &nalgebra::Vector3<f64>,
        seed: u64,
    ) -> nalgebra::Point3<f64> {
        let mut g = crate::simulation::render::Gaussian::new(seed, 0x9E1D);
        truth
            + bias
            + nalgebra::Vector3::new(
                self.grid_sigma_m * g.sample(),
                self.grid_sigma_m * g.sample(),
                0.0,
            )
    }
}

impl ThermalOptics {
    /// `scene` seen through these optics: its point spread and NETD replaced by this term's.
    pub fn apply(&self, scene: &mut ThermalScene) {
        scene.blur_sigma_px = self.psf_sigma_px;
        scene.netd_k = self.netd_k;
    }
}

impl Default for ThermalOptics {
    fn default() -> ThermalOptics {
        ThermalOptics {
            psf_sigma_px: 1.0,
            netd_k: 0.04,
        }
    }
}

impl ErrorBudget {
    /// No term: exact intrinsics, extrinsics and reference, a still rig (the simulation before
    /// the budget).
    pub fn none() -> ErrorBudget {
        ErrorBudget {
            intrinsics: None,
            extrinsics: None,
            reference: None,
            motion: None,
            thermal: None,
            outdoors: None,
            lidar: None,
            seed: 1,
        }
    }

    /// The names of the terms, in the order [`ErrorBudget::parse`] takes them.
    pub const TERMS: [&'static str; 7] = [
        "intrinsics",
        "extrinsics",
        "reference",
        "motion",
        "thermal",
        "outdoors",
        "lidar",
    ];

    /// A budget from its command-line form: `all` (every term, [`ErrorBudget::default`]),
    /// `none`, or a comma-separated list of the terms to turn on at their default magnitudes
    /// (`intrinsics,reference`).
    pub fn parse(text: &str) -> Result<ErrorBudget, Error> {
        let text = text.trim();
        match text {
            "all" => return Ok(ErrorBudget::default()),
            "none" => return Ok(ErrorBudget::none()),
            _ => {}
        }
        let mut budget = ErrorBudget::none();
        for term in text.split(',').map(str::trim) {
            match term {
                "intrinsics" => budget.intrinsics = Some(Intrinsics::default()),
                "extrinsics" => budget.extrinsics = Some(Extrinsics::default()),
                "reference" => budget.reference = Some(Reference::default()),
                "motion" => budget.motion = Some(Motion::default()),
                "thermal" => budget.thermal = Some(ThermalOptics::default()),
                "outdoors" => budget.outdoors = Some(Outdoors::default()),
                "lidar" => budget.lidar = Some(LidarBeam::default()),
                other => {
                    return Err(Error::invalid(
                        "budget",
                        format!(
                            "'{other}' is not a term; allowed: all, none, or a comma-separated list of {}",
                            ErrorBudget::TERMS.join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(budget)
    }

    /// The terms that are on, comma-separated (`none` for none).
    pub fn terms(&self) -> String {
        let on = [
            self.intrinsics.is_some(),
            self.extrinsics.is_some(),
            self.reference.is_some(),
            self.motion.is_some(),
            self.thermal.is_some(),
            self.outdoors.is_some(),
            self.lidar.is_some(),
        ];
        let names: Vec<&str> = ErrorBudget::TERMS
            .iter()
            .zip(on)
            .filter_map(|(name, on)| on.then_some(*name))
            .collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(",")
        }
    }

    /// This budget without the motion and outdoors terms: a rig standing still in a lab (the
    /// paper's cage).
    pub fn stationary(self) -> ErrorBudget {
        ErrorBudget {
            motion: None,
            outdoors: None,
            ..self
        }
    }

    /// This budget with its own draws seeded by `seed`.
    pub fn seeded(self, seed: u64) -> ErrorBudget {
        ErrorBudget { seed, ..self }
    }

    /// Checks every term's magnitudes.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field: &'static str, ok: bool, allowed: &str| {
            if ok {
                Ok(())
            } else {
                Err(Error::invalid(field, allowed.to_string()))
            }
        };
        let finite_in = |v: f64, lo: f64, hi: f64| v.is_finite() && (lo..=hi).contains(&v);
        if let Some(i) = &self.intrinsics {
            bad(
                "budget.intrinsics.views",
                (5..=60).contains(&i.views),
                "5..=60",
            )?;
            bad(
                "budget.intrinsics.visual-noise",
                finite_in(i.visual_noise_dn, 0.0, 50.0),
                "0..=50 DN",
            )?;
            bad(
                "budget.intrinsics.thermal-netd",
                finite_in(i.thermal_netd_k, 0.0, 5.0),
                "0..=5 K",
            )?;
        }
        if let Some(e) = &self.extrinsics {
            bad(
                "budget.extrinsics.positions",
                (3..=100).contains(&e.positions),
                "3..=100",
            )?;
        }
        if let Some(r) = &self.reference {
            bad(
                "budget.reference.grid-sigma",
                finite_in(r.grid_sigma_m, 0.0, 1.0),
                "0..=1 m",
            )?;
            bad(
                "budget.reference.height-sigma",
                finite_in(r.height_sigma_m, 0.0, 1.0),
                "0..=1 m",
            )?;
            bad(
                "budget.reference.datum-sigma",
                finite_in(r.datum_sigma_m, 0.0, 1.0),
                "0..=1 m",
            )?;
        }
        if let Some(m) = &self.motion {
            bad(
                "budget.motion.speed",
                finite_in(m.speed_m_s, 0.0, 20.0),
                "0..=20 m/s",
            )?;
            bad(
                "budget.motion.exposure",
                finite_in(m.exposure_s, 0.0, 0.1),
                "0..=0.1 s",
            )?;
            bad(
                "budget.motion.bolometer-tau",
                finite_in(m.bolometer_tau_s, 0.0, 0.1),
                "0..=0.1 s",
            )?;
            bad(
                "budget.motion.jitter",
                finite_in(m.jitter_rad, 0.0, 0.1),
                "0..=0.1 rad",
            )?;
            bad(
                "budget.motion.jitter-rate",
                finite_in(m.jitter_rate_rad_s, 0.0, 2.0),
                "0..=2 rad/s",
            )?;
            bad(
                "budget.motion.sync-offset",
                m.sync_offset_s.iter().all(|&s| finite_in(s, 0.0, 1.0)),
                "0..=1 s per sensor",
            )?;
        }
        if let Some(o) = &self.outdoors {
            bad(
                "budget.outdoors.wind",
                finite_in(o.wind_m_s, 0.0, 5.0),
                "0..=5 m/s (the wind correlation's range)",
            )?;
            bad(
                "budget.outdoors.sun",
                [o.day_sun_w_m2, o.glare_sun_w_m2]
                    .iter()
                    .all(|&s| finite_in(s, 0.0, 1400.0)),
                "0..=1400 W/m² (the solar constant)",
            )?;
            bad(
                "budget.outdoors.heated",
                finite_in(o.heated_s, 0.0, 1e6),
                "0..=1e6 s",
            )?;
        }
        if let Some(t) = &self.thermal {
            bad(
                "budget.thermal.psf-sigma",
                finite_in(t.psf_sigma_px, 0.0, 10.0),
                "0..=10 px",
            )?;
            bad(
                "budget.thermal.netd",
                finite_in(t.netd_k, 0.0, 5.0),
                "0..=5 K",
            )?;
        }
        if let Some(l) = &self.lidar {
            bad(
                "budget.lidar.footprint-rays",
                (1..=64).contains(&l.footprint_rays),
                "1..=64",
            )?;
        }
        Ok(())
    }
}

impl Default for ErrorBudget {
    /// Every term on, at the magnitudes their sources give.
    fn default() -> ErrorBudget {
        ErrorBudget {
            intrinsics: Some(Intrinsics::default()),
            extrinsics: Some(Extrinsics::default()),
            reference: Some(Reference::default()),
            motion: Some(Motion::default()),
            thermal: Some(ThermalOptics::default()),
            outdoors: Some(Outdoors::default()),
            lidar: Some(LidarBeam::default()),
            seed: 1,
        }
    }
}

/// The circle board the budget calibrates with: the default kit's (4 × 11 circles, 30 mm
/// spacing, 12 mm diameter).
fn calibration_board() -> Result<CircleBoard, Error> {
    CircleBoard::new(4, 11, 30.0, 12.0, 20.0, false)
}

/// `truth`'s intrinsics as `artuga calibrate` estimates them from `term.views` rendered views
/// of the circle board (printed for a visual camera, heated for a `thermal` one), the views
/// rendered through the true camera and the budget's `seed`.
pub fn estimate_intrinsics(
    truth: &Camera,
    thermal: bool,
    term: &Intrinsics,
    seed: u64,
) -> Result<Camera, SimulationError> {
    let board = calibration_board()?;
    let renderer = Renderer::new(*truth).map_err(SimulationError::render("camera"))?;
    let target = BoardTarget {
        board: board.clone(),
        as_built: thermal,
    };
    let bad = SimulationError::render("scene");
    let config = BoardDetectorConfig::default();
    let mut views = Vec::with_capacity(term.views);
    for (k, pose) in calibration_poses(term.views, 1.0).iter().enumerate() {
        let view_seed = seed.wrapping_mul(0x9E37_79B9).wrapping_add(k as u64);
        let image = if thermal {
            let scene = ThermalScene {
                netd_k: term.thermal_netd_k,
                ..ThermalScene::default()
            };
            match renderer
                .thermal(&target, pose, &scene, view_seed)
                .map_err(bad)?
                .0
            {
                ThermalImage::Display(g) => g,
                _ => {
                    return Err(Error::invalid("budget.intrinsics", "an 8-bit thermal view").into());
                }
            }
        } else {
            let scene = VisualScene {
                noise_sigma: term.visual_noise_dn,
                ..VisualScene::default()
            };
            renderer
                .visual(&target, pose, &scene, view_seed)
                .map_err(bad)?
                .0
        };
        views.push(
            detect_board(&image, &board, &config)
                .map(|d| d.centres)
                .unwrap_or_default(),
        );
    }
    let calibration = calibrate(&board, &views, truth.width, truth.height, Model::PinholeK5)?;
    Ok(calibration.camera)
}

/// One sample's draw of the [`Motion`] term: the rig's horizontal velocity (in its own frame)
/// and, per sensor, its capture time after the visual camera's, its pointing error and its
/// angular rate.
pub(crate) struct SampleMotion {
    velocity_rig: nalgebra::Vector3<f64>,
    capture_s: [f64; 3],
    jitter: [nalgebra::UnitQuaternion<f64>; 3],
    rate: [nalgebra::Vector3<f64>; 3],
}

/// Most poses along one capture's path: a smear of up to this many pixels is followed pixel
/// by pixel, a longer one in this many steps.
const MAX_PATH_POSES: usize = 12;

impl SampleMotion {
    /// The draw of `motion` for the sample seeded by `seed`.
    pub(crate) fn draw(motion: &Motion, seed: u64) -> SampleMotion {
        use crate::simulation::render::{Gaussian, seeded, unit};
        use nalgebra::{UnitQuaternion, Vector3};
        let mut rng = seeded(seed, 0x3071);
        let heading = std::f64::consts::TAU * unit(&mut rng);
        let capture_s = [
            0.0,
            motion.sync_offset_s[0] * unit(&mut rng),
            motion.sync_offset_s[1] * unit(&mut rng),
        ];
        let mut g = Gaussian::new(seed, 0x3072);
        let mut vector = |sigma: f64| Vector3::new(g.sample(), g.sample(), g.sample()) * sigma;
        let jitter =
            std::array::from_fn(|_| UnitQuaternion::from_scaled_axis(vector(motion.jitter_rad)));
        let rate = std::array::from_fn(|_| vector(motion.jitter_rate_rad_s));
        SampleMotion {
            velocity_rig: Vector3::new(heading.cos(), heading.sin(), 0.0) * motion.speed_m_s,
            capture_s,
            jitter,
            rate,
        }
    }

    /// Sensor `k`'s (0 visual, 1 thermal, 2 LiDAR) capture as poses of the moving rig
    /// M_{rig(0),rig(t)} with their weights: the visual camera's exposure in equal steps from
    /// its timestamp (a frame is stamped at the start of its exposure),
    /// the microbolometer's last 3τ weighted by e^(−age/τ), the LiDAR's one instant. The steps
    /// are about a pixel of smear apart for a camera of `focal_px` at `altitude_m`.
    pub(crate) fn path(
        &self,
        motion: &Motion,
        k: usize,
        altitude_m: f64,
        focal_px: f64,
    ) -> Vec<(nalgebra::Isometry3<f64>, f64)> {
        use nalgebra::Isometry3;
        let span_s = match k {
            0 => motion.exposure_s,
            1 => 3.0 * motion.bolometer_tau_s,
            _ => 0.0,
        };
        let smear_px = span_s
            * (motion.speed_m_s / altitude_m.max(0.1) + self.rate[k.min(2)].norm())
            * focal_px;
        let n = if span_s > 0.0 {
            (smear_px.ceil() as usize + 1).clamp(2, MAX_PATH_POSES)
        } else {
            1
        };
        let k = k.min(2);
        let mut poses: Vec<(Isometry3<f64>, f64)> = (0..n)
            .map(|i| {
                let f = if n == 1 {
                    0.0
                } else {
                    i as f64 / (n - 1) as f64
                };
                // Time of this step relative to the sensor's capture instant, and its weight.
                let (dt, w) = match k {
                    0 => (span_s * f, 1.0),
                    1 => (-span_s * f, (-span_s * f / motion.bolometer_tau_s).exp()),
                    _ => (0.0, 1.0),
                };
                (self.pose_at(k, dt), w)
            })
            .collect();
        let total: f64 = poses.iter().map(|p| p.1).sum();
        for p in &mut poses {
            p.1 /= total;
        }
        poses
    }

    /// M_{rig(0),rig(t)} of sensor `k` (0 visual, 1 thermal, 2 LiDAR) `dt` seconds after its
    /// capture instant.
    pub(crate) fn pose_at(&self, k: usize, dt: f64) -> nalgebra::Isometry3<f64> {
        use nalgebra::{Isometry3, Translation3, UnitQuaternion};
        Isometry3::from_parts(
            Translation3::from(self.velocity_rig * (self.capture_s[k] + dt)),
            self.jitter[k] * UnitQuaternion::from_scaled_axis(self.rate[k] * dt),
        )
    }
}

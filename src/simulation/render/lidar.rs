//! The synthetic LiDAR: an Ouster OS1-64 model (and, through [`ScanPattern`] and
//! [`IntensityScale`], the other spinning heads and Livox's non-repetitive scanners of
//! [`super::lidar_sensors`]) scanning planar targets (the ArTuga stack, the spatial array's
//! markers, printed markers), mesh occluders (the array's body) and a ground plane, with the
//! sensor's noise and its retroreflector artefacts, and exact ground truth.
//!
//! **Geometry** (Ouster's user guide §8.2, SENSORS.md). Beam `b` has an elevation φ_b and an
//! azimuth offset θ_b; measurement `m` of `columns` has the encoder angle
//! θ_enc = 2π(1 − m / columns). The beam leaves the *lidar frame* from n (cos θ_enc,
//! sin θ_enc, 0), n = the beam-origin offset (15.806 mm), along (cos(θ_enc + θ_b) cos φ_b,
//! sin(θ_enc + θ_b) cos φ_b, sin φ_b); a return at range r lies (r − n) along it. Points are
//! reported in the *sensor frame* (x forward, y left, z up): p_sensor = diag(−1, −1, 1) p_lidar +
//! (0, 0, 36.18 mm). The organised cloud has one row per beam (row 0 = the top beam) and one
//! column per measurement id, in measurement order (Ouster's *staggered* layout).
//!
//! **Signal** (Ouster "signal", photon counts) [est. model, constants below]: a diffuse surface
//! of albedo ρ (at 865 nm) seen at incidence θ returns K_D ρ cos θ f(r); retroreflective tape
//! returns K_R R(β) f(r), with f(r) = min(1, (r₀ / r)²) (flat in the near field r₀ = 5 m) and
//! R(β) the normalised R_A of Diamond Grade film versus entrance angle β
//! (SENSORS.md: 800 → 550 → 345 cd/lx/m² at −4°, 30°, 45°); both clip at the saturation level
//! (retroreflectors saturate: ~6000 where ordinary surfaces give 0–1000). Measured intensity
//! adds shot noise (σ = √s). SNR = s / [`NOISE_FLOOR`]; below [`MIN_SNR`] there is no return.
//!
//! **Range** [checked figures, interpolated]: 1σ noise 1.5 cm at high signal (SNR ≥ 1000),
//! 3 cm at SNR 100, 10 cm at SNR 12, log-log interpolated (and extrapolated below 12, capped at
//! 0.5 m); a small bias on retroreflectors ([`LidarModel::retro_range_bias_m`]); quantised to
//! 3 mm; nothing below the minimum range (0.8 m) or beyond the maximum.
//!
//! **Halo** [est.]: a beam that hits a diffuse part of a target within
//! [`LidarModel::halo_deg`] (angular radius) of retroreflective film catches stray light from it:
//! with probability [`LidarModel::halo_probability`] it reports a bright point (20–50 % of
//! saturation) at its own range with the film's noise. This widens the bright blob by about a
//! beam footprint around the tape, as real scans of retroreflectors show.
//!
//! Every random draw comes from the caller's seed; the same inputs give the same cloud.

use super::{RenderError, check, seeded, unit};
use crate::formats::cloud::{CloudPoint, Fields, PointCloud};
use crate::model::target::{Surface, Target};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d::query::{Ray, RayCast};
use rand_chacha::ChaCha8Rng;

/// Diffuse signal (counts) of albedo 1 at normal incidence within [`NEAR_FIELD_M`]: an 80 %
/// white wall gives 1000, 0.3 ground 375, black cork ~60 — "ordinary surfaces give 0–1000".
pub const DIFFUSE_SIGNAL: f64 = 1250.0;
/// Retroreflective signal (counts) at normal incidence within [`NEAR_FIELD_M`]; it clips at the
/// saturation (6000), so film at normal incidence stays saturated out to ~9 m.
pub const RETRO_SIGNAL: f64 = 20000.0;
/// Range (m) within which the received signal is flat (the receiver's near-field and gain keep
/// close returns from growing as 1/r²); beyond it falls as (NEAR_FIELD_M / r)².
pub const NEAR_FIELD_M: f64 = 5.0;
/// Noise floor (counts) that defines SNR = signal / floor.
pub const NOISE_FLOOR: f64 = 2.0;
/// No return below this SNR (an 80 % wall is then seen out to ~65 m, 0.3 ground to ~40 m).
pub const MIN_SNR: f64 = 3.0;

pub use crate::model::lidar::{
    IntensityScale, LidarModel, ScanPattern, os1_64_altitudes_deg, os1_64_azimuths_deg,
};

/// The simulator's part of the sensor model: parameter checks and the noise curve.
impl LidarModel {
    /// Checks every parameter (one error naming the field).
    pub fn validate(&self) -> Result<(), RenderError> {
        let invalid = |field, value, allowed| {
            Err(RenderError::Invalid {
                field,
                value,
                allowed,
            })
        };
        match self.pattern {
            ScanPattern::Spinning => {
                let ouster = self.column_modes == [512, 1024, 2048];
                if !(self.column_modes.contains(&self.columns)
                    || (self.column_modes.is_empty() && (16..=8192).contains(&self.columns)))
                {
                    return invalid(
                        "columns",
                        self.columns as f64,
                        if ouster {
                            "512, 1024 or 2048"
                        } else {
                            "the sensor's column count (artuga render --help)"
                        },
                    );
                }
                if !(self.rate_modes.contains(&self.rate_hz)
                    && self.columns as f64 * self.rate_hz <= self.max_columns_per_s)
                {
                    return invalid(
                        "rate-hz",
                        self.rate_hz,
                        if ouster {
                            "10, or 20 with 512 or 1024 columns"
                        } else {
                            "the sensor's frame rate, 10 Hz"
                        },
                    );
                }
            }
            ScanPattern::Rosette {
                half_fov_deg,
                prism_hz,
                points,
                phase_s,
            } => {
                for h in half_fov_deg {
                    check("half-fov-deg", h, 0.1, 80.0, "0.1..=80 degrees")?;
                }
                for f in prism_hz {
                    check("prism-hz", f, -1e4, 1e4, "-10000..=10000 Hz")?;
                }
                check("phase-s", phase_s, 0.0, 1e6, "0..=1e6 s")?;
                if !(1..=2_000_000).contains(&points) {
                    return invalid("points", points as f64, "1..=2000000 per frame");
                }
            }
            ScanPattern::Band {
                elevation_deg,
                points,
                phase,
            } => {
                check(
                    "elevation-deg",
                    elevation_deg[0],
                    -90.0,
                    90.0,
                    "-90..=90 degrees",
                )?;
                check(
                    "elevation-deg",
                    elevation_deg[1],
                    elevation_deg[0],
                    90.0,
                    "above the lowest, at most 90 degrees",
                )?;
                check("phase", phase, 0.0, 1.0, "0..=1")?;
                if !(1..=2_000_000).contains(&points) {
                    return invalid("points", points as f64, "1..=2000000 per frame");
                }
            }
        }
        if self.pattern != ScanPattern::Spinning && !self.rate_modes.contains(&self.rate_hz) {
            return invalid("rate-hz", self.rate_hz, "the sensor's frame rate, 10 Hz");
        }
        if let IntensityScale::Reflectivity { diffuse_max } = self.intensity {
            check("diffuse-max", diffuse_max, 1.0, 254.0, "1..=254")?;
        }
        check("range-sigma-m", self.range_sigma_m, 0.0, 1.0, "0..=1 m")?;
        if self.pattern != ScanPattern::Spinning {
            return self.validate_common();
        }
        let beams = self.altitudes_deg.len();
        if beams == 0 || beams > 256 || self.azimuths_deg.len() != beams {
            return Err(RenderError::Invalid {
                field: "beams",
                value: beams as f64,
                allowed: "1..=256 beams, with as many azimuth offsets as elevations",
            });
        }
        for &a in &self.altitudes_deg {
            check("beam-altitude-deg", a, -90.0, 90.0, "-90..=90 degrees")?;
        }
        for &a in &self.azimuths_deg {
            check("beam-azimuth-deg", a, -180.0, 180.0, "-180..=180 degrees")?;
        }
        self.validate_common()
    }

    /// The checks every pattern shares.
    fn validate_common(&self) -> Result<(), RenderError> {
        check("beam-origin-m", self.beam_origin_m, 0.0, 0.5, "0..=0.5 m")?;
        check(
            "lidar-origin-z-m",
            self.lidar_origin_z_m,
            -1.0,
            1.0,
            "-1..=1 m",
        )?;
        check("min-range-m", self.min_range_m, 0.0, 100.0, "0..=100 m")?;
        check(
            "max-range-m",
            self.max_range_m,
            self.min_range_m.max(0.1),
            2000.0,
            "above min-range-m, at most 2000 m",
        )?;
        check(
            "range-quantum-m",
            self.range_quantum_m,
            0.0,
            0.1,
            "0..=0.1 m",
        )?;
        check("saturation", self.saturation, 1.0, 1e6, "1..=1e6 counts")?;
        check(
            "retro-range-bias-m",
            self.retro_range_bias_m,
            -0.5,
            0.5,
            "-0.5..=0.5 m",
        )?;
        check("halo-deg", self.halo_deg, 0.0, 5.0, "0..=5 degrees")?;
        check("halo-probability", self.halo_probability, 0.0, 1.0, "0..=1")?;
        Ok(())
    }

    /// 1σ range noise (m) of this sensor at a signal-to-noise ratio: the OS1's curve
    /// ([`LidarModel::range_sigma_m`]) scaled so that high signal gives `range_sigma_m`.
    pub fn sigma_at(&self, snr: f64) -> f64 {
        LidarModel::range_sigma_m(snr) * self.range_sigma_m / 0.015
    }

    /// 1σ range noise (m) at a signal-to-noise ratio.
    pub fn range_sigma_m(snr: f64) -> f64 {
        // (SNR, σ) from the data sheet; log-log between them.
        const TABLE: [(f64, f64); 3] = [(12.0, 0.10), (100.0, 0.03), (1000.0, 0.015)];
        if snr >= TABLE[2].0 {
            return TABLE[2].1;
        }
        let (a, b) = if snr >= TABLE[1].0 {
            (TABLE[1], TABLE[2])
        } else {
            (TABLE[0], TABLE[1])
        };
        let slope = (b.1 / a.1).ln() / (b.0 / a.0).ln();
        let s = a.1 * (snr.max(1e-3) / a.0).powf(slope);
        s.min(0.5)
    }
}

/// A planar target on a slab: its face is the target frame's z = 0 plane (facing +z), the slab
/// extends `depth_m` below it over ±`half_extent_m`.
pub struct LidarTarget<'a> {
    /// The face's appearance.
    pub target: &'a dyn Target,
    /// M_{world,target}.
    pub world_from_target: Isometry3<f64>,
    /// Half sizes of the slab in the target's x and y (m); parts of the face where the target
    /// has no surface read as `slab_albedo` (e.g. the heated bed's margin).
    pub half_extent_m: [f64; 2],
    /// Slab depth below the face (m).
    pub depth_m: f64,
    /// Albedo of the slab's sides and of its face off the target.
    pub slab_albedo: f64,
    /// Whether the target's white ([`Surface::PaperWhite`]) is retroreflective film (the spatial
    /// array's markers) rather than paper.
    pub white_is_retroreflective: bool,
}

/// A triangle mesh in the world frame (m) that blocks and returns light (e.g. the array body).
pub struct Occluder {
    /// The mesh.
    pub mesh: parry3d::shape::TriMesh,
    /// Its albedo.
    pub albedo: f64,
}

/// What the LiDAR sees: targets, occluders and an optional ground plane z = 0 (world frame, z up).
#[derive(Default)]
pub struct LidarScene<'a> {
    /// Targets on slabs.
    pub targets: Vec<LidarTarget<'a>>,
    /// Mesh occluders.
    pub occluders: Vec<Occluder>,
    /// Albedo of the ground plane z = 0, or `None` for no ground.
    pub ground_albedo: Option<f64>,
}

/// The ArTuga stack (the kit's plate on its heated bed) as a LiDAR target lying on the ground,
/// its centre at (`x_m`, `y_m`) and its face `height_m` above the ground, turned `yaw` (radians)
/// about the vertical.
pub fn artuga_on_ground<'a>(
    kit: &'a super::KitTarget,
    bed_m: (f64, f64),
    height_m: f64,
    x_m: f64,
    y_m: f64,
    yaw: f64,
) -> LidarTarget<'a> {
    LidarTarget {
        target: kit,
        world_from_target: Isometry3::from_parts(
            Translation3::new(x_m, y_m, height_m),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        ),
        half_extent_m: [bed_m.0 / 2.0, bed_m.1 / 2.0],
        depth_m: height_m,
        slab_albedo: 0.1,
        white_is_retroreflective: false,
    }
}

/// Height (m) of the as-built ArTuga's face above the ground when it lies on its heated bed
/// (the plate's 12 mm on the bed), as the scans below place it.
pub const KIT_FACE_HEIGHT_M: f64 = 0.02;

/// A scan of the TriOPS mount: `model` looking straight down (the sensor's x axis to the
/// ground, [`looking_down`]) from `altitude_m` above the point below it, at the kit's stack
/// lying on ground of albedo 0.3 with its centre at (`x_m`, `y_m`), turned `yaw` (radians).
/// The scene of the LiDAR benchmark, profiler, fuzzer and tests.
pub fn kit_scan_down(
    kit: &crate::designs::artuga::Kit,
    model: &LidarModel,
    altitude_m: f64,
    placement: (f64, f64, f64),
    seed: u64,
) -> Result<LidarFrame, RenderError> {
    kit_scan_down_with(
        kit,
        model,
        altitude_m,
        placement,
        &ScanEffects::default(),
        seed,
    )
}

/// [`kit_scan_down`] with the error budget's LiDAR `effects` ([`simulate_with`]).
pub fn kit_scan_down_with(
    kit: &crate::designs::artuga::Kit,
    model: &LidarModel,
    altitude_m: f64,
    (x_m, y_m, yaw): (f64, f64, f64),
    effects: &ScanEffects,
    seed: u64,
) -> Result<LidarFrame, RenderError> {
    let target = super::KitTarget::new(kit);
    let bed = (kit.stack.bed_mm.0 / 1000.0, kit.stack.bed_mm.1 / 1000.0);
    let scene = LidarScene {
        targets: vec![artuga_on_ground(
            &target,
            bed,
            KIT_FACE_HEIGHT_M,
            x_m,
            y_m,
            yaw,
        )],
        occluders: vec![],
        ground_albedo: Some(0.3),
    };
    let pose = looking_down(0.0, 0.0, altitude_m);
    simulate_with(model, &scene, &pose, effects, seed)
}

/// M_{sensor,camera} of a camera mounted with a [`looking_down`] sensor and looking where it
/// looks, the one pose convention of every render: camera z = the sensor's forward x, camera
/// x = its −y, camera y = its −z.
pub fn sensor_from_camera() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_matrix(&nalgebra::Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        )),
    )
}

/// The scene of `render lidar`: `target` on a slab of half sizes `half_extent_m` and depth
/// `depth_m` (albedo 0.1), placed at M_{camera,target} = `camera_from_target` before a camera
/// mounted with a [`looking_down`] sensor ([`sensor_from_camera`]), **resting on the ground**:
/// the ground plane (albedo `ground_albedo`) passes through the slab's lowest corner, so a
/// tilted design stands propped on its low edge instead of sinking into the ground. (Through
/// the face centre's height less the depth, as before, a 10° tilt buried the lower cell of the
/// ArTuga's quiet zone and its bed: 0.147 m × sin 10° = 25 mm below a face 20 mm up.) Flat,
/// the ground lies `depth_m` below the face. Returns the scan and M_{world,sensor} (the sensor
/// above the world origin).
pub fn scan_resting(
    model: &LidarModel,
    target: &dyn Target,
    (half_extent_m, depth_m): ([f64; 2], f64),
    camera_from_target: &Isometry3<f64>,
    ground_albedo: f64,
    seed: u64,
) -> Result<(LidarFrame, Isometry3<f64>), RenderError> {
    let camera_in_world = looking_down(0.0, 0.0, 0.0) * sensor_from_camera();
    let placed = camera_in_world * camera_from_target;
    let [hx, hy] = half_extent_m;
    let mut lowest = f64::INFINITY;
    for (x, y, z) in [-1.0, 1.0]
        .into_iter()
        .flat_map(|sx| [-1.0, 1.0].map(move |sy| (sx * hx, sy * hy)))
        .flat_map(|(x, y)| [0.0, -depth_m].map(move |z| (x, y, z)))
    {
        lowest = lowest.min((placed * Point3::new(x, y, z)).z);
    }
    if !lowest.is_finite() {
        return Err(RenderError::Invalid {
            field: "pose",
            value: lowest,
            allowed: "a finite pose",
        });
    }
    // The sensor hangs above the ground by the design's lowest point's depth below it.
    let world_from_sensor = looking_down(0.0, 0.0, -lowest);
    let scene = LidarScene {
        targets: vec![LidarTarget {
            target,
            world_from_target: world_from_sensor * sensor_from_camera() * camera_from_target,
            half_extent_m,
            depth_m,
            slab_albedo: 0.1,
            white_is_retroreflective: false,
        }],
        occluders: vec![],
        ground_albedo: Some(ground_albedo),
    };
    let frame = simulate(model, &scene, &world_from_sensor, seed)?;
    Ok((frame, world_from_sensor))
}

/// The spatial array standing on the ground with M_{world,g} = `world_from_g`: each marker a
/// target on its plate (its white is retroreflective film), the body an occluder (albedo 0.4,
/// printed plastic [est.]). `None` when the body mesh cannot be built.
pub fn array_scene<'a>(
    array: &'a crate::designs::array::MarkerArray,
    world_from_g: &Isometry3<f64>,
) -> Option<LidarScene<'a>> {
    let mesh = crate::designs::array::body::body_mesh(array);
    let body = parry3d::shape::TriMesh::new(
        crate::designs::array::body::parry_points_m(&mesh)
            .into_iter()
            .map(|p| parry_iso(world_from_g) * p)
            .collect(),
        mesh.triangles,
    )
    .ok()?;
    let t = array.plate_thickness_mm / 1000.0;
    let targets = array
        .markers
        .iter()
        .map(|m| {
            let h = m.marker.extent_mm() / 2000.0;
            LidarTarget {
                target: &m.marker,
                world_from_target: world_from_g * m.g_from_marker,
                half_extent_m: [h, h],
                depth_m: t,
                slab_albedo: 0.4,
                white_is_retroreflective: true,
            }
        })
        .collect();
    Some(LidarScene {
        targets,
        occluders: vec![Occluder {
            mesh: body,
            albedo: 0.4,
        }],
        ground_albedo: Some(0.3),
    })
}

/// The pose M_{world,sensor} of a LiDAR hanging `altitude_m` above the world point (`x_m`,
/// `y_m`, 0) and looking straight down as TriOPS does: the sensor's forward axis (x) points
/// down, its spin axis (z) along the world's +x, so the 360° sweep passes through the nadir and
/// the beams fan ±FOV/2 along the world's x.
pub fn looking_down(x_m: f64, y_m: f64, altitude_m: f64) -> Isometry3<f64> {
    let r = nalgebra::Matrix3::new(
        0.0, 0.0, 1.0, //
        0.0, 1.0, 0.0, //
        -1.0, 0.0, 0.0,
    );
    Isometry3::from_parts(
        Translation3::new(x_m, y_m, altitude_m),
        UnitQuaternion::from_matrix(&r),
    )
}

/// What produced a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HitKind {
    /// No return.
    None,
    /// The ground plane.
    Ground,
    /// Target `i` of the scene (its face or slab).
    Target(usize),
    /// Occluder `i` of the scene.
    Occluder(usize),
}

/// Ground truth of one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointTruth {
    /// What the beam hit.
    pub hit: HitKind,
    /// True range (m, before noise, bias and quantisation).
    pub range_m: f64,
    /// The beam hit retroreflective film.
    pub retro: bool,
    /// A halo point (bright from nearby film, not from the surface hit).
    pub halo: bool,
}

/// Ground truth of one marker in the scan.
#[derive(Debug, Clone, PartialEq)]
pub struct LidarMarkerTruth {
    /// Its id.
    pub id: usize,
    /// Index of its target in the scene.
    pub target: usize,
    /// M_{sensor,marker} (marker frame: centre, x right, y up, z out of the face).
    pub sensor_from_marker: Isometry3<f64>,
    /// Its four outer corners (sensor frame, m), OpenCV's order.
    pub corners_m: [Point3<f64>; 4],
    /// Returns whose beam hit the target's face where the target has a surface.
    pub points_on_target: usize,
}

impl LidarMarkerTruth {
    /// The marker centre in the sensor frame (m).
    pub fn centre_m(&self) -> Point3<f64> {
        Point3::from(self.sensor_from_marker.translation.vector)
    }

    /// The face normal in the sensor frame.
    pub fn normal(&self) -> Vector3<f64> {
        self.sensor_from_marker.rotation * Vector3::z()
    }
}

/// Ground truth of a scan.
#[derive(Debug, Clone, PartialEq)]
pub struct LidarTruth {
    /// Per point of the organised cloud, what it is.
    pub points: Vec<PointTruth>,
    /// The markers of the scene's targets.
    pub markers: Vec<LidarMarkerTruth>,
}

impl LidarTruth {
    /// JSON: the markers (id, centre, normal, pose row-major, corners, points on target).
    pub fn to_json(&self) -> serde_json::Value {
        let markers: Vec<serde_json::Value> = self
            .markers
            .iter()
            .map(|m| {
                let c = m.centre_m();
                let n = m.normal();
                let h = m.sensor_from_marker.to_homogeneous();
                serde_json::json!({
                    "id": m.id,
                    "centre": [c.x, c.y, c.z],
                    "normal": [n.x, n.y, n.z],
                    "pose": (0..4).flat_map(|r| (0..4).map(move |k| h[(r, k)])).collect::<Vec<_>>(),
                    "corners": m.corners_m.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
                    "points_on_target": m.points_on_target,
                })
            })
            .collect();
        let count = |f: &dyn Fn(&PointTruth) -> bool| self.points.iter().filter(|p| f(p)).count();
        serde_json::json!({
            "markers": markers,
            "returns": count(&|p| p.hit != HitKind::None),
            "retroreflective_returns": count(&|p| p.retro),
            "halo_points": count(&|p| p.halo),
        })
    }
}

/// A simulated scan and its truth.
#[derive(Debug, Clone)]
pub struct LidarFrame {
    /// The organised cloud (rows = beams), sensor frame, with ring and reflectivity.
    pub cloud: PointCloud,
    /// Its ground truth.
    pub truth: LidarTruth,
}

/// How a surface answers the laser.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Response {
    Diffuse(f64),
    Retro,
}

fn response(surface: Surface, white_is_retro: bool) -> Response {
    match surface {
        Surface::Tape => Response::Retro,
        Surface::PaperWhite if white_is_retro => Response::Retro,
        Surface::PaperWhite => Response::Diffuse(0.8),
        Surface::InkBlack => Response::Diffuse(0.06),
        Surface::Cork => Response::Diffuse(0.05),
        Surface::Aluminium => Response::Diffuse(0.15),
        Surface::BlackAluminium => Response::Diffuse(0.05),
        // The same white paint, on cork or on aluminium.
        Surface::WhiteCork | Surface::WhiteAluminium => Response::Diffuse(0.6),
        Surface::Grey(l) => {
            let l = if l.is_finite() {
                l.clamp(0.0, 1.0)
            } else {
                0.0
            };
            Response::Diffuse(0.05 + 0.75 * l)
        }
    }
}

/// Diamond Grade's R_A versus entrance angle, normalised to 1 at normal incidence:
/// 800 → 550 → 345 cd/lx/m² at −4°, 30°, 45° (SENSORS.md); beyond 45° a linear fall to 0 at
/// 80° [est.].
pub fn retro_gain(entrance_rad: f64) -> f64 {
    let deg = entrance_rad.to_degrees().abs();
    let table = [
        (0.0, 1.0),
        (30.0, 550.0 / 800.0),
        (45.0, 345.0 / 800.0),
        (80.0, 0.0),
    ];
    for w in table.windows(2) {
        let ((a, ra), (b, rb)) = (w[0], w[1]);
        if deg <= b {
            return ra + (rb - ra) * (deg - a) / (b - a);
        }
    }
    0.0
}

#[derive(Clone, Copy)]
struct Hit {
    t: f64,
    /// |cos| of the angle between the beam and the surface normal.
    cos_incidence: f64,
    normal: Vector3<f64>,
    kind: HitKind,
    /// For a target's face: the hit point in the target frame.
    face: Option<(f64, f64)>,
}

fn parry_iso(m: &Isometry3<f64>) -> parry3d::math::Isometry<f32> {
    m.cast::<f32>()
}

struct Prepared<'s, 'a> {
    scene: &'s LidarScene<'a>,
    slabs: Vec<(parry3d::math::Isometry<f32>, parry3d::shape::Cuboid)>,
    target_from_world: Vec<Isometry3<f64>>,
}

impl<'s, 'a> Prepared<'s, 'a> {
    fn new(scene: &'s LidarScene<'a>) -> Prepared<'s, 'a> {
        let slabs = scene
            .targets
            .iter()
            .map(|t| {
                let h = [t.half_extent_m[0], t.half_extent_m[1], t.depth_m / 2.0];
                let centre =
                    t.world_from_target * Isometry3::translation(0.0, 0.0, -t.depth_m / 2.0);
                (
                    parry_iso(&centre),
                    parry3d::shape::Cuboid::new(parry3d::math::Vector::new(
                        h[0] as f32,
                        h[1] as f32,
                        h[2].max(1e-4) as f32,
                    )),
                )
            })
            .collect();
        Prepared {
            scene,
            slabs,
            target_from_world: scene
                .targets
                .iter()
                .map(|t| t.world_from_target.inverse())
                .collect(),
        }
    }

    /// Whether a target's bounding sphere or any occluder lies within `reach_m` of the ray
    /// `(origin, dir)` (unit `dir`) at about `range` (a footprint there may touch it).
    fn near_target(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        range: f64,
        reach_m: f64,
    ) -> bool {
        !self.scene.occluders.is_empty()
            || self.scene.targets.iter().any(|t| {
                let c = t.world_from_target * Point3::new(0.0, 0.0, -t.depth_m / 2.0);
                let radius = t.half_extent_m[0]
                    .hypot(t.half_extent_m[1])
                    .hypot(t.depth_m / 2.0);
                let oc = c - origin;
                let along = oc.dot(dir);
                let widen = reach_m * along.abs().max(range) / range.max(1e-3);
                (oc - dir * along).norm() <= radius + widen
            })
    }

    /// The nearest hit of a world-frame ray.
    fn cast(&self, origin: &Point3<f64>, dir: &Vector3<f64>, max_t: f64) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut consider = |h: Hit| {
            if h.t > 0.0 && h.t < max_t && best.as_ref().is_none_or(|b| h.t < b.t) {
                best = Some(h);
            }
        };
        if self.scene.ground_albedo.is_some() && dir.z < -1e-12 && origin.z > 0.0 {
            consider(Hit {
                cos_incidence: 0.0,
                t: -origin.z / dir.z,
                normal: Vector3::z(),
                kind: HitKind::Ground,
                face: None,
            });
        }
        let ray = Ray::new(origin.cast::<f32>(), dir.cast::<f32>());
        for (i, t) in self.scene.targets.iter().enumerate() {
            // The face exactly, in f64: the plane z = 0 of the target frame.
            let tf = &self.target_from_world[i];
            let o = tf * origin;
            let d = tf * dir;
            if d.z < -1e-12 && o.z > 0.0 {
                let s = -o.z / d.z;
                let (x, y) = (o.x + s * d.x, o.y + s * d.y);
                if x.abs() <= t.half_extent_m[0] && y.abs() <= t.half_extent_m[1] {
                    consider(Hit {
                        cos_incidence: 0.0,
                        t: s,
                        normal: t.world_from_target.rotation * Vector3::z(),
                        kind: HitKind::Target(i),
                        face: Some((x, y)),
                    });
                    continue;
                }
            }
            // Otherwise the slab's sides (f32 is plenty for a side hit).
            let (pose, cuboid) = &self.slabs[i];
            if let Some(hit) = cuboid.cast_ray_and_get_normal(pose, &ray, max_t as f32, true) {
                consider(Hit {
                    cos_incidence: 0.0,
                    t: f64::from(hit.time_of_impact),
                    normal: hit.normal.cast::<f64>(),
                    kind: HitKind::Target(i),
                    face: None,
                });
            }
        }
        let identity = parry3d::math::Isometry::identity();
        for (i, o) in self.scene.occluders.iter().enumerate() {
            if let Some(hit) = o
                .mesh
                .cast_ray_and_get_normal(&identity, &ray, max_t as f32, false)
            {
                consider(Hit {
                    cos_incidence: 0.0,
                    t: f64::from(hit.time_of_impact),
                    normal: hit.normal.cast::<f64>(),
                    kind: HitKind::Occluder(i),
                    face: None,
                });
            }
        }
        best.map(|mut h| {
            let n = h.normal.norm();
            h.cos_incidence = if n > 0.0 {
                (h.normal.dot(dir) / (n * dir.norm())).abs()
            } else {
                1.0
            };
            h
        })
    }

    /// The response at a hit, and whether retroreflective film lies within `halo_m` of it.
    fn response(&self, hit: &Hit, halo_m: f64) -> (Response, bool) {
        match hit.kind {
            HitKind::Ground => (
                Response::Diffuse(self.scene.ground_albedo.unwrap_or(0.0)),
                false,
            ),
            HitKind::Occluder(i) => (Response::Diffuse(self.scene.occluders[i].albedo), false),
            HitKind::Target(i) => {
                let t = &self.scene.targets[i];
                let Some((x, y)) = hit.face else {
                    return (Response::Diffuse(t.slab_albedo), false);
                };
                let at = |x: f64, y: f64| {
                    t.target
                        .surface(x, y)
                        .map(|s| response(s, t.white_is_retroreflective))
                };
                let here = at(x, y).unwrap_or(Response::Diffuse(t.slab_albedo));
                if here == Response::Retro || halo_m <= 0.0 {
                    return (here, false);
                }
                let near = (0..8).any(|k| {
                    let a = k as f64 * std::f64::consts::FRAC_PI_4;
                    at(x + halo_m * a.cos(), y + halo_m * a.sin()) == Some(Response::Retro)
                });
                (here, near)
            }
            HitKind::None => (Response::Diffuse(0.0), false),
        }
    }
}

/// Scans `scene` from a sensor at M_{world,sensor} = `world_from_sensor`.
pub fn simulate(
    model: &LidarModel,
    scene: &LidarScene,
    world_from_sensor: &Isometry3<f64>,
    seed: u64,
) -> Result<LidarFrame, RenderError> {
    simulate_with(
        model,
        scene,
        world_from_sensor,
        &ScanEffects::default(),
        seed,
    )
}

/// What the error budget's LiDAR term ([`crate::simulation::budget::LidarBeam`]) adds to a
/// scan ([`simulate_with`]); the default adds nothing ([`simulate`]'s sensor).
///
/// **Footprint** (the beam's [`BeamOptics`]): a Gaussian spot of full width at half maximum
/// `exit_m + r × divergence` along and across the scan, sampled by `footprint_rays` rays (a
/// sunflower pattern out to one FWHM, weighted by the profile). The return is their mix: the
/// signal is the footprint's weighted mean, the range its signal-weighted mean over the
/// sub-returns within [`PULSE_M`] of the strongest (closer echoes merge into one pulse; a
/// farther one is a second return the sensor does not report). So a beam half on tape and half
/// on cork reads bright (the tape's signal dominates) at a mixed range: the tape's bright
/// region widens by the part of a footprint that still carries enough film to pass the
/// threshold. The footprint replaces the halo of the module docs (the exact sensor's stand-in
/// for it).
///
/// **Blooming**: a saturated return (its unclipped signal above the saturation) spills
/// `crosstalk` of that signal into the angularly adjacent measurement of its beam and into the
/// adjacent beams' measurement in the same direction; where the spill is stronger than that
/// measurement's own return it reports a ghost at the saturated return's range with the
/// spill's intensity. Saturated returns also read short by `walk_m` per e-fold of overdrive.
/// (Not for [`ScanPattern::Band`], whose successive points are not neighbours.)
///
/// **Motion within the sweep**: measurement m is captured (m − columns/2) / (columns × rate)
/// seconds after the frame's middle (a down-looking spinning head's nadir), from the sensor
/// pose `motion` gives then, and reported in the sensor's frame at that instant, without
/// deskew.
#[derive(Clone, Copy, Default)]
pub struct ScanEffects<'f> {
    /// Rays sampling each beam's footprint; 0 or 1: the beam's axis alone (and the halo).
    pub footprint_rays: usize,
    /// Saturated returns bloom into their neighbours and read short.
    pub blooming: bool,
    /// M_{sensor(0),sensor(t)}: the sensor `t` seconds after the frame's middle measurement;
    /// `None` for a still sensor.
    pub motion: Option<&'f dyn Fn(f64) -> Isometry3<f64>>,
}

/// Sub-returns farther apart than this (m) are separate echoes, not one mixed pulse [est.: a
/// few-nanosecond pulse is about a metre long out and back].
pub const PULSE_M: f64 = 0.5;

/// [`simulate`] with the error budget's LiDAR effects (see [`ScanEffects`]); with the default
/// effects the same cloud, byte for byte.
pub fn simulate_with(
    model: &LidarModel,
    scene: &LidarScene,
    world_from_sensor: &Isometry3<f64>,
    effects: &ScanEffects,
    seed: u64,
) -> Result<LidarFrame, RenderError> {
    model.validate()?;
    if let Some(a) = scene.ground_albedo {
        check("ground-albedo", a, 0.0, 1.0, "0..=1")?;
    }
    for t in &scene.targets {
        check("slab-albedo", t.slab_albedo, 0.0, 1.0, "0..=1")?;
        check("slab-depth-m", t.depth_m, 0.0, 100.0, "0..=100 m")?;
        for h in t.half_extent_m {
            check("slab-half-extent-m", h, 1e-4, 100.0, "1e-4..=100 m")?;
        }
    }
    let prepared = Prepared::new(scene);
    let sensor_from_world = world_from_sensor.inverse();
    let (beams, columns) = model.grid();
    let mut rng = seeded(seed, 0x11DA5);
    let mut gauss = super::Gaussian::new(seed, 0x11DA6);
    let mut points = Vec::with_capacity(beams * columns);
    let mut truths = Vec::with_capacity(beams * columns);
    let mut on_target = vec![0usize; scene.targets.len()];
    let n = model.beam_origin_m;
    let tan_halo = model.halo_deg.to_radians().tan();
    let footprint = (effects.footprint_rays > 0 || effects.blooming)
        .then(|| Footprint::new(effects.footprint_rays));
    let frame_s = columns as f64 * model.rate_hz;
    // Per measurement with blooming: its clipped and unclipped signal and measured range.
    let mut signals = Vec::new();
    for beam in 0..beams {
        for m in 0..columns {
            let (o_s, d_s) = model.ray(beam, m);
            let moved;
            let world_from_sensor = match effects.motion {
                Some(at) => {
                    moved = world_from_sensor * at((m as f64 - columns as f64 / 2.0) / frame_s);
                    &moved
                }
                None => world_from_sensor,
            };
            let origin = world_from_sensor * o_s;
            let dir = world_from_sensor * d_s;
            let mut cell = (0.0, 0.0, 0.0);
            let none = |range_m| {
                (
                    CloudPoint::no_return(beam as u16),
                    PointTruth {
                        hit: HitKind::None,
                        range_m,
                        retro: false,
                        halo: false,
                    },
                )
            };
            let max_t = model.max_range_m - n;
            let (point, truth) = match prepared.cast(&origin, &dir, max_t) {
                None => none(0.0),
                Some(hit) => {
                    let range = hit.t + n;
                    let shot = match &footprint {
                        None => shade(
                            model,
                            &prepared,
                            &hit,
                            range,
                            range * tan_halo,
                            &mut rng,
                            &mut gauss,
                        ),
                        Some(f) => {
                            let spin = world_from_sensor.rotation * Vector3::z();
                            let (shot, unclipped) = f.shade(
                                model,
                                &prepared,
                                (&origin, &dir, &spin),
                                (&hit, range, max_t),
                                effects.blooming,
                                &mut gauss,
                            );
                            if let Some(s) = &shot {
                                cell = (unclipped.min(model.saturation), unclipped, s.0);
                            }
                            shot
                        }
                    };
                    match shot {
                        None => none(range),
                        Some((measured, intensity, reflectivity, retro, halo)) => {
                            if let (HitKind::Target(i), Some(_)) = (hit.kind, hit.face) {
                                on_target[i] += 1;
                            }
                            let p = o_s + (measured - n) * d_s;
                            (
                                CloudPoint {
                                    position: [p.x as f32, p.y as f32, p.z as f32],
                                    intensity: intensity as f32,
                                    ring: beam as u16,
                                    reflectivity,
                                },
                                PointTruth {
                                    hit: hit.kind,
                                    range_m: range,
                                    retro,
                                    halo,
                                },
                            )
                        }
                    }
                }
            };
            points.push(point);
            truths.push(truth);
            if effects.blooming {
                signals.push(cell);
            }
        }
    }
    if effects.blooming && !matches!(model.pattern, ScanPattern::Band { .. }) {
        bloom(model, &signals, &mut points, &mut truths, &mut gauss);
    }
    let mut markers = Vec::new();
    for (i, t) in scene.targets.iter().enumerate() {
        let sensor_from_target = sensor_from_world * t.world_from_target;
        for (id, corners) in t.target.ids().into_iter().zip(t.target.corners_m()) {
            let cx = corners.iter().map(|p| p.x).sum::<f64>() / 4.0;
            let cy = corners.iter().map(|p| p.y).sum::<f64>() / 4.0;
            markers.push(LidarMarkerTruth {
                id,
                target: i,
                sensor_from_marker: sensor_from_target * Isometry3::translation(cx, cy, 0.0),
                corners_m: corners.map(|p| sensor_from_target * Point3::new(p.x, p.y, 0.0)),
                points_on_target: on_target[i],
            });
        }
    }
    let spinning = model.pattern == ScanPattern::Spinning;
    let (points, truths, width, height) = if spinning || beams > 1 {
        (points, truths, columns, beams)
    } else {
        // A non-repetitive scanner's driver writes the returns only.
        let (p, t): (Vec<CloudPoint>, Vec<PointTruth>) = points
            .into_iter()
            .zip(truths)
            .filter(|(p, _)| p.is_return())
            .unzip();
        let n = p.len();
        (p, t, n, 1)
    };
    let ouster = model.intensity == IntensityScale::OusterSignal;
    Ok(LidarFrame {
        cloud: PointCloud {
            points,
            width,
            height,
            fields: Fields {
                ring: spinning,
                reflectivity: ouster,
            },
        },
        truth: LidarTruth {
            points: truths,
            markers,
        },
    })
}

/// The measured range, intensity, reflectivity, retro and halo flags of a hit, or `None` when
/// the return is too weak or out of the range window.
type Shot = Option<(f64, f64, u16, bool, bool)>;

/// The signal (counts, before clipping), whether it is the film's, and the 8-bit reflectivity
/// of a surface's response seen at incidence cos θ = `cos_i` with the range fall-off `fall`.
fn unclipped(resp: Response, cos_i: f64, fall: f64) -> (f64, bool, u16) {
    match resp {
        Response::Retro => {
            let g = retro_gain(cos_i.clamp(0.0, 1.0).acos());
            (
                RETRO_SIGNAL * g * fall,
                true,
                (101.0 + 154.0 * g).round() as u16,
            )
        }
        Response::Diffuse(rho) => (
            DIFFUSE_SIGNAL * rho * cos_i * fall,
            false,
            (100.0 * rho * cos_i).round() as u16,
        ),
    }
}

/// The measured range and the intensity's shot noise of a return of clipped signal `signal`
/// at true range `range` read `bias` long, or `None` when too weak or out of the range window.
fn measure(
    model: &LidarModel,
    range: f64,
    bias: f64,
    signal: f64,
    gauss: &mut super::Gaussian,
) -> Option<(f64, f64)> {
    let snr = signal / NOISE_FLOOR;
    if snr < MIN_SNR {
        return None;
    }
    let noise = if model.noise { 1.0 } else { 0.0 };
    let sigma = model.sigma_at(snr) * noise;
    let mut measured = range + bias + sigma * gauss.sample();
    if model.range_quantum_m > 0.0 {
        measured = (measured / model.range_quantum_m).round() * model.range_quantum_m;
    }
    if measured < model.min_range_m || measured > model.max_range_m {
        return None;
    }
    Some((measured, noise * signal.sqrt() * gauss.sample()))
}

fn shade(
    model: &LidarModel,
    prepared: &Prepared,
    hit: &Hit,
    range: f64,
    halo_m: f64,
    rng: &mut ChaCha8Rng,
    gauss: &mut super::Gaussian,
) -> Shot {
    let (resp, near_film) = prepared.response(hit, halo_m);
    let fall = (NEAR_FIELD_M / range).powi(2).min(1.0);
    let cos_i = hit.cos_incidence;
    let (signal, retro, reflectivity) = unclipped(resp, cos_i, fall);
    let mut halo = false;
    let (mut signal, mut bias, mut reflectivity) = (signal, 0.0, reflectivity);
    if retro {
        bias = model.retro_range_bias_m;
    } else if near_film && unit(rng) < model.halo_probability {
        halo = true;
        signal = model.saturation * (0.2 + 0.3 * unit(rng));
        bias = model.retro_range_bias_m;
        reflectivity = 101;
    }
    let signal = signal.min(model.saturation);
    let (measured, shot) = measure(model, range, bias, signal, gauss)?;
    let intensity = match model.intensity {
        IntensityScale::OusterSignal => (signal + shot).clamp(0.0, model.saturation),
        // The calibrated value: the diffuse surface's albedo × cos θ on 0..=diffuse_max, the
        // film's gain above it, with the signal's relative shot noise.
        IntensityScale::Reflectivity { diffuse_max } => {
            let value = if retro || halo {
                let g = if halo {
                    signal / model.saturation
                } else {
                    retro_gain(cos_i.clamp(0.0, 1.0).acos())
                };
                diffuse_max + 1.0 + (254.0 - diffuse_max) * g.clamp(0.0, 1.0)
            } else {
                match resp {
                    Response::Diffuse(rho) => (diffuse_max * rho * cos_i).min(diffuse_max),
                    Response::Retro => diffuse_max,
                }
            };
            (value * (1.0 + shot / signal)).clamp(0.0, 255.0)
        }
    };
    Some((
        measured,
        intensity.round(),
        reflectivity,
        retro || halo,
        halo,
    ))
}

/// The intensity a driver writes and the 8-bit reflectivity of a return of unclipped signal
/// `signal` (clipped `clipped`, shot noise `shot`) at `range` whatever mixed it: the film's
/// scale above the signal of a white diffuse surface, the albedo's below.
fn intensity_of(
    model: &LidarModel,
    signal: f64,
    clipped: f64,
    shot: f64,
    range: f64,
) -> (f64, u16) {
    let fall = (NEAR_FIELD_M / range).powi(2).min(1.0);
    let film = signal > DIFFUSE_SIGNAL * fall;
    let share = if film {
        (signal / (RETRO_SIGNAL * fall)).clamp(0.0, 1.0)
    } else {
        (signal / (DIFFUSE_SIGNAL * fall)).clamp(0.0, 1.0)
    };
    let scaled = |top: f64| {
        if film {
            top + 1.0 + (254.0 - top) * share
        } else {
            top * share
        }
    };
    let intensity = match model.intensity {
        IntensityScale::OusterSignal => (clipped + shot).clamp(0.0, model.saturation),
        IntensityScale::Reflectivity { diffuse_max } => {
            (scaled(diffuse_max) * (1.0 + shot / clipped)).clamp(0.0, 255.0)
        }
    };
    (intensity.round(), scaled(100.0).round() as u16)
}

/// The sampled footprint of [`ScanEffects`]: offsets (in FWHMs along and across the scan) and
/// weights (summing to 1).
struct Footprint {
    rays: Vec<(f64, f64, f64)>,
}

impl Footprint {
    fn new(rays: usize) -> Footprint {
        let n = rays.max(1);
        if n == 1 {
            return Footprint {
                rays: vec![(0.0, 0.0, 1.0)],
            };
        }
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let mut rays: Vec<(f64, f64, f64)> = (0..n)
            .map(|k| {
                let r = ((k as f64 + 0.5) / n as f64).sqrt();
                let a = k as f64 * golden;
                (
                    r * a.cos(),
                    r * a.sin(),
                    (-4.0 * std::f64::consts::LN_2 * r * r).exp(),
                )
            })
            .collect();
        let total: f64 = rays.iter().map(|r| r.2).sum();
        for r in &mut rays {
            r.2 /= total;
        }
        Footprint { rays }
    }

    /// The footprint's return around the beam `(origin, dir)` (world frame; `spin` the
    /// sensor's spin axis, across the scan) whose axis gave `central` at `range`: the shot
    /// and its unclipped signal.
    fn shade(
        &self,
        model: &LidarModel,
        prepared: &Prepared,
        (origin, dir, spin): (&Point3<f64>, &Vector3<f64>, &Vector3<f64>),
        (central, range, max_t): (&Hit, f64, f64),
        blooming: bool,
        gauss: &mut super::Gaussian,
    ) -> (Shot, f64) {
        let [along, across] = model.beam.fwhm_rad(range);
        let dir = dir.normalize();
        let h = spin.cross(&dir);
        let h = if h.norm() > 1e-9 {
            h.normalize()
        } else {
            dir.cross(&Vector3::x()).normalize()
        };
        let v = dir.cross(&h);
        let reach = along.max(across) * range + 0.01;
        let central_only = [(0.0, 0.0, 1.0)];
        let rays: &[(f64, f64, f64)] = if prepared.near_target(origin, &dir, range, reach) {
            &self.rays
        } else {
            // Nothing but the ground within the footprint: its mix is the axis's return.
            &central_only
        };
        let n = model.beam_origin_m;
        let mut returns: Vec<(f64, f64, f64, bool)> = Vec::with_capacity(rays.len());
        for &(a, b, w) in rays {
            let sub = if a == 0.0 && b == 0.0 {
                Some(*central)
            } else {
                prepared.cast(origin, &(dir + h * (a * along) + v * (b * across)), max_t)
            };
            let Some(hit) = sub else { continue };
            let r = hit.t + n;
            let (resp, _) = prepared.response(&hit, 0.0);
            let fall = (NEAR_FIELD_M / r).powi(2).min(1.0);
            let (s, retro, _) = unclipped(resp, hit.cos_incidence, fall);
            returns.push((w * s, r, w, retro));
        }
        let Some(strongest) = returns
            .iter()
            .map(|r| (r.0, r.1))
            .max_by(|a, b| a.0.total_cmp(&b.0))
        else {
            return (None, 0.0);
        };
        let (mut signal, mut weighted, mut film) = (0.0, 0.0, 0.0);
        for &(s, r, _, retro) in returns
            .iter()
            .filter(|r| (r.1 - strongest.1).abs() <= PULSE_M)
        {
            signal += s;
            weighted += s * r;
            if retro {
                film += s;
            }
        }
        if signal <= 0.0 {
            return (None, 0.0);
        }
        let mixed_range = weighted / signal;
        let retro = film >= 0.5 * signal;
        let mut bias = if retro { model.retro_range_bias_m } else { 0.0 };
        if blooming && signal > model.saturation {
            bias -= model.beam.walk_m * (signal / model.saturation).ln();
        }
        let clipped = signal.min(model.saturation);
        let Some((measured, shot)) = measure(model, mixed_range, bias, clipped, gauss) else {
            return (None, signal);
        };
        let (intensity, reflectivity) = intensity_of(model, signal, clipped, shot, mixed_range);
        let halo = film > 0.0 && !matches!(prepared.response(central, 0.0).0, Response::Retro);
        (
            Some((measured, intensity, reflectivity, retro || halo, halo)),
            signal,
        )
    }
}

/// Blooming ([`ScanEffects`]): every measurement whose neighbour's saturated return spills
/// more signal into it than its own return has becomes a ghost at that return's range.
/// `signals` holds per measurement its clipped and unclipped signal and measured range.
fn bloom(
    model: &LidarModel,
    signals: &[(f64, f64, f64)],
    points: &mut [CloudPoint],
    truths: &mut [PointTruth],
    gauss: &mut super::Gaussian,
) {
    let (beams, columns) = model.grid();
    let spinning = model.pattern == ScanPattern::Spinning;
    let [along, across] = model.beam.crosstalk;
    let mut ghosts = Vec::new();
    for b in 0..beams {
        for m in 0..columns {
            let mut neighbours = Vec::with_capacity(4);
            for dm in [-1i64, 1] {
                let c = m as i64 + dm;
                if spinning || (0..columns as i64).contains(&c) {
                    neighbours.push((b, c.rem_euclid(columns as i64) as usize, along));
                }
            }
            if spinning {
                for nb in [b.wrapping_sub(1), b + 1] {
                    if nb < beams {
                        // The adjacent beam's measurement that looks the same way.
                        let shift = (model.azimuths_deg[nb] - model.azimuths_deg[b])
                            * columns as f64
                            / 360.0;
                        let c = (m as i64 + shift.round() as i64).rem_euclid(columns as i64);
                        neighbours.push((nb, c as usize, across));
                    }
                }
            }
            let own = signals[b * columns + m].0;
            let source = neighbours
                .iter()
                .map(|&(nb, c, share)| (signals[nb * columns + c], share))
                .filter(|(s, _)| s.1 > model.saturation)
                .map(|(s, share)| (share * s.1, s.2))
                .max_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((spill, range)) = source
                && spill > own
                && spill / NOISE_FLOOR >= MIN_SNR
            {
                ghosts.push((b, m, spill, range));
            }
        }
    }
    let noise = if model.noise { 1.0 } else { 0.0 };
    for (b, m, spill, range) in ghosts {
        let (o, d) = model.ray(b, m);
        let p = o + (range - model.beam_origin_m) * d;
        let clipped = spill.min(model.saturation);
        let shot = noise * clipped.sqrt() * gauss.sample();
        let (intensity, reflectivity) = intensity_of(model, spill, clipped, shot, range);
        let j = b * columns + m;
        points[j] = CloudPoint {
            position: [p.x as f32, p.y as f32, p.z as f32],
            intensity: intensity as f32,
            ring: b as u16,
            reflectivity,
        };
        truths[j].retro = true;
        truths[j].halo = true;
    }
}

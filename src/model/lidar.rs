//! A LiDAR as a sensor model: its scan pattern (beam table, columns, or Livox's
//! non-repetitive patterns), intensity convention, ranges and noise figures, and the geometry
//! of its rays. The simulator ([`crate::simulation::render::lidar`]) scans scenes with it; the
//! detector ([`crate::sensing::lidar`]) reads from it how densely a marker is sampled at a
//! given pose. The catalogue of real models is [`crate::model::lidar_sensors`].

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// The OS1-64's 64 beam elevations (degrees, top beam first) from a real uniform-spacing unit's
/// calibration: +21.02° to −21.41° (SENSORS.md), evenly spaced.
pub fn os1_64_altitudes_deg() -> Vec<f64> {
    let (top, bottom) = (21.02, -21.41);
    (0..64)
        .map(|i| top + (bottom - top) * i as f64 / 63.0)
        .collect()
}

/// The OS1-64's per-beam azimuth offsets (degrees): alternating +1.4° / −4.2° (SENSORS.md).
pub fn os1_64_azimuths_deg() -> Vec<f64> {
    (0..64)
        .map(|i| if i % 2 == 0 { 1.4 } else { -4.2 })
        .collect()
}

/// How the beams sweep the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScanPattern {
    /// A spinning head: every beam of `altitudes_deg` fires at `columns` encoder angles per
    /// rotation; the cloud is organised (rows = beams, top first; columns = measurements).
    Spinning,
    /// Livox's non-repetitive rosette (Avia, Mid-40/70: two counter-rotating Risley prisms):
    /// point k at time t = k / point rate + `phase_s` has the direction
    /// ((cos 2π f₁t + cos 2π f₂t)/2 · `half_fov_deg`[0], (sin 2π f₁t + sin 2π f₂t)/2 ·
    /// `half_fov_deg`[1]) off the forward axis (horizontal, vertical). The cloud is
    /// unorganised (no rings), without the no-return points, as Livox's drivers write it.
    Rosette {
        /// Half fields of view, horizontal and vertical (degrees).
        half_fov_deg: [f64; 2],
        /// The prisms' rotation rates f₁, f₂ (Hz; opposite signs) [est.].
        prism_hz: [f64; 2],
        /// Points per frame.
        points: usize,
        /// Start time of the frame in the pattern (s): successive frames differ.
        phase_s: f64,
    },
    /// A non-repetitive 360° band (Livox Mid-360): point k has the azimuth 2π·frac(k a₁ + p)
    /// and the elevation lo + (hi − lo)·frac(k a₂ + p) (the R2 low-discrepancy sequence,
    /// a₁ = 1/g, a₂ = 1/g², g = 1.3247… the plastic number; p = `phase`) [est.: the real head's
    /// pattern is denser at some elevations; this spreads the datasheet's point rate evenly].
    /// Unorganised, no-return points dropped.
    Band {
        /// Lowest and highest elevation (degrees).
        elevation_deg: [f64; 2],
        /// Points per frame.
        points: usize,
        /// Offset in the sequence (successive frames differ).
        phase: f64,
    },
}

/// What a cloud's `intensity` holds, as the sensor's driver writes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntensityScale {
    /// Ouster's `signal` (photon counts, u16): retroreflectors saturate (~6000 here), ordinary
    /// surfaces 0–1000; the `reflectivity` field holds the calibrated 8-bit value (0–100
    /// diffuse, 101–255 retroreflective [est.]).
    OusterSignal,
    /// A calibrated 8-bit reflectivity: diffuse surfaces 0..=`diffuse_max` (albedo 0–100 %),
    /// retroreflectors above it up to 255. Velodyne (`intensity`, 0–100 diffuse, 101–255
    /// retroreflective: VLP-16 / HDL-32E user manuals, "calibrated reflectivity"), Hesai
    /// (`intensity`, "reflectivity in percentage, 0 to 255 %": Pandar XT32 user manual),
    /// Livox (`reflectivity` / `intensity`, 0–150 diffuse, 151–255 retroreflective: Livox SDK
    /// protocol).
    Reflectivity {
        /// The top of the diffuse range (100 or 150).
        diffuse_max: f64,
    },
}

/// A LiDAR: a spinning multi-beam head (Ouster, Velodyne, Hesai) or a non-repetitive scanner
/// (Livox). The catalogue of real models is [`super::lidar_sensors`]; the default constructor
/// is the OS1-64.
#[derive(Debug, Clone, PartialEq)]
pub struct LidarModel {
    /// The model's name (e.g. "Ouster OS1-64"), written in the truth.
    pub name: String,
    /// How the beams sweep the scene.
    pub pattern: ScanPattern,
    /// What `intensity` holds.
    pub intensity: IntensityScale,
    /// Beam elevations φ (degrees), row order (top first); spinning heads only.
    pub altitudes_deg: Vec<f64>,
    /// Beam azimuth offsets θ (degrees), one per beam.
    pub azimuths_deg: Vec<f64>,
    /// Measurements per rotation (spinning): Ouster 512, 1024 or 2048; others their one mode at
    /// `rate_hz` (`column_modes`).
    pub columns: usize,
    /// The column counts the head offers (empty: any from 16 to 8192).
    pub column_modes: Vec<usize>,
    /// Most measurements per second per beam (Ouster 20 480: 2048 columns only at 10 Hz).
    pub max_columns_per_s: f64,
    /// Rotation (frame) rate (Hz).
    pub rate_hz: f64,
    /// The frame rates offered.
    pub rate_modes: Vec<f64>,
    /// 1σ range noise at high signal (m); the SNR dependence is the OS1's data sheet's, scaled
    /// to it.
    pub range_sigma_m: f64,
    /// Beam-origin offset n (m).
    pub beam_origin_m: f64,
    /// Height of the lidar frame above the sensor frame's origin (m).
    pub lidar_origin_z_m: f64,
    /// No return closer than this (m).
    pub min_range_m: f64,
    /// No return farther than this (m).
    pub max_range_m: f64,
    /// Range resolution (m).
    pub range_quantum_m: f64,
    /// Saturation of the signal (counts).
    pub saturation: f64,
    /// Range bias on retroreflective returns (m, positive = reads long) [est.].
    pub retro_range_bias_m: f64,
    /// Angular radius of the halo around retroreflective film (degrees) [est.].
    pub halo_deg: f64,
    /// Probability that a beam inside the halo reports a bright point [est.].
    pub halo_probability: f64,
    /// Whether range and intensity noise are drawn (off: exact ranges before bias and
    /// quantisation, noise-free intensities; for geometry checks).
    pub noise: bool,
    /// The beam's footprint and the receiver's saturation artefacts, which the error budget's
    /// LiDAR term applies ([`crate::simulation::budget::LidarBeam`]).
    pub beam: BeamOptics,
}

/// A beam's footprint and what a saturating return does to the receiver (sources per model in
/// [`super::lidar_sensors`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamOptics {
    /// Full divergence at half maximum (mrad), along the scan (horizontal: about the sensor's
    /// z axis) and across it (vertical).
    pub divergence_mrad: [f64; 2],
    /// Beam diameter (FWHM) at the window (m): the footprint at range r is this plus r × the
    /// divergence.
    pub exit_m: f64,
    /// Share of a saturated return's signal (as it would be without clipping) that reaches the
    /// angularly adjacent measurement of the same beam, and the adjacent beam (blooming).
    pub crosstalk: [f64; 2],
    /// Range walk of a saturated return (m per natural log of its overdrive, the unclipped
    /// signal over the saturation): it reads short by this much per e-fold.
    pub walk_m: f64,
}

impl BeamOptics {
    /// The footprint's full width at half maximum (rad) along and across the scan at `range_m`.
    pub fn fwhm_rad(&self, range_m: f64) -> [f64; 2] {
        let r = range_m.max(0.05);
        self.divergence_mrad.map(|d| d * 1e-3 + self.exit_m / r)
    }
}

impl LidarModel {
    /// The OS1-64 with `columns` measurements per rotation at 10 Hz.
    pub fn os1_64(columns: usize) -> LidarModel {
        LidarModel {
            name: "Ouster OS1-64".into(),
            pattern: ScanPattern::Spinning,
            intensity: IntensityScale::OusterSignal,
            altitudes_deg: os1_64_altitudes_deg(),
            azimuths_deg: os1_64_azimuths_deg(),
            columns,
            column_modes: vec![512, 1024, 2048],
            max_columns_per_s: 20480.0,
            rate_hz: 10.0,
            rate_modes: vec![10.0, 20.0],
            range_sigma_m: 0.015,
            beam_origin_m: 0.015806,
            lidar_origin_z_m: 0.03618,
            min_range_m: 0.8,
            max_range_m: 120.0,
            range_quantum_m: 0.003,
            saturation: 6000.0,
            retro_range_bias_m: 0.005,
            halo_deg: 0.35,
            halo_probability: 0.5,
            noise: true,
            beam: BeamOptics {
                divergence_mrad: [3.1, 3.1],
                exit_m: 0.01,
                crosstalk: [0.1, 0.1],
                walk_m: 0.005,
            },
        }
    }

    /// The same sensor with its 64 beams spread uniformly over ±`half_fov_deg` (e.g. 16.6 for
    /// older units, 21.2 for the default).
    pub fn with_uniform_fov(mut self, half_fov_deg: f64) -> LidarModel {
        let n = self.altitudes_deg.len().max(2);
        self.altitudes_deg = (0..n)
            .map(|i| half_fov_deg - 2.0 * half_fov_deg * i as f64 / (n - 1) as f64)
            .collect();
        self
    }

    /// The beams (rows) and measurements (columns) of one frame: a spinning head's beams ×
    /// columns; a non-repetitive scanner's 1 × points.
    pub fn grid(&self) -> (usize, usize) {
        match self.pattern {
            ScanPattern::Spinning => (self.altitudes_deg.len(), self.columns),
            ScanPattern::Rosette { points, .. } | ScanPattern::Band { points, .. } => (1, points),
        }
    }

    /// Whether a point (sensor frame) lies inside the field of view, `margin_deg` within its
    /// edges: between the outermost beams (spinning), inside the rosette's ellipse, or within
    /// the band's elevations. A marker is wholly seen when its quiet zone's corners are.
    pub fn in_view(&self, p: &Point3<f64>, margin_deg: f64) -> bool {
        // Seen from the lidar frame's origin (36 mm above the sensor frame's on an Ouster: 2°
        // at 1 m).
        let z = p.z - self.lidar_origin_z_m;
        let elevation = z.atan2(p.x.hypot(p.y)).to_degrees();
        match self.pattern {
            ScanPattern::Spinning => {
                let (top, bottom) = self
                    .altitudes_deg
                    .iter()
                    .fold((f64::MIN, f64::MAX), |(t, b), &a| (t.max(a), b.min(a)));
                elevation < top - margin_deg && elevation > bottom + margin_deg
            }
            ScanPattern::Rosette { half_fov_deg, .. } => {
                if p.x <= 0.0 {
                    return false;
                }
                let h = p.y.atan2(p.x).to_degrees() / (half_fov_deg[0] - margin_deg).max(1e-3);
                let v = p.z.atan2(p.x).to_degrees() / (half_fov_deg[1] - margin_deg).max(1e-3);
                h * h + v * v < 1.0
            }
            ScanPattern::Band { elevation_deg, .. } => {
                elevation > elevation_deg[0] + margin_deg
                    && elevation < elevation_deg[1] - margin_deg
            }
        }
    }

    /// The angle between neighbouring beams (degrees): a spinning head's mean spacing; 0 for
    /// the non-repetitive scanners.
    pub fn beam_spacing_deg(&self) -> f64 {
        let n = self.altitudes_deg.len();
        if self.pattern != ScanPattern::Spinning || n < 2 {
            return 0.0;
        }
        let (top, bottom) = self
            .altitudes_deg
            .iter()
            .fold((f64::MIN, f64::MAX), |(t, b), &a| (t.max(a), b.min(a)));
        (top - bottom) / (n - 1) as f64
    }

    fn sensor_from_lidar(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(0.0, 0.0, self.lidar_origin_z_m),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
        )
    }

    /// Beam origin and unit direction in the sensor frame of (beam, measurement).
    pub fn ray(&self, beam: usize, measurement: usize) -> (Point3<f64>, Vector3<f64>) {
        match self.pattern {
            ScanPattern::Spinning => {}
            ScanPattern::Rosette {
                half_fov_deg,
                prism_hz,
                phase_s,
                ..
            } => {
                let rate = self.rate_hz * self.grid().1 as f64;
                let t = phase_s + measurement as f64 / rate;
                let (a, b) = (
                    std::f64::consts::TAU * prism_hz[0] * t,
                    std::f64::consts::TAU * prism_hz[1] * t,
                );
                let h = (0.5 * (a.cos() + b.cos()) * half_fov_deg[0]).to_radians();
                let v = (0.5 * (a.sin() + b.sin()) * half_fov_deg[1]).to_radians();
                // Horizontal off-axis angle to the left (+y), vertical up (+z).
                let dir = Vector3::new(1.0, h.tan(), v.tan()).normalize();
                return (Point3::origin(), dir);
            }
            ScanPattern::Band {
                elevation_deg,
                phase,
                ..
            } => {
                const G: f64 = 1.324_717_957_244_746;
                let k = measurement as f64;
                let az = std::f64::consts::TAU * (k / G + phase).fract();
                let el = (elevation_deg[0]
                    + (elevation_deg[1] - elevation_deg[0]) * (k / (G * G) + phase).fract())
                .to_radians();
                let dir = Vector3::new(az.cos() * el.cos(), az.sin() * el.cos(), el.sin());
                return (Point3::origin(), dir);
            }
        }
        let enc = std::f64::consts::TAU * (1.0 - measurement as f64 / self.columns as f64);
        let az = enc + self.azimuths_deg[beam].to_radians();
        let phi = self.altitudes_deg[beam].to_radians();
        let n = self.beam_origin_m;
        let origin = Point3::new(n * enc.cos(), n * enc.sin(), 0.0);
        let dir = Vector3::new(az.cos() * phi.cos(), az.sin() * phi.cos(), phi.sin());
        let s = self.sensor_from_lidar();
        (s * origin, s * dir)
    }
}

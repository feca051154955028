//! The heat physics of the ArTuga stack: steady-state surface temperatures of cork, aluminium
//! and tape on a heated bed in still air, what a thermal camera reads from each (emissivity),
//! the cork's settling time, and the radiometric counts of our 16-bit frames.
//!
//! A one-dimensional model: each layer conducts heat up from the bed (conductance k / L, in
//! series) and the top face loses it by natural convection to still air (h = 12 W/m²·K); a
//! camera calibrated for emissivity 1 reads T_app⁴ = ε T⁴ + (1 − ε) T_amb⁴. Constants and their
//! ranges are from `SENSORS.md`. The design-rule check ([`crate::designs::artuga::drc`]) and the
//! thermal renderer ([`crate::simulation::render::thermal`]) both use it.

use serde::Serialize;

/// Thermal conductivity of cork (W/m·K).
pub const CORK_CONDUCTIVITY: f64 = 0.04;
/// Natural-convection coefficient from the plate to still air (W/m²·K; 10–15 in SENSORS.md).
pub const CONVECTION_COEFFICIENT: f64 = 12.0;
/// Emissivity of bare aluminium (0.03–0.09 in SENSORS.md).
pub const ALUMINIUM_EMISSIVITY: f64 = 0.05;
/// LWIR emissivity of the retroreflective tape (0.92–0.96 in SENSORS.md).
pub const TAPE_EMISSIVITY: f64 = 0.95;
/// LWIR emissivity of the cork's matte black paint (0.92–0.96 in SENSORS.md).
pub const PAINT_EMISSIVITY: f64 = 0.95;
/// Thermal conductivity of the aluminium plate (W/m·K): 6061-T6, 167 [est.; pure aluminium 237,
/// 5xxx alloys ~120–140].
pub const ALUMINIUM_CONDUCTIVITY: f64 = 167.0;
/// Thermal conductivity of the retroreflective tape (W/m·K): polymer film and acrylic adhesive
/// [est., 0.15–0.25].
pub const TAPE_CONDUCTIVITY: f64 = 0.2;
/// Thermal diffusivity of cork (m²/s; ~9 × 10⁻⁸ in SENSORS.md).
pub const CORK_DIFFUSIVITY: f64 = 9e-8;
/// The thicknesses [`ThermalScene::for_kit`](crate::simulation::render::thermal::ThermalScene::for_kit) assumes for the aluminium and the tape (mm), which
/// a [`KitTarget`](crate::simulation::render::KitTarget) does not carry: the kit's defaults (6 mm, 0.2 mm).
pub const DEFAULT_ALUMINIUM_TAPE_MM: (f64, f64) = (6.0, 0.2);
/// Radiometric counts per kelvin of [`ThermalOutput::Radiometric16`](crate::simulation::render::thermal::ThermalOutput::Radiometric16).
pub const COUNTS_PER_KELVIN: f64 = 100.0;

/// Steady-state temperature (°C) of the top of a cork layer `cork_thickness_mm` thick on a bed
/// at `bed_c`, in still air at `ambient_c` (see the module doc).
///
/// ```
/// let t = artuga::model::heat::cork_surface_c(90.0, 20.0, 6.0);
/// assert!((t - 45.0).abs() < 0.1);
/// ```
pub fn cork_surface_c(bed_c: f64, ambient_c: f64, cork_thickness_mm: f64) -> f64 {
    let conductance = CORK_CONDUCTIVITY / (cork_thickness_mm.max(1e-6) / 1000.0);
    ambient_c + (bed_c - ambient_c) * conductance / (conductance + CONVECTION_COEFFICIENT)
}

/// The steady-state temperature (°C) of the top of `layers` — (thickness mm, conductivity
/// W/m·K) in series — on a bed at `bed_c` in still air at `ambient_c`.
fn surface_c(bed_c: f64, ambient_c: f64, layers: &[(f64, f64)]) -> f64 {
    let resistance: f64 = layers.iter().map(|(mm, k)| mm.max(1e-6) / 1000.0 / k).sum();
    let conductance = 1.0 / resistance;
    ambient_c + (bed_c - ambient_c) * conductance / (conductance + CONVECTION_COEFFICIENT)
}

/// The temperature (°C) a thermal camera calibrated for emissivity 1 reads from a grey body of
/// `emissivity` at `surface_c` that reflects surroundings at `ambient_c`:
/// T_app⁴ = ε T⁴ + (1 − ε) T_amb⁴ in kelvin (total radiance).
pub fn apparent_c(surface_c: f64, ambient_c: f64, emissivity: f64) -> f64 {
    let k = |c: f64| (c + 273.15).max(0.0).powi(4);
    (emissivity * k(surface_c) + (1.0 - emissivity) * k(ambient_c)).powf(0.25) - 273.15
}

/// The steady-state thermal appearance of an ArTuga stack (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThermalPrediction {
    /// Bed set-point (°C).
    pub bed_c: f64,
    /// Still air and surroundings (°C).
    pub ambient_c: f64,
    /// True temperature of the cork's top face (°C).
    pub cork_surface_c: f64,
    /// True temperature of the aluminium's top face under the tape (°C).
    pub aluminium_top_c: f64,
    /// True temperature of the tape's top face (°C).
    pub tape_surface_c: f64,
    /// What the camera reads on the tape (°C): the marker's hot cells.
    pub tape_apparent_c: f64,
    /// What the camera reads on the painted cork (°C): the marker's cold cells.
    pub cork_apparent_c: f64,
    /// What the camera reads on bare aluminium (°C; tape inset, uncovered pieces).
    pub bare_aluminium_apparent_c: f64,
    /// Thermal contrast: tape minus cork as read (K).
    pub contrast_k: f64,
    /// Time for the cork surface to come within 5 % of steady state after the bed reaches its
    /// set-point (s).
    pub settle_s: f64,
}

/// The steady-state thermal appearance of a stack of `cork_mm` cork and `aluminium_mm`
/// aluminium under `tape_mm` tape on a bed at `bed_c` in still air at `ambient_c`.
///
/// ```
/// let p = artuga::model::heat::predict(90.0, 20.0, 6.0, 6.0, 0.2);
/// assert!((p.cork_surface_c - 45.0).abs() < 0.1);
/// assert!((90.0 - p.aluminium_top_c) < 0.05);
/// assert!((p.contrast_k - 42.5).abs() < 0.5);
/// ```
pub fn predict(
    bed_c: f64,
    ambient_c: f64,
    cork_mm: f64,
    aluminium_mm: f64,
    tape_mm: f64,
) -> ThermalPrediction {
    let cork_surface = cork_surface_c(bed_c, ambient_c, cork_mm);
    let aluminium_top = surface_c(bed_c, ambient_c, &[(aluminium_mm, ALUMINIUM_CONDUCTIVITY)]);
    let tape_surface = surface_c(
        bed_c,
        ambient_c,
        &[
            (aluminium_mm, ALUMINIUM_CONDUCTIVITY),
            (tape_mm, TAPE_CONDUCTIVITY),
        ],
    );
    let tape = apparent_c(tape_surface, ambient_c, TAPE_EMISSIVITY);
    let cork = apparent_c(cork_surface, ambient_c, PAINT_EMISSIVITY);
    ThermalPrediction {
        bed_c,
        ambient_c,
        cork_surface_c: cork_surface,
        aluminium_top_c: aluminium_top,
        tape_surface_c: tape_surface,
        tape_apparent_c: tape,
        cork_apparent_c: cork,
        bare_aluminium_apparent_c: apparent_c(aluminium_top, ambient_c, ALUMINIUM_EMISSIVITY),
        contrast_k: tape - cork,
        settle_s: cork_settle_s(cork_mm),
    }
}

/// Time (s) for the top of a `cork_mm` cork layer to come within 5 % of its steady state:
/// 3 τ of the slowest mode, τ = L² / (α λ₁²), λ₁ ∈ (π/2, π) the root of λ cot λ = −hL/k.
pub fn cork_settle_s(cork_mm: f64) -> f64 {
    let l = cork_mm.max(1e-6) / 1000.0;
    let biot = CONVECTION_COEFFICIENT * l / CORK_CONDUCTIVITY;
    let f = |x: f64| x * x.cos() / x.sin() + biot;
    let (mut lo, mut hi) = (std::f64::consts::FRAC_PI_2, std::f64::consts::PI - 1e-12);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let lambda = 0.5 * (lo + hi);
    3.0 * l * l / (CORK_DIFFUSIVITY * lambda * lambda)
}

/// The temperature (°C) of a 16-bit radiometric count.
pub fn counts_to_celsius(counts: u16) -> f64 {
    f64::from(counts) / COUNTS_PER_KELVIN - 273.15
}

//! The heat physics of the ArTuga stack: surface temperatures of cork, aluminium and tape on a
//! heated bed, in still air or outdoors ([`Conditions`]: wind, sun, time since the bed was
//! heated), what a thermal camera reads from each (emissivity), the cork's settling time, and
//! the radiometric counts of our 16-bit frames.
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
/// Wind's share of the convection coefficient (W/m²·K per m/s): McAdams' flat-plate
/// correlation h = 5.7 + 3.8 v (v < 5 m/s), whose still-air part our
/// [`CONVECTION_COEFFICIENT`] replaces [est.: the textbook wind correlation, ±30 %].
pub const WIND_CONVECTION_PER_M_S: f64 = 3.8;
/// Solar absorptance of the cork's matte black paint [est.: matte black paints 0.90–0.97].
pub const PAINT_SOLAR_ABSORPTANCE: f64 = 0.95;
/// Solar absorptance of white retroreflective tape [est.: white films 0.2–0.35].
pub const TAPE_SOLAR_ABSORPTANCE: f64 = 0.25;
/// Solar absorptance of bare aluminium [est.: 0.1–0.2 for mill-finish sheet].
pub const ALUMINIUM_SOLAR_ABSORPTANCE: f64 = 0.15;
/// How far sunlit ground rises above the air per W/m² of sunlight (K·m²/W) [est.: sunlit
/// concrete and asphalt run 15–25 K above the air at 1000 W/m²].
pub const GROUND_SUN_RISE: f64 = 0.02;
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
    surface_c(
        bed_c,
        ambient_c,
        &[(cork_thickness_mm, CORK_CONDUCTIVITY)],
        CONVECTION_COEFFICIENT,
        0.0,
    )
}

/// Where the stack stands: the wind over it, the sunlight on it and how long the bed has been
/// at its set-point. [`Conditions::still`] (no wind, no sun, steady state) is the lab's, the
/// one [`predict`] assumes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Conditions {
    /// Wind over the plate (m/s): h = [`CONVECTION_COEFFICIENT`] + [`WIND_CONVECTION_PER_M_S`] v.
    pub wind_m_s: f64,
    /// Sunlight on the plate (W/m²), absorbed at each top face by its solar absorptance.
    pub sun_w_m2: f64,
    /// Time since the bed reached its set-point (s); `None`: steady state. The cork's top
    /// approaches its steady temperature from the air's by its slowest mode, e^(−t/τ),
    /// τ = [`cork_settle_s`] / 3; aluminium and tape settle in under a second.
    pub heated_s: Option<f64>,
}

impl Conditions {
    /// Still air, no sun, steady state.
    pub fn still() -> Conditions {
        Conditions {
            wind_m_s: 0.0,
            sun_w_m2: 0.0,
            heated_s: None,
        }
    }

    /// The convection coefficient of the top faces (W/m²·K).
    pub fn convection(&self) -> f64 {
        CONVECTION_COEFFICIENT + WIND_CONVECTION_PER_M_S * self.wind_m_s.max(0.0)
    }

    /// The temperature (°C) of sunlit ground (what a thermal camera sees around the kit) in
    /// air at `ambient_c`.
    pub fn ground_c(&self, ambient_c: f64) -> f64 {
        ambient_c + GROUND_SUN_RISE * self.sun_w_m2.max(0.0)
    }
}

/// The steady-state temperature (°C) of the top of `layers` — (thickness mm, conductivity
/// W/m·K) in series — on a bed at `bed_c` in air at `ambient_c`, cooled by convection `h`
/// and absorbing `absorbed_w_m2` at its top: G (T_bed − T) + q = h (T − T_air).
fn surface_c(bed_c: f64, ambient_c: f64, layers: &[(f64, f64)], h: f64, absorbed_w_m2: f64) -> f64 {
    let resistance: f64 = layers.iter().map(|(mm, k)| mm.max(1e-6) / 1000.0 / k).sum();
    let conductance = 1.0 / resistance;
    ambient_c + ((bed_c - ambient_c) * conductance + absorbed_w_m2) / (conductance + h)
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
/// aluminium under `tape_mm` tape on a bed at `bed_c` in still air at `ambient_c`
/// ([`predict_in`] with [`Conditions::still`]).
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
    predict_in(
        bed_c,
        ambient_c,
        cork_mm,
        aluminium_mm,
        tape_mm,
        &Conditions::still(),
    )
}

/// The thermal appearance of the stack of [`predict`] in `conditions`: wind cools every top
/// face, sunlight warms each by its absorptance (the black cork most, so the contrast falls in
/// the sun), and a bed heated `heated_s` ago has cork still on its way up from the air's
/// temperature (more contrast early on).
///
/// ```
/// use artuga::model::heat::{Conditions, predict, predict_in};
/// let lab = predict(90.0, 20.0, 6.0, 6.0, 0.2);
/// let sun = Conditions { sun_w_m2: 900.0, ..Conditions::still() };
/// assert!(predict_in(90.0, 20.0, 6.0, 6.0, 0.2, &sun).contrast_k < lab.contrast_k / 2.0);
/// ```
pub fn predict_in(
    bed_c: f64,
    ambient_c: f64,
    cork_mm: f64,
    aluminium_mm: f64,
    tape_mm: f64,
    conditions: &Conditions,
) -> ThermalPrediction {
    let h = conditions.convection();
    let sun = conditions.sun_w_m2.max(0.0);
    let steady_cork = surface_c(
        bed_c,
        ambient_c,
        &[(cork_mm, CORK_CONDUCTIVITY)],
        h,
        PAINT_SOLAR_ABSORPTANCE * sun,
    );
    let cork_surface = match conditions.heated_s {
        Some(t) => {
            let tau = cork_settle_s(cork_mm) / 3.0;
            steady_cork - (steady_cork - ambient_c) * (-t.max(0.0) / tau).exp()
        }
        None => steady_cork,
    };
    let aluminium_top = surface_c(
        bed_c,
        ambient_c,
        &[(aluminium_mm, ALUMINIUM_CONDUCTIVITY)],
        h,
        ALUMINIUM_SOLAR_ABSORPTANCE * sun,
    );
    let tape_surface = surface_c(
        bed_c,
        ambient_c,
        &[
            (aluminium_mm, ALUMINIUM_CONDUCTIVITY),
            (tape_mm, TAPE_CONDUCTIVITY),
        ],
        h,
        TAPE_SOLAR_ABSORPTANCE * sun,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn outdoors(wind_m_s: f64, sun_w_m2: f64, heated_s: Option<f64>) -> ThermalPrediction {
        let c = Conditions {
            wind_m_s,
            sun_w_m2,
            heated_s,
        };
        predict_in(90.0, 20.0, 6.0, 6.0, 0.2, &c)
    }

    #[test]
    fn still_conditions_are_the_lab_prediction() {
        assert_eq!(outdoors(0.0, 0.0, None), predict(90.0, 20.0, 6.0, 6.0, 0.2));
    }

    #[test]
    fn wind_cools_the_cork_more_than_the_tape_so_the_contrast_grows() {
        let lab = outdoors(0.0, 0.0, None);
        let wind = outdoors(2.0, 0.0, None);
        // h = 12 + 3.8 × 2 = 19.6: cork top 20 + 70 × 6.67 / 26.27 = 37.8 °C.
        assert!((wind.cork_surface_c - 37.8).abs() < 0.1, "{wind:?}");
        assert!(lab.tape_surface_c - wind.tape_surface_c < 1.0);
        assert!(wind.contrast_k > lab.contrast_k + 5.0);
    }

    #[test]
    fn the_sun_warms_the_black_cork_and_the_contrast_falls() {
        let shade = outdoors(2.0, 0.0, None);
        let sun = outdoors(2.0, 900.0, None);
        // Cork: 20 + (70 × 6.67 + 0.95 × 900) / (6.67 + 19.6) = 70.3 °C.
        assert!((sun.cork_surface_c - 70.3).abs() < 0.2, "{sun:?}");
        // The tape, on aluminium at 965 W/m²K, rises by a fraction of a kelvin.
        assert!(sun.tape_surface_c - shade.tape_surface_c < 0.5);
        assert!(
            // The budget's docs quote these, rounded to the kelvin.
            (shade.contrast_k - 49.0).abs() < 0.5 && (sun.contrast_k - 18.0).abs() < 0.5,
            "{} {}",
            shade.contrast_k,
            sun.contrast_k
        );
        let ground = Conditions {
            sun_w_m2: 900.0,
            ..Conditions::still()
        };
        assert!((ground.ground_c(20.0) - 38.0).abs() < 1e-9);
    }

    #[test]
    fn a_bed_heated_a_moment_ago_has_cold_cork_and_the_most_contrast() {
        let steady = outdoors(2.0, 0.0, None);
        let early = outdoors(2.0, 0.0, Some(30.0));
        let later = outdoors(2.0, 0.0, Some(900.0));
        assert!(early.cork_surface_c < steady.cork_surface_c - 5.0);
        assert!(early.contrast_k > steady.contrast_k);
        assert!((later.cork_surface_c - steady.cork_surface_c).abs() < 1e-3);
        assert_eq!(outdoors(2.0, 0.0, Some(0.0)).cork_surface_c, 20.0);
    }
}

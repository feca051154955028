//! The thermal camera's scene model: surface temperatures of the ArTuga stack on its heated bed,
//! heat-diffusion blur that widens with the cork's thickness, NETD noise, and 8-bit display
//! (white-hot or black-hot) or 16-bit radiometric output.
//!
//! **Model** (constants from `SENSORS.md`, "Thermal appearance of the ArTuga stack"):
//! 1. *Temperatures*: taped aluminium reads the bed (`hot-c`; tape emissivity ~0.95), painted
//!    cork reads its top-surface temperature (`cold-c`), bare aluminium reads near ambient
//!    because its emissivity is ~0.05 (`aluminium-c`), the background reads `ambient-c`.
//!    A printed marker is treated as an ideally heated print: paper white hot, ink cold.
//!    [`cork_surface_c`] gives the steady-state cork surface: one-dimensional conduction
//!    through the cork (k = [`CORK_CONDUCTIVITY`]) in series with convection to the air
//!    (h = [`CONVECTION_COEFFICIENT`]): the surface rises by (k/L) / (k/L + h) of the bed's
//!    rise above ambient — 53 % for 3 mm, 36 % for 6 mm (contrast grows with thickness).
//!    [`ThermalScene::for_kit`] fills the temperatures from a kit this way.
//! 2. *Heat-diffusion blur*: heat spreads sideways in the cork over about one thickness, so
//!    edges blur by a gaussian of σ = `heat-spread` × cork thickness **on the plate** (default
//!    0.4 L: a 10–90 % edge width of ≈ 1.0 L). It is applied in the image with
//!    σ_px = σ · fx / z, z the depth of the target's centre: exact for frontal views, isotropic
//!    (ignoring foreshortening) for tilted ones. Combined with the optics' `blur-sigma-px` in
//!    quadrature, capped at 50 px.
//! 3. *Noise*: gaussian with σ = `netd-k` (kelvin; the Boson 640's NETD is < 0.04 K).
//! 4. *Output*: [`ThermalOutput::Display8`] maps `display-range-c` (default: the scene's
//!    temperatures ± 5 % of their span) linearly to 0..=255, hot bright ([`Palette::WhiteHot`])
//!    or dark ([`Palette::BlackHot`], exactly 255 − white-hot); [`ThermalOutput::Radiometric16`]
//!    writes kelvin × 100 (0.01 K per count, like FLIR's high-resolution TLinear mode), which
//!    no palette changes.

use super::{
    Background, Gaussian, Gray16, KitTarget, RenderError, RenderTruth, Renderer, Surface, Target,
    check, check_supersampling, gaussian_blur, truth,
};
use crate::camera::{Camera, CameraFromTarget};
use crate::image::Gray8;
use serde::{Deserialize, Serialize};

/// Thermal conductivity of cork (W/m·K).
pub const CORK_CONDUCTIVITY: f64 = 0.04;
/// Natural-convection coefficient from the plate to still air (W/m²·K; 10–15 in SENSORS.md).
pub const CONVECTION_COEFFICIENT: f64 = 12.0;
/// Emissivity of bare aluminium (0.03–0.09 in SENSORS.md).
pub const ALUMINIUM_EMISSIVITY: f64 = 0.05;
/// Radiometric counts per kelvin of [`ThermalOutput::Radiometric16`].
pub const COUNTS_PER_KELVIN: f64 = 100.0;

/// Steady-state temperature (°C) of the top of a cork layer `cork_thickness_mm` thick on a bed
/// at `bed_c`, in still air at `ambient_c` (see the module doc).
///
/// ```
/// let t = artuga::render::thermal::cork_surface_c(90.0, 20.0, 6.0);
/// assert!((t - 45.0).abs() < 0.1);
/// ```
pub fn cork_surface_c(bed_c: f64, ambient_c: f64, cork_thickness_mm: f64) -> f64 {
    let conductance = CORK_CONDUCTIVITY / (cork_thickness_mm.max(1e-6) / 1000.0);
    ambient_c + (bed_c - ambient_c) * conductance / (conductance + CONVECTION_COEFFICIENT)
}

/// The temperature (°C) of a 16-bit radiometric count.
pub fn counts_to_celsius(counts: u16) -> f64 {
    f64::from(counts) / COUNTS_PER_KELVIN - 273.15
}

/// How hot is shown in 8-bit output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Palette {
    /// Hot is bright (default).
    #[default]
    WhiteHot,
    /// Hot is dark.
    BlackHot,
}

/// The thermal image's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ThermalOutput {
    /// 8-bit display image through the palette (default).
    #[default]
    Display8,
    /// 16-bit radiometric image: kelvin × 100.
    Radiometric16,
}

/// A rendered thermal image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ThermalImage {
    /// 8-bit display image.
    Display(Gray8),
    /// 16-bit radiometric image (kelvin × 100).
    Radiometric(Gray16),
}

impl ThermalImage {
    /// PNG bytes (8- or 16-bit gray).
    pub fn to_png(&self) -> Vec<u8> {
        match self {
            ThermalImage::Display(g) => g.to_png(),
            ThermalImage::Radiometric(g) => g.to_png(),
        }
    }
}

/// The thermal scene (see the module doc for the model). The defaults are the ArTuga paper's
/// kit (6 mm cork on a 90 °C bed in 20 °C air, steady state) seen by an ideal camera: no optics
/// blur, no noise, 4 × 4 supersampling, 8-bit white-hot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "kebab-case", deny_unknown_fields)]
pub struct ThermalScene {
    /// Samples per pixel side. Default 4. Allowed 1..=16.
    pub supersampling: u32,
    /// Taped aluminium (and paper white), °C. Default 90. Allowed −100..=1000.
    pub hot_c: f64,
    /// Painted cork (and ink), °C. Default 45.0 ([`cork_surface_c`] of 90 °C, 20 °C, 6 mm).
    /// Allowed −100..=1000.
    pub cold_c: f64,
    /// Bare aluminium's apparent temperature, °C. Default 23.5 (ambient + 0.05 × the bed's
    /// rise). Allowed −100..=1000.
    pub aluminium_c: f64,
    /// Background, °C. Default 20. Allowed −100..=1000.
    pub ambient_c: f64,
    /// Cork thickness (mm) for the heat-diffusion blur. Default 6. Allowed 0..=100.
    pub cork_thickness_mm: f64,
    /// Lateral heat spread σ as a fraction of the cork thickness. Default 0.4. Allowed 0..=5.
    pub heat_spread: f64,
    /// Optics blur σ (px). Default 0. Allowed 0..=50.
    pub blur_sigma_px: f64,
    /// Noise-equivalent temperature difference (K, σ of the noise). Default 0. Allowed 0..=10.
    pub netd_k: f64,
    /// Output format. Default `display8`.
    pub output: ThermalOutput,
    /// 8-bit palette. Default `white-hot`.
    pub palette: Palette,
    /// Temperatures (°C) mapped to 0 and 255 in 8-bit output; `None` (default): the scene's
    /// temperatures ± 5 % of their span (at least 1 K).
    pub display_range_c: Option<[f64; 2]>,
}

impl Default for ThermalScene {
    fn default() -> ThermalScene {
        ThermalScene {
            supersampling: 4,
            hot_c: 90.0,
            cold_c: (cork_surface_c(90.0, 20.0, 6.0) * 10.0).round() / 10.0,
            aluminium_c: 20.0 + ALUMINIUM_EMISSIVITY * 70.0,
            ambient_c: 20.0,
            cork_thickness_mm: 6.0,
            heat_spread: 0.4,
            blur_sigma_px: 0.0,
            netd_k: 0.0,
            output: ThermalOutput::Display8,
            palette: Palette::WhiteHot,
            display_range_c: None,
        }
    }
}

impl ThermalScene {
    /// The default scene with the kit's bed temperature and cork thickness in `ambient_c` air:
    /// hot = bed, cold = [`cork_surface_c`], bare aluminium = ambient + 0.05 × the bed's rise.
    pub fn for_kit(kit: &KitTarget, ambient_c: f64) -> ThermalScene {
        let bed = kit.bed_temperature_c;
        let thickness_mm = kit.cork_thickness_m * 1000.0;
        ThermalScene {
            hot_c: bed,
            cold_c: cork_surface_c(bed, ambient_c, thickness_mm),
            aluminium_c: ambient_c + ALUMINIUM_EMISSIVITY * (bed - ambient_c),
            ambient_c,
            cork_thickness_mm: thickness_mm,
            ..ThermalScene::default()
        }
    }

    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), RenderError> {
        check_supersampling(self.supersampling)?;
        for (field, v) in [
            ("hot-c", self.hot_c),
            ("cold-c", self.cold_c),
            ("aluminium-c", self.aluminium_c),
            ("ambient-c", self.ambient_c),
        ] {
            check(field, v, -100.0, 1000.0, "-100..=1000 °C")?;
        }
        check(
            "cork-thickness-mm",
            self.cork_thickness_mm,
            0.0,
            100.0,
            "0..=100 mm",
        )?;
        check(
            "heat-spread",
            self.heat_spread,
            0.0,
            5.0,
            "0..=5 cork thicknesses",
        )?;
        check(
            "blur-sigma-px",
            self.blur_sigma_px,
            0.0,
            super::MAX_BLUR_SIGMA_PX,
            "0..=50 px",
        )?;
        check("netd-k", self.netd_k, 0.0, 10.0, "0..=10 K")?;
        if let Some([lo, hi]) = self.display_range_c {
            check(
                "display-range-c",
                lo,
                -1000.0,
                10_000.0,
                "finite °C, low < high",
            )?;
            check(
                "display-range-c",
                hi,
                -1000.0,
                10_000.0,
                "finite °C, low < high",
            )?;
            if lo >= hi {
                return Err(RenderError::Invalid {
                    field: "display-range-c",
                    value: hi,
                    allowed: "a high end above the low end",
                });
            }
        }
        Ok(())
    }

    /// The apparent temperature (°C) of a surface in this scene.
    pub fn temperature_c(&self, surface: Surface) -> f64 {
        surface.value(
            super::Sensor::Thermal,
            self.cold_c,
            self.hot_c,
            self.aluminium_c,
        )
    }

    /// The temperatures (°C) shown as 0 and 255 in 8-bit output.
    pub fn display_range(&self) -> [f64; 2] {
        if let Some(range) = self.display_range_c {
            return range;
        }
        let t = [self.hot_c, self.cold_c, self.aluminium_c, self.ambient_c];
        let lo = t.iter().copied().fold(f64::MAX, f64::min);
        let hi = t.iter().copied().fold(f64::MIN, f64::max);
        let span = (hi - lo).max(1.0);
        [lo - 0.05 * span, lo + 1.05 * span]
    }

    /// The blur σ (px) at `pose` for a camera of focal length `focal_px`: heat spread projected
    /// at the target centre's depth, in quadrature with the optics, capped at 50 px.
    pub fn blur_px(&self, pose: &CameraFromTarget, focal_px: f64) -> f64 {
        let depth = pose.tvec().z;
        let heat_m = self.heat_spread * self.cork_thickness_mm / 1000.0;
        let heat_px = if depth > 0.0 {
            heat_m * focal_px / depth
        } else {
            0.0
        };
        (heat_px * heat_px + self.blur_sigma_px * self.blur_sigma_px)
            .sqrt()
            .min(super::MAX_BLUR_SIGMA_PX)
    }
}

const STREAM_NETD: u64 = 11;

impl Renderer {
    /// Renders `target` at `pose` in the thermal `scene`, seeded by `seed`.
    pub fn thermal(
        &self,
        target: &dyn Target,
        pose: &CameraFromTarget,
        scene: &ThermalScene,
        seed: u64,
    ) -> Result<(ThermalImage, RenderTruth), RenderError> {
        scene.validate()?;
        let camera = *self.camera();
        let (w, h) = (camera.width as usize, camera.height as usize);
        let mut values = self.coverage_image(
            target,
            pose,
            scene.supersampling,
            &|s| scene.temperature_c(s),
            Background::Constant(scene.ambient_c),
        )?;
        let sigma = scene.blur_px(pose, 0.5 * (camera.fx + camera.fy));
        gaussian_blur(&mut values, w, h, sigma);
        if scene.netd_k > 0.0 {
            let mut gaussian = Gaussian::new(seed, STREAM_NETD);
            for v in values.iter_mut() {
                *v += scene.netd_k * gaussian.sample();
            }
        }
        let image = match scene.output {
            ThermalOutput::Display8 => {
                let [lo, hi] = scene.display_range();
                let data = values
                    .iter()
                    .map(|t| {
                        let white_hot =
                            ((t - lo) / (hi - lo) * 255.0).round().clamp(0.0, 255.0) as u8;
                        match scene.palette {
                            Palette::WhiteHot => white_hot,
                            Palette::BlackHot => 255 - white_hot,
                        }
                    })
                    .collect();
                ThermalImage::Display(Gray8 {
                    width: camera.width,
                    height: camera.height,
                    data,
                })
            }
            ThermalOutput::Radiometric16 => ThermalImage::Radiometric(Gray16 {
                width: camera.width,
                height: camera.height,
                data: values
                    .iter()
                    .map(|t| {
                        ((t + 273.15) * COUNTS_PER_KELVIN)
                            .round()
                            .clamp(0.0, 65535.0) as u16
                    })
                    .collect(),
            }),
        };
        Ok((image, truth(&camera, target, pose)))
    }
}

/// Renders `target` seen by `camera` at `pose` in the thermal `scene` (builds a [`Renderer`]).
pub fn render_thermal(
    camera: &Camera,
    target: &dyn Target,
    pose: &CameraFromTarget,
    scene: &ThermalScene,
    seed: u64,
) -> Result<(ThermalImage, RenderTruth), RenderError> {
    Renderer::new(*camera)?.thermal(target, pose, scene, seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thicker_cork_gives_more_contrast_as_sensors_md_says() {
        let rise = |mm: f64| (cork_surface_c(90.0, 20.0, mm) - 20.0) / 70.0;
        assert!((0.5..=0.6).contains(&rise(3.0)), "{}", rise(3.0));
        assert!((0.35..=0.45).contains(&rise(6.0)), "{}", rise(6.0));
        assert!(rise(10.0) < rise(6.0));
    }

    #[test]
    fn defaults_are_the_paper_kit_and_valid() {
        let s = ThermalScene::default();
        assert!(s.validate().is_ok());
        assert_eq!(s.cold_c, 45.0);
        assert_eq!(s.aluminium_c, 23.5);
        let [lo, hi] = s.display_range();
        assert!((lo - 16.5).abs() < 1e-9 && (hi - 93.5).abs() < 1e-9);
    }

    #[test]
    fn heat_blur_grows_with_cork_thickness_and_shrinks_with_distance() {
        let s = ThermalScene::default();
        let near = CameraFromTarget::frontal(0.0, 0.0, 1.0);
        let far = CameraFromTarget::frontal(0.0, 0.0, 2.0);
        let b = s.blur_px(&near, 686.0);
        assert!((b - 0.4 * 0.006 * 686.0).abs() < 1e-9);
        assert!((s.blur_px(&far, 686.0) - b / 2.0).abs() < 1e-9);
        let thin = ThermalScene {
            cork_thickness_mm: 3.0,
            ..ThermalScene::default()
        };
        assert!(thin.blur_px(&near, 686.0) < b);
    }

    #[test]
    fn absurd_scenes_are_refused() {
        let bad = |f: &dyn Fn(&mut ThermalScene)| {
            let mut s = ThermalScene::default();
            f(&mut s);
            s.validate().unwrap_err().to_string()
        };
        assert!(bad(&|s| s.netd_k = -0.1).starts_with("netd-k: -0.1"));
        assert!(bad(&|s| s.hot_c = f64::INFINITY).starts_with("hot-c: inf"));
        assert!(bad(&|s| s.display_range_c = Some([30.0, 20.0])).starts_with("display-range-c"));
        assert!(bad(&|s| s.supersampling = 0).starts_with("supersampling"));
    }
}

//! The thermal camera's scene model: surface temperatures of the ArTuga stack on its heated bed,
//! heat-diffusion blur that widens with the cork's thickness, NETD noise, and 8-bit display
//! through a [`Palette`] (gray or colour) or 16-bit radiometric output.
//!
//! **Model** (constants from `SENSORS.md`, "Thermal appearance of the ArTuga stack"):
//! 1. *Temperatures* ([`predict`], steady state, one-dimensional conduction through each layer
//!    in series with convection to the air, h = [`CONVECTION_COEFFICIENT`](crate::model::heat::CONVECTION_COEFFICIENT); a layer of
//!    conductance G = k/L rises by G / (G + h) of the bed's rise above ambient):
//!    - cork (k = [`CORK_CONDUCTIVITY`](crate::model::heat::CORK_CONDUCTIVITY)): [`cork_surface_c`](crate::model::heat::cork_surface_c); 53 % of the rise for 3 mm, 36 %
//!      for 6 mm (contrast grows with thickness, as SENSORS.md says);
//!    - aluminium (k = [`ALUMINIUM_CONDUCTIVITY`](crate::model::heat::ALUMINIUM_CONDUCTIVITY)) under the tape
//!      (k = [`TAPE_CONDUCTIVITY`](crate::model::heat::TAPE_CONDUCTIVITY)): 6 mm of aluminium conducts 27 800 W/m²K, so its top is
//!      only 0.03 K below the bed at a 70 K rise — negligible next to the tape's own drop
//!      (0.2 mm of polymer: 1000 W/m²K, 0.8 K) — both are modelled;
//!    - what the camera reads (calibrated for emissivity 1): a grey body of emissivity ε
//!      reflecting surroundings at ambient, T_app⁴ = ε T⁴ + (1 − ε) T_amb⁴ (kelvin): tape and
//!      the cork's black paint ε = [`TAPE_EMISSIVITY`](crate::model::heat::TAPE_EMISSIVITY), [`PAINT_EMISSIVITY`](crate::model::heat::PAINT_EMISSIVITY); bare aluminium
//!      ε = [`ALUMINIUM_EMISSIVITY`](crate::model::heat::ALUMINIUM_EMISSIVITY) reads near ambient.
//!
//!    The background reads `ambient-c`. A printed marker is treated as an ideally heated
//!    print: paper white hot, ink cold. [`ThermalScene::for_kit`] and
//!    [`ThermalScene::for_stack`] fill the scene's temperatures from a kit this way.
//! 2. *Heat-diffusion blur*: heat spreads sideways in the cork over about one thickness, so
//!    edges blur by a gaussian of σ = `heat-spread` × cork thickness **on the plate** (default
//!    0.4 L: a 10–90 % edge width of 2.56 σ ≈ 1.0 L). It is applied in the image with
//!    σ_px = σ · fx / z, z the depth of the target's centre: exact for frontal views, isotropic
//!    (ignoring foreshortening) for tilted ones. Combined with the optics' `blur-sigma-px` in
//!    quadrature, capped at 50 px.
//! 3. *Time to steady state* ([`crate::model::heat::ThermalPrediction::settle_s`]): cork's diffusivity
//!    ([`CORK_DIFFUSIVITY`](crate::model::heat::CORK_DIFFUSIVITY)) makes L²/α ≈ 400 s for 6 mm (SENSORS.md); the slowest mode of a
//!    slab held at the bed below and cooled by h above decays with τ = L² / (α λ₁²),
//!    λ₁ cot λ₁ = −Bi, Bi = hL/k, and the surface is within 5 % of steady state after 3 τ
//!    (≈ 4 min for 6 mm, ≈ 1.2 min for 3 mm).
//! 4. *Noise*: gaussian with σ = `netd-k` (kelvin; the Boson 640's NETD is < 0.04 K).
//! 5. *Output*: [`ThermalOutput::Display8`] maps `display-range-c` (default: the scene's
//!    temperatures ± 5 % of their span) linearly to levels 0..=255, then through the palette's
//!    table ([`crate::formats::palette`], the same table `artuga detect --palette` inverts):
//!    8-bit gray for `white-hot` and `black-hot` (exactly 255 − white-hot), 8-bit RGB for
//!    `ironbow` and `jet`; [`ThermalOutput::Radiometric16`] writes kelvin × 100 (0.01 K per
//!    count, like FLIR's high-resolution TLinear mode), which no palette changes.

use super::{
    Background, Gaussian, KitTarget, RenderError, RenderTruth, Renderer, check,
    check_supersampling, gaussian_blur, truth,
};
use crate::model::camera::{Camera, CameraFromTarget};
use crate::model::heat::{
    COUNTS_PER_KELVIN, Conditions, DEFAULT_ALUMINIUM_TAPE_MM, predict, predict_in,
};
use crate::model::image::{Gray8, Gray16, Rgb8};
use crate::model::target::{Sensor, Surface, Target};
use serde::{Deserialize, Serialize};

pub use crate::formats::palette::Palette;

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
    /// 8-bit display image through a gray palette.
    Display(Gray8),
    /// 8-bit RGB display image through a colour palette (`ironbow`, `jet`).
    Colour(Rgb8),
    /// 16-bit radiometric image (kelvin × 100).
    Radiometric(Gray16),
}

impl ThermalImage {
    /// PNG bytes (8- or 16-bit gray).
    pub fn to_png(&self) -> Vec<u8> {
        match self {
            ThermalImage::Display(g) => g.to_png(),
            ThermalImage::Colour(c) => c.to_png(),
            ThermalImage::Radiometric(g) => g.to_png(),
        }
    }
}

/// The thermal scene (see the module doc for the model). The defaults are the ArTuga paper's
/// kit (6 mm cork, 6 mm aluminium, 0.2 mm tape on a 90 °C bed in 20 °C air, steady state) seen by an ideal camera: no optics
/// blur, no noise, 4 × 4 supersampling, 8-bit white-hot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "kebab-case", deny_unknown_fields)]
pub struct ThermalScene {
    /// Samples per pixel side. Default 4. Allowed 1..=16.
    pub supersampling: u32,
    /// Taped aluminium (and paper white) as read, °C. Default 86.5 ([`predict`] of the
    /// paper's kit: tape at 89.1 °C, emissivity 0.95). Allowed −100..=1000.
    pub hot_c: f64,
    /// Painted cork (and ink) as read, °C. Default 43.9 ([`cork_surface_c`](crate::model::heat::cork_surface_c) of 90 °C, 20 °C,
    /// 6 mm = 45.0 °C, emissivity 0.95). Allowed −100..=1000.
    pub cold_c: f64,
    /// Bare aluminium as read, °C. Default 24.8 (emissivity 0.05). Allowed −100..=1000.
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
    /// 8-bit palette: `white-hot`, `black-hot` (gray), `ironbow`, `jet` (RGB). Default
    /// `white-hot`.
    pub palette: Palette,
    /// Temperatures (°C) mapped to 0 and 255 in 8-bit output; `None` (default): the scene's
    /// temperatures ± 5 % of their span (at least 1 K).
    pub display_range_c: Option<[f64; 2]>,
}

impl Default for ThermalScene {
    fn default() -> ThermalScene {
        let (aluminium_mm, tape_mm) = DEFAULT_ALUMINIUM_TAPE_MM;
        let p = predict(90.0, 20.0, 6.0, aluminium_mm, tape_mm);
        let tenth = |c: f64| (c * 10.0).round() / 10.0;
        ThermalScene {
            supersampling: 4,
            hot_c: tenth(p.tape_apparent_c),
            cold_c: tenth(p.cork_apparent_c),
            aluminium_c: tenth(p.bare_aluminium_apparent_c),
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
    /// The default scene with a kit target's bed temperature and cork thickness in `ambient_c`
    /// air ([`predict`] with the aluminium and tape of [`DEFAULT_ALUMINIUM_TAPE_MM`], which a
    /// [`KitTarget`] does not carry; [`ThermalScene::for_stack`] uses the kit's own).
    pub fn for_kit(kit: &KitTarget, ambient_c: f64) -> ThermalScene {
        ThermalScene::for_kit_in(kit, ambient_c, &Conditions::still())
    }

    /// [`ThermalScene::for_kit`] outdoors: the kit's temperatures in `conditions`
    /// ([`predict_in`]) and the ground around it as sunlit ground reads
    /// ([`Conditions::ground_c`]).
    pub fn for_kit_in(kit: &KitTarget, ambient_c: f64, conditions: &Conditions) -> ThermalScene {
        let (aluminium_mm, tape_mm) = DEFAULT_ALUMINIUM_TAPE_MM;
        let layers_mm = [kit.cork_thickness_m * 1000.0, aluminium_mm, tape_mm];
        ThermalScene::outdoors(kit.bed_temperature_c, layers_mm, ambient_c, conditions)
    }

    /// The default scene with a kit's bed temperature and cork, aluminium and tape thicknesses
    /// in `ambient_c` air ([`predict`]): hot = the tape as read, cold = the painted cork as read,
    /// bare aluminium as read; the heat blur from the cork thickness.
    pub fn for_stack(stack: &crate::designs::artuga::Stack, ambient_c: f64) -> ThermalScene {
        ThermalScene::for_stack_in(stack, ambient_c, &Conditions::still())
    }

    /// [`ThermalScene::for_stack`] outdoors: the stack's temperatures in `conditions`
    /// ([`predict_in`]) and the ground around it as sunlit ground reads
    /// ([`Conditions::ground_c`]).
    pub fn for_stack_in(
        stack: &crate::designs::artuga::Stack,
        ambient_c: f64,
        conditions: &Conditions,
    ) -> ThermalScene {
        let layers_mm = [
            stack.cork_thickness_mm,
            stack.aluminium_thickness_mm,
            stack.tape_thickness_mm,
        ];
        ThermalScene::outdoors(stack.bed_temperature_c, layers_mm, ambient_c, conditions)
    }

    /// A bed at `bed_c` under cork, aluminium and tape of `[cork, aluminium, tape]` mm, in
    /// `ambient_c` air and `conditions` ([`predict_in`]), on ground as sunlit ground reads
    /// ([`Conditions::ground_c`]).
    fn outdoors(
        bed_c: f64,
        [cork_mm, aluminium_mm, tape_mm]: [f64; 3],
        ambient_c: f64,
        conditions: &Conditions,
    ) -> ThermalScene {
        let p = predict_in(bed_c, ambient_c, cork_mm, aluminium_mm, tape_mm, conditions);
        ThermalScene {
            hot_c: p.tape_apparent_c,
            cold_c: p.cork_apparent_c,
            aluminium_c: p.bare_aluminium_apparent_c,
            ambient_c: conditions.ground_c(ambient_c),
            cork_thickness_mm: cork_mm,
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
        surface.value(Sensor::Thermal, self.cold_c, self.hot_c, self.aluminium_c)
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
        self.thermal_exposed(target, &[(*pose, 1.0)], scene, seed)
    }

    /// Renders `target` moving while the detector integrates: the temperatures seen along
    /// `path` with the weight of each pose (summing to 1; a microbolometer's response to a pose
    /// seen τ ago falls as e^(−t/τ)), then heat and optics blur, NETD and output as
    /// [`Renderer::thermal`]. The truth is that of the path's middle pose.
    pub fn thermal_exposed(
        &self,
        target: &dyn Target,
        path: &[(CameraFromTarget, f64)],
        scene: &ThermalScene,
        seed: u64,
    ) -> Result<(ThermalImage, RenderTruth), RenderError> {
        scene.validate()?;
        let camera = *self.camera();
        let (w, h) = (camera.width as usize, camera.height as usize);
        let pose = &super::middle(path)?;
        let mut values = self.exposed_coverage(
            target,
            path,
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
                let levels = values
                    .iter()
                    .map(|t| ((t - lo) / (hi - lo) * 255.0).round().clamp(0.0, 255.0) as u8);
                let table = scene.palette.table();
                if scene.palette.is_gray() {
                    ThermalImage::Display(Gray8 {
                        width: camera.width,
                        height: camera.height,
                        data: levels.map(|l| table[l as usize][0]).collect(),
                    })
                } else {
                    ThermalImage::Colour(Rgb8 {
                        width: camera.width,
                        height: camera.height,
                        data: levels.flat_map(|l| table[l as usize]).collect(),
                    })
                }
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
    use crate::model::heat::{cork_settle_s, cork_surface_c};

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
        assert_eq!((s.hot_c, s.cold_c, s.aluminium_c), (86.5, 43.9, 24.8));
        let [lo, hi] = s.display_range();
        // Ambient 20 to hot 86.5, ± 5 % of the 66.5 K span.
        assert!((lo - 16.675).abs() < 1e-9 && (hi - 89.825).abs() < 1e-9);
    }

    #[test]
    fn aluminium_barely_drops_and_the_tape_and_emissivity_cost_a_few_kelvin() {
        let p = predict(90.0, 20.0, 6.0, 6.0, 0.2);
        // 6 mm of aluminium: 27 800 W/m²K against h = 12: 70 × 12 / 27 812 = 0.030 K.
        assert!((90.0 - p.aluminium_top_c - 0.030).abs() < 0.001, "{p:?}");
        // 0.2 mm of tape: 1000 W/m²K: 0.83 K in all.
        assert!(
            (p.aluminium_top_c - p.tape_surface_c - 0.8).abs() < 0.05,
            "{p:?}"
        );
        // Emissivity 0.95 reads 2.6 K low on the tape and 1.1 K low on the cork.
        assert!(
            (p.tape_surface_c - p.tape_apparent_c - 2.6).abs() < 0.1,
            "{p:?}"
        );
        assert!(
            (p.cork_surface_c - p.cork_apparent_c - 1.1).abs() < 0.1,
            "{p:?}"
        );
        assert!(p.bare_aluminium_apparent_c < 25.0);
        let thin = predict(90.0, 20.0, 3.0, 3.0, 0.2);
        assert!(thin.contrast_k < p.contrast_k);
        assert_eq!(predict(20.0, 20.0, 6.0, 6.0, 0.2).contrast_k, 0.0);
    }

    #[test]
    fn cork_settles_in_minutes_growing_with_the_square_of_its_thickness() {
        // 6 mm: Bi = 12 × 0.006 / 0.04 = 1.8, λ₁ = 2.2463 (λ cot λ = −1.8), τ = 400 s / 5.046; 1 s allows λ₁'s rounding.
        let six = cork_settle_s(6.0);
        assert!(
            (six - 3.0 * 400.0 / (2.2463f64 * 2.2463)).abs() < 1.0,
            "{six}"
        );
        let three = cork_settle_s(3.0);
        // Thinner cork has a smaller Biot number (λ₁ nearer π/2), so less than 4× faster.
        assert!(three < six / 2.0 && three > six / 4.0, "{three} vs {six}");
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

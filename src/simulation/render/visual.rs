//! The visual camera's scene model: reflectances under an illumination level, an optional
//! cluttered background, lens blur, glare, gaussian read noise and shot noise, 8-bit output.
//!
//! **Model**, in order:
//! 1. *Radiance*: each sample takes the reflectance of its surface ([`VisualScene`]:
//!    `white-reflectance` for paper white and tape, `black-reflectance` for ink and painted cork,
//!    `aluminium-reflectance` for bare aluminium, [`Surface::Grey`] in between), or the
//!    background's; the pixel is the mean of its k × k samples ([`Renderer::coverage_image`]).
//! 2. *Blur*: a gaussian point-spread function of σ = `blur-sigma-px` (defocus, optics).
//! 3. *Exposure*: DN = 255 × `illumination` × reflectance (illumination 1: a perfect white
//!    reaches full scale; 0.1: a dark scene).
//! 4. *Glare*: a gaussian blob of peak `glare.peak` × 255 DN and σ `glare.sigma-px` added at a
//!    seeded position (or a given one); values above 255 saturate.
//! 5. *Noise*: DN + N(0, σ²) with σ² = `noise-sigma`² + `shot-noise` × DN (read noise and photon
//!    shot noise, whose variance grows with the signal; `shot-noise` is the DN per
//!    photo-electron, 255 / full-well).
//! 6. *Quantisation*: rounded and clamped to 0..=255.
//!
//! The *clutter* background (`clutter` > 0 shapes) is drawn once per render with tiny-skia at
//! pixel resolution, anti-aliased: a linear gradient, then elongated rotated rectangles (aspect
//! ≥ 3, so never square), thick lines and ellipses in random greys — nothing that looks like a
//! marker's square border with a code inside. Every random choice comes from the seed.

use super::{
    Background, Gaussian, RenderError, RenderTruth, Renderer, check, check_supersampling,
    gaussian_blur, seeded, truth, unit,
};
use crate::model::camera::{Camera, CameraFromTarget};
use crate::model::image::Gray8;
use crate::model::target::{Placed, Sensor, Surface, Target};
use serde::{Deserialize, Serialize};

/// A bright saturated blob (sun or lamp glare) added to the image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "kebab-case", deny_unknown_fields)]
pub struct Glare {
    /// Peak brightness as a fraction of full scale (1 = 255 DN at the centre). Default 1.5
    /// (saturated). Allowed 0..=100.
    pub peak: f64,
    /// Gaussian σ of the blob (px). Default 60. Allowed (0, 10000].
    pub sigma_px: f64,
    /// Centre (px, OpenCV's convention); `None` (default): uniformly random in the image, from
    /// the seed.
    pub centre_px: Option<[f64; 2]>,
}

impl Default for Glare {
    fn default() -> Glare {
        Glare {
            peak: 1.5,
            sigma_px: 60.0,
            centre_px: None,
        }
    }
}

/// The visual scene (see the module doc for the model). The defaults are an ideal camera:
/// no blur, no noise, no glare, a uniform mid-grey background, 4 × 4 supersampling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "kebab-case", deny_unknown_fields)]
pub struct VisualScene {
    /// Samples per pixel side (k × k per pixel). Default 4. Allowed 1..=16.
    pub supersampling: u32,
    /// Reflectance of paper white and retroreflective tape. Default 0.9. Allowed 0..=1.
    pub white_reflectance: f64,
    /// Reflectance of ink and black-painted cork. Default 0.1. Allowed 0..=1.
    pub black_reflectance: f64,
    /// Reflectance of bare aluminium. Default 0.6. Allowed 0..=1.
    pub aluminium_reflectance: f64,
    /// Reflectance of the uniform background (when `clutter` is 0). Default 0.5. Allowed 0..=1.
    pub background_reflectance: f64,
    /// Illumination level: DN = 255 × illumination × reflectance. Default 1. Allowed 0..=100.
    pub illumination: f64,
    /// Number of random background shapes; 0 (default) for a uniform background. Allowed
    /// 0..=1000.
    pub clutter: u32,
    /// A glare blob; `None` (default) for none.
    pub glare: Option<Glare>,
    /// Gaussian blur σ (px). Default 0. Allowed 0..=50.
    pub blur_sigma_px: f64,
    /// Read noise σ (DN). Default 0. Allowed 0..=255.
    pub noise_sigma: f64,
    /// Shot-noise gain: extra variance per DN of signal (DN per photo-electron). Default 0.
    /// Allowed 0..=100.
    pub shot_noise: f64,
}

impl Default for VisualScene {
    fn default() -> VisualScene {
        VisualScene {
            supersampling: 4,
            white_reflectance: 0.9,
            black_reflectance: 0.1,
            aluminium_reflectance: 0.6,
            background_reflectance: 0.5,
            illumination: 1.0,
            clutter: 0,
            glare: None,
            blur_sigma_px: 0.0,
            noise_sigma: 0.0,
            shot_noise: 0.0,
        }
    }
}

impl VisualScene {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), RenderError> {
        check_supersampling(self.supersampling)?;
        for (field, v) in [
            ("white-reflectance", self.white_reflectance),
            ("black-reflectance", self.black_reflectance),
            ("aluminium-reflectance", self.aluminium_reflectance),
            ("background-reflectance", self.background_reflectance),
        ] {
            check(field, v, 0.0, 1.0, "a reflectance in 0..=1")?;
        }
        check(
            "illumination",
            self.illumination,
            0.0,
            100.0,
            "0..=100 (1 = a white of reflectance 1 at full scale)",
        )?;
        if self.clutter > 1000 {
            return Err(RenderError::Invalid {
                field: "clutter",
                value: f64::from(self.clutter),
                allowed: "0..=1000 shapes",
            });
        }
        if let Some(g) = &self.glare {
            check(
                "glare.peak",
                g.peak,
                0.0,
                100.0,
                "0..=100 (fraction of full scale)",
            )?;
            if !(g.sigma_px.is_finite() && g.sigma_px > 0.0 && g.sigma_px <= 10_000.0) {
                return Err(RenderError::Invalid {
                    field: "glare.sigma-px",
                    value: g.sigma_px,
                    allowed: "(0, 10000] px",
                });
            }
            if let Some([x, y]) = g.centre_px {
                check("glare.centre-px", x, -1e6, 1e6, "finite pixel coordinates")?;
                check("glare.centre-px", y, -1e6, 1e6, "finite pixel coordinates")?;
            }
        }
        check(
            "blur-sigma-px",
            self.blur_sigma_px,
            0.0,
            super::MAX_BLUR_SIGMA_PX,
            "0..=50 px",
        )?;
        check("noise-sigma", self.noise_sigma, 0.0, 255.0, "0..=255 DN")?;
        check(
            "shot-noise",
            self.shot_noise,
            0.0,
            100.0,
            "0..=100 DN per electron",
        )?;
        Ok(())
    }

    /// The reflectance of a surface in this scene.
    pub fn reflectance(&self, surface: Surface) -> f64 {
        surface.value(
            Sensor::Visual,
            self.black_reflectance,
            self.white_reflectance,
            self.aluminium_reflectance,
        )
    }
}

/// Random-stream numbers of a visual render's processes (independent of each other).
const STREAM_GLARE: u64 = 1;
const STREAM_CLUTTER: u64 = 2;
const STREAM_NOISE: u64 = 3;

impl Renderer {
    /// Renders `target` at `pose` in the visual `scene`, seeded by `seed`: the 8-bit image and
    /// its ground truth.
    pub fn visual(
        &self,
        target: &dyn Target,
        pose: &CameraFromTarget,
        scene: &VisualScene,
        seed: u64,
    ) -> Result<(Gray8, RenderTruth), RenderError> {
        self.visual_exposed(target, &[(*pose, 1.0)], scene, seed)
    }

    /// Renders `target` moving during the exposure: the light integrated over `path`, the
    /// poses it passes through with the share of the exposure each stands for (shares summing
    /// to 1; a still target is one pose of share 1), then blur, glare, noise and quantisation as
    /// [`Renderer::visual`]. The truth is that of the path's middle pose. An empty path is
    /// refused.
    pub fn visual_exposed(
        &self,
        target: &dyn Target,
        path: &[(CameraFromTarget, f64)],
        scene: &VisualScene,
        seed: u64,
    ) -> Result<(Gray8, RenderTruth), RenderError> {
        scene.validate()?;
        let camera = *self.camera();
        let (w, h) = (camera.width as usize, camera.height as usize);
        let clutter = (scene.clutter > 0).then(|| clutter_background(w, h, scene.clutter, seed));
        let background = match &clutter {
            Some(b) => Background::PerPixel(b),
            None => Background::Constant(scene.background_reflectance),
        };
        let values = self.exposed_coverage(
            target,
            path,
            scene.supersampling,
            &|s| scene.reflectance(s),
            background,
        )?;
        let image = self.finish_visual(values, scene, seed);
        Ok((image, truth(&camera, target, &super::middle(path)?)))
    }

    /// Renders several planar targets, each at its own pose and with its own brightness
    /// `gain` (e.g. a retroreflector's return), in the visual `scene`: painted far to near by
    /// the depth of their centres, which is exact when no target hides part of another (the
    /// faces of a convex body). Targets seen from behind are skipped. Returns the image and one
    /// truth per target, in input order.
    pub fn visual_planes(
        &self,
        planes: &[Placed<'_>],
        scene: &VisualScene,
        seed: u64,
    ) -> Result<(Gray8, Vec<RenderTruth>), RenderError> {
        scene.validate()?;
        let camera = *self.camera();
        let (w, h) = (camera.width as usize, camera.height as usize);
        let mut values = match scene.clutter {
            0 => vec![scene.background_reflectance; w * h],
            n => clutter_background(w, h, n, seed),
        };
        let mut order: Vec<usize> = (0..planes.len()).collect();
        let depth = |i: usize| planes[i].pose.tvec().z;
        order.sort_by(|&a, &b| depth(b).total_cmp(&depth(a)));
        for i in order {
            let p = &planes[i];
            values = self.coverage_image(
                p.target,
                &p.pose,
                scene.supersampling,
                &|s| scene.reflectance(s) * p.gain,
                Background::PerPixel(&values),
            )?;
        }
        let image = self.finish_visual(values, scene, seed);
        let truths = planes
            .iter()
            .map(|p| truth(&camera, p.target, &p.pose))
            .collect();
        Ok((image, truths))
    }

    /// Blur, illumination, glare, noise and 8-bit quantisation of a reflectance image.
    fn finish_visual(&self, mut values: Vec<f64>, scene: &VisualScene, seed: u64) -> Gray8 {
        let camera = *self.camera();
        let (w, h) = (camera.width as usize, camera.height as usize);
        gaussian_blur(&mut values, w, h, scene.blur_sigma_px);
        let gain = 255.0 * scene.illumination;
        for v in values.iter_mut() {
            *v *= gain;
        }
        if let Some(glare) = &scene.glare {
            let [gx, gy] = glare.centre_px.unwrap_or_else(|| {
                let mut rng = seeded(seed, STREAM_GLARE);
                [
                    unit(&mut rng) * w as f64 - 0.5,
                    unit(&mut rng) * h as f64 - 0.5,
                ]
            });
            let peak = 255.0 * glare.peak;
            let inv = 1.0 / (2.0 * glare.sigma_px * glare.sigma_px);
            for (index, v) in values.iter_mut().enumerate() {
                let (dx, dy) = ((index % w) as f64 - gx, (index / w) as f64 - gy);
                *v += peak * (-(dx * dx + dy * dy) * inv).exp();
            }
        }
        if scene.noise_sigma > 0.0 || scene.shot_noise > 0.0 {
            let mut gaussian = Gaussian::new(seed, STREAM_NOISE);
            let read = scene.noise_sigma * scene.noise_sigma;
            for v in values.iter_mut() {
                let sigma = (read + scene.shot_noise * v.max(0.0)).sqrt();
                *v += sigma * gaussian.sample();
            }
        }
        let data = values
            .iter()
            .map(|v| v.round().clamp(0.0, 255.0) as u8)
            .collect();
        Gray8 {
            width: camera.width,
            height: camera.height,
            data,
        }
    }
}

/// Renders `target` seen by `camera` at `pose` in the visual `scene` (builds a [`Renderer`];
/// keep one to render many frames of the same camera).
pub fn render_visual(
    camera: &Camera,
    target: &dyn Target,
    pose: &CameraFromTarget,
    scene: &VisualScene,
    seed: u64,
) -> Result<(Gray8, RenderTruth), RenderError> {
    Renderer::new(*camera)?.visual(target, pose, scene, seed)
}

/// The cluttered background (reflectances, row-major): a gradient and `count` random shapes.
fn clutter_background(width: usize, height: usize, count: u32, seed: u64) -> Vec<f64> {
    use tiny_skia::{
        Color, FillRule, GradientStop, LinearGradient, Paint, PathBuilder, Pixmap, Point, Rect,
        SpreadMode, Stroke, Transform,
    };
    let mut rng = seeded(seed, STREAM_CLUTTER);
    let mut r = move || unit(&mut rng) as f32;
    let Some(mut pixmap) = Pixmap::new(width as u32, height as u32) else {
        return vec![0.5; width * height];
    };
    let (w, h) = (width as f32, height as f32);
    let grey = |v: f32| {
        let g = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        Color::from_rgba8(g, g, g, 255)
    };
    let (g0, g1) = (0.2 + 0.6 * r(), 0.2 + 0.6 * r());
    let start = Point::from_xy(r() * w, r() * h);
    let end = Point::from_xy(r() * w, r() * h);
    let shader = LinearGradient::new(
        start,
        end,
        vec![
            GradientStop::new(0.0, grey(g0)),
            GradientStop::new(1.0, grey(g1)),
        ],
        SpreadMode::Pad,
        Transform::identity(),
    )
    .unwrap_or_else(|| tiny_skia::Shader::SolidColor(grey(g0)));
    let paint = Paint {
        anti_alias: true,
        shader,
        ..Paint::default()
    };
    if let Some(rect) = Rect::from_xywh(0.0, 0.0, w, h) {
        pixmap.fill_rect(rect, &paint, Transform::identity(), None);
    }
    let diagonal = (w * w + h * h).sqrt();
    for _ in 0..count {
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        paint.set_color(grey(0.05 + 0.9 * r()));
        let (cx, cy) = (r() * w, r() * h);
        let angle = r() * std::f32::consts::PI;
        let kind = (r() * 3.0) as u32;
        match kind {
            0 => {
                // An elongated rectangle: aspect 3..10, never square.
                let length = diagonal * (0.03 + 0.2 * r());
                let thickness = length / (3.0 + 7.0 * r());
                let Some(rect) =
                    Rect::from_xywh(-length / 2.0, -thickness / 2.0, length, thickness)
                else {
                    continue;
                };
                let transform = Transform::from_rotate(angle.to_degrees()).post_translate(cx, cy);
                pixmap.fill_rect(rect, &paint, transform, None);
            }
            1 => {
                let length = diagonal * (0.05 + 0.4 * r());
                let (dx, dy) = (angle.cos() * length / 2.0, angle.sin() * length / 2.0);
                let mut path = PathBuilder::new();
                path.move_to(cx - dx, cy - dy);
                path.line_to(cx + dx, cy + dy);
                if let Some(path) = path.finish() {
                    let stroke = Stroke {
                        width: 1.0 + 7.0 * r(),
                        ..Stroke::default()
                    };
                    pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
                }
            }
            _ => {
                let rx = diagonal * (0.01 + 0.08 * r());
                let ry = rx / (1.5 + 2.0 * r());
                let Some(oval) =
                    Rect::from_xywh(-rx, -ry, 2.0 * rx, 2.0 * ry).and_then(PathBuilder::from_oval)
                else {
                    continue;
                };
                let transform = Transform::from_rotate(angle.to_degrees()).post_translate(cx, cy);
                pixmap.fill_path(&oval, &paint, FillRule::Winding, transform, None);
            }
        }
    }
    pixmap
        .data()
        .chunks_exact(4)
        .map(|p| f64::from(p[0]) / 255.0)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absurd_scenes_are_refused_naming_the_field() {
        let bad = |f: &dyn Fn(&mut VisualScene)| {
            let mut s = VisualScene::default();
            f(&mut s);
            s.validate().unwrap_err().to_string()
        };
        assert!(bad(&|s| s.supersampling = 0).starts_with("supersampling: 0"));
        assert!(bad(&|s| s.supersampling = 17).starts_with("supersampling: 17"));
        assert!(bad(&|s| s.blur_sigma_px = -1.0).starts_with("blur-sigma-px: -1"));
        assert!(bad(&|s| s.noise_sigma = f64::NAN).starts_with("noise-sigma: NaN"));
        assert!(bad(&|s| s.white_reflectance = 1.5).starts_with("white-reflectance"));
        assert!(
            bad(&|s| s.glare = Some(Glare {
                sigma_px: 0.0,
                ..Glare::default()
            }))
            .starts_with("glare.sigma-px")
        );
        assert!(VisualScene::default().validate().is_ok());
    }

    #[test]
    fn scenes_read_from_toml_with_defaults() {
        let s: VisualScene = toml::from_str("illumination = 0.2\n[glare]\npeak = 3.0\n").unwrap();
        assert_eq!(s.illumination, 0.2);
        assert_eq!(s.glare.unwrap().peak, 3.0);
        assert_eq!(s.glare.unwrap().sigma_px, 60.0);
        assert_eq!(s.supersampling, 4);
        assert!(toml::from_str::<VisualScene>("brightness = 2\n").is_err());
    }

    #[test]
    fn clutter_is_seeded() {
        let a = clutter_background(64, 48, 20, 1);
        assert_eq!(a, clutter_background(64, 48, 20, 1));
        assert_ne!(a, clutter_background(64, 48, 20, 2));
        assert!(a.iter().all(|v| (0.0..=1.0).contains(v)));
    }
}

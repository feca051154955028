//! The synthetic camera: renders any planar [`Target`] seen by a calibrated [`Camera`] at a known
//! pose, with anti-aliasing, a scene model and exact ground truth.
//!
//! **Model.** For every pixel, k × k supersamples (default 4 × 4) are traced back through the
//! lens ([`Camera::undistort`], OpenCV's Brown–Conrady model) into rays, intersected with the
//! target plane at the pose [`CameraFromTarget`], shaded by the target ([`Target::surface`]) and
//! the scene (reflectance, temperature, …), and averaged: the pixel value is the mean over a box
//! filter of the pixel's area, i.e. area coverage estimated with k² samples.
//!
//! - *Lens lookup.* The undistorted normalised coordinates of the pixel **corners** are computed
//!   once per camera ([`Renderer::new`]); inside a pixel they are interpolated bilinearly
//!   (exact for an ideal lens; for realistic distortion the interpolation error is ~1e-4 px).
//!   The ray–plane intersection is the plane's homography H⁻¹ = [r₁ r₂ t]⁻¹ applied to the
//!   normalised point; since it is linear in homogeneous coordinates, samples interpolate the
//!   mapped corners and divide once.
//! - *Samples.* The k² sample positions form a deterministic rotated grid: sample (i, j)
//!   sits at ((i + (k − 1 − j + ½)/k)/k, (j + (i + ½)/k)/k), one sample per k × k stratum and
//!   k² distinct x and y offsets (n-rooks), so an axis-aligned edge is resolved to 1/k² of a
//!   pixel rather than 1/k as on a regular grid. Measured on straight edges at all angles
//!   (`tests/render.rs`): per-pixel coverage error RMS 0.032 (max 0.14) at 4 × 4, 0.012
//!   (max 0.065) at 8 × 8; an edge as a whole sits within 0.018 px (4 × 4) and 0.006 px
//!   (8 × 8) of the truth, axis-aligned edges within 1/(2k²) px.
//! - *Uniform pixels.* The pixel's footprint on the plane lies inside the convex hull of its
//!   four mapped corners; when the target reports that box as one appearance
//!   ([`Target::uniform`]), the pixel takes it without sampling. Only pixels on edges are
//!   supersampled, which is what makes a 1440 × 1080 frame fast.
//!
//! **Frames.** Target frame: metres, origin at the target centre, x right, y up as printed, z
//! out of the face (the marker frame of [`crate::model::marker`] in metres). Camera frame and pixels:
//! OpenCV's (see [`crate::model::camera`]). Targets seen from behind are not drawn.
//!
//! The scene models are in [`visual`] (reflectance, illumination, glare, blur, noise, clutter,
//! 8-bit) and [`thermal`] (temperatures, heat-diffusion blur, NETD, 8-bit display or 16-bit
//! radiometric). Every random process takes the caller's seed ([`rand_chacha::ChaCha8Rng`]);
//! the same inputs give byte-identical images.
//!
//! ```
//! use artuga::model::camera::{Camera, CameraFromTarget};
//! use artuga::simulation::render::{Renderer, VisualScene};
//! let marker = artuga::model::marker::Marker::new(
//!     artuga::model::dictionary::builtin("4x4_50").unwrap(), 7, 220.0, 1, 1).unwrap();
//! let renderer = Renderer::new(Camera::thermal_preset()).unwrap();
//! let pose = CameraFromTarget::frontal(0.0, 0.0, 1.5); // 1.5 m ahead, upright
//! let scene = VisualScene { noise_sigma: 2.0, ..VisualScene::default() };
//! let (image, truth) = renderer.visual(&marker, &pose, &scene, 42).unwrap();
//! assert_eq!((image.width, image.height), (640, 512));
//! assert_eq!(truth.ids, vec![7]);
//! let top_left = truth.corners_px[0][0]; // OpenCV's corner order, pixel centres at integers
//! assert!(top_left.x < 319.5 && top_left.y < 255.5);
//! ```

pub mod lidar;
pub mod lidar_sensors;
pub mod thermal;
pub mod touching;
pub mod visual;

use crate::designs::artuga::Kit;
use crate::designs::artuga::pieces::{Material, region_contains};
use crate::model::camera::{Camera, CameraError, CameraFromTarget};
use crate::model::geometry::{Point, Region};
use crate::model::image::MAX_PIXELS;
use crate::model::target::{Surface, Target};
use nalgebra::{Matrix3, Point2, Point3, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use thiserror::Error;

pub use crate::model::image::Gray8;
pub use thermal::{Palette, ThermalImage, ThermalOutput, ThermalScene};
pub use visual::{Glare, VisualScene};

/// Largest supersampling factor (k × k samples per pixel).
pub const MAX_SUPERSAMPLING: u32 = 16;

/// Largest blur σ a scene may ask for (px).
pub const MAX_BLUR_SIGMA_PX: f64 = 50.0;

/// Why a render could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RenderError {
    /// The camera is invalid.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// A scene parameter is out of range.
    #[error("{field}: {value} is out of range; allowed {allowed}")]
    Invalid {
        /// The parameter (kebab-case, as in a config file).
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The image would be too large.
    #[error(
        "camera: {width}x{height} px is too large to render; allowed at most {MAX_PIXELS} pixels"
    )]
    TooLarge {
        /// Image width (px).
        width: u32,
        /// Image height (px).
        height: u32,
    },
}

/// Checks that `value` is finite and within `lo..=hi`.
pub(crate) fn check(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<(), RenderError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(RenderError::Invalid {
            field,
            value,
            allowed,
        })
    }
}

/// Checks a supersampling factor.
pub(crate) fn check_supersampling(k: u32) -> Result<(), RenderError> {
    if (1..=MAX_SUPERSAMPLING).contains(&k) {
        Ok(())
    } else {
        Err(RenderError::Invalid {
            field: "supersampling",
            value: f64::from(k),
            allowed: "1..=16 (samples per pixel side)",
        })
    }
}

/// A plate as built, from its fabrication kit (the ArTuga marker's, or a board's): the nominal
/// aluminium and cork pieces (which tile the plate) with the tape pieces on top, in metres. Off
/// the plate (the bed margin, the ground) is `None`: the scene's background. An ArTuga kit's
/// marker gives the target's id and corners; a board's kit has none.
#[derive(Debug, Clone)]
pub struct KitTarget {
    marker: Option<(usize, [Point2<f64>; 4])>,
    /// Regions in painting order (aluminium, cork, tape): later ones are on top.
    regions: Vec<(Region, Surface, [f64; 4])>,
    half_m: (f64, f64),
    edges: EdgeIndex,
    /// Cork thickness (m), for the thermal model.
    pub cork_thickness_m: f64,
    /// Bed set-point (°C), for the thermal model.
    pub bed_temperature_c: f64,
}

impl KitTarget {
    /// The kit's plate as a target.
    pub fn new(kit: &Kit) -> KitTarget {
        let to_m = |r: &Region| {
            let ring = |ring: &Vec<Point>| {
                ring.iter()
                    .map(|p| Point::new(p.x / 1000.0, p.y / 1000.0))
                    .collect::<Vec<_>>()
            };
            Region {
                outer: ring(&r.outer),
                holes: r.holes.iter().map(ring).collect(),
            }
        };
        let mut regions = Vec::new();
        // Without tape a kit's aluminium is painted white (a grid board's kit).
        let aluminium = if kit.stack.tape {
            Surface::Aluminium
        } else {
            Surface::WhiteAluminium
        };
        for (material, surface) in [
            (Material::Aluminium, aluminium),
            (Material::Cork, Surface::Cork),
            (Material::Tape, Surface::Tape),
        ] {
            for piece in &kit.layer(material).pieces {
                let region = to_m(&piece.region);
                let b = ring_bounds(&region.outer);
                regions.push((region, surface, b));
            }
        }
        let half_m = (kit.plate.size_mm.0 / 2000.0, kit.plate.size_mm.1 / 2000.0);
        let segments: Vec<[f64; 4]> = regions
            .iter()
            .flat_map(|(r, _, _)| std::iter::once(&r.outer).chain(r.holes.iter()))
            .flat_map(|ring| {
                (0..ring.len()).map(move |i| {
                    let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
                    [a.x, a.y, b.x, b.y]
                })
            })
            .collect();
        KitTarget {
            marker: kit.marker.as_ref().map(|marker| {
                (
                    marker.id(),
                    marker
                        .corners_mm()
                        .map(|p| Point2::new(p.x / 1000.0, p.y / 1000.0)),
                )
            }),
            regions,
            half_m,
            edges: EdgeIndex::new(segments, half_m.0.max(half_m.1)),
            cork_thickness_m: kit.stack.cork_thickness_mm / 1000.0,
            bed_temperature_c: kit.stack.bed_temperature_c,
        }
    }
}

impl Target for KitTarget {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        let (hx, hy) = self.half_m;
        if !(x_m.abs() <= hx && y_m.abs() <= hy) {
            return None;
        }
        let p = Point::new(x_m, y_m);
        let inside = |b: &[f64; 4]| b[0] <= x_m && x_m <= b[2] && b[1] <= y_m && y_m <= b[3];
        self.regions
            .iter()
            .rev()
            .find(|(r, _, b)| inside(b) && region_contains(r, p))
            .map(|(_, s, _)| *s)
            // On a shared edge (measure zero) the even-odd test may miss both sides.
            .or(Some(Surface::Aluminium))
    }

    fn uniform(&self, x0_m: f64, y0_m: f64, x1_m: f64, y1_m: f64) -> Option<Option<Surface>> {
        let (hx, hy) = self.half_m;
        if x1_m < -hx || x0_m > hx || y1_m < -hy || y0_m > hy {
            return Some(None);
        }
        if x0_m < -hx || x1_m > hx || y0_m < -hy || y1_m > hy {
            return None;
        }
        if self.edges.crosses(x0_m, y0_m, x1_m, y1_m) {
            return None;
        }
        Some(self.surface(0.5 * (x0_m + x1_m), 0.5 * (y0_m + y1_m)))
    }

    fn ids(&self) -> Vec<usize> {
        self.marker.iter().map(|m| m.0).collect()
    }

    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        self.marker.iter().map(|m| m.1).collect()
    }
}

fn ring_bounds(ring: &[Point]) -> [f64; 4] {
    ring.iter().fold(
        [f64::MAX, f64::MAX, f64::MIN, f64::MIN],
        |[x0, y0, x1, y1], p| [x0.min(p.x), y0.min(p.y), x1.max(p.x), y1.max(p.y)],
    )
}

/// Segments binned on a square grid over [−half, half]², for "does any edge cross this box".
#[derive(Debug, Clone)]
struct EdgeIndex {
    segments: Vec<[f64; 4]>,
    bins: Vec<Vec<u32>>,
    side: usize,
    origin: f64,
    bin: f64,
}

impl EdgeIndex {
    const SIDE: usize = 64;

    fn new(segments: Vec<[f64; 4]>, half: f64) -> EdgeIndex {
        let side = Self::SIDE;
        let origin = -half;
        let bin = (2.0 * half / side as f64).max(f64::MIN_POSITIVE);
        let mut index = EdgeIndex {
            segments: Vec::new(),
            bins: vec![Vec::new(); side * side],
            side,
            origin,
            bin,
        };
        for (i, s) in segments.iter().enumerate() {
            let (x0, x1) = (s[0].min(s[2]), s[0].max(s[2]));
            let (y0, y1) = (s[1].min(s[3]), s[1].max(s[3]));
            let (c0, c1) = (index.cell(x0), index.cell(x1));
            let (r0, r1) = (index.cell(y0), index.cell(y1));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    index.bins[r * side + c].push(i as u32);
                }
            }
        }
        index.segments = segments;
        index
    }

    fn cell(&self, v: f64) -> usize {
        (((v - self.origin) / self.bin).floor().max(0.0) as usize).min(self.side - 1)
    }

    fn crosses(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
        let (c0, c1) = (self.cell(x0), self.cell(x1));
        let (r0, r1) = (self.cell(y0), self.cell(y1));
        for r in r0..=r1 {
            for c in c0..=c1 {
                for &i in &self.bins[r * self.side + c] {
                    if segment_meets_box(&self.segments[i as usize], x0, y0, x1, y1) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// Whether a segment touches a closed axis-aligned box (Liang–Barsky clipping).
fn segment_meets_box(s: &[f64; 4], x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
    let (dx, dy) = (s[2] - s[0], s[3] - s[1]);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, s[0] - x0),
        (dx, x1 - s[0]),
        (-dy, s[1] - y0),
        (dy, y1 - s[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// The exact ground truth of a render.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderTruth {
    /// Marker ids, as [`Target::ids`].
    pub ids: Vec<usize>,
    /// Per marker, its four outer-border corners projected with distortion
    /// (`camera.project(camera_from_target · corner)`), in OpenCV's order: top-left, top-right,
    /// bottom-right, bottom-left of the marker as printed. A corner behind the camera is NaN.
    pub corners_px: Vec<[Point2<f64>; 4]>,
    /// Per marker: all four corners in front of the camera and inside the image
    /// (u ∈ [−0.5, width − 0.5], v likewise), and the target's face towards the camera.
    pub visible: Vec<bool>,
    /// The pose of the target: M_{camera,target}.
    pub camera_from_target: CameraFromTarget,
}

impl RenderTruth {
    /// The truth as JSON: `{"ids", "corners_px": [[[x, y] × 4]], "visible", "rvec", "tvec"}`
    /// (OpenCV's rvec/tvec of M_{camera,target}, metres; NaN corners as null).
    pub fn to_json(&self) -> serde_json::Value {
        let v = |a: Vector3<f64>| [a.x, a.y, a.z];
        serde_json::json!({
            "ids": self.ids,
            "corners_px": self.corners_px.iter().map(|c| c.map(|p| [p.x, p.y])).collect::<Vec<_>>(),
            "visible": self.visible,
            "rvec": v(self.camera_from_target.rvec()),
            "tvec": v(self.camera_from_target.tvec()),
        })
    }
}

/// The ground truth of `target` at `pose` (see [`RenderTruth`]).
pub fn truth(camera: &Camera, target: &dyn Target, pose: &CameraFromTarget) -> RenderTruth {
    let facing = faces_camera(pose);
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    let mut corners_px = Vec::new();
    let mut visible = Vec::new();
    for corners in target.corners_m() {
        let px = corners.map(|c| {
            camera
                .project(&pose.transform_point(&Point3::new(c.x, c.y, 0.0)))
                .unwrap_or(Point2::new(f64::NAN, f64::NAN))
        });
        let inside = px
            .iter()
            .all(|p| (-0.5..=w - 0.5).contains(&p.x) && (-0.5..=h - 0.5).contains(&p.y));
        corners_px.push(px);
        visible.push(facing && inside);
    }
    RenderTruth {
        ids: target.ids(),
        corners_px,
        visible,
        camera_from_target: *pose,
    }
}

/// Whether the target's face (+z) is turned towards the camera centre.
fn faces_camera(pose: &CameraFromTarget) -> bool {
    let normal = pose.0.rotation * Vector3::z();
    normal.dot(&-pose.0.translation.vector) > 0.0
}

/// The background behind a target: one value, or one per pixel (row-major).
#[derive(Debug, Clone, Copy)]
pub enum Background<'a> {
    /// The same value everywhere.
    Constant(f64),
    /// One value per pixel.
    PerPixel(&'a [f64]),
}

/// The middle pose of an exposure path (the pose its truth is given at).
pub(crate) fn middle(path: &[(CameraFromTarget, f64)]) -> Result<CameraFromTarget, RenderError> {
    check_path(path)?;
    Ok(path[path.len() / 2].0)
}

/// An exposure path has 1..=64 poses with finite weights ≥ 0 summing to 1 (± 1e-6).
fn check_path(path: &[(CameraFromTarget, f64)]) -> Result<(), RenderError> {
    let sum: f64 = path.iter().map(|p| p.1).sum();
    if path.is_empty()
        || path.len() > 64
        || path.iter().any(|p| !(p.1.is_finite() && p.1 >= 0.0))
        || (sum - 1.0).abs() > 1e-6
    {
        return Err(RenderError::Invalid {
            field: "path",
            value: path.len() as f64,
            allowed: "1..=64 poses with weights >= 0 summing to 1",
        });
    }
    Ok(())
}

/// A camera prepared for rendering: its lens lookup (undistorted normalised coordinates of
/// every pixel corner, 16 bytes per pixel) computed once, for any number of frames. An ideal
/// lens needs no lookup.
#[derive(Debug, Clone)]
pub struct Renderer {
    camera: Camera,
    /// (width + 1) × (height + 1) corners; corner (i, j) is at pixel (i − ½, j − ½). Empty for
    /// an ideal lens (the coordinates are then computed on the fly).
    corners: Vec<[f64; 2]>,
}

impl Renderer {
    /// Prepares `camera` (validated; at most [`MAX_PIXELS`] pixels).
    pub fn new(camera: Camera) -> Result<Renderer, RenderError> {
        camera.validate()?;
        if u64::from(camera.width) * u64::from(camera.height) > MAX_PIXELS {
            return Err(RenderError::TooLarge {
                width: camera.width,
                height: camera.height,
            });
        }
        let (w, h) = (camera.width as usize, camera.height as usize);
        if camera.is_ideal() {
            return Ok(Renderer {
                camera,
                corners: Vec::new(),
            });
        }
        let mut corners = Vec::with_capacity((w + 1) * (h + 1));
        for j in 0..=h {
            let yd = (j as f64 - 0.5 - camera.cy) / camera.fy;
            for i in 0..=w {
                let xd = (i as f64 - 0.5 - camera.cx) / camera.fx;
                let (x, y) = camera.undistort(xd, yd);
                corners.push([x, y]);
            }
        }
        Ok(Renderer { camera, corners })
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// [`Renderer::coverage_image`] integrated over a moving target's `path` (poses with their
    /// weights, summing to 1). With more than one pose each is sampled at half the
    /// supersampling (at least 1): the path's own samples stand in for the rest.
    pub fn exposed_coverage(
        &self,
        target: &dyn Target,
        path: &[(CameraFromTarget, f64)],
        k: u32,
        value: &dyn Fn(Surface) -> f64,
        background: Background<'_>,
    ) -> Result<Vec<f64>, RenderError> {
        if let [(pose, _)] = path {
            return self.coverage_image(target, pose, k, value, background);
        }
        check_path(path)?;
        let k = (k / 2).max(1);
        let mut sum: Option<Vec<f64>> = None;
        for (pose, weight) in path {
            let image = self.coverage_image(target, pose, k, value, background)?;
            match &mut sum {
                None => sum = Some(image.iter().map(|v| v * weight).collect()),
                Some(s) => s.iter_mut().zip(&image).for_each(|(s, v)| *s += v * weight),
            }
        }
        sum.ok_or(RenderError::Invalid {
            field: "path",
            value: 0.0,
            allowed: "at least one pose",
        })
    }

    /// The anti-aliased value image: per pixel, the mean over k × k samples of
    /// `value(surface)` where a sample sees the target and the background where it does not.
    /// `k` must be in 1..=[`MAX_SUPERSAMPLING`]. Row-major, `width × height`.
    pub fn coverage_image(
        &self,
        target: &dyn Target,
        pose: &CameraFromTarget,
        k: u32,
        value: &dyn Fn(Surface) -> f64,
        background: Background<'_>,
    ) -> Result<Vec<f64>, RenderError> {
        check_supersampling(k)?;
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        if let Background::PerPixel(b) = background
            && b.len() != w * h
        {
            return Err(RenderError::Invalid {
                field: "background",
                value: b.len() as f64,
                allowed: "one value per pixel",
            });
        }
        let bg = |index: usize| match background {
            Background::Constant(v) => v,
            Background::PerPixel(b) => b[index],
        };
        let mut out: Vec<f64> = (0..w * h).map(bg).collect();
        // Homography of the plane: normalised (x, y, 1) ∝ [r1 r2 t] (X, Y, 1).
        let r = pose.0.rotation.to_rotation_matrix();
        let m = r.matrix();
        let t = pose.0.translation.vector;
        let plane = Matrix3::new(
            m[(0, 0)],
            m[(0, 1)],
            t.x,
            m[(1, 0)],
            m[(1, 1)],
            t.y,
            m[(2, 0)],
            m[(2, 1)],
            t.z,
        );
        let Some(inverse) = plane.try_inverse() else {
            return Ok(out); // the camera centre is in the plane: the target is seen edge-on
        };
        if !faces_camera(pose) || !inverse.iter().all(|v| v.is_finite()) {
            return Ok(out);
        }
        let camera = &self.camera;
        // Per lattice corner: the homogeneous plane point (x, y, w) and, in front (w > 0), the
        // plane point (x/w, y/w).
        let map_row = |j: usize, row: &mut Vec<[f64; 5]>| {
            let m = &inverse;
            let map = |x: f64, y: f64| {
                let p = [
                    m[(0, 0)] * x + m[(0, 1)] * y + m[(0, 2)],
                    m[(1, 0)] * x + m[(1, 1)] * y + m[(1, 2)],
                    m[(2, 0)] * x + m[(2, 1)] * y + m[(2, 2)],
                ];
                let inv = 1.0 / p[2];
                [p[0], p[1], p[2], p[0] * inv, p[1] * inv]
            };
            row.clear();
            if self.corners.is_empty() {
                let y = (j as f64 - 0.5 - camera.cy) / camera.fy;
                row.extend((0..=w).map(|i| map((i as f64 - 0.5 - camera.cx) / camera.fx, y)));
            } else {
                row.extend(
                    self.corners[j * (w + 1)..(j + 1) * (w + 1)]
                        .iter()
                        .map(|c| map(c[0], c[1])),
                );
            }
        };
        let offsets: Vec<(f64, f64)> = (0..k * k)
            .map(|s| {
                let (i, j) = (f64::from(s % k), f64::from(s / k));
                let k = f64::from(k);
                ((i + (k - 1.0 - j + 0.5) / k) / k, (j + (i + 0.5) / k) / k)
            })
            .collect();
        let samples = f64::from(k * k);
        let (mut top, mut bottom) = (Vec::with_capacity(w + 1), Vec::with_capacity(w + 1));
        map_row(0, &mut top);
        for j in 0..h {
            map_row(j + 1, &mut bottom);
            for i in 0..w {
                let q = [top[i], top[i + 1], bottom[i], bottom[i + 1]];
                let index = j * w + i;
                if q.iter().all(|c| c[2] > 0.0) {
                    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
                    for c in &q {
                        let (x, y) = (c[3], c[4]);
                        x0 = x0.min(x);
                        x1 = x1.max(x);
                        y0 = y0.min(y);
                        y1 = y1.max(y);
                    }
                    if let Some(s) = target.uniform(x0, y0, x1, y1) {
                        if let Some(s) = s {
                            out[index] = value(s);
                        }
                        continue;
                    }
                } else if q.iter().all(|c| c[2] <= 0.0) {
                    continue; // the whole pixel looks away from the plane
                }
                let background = out[index];
                let mut sum = 0.0;
                for &(a, b) in &offsets {
                    let wts = [(1.0 - a) * (1.0 - b), a * (1.0 - b), (1.0 - a) * b, a * b];
                    let mut p = [0.0; 3];
                    for (c, wt) in q.iter().zip(wts) {
                        p[0] += wt * c[0];
                        p[1] += wt * c[1];
                        p[2] += wt * c[2];
                    }
                    sum += if p[2] > 0.0 {
                        target
                            .surface(p[0] / p[2], p[1] / p[2])
                            .map_or(background, value)
                    } else {
                        background
                    };
                }
                out[index] = sum / samples;
            }
            std::mem::swap(&mut top, &mut bottom);
        }
        Ok(out)
    }
}

/// Separable gaussian blur of a row-major image in place (kernel radius ⌈4σ⌉, borders
/// replicated); σ ≤ 0 leaves it unchanged.
pub(crate) fn gaussian_blur(values: &mut [f64], width: usize, height: usize, sigma: f64) {
    crate::model::image::gaussian_blur(values, width, height, sigma, 4.0);
}

/// Standard normal samples from a seeded stream (Box–Muller on 53-bit uniforms).
pub(crate) struct Gaussian {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Gaussian {
    /// Stream `stream` of `seed` (streams keep the random processes of a render independent).
    pub(crate) fn new(seed: u64, stream: u64) -> Gaussian {
        Gaussian {
            rng: seeded(seed, stream),
            spare: None,
        }
    }

    pub(crate) fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let u1 = unit(&mut self.rng);
        let u2 = unit(&mut self.rng);
        let radius = (-2.0 * u1.ln()).sqrt();
        let angle = std::f64::consts::TAU * u2;
        self.spare = Some(radius * angle.sin());
        radius * angle.cos()
    }
}

/// A ChaCha8 generator for one stream of a seed.
pub(crate) fn seeded(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// A uniform number in (0, 1).
pub(crate) fn unit(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::dictionary::builtin;
    use crate::model::marker::Marker;

    fn marker() -> Marker {
        Marker::new(builtin("4x4_50").unwrap(), 3, 220.0, 1, 1).unwrap()
    }

    #[test]
    fn marker_surface_follows_the_cells_in_metres() {
        let m = marker();
        let cell = 0.22 / 6.0;
        // Top-left border cell is black, the quiet zone white, outside nothing.
        assert_eq!(
            m.surface(-0.11 + cell / 2.0, 0.11 - cell / 2.0),
            Some(Surface::InkBlack)
        );
        assert_eq!(
            m.surface(-0.11 - cell / 2.0, 0.0),
            Some(Surface::PaperWhite)
        );
        assert_eq!(m.surface(-0.11 - cell * 1.01, 0.0), None);
        for r in 0..6 {
            for c in 0..6 {
                let x = -0.11 + (c as f64 + 0.5) * cell;
                let y = 0.11 - (r as f64 + 0.5) * cell;
                let expected = if m.is_white(r, c) {
                    Surface::PaperWhite
                } else {
                    Surface::InkBlack
                };
                assert_eq!(m.surface(x, y), Some(expected));
            }
        }
        assert_eq!(m.uniform(0.5, 0.5, 0.6, 0.6), Some(None));
        assert_eq!(
            m.uniform(-0.105, 0.1, -0.1, 0.105),
            Some(Some(Surface::InkBlack))
        );
        assert_eq!(m.uniform(-0.15, 0.0, -0.1, 0.01), None);
        assert_eq!(m.corners_m()[0][0], Point2::new(-0.11, 0.11));
    }

    #[test]
    fn segments_meet_boxes_exactly() {
        let s = [0.0, 0.0, 1.0, 1.0];
        assert!(segment_meets_box(&s, 0.4, 0.4, 0.6, 0.6));
        assert!(!segment_meets_box(&s, 0.6, 0.0, 1.0, 0.3));
        assert!(segment_meets_box(
            &[0.5, -1.0, 0.5, 2.0],
            0.4,
            0.0,
            0.6,
            0.1
        ));
        assert!(!segment_meets_box(
            &[0.5, -1.0, 0.5, -0.5],
            0.4,
            0.0,
            0.6,
            0.1
        ));
    }

    #[test]
    fn blur_keeps_the_mean_and_spreads_an_impulse() {
        let (w, h) = (41, 31);
        let mut v = vec![0.0; w * h];
        v[15 * w + 20] = 1.0;
        gaussian_blur(&mut v, w, h, 1.5);
        let total: f64 = v.iter().sum();
        assert!((total - 1.0).abs() < 1e-9);
        assert!(v[15 * w + 20] < 0.1 && v[15 * w + 21] > 0.0);
    }

    #[test]
    fn gaussian_samples_are_standard_normal_and_seeded() {
        let mut g = Gaussian::new(7, 3);
        let xs: Vec<f64> = (0..20000).map(|_| g.sample()).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.03,
            "{mean} {var}"
        );
        let mut again = Gaussian::new(7, 3);
        assert_eq!(again.sample(), xs[0]);
        assert_ne!(Gaussian::new(7, 4).sample(), xs[0]);
    }
}

//! The spatial-array paper's measurement grid (§4, Tab. 1) rendered in darkness with an
//! on-camera light and tracked by both methods.
//!
//! **Scene.** The default array seen by the paper's camera (752 × 480, 64° horizontal field of
//! view unless another camera is given) from r ∈ {1.0, 1.5, 2.5} m × β ∈ {10°, 30°, 50°, 70°}
//! in the paper's nine groups (a)–(i), azimuths 0°, 10°, … 80°, the camera looking at the
//! origin of g. In darkness only the retroreflective film returns light: a marker's brightness
//! is ∝ R_A(α)/d² (SENSORS.md: R_A of white retroreflective sheeting 800, 550, 345 cd/lx/m² at
//! 4°, 30°, 45° entrance; interpolated linearly, and to 0 at 90° — a model, the paper's film
//! has no published data sheet), with α the entrance angle and d the distance. The camera's
//! auto exposure brings the brightest marker in view to 220 DN, with at most
//! [`MAX_EXPOSURE`] (m², i.e. a marker head-on at 1 m is at most 2 × full scale) so distant
//! markers stay dim. The body and the black print are dark (reflectance 0.05 of the film's);
//! read noise 2 DN, shot noise, 0.5 px blur; each image has its own noise seed.

use crate::designs::array::visibility::viewpoint;
use crate::designs::array::{ArraySpec, MarkerArray, look_at, pose_table as files};
use crate::error::Error;
use crate::estimation::track::{Method, TrackConfig, track};
use crate::model::camera::Camera;
use crate::model::geometry::Point;
use crate::output::drawing::{Drawing, Item, Role};
use crate::sensing::detect::{DetectorConfig, detect};
use crate::simulation::SimulationError;
use crate::simulation::budget::{ErrorBudget, estimate_intrinsics};
use crate::simulation::experiment::triops::{Lighting, lighting_scene};
use crate::simulation::render::{Renderer, VisualScene};
use nalgebra::Point3;

/// Largest auto-exposure factor (m²).
pub const MAX_EXPOSURE: f64 = 2.0;

/// The paper's groups: label, distance (m), elevation (degrees).
pub const GROUPS: [(&str, f64, f64); 9] = [
    ("a", 1.0, 10.0),
    ("b", 1.0, 30.0),
    ("c", 1.0, 50.0),
    ("d", 1.0, 70.0),
    ("e", 1.5, 10.0),
    ("f", 1.5, 30.0),
    ("g", 1.5, 50.0),
    ("h", 2.5, 10.0),
    ("i", 2.5, 30.0),
];

/// The relative retroreflection R_A(α)/R_A(4°) of white sheeting at entrance angle `alpha_deg`.
pub fn retroreflection(alpha_deg: f64) -> f64 {
    let table = [
        (0.0, 800.0),
        (4.0, 800.0),
        (30.0, 550.0),
        (45.0, 345.0),
        (90.0, 0.0),
    ];
    let a = alpha_deg.abs().min(90.0);
    for w in table.windows(2) {
        let ((a0, r0), (a1, r1)) = (w[0], w[1]);
        if a <= a1 {
            return (r0 + (r1 - r0) * (a - a0) / (a1 - a0)) / 800.0;
        }
    }
    0.0
}

/// Settings of the array experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrayExperiment {
    /// The camera.
    pub camera: Camera,
    /// Images per position (the paper's 100).
    pub images: usize,
    /// Seed of the noise.
    pub seed: u64,
    /// The error budget: its intrinsics term (the tracker uses the camera as calibrated) and
    /// its reference term (each camera position as measured) apply; the camera stands still.
    pub budget: ErrorBudget,
}

impl Default for ArrayExperiment {
    fn default() -> ArrayExperiment {
        ArrayExperiment {
            camera: Camera::from_hfov(752, 480, 64.0).expect("a valid camera"),
            images: 100,
            seed: 1,
            budget: ErrorBudget::default().stationary(),
        }
    }
}

/// One group's figures for one method.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MethodFigures {
    /// Position errors (m) of the estimates kept.
    pub errors_m: Vec<f64>,
    /// Images without an estimate.
    pub without_estimate: usize,
    /// Images rejected by the sanity check (average method).
    pub rejected: usize,
}

impl MethodFigures {
    fn stats(&self) -> (f64, f64, f64) {
        let n = self.errors_m.len();
        if n == 0 {
            return (f64::NAN, f64::NAN, f64::NAN);
        }
        let mean = self.errors_m.iter().sum::<f64>() / n as f64;
        let sd = (self
            .errors_m
            .iter()
            .map(|e| (e - mean).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        let mut s = self.errors_m.clone();
        s.sort_by(f64::total_cmp);
        (mean, sd, s[n / 2])
    }
}

/// One group's results.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GroupResult {
    /// Label (a)–(i).
    pub label: String,
    /// Distance (m).
    pub distance_m: f64,
    /// Elevation (degrees).
    pub elevation_deg: f64,
    /// Images rendered.
    pub images: usize,
    /// Markers detected per image.
    pub markers_per_image: f64,
    /// Images with no marker detected.
    pub no_marker: usize,
    /// The joint method.
    pub joint: MethodFigures,
    /// The average method (the paper's).
    pub average: MethodFigures,
}

/// What one tracking method made of one image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The tracker gave no pose (no marker of the map, or none usable).
    NoEstimate,
    /// The average method's 15 % check rejected the pose.
    Rejected,
    /// The camera's position in g (m).
    Position(Point3<f64>),
}

/// One image's result: the markers detected and what each method made of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageResult {
    /// Markers detected.
    pub markers: usize,
    /// The joint fit.
    pub joint: Outcome,
    /// The paper's average with its 15 % check.
    pub average: Outcome,
}

/// One camera position: the array's planes lit as the lighting lights them (in darkness by
/// the on-camera light under auto exposure), and the position as the experimenter measured it.
pub struct ArrayPosition<'a> {
    planes: Vec<crate::model::target::Placed<'a>>,
    scene: VisualScene,
    /// The camera's position in g as measured (the truth when the budget has no reference
    /// term).
    pub measured: Point3<f64>,
}

/// The experiment's world — an array in darkness, a camera with an on-camera light, the
/// tracker on the camera as calibrated — shared by [`array`] and the array's design envelope
/// ([`super::envelope`]) so that both render and track the same way.
pub struct ArrayScene {
    array: MarkerArray,
    map: Vec<crate::designs::array::pose_table::MapMarker>,
    dictionary: std::sync::Arc<crate::model::dictionary::Dictionary>,
    renderer: Renderer,
    calibrated: Camera,
    reference: Option<crate::simulation::budget::ArrayReference>,
    budget_seed: u64,
    scene: VisualScene,
}

impl ArrayScene {
    /// The array of `spec` seen by `camera` under `budget` (its intrinsics and reference terms;
    /// its draws seeded by the budget's seed).
    pub fn new(
        spec: &ArraySpec,
        camera: &Camera,
        budget: &ErrorBudget,
    ) -> Result<ArrayScene, SimulationError> {
        let array = MarkerArray::new(spec)?;
        let map = files::parse_map(
            "array.json",
            &String::from_utf8(files::to_json(&array)).expect("UTF-8"),
        )?
        .0;
        let dictionary = match array.markers.first() {
            Some(m) => m.marker.dictionary().clone(),
            None => {
                return Err(Error::invalid(
                    "array",
                    "it has no marker; allowed: an array with at least one",
                )
                .into());
            }
        };
        let renderer = Renderer::new(*camera).map_err(SimulationError::render("camera"))?;
        budget.validate()?;
        let calibrated = match &budget.intrinsics {
            Some(term) => estimate_intrinsics(camera, false, term, budget.seed)?,
            None => *camera,
        };
        // The budget's reference term, at the array paper's own magnitudes.
        let reference = budget
            .reference
            .map(|_| crate::simulation::budget::ArrayReference::default());
        let scene = VisualScene {
            white_reflectance: 0.9,
            black_reflectance: 0.045,
            background_reflectance: 0.01,
            illumination: 1.0,
            blur_sigma_px: 0.5,
            noise_sigma: 2.0,
            shot_noise: 0.5,
            ..VisualScene::default()
        };
        Ok(ArrayScene {
            array,
            map,
            dictionary,
            renderer,
            calibrated,
            reference,
            budget_seed: budget.seed,
            scene,
        })
    }

    /// The camera at `position` (g, m) looking at g's origin in darkness, as the paper measured;
    /// `measure_seed` seeds the reading of its position.
    pub fn position(&self, position: &Point3<f64>, measure_seed: u64) -> ArrayPosition<'_> {
        self.position_in(position, measure_seed, Lighting::Dark)
    }

    /// [`ArrayScene::position`] under `lighting`. Darkness is the paper's scene (module docs).
    /// By day the markers are lit by an overcast sky, each plane by its sky-view factor
    /// (1 + cos θ) / 2 of an isotropic sky, θ its normal's angle from g's z (up), and the film
    /// and the print reflect it diffusely (0.9 and 0.045); the background is a mid grey (0.5),
    /// as the kit's day scene. Under sun glare the day scene gets the kit's glare blob
    /// ([`lighting_scene`]) over the array's origin.
    pub fn position_in(
        &self,
        position: &Point3<f64>,
        measure_seed: u64,
        lighting: Lighting,
    ) -> ArrayPosition<'_> {
        let c_from_g = look_at(position, &Point3::origin());
        if lighting != Lighting::Dark {
            let sky = |m: &crate::designs::array::ArrayMarker, _: &_| {
                let facing = (position - m.centre()).dot(&m.normal()) > 0.0;
                if facing {
                    (1.0 + m.normal().z) / 2.0
                } else {
                    0.0
                }
            };
            let scene = VisualScene {
                background_reflectance: 0.5,
                glare: lighting_scene(lighting, self.renderer.camera(), &c_from_g).glare,
                ..self.scene.clone()
            };
            return ArrayPosition {
                planes: self.array.placed(&c_from_g, &sky),
                scene,
                measured: self.measured(position, measure_seed),
            };
        }
        // Auto exposure on the brightest facing marker.
        let brightness = |m: &crate::designs::array::ArrayMarker| {
            let to_camera = position - m.centre();
            let d = to_camera.norm();
            let cos = (to_camera / d).dot(&m.normal());
            if cos <= 0.0 {
                0.0
            } else {
                retroreflection(cos.acos().to_degrees()) / (d * d)
            }
        };
        let brightest = self
            .array
            .markers
            .iter()
            .map(brightness)
            .fold(0.0, f64::max);
        let exposure = if brightest > 0.0 {
            (220.0 / 255.0 / 0.9 / brightest).min(MAX_EXPOSURE)
        } else {
            MAX_EXPOSURE
        };
        let planes = self
            .array
            .placed(&c_from_g, &|m, _| exposure * brightness(m));
        ArrayPosition {
            planes,
            scene: self.scene.clone(),
            measured: self.measured(position, measure_seed),
        }
    }

    /// The position as the experimenter measured it.
    fn measured(&self, position: &Point3<f64>, measure_seed: u64) -> Point3<f64> {
        match &self.reference {
            Some(r) => r.measure(position, self.budget_seed ^ measure_seed),
            None => *position,
        }
    }

    /// One image at `at`, its noise seeded by `seed`: detected, then tracked by both methods.
    pub fn image(&self, at: &ArrayPosition, seed: u64) -> Result<ImageResult, SimulationError> {
        let (image, _) = self
            .renderer
            .visual_planes(&at.planes, &at.scene, seed)
            .map_err(SimulationError::render("camera"))?;
        let found = detect(&image, &self.dictionary, &DetectorConfig::default());
        let outcome = |method| {
            let tc = TrackConfig {
                method,
                ..TrackConfig::default()
            };
            match track(&found, &self.map, &self.calibrated, &tc) {
                None => Outcome::NoEstimate,
                Some(t) if t.failed_sanity => Outcome::Rejected,
                Some(t) => Outcome::Position(t.camera_position()),
            }
        };
        Ok(ImageResult {
            markers: found.len(),
            joint: outcome(Method::Joint),
            average: outcome(Method::Average),
        })
    }
}

/// Runs the experiment; `progress` is called after each position.
pub fn array(
    config: &ArrayExperiment,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<GroupResult>, SimulationError> {
    if config.images == 0 || config.images > 10_000 {
        return Err(Error::invalid(
            "images",
            format!(
                "{} is out of range; allowed 1..=10000 per position",
                config.images
            ),
        )
        .into());
    }
    let budget = config.budget.clone().seeded(config.seed);
    let world = ArrayScene::new(&ArraySpec::default(), &config.camera, &budget)?;
    let total = GROUPS.len() * 9;
    let mut done = 0;
    let mut out = Vec::new();
    let empty = || MethodFigures {
        errors_m: Vec::new(),
        without_estimate: 0,
        rejected: 0,
    };
    for (label, r, elevation) in GROUPS {
        let mut g = GroupResult {
            label: label.to_string(),
            distance_m: r,
            elevation_deg: elevation,
            images: 0,
            markers_per_image: 0.0,
            no_marker: 0,
            joint: empty(),
            average: empty(),
        };
        let mut markers = 0usize;
        for a in 0..9 {
            let azimuth = 10.0 * a as f64;
            let at = world.position(&viewpoint(r, elevation, azimuth), done as u64);
            for k in 0..config.images {
                let seed = config
                    .seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add((done * config.images + k) as u64);
                let image = world.image(&at, seed)?;
                g.images += 1;
                markers += image.markers;
                if image.markers == 0 {
                    g.no_marker += 1;
                }
                for (outcome, figures) in
                    [(image.joint, &mut g.joint), (image.average, &mut g.average)]
                {
                    match outcome {
                        Outcome::NoEstimate => figures.without_estimate += 1,
                        Outcome::Rejected => figures.rejected += 1,
                        Outcome::Position(p) => figures.errors_m.push((p - at.measured).norm()),
                    }
                }
            }
            done += 1;
            progress(done, total);
        }
        g.markers_per_image = markers as f64 / g.images.max(1) as f64;
        out.push(g);
    }
    Ok(out)
}

/// The paper's figures beside ours: the table as markdown.
pub fn markdown(results: &[GroupResult], config: &ArrayExperiment) -> String {
    let mut s = format!(
        "# The spatial-array experiment in simulation\n\nCamera {}x{} px, fx {:.1} px; {} images per position, 9 azimuths (0-80 deg) per group; darkness, on-camera light (see `src/simulation/experiment/array.rs`). Error budget: {} (errors against each camera position as measured).\n\n",
        config.camera.width,
        config.camera.height,
        config.camera.fx,
        config.images,
        config.budget.terms()
    );
    s.push_str("| group | r (m) | elevation | images | markers / image | no marker | joint: mean ± sd (mm) | joint median (mm) | joint no estimate | average: mean ± sd (mm) | average median (mm) | average no estimate | average rejected |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let mm = |v: f64| {
        if v.is_nan() {
            "-".to_string()
        } else {
            format!("{:.1}", v * 1000.0)
        }
    };
    for g in results {
        let (jm, js, jmed) = g.joint.stats();
        let (am, asd, amed) = g.average.stats();
        s.push_str(&format!(
            "| ({}) | {} | {}° | {} | {:.2} | {} | {} ± {} | {} | {} | {} ± {} | {} | {} | {} |\n",
            g.label,
            g.distance_m,
            g.elevation_deg,
            g.images,
            g.markers_per_image,
            g.no_marker,
            mm(jm),
            mm(js),
            mm(jmed),
            g.joint.without_estimate,
            mm(am),
            mm(asd),
            mm(amed),
            g.average.without_estimate,
            g.average.rejected
        ));
    }
    let by_r = |r: f64, f: &dyn Fn(&GroupResult) -> &MethodFigures| {
        let mut e: Vec<f64> = results
            .iter()
            .filter(|g| g.distance_m == r && g.label != "h")
            .flat_map(|g| f(g).errors_m.clone())
            .collect();
        e.sort_by(f64::total_cmp);
        e.get(e.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let images: usize = results
        .iter()
        .filter(|g| g.label != "h")
        .map(|g| g.images)
        .sum();
    let markers: f64 = results
        .iter()
        .filter(|g| g.label != "h")
        .map(|g| g.markers_per_image * g.images as f64)
        .sum();
    let no_marker: usize = results
        .iter()
        .filter(|g| g.label != "h")
        .map(|g| g.no_marker)
        .sum();
    let rejected: usize = results
        .iter()
        .filter(|g| g.label != "h")
        .map(|g| g.average.rejected)
        .sum();
    s.push_str(&format!(
        "\n| figure (groups a-g, i, as the paper counts) | paper | average (simulated) | joint (simulated) |\n|---|---|---|---|\n| median error at 1.0 m (mm) | 30 | {} | {} |\n| median error at 1.5 m (mm) | 100 | {} | {} |\n| median error at 2.5 m (mm) | 210 | {} | {} |\n| markers detected per image | 1.69 | {:.2} | (same images) |\n| images without a detection | 510 of 7200 | {} of {} | |\n| images rejected by the 15 % check | 78 | {} | - |\n| estimates in group (h) | 0 | {} | {} |\n",
        mm(by_r(1.0, &|g| &g.average)), mm(by_r(1.0, &|g| &g.joint)),
        mm(by_r(1.5, &|g| &g.average)), mm(by_r(1.5, &|g| &g.joint)),
        mm(by_r(2.5, &|g| &g.average)), mm(by_r(2.5, &|g| &g.joint)),
        markers / images.max(1) as f64, no_marker, images, rejected,
        results.iter().find(|g| g.label == "h").map_or(0, |g| g.average.errors_m.len()),
        results.iter().find(|g| g.label == "h").map_or(0, |g| g.joint.errors_m.len()),
    ));
    s.push_str(
        "\nWhat the paper's medians would take: they grow about in proportion to the distance \
         (30 / 100 / 210 mm at 1 / 1.5 / 2.5 m are 1.7°, 3.8° and 4.8° seen from the array), \
         as an error in orientation does — the array body's pose in the room, or its markers' \
         tilts as built, a few degrees off their M_{m_i,g} — while the budget's terms here \
         (the camera as calibrated from board views; each position measured to the paper's \
         10 mm and the array turned to its azimuth within 0.5°, about 9 mm at 1 m) add about \
         10 mm at 1 m and less than the distance's share beyond.\n",
    );
    s
}

/// A box plot of the errors per group (log scale, 0.1 mm … 1 m), both methods side by side.
pub fn boxplot(results: &[GroupResult]) -> Drawing {
    let (left, bottom, height) = (22.0, 14.0, 80.0);
    let slot = 16.0;
    let w = left + results.len() as f64 * slot + 6.0;
    let mut d = Drawing::new(
        w,
        bottom + height + 14.0,
        "array experiment: position errors per group",
    );
    d.description = "Box plots of the position error per group (log scale): left box joint, right box average; whiskers 5th-95th percentile.".into();
    let y_of = |e: f64| bottom + height * ((e.max(1e-4).log10() + 4.0) / 4.0).clamp(0.0, 1.0);
    let mut lines = Vec::new();
    let mut text = Vec::new();
    for (decade, label) in [
        (1e-4, "0.1 mm"),
        (1e-3, "1 mm"),
        (1e-2, "10 mm"),
        (1e-1, "100 mm"),
        (1.0, "1 m"),
    ] {
        let y = y_of(decade);
        lines.push(Item::Line {
            points: vec![Point::new(left - 2.0, y), Point::new(w - 4.0, y)],
            closed: false,
            width_mm: 0.1,
            dash_mm: Some(1.0),
        });
        text.push(Item::Text {
            at: Point::new(2.0, y - 1.0),
            size_mm: 2.5,
            text: label.into(),
        });
    }
    for (k, g) in results.iter().enumerate() {
        let x0 = left + k as f64 * slot;
        text.push(Item::Text {
            at: Point::new(x0 + 4.0, 6.0),
            size_mm: 3.0,
            text: format!("({})", g.label),
        });
        for (offset, f) in [(2.0, &g.joint), (8.0, &g.average)] {
            lines.extend(super::box_lines(
                &f.errors_m,
                x0 + offset,
                5.0,
                (0.05, 0.95),
                &y_of,
            ));
        }
    }
    text.push(Item::Text {
        at: Point::new(left, bottom + height + 6.0),
        size_mm: 3.0,
        text: "position error per group: left joint, right average (paper)".into(),
    });
    d.layer("plot", Role::Label).items = lines;
    d.layer("text", Role::Label).items = text;
    d
}

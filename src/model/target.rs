//! What a sensor sees of a design: the [`Target`] trait (the surface at every point of a planar
//! target, and the markers on it for the ground truth), the [`Surface`] materials and a
//! [`Placed`] target in a scene. Designs implement it (a printed marker here, the circle board
//! and the array's markers in [`crate::designs`]); the renderers of [`crate::simulation`] read it.

use crate::model::camera::CameraFromTarget;
use crate::model::marker::Marker;
use nalgebra::Point2;

/// What a point of a target is made of; each scene gives every surface its value
/// (reflectance, temperature, …).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// The white of a print (paper).
    PaperWhite,
    /// The black of a print (ink or toner).
    InkBlack,
    /// White retroreflective tape (on the ArTuga marker's aluminium).
    Tape,
    /// Cork painted black (the ArTuga marker's black cells and border).
    Cork,
    /// Bare aluminium (where the tape's inset leaves it uncovered).
    Aluminium,
    /// Aluminium painted black (the circle board's discs): dark to a visual camera, hot (high
    /// emissivity, on the bed) to a thermal one.
    BlackAluminium,
    /// Cork painted white (the circle board's plate): light to a visual camera, cold to a
    /// thermal one.
    WhiteCork,
    /// Aluminium painted white (a grid board's kit without tape): light to a visual camera, hot
    /// (high emissivity, on the bed) to a thermal one, diffuse to a LiDAR.
    WhiteAluminium,
    /// A grey between the scene's black (0) and white (1), in every modality.
    Grey(f64),
}

/// Which sensor a scene models, for the surfaces whose paint and material disagree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sensor {
    /// Reflected light: paint decides.
    Visual,
    /// Emitted heat: the material (and its emissivity) decides.
    Thermal,
}

impl Surface {
    /// The surface's value in a scene of `sensor` that gives the dark surfaces (ink, cork;
    /// cold ones to a thermal camera) `dark`, the light ones (paper, tape; hot ones) `light`
    /// and bare aluminium `aluminium`; a grey level in 0..=1 (non-finite reads as 0) lies
    /// linearly between dark and light. Painted aluminium is dark to the eye and hot to a
    /// thermal camera; painted cork light and cold.
    pub fn value(self, sensor: Sensor, dark: f64, light: f64, aluminium: f64) -> f64 {
        match (self, sensor) {
            (Surface::BlackAluminium, Sensor::Visual) | (Surface::WhiteCork, Sensor::Thermal) => {
                dark
            }
            (Surface::BlackAluminium, Sensor::Thermal) | (Surface::WhiteCork, Sensor::Visual) => {
                light
            }
            (s, _) => s.value_by_paint(dark, light, aluminium),
        }
    }

    fn value_by_paint(self, dark: f64, light: f64, aluminium: f64) -> f64 {
        match self {
            Surface::PaperWhite | Surface::Tape | Surface::WhiteCork | Surface::WhiteAluminium => {
                light
            }
            Surface::InkBlack | Surface::Cork | Surface::BlackAluminium => dark,
            Surface::Aluminium => aluminium,
            Surface::Grey(level) => {
                let l = if level.is_finite() {
                    level.clamp(0.0, 1.0)
                } else {
                    0.0
                };
                dark + l * (light - dark)
            }
        }
    }
}

/// Something planar that can be rendered: its appearance at every point of its plane, and the
/// markers on it for the ground truth.
///
/// Coordinates are in the *target frame*: metres, origin at the target centre, x right, y up
/// as printed, the target in the plane z = 0 facing +z.
pub trait Target {
    /// The surface at (`x_m`, `y_m`), or `None` off the target.
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface>;

    /// `Some(s)` when every point of the box [`x0_m`, `x1_m`] × [`y0_m`, `y1_m`] has the same
    /// appearance `s` (`Some(None)`: entirely off the target); `None` when unknown or mixed.
    /// A wrong `Some` would render wrongly; `None` is always safe (the pixel is supersampled).
    fn uniform(&self, x0_m: f64, y0_m: f64, x1_m: f64, y1_m: f64) -> Option<Option<Surface>> {
        let _ = (x0_m, y0_m, x1_m, y1_m);
        None
    }

    /// The ids of the markers on the target, in the order of [`Target::corners_m`].
    fn ids(&self) -> Vec<usize>;

    /// Per marker, its four outer corners (outer edge of the black border) in the target
    /// frame, OpenCV's order: top-left, top-right, bottom-right, bottom-left as printed.
    fn corners_m(&self) -> Vec<[Point2<f64>; 4]>;
}

/// Test support: over a `width_mm` × `height_mm` target centred on the origin, every
/// `step_m` box that [`Target::uniform`] calls uniform has that surface at its corners and
/// centre (a wrong `Some` would hide an edge from the renderer).
#[cfg(test)]
pub(crate) fn assert_uniform_agrees(
    t: &impl Target,
    (width_mm, height_mm): (f64, f64),
    step_m: f64,
) {
    let mut y = -height_mm / 2000.0;
    while y < height_mm / 2000.0 {
        let mut x = -width_mm / 2000.0;
        while x < width_mm / 2000.0 {
            if let Some(Some(s)) = t.uniform(x, y, x + step_m, y + step_m) {
                for (u, v) in [(0.0, 0.0), (0.5, 0.5), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)] {
                    assert_eq!(t.surface(x + u * step_m, y + v * step_m), Some(s));
                }
            }
            x += step_m;
        }
        y += step_m;
    }
}

/// A printed marker: the quiet zone (paper white) and white cells are [`Surface::PaperWhite`],
/// the border and black cells [`Surface::InkBlack`]; its extent includes the quiet zone. Side
/// lengths are converted from millimetres to metres.
impl Target for Marker {
    fn surface(&self, x_m: f64, y_m: f64) -> Option<Surface> {
        let (row, col) = marker_cell(self, x_m, y_m)?;
        Some(marker_cell_surface(self, row, col))
    }

    fn uniform(&self, x0_m: f64, y0_m: f64, x1_m: f64, y1_m: f64) -> Option<Option<Surface>> {
        let h = self.extent_mm() / 2000.0;
        if x1_m < -h || x0_m > h || y1_m < -h || y0_m > h {
            return Some(None);
        }
        if x0_m < -h || x1_m > h || y0_m < -h || y1_m > h {
            return None;
        }
        let (r0, c0) = marker_cell(self, x0_m, y1_m)?;
        let (r1, c1) = marker_cell(self, x1_m, y0_m)?;
        if (r1 - r0 + 1) * (c1 - c0 + 1) > 16 {
            return None;
        }
        let first = marker_cell_surface(self, r0, c0);
        for r in r0..=r1 {
            for c in c0..=c1 {
                if marker_cell_surface(self, r, c) != first {
                    return None;
                }
            }
        }
        Some(Some(first))
    }

    fn ids(&self) -> Vec<usize> {
        vec![self.id()]
    }

    fn corners_m(&self) -> Vec<[Point2<f64>; 4]> {
        vec![
            self.corners_mm()
                .map(|p| Point2::new(p.x / 1000.0, p.y / 1000.0)),
        ]
    }
}

/// (row, col) of the cell of the whole design (quiet zone included, row 0 at the top) under a
/// point, or `None` outside the design.
fn marker_cell(marker: &Marker, x_m: f64, y_m: f64) -> Option<(i64, i64)> {
    let cells = (marker.cells_per_side() + 2 * marker.quiet_zone_cells()) as i64;
    let cell = marker.cell_mm();
    let h = marker.extent_mm() / 2.0;
    let col = ((x_m * 1000.0 + h) / cell).floor();
    let row = ((h - y_m * 1000.0) / cell).floor();
    if !(0.0..cells as f64).contains(&col) || !(0.0..cells as f64).contains(&row) {
        return None;
    }
    Some((row as i64, col as i64))
}

fn marker_cell_surface(marker: &Marker, row: i64, col: i64) -> Surface {
    let q = marker.quiet_zone_cells() as i64;
    let n = marker.cells_per_side() as i64;
    let inside = |i: i64| (q..q + n).contains(&i);
    if inside(row) && inside(col) && !marker.is_white((row - q) as usize, (col - q) as usize) {
        Surface::InkBlack
    } else {
        Surface::PaperWhite
    }
}

/// A target placed in a multi-target scene ([`Renderer::visual_planes`](crate::simulation::render::Renderer::visual_planes)).
pub struct Placed<'a> {
    /// The target.
    pub target: &'a dyn Target,
    /// M_{camera,target}.
    pub pose: CameraFromTarget,
    /// Brightness factor applied to its reflectances (1 = as the scene says).
    pub gain: f64,
}

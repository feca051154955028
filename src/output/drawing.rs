//! The neutral drawing every design produces and every 2D exporter serialises.
//!
//! A [`Drawing`] is a page-sized canvas in **millimetres**, origin at the lower-left corner,
//! x right, y up (as PDF and DXF; the SVG and PNG writers flip y). It holds named [`Layer`]s,
//! each with a [`Role`] that tells a fabricator what to do with it, painted in order.

use crate::model::geometry::{Point, Region};

/// What a layer is for; exporters pick colours and stroke styles from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Printed artwork: filled black and white areas.
    Print,
    /// Through-cuts: outlines only, red hairline in SVG.
    Cut,
    /// Score or guide lines: outlines only, blue in SVG.
    Score,
    /// Engraving or marking: black.
    Engrave,
    /// Labels, captions and marks that are not part of the design: black text and lines.
    Label,
}

/// Fill colour of printed areas.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tone {
    /// Black ink (or the dark material).
    Black,
    /// White (paper, or the light material).
    White,
    /// A grey level, 0 = black … 255 = white (previews of materials and sensor images).
    Grey(u8),
}

impl Tone {
    /// The grey level, 0 = black … 255 = white.
    pub fn level(self) -> u8 {
        match self {
            Tone::Black => 0,
            Tone::White => 255,
            Tone::Grey(v) => v,
        }
    }
}

/// One thing on a layer.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A polygon with holes. Filled with `fill` on print layers, outlined on cut/score layers.
    Region {
        /// The shape (mm).
        region: Region,
        /// Fill on print layers; ignored for outline roles.
        fill: Tone,
    },
    /// A circle (mm): filled on print layers, outlined on cut/score layers.
    Circle {
        /// Centre (mm).
        centre: Point,
        /// Radius (mm).
        radius_mm: f64,
        /// Fill on print layers.
        fill: Tone,
    },
    /// An open or closed polyline drawn with a stroke of `width_mm` (0 = hairline).
    Line {
        /// Vertices (mm).
        points: Vec<Point>,
        /// Whether the last point joins the first.
        closed: bool,
        /// Stroke width (mm); 0 means the thinnest line the device draws.
        width_mm: f64,
        /// Dash length (mm) for dashed guides; `None` for solid.
        dash_mm: Option<f64>,
    },
    /// A line of text, left-aligned, its baseline starting at `at`.
    Text {
        /// Start of the baseline (mm).
        at: Point,
        /// Cap-to-descender font size (mm).
        size_mm: f64,
        /// The text (ASCII, so every PDF viewer's built-in Helvetica shows it).
        text: String,
    },
}

/// A named layer of items with one role.
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// Layer name (becomes the SVG group id / PDF layer name).
    pub name: String,
    /// What the layer is for.
    pub role: Role,
    /// Items, painted in order.
    pub items: Vec<Item>,
}

/// A page-sized drawing in millimetres (origin lower-left, y up).
#[derive(Debug, Clone, PartialEq)]
pub struct Drawing {
    /// Width of the canvas (mm).
    pub width_mm: f64,
    /// Height of the canvas (mm).
    pub height_mm: f64,
    /// Title (SVG `<title>`, PDF title).
    pub title: String,
    /// One-paragraph description of what the drawing is (SVG `<desc>`).
    pub description: String,
    /// Layers, painted in order.
    pub layers: Vec<Layer>,
}

impl Drawing {
    /// An empty drawing of the given size.
    pub fn new(width_mm: f64, height_mm: f64, title: &str) -> Drawing {
        Drawing {
            width_mm,
            height_mm,
            title: title.to_string(),
            description: String::new(),
            layers: Vec::new(),
        }
    }

    /// Adds a layer and returns it for filling.
    pub fn layer(&mut self, name: &str, role: Role) -> &mut Layer {
        self.layers.push(Layer {
            name: name.to_string(),
            role,
            items: Vec::new(),
        });
        self.layers.last_mut().expect("just pushed")
    }

    /// Places `other` with its lower-left corner at (`dx`, `dy`), merging layers by name.
    pub fn place(&mut self, other: &Drawing, dx: f64, dy: f64) {
        for layer in &other.layers {
            let items = layer.items.iter().map(|item| item.translated(dx, dy));
            match self
                .layers
                .iter_mut()
                .find(|l| l.name == layer.name && l.role == layer.role)
            {
                Some(existing) => existing.items.extend(items),
                None => self.layers.push(Layer {
                    name: layer.name.clone(),
                    role: layer.role,
                    items: items.collect(),
                }),
            }
        }
    }
}

impl Item {
    /// The same item moved by (`dx`, `dy`).
    pub fn translated(&self, dx: f64, dy: f64) -> Item {
        let shift = |p: &Point| Point::new(p.x + dx, p.y + dy);
        match self {
            Item::Region { region, fill } => Item::Region {
                region: region.translated(dx, dy),
                fill: *fill,
            },
            Item::Circle {
                centre,
                radius_mm,
                fill,
            } => Item::Circle {
                centre: shift(centre),
                radius_mm: *radius_mm,
                fill: *fill,
            },
            Item::Line {
                points,
                closed,
                width_mm,
                dash_mm,
            } => Item::Line {
                points: points.iter().map(shift).collect(),
                closed: *closed,
                width_mm: *width_mm,
                dash_mm: *dash_mm,
            },
            Item::Text { at, size_mm, text } => Item::Text {
                at: shift(at),
                size_mm: *size_mm,
                text: text.clone(),
            },
        }
    }
}

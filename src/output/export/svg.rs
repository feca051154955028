//! SVG writer: one user unit = 1 mm (`width="…mm"`, `viewBox` in mm), y flipped to SVG's down.
//!
//! Print layers are black/white fills; cut layers `fill="none"` with a red (`#FF0000`) 0.01 mm
//! hairline, score layers blue (`#0000FF`), engrave and label layers black. In every path the
//! inner contours (holes) come before the outer one, so a laser cuts holes before it frees the
//! part. Each layer is a `<g>` with the layer's name as id and its role in `data-role`.

use super::num;
use crate::model::geometry::Point;
use crate::output::drawing::{Drawing, Item, Role, Tone};
use svg::Document;
use svg::node::element::{Circle, Description, Group, Path, Polyline, Text, Title};

/// Hairline width for cut and score outlines (mm).
pub const HAIRLINE_MM: f64 = 0.01;

fn stroke_colour(role: Role) -> &'static str {
    match role {
        Role::Cut => "#FF0000",
        Role::Score => "#0000FF",
        Role::Print | Role::Engrave | Role::Label => "#000000",
    }
}

fn fill_colour(tone: Tone) -> String {
    let v = tone.level();
    format!("#{v:02X}{v:02X}{v:02X}")
}

/// Serialises a drawing as an SVG document.
pub fn to_svg(drawing: &Drawing) -> String {
    let h = drawing.height_mm;
    let xy = |p: &Point| format!("{},{}", num(p.x), num(h - p.y));
    let ring = |points: &[Point]| {
        let mut d = String::new();
        for (i, p) in points.iter().enumerate() {
            d.push_str(if i == 0 { "M" } else { "L" });
            d.push_str(&xy(p));
        }
        d.push('Z');
        d
    };
    let mut document = Document::new()
        .set("width", format!("{}mm", num(drawing.width_mm)))
        .set("height", format!("{}mm", num(drawing.height_mm)))
        .set(
            "viewBox",
            format!("0 0 {} {}", num(drawing.width_mm), num(drawing.height_mm)),
        )
        .add(Title::new(drawing.title.as_str()));
    if !drawing.description.is_empty() {
        document = document
            .add(Description::new().add(svg::node::Text::new(drawing.description.as_str())));
    }
    for layer in &drawing.layers {
        let outline = matches!(layer.role, Role::Cut | Role::Score);
        let role = serde_json::to_value(layer.role)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let mut group = Group::new()
            .set("id", layer.name.as_str())
            .set("data-role", role);
        let paint = |element: Path, fill: Tone| {
            if outline {
                element
                    .set("fill", "none")
                    .set("stroke", stroke_colour(layer.role))
                    .set("stroke-width", num(HAIRLINE_MM))
            } else {
                element.set("fill", fill_colour(fill)).set("stroke", "none")
            }
        };
        for item in &layer.items {
            group = match item {
                Item::Region { region, fill } => {
                    let mut d = String::new();
                    for hole in &region.holes {
                        d.push_str(&ring(hole));
                    }
                    d.push_str(&ring(&region.outer));
                    group.add(paint(
                        Path::new().set("d", d).set("fill-rule", "evenodd"),
                        *fill,
                    ))
                }
                Item::Circle {
                    centre,
                    radius_mm,
                    fill,
                } => {
                    let circle = Circle::new()
                        .set("cx", num(centre.x))
                        .set("cy", num(h - centre.y))
                        .set("r", num(*radius_mm));
                    group.add(if outline {
                        circle
                            .set("fill", "none")
                            .set("stroke", stroke_colour(layer.role))
                            .set("stroke-width", num(HAIRLINE_MM))
                    } else {
                        circle.set("fill", fill_colour(*fill)).set("stroke", "none")
                    })
                }
                Item::Line {
                    points,
                    closed,
                    width_mm,
                    dash_mm,
                } => {
                    let mut pts: Vec<String> = points.iter().map(xy).collect();
                    if *closed && let Some(first) = pts.first().cloned() {
                        pts.push(first);
                    }
                    let width = if *width_mm > 0.0 {
                        *width_mm
                    } else {
                        HAIRLINE_MM
                    };
                    let mut line = Polyline::new()
                        .set("points", pts.join(" "))
                        .set("fill", "none")
                        .set("stroke", stroke_colour(layer.role))
                        .set("stroke-width", num(width));
                    if let Some(dash) = dash_mm {
                        line =
                            line.set("stroke-dasharray", format!("{} {}", num(*dash), num(*dash)));
                    }
                    group.add(line)
                }
                Item::Text { at, size_mm, text } => group.add(
                    Text::new(text.as_str())
                        .set("x", num(at.x))
                        .set("y", num(h - at.y))
                        .set("font-family", "Helvetica, Arial, sans-serif")
                        .set("font-size", num(*size_mm))
                        .set("fill", "#000000"),
                ),
            };
        }
        document = document.add(group);
    }
    let mut out = document.to_string();
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Region;

    #[test]
    fn root_size_is_in_millimetres_and_y_is_flipped() {
        let mut drawing = Drawing::new(100.0, 50.0, "t");
        drawing.layer("art", Role::Print).items.push(Item::Region {
            region: Region::rectangle(0.0, 0.0, 10.0, 10.0),
            fill: Tone::Black,
        });
        let svg = to_svg(&drawing);
        assert!(svg.contains("width=\"100mm\""), "{svg}");
        assert!(svg.contains("height=\"50mm\""));
        assert!(svg.contains("viewBox=\"0 0 100 50\""));
        assert!(svg.contains("M0,50L10,50L10,40L0,40Z"), "{svg}");
    }

    #[test]
    fn cut_layers_are_red_hairlines_with_holes_first() {
        let mut drawing = Drawing::new(10.0, 10.0, "t");
        let mut region = Region::rectangle(0.0, 0.0, 10.0, 10.0);
        region.holes.push(vec![
            Point::new(4.0, 4.0),
            Point::new(4.0, 6.0),
            Point::new(6.0, 6.0),
            Point::new(6.0, 4.0),
        ]);
        drawing.layer("cut", Role::Cut).items.push(Item::Region {
            region,
            fill: Tone::Black,
        });
        let svg = to_svg(&drawing);
        assert!(svg.contains("stroke=\"#FF0000\"") && svg.contains("stroke-width=\"0.01\""));
        assert!(svg.contains("fill=\"none\""));
        assert!(svg.contains("d=\"M4,6L4,4L6,4L6,6ZM0,10"), "{svg}");
    }
}

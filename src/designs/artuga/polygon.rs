//! Boolean operations and offsets on [`Region`]s, through the `i_overlay` crate.
//!
//! This is the crate's one seam to polygon clipping: everything else works on `Region`s.
//! `i_overlay` was chosen because it is pure Rust, maintained, handles polygons with holes in
//! floating point with an exact integer core (used here with 64-bit integers: for a plate of
//! a metre the grid is far finer than f64's own precision), and offsets with mitred joins (so
//! the square corners of cells stay square under kerf compensation).

use crate::model::geometry::{Point, Region, signed_area};
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::float::single::SingleFloatOverlay;
use i_overlay::mesh::float::outline::offset::OutlineOffset;
use i_overlay::mesh::float::style::{LineJoin, OutlineStyle};

type Shapes = Vec<Vec<Vec<[f64; 2]>>>;

fn to_shapes(regions: &[Region]) -> Shapes {
    regions
        .iter()
        .map(|r| {
            std::iter::once(&r.outer)
                .chain(r.holes.iter())
                .map(|ring| ring.iter().map(|p| [p.x, p.y]).collect())
                .collect()
        })
        .collect()
}

fn from_shapes(shapes: Shapes) -> Vec<Region> {
    let ring =
        |c: &Vec<[f64; 2]>| -> Vec<Point> { c.iter().map(|p| Point::new(p[0], p[1])).collect() };
    let mut regions: Vec<Region> = shapes
        .into_iter()
        .filter(|s| !s.is_empty())
        .map(|s| {
            let mut outer = ring(&s[0]);
            if signed_area(&outer) < 0.0 {
                outer.reverse();
            }
            let holes = s[1..]
                .iter()
                .map(|h| {
                    let mut h = ring(h);
                    if signed_area(&h) > 0.0 {
                        h.reverse();
                    }
                    h
                })
                .collect();
            Region { outer, holes }
        })
        .filter(|r| r.area() > 1e-12)
        .collect();
    // i_overlay's output order depends on its internal sweep; sort for deterministic files.
    regions.sort_by(|a, b| {
        let key = |r: &Region| {
            let (mut x, mut y) = (f64::MAX, f64::MAX);
            for p in &r.outer {
                if p.y < y || (p.y == y && p.x < x) {
                    x = p.x;
                    y = p.y;
                }
            }
            (y, x)
        };
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    regions
}

fn overlay(subject: &[Region], clip: &[Region], rule: OverlayRule) -> Vec<Region> {
    let s = to_shapes(subject);
    let c = to_shapes(clip);
    if s.is_empty() && c.is_empty() {
        return Vec::new();
    }
    from_shapes(s.overlay_as::<i64>(&c, rule, FillRule::NonZero))
}

/// The union of regions, as separate connected regions with their holes.
pub fn union(a: &[Region], b: &[Region]) -> Vec<Region> {
    overlay(a, b, OverlayRule::Union)
}

/// What is in `a` but not in `b`.
pub fn difference(a: &[Region], b: &[Region]) -> Vec<Region> {
    if b.is_empty() {
        return overlay(a, &[], OverlayRule::Union);
    }
    overlay(a, b, OverlayRule::Difference)
}

/// What is in both.
pub fn intersection(a: &[Region], b: &[Region]) -> Vec<Region> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    overlay(a, b, OverlayRule::Intersect)
}

/// Every edge moved outward by `distance_mm` (inward when negative), corners kept sharp (mitre):
/// parts grow, their holes shrink. A zero distance returns the regions unchanged.
pub fn offset(regions: &[Region], distance_mm: f64) -> Vec<Region> {
    if distance_mm == 0.0 || regions.is_empty() {
        return regions.to_vec();
    }
    let style = OutlineStyle::new(distance_mm).line_join(LineJoin::Miter(0.1));
    from_shapes(to_shapes(regions).outline_as::<i64>(&style))
}

/// Total area.
pub fn area(regions: &[Region]) -> f64 {
    regions.iter().map(Region::area).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_keeps_square_corners_and_grows_by_the_distance() {
        let square = Region::rectangle(0.0, 0.0, 10.0, 10.0);
        let grown = offset(std::slice::from_ref(&square), 0.15);
        assert_eq!(grown.len(), 1);
        assert!(
            (area(&grown) - 10.3f64.powi(2)).abs() < 1e-6,
            "{}",
            area(&grown)
        );
        assert_eq!(grown[0].outer.len(), 4, "mitred corners stay square");
        let back = offset(&grown, -0.15);
        assert!((area(&back) - 100.0).abs() < 1e-6);
    }

    #[test]
    fn a_hole_shrinks_when_its_part_grows() {
        let mut ring = Region::rectangle(0.0, 0.0, 10.0, 10.0);
        ring.holes.push(vec![
            Point::new(3.0, 3.0),
            Point::new(3.0, 7.0),
            Point::new(7.0, 7.0),
            Point::new(7.0, 3.0),
        ]);
        let grown = offset(&[ring], 0.5);
        assert!((area(&grown) - (11.0 * 11.0 - 3.0 * 3.0)).abs() < 1e-6);
    }

    #[test]
    fn booleans_of_squares() {
        let a = Region::rectangle(0.0, 0.0, 2.0, 2.0);
        let b = Region::rectangle(1.0, 1.0, 2.0, 2.0);
        assert!(
            (area(&union(std::slice::from_ref(&a), std::slice::from_ref(&b))) - 7.0).abs() < 1e-9
        );
        assert!(
            (area(&difference(
                std::slice::from_ref(&a),
                std::slice::from_ref(&b)
            )) - 3.0)
                .abs()
                < 1e-9
        );
        assert!((area(&intersection(&[a], &[b])) - 1.0).abs() < 1e-9);
    }
}

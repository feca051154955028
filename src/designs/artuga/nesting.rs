//! Nesting: laying a material's pieces onto stock sheets.
//!
//! Shelf packing of the pieces' bounding boxes, tallest first, each placed upright or turned by
//! 90° (whichever fits the current shelf), with at least `gap_mm` between pieces and from the
//! sheet edge. Simple and predictable; for the few dozen pieces of a marker it uses sheets well.

use crate::model::geometry::{Point, Region};

/// Where one piece goes: sheet index, rotation and the translation applied after it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// 0-based sheet.
    pub sheet: usize,
    /// Whether the piece is turned 90° counter-clockwise about the origin before translating.
    pub rotated: bool,
    /// Translation (mm) applied after the optional rotation.
    pub dx: f64,
    /// Translation (mm) applied after the optional rotation.
    pub dy: f64,
}

impl Placement {
    /// The placed copy of a point.
    pub fn apply(&self, p: Point) -> Point {
        let q = if self.rotated {
            Point::new(-p.y, p.x)
        } else {
            p
        };
        Point::new(q.x + self.dx, q.y + self.dy)
    }

    /// The placed copy of a region.
    pub fn apply_region(&self, region: &Region) -> Region {
        let ring = |r: &Vec<Point>| r.iter().map(|p| self.apply(*p)).collect();
        Region {
            outer: ring(&region.outer),
            holes: region.holes.iter().map(ring).collect(),
        }
    }
}

/// Bounding box (x0, y0, x1, y1) of regions.
pub fn bounds(regions: &[Region]) -> (f64, f64, f64, f64) {
    regions.iter().flat_map(|r| r.outer.iter()).fold(
        (f64::MAX, f64::MAX, f64::MIN, f64::MIN),
        |(x0, y0, x1, y1), p| (x0.min(p.x), y0.min(p.y), x1.max(p.x), y1.max(p.y)),
    )
}

/// Packs items (each a set of regions, e.g. one piece's cut outline) onto sheets of
/// `sheet_w × sheet_h` mm. Returns one placement per item, in input order, or the index of the
/// first item that fits no sheet in either orientation.
pub fn pack(
    items: &[Vec<Region>],
    sheet_w: f64,
    sheet_h: f64,
    gap_mm: f64,
) -> Result<Vec<Placement>, usize> {
    let sizes: Vec<(f64, f64, f64, f64)> = items.iter().map(|r| bounds(r)).collect();
    let fits =
        |w: f64, h: f64| w + 2.0 * gap_mm <= sheet_w + 1e-9 && h + 2.0 * gap_mm <= sheet_h + 1e-9;
    for (i, &(x0, y0, x1, y1)) in sizes.iter().enumerate() {
        let (w, h) = (x1 - x0, y1 - y0);
        if !fits(w, h) && !fits(h, w) {
            return Err(i);
        }
    }
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by(|&a, &b| {
        let ha = sizes[a].3 - sizes[a].1;
        let hb = sizes[b].3 - sizes[b].1;
        hb.partial_cmp(&ha)
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(&b))
    });
    let mut placements = vec![
        Placement {
            sheet: 0,
            rotated: false,
            dx: 0.0,
            dy: 0.0
        };
        items.len()
    ];
    // Shelves fill from the top of the sheet (y down from sheet_h), left to right.
    let (mut sheet, mut shelf_top, mut shelf_height, mut cursor) =
        (0usize, sheet_h - gap_mm, 0.0f64, gap_mm);
    for i in order {
        let (x0, y0, x1, y1) = sizes[i];
        let (w, h) = (x1 - x0, y1 - y0);
        // Prefer upright; turn when only the turned piece fits the sheet.
        let rotated = !fits(w, h);
        let (pw, ph) = if rotated { (h, w) } else { (w, h) };
        if cursor + pw + gap_mm > sheet_w + 1e-9 {
            shelf_top -= shelf_height + gap_mm;
            cursor = gap_mm;
            shelf_height = 0.0;
        }
        if shelf_top - ph < gap_mm - 1e-9 {
            sheet += 1;
            shelf_top = sheet_h - gap_mm;
            cursor = gap_mm;
            shelf_height = 0.0;
        }
        // Lower-left corner of the placed bounding box.
        let (left, bottom) = (cursor, shelf_top - ph);
        let (dx, dy) = if rotated {
            // Rotation maps (x, y) → (−y, x): the box becomes [−y1, −y0] × [x0, x1].
            (left + y1, bottom - x0)
        } else {
            (left - x0, bottom - y0)
        };
        placements[i] = Placement {
            sheet,
            rotated,
            dx,
            dy,
        };
        cursor += pw + gap_mm;
        shelf_height = shelf_height.max(ph);
    }
    Ok(placements)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placed_pieces_stay_on_their_sheet_and_apart() {
        let items: Vec<Vec<Region>> = (0..30)
            .map(|i| {
                vec![Region::rectangle(
                    i as f64,
                    -(i as f64),
                    40.0 + (i % 5) as f64 * 10.0,
                    30.0,
                )]
            })
            .collect();
        let placements = pack(&items, 200.0, 150.0, 1.0).unwrap();
        let placed: Vec<(usize, (f64, f64, f64, f64))> = items
            .iter()
            .zip(&placements)
            .map(|(r, p)| (p.sheet, bounds(&[p.apply_region(&r[0])])))
            .collect();
        for (i, (sheet, (x0, y0, x1, y1))) in placed.iter().enumerate() {
            assert!(
                *x0 >= 1.0 - 1e-9
                    && *y0 >= 1.0 - 1e-9
                    && *x1 <= 199.0 + 1e-9
                    && *y1 <= 149.0 + 1e-9,
                "{i}"
            );
            for (other, (s2, (a0, b0, a1, b1))) in placed.iter().enumerate().skip(i + 1) {
                if s2 == sheet {
                    let apart = a0 >= &(x1 + 1.0 - 1e-9)
                        || x0 >= &(a1 + 1.0 - 1e-9)
                        || b0 >= &(y1 + 1.0 - 1e-9)
                        || y0 >= &(b1 + 1.0 - 1e-9);
                    assert!(apart, "{i} and {other} overlap or are closer than the gap");
                }
            }
        }
        assert!(placements.iter().map(|p| p.sheet).max().unwrap() >= 1);
    }

    #[test]
    fn a_piece_is_turned_when_only_that_fits_and_refused_when_nothing_fits() {
        let tall = vec![vec![Region::rectangle(0.0, 0.0, 50.0, 180.0)]];
        let p = pack(&tall, 200.0, 100.0, 1.0).unwrap();
        assert!(p[0].rotated);
        let (x0, y0, x1, y1) = bounds(&[p[0].apply_region(&tall[0][0])]);
        assert!(x0 >= 1.0 - 1e-9 && y0 >= 1.0 - 1e-9 && x1 <= 199.0 + 1e-9 && y1 <= 99.0 + 1e-9);
        assert_eq!(
            pack(
                &[vec![Region::rectangle(0.0, 0.0, 300.0, 300.0)]],
                200.0,
                100.0,
                1.0
            ),
            Err(0)
        );
    }
}

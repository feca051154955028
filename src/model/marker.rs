//! A square fiducial marker: dictionary code + black border + white quiet zone, in millimetres.
//!
//! **Conventions.** The *marker frame* has its origin at the marker centre, x right, y up (as
//! printed), z out of the face. `side_mm` is the outer edge of the black border, the length
//! OpenCV calls the marker length. The grid has `bits + 2·border` cells per side; cell (row, col)
//! counts from the top-left cell, row 0 at the top. Corners are always listed top-left,
//! top-right, bottom-right, bottom-left of the printed marker — OpenCV's order. The quiet zone is
//! a white frame `quiet_zone` cells wide around the border.

use crate::model::dictionary::{Code, Dictionary};
use crate::model::geometry::{Point, Region, grid_regions};
use std::sync::Arc;
use thiserror::Error;

/// Largest border and quiet zone, in cells, that a marker may have.
pub const MAX_FRAME_CELLS: usize = 16;

/// The smallest marker side (mm) a workshop can make: about a printer's or a laser's finest
/// features, a few cells of 0.1-0.2 mm.
pub const MIN_SIDE_MM: f64 = 1.0;

/// Why a marker cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MarkerError {
    /// The id is not in the dictionary.
    #[error("id: {id} is not in dictionary {dictionary}; allowed 0..={max}")]
    IdOutOfRange {
        /// Requested id.
        id: usize,
        /// Dictionary name.
        dictionary: String,
        /// Largest id.
        max: usize,
    },
    /// The side length is below [`MIN_SIDE_MM`] (or not a number).
    #[error(
        "size: {} mm is out of range; allowed {MIN_SIDE_MM} mm to {} m",
        crate::model::units::display_mm(*side_mm),
        crate::model::units::MAX_LENGTH_M
    )]
    Size {
        /// Requested side (mm).
        side_mm: f64,
    },
    /// Border width out of range.
    #[error("border: {cells} cells is out of range; allowed 1..={MAX_FRAME_CELLS}")]
    Border {
        /// Requested border (cells).
        cells: usize,
    },
    /// Quiet zone out of range.
    #[error("quiet-zone: {cells} cells is out of range; allowed 0..={MAX_FRAME_CELLS}")]
    QuietZone {
        /// Requested quiet zone (cells).
        cells: usize,
    },
}

/// A marker ready to draw or fabricate (see the module doc for frames and corner order).
#[derive(Debug, Clone)]
pub struct Marker {
    dictionary: Arc<Dictionary>,
    id: usize,
    code: Code,
    side_mm: f64,
    border_cells: usize,
    quiet_zone_cells: usize,
}

impl Marker {
    /// A marker of `dictionary` id `id`, `side_mm` across the outer edge of its black border,
    /// with a border of `border_cells` (OpenCV's default 1) and a white quiet zone of
    /// `quiet_zone_cells` (default 1).
    ///
    /// ```
    /// let d = artuga::model::dictionary::builtin("4x4_50").unwrap();
    /// let m = artuga::model::marker::Marker::new(d, 7, 220.0, 1, 1).unwrap();
    /// assert_eq!(m.cells_per_side(), 6);
    /// assert!((m.extent_mm() - 220.0 * 8.0 / 6.0).abs() < 1e-9);
    /// ```
    pub fn new(
        dictionary: Arc<Dictionary>,
        id: usize,
        side_mm: f64,
        border_cells: usize,
        quiet_zone_cells: usize,
    ) -> Result<Marker, MarkerError> {
        let code = dictionary
            .code(id)
            .ok_or_else(|| MarkerError::IdOutOfRange {
                id,
                dictionary: dictionary.name().to_string(),
                max: dictionary.len() - 1,
            })?;
        if !side_mm.is_finite() || side_mm < MIN_SIDE_MM {
            return Err(MarkerError::Size { side_mm });
        }
        if !(1..=MAX_FRAME_CELLS).contains(&border_cells) {
            return Err(MarkerError::Border {
                cells: border_cells,
            });
        }
        if quiet_zone_cells > MAX_FRAME_CELLS {
            return Err(MarkerError::QuietZone {
                cells: quiet_zone_cells,
            });
        }
        Ok(Marker {
            dictionary,
            id,
            code,
            side_mm,
            border_cells,
            quiet_zone_cells,
        })
    }

    /// The dictionary.
    pub fn dictionary(&self) -> &Arc<Dictionary> {
        &self.dictionary
    }

    /// The id.
    pub fn id(&self) -> usize {
        self.id
    }

    /// The outer edge of the black border (mm).
    pub fn side_mm(&self) -> f64 {
        self.side_mm
    }

    /// Border width in cells.
    pub fn border_cells(&self) -> usize {
        self.border_cells
    }

    /// Quiet-zone width in cells.
    pub fn quiet_zone_cells(&self) -> usize {
        self.quiet_zone_cells
    }

    /// Cells per side of the black square: bits + 2 · border.
    pub fn cells_per_side(&self) -> usize {
        self.dictionary.bits() + 2 * self.border_cells
    }

    /// Side of one cell (mm).
    pub fn cell_mm(&self) -> f64 {
        self.side_mm / self.cells_per_side() as f64
    }

    /// Side of the whole design including the quiet zone (mm).
    pub fn extent_mm(&self) -> f64 {
        self.side_mm + 2.0 * self.quiet_zone_cells as f64 * self.cell_mm()
    }

    /// Whether cell (row, col) of the black square is white (row 0 at the top; the border is
    /// black; `row, col < cells_per_side()`).
    pub fn is_white(&self, row: usize, col: usize) -> bool {
        self.code
            .square_cell(self.dictionary.bits(), self.border_cells, row, col)
    }

    /// The four corners of cell (row, col) in the marker frame (mm): top-left, top-right,
    /// bottom-right, bottom-left.
    pub fn cell_corners_mm(&self, row: usize, col: usize) -> [Point; 4] {
        let s = self.cell_mm();
        let left = -self.side_mm / 2.0 + col as f64 * s;
        let top = self.side_mm / 2.0 - row as f64 * s;
        [
            Point::new(left, top),
            Point::new(left + s, top),
            Point::new(left + s, top - s),
            Point::new(left, top - s),
        ]
    }

    /// The marker's four outer corners (outer edge of the black border) in the marker frame
    /// (mm), in OpenCV's order: top-left, top-right, bottom-right, bottom-left.
    pub fn corners_mm(&self) -> [Point; 4] {
        let h = self.side_mm / 2.0;
        [
            Point::new(-h, h),
            Point::new(h, h),
            Point::new(h, -h),
            Point::new(-h, -h),
        ]
    }

    /// The black areas (border and black cells) in the marker frame (mm), one region per
    /// edge-connected set of black cells.
    pub fn black_regions(&self) -> Vec<Region> {
        let n = self.cells_per_side();
        let h = self.side_mm / 2.0;
        grid_regions(n, n, -h, -h, self.cell_mm(), |r, c| !self.is_white(r, c))
    }

    /// The white areas (white cells and the quiet zone) in the marker frame (mm), one region per
    /// edge-connected set of white cells.
    pub fn white_regions(&self) -> Vec<Region> {
        let q = self.quiet_zone_cells;
        let n = self.cells_per_side();
        let h = self.extent_mm() / 2.0;
        grid_regions(n + 2 * q, n + 2 * q, -h, -h, self.cell_mm(), |r, c| {
            let inside = |i: usize| (q..q + n).contains(&i);
            !(inside(r) && inside(c)) || self.is_white(r - q, c - q)
        })
    }

    /// `"4x4_50 id 7"`.
    pub fn title(&self) -> String {
        format!("{} id {}", self.dictionary.name(), self.id)
    }

    /// The caption facts: dictionary, id, side, cell, border, quiet zone.
    pub fn description(&self) -> String {
        use crate::model::units::format_mm;
        format!(
            "Dictionary {}, id {}, marker side {} mm (outer edge of the black border), cell {} mm, border {} cell(s), quiet zone {} cell(s)",
            self.dictionary.name(),
            self.id,
            format_mm(self.side_mm),
            format_mm(self.cell_mm()),
            self.border_cells,
            self.quiet_zone_cells
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::dictionary::builtin;

    fn marker(id: usize) -> Marker {
        Marker::new(builtin("4x4_50").unwrap(), id, 60.0, 1, 1).unwrap()
    }

    #[test]
    fn black_and_white_areas_tile_the_whole_design() {
        for id in [0, 7, 49] {
            let m = marker(id);
            let black: f64 = m.black_regions().iter().map(Region::area).sum();
            let white: f64 = m.white_regions().iter().map(Region::area).sum();
            assert!((black + white - m.extent_mm().powi(2)).abs() < 1e-6);
        }
    }

    #[test]
    fn corners_are_in_opencv_order_with_y_up() {
        let c = marker(0).corners_mm();
        assert!(
            c[0].x < c[1].x && c[0].y == c[1].y,
            "top-left then top-right"
        );
        assert!(c[1].y > c[2].y, "then bottom-right, below");
        assert!(c[3].x < c[2].x, "then bottom-left");
        assert_eq!(c[0], Point::new(-30.0, 30.0));
    }

    #[test]
    fn cells_follow_the_code_and_the_border_is_black() {
        let m = marker(0);
        let code = builtin("4x4_50").unwrap().code(0).unwrap();
        for r in 0..6 {
            for c in 0..6 {
                let expected =
                    (1..5).contains(&r) && (1..5).contains(&c) && code.cell(4, r - 1, c - 1);
                assert_eq!(m.is_white(r, c), expected);
            }
        }
        let tl = m.cell_corners_mm(0, 0);
        assert_eq!(tl[0], Point::new(-30.0, 30.0));
        assert_eq!(tl[2], Point::new(-20.0, 20.0));
    }

    #[test]
    fn out_of_range_inputs_are_refused_with_the_field_name() {
        let d = builtin("4x4_50").unwrap();
        let e = Marker::new(d.clone(), 50, 60.0, 1, 1).unwrap_err();
        assert_eq!(
            e.to_string(),
            "id: 50 is not in dictionary 4x4_50; allowed 0..=49"
        );
        assert!(Marker::new(d.clone(), 0, 0.0, 1, 1).is_err());
        assert!(Marker::new(d.clone(), 0, 60.0, 0, 1).is_err());
        assert!(Marker::new(d, 0, 60.0, 1, 17).is_err());
    }
}

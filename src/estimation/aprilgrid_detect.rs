//! Finding an AprilGrid in an image: the marker detector's tag36h11 tags (two-cell border)
//! → each tag's corners as grid points in Kalibr's numbering → a view when enough tags are
//! seen.
//!
//! Kalibr's `GridCalibrationTargetAprilgrid::computeObservation` does the same with its own
//! AprilTag detector; the rules kept from it: a tag with a corner within
//! [`MIN_BORDER_DISTANCE_PX`] of the image's edge is dropped (its corners may be
//! extrapolated), ids beyond the grid are dropped, and a view counts with at least
//! [`AprilGrid::min_tags_per_view`] tags (Kalibr's `max(tagRows, tagCols) + 1`, so the tags
//! seen are never one row or column alone). Where Kalibr aborts on a duplicated id (a stray
//! tag in the scene), both detections of that id are dropped here instead.
//!
//! The tag corners start from the detector's sub-pixel edge fit ([`crate::sensing::detect`]:
//! the outer edge of the black border) and are then refined as the X-junctions they are, where
//! the border meets a corner square (Kalibr refines them with `cornerSubPix` likewise); the edge
//! fit alone is biased by about 0.2 px on a blurred thermal image. They are mapped from the
//! detector's order (the code's top-left, top-right, bottom-right, bottom-left, which on an
//! AprilGrid — its tags printed turned by a half turn, [`crate::designs::board::aprilgrid`] —
//! are the printed tag's bottom-right, bottom-left, top-left, top-right) to Kalibr's
//! (bottom-left, bottom-right, top-right, top-left as printed: [`AprilGrid::tag_point_ids`]).

use crate::designs::board::AprilGrid;
use crate::designs::board::aprilgrid::{BORDER_CELLS, DICTIONARY};
use crate::model::dictionary::builtin;
use crate::model::image::GrayRef;
use crate::sensing::detect::{DetectorConfig, detect};
use nalgebra::Point2;

/// Kalibr's `minBorderDistance`: tags with a corner closer to the image's edge (px) are
/// dropped.
pub const MIN_BORDER_DISTANCE_PX: f64 = 4.0;

/// One tag of the grid seen in an image.
#[derive(Debug, Clone, PartialEq)]
pub struct GridTag {
    /// Its id (0..tagCols·tagRows).
    pub id: usize,
    /// Its grid points, Kalibr's order: bottom-left, bottom-right, top-right, top-left.
    pub point_ids: [usize; 4],
    /// Its corners (px, OpenCV's convention), in the order of `point_ids`.
    pub corners: [Point2<f64>; 4],
}

/// The AprilGrid in an image.
#[derive(Debug, Clone, PartialEq)]
pub struct AprilGridDetection {
    /// The tags seen, by increasing id.
    pub tags: Vec<GridTag>,
}

impl AprilGridDetection {
    /// The view for calibration: all the grid's points in Kalibr's order, NaN where a point
    /// was not seen (see [`crate::estimation::calibrate::Views`]).
    pub fn points(&self, board: &AprilGrid) -> Vec<Point2<f64>> {
        let mut out = vec![Point2::new(f64::NAN, f64::NAN); board.point_count()];
        for t in &self.tags {
            for (&i, &p) in t.point_ids.iter().zip(&t.corners) {
                out[i] = p;
            }
        }
        out
    }
}

/// The grid's tags in `image` (8-bit; read 16-bit images through
/// [`crate::formats::image::read_gray`]), every one kept whatever their number; see
/// [`detect_aprilgrid`] for a view.
pub fn grid_tags<'a>(image: impl Into<GrayRef<'a>>, board: &AprilGrid) -> Vec<GridTag> {
    let image = image.into();
    let dict = builtin(DICTIONARY).expect("tag36h11 is built in");
    let mut config = DetectorConfig::default();
    config.decode.border_cells = BORDER_CELLS;
    // Every tag of a grid touches its four corner squares, and through a blurred lens (a
    // thermal camera, the heated kit's conducting aluminium) the necks between them are wider
    // than the one erosion the marker detector's default spends on cutting them. Measured on
    // 12 thermal renders of the 4x3 kit (80 mm tags, 10 px per cell, the calibration test's
    // views): one erosion read 103 of the 144 tags, two erosions 141.
    config.quads.max_pinch_px = 2;
    let found = detect(image, &dict, &config);
    let (w, h) = (f64::from(image.width), f64::from(image.height));
    let d = MIN_BORDER_DISTANCE_PX;
    let inside = |p: &Point2<f64>| p.x >= d && p.y >= d && p.x <= w - d && p.y <= h - d;
    let mut tags: Vec<GridTag> = found
        .iter()
        .filter(|t| t.corners.iter().all(inside))
        .filter_map(|t| {
            let point_ids = board.tag_point_ids(t.id)?;
            // The code's corners: printed bottom-right, bottom-left, top-left, top-right.
            let [br, bl, tl, tr] = t.corners;
            Some(GridTag {
                id: t.id,
                point_ids,
                corners: [bl, br, tr, tl],
            })
        })
        .collect();
    tags.sort_by_key(|t| t.id);
    let duplicated: Vec<usize> = tags
        .windows(2)
        .filter(|w| w[0].id == w[1].id)
        .map(|w| w[0].id)
        .collect();
    tags.retain(|t| !duplicated.contains(&t.id));
    refine_corners(image, board, &mut tags);
    tags
}

/// Every tag corner refined as the X-junction it is (the tag's black border meets a black
/// corner square across the white gaps), as Kalibr refines its tag corners with `cornerSubPix`:
/// the checkerboard's saddle refinement in a window of 0.4 × the smaller of the border's width
/// (two cells, a fifth of the tag) and the corner square's side (spacing × the tag), so that
/// it never reaches the tag's data cells.
fn refine_corners(image: GrayRef<'_>, board: &AprilGrid, tags: &mut [GridTag]) {
    let mut starts = Vec::new();
    for t in tags.iter() {
        let c = &t.corners;
        let side = (0..4).map(|k| (c[(k + 1) % 4] - c[k]).norm()).sum::<f64>() / 4.0;
        let half = (0.4 * side * board.spacing().min(0.2)).clamp(1.5, 15.0);
        starts.extend(c.iter().map(|&p| (p, half)));
    }
    let refined = crate::estimation::checker_detect::refine_saddles(image, &starts);
    for (t, chunk) in tags.iter_mut().zip(refined.chunks(4)) {
        t.corners.copy_from_slice(chunk);
    }
}

/// The AprilGrid in `image`: its tags when at least [`AprilGrid::min_tags_per_view`] are
/// seen, else `None`.
pub fn detect_aprilgrid<'a>(
    image: impl Into<GrayRef<'a>>,
    board: &AprilGrid,
) -> Option<AprilGridDetection> {
    let tags = grid_tags(image, board);
    (tags.len() >= board.min_tags_per_view()).then_some(AprilGridDetection { tags })
}

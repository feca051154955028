//! Finding a ChArUco board in an image: the marker detector's markers → each ChArUco corner
//! predicted from the homographies of the markers beside it → sub-pixel on the saddle → the
//! corners with their ids, partial views allowed.
//!
//! OpenCV's `CharucoDetector::detectBoard` without a camera does the same
//! (`interpolateCornersCharucoLocalHom`): one homography per detected marker, from its four
//! object corners to its image corners; each ChArUco corner is the mean of its projections
//! through the homographies of its detected adjacent markers (the two markers in the white
//! squares on its diagonal, [`Charuco::corner_markers`]), then refined by `cornerSubPix` in a
//! window kept inside the squares; a corner is returned only when at least `minMarkers` of its
//! two markers are detected (`CharucoParameters::minMarkers`, default 2 — measured with
//! OpenCV 5.1: hiding marker 0 of a 5 × 7 board drops corners 0 and 1, which it touches).
//!
//! Here: markers by [`crate::sensing::detect`] (ids beyond the board's dropped, a duplicated
//! id dropped with its twin), the same local prediction, the refinement the checkerboard
//! detector uses ([`crate::estimation::checker_detect::refine_saddles`]) in a disc of radius
//! 0.7 × the image distance from the prediction to the nearest corner of its markers (the
//! marker's border is that far: a larger window would see its edges), at most 15 px, and
//! [`CharucoConfig::min_markers`] as OpenCV's. A corner whose prediction falls outside the
//! image is not reported. Last, OpenCV's `checkMarkers` test (on by default): each corner's
//! markers must have the corner the board puts nearest it nearer than their other parts and
//! than any other marker's centre, else the markers are not where this board puts them (a
//! board of the other layout, another board of the same dictionary) and no corner is returned
//! (`board_checks`).

use crate::designs::board::Charuco;
use crate::estimation::checker_detect::refine_saddles;
use crate::model::image::GrayRef;
use crate::sensing::detect::decode::{Homography, apply, square_to_quad};
use crate::sensing::detect::{DetectorConfig, detect};
use nalgebra::Point2;

/// How ChArUco corners are kept.
#[derive(Debug, Clone, PartialEq)]
pub struct CharucoConfig {
    /// A corner is kept when at least this many of its two adjacent markers are detected
    /// (OpenCV's `CharucoParameters::minMarkers`; 1 or 2, default 2 as OpenCV's).
    pub min_markers: usize,
}

impl Default for CharucoConfig {
    fn default() -> CharucoConfig {
        CharucoConfig { min_markers: 2 }
    }
}

/// A marker of the board seen in an image.
#[derive(Debug, Clone, PartialEq)]
pub struct CharucoMarker {
    /// Its id (0..the board's marker count).
    pub id: usize,
    /// Its corners (px, OpenCV's convention): top-left, top-right, bottom-right, bottom-left as
    /// printed (OpenCV's order).
    pub corners: [Point2<f64>; 4],
}

/// The ChArUco board in an image.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CharucoDetection {
    /// The markers seen, by increasing id.
    pub markers: Vec<CharucoMarker>,
    /// The ChArUco corners found, by increasing id (OpenCV's `charucoIds`).
    pub corner_ids: Vec<usize>,
    /// Their positions (px, OpenCV's convention), in the order of `corner_ids`
    /// (`charucoCorners`).
    pub corners: Vec<Point2<f64>>,
}

impl CharucoDetection {
    /// The view for calibration: every ChArUco corner in OpenCV's order, NaN where it was not
    /// found (see [`crate::estimation::calibrate::Views`]).
    pub fn points(&self, board: &Charuco) -> Vec<Point2<f64>> {
        let mut out = vec![Point2::new(f64::NAN, f64::NAN); board.corner_count()];
        for (&id, &p) in self.corner_ids.iter().zip(&self.corners) {
            out[id] = p;
        }
        out
    }

    /// Whether the corners found span at least two rows and two columns of the board (so that
    /// they are not on one line and give a pose).
    pub fn is_view(&self, board: &Charuco) -> bool {
        let w = board.cols() - 1;
        let spans = |f: &dyn Fn(usize) -> usize| {
            self.corner_ids
                .first()
                .is_some_and(|&a| self.corner_ids.iter().any(|&b| f(b) != f(a)))
        };
        spans(&|id| id / w) && spans(&|id| id % w)
    }
}

/// The board's markers and ChArUco corners in `image` (8-bit; read 16-bit images through
/// [`crate::formats::image::read_gray`]), with OpenCV's rule for keeping a corner.
pub fn detect_charuco<'a>(image: impl Into<GrayRef<'a>>, board: &Charuco) -> CharucoDetection {
    detect_charuco_with(image, board, &CharucoConfig::default())
}

/// [`detect_charuco`] with `config`.
pub fn detect_charuco_with<'a>(
    image: impl Into<GrayRef<'a>>,
    board: &Charuco,
    config: &CharucoConfig,
) -> CharucoDetection {
    let image = image.into();
    // The board's corners are placed from its markers' corners, so only markers read by their
    // cells' own levels are used: with the markers read through their blur too (small thermal
    // markers), the thermal ChArUco calibration of the interop tests put cx 1.21 px off, past
    // its 1 px bound.
    let mut detector = DetectorConfig::default();
    detector.decode.blur_max_cell_px = 0.0;
    let found = detect(image, board.dictionary(), &detector);
    let mut markers: Vec<CharucoMarker> = found
        .iter()
        .filter(|m| m.id < board.marker_count())
        .map(|m| CharucoMarker {
            id: m.id,
            corners: m.corners,
        })
        .collect();
    markers.sort_by_key(|m| m.id);
    let duplicated: Vec<usize> = markers
        .windows(2)
        .filter(|w| w[0].id == w[1].id)
        .map(|w| w[0].id)
        .collect();
    markers.retain(|m| !duplicated.contains(&m.id));
    // Per marker id, the homography from its unit square (board frame, y down, origin at
    // its top-left corner, side 1 = markerLength) to the image.
    let mut homographies = vec![None; board.marker_count()];
    for m in &markers {
        homographies[m.id] = square_to_quad(&m.corners).map(|h| (h, m.corners));
    }
    let object = board.object_points_m();
    let (w, h) = (f64::from(image.width), f64::from(image.height));
    let mut ids = Vec::new();
    let mut starts = Vec::new();
    for (id, p) in object.iter().enumerate() {
        let near = board.corner_markers(id);
        let seen = near.iter().filter(|&&k| homographies[k].is_some()).count();
        if seen == 0 || seen < config.min_markers {
            continue;
        }
        let (px, py) = (p.x * 1000.0, p.y * 1000.0);
        let mut predictions = Vec::with_capacity(2);
        let mut nearest = f64::MAX;
        for &k in &near {
            let Some((hom, corners)) = homographies[k] else {
                continue;
            };
            let tl = board.marker_corners_mm(k)[0];
            let m = board.marker_mm();
            let q = apply(&hom, (px - tl.x) / m, (py - tl.y) / m);
            predictions.push(q);
            for c in corners {
                nearest = nearest.min((c - q).norm());
            }
        }
        let predicted = Point2::from(
            predictions
                .iter()
                .fold(nalgebra::Vector2::zeros(), |acc, q| acc + q.coords)
                / seen as f64,
        );
        if !(predicted.x >= 0.0
            && predicted.y >= 0.0
            && predicted.x <= w - 1.0
            && predicted.y <= h - 1.0)
        {
            continue;
        }
        ids.push(id);
        starts.push((predicted, (0.7 * nearest).clamp(2.0, 15.0)));
    }
    let mut corners = refine_saddles(image, &starts);
    if !board_checks(board, &markers, &homographies, &ids, &corners) {
        ids.clear();
        corners.clear();
    }
    CharucoDetection {
        markers,
        corner_ids: ids,
        corners,
    }
}

/// A detected marker's homography (its unit square to the image) and image corners.
type Seen = (Homography, [Point2<f64>; 4]);

/// OpenCV's `checkMarkers` test (`CharucoParameters::checkMarkers`, on by default) on the
/// refined corners: for each corner, the corner of each of its markers that the board puts
/// nearest it must be nearer than the midpoints of that marker's two edges from there, and
/// no other marker's centre may be nearer than those corners; otherwise the markers are not
/// where the board puts them (a board of the other layout, markers of another board of the
/// same dictionary) and no corner is returned.
fn board_checks(
    board: &Charuco,
    markers: &[CharucoMarker],
    homographies: &[Option<Seen>],
    ids: &[usize],
    corners: &[Point2<f64>],
) -> bool {
    let object = board.object_points_m();
    ids.iter().zip(corners).all(|(&id, &c)| {
        let near = board.corner_markers(id);
        let p = Point2::new(object[id].x * 1000.0, object[id].y * 1000.0);
        let mut reach = 0.0f64;
        for &k in &near {
            let Some((_, mc)) = homographies[k] else {
                continue;
            };
            let obj = board.marker_corners_mm(k);
            let n = (0..4)
                .min_by(|&a, &b| (obj[a] - p).norm().total_cmp(&(obj[b] - p).norm()))
                .expect("four corners");
            let d = (mc[n] - c).norm();
            let mid = |m: usize| Point2::from((mc[m].coords + mc[n].coords) / 2.0);
            if (mid((n + 1) % 4) - c)
                .norm()
                .min((mid((n + 3) % 4) - c).norm())
                < d
            {
                return false;
            }
            reach = reach.max(d);
        }
        let other = markers
            .iter()
            .filter(|m| !near.contains(&m.id))
            .map(|m| {
                let centre = m
                    .corners
                    .iter()
                    .fold(nalgebra::Vector2::zeros(), |a, q| a + q.coords)
                    / 4.0;
                (Point2::from(centre) - c).norm()
            })
            .fold(f64::MAX, f64::min);
        reach <= other
    })
}

//! Stage 5: reconciling detections.
//!
//! One marker can be found twice (from the normal and the inverted pass, or a candidate from
//! its border and one from a dark region around it). Detections whose centres lie within half a
//! side of each other are the same marker: the one with fewer corrected bits, then the higher
//! confidence, then the larger, is kept.

use super::Detection;

/// Removes duplicates, keeping the best of each group; the result is sorted by id then x.
pub fn reconcile(mut detections: Vec<Detection>) -> Vec<Detection> {
    detections.sort_by(|a, b| {
        a.hamming
            .cmp(&b.hamming)
            .then(b.confidence.total_cmp(&a.confidence))
            .then(b.side_px().total_cmp(&a.side_px()))
    });
    let mut kept: Vec<Detection> = Vec::new();
    for d in detections {
        let c = d.centre();
        let duplicate = kept
            .iter()
            .any(|k| (k.centre() - c).norm() < 0.5 * k.side_px().min(d.side_px()));
        if !duplicate {
            kept.push(d);
        }
    }
    kept.sort_by(|a, b| {
        a.id.cmp(&b.id)
            .then(a.corners[0].x.total_cmp(&b.corners[0].x))
    });
    kept
}

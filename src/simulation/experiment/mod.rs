//! The papers' experiments in simulation: [`array`](mod@array) (the spatial-array paper's grid, §4, Tab. 1),
//! [`triops`] (the ArTuga paper's cage characterisation, Table 1, and detection rate versus
//! altitude, Fig. 14, with the dark and sun-glare scenes of §4.3.2), and a synthetic
//! [`flight`] of that rig recorded as MCAP.

pub mod array;
pub mod envelope;
pub mod flight;
pub mod triops;

pub use array::*;

/// The lines of one box of a box plot: the quartile box and the median across `x .. x + width`,
/// and whiskers from the box to the `whiskers` quantiles (e.g. (0.05, 0.95), or (0, 1) for
/// min–max); `y_of` maps an error to the plot's y. Nothing for no errors.
pub(crate) fn box_lines(
    errors: &[f64],
    x: f64,
    width: f64,
    whiskers: (f64, f64),
    y_of: &dyn Fn(f64) -> f64,
) -> Vec<crate::output::drawing::Item> {
    use crate::model::geometry::Point;
    use crate::output::drawing::Item;
    if errors.is_empty() {
        return Vec::new();
    }
    let mut e = errors.to_vec();
    e.sort_by(f64::total_cmp);
    let q = |p: f64| y_of(e[((e.len() - 1) as f64 * p).round() as usize]);
    let (lo, q1, med, q3, hi) = (q(whiskers.0), q(0.25), q(0.5), q(0.75), q(whiskers.1));
    let line = |points: Vec<Point>, closed, width_mm| Item::Line {
        points,
        closed,
        width_mm,
        dash_mm: None,
    };
    let mid = x + width / 2.0;
    vec![
        line(
            vec![
                Point::new(x, q1),
                Point::new(x + width, q1),
                Point::new(x + width, q3),
                Point::new(x, q3),
            ],
            true,
            0.25,
        ),
        line(
            vec![Point::new(x, med), Point::new(x + width, med)],
            false,
            0.5,
        ),
        line(vec![Point::new(mid, lo), Point::new(mid, q1)], false, 0.15),
        line(vec![Point::new(mid, q3), Point::new(mid, hi)], false, 0.15),
    ]
}

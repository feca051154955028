//! The stages: threshold, clustering, per-cluster plane, square and code.

use super::plane;
use super::square::{self, Layout, Planar, Square, Template};
use super::{CLUSTER_VOXEL_CELLS, LidarDetection, LidarDetector, LidarError};
use crate::formats::cloud::{CloudPoint, PointCloud};
use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};
use std::collections::HashMap;

/// Largest distance (m) a return may lie from the marker plane along its line of sight.
const RANGE_SLACK_M: f64 = 0.3;

/// Codes and turns that soft-decision decoding fits in full.
const SOFT_HYPOTHESES: usize = 8;

/// Smallest margin of fitted cost (squared label units: 1 is one return wholly on the wrong
/// side) by which the soft-decoded code must beat the runner-up. Above 1, no single return
/// (a halo point, a return displaced by range noise) can swap the decision; the extra half
/// is margin. Measured on 160 random poses at 2.5–4 m (`tests/lidar.rs`): with no margin at
/// all, 2 ids were wrong; from 0.5 up, none.
const SOFT_MIN_GAP: f64 = 1.5;

/// Most returns the coarse square fit uses (about 25 per cell of the ArTuga's 8 × 8 grid).
const COARSE_POINTS: usize = 1600;

/// Histogram bins of Otsu's threshold.
const OTSU_BINS: usize = 1024;

/// Smallest share of the quiet zone's returns that must read bright, and of the border's that
/// must read dark, for a cluster to be a marker.
const MIN_LAYOUT_SHARE: f64 = 0.6;

/// Fewest returns on the quiet zone and on the border (margins excluded) to judge them.
const MIN_LAYOUT_RETURNS: usize = 3;

pub(super) fn run(
    detector: &LidarDetector,
    cloud: &PointCloud,
) -> Result<Vec<LidarDetection>, LidarError> {
    cloud.validate()?;
    let config = &detector.config;
    let (mut lo, mut hi) = (f32::MAX, f32::MIN);
    for p in cloud.returns() {
        lo = lo.min(p.intensity);
        hi = hi.max(p.intensity);
    }
    if lo == 0.0 && hi == 0.0 {
        return Err(LidarError::ZeroIntensity);
    }
    let threshold = match config.min_intensity {
        Some(t) => t,
        None => otsu(cloud, lo, hi),
    };
    let bright: Vec<usize> = (0..cloud.points.len())
        .filter(|&i| {
            let p = &cloud.points[i];
            p.is_return() && p.intensity >= threshold
        })
        .collect();
    let layout = Layout::new(
        config.side_m,
        detector.dictionary.bits(),
        config.border_cells,
        config.quiet_zone_cells,
    );
    let mut clusters = cluster(&cloud.points, &bright, CLUSTER_VOXEL_CELLS * layout.cell);
    clusters.sort_by_key(|c| std::cmp::Reverse(c.len()));
    let mut found: Vec<LidarDetection> = Vec::new();
    for (k, members) in clusters.iter().enumerate() {
        if members.len() < config.min_points {
            break;
        }
        if let Some(d) = candidate(detector, cloud, members, &layout, threshold, k as u64) {
            let near = found
                .iter()
                .any(|f| (f.centre - d.centre).norm() < 0.5 * config.side_m);
            if !near {
                found.push(d);
            }
        }
    }
    Ok(found)
}

/// Otsu's threshold on a histogram of the returns' intensities in [lo, hi]: the lower edge of
/// the first bin of the bright class.
fn otsu(cloud: &PointCloud, lo: f32, hi: f32) -> f32 {
    if hi <= lo {
        // One intensity: nothing stands out.
        return f32::INFINITY;
    }
    let (lo, hi) = (f64::from(lo), f64::from(hi));
    let scale = OTSU_BINS as f64 / (hi - lo);
    let mut count = [0f64; OTSU_BINS];
    let mut sum = [0f64; OTSU_BINS];
    for p in cloud.returns() {
        let v = f64::from(p.intensity);
        let b = (((v - lo) * scale) as usize).min(OTSU_BINS - 1);
        count[b] += 1.0;
        sum[b] += v;
    }
    let (n, total): (f64, f64) = (count.iter().sum(), sum.iter().sum());
    let (mut w0, mut s0) = (0.0, 0.0);
    let mut best = (f64::MIN, OTSU_BINS - 1);
    for b in 0..OTSU_BINS - 1 {
        w0 += count[b];
        s0 += sum[b];
        let w1 = n - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let d = s0 / w0 - (total - s0) / w1;
        let between = w0 * w1 * d * d;
        if between > best.0 {
            best = (between, b + 1);
        }
    }
    (lo + best.1 as f64 / scale) as f32
}

/// Euclidean clusters of `members` (indices into `points`) on a voxel hash of side `voxel`:
/// points in 26-connected occupied voxels join.
fn cluster(points: &[CloudPoint], members: &[usize], voxel: f64) -> Vec<Vec<usize>> {
    let key = |p: &CloudPoint| p.position.map(|v| (f64::from(v) / voxel).floor() as i32);
    let mut voxels: HashMap<[i32; 3], usize> = HashMap::with_capacity(members.len());
    let mut of_point = Vec::with_capacity(members.len());
    for &i in members {
        let next = voxels.len();
        of_point.push(*voxels.entry(key(&points[i])).or_insert(next));
    }
    let mut parent: Vec<usize> = (0..voxels.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for (k, &id) in &voxels {
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if (dx, dy, dz) <= (0, 0, 0) {
                        continue;
                    }
                    let n = [
                        k[0].saturating_add(dx),
                        k[1].saturating_add(dy),
                        k[2].saturating_add(dz),
                    ];
                    if let Some(&other) = voxels.get(&n) {
                        let (a, b) = (root(&mut parent, id), root(&mut parent, other));
                        if a != b {
                            parent[a.max(b)] = a.min(b);
                        }
                    }
                }
            }
        }
    }
    let mut index_of_root: HashMap<usize, usize> = HashMap::new();
    let mut clusters: Vec<Vec<usize>> = Vec::new();
    for (&i, &v) in members.iter().zip(&of_point) {
        let r = root(&mut parent, v);
        let next = clusters.len();
        let c = *index_of_root.entry(r).or_insert(next);
        if c == clusters.len() {
            clusters.push(Vec::new());
        }
        clusters[c].push(i);
    }
    clusters
}

fn position(p: &CloudPoint) -> Vector3<f64> {
    Vector3::new(
        f64::from(p.position[0]),
        f64::from(p.position[1]),
        f64::from(p.position[2]),
    )
}

/// One cluster: a detection, or `None` when it is not marker-like.
fn candidate(
    detector: &LidarDetector,
    cloud: &PointCloud,
    members: &[usize],
    layout: &Layout,
    threshold: f32,
    index: u64,
) -> Option<LidarDetection> {
    let config = &detector.config;
    let outer = layout.outer_m();
    let pts: Vec<Vector3<f64>> = members
        .iter()
        .map(|&i| position(&cloud.points[i]))
        .collect();
    // Size: the cluster's bounding box is at most twice the outline's diagonal, and at least
    // 0.4 of its side.
    let (mut lo, mut hi) = (pts[0], pts[0]);
    for p in &pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let diagonal = (hi - lo).norm();
    if diagonal > 2.0 * outer * std::f64::consts::SQRT_2 || diagonal < 0.4 * outer {
        return None;
    }
    let (plane, inliers) = plane::fit(&pts, config.plane_tolerance_m, config.seed ^ index)?;
    // Planar: most bright points on the plane, spread in two directions, thin.
    let [v1, v2, v3] = plane.variances;
    if inliers.len() * 10 < pts.len() * 7 || v2 < 0.15 * v1 || v3.sqrt() > 0.5 * v2.sqrt() {
        return None;
    }
    let mut normal = plane.normal.into_inner();
    if normal.dot(&plane.centroid) > 0.0 {
        normal = -normal;
    }
    let nz = normal;
    let normal = Unit::new_unchecked(normal);
    // The paper's centre: mid-point of the filtered points' extremes.
    let (mut lo, mut hi) = (pts[inliers[0]], pts[inliers[0]]);
    for &i in &inliers {
        lo = lo.inf(&pts[i]);
        hi = hi.sup(&pts[i]);
    }
    let centre_extremes = Point3::from(0.5 * (lo + hi));
    // In-plane basis: v = the sensor's up (or x when the plane faces up/down) projected.
    let reference = if normal.z.abs() < 0.9 {
        Vector3::z()
    } else {
        Vector3::x()
    };
    let v = (reference - nz * nz.dot(&reference)).normalize();
    let u = v.cross(&nz);
    let origin = plane.centroid;
    // Every return in the slab within reach of the outline.
    let reach = 0.5 * outer * std::f64::consts::SQRT_2 + layout.cell;
    let slack = config.plane_tolerance_m.max(RANGE_SLACK_M);
    // A kept return lies within `reach` of the origin in the plane and within `slack` of the
    // plane along its ray, hence within reach + slack of the origin: a cheap first test.
    let within = (reach + slack).powi(2);
    let mut planar = Vec::new();
    for p in cloud.returns() {
        let q = position(p);
        let d = q - origin;
        if d.norm_squared() > within {
            continue;
        }
        let h = nz.dot(&d);
        // Range noise moves a return along its line of sight, not across it: take the return
        // back to the plane along the ray from the sensor's origin. Dark surfaces (cork, SNR
        // ~30) scatter by ~6 cm in range, so a slab of ±plane_tolerance would lose most of the
        // dark cells; up to RANGE_SLACK_M along the ray is accepted (3σ at SNR 12).
        let ray = q;
        let facing = nz.dot(&ray);
        if h.abs() > slack || facing.abs() < 0.1 * ray.norm() {
            continue;
        }
        let t = h / facing;
        if (t * ray).norm() > slack {
            continue;
        }
        let d = d - t * ray;
        let (x, y) = (u.dot(&d), v.dot(&d));
        if x * x + y * y > reach * reach {
            continue;
        }
        planar.push(Planar {
            x,
            y,
            bright: p.intensity >= threshold,
            intensity: p.intensity,
        });
    }
    let bright_xy: Vec<(f64, f64)> = planar
        .iter()
        .filter(|p| p.bright)
        .map(|p| (p.x, p.y))
        .collect();
    let (init, w, h) = square::outline(&bright_xy)?;
    if !(0.5 * outer..=1.4 * outer).contains(&w) || !(0.5 * outer..=1.4 * outer).contains(&h) {
        return None;
    }
    // Point spacing from the density inside the outline; the edge width is half of it.
    let inside = square::agreement(&planar, layout, &init, None)
        .inside
        .max(1);
    let spacing = (outer * outer / inside as f64).sqrt();
    let fine = (0.5 * spacing).clamp(0.05 * layout.cell, 0.25 * layout.cell);
    let unknown = Template::new(*layout, None);
    // The coarse fit only has to bring the square within the fine fit's reach (a fraction of
    // a cell): every k-th return, at most COARSE_POINTS of them, does that at a fraction of
    // the cost on close, dense scans.
    let k = planar.len().div_ceil(COARSE_POINTS).max(1);
    let sparse: Vec<Planar> = planar.iter().step_by(k).copied().collect();
    let coarse = square::refine(&sparse, &unknown, init, 0.25 * layout.cell);
    let fit = square::refine(&planar, &unknown, coarse.square, fine);
    let (ok1, ok2, mut sq) = (coarse.converged, fit.converged, fit.square);
    let mut converged = ok1 && ok2 && moved_little(&init, &sq, layout.cell);
    if !converged {
        sq = init;
    }
    let mut id = None;
    let mut hamming = None;
    let mut code = None;
    if let Some(cells) = square::read_cells(&planar, layout, &sq, threshold) {
        let max_errors = (f64::from(detector.dictionary.correctable_bits())
            * config.error_correction_rate)
            .floor() as u32;
        if let Some((found, errors, printed)) =
            square::decode(&cells, &detector.lookup, max_errors, &sq)
        {
            let c = detector.dictionary.code(found)?;
            let known = Template::new(*layout, Some(c));
            let refit = square::refine(&planar, &known, printed, fine);
            let (refit, ok) = (refit.square, refit.converged);
            let refit_ok = ok && moved_little(&printed, &refit, layout.cell);
            let final_sq = if refit_ok { refit } else { printed };
            converged = converged || refit_ok;
            // Keep the id only if the data cells still agree after the refit.
            let check = square::agreement(&planar, layout, &final_sq, Some(c));

            if check.data > 0 && check.data_agree * 10 >= check.data * 8 {
                sq = final_sq;
                id = Some(found);
                hamming = Some(errors);
                code = Some(c);
            }
        }
    }
    if id.is_none()
        && let Some((found, printed)) = soft_decode(detector, &planar, layout, &sq, fine)
    {
        let c = detector.dictionary.code(found)?;
        sq = printed;
        id = Some(found);
        code = Some(c);
        converged = true;
        hamming = square::read_cells(&planar, layout, &sq, threshold)
            .map(|cells| crate::model::dictionary::Code::from_cells(&cells).hamming(c));
    }
    let mut a = square::agreement(&planar, layout, &sq, code);
    if a.quiet < MIN_LAYOUT_RETURNS || a.border < MIN_LAYOUT_RETURNS {
        a = square::agreement_with_margin(&planar, layout, &sq, code, 0.0);
    }
    let share = |good: usize, all: usize| {
        all >= MIN_LAYOUT_RETURNS && good as f64 >= MIN_LAYOUT_SHARE * all as f64
    };
    if !(share(a.quiet_bright, a.quiet) && share(a.border_dark, a.border)) {
        return None;
    }
    let (s, c) = sq.theta.sin_cos();
    let x_axis = u * c + v * s;
    let y_axis = -u * s + v * c;
    let centre = origin + u * sq.tx + v * sq.ty;
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x_axis, y_axis, nz]));
    let pose = Isometry3::from_parts(
        Translation3::from(centre),
        UnitQuaternion::from_rotation_matrix(&rotation),
    );
    Some(LidarDetection {
        id,
        hamming,
        centre: Point3::from(centre),
        normal,
        sensor_from_marker: converged.then_some(pose),
        points_on_marker: a.inside,
        bright_points: members.len(),
        centre_extremes,
        agreement: a.share(),
    })
}

/// Soft-decision decoding with the fit: the [`SOFT_HYPOTHESES`] codes and turns that explain
/// the returns best at the current square ([`square::Evidence`]) are each fitted with their
/// full layout, and the one with the lowest fitted cost wins if it beats the runner-up by
/// [`SOFT_MIN_GAP`]. Returns the id and its fitted square in the printed orientation.
fn soft_decode(
    detector: &LidarDetector,
    planar: &[Planar],
    layout: &Layout,
    sq: &Square,
    fine: f64,
) -> Option<(usize, Square)> {
    let evidence = square::Evidence::new(planar, layout, sq, fine);
    let mut fits: Vec<(f64, usize, Square)> = Vec::new();
    for m in square::soft_ranked(&evidence, detector.dictionary.codes(), SOFT_HYPOTHESES) {
        let code = detector.dictionary.code(m.id)?;
        let theta = sq.theta - m.quarter_turns as f64 * std::f64::consts::FRAC_PI_2;
        let printed = Square { theta, ..*sq };
        let fit = square::refine(planar, &Template::new(*layout, Some(code)), printed, fine);
        if fit.converged && moved_little(&printed, &fit.square, layout.cell) {
            fits.push((fit.cost, m.id, fit.square));
        }
    }
    fits.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (best, runner_up) = (fits.first()?, fits.get(1)?);
    (runner_up.0 - best.0 >= SOFT_MIN_GAP).then_some((best.1, best.2))
}

/// Whether a refinement stayed within a cell and 15° of where it started (otherwise it ran
/// off, e.g. onto a neighbouring bright patch).
fn moved_little(from: &Square, to: &Square, cell: f64) -> bool {
    let dt = ((to.tx - from.tx).powi(2) + (to.ty - from.ty).powi(2)).sqrt();
    dt < cell && (to.theta - from.theta).abs() < 15f64.to_radians()
}

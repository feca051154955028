//! The stages: threshold, clustering, per-cluster plane and outline on the bright returns
//! alone, one pass gathering every return near the surviving candidates, then per candidate
//! the square, the code and the evidence that it is a marker.
//!
//! Where the time goes (`benches/lidar.rs`, a 113 k-point real frame): one pass over the
//! returns for the intensity range and the threshold, one to pick the bright ones, one to
//! gather the returns near the candidates (a bounding-box test per return); the rest is
//! proportional to the bright returns, not to the cloud.

use super::plane;
use super::sampling::{self, largest_gap, sampling_steps};
use super::square::{self, Layout, Planar, Square, Template};
use super::{
    CLUSTER_VOXEL_CELLS, ID_MAX_ROW_CELLS, LidarDetection, LidarDetector, LidarError,
    LidarEvidence, MIN_EXPECTED_SHARE, SensorEvidence,
};
use crate::formats::cloud::{CloudPoint, PointCloud};
use crate::model::lidar::{LidarModel, ScanPattern};
use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};
use rustc_hash::FxHashMap;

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

/// Otsu's separability η (between-class over total variance) at which a split is taken to
/// separate two modes: a uniform distribution, which has no modes, gives η = 0.75 at its best
/// split, and a single Gaussian 2/π ≈ 0.64; two modes apart by more than their spreads give
/// more. Below it the split cuts one mode (the diffuse surfaces of a real scene), and the
/// search goes on in the brighter class (recursive Otsu: Cheriet, Said & Suen, IEEE TIP 1998).
const MODE_SEPARABILITY: f64 = 0.75;

/// Brightness ratio (mean of the bright class over the dark class's) at which a split is
/// taken to separate retroreflective from diffuse returns whatever its separability: a
/// retroreflector returns ~6× the brightest diffuse surface on an Ouster (~6000 counts
/// against 0–1000) and 16× in the simulator, more against the mean of the darker surfaces;
/// two classes of diffuse surfaces rarely stand 4× apart (on a real 64-beam factory scan,
/// 2.5 at the first split).
const RETRO_RATIO: f64 = 4.0;

/// Most levels of the recursive threshold (each keeps the brighter class).
const OTSU_LEVELS: usize = 8;

/// Smallest share of the quiet zone's returns that must read bright, and of the border's that
/// must read dark, for a cluster to be a marker. Applied to each side of the quiet zone too.
const MIN_LAYOUT_SHARE: f64 = 0.6;

/// Fewest returns on the quiet zone and on the border (margins excluded) to judge them.
const MIN_LAYOUT_RETURNS: usize = 3;

/// Weight of a detection without an id in its confidence: the code, which no other object
/// carries, is half of the evidence (the layout the other half).
const ID_LESS_WEIGHT: f64 = 0.5;

/// A cluster that passed the bright-only tests: its plane, in-plane basis and outline,
/// and the returns gathered around it.
struct Seed {
    members: usize,
    origin: Vector3<f64>,
    nz: Vector3<f64>,
    u: Vector3<f64>,
    v: Vector3<f64>,
    reach: f64,
    centre_extremes: Point3<f64>,
    side_m: f64,
    /// Bounding box of the gathering sphere.
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    planar: Vec<Planar>,
    /// Distances of the planar returns from the plane along the normal (m).
    heights: Vec<f64>,
}

pub(super) fn run(
    detector: &LidarDetector,
    cloud: &PointCloud,
) -> Result<Vec<LidarDetection>, LidarError> {
    cloud.validate()?;
    let config = &detector.config;
    let (mut lo, mut hi) = (f32::MAX, f32::MIN);
    for p in &cloud.points {
        if p.is_return() {
            lo = lo.min(p.intensity);
            hi = hi.max(p.intensity);
        }
    }
    if lo == 0.0 && hi == 0.0 {
        return Err(LidarError::ZeroIntensity);
    }
    let threshold = match config.min_intensity {
        Some(t) => t,
        None if hi <= lo => f32::INFINITY,
        None => recursive_otsu(&Histogram::new(&cloud.points, lo, hi), config.min_points),
    };
    let bright: Vec<usize> = (0..cloud.points.len())
        .filter(|&i| {
            let p = &cloud.points[i];
            p.intensity >= threshold && p.is_return()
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
    let mut seeds: Vec<Seed> = Vec::new();
    for (k, members) in clusters.iter().enumerate() {
        if members.len() < config.min_points {
            break;
        }
        if let Some(s) = seed(detector, cloud, members, &layout, k as u64) {
            seeds.push(s);
        }
    }
    gather(cloud, &mut seeds, threshold, config.plane_tolerance_m);
    // A spinning model scans at the organised cloud's column count when it offers it.
    let sensor: Option<LidarModel> = config.sensor.as_ref().map(|m| {
        let offered = m.column_modes.contains(&cloud.width)
            || (m.column_modes.is_empty() && (16..=65_536).contains(&cloud.width));
        if m.pattern == ScanPattern::Spinning && cloud.is_organised() && offered {
            LidarModel {
                columns: cloud.width,
                ..m.clone()
            }
        } else {
            m.clone()
        }
    });
    let mut found: Vec<LidarDetection> = Vec::new();
    for s in &seeds {
        if let Some(d) = verify(detector, s, &layout, threshold, sensor.as_ref()) {
            let near = found
                .iter()
                .any(|f| (f.centre - d.centre).norm() < 0.5 * config.side_m);
            if !near {
                found.push(d);
            }
        }
    }
    found.sort_by(|a, b| b.confidence.total_cmp(&a.confidence));
    Ok(found)
}

/// A histogram of the returns' intensities: per bin the count, the sum and the sum of squares
/// (so that every class's mean and variance are exact, whatever the bin width).
struct Histogram {
    lo: f64,
    scale: f64,
    count: Vec<f64>,
    sum: Vec<f64>,
    squares: Vec<f64>,
}

impl Histogram {
    /// [`OTSU_BINS`] bins over [lo, hi] of the returns of `points`.
    fn new(points: &[CloudPoint], lo: f32, hi: f32) -> Histogram {
        let (lo, hi) = (f64::from(lo), f64::from(hi));
        let scale = OTSU_BINS as f64 / (hi - lo).max(f64::MIN_POSITIVE);
        let mut h = Histogram {
            lo,
            scale,
            count: vec![0.0; OTSU_BINS],
            sum: vec![0.0; OTSU_BINS],
            squares: vec![0.0; OTSU_BINS],
        };
        for p in points {
            if p.is_return() {
                let v = f64::from(p.intensity);
                let b = (((v - lo) * scale) as usize).min(OTSU_BINS - 1);
                h.count[b] += 1.0;
                h.sum[b] += v;
                h.squares[b] += v * v;
            }
        }
        h
    }

    /// The lower edge of bin `b`.
    fn edge(&self, b: usize) -> f32 {
        (self.lo + b as f64 / self.scale) as f32
    }
}

/// The intensity threshold: Otsu's (IEEE SMC 1979) on the histogram, repeated on the brighter
/// class until a split separates two modes ([`MODE_SEPARABILITY`]) or the retroreflective
/// from the diffuse ([`RETRO_RATIO`]), the brighter class holds fewer than `min_points`, or
/// [`OTSU_LEVELS`] levels. On a scan whose bright class is the tape (a simulated marker on the
/// ground, Ouster signal ~20 000 against ~1 000) the first split is taken; on a real scene
/// whose surfaces spread over the whole scale (a 64-beam factory scan, 0–254 with its median
/// at 131) the first split cuts the diffuse mode in two and the retroreflective returns are
/// found a few levels up. Every level reuses the one histogram (its bins above the last
/// split), so the threshold costs one pass over the returns.
fn recursive_otsu(histogram: &Histogram, min_points: usize) -> f32 {
    let mut first = 0;
    let mut threshold = f32::INFINITY;
    for _ in 0..OTSU_LEVELS {
        let Some(split) = otsu(histogram, first) else {
            break;
        };
        threshold = histogram.edge(split.bin);
        first = split.bin;
        if split.separability >= MODE_SEPARABILITY
            || split.ratio >= RETRO_RATIO
            || split.bright < min_points as f64
        {
            break;
        }
    }
    threshold
}

/// One Otsu split of a histogram's bins `first..`.
struct Split {
    /// The first bin of the bright class.
    bin: usize,
    /// Between-class over total variance.
    separability: f64,
    /// The bright class's mean over the dark class's.
    ratio: f64,
    /// Returns in the bright class.
    bright: f64,
}

/// Otsu's split of the bins `first..` of `h`; `None` when they hold fewer than two distinct
/// occupied bins.
fn otsu(h: &Histogram, first: usize) -> Option<Split> {
    let bins = first..OTSU_BINS;
    let n: f64 = h.count[bins.clone()].iter().sum();
    let total: f64 = h.sum[bins.clone()].iter().sum();
    let squares: f64 = h.squares[bins.clone()].iter().sum();
    if n <= 0.0 {
        return None;
    }
    let variance = squares / n - (total / n).powi(2);
    let (mut w0, mut s0) = (0.0, 0.0);
    let mut best: Option<(f64, usize, f64, f64)> = None;
    for b in first..OTSU_BINS - 1 {
        w0 += h.count[b];
        s0 += h.sum[b];
        let w1 = n - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let (m0, m1) = (s0 / w0, (total - s0) / w1);
        let between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if best.is_none_or(|x| between > x.0) {
            best = Some((between, b + 1, m0, m1));
        }
    }
    let (between, bin, m0, m1) = best?;
    let bright: f64 = h.count[bin..].iter().sum();
    Some(Split {
        bin,
        separability: if variance > 0.0 {
            between / (n * n) / variance
        } else {
            0.0
        },
        ratio: m1 / m0.max(f64::MIN_POSITIVE),
        bright,
    })
}

/// Euclidean clusters of `members` (indices into `points`) on a voxel hash of side `voxel`:
/// points in 26-connected occupied voxels join. The hash is rustc-hash's FxHash: the keys are
/// small integer triples, for which SipHash's resistance to chosen keys buys nothing and costs
/// most of the clustering's time.
fn cluster(points: &[CloudPoint], members: &[usize], voxel: f64) -> Vec<Vec<usize>> {
    let key = |p: &CloudPoint| p.position.map(|v| (f64::from(v) / voxel).floor() as i32);
    let mut voxels: FxHashMap<[i32; 3], usize> =
        FxHashMap::with_capacity_and_hasher(members.len(), Default::default());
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
    let mut cluster_of_root: Vec<usize> = vec![usize::MAX; parent.len()];
    let mut clusters: Vec<Vec<usize>> = Vec::new();
    for (&i, &v) in members.iter().zip(&of_point) {
        let r = root(&mut parent, v);
        if cluster_of_root[r] == usize::MAX {
            cluster_of_root[r] = clusters.len();
            clusters.push(Vec::new());
        }
        clusters[cluster_of_root[r]].push(i);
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

/// The bright-only tests of one cluster: size, plane, and an outline with the quiet-zone
/// frame's square shape and side. `None` when it is not marker-like.
fn seed(
    detector: &LidarDetector,
    cloud: &PointCloud,
    members: &[usize],
    layout: &Layout,
    index: u64,
) -> Option<Seed> {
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
    let mut nz = plane.normal.into_inner();
    if nz.dot(&plane.centroid) > 0.0 {
        nz = -nz;
    }
    // The paper's centre: mid-point of the filtered points' extremes.
    let (mut lo, mut hi) = (pts[inliers[0]], pts[inliers[0]]);
    for &i in &inliers {
        lo = lo.inf(&pts[i]);
        hi = hi.sup(&pts[i]);
    }
    let centre_extremes = Point3::from(0.5 * (lo + hi));
    // In-plane basis: v = the sensor's up (or x when the plane faces up/down) projected.
    let reference = if nz.z.abs() < 0.9 {
        Vector3::z()
    } else {
        Vector3::x()
    };
    let v = (reference - nz * nz.dot(&reference)).normalize();
    let u = v.cross(&nz);
    let origin = plane.centroid;
    // The bright outline from the bright inliers alone (they lie on the plane).
    let bright_xy: Vec<(f64, f64)> = inliers
        .iter()
        .map(|&i| {
            let d = pts[i] - origin;
            (u.dot(&d), v.dot(&d))
        })
        .collect();
    let (init, w, h) = square::outline(&bright_xy)?;
    // Shape and side: the outline of returns sampled every s along an axis falls short of the
    // true side by less than 2 s (the first and last sample each lie within s of an edge);
    // range noise and the halo around a retroreflector widen it by up to the plane tolerance
    // (3σ of the range noise). A strip or a square of another size is outside these bounds.
    let (s, c) = init.theta.sin_cos();
    let mut along: Vec<f64> = bright_xy.iter().map(|&(x, y)| c * x + s * y).collect();
    let gap_w = largest_gap(&mut along).min(0.5 * outer);
    let mut along: Vec<f64> = bright_xy.iter().map(|&(x, y)| -s * x + c * y).collect();
    let gap_h = largest_gap(&mut along).min(0.5 * outer);
    let noise = config.plane_tolerance_m;
    let fits = |side: f64, gap: f64| (outer - 2.0 * gap - noise..=outer + noise).contains(&side);
    if !(fits(w, gap_w) && fits(h, gap_h)) {
        return None;
    }
    let reach = 0.5 * outer * std::f64::consts::SQRT_2 + layout.cell;
    let slack = config.plane_tolerance_m.max(RANGE_SLACK_M);
    let r = Vector3::repeat(reach + slack);
    Some(Seed {
        members: members.len(),
        origin,
        nz,
        u,
        v,
        reach,
        centre_extremes,
        side_m: 0.5 * (w + h),
        lo: origin - r,
        hi: origin + r,
        planar: Vec::new(),
        heights: Vec::new(),
    })
}

/// Most seeds [`gather`] tests every return against directly; with more it puts them on a
/// grid first.
const GRID_MIN_SEEDS: usize = 8;

/// One pass over the returns: each one within a seed's reach of its plane (bright and dark:
/// the cork returns carry the black cells) is taken back to the plane along its ray and kept
/// in the seed's in-plane coordinates.
fn gather(cloud: &PointCloud, seeds: &mut [Seed], threshold: f32, tolerance: f64) {
    if seeds.is_empty() {
        return;
    }
    let slack = tolerance.max(RANGE_SLACK_M);
    let (mut lo, mut hi) = (seeds[0].lo, seeds[0].hi);
    for s in seeds.iter() {
        lo = lo.inf(&s.lo);
        hi = hi.sup(&s.hi);
    }
    // The seeds on a grid of cells as large as the largest seed box, so that a box overlaps
    // at most 2 × 2 × 2 cells and a return is tested against the seeds of its own cell only:
    // one pass over the returns whatever the number of seeds (issue 16: testing every return
    // against every seed took 29 s for 1 M returns in 10 000 marker-sized bright patches).
    let cell = seeds
        .iter()
        .map(|s| (s.hi - s.lo).max())
        .fold(f64::MIN_POSITIVE, f64::max);
    let key = |q: &Vector3<f64>| q.map(|v| (v / cell).floor() as i64);
    // A frame's usual one or two seeds are tested directly: the grid's lookup per return
    // would cost more than the box tests it saves.
    let every: Vec<usize> = (0..seeds.len()).collect();
    let grid = seeds.len() > GRID_MIN_SEEDS;
    let mut by_cell: FxHashMap<Vector3<i64>, Vec<usize>> = FxHashMap::default();
    for (k, s) in seeds.iter().enumerate().filter(|_| grid) {
        let (a, b) = (key(&s.lo), key(&s.hi));
        for cx in a.x..=b.x {
            for cy in a.y..=b.y {
                for cz in a.z..=b.z {
                    by_cell.entry(Vector3::new(cx, cy, cz)).or_default().push(k);
                }
            }
        }
    }
    let (lo, hi) = (lo.cast::<f32>(), hi.cast::<f32>());
    for p in &cloud.points {
        let [x, y, z] = p.position;
        // NaN fails every comparison: no-return points drop out here.
        if !(x >= lo.x && x <= hi.x && y >= lo.y && y <= hi.y && z >= lo.z && z <= hi.z) {
            continue;
        }
        if !p.is_return() {
            continue;
        }
        let q = position(p);
        let near = if grid {
            match by_cell.get(&key(&q)) {
                Some(near) => near.as_slice(),
                None => continue,
            }
        } else {
            every.as_slice()
        };
        for &k in near {
            let s = &mut seeds[k];
            if !(q.x >= s.lo.x
                && q.x <= s.hi.x
                && q.y >= s.lo.y
                && q.y <= s.hi.y
                && q.z >= s.lo.z
                && q.z <= s.hi.z)
            {
                continue;
            }
            let d = q - s.origin;
            let h = s.nz.dot(&d);
            // Range noise moves a return along its line of sight, not across it: take the
            // return back to the plane along the ray from the sensor's origin. Dark surfaces
            // (cork, SNR ~30) scatter by ~6 cm in range, so a slab of ±plane_tolerance would
            // lose most of the dark cells; up to RANGE_SLACK_M along the ray is accepted (3σ
            // at SNR 12).
            let ray = q;
            let facing = s.nz.dot(&ray);
            if h.abs() > slack || facing.abs() < 0.1 * ray.norm() {
                continue;
            }
            let t = h / facing;
            if (t * ray).norm() > slack {
                continue;
            }
            let d = d - t * ray;
            let (px, py) = (s.u.dot(&d), s.v.dot(&d));
            if px * px + py * py > s.reach * s.reach {
                continue;
            }
            s.planar.push(Planar {
                x: px,
                y: py,
                bright: p.intensity >= threshold,
                intensity: p.intensity,
            });
            s.heights.push(h);
        }
    }
}

/// One seed: a detection, or `None` when its returns do not read as the marker's layout.
fn verify(
    detector: &LidarDetector,
    seed: &Seed,
    layout: &Layout,
    threshold: f32,
    sensor: Option<&LidarModel>,
) -> Option<LidarDetection> {
    let config = &detector.config;
    let outer = layout.outer_m();
    let planar = &seed.planar;
    // The outline again from every bright return gathered on the plane (the cluster's and
    // any the clustering left out): the square fit starts from it.
    let bright_xy: Vec<(f64, f64)> = planar
        .iter()
        .filter(|p| p.bright)
        .map(|p| (p.x, p.y))
        .collect();
    let (init, w, h) = square::outline(&bright_xy)?;
    // Enough returns for the layout at this range, and the outline's side: the sampling steps
    // from the returns on the square (the smaller: the median nearest-neighbour distance; the
    // larger: the area per return over the smaller). Rows further apart than two cells can
    // miss the one-cell border and quiet zone on a side, and returns further apart than a
    // cell along the rows, whole cells: such a scan cannot show the layout (an OS1-64 at
    // 1024 columns reaches it for the 22 cm ArTuga at ~6 m: 0.7° × 6 m = 73 mm, two cells).
    let on_square = inside_square(planar, layout, &init);
    let (step_min, step_max) = sampling_steps(&on_square, outer);
    if step_min > layout.cell || step_max > 2.0 * layout.cell {
        return None;
    }
    // The side: each extreme of the bright outline lies within one sampling step g of the
    // frame's straight edge, where g along an axis is the larger of the largest gap between
    // the returns' projections on it (rows crossing the edge) and the step along a row
    // (`step_min`: a row running nearly along the edge stops short of it by up to that much);
    // so the outline falls short of the frame's side by less than 2 g, and range noise
    // (along the ray, taken back to the plane) does not shrink it. The halo around a
    // retroreflector and the range noise on an oblique view widen it by up to the plane
    // tolerance. On the clutter sweep (tests/lidar_clutter.rs) the ArTuga's outlines fall
    // 0–15 mm short of its 293 mm; a tape frame 27 % smaller, 80 mm.
    let (s, c) = init.theta.sin_cos();
    let mut along: Vec<f64> = on_square.iter().map(|&(x, y)| c * x + s * y).collect();
    let gap_w = largest_gap(&mut along);
    let mut along: Vec<f64> = on_square.iter().map(|&(x, y)| -s * x + c * y).collect();
    let gap_h = largest_gap(&mut along);
    let noise = config.plane_tolerance_m;
    let fits =
        |side: f64, gap: f64| (outer - 2.0 * gap.max(step_min)..=outer + noise).contains(&side);
    if !(fits(w, gap_w) && fits(h, gap_h)) {
        return None;
    }

    let (origin, u, v, nz) = (seed.origin, seed.u, seed.v, seed.nz);
    // Point spacing from the density inside the outline; the edge width is half of it.
    let inside = square::agreement(planar, layout, &init, None).inside.max(1);
    let spacing = (outer * outer / inside as f64).sqrt();
    let fine = (0.5 * spacing).clamp(0.05 * layout.cell, 0.25 * layout.cell);
    let unknown = Template::new(*layout, None);
    // The coarse fit only has to bring the square within the fine fit's reach (a fraction of
    // a cell): every k-th return, at most COARSE_POINTS of them, does that at a fraction of
    // the cost on close, dense scans.
    let k = planar.len().div_ceil(COARSE_POINTS).max(1);
    let sparse: Vec<Planar> = planar.iter().step_by(k).copied().collect();
    let coarse = square::refine(&sparse, &unknown, init, 0.25 * layout.cell);
    let fit = square::refine(planar, &unknown, coarse.square, fine);
    let (ok1, ok2, mut sq) = (coarse.converged, fit.converged, fit.square);
    let mut converged = ok1 && ok2 && moved_little(&init, &sq, layout.cell);
    if !converged {
        sq = init;
    }
    // The quiet zone and border must read before the code is worth decoding (soft decision
    // fits the layout 8 more times); they are checked again on the final square.
    // Rows at most 3/4 of a cell apart (see `layout_reads`): on average (`step_max`) and
    // at the widest gap across the square's axes (a VLP-32C's rows are 0.33° apart near the
    // horizon and up to 4° elsewhere: the average alone hides the gaps).
    let rows_close = step_max.max(gap_w).max(gap_h) <= 0.75 * layout.cell;
    layout_reads(planar, layout, &sq, None, rows_close)?;
    let mut id = None;
    let mut hamming = None;
    let mut code = None;
    // Rows further apart than ID_MAX_ROW_CELLS cells leave rows of cells seen only at their
    // edges or not at all, and the code is not read (the marker is still reported).
    let rows_m = step_max.max(gap_w).max(gap_h);
    let mut rows_resolve_cells = rows_m <= ID_MAX_ROW_CELLS * layout.cell;
    // With a sensor model: what its beams give on the square at this pose. The code is read
    // only where the model's rows, too, resolve the cells (a scan can look denser than its
    // sensor allows, never the reverse: returns are lost, not made).
    let expected = sensor.map(|model| {
        let (s, c) = sq.theta.sin_cos();
        let centre = origin + u * sq.tx + v * sq.ty;
        let e = sampling::expected(
            model,
            &centre,
            &(u * c + v * s),
            &(-u * s + v * c),
            &nz,
            outer,
        );
        (e, centre.norm(), model)
    });
    if let Some((e, range, model)) = &expected {
        if !(model.min_range_m..=model.max_range_m).contains(range) {
            return None;
        }
        rows_resolve_cells = rows_resolve_cells && e.rows_m <= ID_MAX_ROW_CELLS * layout.cell;
    }
    // Where the rows are more than 3/4 of a cell apart (rows_close false) a cell's vote rests
    // on one row, and an error in it is as likely as a neighbouring code: no bit is corrected
    // there (the VLP-32C at 5.5 and 7 m read 2 wrong ids in 5 120 scans with one corrected).
    let max_errors = if rows_close {
        (f64::from(detector.dictionary.correctable_bits()) * config.error_correction_rate).floor()
            as u32
    } else {
        0
    };
    if rows_resolve_cells
        && let Some(cells) = square::read_cells(planar, layout, &sq, threshold)
        && let Some((found, errors, printed)) =
            square::decode(&cells, detector.dictionary.lookup(), max_errors, &sq)
    {
        let c = detector.dictionary.code(found)?;
        let known = Template::new(*layout, Some(c));
        let refit = square::refine(planar, &known, printed, fine);
        let (refit, ok) = (refit.square, refit.converged);
        let refit_ok = ok && moved_little(&printed, &refit, layout.cell);
        let final_sq = if refit_ok { refit } else { printed };
        converged = converged || refit_ok;
        // Keep the id only if the data cells still agree after the refit.
        let check = square::agreement(planar, layout, &final_sq, Some(c));

        if check.data > 0 && check.data_agree * 10 >= check.data * 8 {
            sq = final_sq;
            id = Some(found);
            hamming = Some(errors);
            code = Some(c);
        }
    }
    if id.is_none()
        && rows_resolve_cells
        && let Some((found, printed)) = soft_decode(detector, planar, layout, &sq, fine)
    {
        let c = detector.dictionary.code(found)?;
        // The soft decision must not contradict the cells' own votes beyond the error
        // correction: over the cells with returns, the code may differ from the vote in at
        // most `max_errors` cells. (Before this check and ID_MAX_ROW_CELLS, 10 ids were wrong
        // over 2 240 simulated scans of 16 sensor models, 9 of them soft-decoded, 3 of those
        // with the vote disagreeing in 3–4 of the 16 cells.)
        let votes = square::vote_cells(planar, layout, &printed, threshold);
        let n = layout.bits;
        let disagree = votes
            .iter()
            .enumerate()
            .filter(|&(k, v)| v.is_some_and(|white| white != c.cell(n, k / n, k % n)))
            .count() as u32;
        if disagree <= max_errors {
            sq = printed;
            id = Some(found);
            code = Some(c);
            converged = true;
            hamming = square::read_cells(planar, layout, &sq, threshold)
                .map(|cells| crate::model::dictionary::Code::from_cells(&cells).hamming(c));
        }
    }
    let a = layout_reads(planar, layout, &sq, code, rows_close)?;
    // The data cells: the code's black cells are cork, which returns (a hole, through which
    // the beam goes on, does not) and reads dark. With an id, count the black cells of the
    // code that read dark; without, the cells that read dark, and the dictionary's codes all
    // have some black and some white cells: at a density where most cells have a return,
    // require at least half as many of each as the dictionary's least.
    let votes = square::vote_cells(planar, layout, &sq, threshold);
    let n_bits = layout.bits;
    let (dark_cells, bright_cells, voted) = match code {
        Some(c) => {
            let dark = votes
                .iter()
                .enumerate()
                .filter(|&(k, vote)| {
                    !c.cell(n_bits, k / n_bits, k % n_bits) && *vote == Some(false)
                })
                .count();
            let bright = votes
                .iter()
                .enumerate()
                .filter(|&(k, vote)| c.cell(n_bits, k / n_bits, k % n_bits) && *vote == Some(true))
                .count();
            (dark, bright, votes.iter().filter(|v| v.is_some()).count())
        }
        None => (
            votes.iter().filter(|v| **v == Some(false)).count(),
            votes.iter().filter(|v| **v == Some(true)).count(),
            votes.iter().filter(|v| v.is_some()).count(),
        ),
    };
    let (min_black, min_white) = detector.cell_extremes;
    let seen = voted as f64 / (n_bits * n_bits) as f64;
    let need = |least: usize| (0.5 * least as f64 * seen).floor() as usize;
    if dark_cells < need(min_black).max(1) || bright_cells < need(min_white) {
        return None;
    }
    // Planarity: the median distance from the plane of the returns on the marker (the
    // median, since cork's low signal scatters a few returns far in range).
    let to_marker = |x: f64, y: f64| {
        let (s, c) = sq.theta.sin_cos();
        let (dx, dy) = (x - sq.tx, y - sq.ty);
        (c * dx + s * dy, -s * dx + c * dy)
    };
    let half = 0.5 * outer;
    let mut on: Vec<f64> = planar
        .iter()
        .zip(&seed.heights)
        .filter(|(p, _)| {
            let (mx, my) = to_marker(p.x, p.y);
            mx.abs() <= half && my.abs() <= half
        })
        .map(|(_, h)| h.abs())
        .collect();
    let returns = on.len();
    let mid = returns / 2;
    let planarity_m = if returns == 0 {
        0.0
    } else {
        *on.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    if planarity_m > config.plane_tolerance_m {
        return None;
    }
    // Enough returns for its range: a sensor gives a marker at this pose `expected_returns`
    // rays; far fewer, and what was seen is not a marker there.
    if let Some((e, _, _)) = &expected
        && (returns as f64) < MIN_EXPECTED_SHARE * e.returns as f64
    {
        return None;
    }
    let (covered, cells) = square::cells_with_returns(planar, layout, &sq);
    let coverage = covered as f64 / cells as f64;
    let confidence = a.share() * coverage * if id.is_some() { 1.0 } else { ID_LESS_WEIGHT };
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
        normal: Unit::new_unchecked(nz),
        sensor_from_marker: converged.then_some(pose),
        points_on_marker: a.inside,
        bright_points: seed.members,
        centre_extremes: seed.centre_extremes,
        agreement: a.share(),
        confidence,
        evidence: LidarEvidence {
            side_m: seed.side_m * layout.side_from_outer(),
            planarity_m,
            dark_cells,
            returns,
            rows_m,
            sensor: expected.map(|(e, range_m, _)| SensorEvidence {
                expected_returns: e.returns,
                rows_m: e.rows_m,
                range_m,
                cell_m: layout.cell,
                id_readable: rows_resolve_cells,
            }),
        },
    })
}

/// The layout's code-independent part read on `sq`: the quiet zone bright and the border dark
/// ([`MIN_LAYOUT_SHARE`] of their returns), and the frame bright all round; the agreement
/// (data cells from `code`), or `None` when it does not read. `rows_close`: the scan's rows
/// (the larger sampling step) are at most 3/4 of a cell apart.
fn layout_reads(
    planar: &[Planar],
    layout: &Layout,
    sq: &Square,
    code: Option<crate::model::dictionary::Code>,
    rows_close: bool,
) -> Option<square::Agreement> {
    let mut a = square::agreement(planar, layout, sq, code);
    if a.quiet < MIN_LAYOUT_RETURNS || a.border < MIN_LAYOUT_RETURNS {
        a = square::agreement_with_margin(planar, layout, sq, code, 0.0);
    }
    let share = |good: usize, all: usize| {
        all >= MIN_LAYOUT_RETURNS && good as f64 >= MIN_LAYOUT_SHARE * all as f64
    };
    if !(share(a.quiet_bright, a.quiet) && share(a.border_dark, a.border)) {
        return None;
    }
    // The frame is bright all round: each side of the quiet zone with enough returns to judge
    // (MIN_LAYOUT_RETURNS) reads bright in the majority (a side has few returns, so half
    // rather than MIN_LAYOUT_SHARE), and so do its four corner cells together. Where the grid
    // has 4 returns a cell or more and the rows are at most 3/4 of a cell apart, every cell
    // holds a return: then at most one side may go unjudged (a grazing view) and at least
    // three corner cells must have returns. (4 returns a cell alone does not say so: an
    // OS0-32's rows are 2.9° apart, 51 mm at 1 m, 8 times its column step, and they can miss
    // a corner cell of 37 mm; that rule rejected 5 of 6 of its scans of the kit at 1 m. For
    // the OS1-64 the two agree to 2 m, where its rows are 0.66 cells apart.) A disc (a
    // road sign) has the outline's size but no surface at the corners of its square; a wall
    // behind it reads dark there.
    let (sides, corners) = square::quiet_frame(planar, layout, sq);
    let majority = |(n, b): (usize, usize)| 2 * b >= n;
    let judged: Vec<(usize, usize)> = sides
        .iter()
        .copied()
        .filter(|s| s.0 >= MIN_LAYOUT_RETURNS)
        .collect();
    let corner_sum = corners
        .iter()
        .fold((0, 0), |acc, c| (acc.0 + c.0, acc.1 + c.1));
    let corners_seen = corners.iter().filter(|c| c.0 > 0).count();
    let per_cell = a.inside as f64 / (layout.total * layout.total) as f64;
    if !judged.iter().all(|&s| majority(s))
        || (corner_sum.0 >= MIN_LAYOUT_RETURNS && !majority(corner_sum))
        || (per_cell >= 4.0 && rows_close && (judged.len() < 3 || corners_seen < 3))
    {
        return None;
    }
    Some(a)
}

/// The returns inside the square's bright outline, in plane coordinates.
fn inside_square(planar: &[Planar], layout: &Layout, sq: &Square) -> Vec<(f64, f64)> {
    let half = 0.5 * layout.outer_m();
    let (s, c) = sq.theta.sin_cos();
    planar
        .iter()
        .filter(|p| {
            let (dx, dy) = (p.x - sq.tx, p.y - sq.ty);
            (c * dx + s * dy).abs() <= half && (-s * dx + c * dy).abs() <= half
        })
        .map(|p| (p.x, p.y))
        .collect()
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

//! The hostile LiDAR cloud of issue 16: `POINTS` returns of which `PATCHES` marker-sized bright
//! squares, for timing the detector's cost per point and per candidate.
//!
//! `cargo run --release --example lidar_patches -- POINTS PATCHES [OUT.pcd]`
//!
//! The patches stand on a wall 10 m in front of the sensor (x = 10 m), 0.6 m apart on a square
//! grid in y and z: each is 8 × 8 bright returns 40 mm apart (a 0.28 m square, the 22 cm
//! ArTuga's quiet-zone outline is 0.293 m), so every one passes the bright-only tests (planar,
//! square, the outline's side) and becomes a candidate that the layout test then rejects (it
//! has no dark border). The remaining returns are dark, spread evenly over the same wall. With
//! `OUT.pcd` the cloud is also written (binary PCD) for `artuga lidar detect`. Prints the
//! detection time (one run, default settings, 4x4_50, 0.22 m) and the markers found.

use artuga::formats::cloud::{CloudPoint, Encoding, Fields, PointCloud};
use artuga::model::dictionary::builtin;
use artuga::sensing::lidar::{LidarConfig, LidarDetector};

/// The cloud: `points` returns, `patches` of them bright 8 × 8 squares.
fn cloud(points: usize, patches: usize) -> PointCloud {
    let per_side = (patches as f64).sqrt().ceil().max(1.0) as usize;
    let pitch = 0.6;
    let half = 0.5 * pitch * per_side as f64;
    let mut out = Vec::with_capacity(points.max(64 * patches));
    for k in 0..patches {
        let (cy, cz) = (
            -half + pitch * ((k % per_side) as f64 + 0.5),
            -half + pitch * ((k / per_side) as f64 + 0.5),
        );
        for i in 0..8 {
            for j in 0..8 {
                let y = cy + 0.04 * (i as f64 - 3.5);
                let z = cz + 0.04 * (j as f64 - 3.5);
                out.push(CloudPoint::new(10.0, y as f32, z as f32, 5000.0));
            }
        }
    }
    // The dark rest on the same wall, on a grid offset from the patches' centres.
    let rest = points.saturating_sub(out.len());
    let side = (rest as f64).sqrt().ceil().max(1.0) as usize;
    for k in 0..rest {
        let y = -half + 2.0 * half * ((k % side) as f64 + 0.5) / side as f64;
        let z = -half + 2.0 * half * ((k / side) as f64 + 0.5) / side as f64;
        out.push(CloudPoint::new(10.0, y as f32, z as f32, 100.0));
    }
    PointCloud::unorganised(out, Fields::default())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(points), Some(patches)) = (
        args.first().and_then(|a| a.parse::<usize>().ok()),
        args.get(1).and_then(|a| a.parse::<usize>().ok()),
    ) else {
        eprintln!("usage: lidar_patches POINTS PATCHES [OUT.pcd]");
        std::process::exit(2);
    };
    let cloud = cloud(points, patches);
    if let Some(path) = args.get(2) {
        artuga::formats::cloud::write(std::path::Path::new(path), &cloud, Encoding::Binary)
            .expect("the cloud is written");
    }
    let detector = LidarDetector::new(
        &builtin("4x4_50").expect("built in"),
        LidarConfig::default(),
    )
    .expect("default settings");
    let start = std::time::Instant::now();
    let found = detector.detect(&cloud).expect("a valid cloud");
    println!(
        "{} points, {patches} patches: {} marker(s) in {:.3} s",
        cloud.points.len(),
        found.len(),
        start.elapsed().as_secs_f64()
    );
}

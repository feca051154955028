//! The LiDAR simulator (`render::lidar`): geometry, noise, intensity, artefacts and truth.

use artuga::designs::array::{ArraySpec, MarkerArray};
use artuga::designs::artuga::{ArtugaParams, Kit};
use artuga::simulation::render::KitTarget;
use artuga::simulation::render::lidar::{
    HitKind, LidarFrame, LidarModel, LidarScene, array_scene, artuga_on_ground, looking_down,
    simulate,
};
use nalgebra::{Isometry3, Point3, Vector3};

/// Face height of the stack above the ground (m).
const HEIGHT: f64 = 0.02;

fn kit(id: usize) -> Kit {
    Kit::new(&ArtugaParams {
        id,
        ..ArtugaParams::default()
    })
    .unwrap()
}

fn scan(model: &LidarModel, kit: &Kit, altitude: f64, seed: u64) -> (LidarFrame, Isometry3<f64>) {
    let target = KitTarget::new(kit);
    let bed = (kit.stack.bed_mm.0 / 1000.0, kit.stack.bed_mm.1 / 1000.0);
    let scene = LidarScene {
        targets: vec![artuga_on_ground(&target, bed, HEIGHT, 0.0, 0.0, 0.0)],
        occluders: vec![],
        ground_albedo: Some(0.3),
    };
    let pose = looking_down(0.0, 0.0, altitude);
    (simulate(model, &scene, &pose, seed).unwrap(), pose)
}

fn exact() -> LidarModel {
    LidarModel {
        noise: false,
        range_quantum_m: 0.0,
        retro_range_bias_m: 0.0,
        halo_probability: 0.0,
        ..LidarModel::os1_64(1024)
    }
}

fn world(world_from_sensor: &Isometry3<f64>, p: [f32; 3]) -> Point3<f64> {
    world_from_sensor * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
}

#[test]
fn rays_follow_the_ouster_formula() {
    let m = LidarModel::os1_64(1024);
    // Measurement 0: θ_enc = 2π; beam 0: φ = 21.02°, θ_az = 1.4°. Lidar frame → sensor frame is
    // diag(−1, −1, 1) plus 36.18 mm in z.
    let (o, d) = m.ray(0, 0);
    let (phi, az) = (21.02f64.to_radians(), 1.4f64.to_radians());
    let lidar_dir = Vector3::new(az.cos() * phi.cos(), az.sin() * phi.cos(), phi.sin());
    let want = Vector3::new(-lidar_dir.x, -lidar_dir.y, lidar_dir.z);
    assert!((d - want).norm() < 1e-12, "{d} vs {want}");
    assert!((o - Point3::new(-0.015806, 0.0, 0.03618)).norm() < 1e-12);
    // A quarter turn later (measurement 256 of 1024): θ_enc = 3π/2.
    let (o, _) = m.ray(5, 256);
    assert!((o - Point3::new(0.0, 0.015806, 0.03618)).norm() < 1e-12);
    // Beam elevations span the OS1-64's +21.02° .. −21.41°.
    assert_eq!(m.altitudes_deg.len(), 64);
    assert!((m.altitudes_deg[63] + 21.41).abs() < 1e-12);
}

#[test]
fn noise_free_returns_lie_on_the_surfaces_they_hit() {
    let k = kit(3);
    let (frame, pose) = scan(&exact(), &k, 1.5, 1);
    let mut checked = 0;
    for (p, t) in frame.cloud.points.iter().zip(&frame.truth.points) {
        let w = world(&pose, p.position);
        match t.hit {
            // f32 coordinates of points ~2 m away: ~1e-7 m; 1e-5 m is far below any noise.
            HitKind::Ground => assert!(w.z.abs() < 1e-5, "ground point at z = {}", w.z),
            HitKind::Target(0) if (w.z - HEIGHT).abs() < 1e-5 => {
                assert!(w.x.abs() <= 0.2 && w.y.abs() <= 0.2)
            }
            HitKind::None => assert!(!p.is_return()),
            _ => {}
        }
        if p.is_return() {
            checked += 1;
        }
    }
    assert!(checked > 10_000, "{checked} returns");
    // The nadir beam reaches the plate's centre region.
    let near_centre = frame
        .cloud
        .returns()
        .filter(|p| {
            let w = world(&pose, p.position);
            w.x.hypot(w.y) < 0.02
        })
        .count();
    assert!(near_centre > 0);
}

#[test]
fn truth_gives_the_marker_below_the_sensor() {
    let k = kit(0);
    let (frame, _) = scan(&LidarModel::os1_64(1024), &k, 2.0, 1);
    let m = &frame.truth.markers[0];
    assert_eq!(m.id, 0);
    // Looking down: the marker centre is 2 m − 2 cm straight ahead (sensor +x), its face normal
    // points back at the sensor.
    assert!((m.centre_m() - Point3::new(2.0 - HEIGHT, 0.0, 0.0)).norm() < 1e-12);
    assert!((m.normal() - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
    assert!(m.points_on_target > 100);
    // The JSON carries the pose row-major.
    let json = frame.truth.to_json();
    assert_eq!(json["markers"][0]["pose"].as_array().unwrap().len(), 16);
}

#[test]
fn tape_is_saturated_and_cork_and_ground_are_dim() {
    let k = kit(0);
    let model = LidarModel::os1_64(1024);
    let (frame, pose) = scan(&model, &k, 1.0, 2);
    let mut retro = Vec::new();
    let mut diffuse_on_plate = Vec::new();
    let mut ground = Vec::new();
    for (p, t) in frame.cloud.points.iter().zip(&frame.truth.points) {
        if !p.is_return() {
            continue;
        }
        match (t.hit, t.retro, t.halo) {
            (HitKind::Target(0), true, false) => retro.push(p.intensity),
            (HitKind::Target(0), false, false) if world(&pose, p.position).z > 0.01 => {
                diffuse_on_plate.push(p.intensity)
            }
            (HitKind::Ground, _, _) => ground.push(p.intensity),
            _ => {}
        }
    }
    assert!(retro.len() > 400 && diffuse_on_plate.len() > 200);
    let median = |v: &mut Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    };
    // Film at ~1 m, near-normal incidence, is saturated (clipped at 6000 counts).
    let r = median(&mut retro);
    assert!(r >= 0.95 * model.saturation as f32, "tape median {r}");
    // Black cork (albedo 0.05) and 0.3 ground: "ordinary surfaces give 0–1000".
    let c = median(&mut diffuse_on_plate);
    let g = median(&mut ground);
    assert!(c < 200.0 && g < 1000.0 && g > c, "cork {c}, ground {g}");
}

#[test]
fn range_noise_matches_the_data_sheet_and_film_reads_slightly_long() {
    let k = kit(0);
    let model = LidarModel::os1_64(1024);
    let (frame, pose) = scan(&model, &k, 1.0, 3);
    let mut ground_err = Vec::new();
    let mut retro_err = Vec::new();
    for (i, (p, t)) in frame
        .cloud
        .points
        .iter()
        .zip(&frame.truth.points)
        .enumerate()
    {
        if !p.is_return() {
            continue;
        }
        let (beam, m) = (i / model.columns, i % model.columns);
        let (o, d) = model.ray(beam, m);
        let pos = Point3::new(p.position[0], p.position[1], p.position[2]).cast::<f64>();
        let measured = (pos - o).dot(&d) + model.beam_origin_m;
        let err = measured - t.range_m;
        match t.hit {
            // Ground (albedo 0.3) within the 5 m near field: SNR = 1250 · 0.3 · cos θ / 2;
            // the error in units of the data sheet's σ at that SNR.
            HitKind::Ground if t.range_m < 5.0 => {
                let cos = (pose.rotation * d).z.abs();
                ground_err.push(err / LidarModel::range_sigma_m(1250.0 * 0.3 * cos / 2.0))
            }
            HitKind::Target(0) if t.retro && !t.halo => retro_err.push(err),
            _ => {}
        }
    }
    let stats = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        (mean, sd)
    };
    let (gm, gs) = stats(&ground_err);
    // Normalised errors have sd 1 (quantisation, 3 mm / √12, adds < 0.1 % in quadrature to
    // σ ≥ 2.4 cm); over > 5000 points the sd's sampling error is < 1 %, so ±4 %.
    assert!(
        ground_err.len() > 5000,
        "{} ground points",
        ground_err.len()
    );
    assert!((gs - 1.0).abs() < 0.04, "ground sd {gs} σ");
    // Unbiased: the mean's standard error is < 0.015 σ; ±0.06 σ.
    assert!(gm.abs() < 0.06, "diffuse ranges are unbiased: mean {gm} σ");
    // Film: σ 1.5 cm, bias +5 mm; over > 400 points the mean's standard error is < 0.8 mm, so
    // ±2.5 mm (3σ) around the bias.
    let (rm, rs) = stats(&retro_err);
    assert!(retro_err.len() > 400);
    assert!(
        (rm - model.retro_range_bias_m).abs() < 0.0025,
        "film bias {rm}"
    );
    assert!((rs / 0.015 - 1.0).abs() < 0.15, "film sd {rs}");
}

#[test]
fn halo_points_surround_the_tape_and_vanish_without_film() {
    let k = kit(0);
    let (frame, _) = scan(&LidarModel::os1_64(1024), &k, 1.0, 4);
    let halo: Vec<f32> = frame
        .cloud
        .points
        .iter()
        .zip(&frame.truth.points)
        .filter(|(_, t)| t.halo)
        .map(|(p, _)| p.intensity)
        .collect();
    assert!(halo.len() > 20, "{} halo points", halo.len());
    // 20–50 % of saturation plus shot noise (√3000 ≈ 55 counts; 5σ margins).
    assert!(halo.iter().all(|&i| (900.0..=3300.0).contains(&i)));
    // No film, no halo: the same scene with only ground.
    let scene = LidarScene {
        targets: vec![],
        occluders: vec![],
        ground_albedo: Some(0.3),
    };
    let f = simulate(
        &LidarModel::os1_64(512),
        &scene,
        &looking_down(0.0, 0.0, 1.0),
        4,
    )
    .unwrap();
    assert!(f.truth.points.iter().all(|t| !t.halo && !t.retro));
}

#[test]
fn the_marker_thins_out_with_altitude() {
    // Beams 0.69° apart, columns 0.35° at 1024: returns on the 29 × 29 cm plate fall as 1/h².
    let k = kit(0);
    let mut last = usize::MAX;
    for h in [1.0, 2.0, 3.0, 5.5, 10.0] {
        let (frame, _) = scan(&LidarModel::os1_64(1024), &k, h, 5);
        let retro = frame.truth.points.iter().filter(|t| t.retro).count();
        assert!(retro < last, "{retro} film returns at {h} m");
        assert!(retro > 0, "the marker is still hit at {h} m");
        last = retro;
    }
    // At 5.5 m a 22 cm marker spans about 3 beams: far too few for its 6 × 6 cells.
    let (frame, pose) = scan(&LidarModel::os1_64(1024), &k, 5.5, 5);
    let mut xs: Vec<i64> = frame
        .cloud
        .points
        .iter()
        .zip(&frame.truth.points)
        .filter(|(_, t)| t.retro)
        .map(|(p, _)| (world(&pose, p.position).x * 100.0).round() as i64)
        .collect();
    xs.sort();
    xs.dedup_by(|a, b| (*a - *b).abs() < 3);
    assert!(xs.len() <= 5, "beam rows on the marker at 5.5 m: {xs:?}");
}

#[test]
fn scans_are_deterministic_and_seeded() {
    let k = kit(1);
    let (a, _) = scan(&LidarModel::os1_64(512), &k, 2.0, 9);
    let (b, _) = scan(&LidarModel::os1_64(512), &k, 2.0, 9);
    let (c, _) = scan(&LidarModel::os1_64(512), &k, 2.0, 10);
    // Bit patterns, so that NaN no-return points compare equal.
    let bits = |f: &LidarFrame| -> Vec<[u32; 4]> {
        f.cloud
            .points
            .iter()
            .map(|p| {
                let [x, y, z] = p.position.map(f32::to_bits);
                [x, y, z, p.intensity.to_bits()]
            })
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
    assert_eq!((a.cloud.width, a.cloud.height), (512, 64));
    assert!(a.cloud.validate().is_ok());
}

#[test]
fn bad_models_name_their_field() {
    let k = kit(0);
    let target = KitTarget::new(&k);
    let scene = LidarScene {
        targets: vec![artuga_on_ground(&target, (0.4, 0.4), HEIGHT, 0.0, 0.0, 0.0)],
        occluders: vec![],
        ground_albedo: Some(0.3),
    };
    let pose = looking_down(0.0, 0.0, 2.0);
    for (model, field) in [
        (LidarModel::os1_64(1000), "columns"),
        (
            LidarModel {
                rate_hz: 20.0,
                ..LidarModel::os1_64(2048)
            },
            "rate-hz",
        ),
        (
            LidarModel {
                min_range_m: f64::NAN,
                ..LidarModel::os1_64(1024)
            },
            "min-range-m",
        ),
        (
            LidarModel {
                azimuths_deg: vec![0.0; 3],
                ..LidarModel::os1_64(1024)
            },
            "beams",
        ),
    ] {
        let err = simulate(&model, &scene, &pose, 1).unwrap_err().to_string();
        assert!(err.starts_with(field), "{err}");
    }
}

#[test]
fn the_spatial_array_is_scanned_with_its_body_occluding() {
    let array = MarkerArray::new(&ArraySpec::default()).unwrap();
    let scene = array_scene(&array, &Isometry3::identity()).unwrap();
    let pose = looking_down(0.0, 0.0, 1.5);
    let frame = simulate(&LidarModel::os1_64(1024), &scene, &pose, 1).unwrap();
    // The top marker (280 mm, film) is hit and bright; the body returns points too.
    let top = frame.truth.markers.iter().find(|m| m.id == 0).unwrap();
    assert!(top.points_on_target > 100, "{}", top.points_on_target);
    let body = frame
        .truth
        .points
        .iter()
        .filter(|t| t.hit == HitKind::Occluder(0))
        .count();
    assert!(body > 0);
    // Nothing under the body is seen: no ground return inside its footprint.
    let under = frame
        .cloud
        .points
        .iter()
        .zip(&frame.truth.points)
        .filter(|(p, t)| {
            let w = world(&pose, p.position);
            t.hit == HitKind::Ground && w.x.abs() < 0.1 && w.y.abs() < 0.1
        })
        .count();
    assert_eq!(under, 0);
}

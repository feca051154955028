//! A synthetic flight: the TriOPS rig ([`Rig`]) descending over the ArTuga kit, as a
//! ROS 2 recording (MCAP) with the paper's sensors at their rates, and its truth.
//! ([`Rig::triops`] is the rig.)
//!
//! The rig hangs facing down and descends at a constant speed from `from_m` to `to_m` over
//! `seconds`; the marker lies still on the ground, a little off the rig's axis. The visual
//! camera (1440 × 1080, `/camera/image_raw`, mono8) and the thermal camera (640 × 512,
//! `/thermal/image_raw`, mono8 white-hot) record at 5 Hz, the thermal 20 ms after the visual;
//! the OS1-64 (`/ouster/points`, organised 64 × 1024 PointCloud2) at 10 Hz, 50 ms after. Each
//! frame is rendered at the rig's altitude at its own stamp. Part of the descent is in sun
//! glare and part in darkness (the visual camera is blind there; §4.3.2 of the paper). The
//! cameras' `camera_info` and the rig's extrinsics on `/tf_static` (frames `camera` — the
//! visual camera, OpenCV axes — `thermal` and `os_sensor`) are recorded once at the start.

use super::triops::{Lighting, Placement, Rig, Simulator};
use crate::error::Error;
use crate::formats::log::messages::Transform;
use crate::formats::log::write::{
    FlightWriter, Pixels, camera_info_cdr, image_cdr, point_cloud2_cdr, tf_message_cdr,
};
use crate::simulation::SimulationError;
use crate::simulation::render::thermal::ThermalImage;
use serde::Serialize;

/// The flight's first stamp (ns since the epoch): 2025-01-01T00:00:00Z.
pub const T0_NS: i64 = 1_735_689_600_000_000_000;

/// A synthetic flight's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightConfig {
    /// Altitude at the start (m). Default 10.
    pub from_m: f64,
    /// Altitude at the end (m). Default 1.
    pub to_m: f64,
    /// Duration (s). Default 20.
    pub seconds: f64,
    /// The part of the flight in sun glare, as fractions of its duration. Default 0.30–0.45.
    pub glare: (f64, f64),
    /// The part in darkness. Default 0.60–0.75.
    pub dark: (f64, f64),
    /// The marker's centre on the ground, relative to the point below the rig (m). Default
    /// (0.08, −0.05): in every sensor's view down to 1 m.
    pub marker_xy_m: (f64, f64),
    /// Noise seed. Default 1.
    pub seed: u64,
}

impl Default for FlightConfig {
    fn default() -> FlightConfig {
        FlightConfig {
            from_m: 10.0,
            to_m: 1.0,
            seconds: 20.0,
            glare: (0.30, 0.45),
            dark: (0.60, 0.75),
            marker_xy_m: (0.08, -0.05),
            seed: 1,
        }
    }
}

/// The truth at one stamp.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthSample {
    /// The stamp (ns since the epoch).
    pub stamp_ns: i64,
    /// Seconds since the flight's start.
    pub time_s: f64,
    /// The rig's altitude (m).
    pub altitude_m: f64,
    /// The lighting.
    pub lighting: Lighting,
    /// The marker's centre in the visual camera's frame `camera` (m).
    pub marker_in_camera_m: [f64; 3],
}

/// A recorded synthetic flight (its MCAP file written into the writer given to [`flight`]):
/// the truth.
pub struct Flight {
    /// The truth, one sample per recorded sensor message.
    pub truth: Vec<TruthSample>,
    /// Messages written (images and scans).
    pub messages: usize,
}

/// Topics of the synthetic flight.
pub const TOPICS: [&str; 3] = ["/camera/image_raw", "/thermal/image_raw", "/ouster/points"];
/// Frames of the synthetic flight's sensors.
pub const FRAMES: [&str; 3] = ["camera", "thermal", "os_sensor"];

/// Renders and records the flight into `out` as it goes (a message at a time: a long flight
/// never sits in memory); `progress(done, total)` after each frame.
pub fn flight<W: std::io::Write + std::io::Seek>(
    config: &FlightConfig,
    out: W,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Flight, SimulationError> {
    let ok = |v: f64| v.is_finite() && (0.5..=50.0).contains(&v);
    if !ok(config.from_m) || !ok(config.to_m) {
        return Err(Error::invalid("altitude", "from and to in 0.5..=50 m").into());
    }
    if !(config.seconds.is_finite() && (0.2..=3600.0).contains(&config.seconds)) {
        return Err(Error::invalid("seconds", "0.2..=3600 s").into());
    }
    let sim = Simulator::new(Rig::triops())?;
    let rig = sim.rig().clone();
    let mut w =
        FlightWriter::streaming(out, None).map_err(|e| Error::invalid("out", e.to_string()))?;
    let write_error = |e: crate::formats::log::write::WriteError| -> SimulationError {
        Error::invalid("out", e.to_string()).into()
    };
    let t0 = T0_NS;
    w.write(
        "/camera/camera_info",
        "sensor_msgs/msg/CameraInfo",
        t0 as u64,
        &camera_info_cdr(t0, FRAMES[0], &rig.visual),
    )
    .map_err(write_error)?;
    w.write(
        "/thermal/camera_info",
        "sensor_msgs/msg/CameraInfo",
        t0 as u64,
        &camera_info_cdr(t0, FRAMES[1], &rig.thermal),
    )
    .map_err(write_error)?;
    let edge = |k: usize| {
        let m = rig.rig_from_sensor(k);
        let q = m.rotation.coords;
        Transform {
            stamp_ns: t0,
            parent: FRAMES[0].into(),
            child: FRAMES[k].into(),
            translation: [m.translation.x, m.translation.y, m.translation.z],
            rotation_xyzw: [q.x, q.y, q.z, q.w],
        }
    };
    w.write(
        "/tf_static",
        "tf2_msgs/msg/TFMessage",
        t0 as u64,
        &tf_message_cdr(&[edge(1), edge(2)]),
    )
    .map_err(write_error)?;
    // Every sensor's stamps: (ns after t0, sensor).
    let mut stamps: Vec<(i64, usize)> = Vec::new();
    let span_ns = (config.seconds * 1e9).round() as i64;
    for (k, period, offset) in [
        (0, 200_000_000, 0),
        (1, 200_000_000, 20_000_000),
        (2, 100_000_000, 50_000_000),
    ] {
        let mut t = offset;
        while t <= span_ns {
            stamps.push((t, k));
            t += period;
        }
    }
    stamps.sort();
    let total = stamps.len();
    let mut truth = Vec::with_capacity(total);
    for (done, (dt, k)) in stamps.into_iter().enumerate() {
        let f = dt as f64 / span_ns as f64;
        let altitude_m = config.from_m + (config.to_m - config.from_m) * f;
        let lighting = if (config.glare.0..config.glare.1).contains(&f) {
            Lighting::SunGlare
        } else if (config.dark.0..config.dark.1).contains(&f) {
            Lighting::Dark
        } else {
            Lighting::Day
        };
        let placement = Placement {
            x_m: config.marker_xy_m.0,
            y_m: config.marker_xy_m.1,
            yaw: 20f64.to_radians(),
            altitude_m,
            lighting,
        };
        let mut which = [false; 3];
        which[k] = true;
        let seed = config.seed.wrapping_mul(7_919).wrapping_add(done as u64);
        let frames = sim.render(&placement, seed, which)?;
        let stamp = t0 + dt;
        let cdr = match k {
            0 => frames
                .visual
                .as_ref()
                .map(|g| image_cdr(stamp, FRAMES[0], &Pixels::Gray8(g))),
            1 => match &frames.thermal {
                Some(ThermalImage::Display(g)) => {
                    Some(image_cdr(stamp, FRAMES[1], &Pixels::Gray8(g)))
                }
                _ => None,
            },
            _ => frames
                .cloud
                .as_ref()
                .map(|c| point_cloud2_cdr(stamp, FRAMES[2], c)),
        };
        if let Some(cdr) = cdr {
            let type_name = if k < 2 {
                "sensor_msgs/msg/Image"
            } else {
                "sensor_msgs/msg/PointCloud2"
            };
            w.write(TOPICS[k], type_name, stamp as u64, &cdr)
                .map_err(write_error)?;
        }
        let p = frames.truth_rig;
        truth.push(TruthSample {
            stamp_ns: stamp,
            time_s: dt as f64 * 1e-9,
            altitude_m,
            lighting,
            marker_in_camera_m: [p.x, p.y, p.z],
        });
        progress(done + 1, total);
    }
    let mut out = w.finish_into().map_err(write_error)?;
    out.flush()
        .map_err(|e| write_error(crate::formats::log::write::WriteError::from(e)))?;
    Ok(Flight {
        messages: truth.len(),
        truth,
    })
}

//! A flight's time series: the three sensors' detections over a recorded flight, aligned in
//! time and fused ([`fusion`](super::fusion)) at every time of a reference sensor, and their
//! plot.
//!
//! **Alignment**: the sensors are not triggered together (the paper's camera and thermal run at
//! 5 Hz, the LiDAR at 10 Hz). The timeline is the stamps of the reference sensor (by default
//! the one with the most messages); at each, every sensor contributes its message whose
//! header stamp is nearest, when it lies within the tolerance and detected the marker. A
//! sensor with no message that near is "not seen" then, as one that missed the marker.

use super::fusion::{FuseInput, FusedReport, SENSORS, SensorInput, Weights, fuse};
use crate::error::Error;
use serde::Serialize;
use std::collections::BTreeMap;

/// One message of one sensor: when, and where it saw the marker (its own frame, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// The message's header stamp (ns since the epoch).
    pub stamp_ns: i64,
    /// The marker's position in the sensor frame, or `None` when not detected.
    pub position: Option<[f64; 3]>,
    /// The detection's confidence (0..1).
    pub confidence: f64,
}

/// One sensor's contribution at a time of the timeline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorSample {
    /// The stamp of the message used (ns since the epoch).
    pub stamp_ns: i64,
    /// Its position in the reference frame (m), null when that message did not see the marker.
    pub position: Option<[f64; 3]>,
}

/// One time of the fused track.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightSample {
    /// The time (ns since the epoch): a stamp of the reference sensor.
    pub stamp_ns: i64,
    /// Seconds since the timeline's first time.
    pub time_s: f64,
    /// The fusion: position (reference frame), contributing sensors, weights.
    #[serde(flatten)]
    pub fused: FusedReport,
    /// Per sensor, the message aligned with this time (absent: none within the tolerance).
    pub sensors: BTreeMap<&'static str, SensorSample>,
}

/// The observation of `series` (sorted by stamp) nearest to `t`, within `tolerance_ns`.
pub fn nearest(series: &[Observation], t: i64, tolerance_ns: i64) -> Option<&Observation> {
    let i = series.partition_point(|o| o.stamp_ns < t);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter_map(|k| series.get(k))
        .filter(|o| (o.stamp_ns - t).abs() <= tolerance_ns)
        .min_by_key(|o| (o.stamp_ns - t).abs())
}

/// The fused track: at every stamp of `series[reference]`, each sensor's nearest observation
/// within `tolerance_ns`, brought into the reference frame by `ref_from_sensor` and fused
/// with `weights`. `series` are in [`SENSORS`] order and are sorted here.
pub fn fuse_flight(
    series: &mut [Vec<Observation>; 3],
    reference: usize,
    ref_from_sensor: &[Option<[[f64; 4]; 4]>; 3],
    weights: &Weights,
    tolerance_ns: i64,
) -> Result<Vec<FlightSample>, Error> {
    for s in series.iter_mut() {
        s.sort_by_key(|o| o.stamp_ns);
    }
    let times: Vec<i64> = series[reference].iter().map(|o| o.stamp_ns).collect();
    let first = times.first().copied().unwrap_or(0);
    let mut out = Vec::with_capacity(times.len());
    for t in times {
        let mut inputs: [Option<SensorInput>; 3] = Default::default();
        let mut sensors = BTreeMap::new();
        for k in 0..3 {
            if let Some(o) = nearest(&series[k], t, tolerance_ns) {
                inputs[k] = Some(SensorInput {
                    position: o.position,
                    ref_from_sensor: ref_from_sensor[k],
                    confidence: Some(o.confidence.clamp(0.0, 1.0)),
                });
                sensors.insert(SENSORS[k], (o.stamp_ns, o.position));
            }
        }
        let [visual, thermal, lidar] = inputs;
        let input = FuseInput {
            visual,
            thermal,
            lidar,
        };
        let estimates = input
            .estimates(&format!("{t} ns"))
            .map_err(|e| Error::invalid("extrinsics", e))?;
        let fused = fuse(&estimates, weights)?;
        let sensors = sensors
            .into_iter()
            .map(|(name, (stamp_ns, position))| {
                let k = SENSORS.iter().position(|s| *s == name).unwrap_or(0);
                let position = position.map(|p| {
                    let q = estimates[k]
                        .ref_from_sensor
                        .transform_point(&nalgebra::Point3::from(p));
                    [q.x, q.y, q.z]
                });
                (name, SensorSample { stamp_ns, position })
            })
            .collect();
        out.push(FlightSample {
            stamp_ns: t,
            time_s: (t - first) as f64 * 1e-9,
            fused: FusedReport::from(fused.as_ref()),
            sensors,
        });
    }
    Ok(out)
}

/// The share of times with a position, per sensor and fused, in windows of `window_s` seconds
/// (`(window start s, [visual, thermal, lidar, fused])`).
pub fn detection_rate(samples: &[FlightSample], window_s: f64) -> Vec<(f64, [f64; 4])> {
    let Some(last) = samples.last() else {
        return Vec::new();
    };
    let windows = (last.time_s / window_s).floor() as usize + 1;
    let mut seen = vec![[0usize; 4]; windows];
    let mut total = vec![0usize; windows];
    for s in samples {
        let w = ((s.time_s / window_s).floor() as usize).min(windows - 1);
        total[w] += 1;
        for (k, name) in SENSORS.iter().enumerate() {
            if s.sensors.get(name).is_some_and(|x| x.position.is_some()) {
                seen[w][k] += 1;
            }
        }
        if s.fused.position.is_some() {
            seen[w][3] += 1;
        }
    }
    (0..windows)
        .filter(|w| total[*w] > 0)
        .map(|w| {
            (
                w as f64 * window_s,
                seen[w].map(|n| n as f64 / total[w] as f64),
            )
        })
        .collect()
}

/// An SVG plot of a fused track: x, y and z (m) against time for each sensor (points) and the
/// fusion (a line), and the detection rate per second below. Colours: visual blue, thermal
/// red, LiDAR green, fused black.
pub fn plot_svg(samples: &[FlightSample]) -> String {
    const W: f64 = 900.0;
    const PANEL_H: f64 = 160.0;
    const LEFT: f64 = 70.0;
    const RIGHT: f64 = 20.0;
    const TOP: f64 = 30.0;
    const GAP: f64 = 40.0;
    let colours = ["#1f77b4", "#d62728", "#2ca02c", "#000000"];
    let names = ["visual", "thermal", "lidar", "fused"];
    let t_max = samples.last().map_or(1.0, |s| s.time_s).max(1e-9);
    let x_of = |t: f64| LEFT + (W - LEFT - RIGHT) * t / t_max;
    let mut svg = String::new();
    let height = TOP + 4.0 * (PANEL_H + GAP);
    svg.push_str(&format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{height}\" viewBox=\"0 0 {W} {height}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    ));
    for (i, (name, c)) in names.iter().zip(colours).enumerate() {
        svg.push_str(&format!(
            "<text x=\"{}\" y=\"18\" fill=\"{c}\">● {name}</text>\n",
            LEFT + i as f64 * 90.0
        ));
    }
    let panel = |svg: &mut String, row: usize, label: &str, lo: f64, hi: f64| -> (f64, f64) {
        let y0 = TOP + row as f64 * (PANEL_H + GAP);
        svg.push_str(&format!(
            "<rect x=\"{LEFT}\" y=\"{y0}\" width=\"{}\" height=\"{PANEL_H}\" fill=\"none\" stroke=\"#888\"/>\n<text x=\"8\" y=\"{}\">{label}</text>\n<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{hi:.3}</text>\n<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{lo:.3}</text>\n<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{t_max:.1} s</text>\n",
            W - LEFT - RIGHT,
            y0 + PANEL_H / 2.0,
            LEFT - 4.0,
            y0 + 10.0,
            LEFT - 4.0,
            y0 + PANEL_H,
            W - RIGHT,
            y0 + PANEL_H + 14.0
        ));
        (y0, PANEL_H)
    };
    for axis in 0..3 {
        let mut values: Vec<f64> = Vec::new();
        for s in samples {
            values.extend(s.fused.position.map(|p| p[axis]));
            values.extend(
                s.sensors
                    .values()
                    .filter_map(|x| x.position.map(|p| p[axis])),
            );
        }
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() {
            let pad = ((hi - lo) * 0.05).max(1e-3);
            (lo - pad, hi + pad)
        } else {
            (0.0, 1.0)
        };
        let (y0, h) = panel(&mut svg, axis, ["x (m)", "y (m)", "z (m)"][axis], lo, hi);
        let y_of = |v: f64| y0 + h * (1.0 - (v - lo) / (hi - lo));
        for (k, name) in SENSORS.iter().enumerate() {
            for s in samples {
                if let Some(p) = s.sensors.get(name).and_then(|x| x.position) {
                    let t = (s.sensors[name].stamp_ns - samples[0].stamp_ns) as f64 * 1e-9;
                    svg.push_str(&format!(
                        "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"2\" fill=\"{}\"/>\n",
                        x_of(t.clamp(0.0, t_max)),
                        y_of(p[axis]),
                        colours[k]
                    ));
                }
            }
        }
        // The fused track, broken where no sensor saw the marker.
        let mut path = String::new();
        let mut pen_down = false;
        for s in samples {
            match s.fused.position {
                Some(p) => {
                    path.push_str(&format!(
                        "{}{:.2},{:.2} ",
                        if pen_down { "L" } else { "M" },
                        x_of(s.time_s),
                        y_of(p[axis])
                    ));
                    pen_down = true;
                }
                None => pen_down = false,
            }
        }
        if !path.is_empty() {
            svg.push_str(&format!(
                "<path d=\"{}\" fill=\"none\" stroke=\"#000\" stroke-width=\"1.2\"/>\n",
                path.trim_end()
            ));
        }
    }
    let (y0, h) = panel(&mut svg, 3, "detection rate", 0.0, 1.0);
    let rates = detection_rate(samples, 1.0);
    for k in 0..4 {
        let points: Vec<String> = rates
            .iter()
            .map(|(t, r)| {
                format!(
                    "{:.2},{:.2}",
                    x_of((t + 0.5).min(t_max)),
                    y0 + h * (1.0 - r[k])
                )
            })
            .collect();
        if !points.is_empty() {
            svg.push_str(&format!(
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"/>\n",
                points.join(" "),
                colours[k],
                if k == 3 { 2.0 } else { 1.2 }
            ));
        }
    }
    svg.push_str("</svg>\n");
    svg
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(t_ms: i64, p: Option<f64>) -> Observation {
        Observation {
            stamp_ns: t_ms * 1_000_000,
            position: p.map(|z| [0.0, 0.0, z]),
            confidence: 1.0,
        }
    }

    #[test]
    fn nearest_within_tolerance_only() {
        let s = [obs(0, Some(1.0)), obs(200, Some(2.0)), obs(400, None)];
        assert_eq!(nearest(&s, 90_000_000, 100_000_000).unwrap().stamp_ns, 0);
        assert_eq!(
            nearest(&s, 110_000_000, 100_000_000).unwrap().stamp_ns,
            200_000_000
        );
        assert!(nearest(&s, 700_000_000, 100_000_000).is_none());
    }

    #[test]
    fn the_track_continues_where_one_sensor_sees_the_marker() {
        // Visual sees until 400 ms, LiDAR (10 Hz) throughout: every LiDAR time is fused, the
        // visual contributes only near its detections.
        let mut series = [
            vec![obs(0, Some(1.0)), obs(200, Some(1.0)), obs(400, None)],
            vec![],
            (0..6).map(|i| obs(i * 100, Some(1.2))).collect(),
        ];
        let track = fuse_flight(
            &mut series,
            2,
            &[None, None, None],
            &Weights::paper(),
            50_000_000,
        )
        .unwrap();
        assert_eq!(track.len(), 6);
        assert!(track.iter().all(|s| s.fused.position.is_some()));
        let with_visual: Vec<bool> = track
            .iter()
            .map(|s| s.fused.contributed.contains(&"visual"))
            .collect();
        assert_eq!(with_visual, [true, false, true, false, false, false]);
        let rate = detection_rate(&track, 1.0);
        assert_eq!(rate.len(), 1);
        assert_eq!(rate[0].1, [2.0 / 6.0, 0.0, 1.0, 1.0]);
    }
}

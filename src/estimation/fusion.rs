//! Late fusion of the three sensors' marker positions (the ArTuga paper, §3.2.2, eq. 1–3).
//!
//! Per axis j, X_F,j = Σ λ_i w_ij X_ij / Σ λ_i w_ij over the sensors i ∈ {visual, thermal,
//! LiDAR}, λ_i = 1 when sensor i detected the marker (eq. 1–2). The weights come from
//! characterisation data by eq. (3), w_ij = 1 / |ε̄_ij + σ_ij| (mean error and standard deviation
//! of the sensor on that axis), normalised per axis to sum 1; or the paper's published weights
//! ([`Weights::paper`]); or — beyond the paper — a table of ε̄, σ per altitude band, linearly
//! interpolated at the estimate's altitude ([`Weights::ByAltitude`]), or inverse variance
//! (w = 1/σ²). Positions given in different sensor frames are first brought into one reference
//! frame through each sensor's extrinsic M_ref,sensor.
//!
//! Beyond the paper, each estimate carries a confidence c_i in 0..1 (default 1) that scales its
//! weights: λ_i w_ij becomes λ_i c_i w_ij. The LiDAR detector reports one
//! (`artuga lidar detect --json`, `confidence`), at most half for a detection without an id:
//! an id-less bright square is the likeliest to be some other retroreflector, and with
//! c = 0.5 it moves a fusion half as far as before.
//!
//! Note: eq. (3) applied to the paper's Table 1 gives xOy weights 0.607 / 0.344 / 0.049 and z
//! weights 0.216 / 0.234 / 0.551 (visual / thermal / LiDAR), not the footnote's 0.6053 / 0.3596
//! / 0.0351 and 0.2518 / 0.1702 / 0.5780; the preset uses the published numbers as printed.

use crate::error::Error;
use nalgebra::{Isometry3, Point3};
use serde::{Deserialize, Serialize};

/// The three sensors, in the order of every per-sensor array.
pub const SENSORS: [&str; 3] = ["visual", "thermal", "lidar"];

/// One sensor's error characterisation on the xOy plane and the z axis (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Characterisation {
    /// Mean error in the xOy plane.
    pub mean_xy: f64,
    /// Standard deviation in the xOy plane.
    pub sd_xy: f64,
    /// Mean error along z.
    pub mean_z: f64,
    /// Standard deviation along z.
    pub sd_z: f64,
}

/// How the weights are obtained.
#[derive(Debug, Clone, PartialEq)]
pub enum Weights {
    /// Fixed weights per sensor: (xOy, z).
    Fixed([(f64, f64); 3]),
    /// Eq. (3) from one characterisation per sensor.
    Equation3([Characterisation; 3]),
    /// Eq. (3) from characterisations per altitude band: (altitude m, per sensor), sorted by
    /// altitude; interpolated linearly, held constant beyond the ends.
    ByAltitude(Vec<(f64, [Characterisation; 3])>),
    /// Inverse variance, w = 1/σ², from one characterisation per sensor.
    InverseVariance([Characterisation; 3]),
}

impl Weights {
    /// The paper's published weights (footnote of Table 1).
    pub fn paper() -> Weights {
        Weights::Fixed([(0.6053, 0.2518), (0.3596, 0.1702), (0.0351, 0.5780)])
    }

    /// The paper's Table 1 (mean error, standard deviation) as characterisations.
    pub fn paper_table() -> [Characterisation; 3] {
        let c = |mean_xy, mean_z, sd_xy, sd_z| Characterisation {
            mean_xy,
            sd_xy,
            mean_z,
            sd_z,
        };
        [
            c(0.0056, 0.0660, 0.0004, 0.0013),
            c(0.0099, 0.0605, 0.0007, 0.0017),
            c(0.0694, 0.0247, 0.0047, 0.0017),
        ]
    }

    /// Per sensor, the raw (un-normalised) weights (xOy, z) at `altitude_m`.
    fn raw(&self, altitude_m: f64) -> Result<[(f64, f64); 3], Error> {
        let eq3 = |c: &[Characterisation; 3]| -> Result<[(f64, f64); 3], Error> {
            let mut out = [(0.0, 0.0); 3];
            for (k, s) in c.iter().enumerate() {
                let (a, b) = ((s.mean_xy + s.sd_xy).abs(), (s.mean_z + s.sd_z).abs());
                if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite()) {
                    return Err(Error::invalid(
                        "weights",
                        format!(
                            "{}: mean error + standard deviation must be finite and non-zero",
                            SENSORS[k]
                        ),
                    ));
                }
                out[k] = (1.0 / a, 1.0 / b);
            }
            Ok(out)
        };
        match self {
            Weights::Fixed(w) => Ok(*w),
            Weights::Equation3(c) => eq3(c),
            Weights::InverseVariance(c) => {
                let mut out = [(0.0, 0.0); 3];
                for (k, s) in c.iter().enumerate() {
                    if !(s.sd_xy > 0.0 && s.sd_z > 0.0 && s.sd_xy.is_finite() && s.sd_z.is_finite())
                    {
                        return Err(Error::invalid(
                            "weights",
                            format!("{}: standard deviations must be finite and > 0", SENSORS[k]),
                        ));
                    }
                    out[k] = (1.0 / (s.sd_xy * s.sd_xy), 1.0 / (s.sd_z * s.sd_z));
                }
                Ok(out)
            }
            Weights::ByAltitude(table) => {
                if table.is_empty() {
                    return Err(Error::invalid("weights", "the altitude table is empty"));
                }
                let at = |i: usize| eq3(&table[i].1);
                let k = table.iter().position(|(a, _)| *a >= altitude_m);
                match k {
                    None => at(table.len() - 1),
                    Some(0) => at(0),
                    Some(k) => {
                        let (a0, a1) = (table[k - 1].0, table[k].0);
                        let t = ((altitude_m - a0) / (a1 - a0)).clamp(0.0, 1.0);
                        let (w0, w1) = (at(k - 1)?, at(k)?);
                        let mut out = [(0.0, 0.0); 3];
                        for s in 0..3 {
                            out[s] = (
                                w0[s].0 + t * (w1[s].0 - w0[s].0),
                                w0[s].1 + t * (w1[s].1 - w0[s].1),
                            );
                        }
                        Ok(out)
                    }
                }
            }
        }
    }

    /// The weights normalised per axis over all three sensors (eq. 2): (xOy, z) per sensor.
    pub fn normalised(&self, altitude_m: f64) -> Result<[(f64, f64); 3], Error> {
        let raw = self.raw(altitude_m)?;
        let (sx, sz) = raw.iter().fold((0.0, 0.0), |(a, b), w| (a + w.0, b + w.1));
        if !(sx > 0.0 && sz > 0.0) {
            return Err(Error::invalid(
                "weights",
                "the weights of an axis sum to zero",
            ));
        }
        Ok(raw.map(|(x, z)| (x / sx, z / sz)))
    }
}

/// One sensor's estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorEstimate {
    /// The marker's position in the sensor's frame (metres), or `None` when not detected.
    pub position: Option<Point3<f64>>,
    /// M_ref,sensor: the sensor's frame in the reference frame.
    pub ref_from_sensor: Isometry3<f64>,
    /// How much to trust the position (0..1; 1 = the sensor's full weight): it scales the
    /// sensor's weights.
    pub confidence: f64,
}

/// The fused estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Fused {
    /// X_F in the reference frame (metres).
    pub position: Point3<f64>,
    /// The weights used per sensor (xOy, z), normalised over the sensors that contributed.
    pub weights: [(f64, f64); 3],
    /// Which sensors contributed (λ_i).
    pub contributed: [bool; 3],
}

/// Fuses the estimates of visual, thermal and LiDAR (in [`SENSORS`] order); `None` when no
/// sensor detected the marker. The altitude for altitude-dependent weights is the z of the
/// unweighted mean of the detections.
pub fn fuse(estimates: &[SensorEstimate; 3], weights: &Weights) -> Result<Option<Fused>, Error> {
    let positions: Vec<Option<Point3<f64>>> = estimates
        .iter()
        .map(|e| e.position.map(|p| e.ref_from_sensor.transform_point(&p)))
        .collect();
    let seen: Vec<Point3<f64>> = positions.iter().flatten().copied().collect();
    if seen.is_empty() {
        return Ok(None);
    }
    let altitude = seen.iter().map(|p| p.z).sum::<f64>() / seen.len() as f64;
    let w = weights.normalised(altitude)?;
    let contributed = [
        positions[0].is_some(),
        positions[1].is_some(),
        positions[2].is_some(),
    ];
    let (mut sx, mut sz) = (0.0, 0.0);
    let mut acc = [0.0; 3];
    for (k, p) in positions.iter().enumerate() {
        if let Some(p) = p {
            let c = estimates[k].confidence;
            let (wx, wz) = (w[k].0 * c, w[k].1 * c);
            sx += wx;
            sz += wz;
            acc[0] += wx * p.x;
            acc[1] += wx * p.y;
            acc[2] += wz * p.z;
        }
    }
    if !(sx > 0.0 && sz > 0.0) {
        return Err(Error::invalid(
            "weights",
            "every sensor that detected the marker has weight 0 on an axis",
        ));
    }
    let used = std::array::from_fn(|k| {
        if contributed[k] {
            let c = estimates[k].confidence;
            (w[k].0 * c / sx, w[k].1 * c / sz)
        } else {
            (0.0, 0.0)
        }
    });
    Ok(Some(Fused {
        position: Point3::new(acc[0] / sx, acc[1] / sx, acc[2] / sz),
        weights: used,
        contributed,
    }))
}

/// One sensor's entry of `artuga fuse`'s input: the marker's position in the sensor's frame
/// (null or absent: not detected) and M_{ref,sensor} (absent: the identity).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
pub struct SensorInput {
    /// [x, y, z] (m).
    #[serde(default)]
    pub position: Option<[f64; 3]>,
    /// A 4 × 4 rigid transform, row by row.
    #[serde(default)]
    pub ref_from_sensor: Option<[[f64; 4]; 4]>,
    /// The detection's confidence, 0..1 (absent: 1), as `artuga lidar detect --json` reports
    /// it; it scales the sensor's weights.
    #[serde(default)]
    pub confidence: Option<f64>,
}

/// One fusion's input: an entry per sensor (an absent or null one did not detect the marker).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
pub struct FuseInput {
    /// The visual camera's.
    #[serde(default)]
    pub visual: Option<SensorInput>,
    /// The thermal camera's.
    #[serde(default)]
    pub thermal: Option<SensorInput>,
    /// The LiDAR's.
    #[serde(default)]
    pub lidar: Option<SensorInput>,
}

/// What a bad entry of `fuse`'s input gets wrong, by field.
fn input_problem(field: &str) -> &'static str {
    match field {
        "ref_from_sensor" => " must be a 4x4 matrix",
        "confidence" => " must be a number in 0..1",
        _ => " must be [x, y, z] (metres) or null",
    }
}

impl FuseInput {
    /// The estimates of the three sensors, in [`SENSORS`] order; `what` (`[0]`, `[3]`) names
    /// the entry in errors.
    pub fn estimates(&self, what: &str) -> Result<[SensorEstimate; 3], String> {
        let none = SensorInput::default();
        let entries = [&self.visual, &self.thermal, &self.lidar];
        let mut out = Vec::with_capacity(3);
        for (s, e) in SENSORS.iter().zip(entries) {
            let e = e.as_ref().unwrap_or(&none);
            if let Some(p) = e.position
                && p.iter().any(|v| !v.is_finite())
            {
                return Err(format!("{what}.{s}.position{}", input_problem("position")));
            }
            let ref_from_sensor = match e.ref_from_sensor {
                None => Isometry3::identity(),
                Some(rows) => {
                    let r = nalgebra::Matrix3::from_fn(|i, j| rows[i][j]);
                    if ((r.transpose() * r) - nalgebra::Matrix3::identity()).norm() > 1e-6
                        || r.determinant() < 0.0
                    {
                        return Err(format!(
                            "{what}.{s}.ref_from_sensor: its rotation part is not a rotation"
                        ));
                    }
                    Isometry3::from_parts(
                        nalgebra::Translation3::new(rows[0][3], rows[1][3], rows[2][3]),
                        nalgebra::UnitQuaternion::from_matrix(&r),
                    )
                }
            };
            let confidence = e.confidence.unwrap_or(1.0);
            if !(0.0..=1.0).contains(&confidence) {
                return Err(format!(
                    "{what}.{s}.confidence{}",
                    input_problem("confidence")
                ));
            }
            out.push(SensorEstimate {
                position: e.position.map(Point3::from),
                ref_from_sensor,
                confidence,
            });
        }
        Ok(out.try_into().expect("three sensors"))
    }
}

/// Reads `artuga fuse`'s input file: one [`FuseInput`] object, or an array of them (`true`:
/// it was one object). Errors name the file, the entry and the field (`input: in.json:
/// [0].visual.position must be [x, y, z] (metres) or null`). Holds every entry; see
/// [`for_each_input`] to take them one at a time.
pub fn parse_input(file: &str, text: &str) -> Result<(Vec<[SensorEstimate; 3]>, bool), Error> {
    let mut out = Vec::new();
    let single = for_each_input(file, text.as_bytes(), |_, estimates| {
        out.push(estimates);
        Ok(())
    })?;
    Ok((out, single))
}

/// Reads `artuga fuse`'s input as [`parse_input`] does, from `reader`, and hands `each` every
/// entry (its index and estimates) as soon as it is read: the memory is one entry's whatever
/// the input's size. Returns whether the input was one object. An error from `each` stops the
/// reading and is returned as it is.
pub fn for_each_input(
    file: &str,
    reader: impl std::io::Read,
    each: impl FnMut(usize, [SensorEstimate; 3]) -> Result<(), Error>,
) -> Result<bool, Error> {
    let bad = |m: String| Error::invalid("input", format!("{file}: {m}"));
    let mut entries = Entries {
        file,
        each,
        failed: None,
    };
    let mut de = serde_json::Deserializer::from_reader(std::io::BufReader::new(reader));
    let read = serde::Deserializer::deserialize_any(&mut de, &mut entries).and_then(|single| {
        de.end()?;
        Ok(single)
    });
    match (read, entries.failed) {
        (_, Some(e)) => Err(e),
        (Ok(single), None) => Ok(single),
        // Valid JSON of the wrong kind (a number, a string): the entry is at fault.
        (Err(e), None) if e.classify() == serde_json::error::Category::Data => {
            let text = e.to_string();
            let message = text
                .rsplit_once(" at line ")
                .map_or(text.as_str(), |(m, _)| m);
            Err(bad(format!("[0]: {message}")))
        }
        (Err(e), None) => Err(bad(format!(
            "not valid JSON (line {}, column {}): {e}",
            e.line(),
            e.column()
        ))),
    }
}

/// The visitor of [`for_each_input`]: an array's elements or one object, each checked and
/// handed on; the first error is kept in `failed` (serde's own error would add a position to it).
struct Entries<'a, F> {
    file: &'a str,
    each: F,
    failed: Option<Error>,
}

impl<F: FnMut(usize, [SensorEstimate; 3]) -> Result<(), Error>> Entries<'_, F> {
    /// Checks entry `n` and hands it on.
    fn entry(&mut self, n: usize, item: serde_json::Value) -> Result<(), Error> {
        let file = self.file;
        let bad = |m: String| Error::invalid("input", format!("{file}: {m}"));
        let input: FuseInput = serde_path_to_error::deserialize(item).map_err(|e| {
            let path = e.path().to_string();
            let mut segments = path.split('.');
            let (sensor, field) = (segments.next().unwrap_or(""), segments.next().unwrap_or(""));
            let field = field.split('[').next().unwrap_or(field);
            if SENSORS.contains(&sensor) && !field.is_empty() {
                bad(format!("[{n}].{sensor}.{field}{}", input_problem(field)))
            } else {
                bad(format!("[{n}]: {}", e.into_inner()))
            }
        })?;
        let estimates = input.estimates(&format!("[{n}]")).map_err(bad)?;
        (self.each)(n, estimates)
    }

    /// Entry `n`'s result as the visitor returns it: an error is kept, and serde is told to stop.
    fn handled<E: serde::de::Error>(&mut self, n: usize, item: serde_json::Value) -> Result<(), E> {
        self.entry(n, item).map_err(|e| {
            self.failed = Some(e);
            E::custom("entry refused")
        })
    }
}

impl<'de, F: FnMut(usize, [SensorEstimate; 3]) -> Result<(), Error>> serde::de::Visitor<'de>
    for &mut Entries<'_, F>
{
    type Value = bool;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an object with visual, thermal and lidar entries, or an array of them")
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<bool, A::Error> {
        let mut n = 0;
        while let Some(item) = seq.next_element::<serde_json::Value>()? {
            self.handled(n, item)?;
            n += 1;
        }
        Ok(false)
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<bool, A::Error> {
        let item =
            serde_json::Value::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
        self.handled(0, item)?;
        Ok(true)
    }
}

/// One sensor's weights (normalised over the sensors that contributed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisWeights {
    /// In the xOy plane.
    pub xy: f64,
    /// Along z.
    pub z: f64,
}

/// One fusion's result as `artuga fuse` prints it (`position` null and no weights when no
/// sensor detected the marker).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FusedReport {
    /// X_F in the reference frame (m).
    pub position: Option<[f64; 3]>,
    /// The sensors that contributed.
    pub contributed: Vec<&'static str>,
    /// The weights used, by sensor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weights: Option<std::collections::BTreeMap<&'static str, AxisWeights>>,
}

impl From<Option<&Fused>> for FusedReport {
    fn from(f: Option<&Fused>) -> FusedReport {
        match f {
            None => FusedReport {
                position: None,
                contributed: Vec::new(),
                weights: None,
            },
            Some(f) => FusedReport {
                position: Some([f.position.x, f.position.y, f.position.z]),
                contributed: SENSORS
                    .iter()
                    .zip(f.contributed)
                    .filter(|(_, c)| *c)
                    .map(|(s, _)| *s)
                    .collect(),
                weights: Some(
                    SENSORS
                        .iter()
                        .zip(f.weights)
                        .map(|(s, (xy, z))| (*s, AxisWeights { xy, z }))
                        .collect(),
                ),
            },
        }
    }
}

/// A weights file: eq. (3) or inverse variance from one characterisation per sensor, or eq. (3)
/// per altitude band.
#[derive(Debug, Clone, PartialEq, Deserialize)]
struct WeightsFile {
    /// `equation3` (default) or `inverse-variance`.
    method: Option<String>,
    /// One characterisation per sensor.
    characterisation: Option<BySensor>,
    /// Characterisations per altitude band.
    by_altitude: Option<Vec<Band>>,
}

/// A characterisation per sensor (keys mean_xy, sd_xy, mean_z, sd_z; metres).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
struct BySensor {
    visual: Characterisation,
    thermal: Characterisation,
    lidar: Characterisation,
}

/// One altitude band of a weights file.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
struct Band {
    altitude_m: f64,
    visual: Characterisation,
    thermal: Characterisation,
    lidar: Characterisation,
}

impl Weights {
    /// `--weights`: `paper` (the published weights), `table1` (eq. 3 on the paper's Table 1),
    /// or the text of a weights file named `path` (see [`Weights`]'s variants):
    /// `{"method": "equation3" | "inverse-variance", "characterisation": {sensor: {mean_xy,
    /// sd_xy, mean_z, sd_z}}}` or `{"by_altitude": [{"altitude_m", "visual", "thermal",
    /// "lidar"}]}`.
    pub fn parse_file(path: &str, text: &str) -> Result<Weights, Error> {
        let bad = |m: String| Error::invalid("weights", format!("{path}: {m}"));
        let mut de = serde_json::Deserializer::from_str(text);
        let file: WeightsFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let at = e.path().to_string();
            let inner = e.into_inner();
            if inner.is_syntax() || inner.is_eof() {
                bad(format!(
                    "not valid JSON (line {}, column {}): {inner}",
                    inner.line(),
                    inner.column()
                ))
            } else {
                bad(format!(
                    "{at}: {inner} (keys mean_xy, sd_xy, mean_z, sd_z, metres)"
                ))
            }
        })?;
        let three = |c: BySensor| [c.visual, c.thermal, c.lidar];
        if let Some(bands) = file.by_altitude {
            let mut table: Vec<(f64, [Characterisation; 3])> = bands
                .into_iter()
                .map(|b| (b.altitude_m, [b.visual, b.thermal, b.lidar]))
                .collect();
            table.sort_by(|x, y| x.0.total_cmp(&y.0));
            return Ok(Weights::ByAltitude(table));
        }
        let c = file
            .characterisation
            .map(three)
            .ok_or_else(|| bad("needs \"characterisation\" or \"by_altitude\"".to_string()))?;
        match file.method.as_deref().unwrap_or("equation3") {
            "equation3" => Ok(Weights::Equation3(c)),
            "inverse-variance" => Ok(Weights::InverseVariance(c)),
            other => Err(bad(format!(
                "method '{other}'; allowed: equation3, inverse-variance"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(p: Option<[f64; 3]>) -> SensorEstimate {
        SensorEstimate {
            position: p.map(|p| Point3::new(p[0], p[1], p[2])),
            ref_from_sensor: Isometry3::identity(),
            confidence: 1.0,
        }
    }

    #[test]
    fn an_id_less_lidar_detection_weighs_less() {
        // The LiDAR alone 1 m off in x: with confidence 0.5 (an id-less detection) it pulls
        // the fusion half as hard.
        let estimates = |c: f64| {
            let mut e = [
                at(Some([0.0, 0.0, 1.0])),
                at(Some([0.0, 0.0, 1.0])),
                at(Some([1.0, 0.0, 1.0])),
            ];
            e[2].confidence = c;
            e
        };
        let full = fuse(&estimates(1.0), &Weights::paper()).unwrap().unwrap();
        let half = fuse(&estimates(0.5), &Weights::paper()).unwrap().unwrap();
        let (a, b) = (0.6053 + 0.3596, 0.0351);
        assert!((full.position.x - b / (a + b)).abs() < 1e-12);
        assert!((half.position.x - 0.5 * b / (a + 0.5 * b)).abs() < 1e-12);
        assert!((half.weights[2].0 - 0.5 * b / (a + 0.5 * b)).abs() < 1e-12);
    }

    #[test]
    fn the_papers_weights_sum_to_one_and_fuse_per_axis() {
        let w = Weights::paper().normalised(1.0).unwrap();
        let (sx, sz) = w.iter().fold((0.0, 0.0), |(a, b), v| (a + v.0, b + v.1));
        assert!((sx - 1.0).abs() < 1e-9 && (sz - 1.0).abs() < 1e-9);
        let f = fuse(
            &[
                at(Some([1.0, 0.0, 1.0])),
                at(Some([0.0, 1.0, 0.0])),
                at(Some([0.0, 0.0, 2.0])),
            ],
            &Weights::paper(),
        )
        .unwrap()
        .unwrap();
        assert!((f.position.x - 0.6053).abs() < 1e-9 && (f.position.y - 0.3596).abs() < 1e-9);
        assert!((f.position.z - (0.2518 + 2.0 * 0.5780)).abs() < 1e-9);
    }

    #[test]
    fn a_missing_sensor_drops_out_and_the_rest_renormalise() {
        let f = fuse(
            &[
                at(Some([1.0, 1.0, 1.0])),
                at(None),
                at(Some([3.0, 3.0, 3.0])),
            ],
            &Weights::paper(),
        )
        .unwrap()
        .unwrap();
        let wx = 0.6053 / (0.6053 + 0.0351);
        assert!((f.position.x - (wx + 3.0 * (1.0 - wx))).abs() < 1e-9);
        assert_eq!(f.contributed, [true, false, true]);
        assert!(
            fuse(&[at(None), at(None), at(None)], &Weights::paper())
                .unwrap()
                .is_none()
        );
    }

    #[test]
    fn equation_3_on_the_papers_table() {
        let w = Weights::Equation3(Weights::paper_table())
            .normalised(1.0)
            .unwrap();
        // xOy: 1/(0.0056+0.0004) : 1/(0.0099+0.0007) : 1/(0.0694+0.0047).
        assert!(
            (w[0].0 - 0.6072).abs() < 1e-3
                && (w[1].0 - 0.3436).abs() < 1e-3
                && (w[2].0 - 0.0492).abs() < 1e-3,
            "{w:?}"
        );
        assert!((w[2].1 - 0.5506).abs() < 1e-3, "{w:?}");
    }

    #[test]
    fn altitude_weights_interpolate() {
        let mut far = Weights::paper_table();
        far[2].mean_xy = 0.01; // the LiDAR better in xOy at 5 m
        let table = Weights::ByAltitude(vec![(1.0, Weights::paper_table()), (5.0, far)]);
        let w1 = table.normalised(1.0).unwrap();
        let w3 = table.normalised(3.0).unwrap();
        let w5 = table.normalised(5.0).unwrap();
        assert!(w1[2].0 < w3[2].0 && w3[2].0 < w5[2].0);
        assert_eq!(table.normalised(9.0).unwrap(), w5);
    }
}

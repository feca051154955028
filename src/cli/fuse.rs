//! `artuga fuse`: the late fusion of the three sensors.

use super::inputs::read_text;
use artuga::error::Error;
use clap::Args;
use nalgebra::Point3;
use std::path::{Path, PathBuf};

/// `artuga fuse INPUT.json [--weights paper|table1|FILE]`.
#[derive(Debug, Args)]
pub struct FuseArgs {
    /// JSON: one object (or an array of them) with "visual", "thermal", "lidar" entries, each
    /// {"position": [x, y, z] or null, "ref_from_sensor": 4x4 (optional, identity)}.
    pub input: PathBuf,
    /// paper (the published weights), table1 (eq. 3 on the paper's Table 1), or a JSON file:
    /// {"method": "equation3"|"inverse-variance", "characterisation": {sensor: {mean_xy, sd_xy,
    /// mean_z, sd_z}}} or {"by_altitude": [{"altitude_m", "visual": {…}, "thermal": {…}, "lidar": {…}}]}.
    #[arg(long, default_value = "paper")]
    pub weights: String,
}

/// `artuga fuse`.
pub fn run(args: FuseArgs) -> Result<(), Error> {
    use artuga::estimation::fusion::{
        Characterisation, SENSORS, SensorEstimate, Weights, fuse as solve,
    };
    let bad = |m: String| Error::invalid("input", format!("{}: {m}", args.input.display()));
    let characterisation =
        |v: &serde_json::Value, what: &str| -> Result<[Characterisation; 3], Error> {
            let mut out = Vec::new();
            for s in SENSORS {
                let c: Characterisation = serde_json::from_value(v[s].clone()).map_err(|e| {
                    Error::invalid(
                        "weights",
                        format!("{what}: {s}: {e} (keys mean_xy, sd_xy, mean_z, sd_z, metres)"),
                    )
                })?;
                out.push(c);
            }
            Ok([out[0], out[1], out[2]])
        };
    let weights = match args.weights.as_str() {
        "paper" => Weights::paper(),
        "table1" => Weights::Equation3(Weights::paper_table()),
        path => {
            let text = read_text(Path::new(path))?;
            let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                Error::invalid(
                    "weights",
                    format!(
                        "{path}: not valid JSON (line {}, column {}): {e}",
                        e.line(),
                        e.column()
                    ),
                )
            })?;
            if let Some(bands) = v["by_altitude"].as_array() {
                let mut table = Vec::new();
                for (k, b) in bands.iter().enumerate() {
                    let a = b["altitude_m"].as_f64().ok_or_else(|| {
                        Error::invalid(
                            "weights",
                            format!("{path}: by_altitude[{k}]: missing altitude_m"),
                        )
                    })?;
                    table.push((
                        a,
                        characterisation(b, &format!("{path}: by_altitude[{k}]"))?,
                    ));
                }
                table.sort_by(|x, y| x.0.total_cmp(&y.0));
                Weights::ByAltitude(table)
            } else {
                let c = characterisation(&v["characterisation"], path)?;
                match v["method"].as_str().unwrap_or("equation3") {
                    "equation3" => Weights::Equation3(c),
                    "inverse-variance" => Weights::InverseVariance(c),
                    other => {
                        return Err(Error::invalid(
                            "weights",
                            format!(
                                "{path}: method '{other}'; allowed: equation3, inverse-variance"
                            ),
                        ));
                    }
                }
            }
        }
    };
    let text = read_text(&args.input)?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        bad(format!(
            "not valid JSON (line {}, column {}): {e}",
            e.line(),
            e.column()
        ))
    })?;
    let single = !value.is_array();
    let items = if single {
        vec![value]
    } else {
        value.as_array().cloned().unwrap_or_default()
    };
    let mut out = Vec::new();
    for (n, item) in items.iter().enumerate() {
        let mut estimates = Vec::new();
        for s in SENSORS {
            let e = &item[s];
            let position = match &e["position"] {
                serde_json::Value::Null => None,
                p => {
                    let xyz: Vec<f64> = p
                        .as_array()
                        .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                        .unwrap_or_default();
                    if xyz.len() != 3 || xyz.iter().any(|x| !x.is_finite()) {
                        return Err(bad(format!(
                            "[{n}].{s}.position must be [x, y, z] (metres) or null"
                        )));
                    }
                    Some(Point3::new(xyz[0], xyz[1], xyz[2]))
                }
            };
            let ref_from_sensor = match &e["ref_from_sensor"] {
                serde_json::Value::Null => nalgebra::Isometry3::identity(),
                m => {
                    let rows: Vec<Vec<f64>> = serde_json::from_value(m.clone()).map_err(|_| {
                        bad(format!("[{n}].{s}.ref_from_sensor must be a 4x4 matrix"))
                    })?;
                    if rows.len() != 4 || rows.iter().any(|r| r.len() != 4) {
                        return Err(bad(format!(
                            "[{n}].{s}.ref_from_sensor must be a 4x4 matrix"
                        )));
                    }
                    let r = nalgebra::Matrix3::from_fn(|i, j| rows[i][j]);
                    if ((r.transpose() * r) - nalgebra::Matrix3::identity()).norm() > 1e-6
                        || r.determinant() < 0.0
                    {
                        return Err(bad(format!(
                            "[{n}].{s}.ref_from_sensor: its rotation part is not a rotation"
                        )));
                    }
                    nalgebra::Isometry3::from_parts(
                        nalgebra::Translation3::new(rows[0][3], rows[1][3], rows[2][3]),
                        nalgebra::UnitQuaternion::from_matrix(&r),
                    )
                }
            };
            estimates.push(SensorEstimate {
                position,
                ref_from_sensor,
            });
        }
        let estimates: [SensorEstimate; 3] = estimates.try_into().expect("three sensors");
        let fused = solve(&estimates, &weights)?;
        out.push(match fused {
            Some(f) => serde_json::json!({
                "position": [f.position.x, f.position.y, f.position.z],
                "contributed": SENSORS.iter().zip(f.contributed).filter(|(_, c)| *c).map(|(s, _)| *s).collect::<Vec<_>>(),
                "weights": SENSORS.iter().zip(f.weights).map(|(s, w)| (s.to_string(), serde_json::json!({"xy": w.0, "z": w.1}))).collect::<serde_json::Map<_, _>>(),
            }),
            None => serde_json::json!({"position": null, "contributed": []}),
        });
    }
    let result = if single {
        out.remove(0)
    } else {
        serde_json::Value::Array(out)
    };
    println!("{}", serde_json::to_string_pretty(&result).expect("JSON"));
    Ok(())
}

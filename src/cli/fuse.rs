//! `artuga fuse`: the late fusion of the three sensors.

use super::inputs::{print_json, read_text};
use artuga::error::Error;
use artuga::estimation::fusion::{FusedReport, Weights, fuse, parse_input};
use clap::Args;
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
    let weights = match args.weights.as_str() {
        "paper" => Weights::paper(),
        "table1" => Weights::Equation3(Weights::paper_table()),
        path => Weights::parse_file(path, &read_text(Path::new(path))?)?,
    };
    let (inputs, single) =
        parse_input(&args.input.display().to_string(), &read_text(&args.input)?)?;
    let mut reports = Vec::with_capacity(inputs.len());
    for estimates in &inputs {
        reports.push(FusedReport::from(fuse(estimates, &weights)?.as_ref()));
    }
    if single {
        print_json(&reports[0]);
    } else {
        print_json(&reports);
    }
    Ok(())
}

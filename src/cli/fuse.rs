//! `artuga fuse`: the late fusion of the three sensors.

use super::inputs::{print_json, read_text};
use artuga::error::Error;
use artuga::estimation::fusion::{FusedReport, Weights, for_each_input, fuse};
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
    // Two passes over the file, one entry in memory at a time (a log of any length): the
    // first checks every entry and its fusion, so that an error is one line and no half
    // report reaches the output; the second prints.
    let name = args.input.display().to_string();
    let open = || {
        std::fs::File::open(&args.input).map_err(|source| Error::Read {
            path: name.clone(),
            source,
        })
    };
    let single = for_each_input(&name, open()?, |_, estimates| {
        fuse(&estimates, &weights).map(|_| ())
    })?;
    if single {
        let mut report = None;
        for_each_input(&name, open()?, |_, estimates| {
            report = Some(FusedReport::from(fuse(&estimates, &weights)?.as_ref()));
            Ok(())
        })?;
        print_json(&report);
        return Ok(());
    }
    use serde::ser::{SerializeSeq, Serializer};
    use std::io::Write;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let written = (|| -> Result<(), Box<dyn std::error::Error>> {
        let mut json = serde_json::Serializer::pretty(&mut out);
        let mut seq = json.serialize_seq(None)?;
        let mut failed = None;
        for_each_input(&name, open()?, |_, estimates| {
            let report = FusedReport::from(fuse(&estimates, &weights)?.as_ref());
            if failed.is_none() {
                // Through a JSON value, as `print_json` prints (its keys in order).
                let value = serde_json::to_value(&report).expect("reports serialise to JSON");
                failed = seq.serialize_element(&value).err();
            }
            Ok(())
        })?;
        if let Some(e) = failed {
            return Err(e.into());
        }
        seq.end()?;
        writeln!(out)?;
        out.flush()?;
        Ok(())
    })();
    written.map_err(|e| match e.downcast::<Error>() {
        Ok(e) => *e,
        Err(e) => Error::invalid("output", e.to_string()),
    })?;
    Ok(())
}

//! `artuga log info`: what a recorded flight holds; and what `detect`, `lidar detect` and
//! `fuse` share when their input is a log (the flags of a log input, the loop over its
//! messages with a progress bar, JSON lines and CSV output).

use super::inputs::print_json;
use artuga::error::Error;
use artuga::formats::log::{self, LogError, Record, Selection};
use clap::{Args, Subcommand};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// `artuga log …`.
#[derive(Debug, Subcommand)]
pub enum LogCommand {
    /// Topics, message types, counts, rates and duration of a recorded flight (ROS 2 MCAP or
    /// ROS 1 bag), as `ros2 bag info` gives them.
    Info(InfoArgs),
    /// Write a topic's messages as files: images as PNG (their pixels as sent: 8- or 16-bit
    /// gray, RGB, RGBA; BGR as RGB; Bayer demosaiced), point clouds as binary PCD, named
    /// NNNNNN-STAMP_NS.png|.pcd in message order.
    Extract(ExtractArgs),
}

/// `artuga log extract FLIGHT --topic T --out DIR [--start S --end S]`.
#[derive(Debug, Args)]
pub struct ExtractArgs {
    /// The log: MCAP (ROS 2) or ROS 1 bag.
    pub log: PathBuf,
    /// The topic (sensor_msgs/Image, CompressedImage or PointCloud2).
    #[arg(long)]
    pub topic: String,
    /// Start of the window, seconds after the log's first message.
    #[arg(long, value_name = "SECONDS")]
    pub start: Option<f64>,
    /// End of the window, seconds after the log's first message.
    #[arg(long, value_name = "SECONDS")]
    pub end: Option<f64>,
    /// The folder to write into (made when missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `artuga log info FLIGHT [--json]`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The log: MCAP (ROS 2, rosbag2's default storage) or ROS 1 bag (format 2.0).
    pub log: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `artuga log`.
pub fn run(command: LogCommand) -> Result<(), Error> {
    match command {
        LogCommand::Extract(args) => extract(args),
        LogCommand::Info(args) => {
            let info = log::info(&args.log)?;
            if args.json {
                print_json(&info);
                return Ok(());
            }
            println!("Files:             {}", info.path);
            println!(
                "Format:            {}{}",
                info.format,
                if info.indexed {
                    " (indexed)"
                } else {
                    " (no index: scanned)"
                }
            );
            println!("Duration:          {:.3} s", info.duration_s);
            println!("Start:             {:.9} s", info.start_ns as f64 * 1e-9);
            println!("End:               {:.9} s", info.end_ns as f64 * 1e-9);
            println!("Messages:          {}", info.messages);
            println!(
                "Chunks:            {}{}",
                info.chunks,
                if info.compression.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", info.compression.join(", "))
                }
            );
            println!("Topic information:");
            for t in &info.topics {
                println!(
                    "  Topic: {} | Type: {} | Count: {} | Rate: {:.2} Hz | Serialization Format: {}",
                    t.topic.topic, t.topic.type_name, t.topic.count, t.rate_hz, t.topic.encoding
                );
            }
            Ok(())
        }
    }
}

/// The flags of a log input, shared by `detect` and `lidar detect`.
#[derive(Debug, Args, Clone, Default)]
pub struct LogFlags {
    /// With a recorded flight (.mcap or .bag) as the input: the topic to read (its messages'
    /// type says how: sensor_msgs/Image, CompressedImage, PointCloud2).
    #[arg(long)]
    pub topic: Option<String>,
    /// With a log: start of the window, seconds after its first message [default: its start].
    #[arg(long, value_name = "SECONDS")]
    pub start: Option<f64>,
    /// With a log: end of the window, seconds after its first message [default: its end].
    #[arg(long, value_name = "SECONDS")]
    pub end: Option<f64>,
    /// With a log: print CSV (one row per detection, a row with an empty id for a message
    /// without any) instead of text; --json prints one JSON object per line, per message.
    #[arg(long)]
    pub csv: bool,
}

impl LogFlags {
    /// Whether the inputs are a log: the flags name a topic, or the one input ends in .mcap or
    /// .bag (then a topic must be given).
    pub fn log_input<'a>(&self, inputs: &'a [PathBuf]) -> Result<Option<&'a Path>, Error> {
        let is_log = inputs.iter().any(|p| log::is_log_path(p));
        if self.topic.is_none() && !is_log {
            for (flag, given) in [
                ("start", self.start.is_some()),
                ("end", self.end.is_some()),
                ("csv", self.csv),
            ] {
                if given {
                    return Err(Error::invalid(
                        flag,
                        format!("--{flag} is for a recorded flight (.mcap, .bag) with --topic"),
                    ));
                }
            }
            return Ok(None);
        }
        if inputs.len() != 1 {
            return Err(Error::invalid(
                "topic",
                format!(
                    "{} inputs; allowed: one recorded flight (.mcap or .bag) with --topic",
                    inputs.len()
                ),
            ));
        }
        if self.topic.is_none() {
            return Err(Error::invalid(
                "topic",
                format!(
                    "{} is a recorded flight: give --topic (artuga log info lists its topics)",
                    inputs[0].display()
                ),
            ));
        }
        for (flag, v) in [("start", self.start), ("end", self.end)] {
            if let Some(v) = v
                && !(v.is_finite() && v >= 0.0)
            {
                return Err(Error::invalid(
                    flag,
                    format!("{v}; allowed: seconds ≥ 0 after the log's first message"),
                ));
            }
        }
        if let (Some(a), Some(b)) = (self.start, self.end)
            && b < a
        {
            return Err(Error::invalid(
                "end",
                format!("{b} s is before --start {a} s; allowed: end ≥ start"),
            ));
        }
        Ok(Some(&inputs[0]))
    }

    /// The selection: the topic (and `extra` topics read along, such as a camera_info).
    pub fn selection(&self, extra: &[String]) -> Selection {
        let mut topics: Vec<String> = self.topic.iter().cloned().collect();
        topics.extend(extra.iter().cloned());
        Selection {
            topics,
            start_s: self.start,
            end_s: self.end,
        }
    }
}

/// The camera_info topic beside an image topic (`/cam/image_raw` → `/cam/camera_info`), when
/// the log has it.
pub fn camera_info_topic(path: &Path, image_topic: &str) -> Result<Option<String>, Error> {
    let parent = image_topic.rsplit_once('/').map(|(p, _)| p).unwrap_or("");
    let candidates = [
        format!("{parent}/camera_info"),
        format!(
            "{}/camera_info",
            parent.rsplit_once('/').map(|(p, _)| p).unwrap_or("")
        ),
    ];
    let info = log::info(path)?;
    for c in candidates {
        if info.topics.iter().any(|t| {
            t.topic.topic == c
                && log::messages::ros1_name(&t.topic.type_name) == "sensor_msgs/CameraInfo"
        }) {
            return Ok(Some(c));
        }
    }
    Ok(None)
}

/// Runs `process` on every selected message: a message that does not decode
/// ([`Error::Message`]) is one error line and the reading goes on; any other error stops it.
/// A progress bar with the rate shows on a terminal. The reading fails when every message
/// failed, and when the log is damaged (after the messages before the damage).
pub fn each_message(
    path: &Path,
    selection: &Selection,
    mut process: impl FnMut(Record<'_>) -> Result<(), Error>,
) -> Result<(), Error> {
    let bar =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::hidden());
    if std::io::stderr().is_terminal()
        && let Ok(info) = log::info(path)
    {
        let n: u64 = info
            .topics
            .iter()
            .filter(|t| selection.topics.first() == Some(&t.topic.topic))
            .map(|t| t.topic.count)
            .sum();
        bar.set_length(n);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} [{bar:40}] {pos}/{len} messages, {per_sec}, {eta} left",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        bar.set_message(path.display().to_string());
        bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    }
    let (mut done, mut failed) = (0u64, 0u64);
    let main = selection.topics.first().cloned().unwrap_or_default();
    let outcome = log::read(path, selection, |record| {
        let counted = record.topic == main;
        match process(record) {
            Ok(()) => {
                if counted {
                    done += 1;
                }
            }
            Err(e @ Error::Message { .. }) => {
                bar.suspend(|| eprintln!("error: {e}"));
                failed += 1;
            }
            Err(e) => return Err(e),
        }
        if counted {
            bar.inc(1);
        }
        Ok(())
    });
    bar.finish_and_clear();
    outcome?;
    if failed > 0 && done == 0 {
        return Err(Error::invalid(
            "topic",
            format!("none of the {failed} message(s) on {main} could be decoded"),
        ));
    }
    Ok(())
}

/// A decoding error of one message ([`Error::Message`]).
pub fn message_error(
    path: &Path,
    record: &Record<'_>,
    source: artuga::formats::log::wire::WireError,
) -> Error {
    Error::Message {
        path: path.display().to_string(),
        topic: record.topic.to_string(),
        log_time_ns: record.log_time_ns,
        source: Box::new(source),
    }
}

/// A refusal of a topic whose type a command does not read.
pub fn wrong_type(record: &Record<'_>, allowed: &str) -> Error {
    Error::Log(LogError::Open {
        path: record.topic.to_string(),
        reason: format!(
            "messages of type '{}'; allowed: {allowed}",
            record.type_name
        ),
    })
}

/// Prints one JSON object on one line (keys in order, as every `--json`).
pub fn print_json_line(report: &impl serde::Serialize) -> Result<(), Error> {
    let value = serde_json::to_value(report).expect("reports serialise to JSON");
    let mut out = std::io::stdout().lock();
    writeln!(out, "{value}").map_err(|e| Error::invalid("output", e.to_string()))
}

/// `artuga log extract`.
fn extract(args: ExtractArgs) -> Result<(), Error> {
    use artuga::formats::log::messages;
    let flags = LogFlags {
        topic: Some(args.topic.clone()),
        start: args.start,
        end: args.end,
        csv: false,
    };
    flags.log_input(std::slice::from_ref(&args.log))?;
    std::fs::create_dir_all(&args.out).map_err(|source| Error::Read {
        path: args.out.display().to_string(),
        source,
    })?;
    artuga::output::check_folder("out", &args.out)?;
    let mut index = 0usize;
    let path = args.log.as_path();
    each_message(path, &flags.selection(&[]), |record| {
        let type_name = messages::ros1_name(record.type_name);
        let (stamp, bytes, ext) = match type_name.as_str() {
            messages::IMAGE | messages::COMPRESSED_IMAGE => {
                let frame = if type_name == messages::IMAGE {
                    messages::image(record.wire, record.data, record.type_name)
                } else {
                    messages::compressed_image(record.wire, record.data, record.type_name)
                }
                .map_err(|e| message_error(path, &record, e))?;
                let mut png = Vec::new();
                frame
                    .image
                    .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
                    .map_err(|e| Error::invalid("out", e.to_string()))?;
                (frame.header.stamp_ns, png, "png")
            }
            messages::POINT_CLOUD2 => {
                let scan = messages::point_cloud2(record.wire, record.data, record.type_name)
                    .map_err(|e| message_error(path, &record, e))?;
                let pcd = artuga::formats::cloud::to_bytes(
                    &scan.cloud,
                    artuga::formats::cloud::CloudFormat::Pcd,
                    artuga::formats::cloud::Encoding::Binary,
                )?;
                (scan.header.stamp_ns, pcd, "pcd")
            }
            _ => {
                return Err(wrong_type(
                    &record,
                    "sensor_msgs/Image, CompressedImage or PointCloud2",
                ));
            }
        };
        let file = args.out.join(format!("{index:06}-{stamp}.{ext}"));
        artuga::output::write_atomic(&file, &bytes)?;
        index += 1;
        Ok(())
    })?;
    eprintln!("{index} file(s) written into {}", args.out.display());
    Ok(())
}

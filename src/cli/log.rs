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
    /// The log: MCAP (ROS 2), rosbag2 sqlite3 (.db3, or its bag folder) or ROS 1 bag.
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
    /// Threads that decode and encode the messages (one more reads the log; the files are the
    /// same whatever the number) [default: the available cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// `artuga log info FLIGHT [--json]`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The log: MCAP (ROS 2, rosbag2's default storage), rosbag2 sqlite3 (.db3, or its bag
    /// folder with metadata.yaml) or ROS 1 bag (format 2.0).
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
            println!("Files:             {}", info.files.join(", "));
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

/// The window and the threads of a log's reading, shared by `detect`, `lidar detect` and
/// `fuse`.
#[derive(Debug, Args, Clone, Default)]
pub struct LogWindow {
    /// With a recorded flight: start of the window, seconds after its first message [default:
    /// its start].
    #[arg(long, value_name = "SECONDS")]
    pub start: Option<f64>,
    /// With a recorded flight: end of the window, seconds after its first message [default:
    /// its end].
    #[arg(long, value_name = "SECONDS")]
    pub end: Option<f64>,
    /// With a recorded flight: detector threads (one more thread reads the log; the output is
    /// the same, in message order, whatever the number) [default: the available cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

impl LogWindow {
    /// Refuses a window that is not seconds ≥ 0 in order, and 0 threads.
    pub fn check(&self) -> Result<(), Error> {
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
        if self.threads == Some(0) {
            return Err(Error::invalid("threads", "0; allowed: 1 or more"));
        }
        Ok(())
    }

    /// The flags given that only a log takes.
    fn given(&self) -> Option<&'static str> {
        [
            ("start", self.start.is_some()),
            ("end", self.end.is_some()),
            ("threads", self.threads.is_some()),
        ]
        .into_iter()
        .find_map(|(flag, given)| given.then_some(flag))
    }

    /// The detector threads: `--threads`, else the available cores.
    pub fn threads(&self) -> usize {
        self.threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        })
    }
}

/// The flags of a log input, shared by `detect` and `lidar detect`.
#[derive(Debug, Args, Clone, Default)]
pub struct LogFlags {
    /// With a recorded flight (.mcap, .bag, a rosbag2 .db3 or bag folder) as the input: the topic to read (its messages'
    /// type says how: sensor_msgs/Image, CompressedImage, PointCloud2).
    #[arg(long)]
    pub topic: Option<String>,
    /// The window and the threads.
    #[command(flatten)]
    pub window: LogWindow,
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
            if let Some(flag) = self.window.given().or(self.csv.then_some("csv")) {
                return Err(Error::invalid(
                    flag,
                    format!(
                        "--{flag} is for a recorded flight (.mcap, .bag, .db3, a rosbag2 folder) with --topic"
                    ),
                ));
            }
            return Ok(None);
        }
        if inputs.len() != 1 {
            return Err(Error::invalid(
                "topic",
                format!(
                    "{} inputs; allowed: one recorded flight (.mcap, .bag, .db3 or a rosbag2 folder) with --topic",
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
        self.window.check()?;
        Ok(Some(&inputs[0]))
    }

    /// The selection: the topic (and `extra` topics read along, such as a camera_info).
    pub fn selection(&self, extra: &[String]) -> Selection {
        let mut topics: Vec<String> = self.topic.iter().cloned().collect();
        topics.extend(extra.iter().cloned());
        Selection {
            topics,
            start_s: self.window.start,
            end_s: self.window.end,
            origin_ns: None,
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

/// The progress and the failures of a loop over a log's messages: a message that does not
/// decode ([`Error::Message`]) is one error line and the reading goes on; any other error
/// stops it; the loop fails when every message of the main topic failed.
struct Tally {
    bar: indicatif::ProgressBar,
    main: String,
    done: u64,
    failed: u64,
}

impl Tally {
    /// A progress bar with the rate, shown on a terminal, over the main (first) topic.
    fn new(path: &Path, selection: &Selection) -> Tally {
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
        Tally {
            bar,
            main: selection.topics.first().cloned().unwrap_or_default(),
            done: 0,
            failed: 0,
        }
    }

    /// Counts one message's outcome (`counted`: it is on the main topic); the error that
    /// stops the loop is returned.
    fn settle(&mut self, counted: bool, outcome: Result<(), Error>) -> Result<(), Error> {
        match outcome {
            Ok(()) => {
                if counted {
                    self.done += 1;
                }
            }
            Err(e @ Error::Message { .. }) => {
                self.bar.suspend(|| eprintln!("error: {e}"));
                self.failed += 1;
            }
            Err(e) => return Err(e),
        }
        if counted {
            self.bar.inc(1);
        }
        Ok(())
    }

    /// After the reading (`outcome`): its error, else a refusal when every message failed.
    fn finish(self, outcome: Result<(), Error>) -> Result<(), Error> {
        self.bar.finish_and_clear();
        outcome?;
        if self.failed > 0 && self.done == 0 {
            return Err(Error::invalid(
                "topic",
                format!(
                    "none of the {} message(s) on {} could be decoded",
                    self.failed, self.main
                ),
            ));
        }
        Ok(())
    }
}

/// The messages between their reading and their output, in message order: message
/// `first + i` is `slots[i]`, on the main topic or not, with its outcome once there.
struct Order<D> {
    slots: std::collections::VecDeque<(bool, Option<Result<D, Error>>)>,
    first: u64,
}

impl<D> Order<D> {
    /// A new message (`counted`: on the main topic), its outcome already known or not; its
    /// number.
    fn push(&mut self, counted: bool, outcome: Option<Result<D, Error>>) -> u64 {
        self.slots.push_back((counted, outcome));
        self.first + self.slots.len() as u64 - 1
    }

    /// The outcome of message `seq`.
    fn place(&mut self, seq: u64, outcome: Result<D, Error>) {
        self.slots[(seq - self.first) as usize].1 = Some(outcome);
    }

    /// The first message, when its outcome is there.
    fn pop_ready(&mut self) -> Option<(bool, Result<D, Error>)> {
        if self.slots.front().is_some_and(|s| s.1.is_some()) {
            let (counted, outcome) = self.slots.pop_front()?;
            self.first += 1;
            return Some((counted, outcome?));
        }
        None
    }
}

/// Runs a pipeline of three steps over the selected messages: `prepare` on the reading
/// thread, in message order (the job of a message, its bytes copied with whatever state the
/// messages before it set; `None` for a message taken there, such as a camera_info), `work`
/// on one of `threads` detector threads (decoding and detection), and `emit` back on the
/// reading thread in message order whatever the threads (the output), so what is printed is
/// the same for any number of threads. At most 4 messages per thread are between their
/// reading and their output: the memory stays a few messages whatever the log's length.
/// With one thread everything runs on this one, a message at a time. Errors as [`Tally`]
/// says, each met in message order; the reading fails when the log is damaged, after the
/// messages before the damage.
///
/// The chunks of an indexed MCAP file are decompressed on the detector threads too (up to
/// 2 per thread read ahead; [`log::read_chunked`]): the reading thread only reads their
/// bytes, walks the messages in log-time order and copies each one's bytes. The job queue is
/// a `crossbeam-channel` bounded channel: the detector threads take from one queue (std's
/// `mpsc` receiver has a single consumer) and the reader blocks when it is full.
pub fn each_message_in_threads<J: Send, D: Send>(
    path: &Path,
    selection: &Selection,
    threads: usize,
    mut prepare: impl FnMut(Record<'_>) -> Result<Option<J>, Error>,
    work: impl Fn(J) -> Result<D, Error> + Sync,
    emit: impl FnMut(D) -> Result<(), Error>,
) -> Result<(), Error> {
    let mut tally = Tally::new(path, selection);
    if threads <= 1 {
        let mut emit = emit;
        let outcome = log::read(path, selection, |record| {
            let counted = record.topic == tally.main;
            let outcome = match prepare(record) {
                Ok(None) => return Ok(()),
                Ok(Some(job)) => work(job).and_then(&mut emit),
                Err(e) => Err(e),
            };
            tally.settle(counted, outcome)
        });
        return tally.finish(outcome);
    }
    let limit = 4 * threads;
    let ahead = 2 * threads;
    let (job_tx, job_rx) = crossbeam_channel::bounded::<Job<J>>(limit + ahead);
    let (done_tx, done_rx) = crossbeam_channel::unbounded::<Done<D>>();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            let (jobs, done, work) = (job_rx.clone(), done_tx.clone(), &work);
            scope.spawn(move || {
                for job in jobs {
                    let outcome = match job {
                        Job::Chunk(packed) => Done::Chunk(packed.pos, packed.unpack()),
                        Job::Message(seq, job) => Done::Message(seq, work(job)),
                    };
                    if done.send(outcome).is_err() {
                        break;
                    }
                }
            });
        }
        drop((job_rx, done_tx));
        let mut pipe = Pipeline {
            tally,
            prepare,
            emit,
            jobs: Some(job_tx),
            done: done_rx,
            order: Order {
                slots: std::collections::VecDeque::new(),
                first: 0,
            },
            unpacked: std::collections::HashMap::new(),
            limit,
            stopped: false,
        };
        let outcome = log::read_chunked(path, selection, ahead, &mut pipe);
        // The threads take jobs until the queue is dropped: they end after the last.
        pipe.jobs = None;
        if pipe.stopped {
            // A processing error stopped the reading: nothing after it is emitted (the
            // threads finish their jobs, whose outcomes are dropped).
            return pipe.tally.finish(outcome);
        }
        // The messages read before the end (or the damage) are emitted before its error.
        let drained = (|| {
            pipe.flush()?;
            while !pipe.order.slots.is_empty() {
                pipe.receive()?;
            }
            Ok(())
        })();
        pipe.tally.finish(drained.and(outcome))
    })
}

/// A detector thread's job: a chunk to decompress, or message `seq`'s work.
enum Job<J> {
    Chunk(log::mcap_file::Packed),
    Message(u64, J),
}

/// What a detector thread gives back: chunk `pos` decompressed, or message `seq`'s outcome.
enum Done<D> {
    Chunk(usize, Result<log::mcap_file::Unpacked, LogError>),
    Message(u64, Result<D, Error>),
}

/// The reading thread's side of [`each_message_in_threads`]: it hands chunks and jobs to the
/// threads and emits the outcomes in message order.
struct Pipeline<J, D, P, M> {
    tally: Tally,
    prepare: P,
    emit: M,
    jobs: Option<crossbeam_channel::Sender<Job<J>>>,
    done: crossbeam_channel::Receiver<Done<D>>,
    order: Order<D>,
    /// Chunks back from the threads before the reading needs them.
    unpacked: std::collections::HashMap<usize, Result<log::mcap_file::Unpacked, LogError>>,
    limit: usize,
    /// Whether a processing error (not the log's) stopped the reading.
    stopped: bool,
}

impl<J, D, P, M> Pipeline<J, D, P, M>
where
    P: FnMut(Record<'_>) -> Result<Option<J>, Error>,
    M: FnMut(D) -> Result<(), Error>,
{
    /// Sends a job to the threads (they take jobs until the queue is dropped: it stays open).
    fn send(&self, job: Job<J>) {
        if let Some(jobs) = &self.jobs {
            let _ = jobs.send(job);
        }
    }

    /// Files one outcome from the threads (`wait`: waiting for it), then emits what is ready;
    /// false when none was there.
    fn take(&mut self, wait: bool) -> Result<bool, Error> {
        let next = if wait {
            Some(self.done.recv().expect("detector threads hold the jobs"))
        } else {
            self.done.try_recv().ok()
        };
        match next {
            None => return Ok(false),
            Some(Done::Chunk(pos, chunk)) => {
                self.unpacked.insert(pos, chunk);
            }
            Some(Done::Message(seq, outcome)) => self.order.place(seq, outcome),
        }
        self.flush()?;
        Ok(true)
    }

    /// Waits for one outcome, then emits what is ready.
    fn receive(&mut self) -> Result<(), Error> {
        self.take(true).map(|_| ())
    }

    /// Emits every message at the front whose outcome is there.
    fn flush(&mut self) -> Result<(), Error> {
        while let Some((counted, outcome)) = self.order.pop_ready() {
            self.tally
                .settle(counted, outcome.and_then(&mut self.emit))?;
        }
        Ok(())
    }

    /// `step`, noting when its error stops the reading.
    fn noting(&mut self, step: impl FnOnce(&mut Self) -> Result<(), Error>) -> Result<(), Error> {
        let outcome = step(self);
        self.stopped |= outcome.is_err();
        outcome
    }
}

impl<J, D, P, M> log::mcap_file::ChunkSink<Error> for Pipeline<J, D, P, M>
where
    P: FnMut(Record<'_>) -> Result<Option<J>, Error>,
    M: FnMut(D) -> Result<(), Error>,
{
    fn unpack(&mut self, packed: log::mcap_file::Packed) -> Result<(), Error> {
        self.send(Job::Chunk(packed));
        Ok(())
    }

    fn unpacked(&mut self, pos: usize) -> Result<log::mcap_file::Unpacked, Error> {
        loop {
            if let Some(chunk) = self.unpacked.remove(&pos) {
                return Ok(chunk?);
            }
            self.noting(Self::receive)?;
        }
    }

    fn message(&mut self, record: Record<'_>) -> Result<(), Error> {
        let counted = record.topic == self.tally.main;
        match (self.prepare)(record) {
            Ok(None) => return Ok(()),
            Ok(Some(job)) => {
                let seq = self.order.push(counted, None);
                self.send(Job::Message(seq, job));
            }
            Err(e) => {
                self.order.push(counted, Some(Err(e)));
            }
        }
        self.noting(|pipe| {
            while pipe.take(false)? {}
            pipe.flush()?;
            while pipe.order.slots.len() >= pipe.limit {
                pipe.receive()?;
            }
            Ok(())
        })
    }
}

/// A CSV writer on standard output with its header written, when `csv` is set.
pub fn csv_out(csv: bool, header: &[&str]) -> Result<Option<csv::Writer<std::io::Stdout>>, Error> {
    if !csv {
        return Ok(None);
    }
    let mut w = csv::Writer::from_writer(std::io::stdout());
    w.write_record(header).map_err(csv_error)?;
    Ok(Some(w))
}

/// Writes CSV rows and flushes them (so a long log's rows come as they are made).
pub fn csv_rows(
    w: &mut csv::Writer<std::io::Stdout>,
    rows: impl IntoIterator<Item = Vec<String>>,
) -> Result<(), Error> {
    for row in rows {
        w.write_record(&row).map_err(csv_error)?;
    }
    w.flush()
        .map_err(|e| Error::invalid("output", e.to_string()))
}

/// A CSV error as an output error.
fn csv_error(e: csv::Error) -> Error {
    Error::invalid("output", e.to_string())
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
        window: LogWindow {
            start: args.start,
            end: args.end,
            threads: args.threads,
        },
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
    // On the reading thread: the type checked, the bytes copied.
    let prepare = |record: Record<'_>| {
        match messages::ros1_name(record.type_name).as_str() {
            messages::IMAGE | messages::COMPRESSED_IMAGE | messages::POINT_CLOUD2 => {}
            _ => {
                return Err(wrong_type(
                    &record,
                    "sensor_msgs/Image, CompressedImage or PointCloud2",
                ));
            }
        }
        Ok(Some(record.to_owned_record()))
    };
    // On a thread: decoding and encoding.
    let work = |owned: log::OwnedRecord| {
        let record = owned.record();
        let type_name = messages::ros1_name(record.type_name);
        if type_name == messages::POINT_CLOUD2 {
            let scan = messages::point_cloud2(record.wire, record.data, record.type_name)
                .map_err(|e| message_error(path, &record, e))?;
            let pcd = artuga::formats::cloud::to_bytes(
                &scan.cloud,
                artuga::formats::cloud::CloudFormat::Pcd,
                artuga::formats::cloud::Encoding::Binary,
            )?;
            return Ok((scan.header.stamp_ns, pcd, "pcd"));
        }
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
        Ok((frame.header.stamp_ns, png, "png"))
    };
    // Back on the reading thread, in message order: the file.
    let emit = |(stamp, bytes, ext): (i64, Vec<u8>, &str)| {
        let file = args.out.join(format!("{index:06}-{stamp}.{ext}"));
        artuga::output::write_atomic(&file, &bytes)?;
        index += 1;
        Ok(())
    };
    each_message_in_threads(
        path,
        &flags.selection(&[]),
        flags.window.threads(),
        prepare,
        work,
        emit,
    )?;
    eprintln!("{index} file(s) written into {}", args.out.display());
    Ok(())
}

/// The `--out-mcap` of `detect`, `lidar detect` and `fuse` over a log: the results as
/// messages in an MCAP file, written when all is read (into a temporary file renamed into
/// place: nothing half-written).
pub struct OutMcap {
    path: PathBuf,
    writer: artuga::formats::log::write::FlightWriter,
}

impl OutMcap {
    /// The writer when `--out-mcap` is given (`log`: the input is a recorded flight); refuses a
    /// path that is not .mcap, and the flag without a log.
    pub fn new(out: Option<&Path>, log: bool) -> Result<Option<OutMcap>, Error> {
        let Some(out) = out else {
            return Ok(None);
        };
        if !log {
            return Err(Error::invalid(
                "out-mcap",
                "--out-mcap is for a recorded flight (.mcap, .bag, .db3, a rosbag2 folder) with --topic",
            ));
        }
        if out.extension().and_then(|e| e.to_str()) != Some("mcap") {
            return Err(Error::invalid(
                "out-mcap",
                format!("'{}'; allowed: a .mcap path", out.display()),
            ));
        }
        Ok(Some(OutMcap {
            path: out.to_path_buf(),
            writer: artuga::formats::log::write::FlightWriter::new()
                .map_err(|e| Error::invalid("out-mcap", e.to_string()))?,
        }))
    }

    /// Writes one image's markers (id, corners) as a `foxglove.ImageAnnotations` on `topic`.
    pub fn image_annotations(
        &mut self,
        topic: &str,
        log_time_ns: u64,
        stamp_ns: i64,
        markers: &[(usize, [[f64; 2]; 4])],
    ) -> Result<(), Error> {
        use artuga::formats::log::write::{IMAGE_ANNOTATIONS_SCHEMA, image_annotations_json};
        self.writer
            .write_json(
                topic,
                "foxglove.ImageAnnotations",
                IMAGE_ANNOTATIONS_SCHEMA,
                log_time_ns,
                &image_annotations_json(stamp_ns, markers),
            )
            .map_err(|e| Error::invalid("out-mcap", e.to_string()))
    }

    /// Writes one `foxglove.SceneUpdate` on `topic`.
    pub fn scene_update(
        &mut self,
        topic: &str,
        log_time_ns: u64,
        stamp_ns: i64,
        frame_id: &str,
        entities: &[artuga::formats::log::write::SceneEntity],
    ) -> Result<(), Error> {
        use artuga::formats::log::write::{SCENE_UPDATE_SCHEMA, scene_update_json};
        self.writer
            .write_json(
                topic,
                "foxglove.SceneUpdate",
                SCENE_UPDATE_SCHEMA,
                log_time_ns,
                &scene_update_json(stamp_ns, frame_id, entities),
            )
            .map_err(|e| Error::invalid("out-mcap", e.to_string()))
    }

    /// Finishes the file and renames it into place.
    pub fn finish(self) -> Result<(), Error> {
        let bytes = self
            .writer
            .finish()
            .map_err(|e| Error::invalid("out-mcap", e.to_string()))?;
        artuga::output::write_atomic(&self.path, &bytes)?;
        Ok(())
    }
}

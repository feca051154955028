//! Recorded flights: ROS 2 bags in MCAP (rosbag2's default storage) or sqlite3 ([`db3`]),
//! and ROS 1 bags.
//!
//! [`read`] delivers the messages of the selected topics inside a time window, one
//! [`Record`] at a time (its bytes borrowed, so a long flight never sits in memory); the
//! container is told by its first bytes ([`mcap_file`] for `\x89MCAP0\r\n`, [`bag`] for
//! `#ROSBAG V2.0`, [`db3`] for `SQLite format 3`; a rosbag2 folder is its storage files, one
//! after the other when `ros2 bag record --max-bag-size` split it), and an indexed file is
//! read through its index, decompressing only the chunks that hold what was asked
//! ([`read_chunked`] lets the caller decompress them on other threads). [`info`] summarises
//! a log as `ros2 bag info` does.
//! [`messages`] decodes the sensor messages (images, point clouds, camera info, transforms)
//! from either wire format ([`wire`]) into our types; [`write`] writes a flight as MCAP.
//!
//! Times are nanoseconds since the Unix epoch: a record's `log_time_ns` is when it was
//! recorded, a message's `header.stamp` when its sensor took it.

pub mod bag;
pub mod db3;
pub mod mcap_file;
pub mod messages;
pub mod wire;
pub mod write;

use serde::Serialize;
use std::path::Path;
use wire::Wire;

/// The first bytes of an MCAP file.
pub const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Why a log could not be read: one line naming the file and what is allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LogError {
    /// The file could not be opened or read.
    #[error("{path}: {reason}")]
    Open {
        /// The file.
        path: String,
        /// What failed.
        reason: String,
    },
    /// The file is neither MCAP nor a ROS 1 bag.
    #[error(
        "{path}: not a recorded flight (its first bytes are neither MCAP's \\x89MCAP0\\r\\n, '#ROSBAG V2.0' nor 'SQLite format 3'); allowed: an MCAP file (ROS 2), a rosbag2 sqlite3 database (.db3, or its bag folder) or a ROS 1 bag (format 2.0)"
    )]
    Magic {
        /// The file.
        path: String,
    },
    /// The file is damaged (truncated, a bad record or chunk): the messages before are read.
    #[error("{path}: damaged at byte {offset}: {reason}")]
    Damaged {
        /// The file.
        path: String,
        /// Where (bytes from the start of the file).
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A topic that is not in the log.
    #[error("{path}: topic '{topic}' is not in the log; allowed: {}", if topics.is_empty() { "(the log has no topics)".to_string() } else { topics.join(", ") })]
    Topic {
        /// The file.
        path: String,
        /// The topic asked for.
        topic: String,
        /// The topics there are.
        topics: Vec<String>,
    },
    /// A channel whose message encoding we do not decode.
    #[error(
        "{path}: topic '{topic}' has message encoding '{encoding}'; allowed: cdr (ROS 2) or ros1"
    )]
    Encoding {
        /// The file.
        path: String,
        /// The topic.
        topic: String,
        /// Its encoding.
        encoding: String,
    },
}

/// One recorded message.
#[derive(Debug, Clone, Copy)]
pub struct Record<'a> {
    /// Its topic.
    pub topic: &'a str,
    /// Its type as the log names it (`sensor_msgs/msg/Image`, ROS 1's `sensor_msgs/Image`).
    pub type_name: &'a str,
    /// The log's message encoding (`cdr`, `ros1`).
    pub encoding: &'a str,
    /// The wire format of `data`.
    pub wire: Wire,
    /// When it was recorded (ns since the epoch).
    pub log_time_ns: u64,
    /// The serialised message.
    pub data: &'a [u8],
}

impl Record<'_> {
    /// The record with its strings and bytes copied, to be sent to another thread.
    pub fn to_owned_record(&self) -> OwnedRecord {
        OwnedRecord {
            topic: self.topic.to_string(),
            type_name: self.type_name.to_string(),
            encoding: self.encoding.to_string(),
            wire: self.wire,
            log_time_ns: self.log_time_ns,
            data: self.data.to_vec(),
        }
    }
}

/// A [`Record`] that owns its strings and bytes (what a reader thread hands a worker).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OwnedRecord {
    /// Its topic.
    pub topic: String,
    /// Its type as the log names it.
    pub type_name: String,
    /// The log's message encoding.
    pub encoding: String,
    /// The wire format of `data`.
    pub wire: Wire,
    /// When it was recorded (ns since the epoch).
    pub log_time_ns: u64,
    /// The serialised message.
    pub data: Vec<u8>,
}

impl OwnedRecord {
    /// The record borrowing from this one.
    pub fn record(&self) -> Record<'_> {
        Record {
            topic: &self.topic,
            type_name: &self.type_name,
            encoding: &self.encoding,
            wire: self.wire,
            log_time_ns: self.log_time_ns,
            data: &self.data,
        }
    }
}

/// Which messages to read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    /// Topics (empty: all).
    pub topics: Vec<String>,
    /// Start of the window, seconds after the log's first message (inclusive).
    pub start_s: Option<f64>,
    /// End of the window, seconds after the log's first message (inclusive).
    pub end_s: Option<f64>,
    /// The log's first message time (ns) the window counts from, when the file read is one
    /// part of a log (a split rosbag2 folder); `None`: the file's own first message.
    pub origin_ns: Option<u64>,
}

impl Selection {
    /// After a read: refuses a selected topic that is not among the log's topics `seen` (the
    /// error lists those, sorted).
    fn check_topics(&self, path: &Path, mut seen: Vec<String>) -> Result<(), LogError> {
        match self.topics.iter().find(|t| !seen.contains(t)) {
            None => Ok(()),
            Some(t) => {
                seen.sort();
                Err(LogError::Topic {
                    path: path.display().to_string(),
                    topic: t.clone(),
                    topics: seen,
                })
            }
        }
    }

    /// The window in log time (ns), given the file's first message time (the
    /// [`origin_ns`](Self::origin_ns) when set).
    pub fn window_ns(&self, first_ns: u64) -> (Option<u64>, Option<u64>) {
        let first_ns = self.origin_ns.unwrap_or(first_ns);
        let at = |s: f64| first_ns.saturating_add((s.max(0.0) * 1e9).round() as u64);
        (self.start_s.map(at), self.end_s.map(at))
    }
}

/// One topic of a log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopicInfo {
    /// The topic.
    pub topic: String,
    /// Its message type.
    #[serde(rename = "type")]
    pub type_name: String,
    /// Its message encoding (`cdr`, `ros1`).
    pub encoding: String,
    /// How many messages.
    pub count: u64,
}

/// What `artuga log info` reports of a log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LogInfo {
    /// The file (a split bag: its folder).
    pub path: String,
    /// Its storage files (several for a split rosbag2 bag, in time order).
    pub files: Vec<String>,
    /// `mcap` or `ros1 bag`.
    pub format: String,
    /// Whether it was read from its index (summary / chunk infos) rather than scanned.
    pub indexed: bool,
    /// The first message's log time (ns since the epoch).
    pub start_ns: u64,
    /// The last message's log time (ns since the epoch).
    pub end_ns: u64,
    /// `end − start` in seconds.
    pub duration_s: f64,
    /// Messages in all.
    pub messages: u64,
    /// Chunks (0 when not known).
    pub chunks: usize,
    /// The chunks' compressions (`zstd`, `lz4`, `bz2`, `none`).
    pub compression: Vec<String>,
    /// The topics, by name, each with its mean rate over the log's duration (Hz).
    pub topics: Vec<TopicRate>,
}

/// A topic with its rate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopicRate {
    /// The topic.
    #[serde(flatten)]
    pub topic: TopicInfo,
    /// Messages per second over the log's duration (0 when it lasts no time).
    pub rate_hz: f64,
}

impl LogInfo {
    #[allow(clippy::too_many_arguments)]
    fn new(
        path: &Path,
        format: &str,
        indexed: bool,
        start_ns: u64,
        end_ns: u64,
        chunks: usize,
        compression: Vec<String>,
        topics: Vec<TopicInfo>,
    ) -> LogInfo {
        let duration_s = end_ns.saturating_sub(start_ns) as f64 * 1e-9;
        let messages = topics.iter().map(|t| t.count).sum();
        LogInfo {
            path: path.display().to_string(),
            files: vec![path.display().to_string()],
            format: format.to_string(),
            indexed,
            start_ns,
            end_ns,
            duration_s,
            messages,
            chunks,
            compression,
            topics: topics
                .into_iter()
                .map(|t| TopicRate {
                    // n messages span n − 1 intervals.
                    rate_hz: if duration_s > 0.0 && t.count > 1 {
                        (t.count - 1) as f64 / duration_s
                    } else {
                        0.0
                    },
                    topic: t,
                })
                .collect(),
        }
    }
}

/// The container of a log, by its first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Container {
    /// MCAP.
    Mcap,
    /// A ROS 1 bag.
    Bag,
    /// A rosbag2 sqlite3 database (.db3).
    Db3,
}

/// Tells the container by the first bytes.
pub fn container(path: &Path) -> Result<Container, LogError> {
    use std::io::Read;
    let mut head = [0u8; 16];
    let mut file = std::fs::File::open(path).map_err(|e| LogError::Open {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let mut n = 0;
    while n < head.len() {
        match file.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) => {
                return Err(LogError::Open {
                    path: path.display().to_string(),
                    reason: e.to_string(),
                });
            }
        }
    }
    if head[..n].starts_with(MCAP_MAGIC) {
        Ok(Container::Mcap)
    } else if head[..n].starts_with(bag::MAGIC) {
        Ok(Container::Bag)
    } else if head[..n].starts_with(db3::MAGIC) {
        Ok(Container::Db3)
    } else {
        Err(LogError::Magic {
            path: path.display().to_string(),
        })
    }
}

/// Whether a path names a log: by its extension (`.mcap`, `.bag`, `.db3`), or a rosbag2
/// folder (a folder with a `metadata.yaml`, or that file).
pub fn is_log_path(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| {
        ["mcap", "bag", "db3"]
            .iter()
            .any(|x| e.eq_ignore_ascii_case(x))
    }) || path.file_name().is_some_and(|n| n == "metadata.yaml")
        || path.join("metadata.yaml").is_file()
}

/// The files of a log: a rosbag2 folder's (or its `metadata.yaml`'s) storage files, else
/// `path`.
pub fn storage(path: &Path) -> Result<Vec<std::path::PathBuf>, LogError> {
    db3::database(path)
}

/// `log info` of one storage file.
fn info_of_file(path: &Path) -> Result<LogInfo, LogError> {
    match container(path)? {
        Container::Mcap => mcap_file::info(path),
        Container::Bag => bag::info(path),
        Container::Db3 => db3::info(path),
    }
}

/// Summarises a log: topics, types, counts, rates, duration. A bag split into several files
/// is summarised as one: its folder, the counts summed, from the first file's start to the
/// last one's end.
pub fn info(path: &Path) -> Result<LogInfo, LogError> {
    let files = storage(path)?;
    if let [one] = files.as_slice() {
        return info_of_file(one);
    }
    let parts = files
        .iter()
        .map(|f| info_of_file(f))
        .collect::<Result<Vec<_>, _>>()?;
    let mut topics: std::collections::BTreeMap<String, TopicInfo> = Default::default();
    let mut compression: Vec<String> = Vec::new();
    for t in parts.iter().flat_map(|p| &p.topics) {
        topics
            .entry(t.topic.topic.clone())
            .or_insert_with(|| TopicInfo {
                count: 0,
                ..t.topic.clone()
            })
            .count += t.topic.count;
    }
    for p in &parts {
        compression.extend(p.compression.iter().cloned());
    }
    compression.sort();
    compression.dedup();
    let with_messages = || parts.iter().filter(|p| p.messages > 0);
    let mut format = parts[0].format.clone();
    if parts.iter().any(|p| p.format != format) {
        format = parts
            .iter()
            .map(|p| p.format.as_str())
            .collect::<Vec<_>>()
            .join(" + ");
    }
    let mut info = LogInfo::new(
        path,
        &format,
        parts.iter().all(|p| p.indexed),
        with_messages().map(|p| p.start_ns).min().unwrap_or(0),
        with_messages().map(|p| p.end_ns).max().unwrap_or(0),
        parts.iter().map(|p| p.chunks).sum(),
        compression,
        topics.into_values().collect(),
    );
    let mut files: Vec<(u64, String)> =
        parts.iter().map(|p| (p.start_ns, p.path.clone())).collect();
    files.sort();
    info.files = files.into_iter().map(|(_, f)| f).collect();
    Ok(info)
}

/// The parts of a log to read, in time order, each with its own selection: one file as it
/// is; a split bag's files by their first message (split files follow one another in time),
/// each with the selected topics it holds (a file with none is skipped) and the window
/// counted from the log's first message. A selected topic in none of them is refused, the
/// error listing the log's topics.
fn parts(
    path: &Path,
    selection: &Selection,
) -> Result<Vec<(std::path::PathBuf, Selection)>, LogError> {
    let files = storage(path)?;
    if files.len() == 1 {
        return Ok(files.into_iter().map(|f| (f, selection.clone())).collect());
    }
    let all = info(path)?;
    let known: Vec<String> = all.topics.iter().map(|t| t.topic.topic.clone()).collect();
    selection.check_topics(path, known)?;
    let mut parts = Vec::new();
    for file in files {
        let part = info_of_file(&file)?;
        let here: Vec<String> = selection
            .topics
            .iter()
            .filter(|t| part.topics.iter().any(|p| &p.topic.topic == *t))
            .cloned()
            .collect();
        if part.messages == 0 || (!selection.topics.is_empty() && here.is_empty()) {
            continue;
        }
        let chosen = Selection {
            topics: here,
            origin_ns: Some(selection.origin_ns.unwrap_or(all.start_ns)),
            ..selection.clone()
        };
        parts.push((part.start_ns, file, chosen));
    }
    parts.sort_by_key(|(start, _, _)| *start);
    Ok(parts.into_iter().map(|(_, f, s)| (f, s)).collect())
}

/// Delivers the selected messages to `f`, in log-time order (an indexed MCAP file) or file
/// order (a split bag: its files one after the other). A selected topic that is not in the
/// log is an error naming the topics there are; damage is an error with its offset, after
/// the messages before it were delivered; an error from `f` stops the reading and is
/// returned.
pub fn read<E: From<LogError>>(
    path: &Path,
    selection: &Selection,
    mut f: impl FnMut(Record<'_>) -> Result<(), E>,
) -> Result<(), E> {
    for (path, selection) in &parts(path, selection)? {
        match container(path)? {
            Container::Mcap => mcap_file::read(path, selection, &mut f),
            Container::Bag => bag::read(path, selection, &mut f),
            Container::Db3 => db3::read(path, selection, &mut f),
        }?;
    }
    Ok(())
}

/// As [`read`], the messages going to `sink`; an indexed MCAP file hands its chunks to the
/// sink to decompress (up to `ahead` before they are needed: see
/// [`mcap_file::read_chunked`]), the other containers are read on this thread.
pub fn read_chunked<E: From<LogError>>(
    path: &Path,
    selection: &Selection,
    ahead: usize,
    sink: &mut dyn mcap_file::ChunkSink<E>,
) -> Result<(), E> {
    for (path, selection) in &parts(path, selection)? {
        match container(path)? {
            Container::Mcap => mcap_file::read_chunked(path, selection, ahead, sink),
            Container::Bag => bag::read(path, selection, &mut |r| sink.message(r)),
            Container::Db3 => db3::read(path, selection, &mut |r| sink.message(r)),
        }?;
    }
    Ok(())
}

/// One message's report in a command's output over a log: where and when, then the report the
/// same data gives as a file (`ImageReport`, `CloudReport`), its keys beside these.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stamped<R> {
    /// The message's topic.
    pub topic: String,
    /// When it was recorded (ns since the epoch).
    pub log_time_ns: u64,
    /// Its header stamp: when the sensor took it (ns since the epoch).
    pub stamp_ns: i64,
    /// Seconds from the first message read to this one's stamp.
    pub time_s: f64,
    /// The report of its data.
    #[serde(flatten)]
    pub report: R,
}

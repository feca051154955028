//! MCAP files (rosbag2's default storage), read with Foxglove's `mcap` crate.
//!
//! A file with a summary section (every closed rosbag2 and Python `mcap` file) is read through
//! its chunk indexes: only the chunks that hold a selected topic inside the time window are
//! read and decompressed (zstd, lz4 or none), and the statistics give `log info` without
//! reading a message. A file without one (an unchunked file, or a recording cut short) is read
//! from the start; where it is damaged, the messages before the damage are delivered and the
//! error gives the byte offset.

use super::wire::Wire;
use super::{LogError, LogInfo, Record, Selection, TopicInfo};
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader, IndexedReaderOptions};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use std::collections::{BTreeMap, HashMap};
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// Largest record (or decompressed chunk) read: 1 GiB (a hostile length is refused, not
/// allocated).
const RECORD_LIMIT: usize = 1 << 30;

fn damaged(path: &Path, offset: u64, e: impl std::fmt::Display) -> LogError {
    LogError::Damaged {
        path: path.display().to_string(),
        offset,
        reason: e.to_string(),
    }
}

fn io(path: &Path, e: std::io::Error) -> LogError {
    LogError::Open {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// The summary section, when the file has one that reads (`None` otherwise).
fn summary(path: &Path, file: &mut std::fs::File) -> Result<Option<mcap::Summary>, LogError> {
    let size = file.metadata().map_err(|e| io(path, e))?.len();
    let mut reader = SummaryReader::new_with_options(
        SummaryReaderOptions::default()
            .with_file_size(size)
            .with_record_length_limit(RECORD_LIMIT),
    );
    while let Some(event) = reader.next_event() {
        match event {
            Ok(SummaryReadEvent::ReadRequest(n)) => {
                let read = file.read(reader.insert(n)).map_err(|e| io(path, e))?;
                reader.notify_read(read);
            }
            Ok(SummaryReadEvent::SeekRequest(to)) => {
                let at = file.seek(to).map_err(|e| io(path, e))?;
                reader.notify_seeked(at);
            }
            // No footer, a summary cut short: the file is read from the start instead.
            Err(_) => return Ok(None),
        }
    }
    Ok(reader
        .finish()
        .filter(|s| !s.chunk_indexes.is_empty() && !s.channels.is_empty()))
}

/// A channel as we need it.
struct Channel {
    topic: String,
    type_name: String,
    encoding: String,
}

fn channel_of(c: &mcap::Channel<'_>) -> Channel {
    Channel {
        topic: c.topic.clone(),
        type_name: c
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default(),
        encoding: c.message_encoding.clone(),
    }
}

fn wire_of(path: &Path, c: &Channel) -> Result<Wire, LogError> {
    match c.encoding.as_str() {
        "cdr" => Ok(Wire::Cdr),
        "ros1" => Ok(Wire::Ros1),
        other => Err(LogError::Encoding {
            path: path.display().to_string(),
            topic: c.topic.clone(),
            encoding: other.to_string(),
        }),
    }
}

/// `log info` of an MCAP file.
pub fn info(path: &Path) -> Result<LogInfo, LogError> {
    let mut file = std::fs::File::open(path).map_err(|e| io(path, e))?;
    if let Some(s) = summary(path, &mut file)?
        && let Some(stats) = &s.stats
    {
        let mut compression: Vec<String> = s
            .chunk_indexes
            .iter()
            .map(|c| {
                if c.compression.is_empty() {
                    "none".to_string()
                } else {
                    c.compression.clone()
                }
            })
            .collect();
        compression.sort();
        compression.dedup();
        let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
        for (id, c) in &s.channels {
            let c = channel_of(c);
            let entry = topics.entry(c.topic.clone()).or_insert_with(|| TopicInfo {
                topic: c.topic.clone(),
                type_name: c.type_name.clone(),
                encoding: c.encoding.clone(),
                count: 0,
            });
            entry.count += stats.channel_message_counts.get(id).copied().unwrap_or(0);
        }
        return Ok(LogInfo::new(
            path,
            "mcap",
            true,
            stats.message_start_time,
            stats.message_end_time,
            s.chunk_indexes.len(),
            compression,
            topics.into_values().collect(),
        ));
    }
    // Without statistics: count by reading every message.
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let (mut start, mut end) = (u64::MAX, 0u64);
    let mut chunks = 0;
    let outcome = linear(path, &Selection::default(), &mut |r: Record<'_>| {
        let t = topics
            .entry(r.topic.to_string())
            .or_insert_with(|| TopicInfo {
                topic: r.topic.to_string(),
                type_name: r.type_name.to_string(),
                encoding: r.encoding.to_string(),
                count: 0,
            });
        t.count += 1;
        start = start.min(r.log_time_ns);
        end = end.max(r.log_time_ns);
        Ok::<(), LogError>(())
    });
    outcome?;
    if let Ok(mut f) = std::fs::File::open(path) {
        chunks = count_chunks(&mut f);
    }
    if start == u64::MAX {
        start = 0;
    }
    Ok(LogInfo::new(
        path,
        "mcap",
        false,
        start,
        end,
        chunks,
        Vec::new(),
        topics.into_values().collect(),
    ))
}

fn count_chunks(file: &mut std::fs::File) -> usize {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_record_length_limit(RECORD_LIMIT),
    );
    let mut n = 0;
    while let Some(Ok(event)) = reader.next_event() {
        match event {
            LinearReadEvent::ReadRequest(k) => {
                let Ok(read) = file.read(reader.insert(k)) else {
                    break;
                };
                reader.notify_read(read);
            }
            LinearReadEvent::Record { opcode, .. } => {
                if opcode == mcap::records::op::CHUNK {
                    n += 1;
                }
            }
        }
    }
    n
}

/// Delivers the selected messages of an MCAP file to `f`, in log-time order for an indexed
/// file and in file order otherwise.
pub fn read<E: From<LogError>>(
    path: &Path,
    selection: &Selection,
    f: &mut dyn FnMut(Record<'_>) -> Result<(), E>,
) -> Result<(), E> {
    let mut file = std::fs::File::open(path).map_err(|e| io(path, e))?;
    let Some(summary) = summary(path, &mut file)? else {
        return linear(path, selection, f);
    };
    let channels: HashMap<u16, Channel> = summary
        .channels
        .iter()
        .map(|(id, c)| (*id, channel_of(c)))
        .collect();
    let mut known: Vec<String> = channels.values().map(|c| c.topic.clone()).collect();
    known.sort();
    known.dedup();
    for t in &selection.topics {
        if !known.contains(t) {
            return Err(LogError::Topic {
                path: path.display().to_string(),
                topic: t.clone(),
                topics: known,
            }
            .into());
        }
    }
    let wires: HashMap<u16, Wire> = channels
        .iter()
        .filter(|(_, c)| selection.topics.is_empty() || selection.topics.contains(&c.topic))
        .map(|(id, c)| Ok((*id, wire_of(path, c)?)))
        .collect::<Result<_, LogError>>()?;
    let first = summary
        .stats
        .as_ref()
        .map(|s| s.message_start_time)
        .or_else(|| {
            summary
                .chunk_indexes
                .iter()
                .map(|c| c.message_start_time)
                .min()
        })
        .unwrap_or(0);
    let mut options = IndexedReaderOptions::new().with_record_length_limit(RECORD_LIMIT);
    if !selection.topics.is_empty() {
        options = options.include_topics(selection.topics.iter().cloned());
    }
    let (lo, hi) = selection.window_ns(first);
    if let Some(lo) = lo {
        options = options.starting_at(lo);
    }
    if let Some(hi) = hi {
        options = options.ending_at(hi);
    }
    let mut reader = IndexedReader::new_with_options(&summary, options)
        .map_err(|e| damaged(path, 0, format!("index: {e}")))?;
    let mut buffer = Vec::new();
    let mut at = 0u64;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| damaged(path, at, e))? {
            IndexedReadEvent::ReadChunkRequest { offset, length } => {
                at = offset;
                file.seek(SeekFrom::Start(offset))
                    .map_err(|e| damaged(path, offset, e))?;
                buffer.resize(length, 0);
                file.read_exact(&mut buffer).map_err(|_| {
                    damaged(
                        path,
                        offset,
                        format!("the chunk index names {length} bytes here, beyond the end of the file (truncated)"),
                    )
                })?;
                reader
                    .insert_chunk_record_data(offset, &buffer)
                    .map_err(|e| damaged(path, offset, e))?;
            }
            IndexedReadEvent::Message { header, data } => {
                let (Some(c), Some(&wire)) = (
                    channels.get(&header.channel_id),
                    wires.get(&header.channel_id),
                ) else {
                    continue;
                };
                f(Record {
                    topic: &c.topic,
                    type_name: &c.type_name,
                    encoding: &c.encoding,
                    wire,
                    log_time_ns: header.log_time,
                    data,
                })?;
            }
        }
    }
    Ok(())
}

/// Reads from the start, record by record: the messages before any damage reach `f`, then
/// the damage is the error (with its offset).
fn linear<E: From<LogError>>(
    path: &Path,
    selection: &Selection,
    f: &mut dyn FnMut(Record<'_>) -> Result<(), E>,
) -> Result<(), E> {
    let mut file = std::fs::File::open(path).map_err(|e| io(path, e))?;
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default().with_record_length_limit(RECORD_LIMIT),
    );
    let mut schemas: HashMap<u16, String> = HashMap::new();
    let mut channels: HashMap<u16, (Channel, Option<Wire>)> = HashMap::new();
    let mut offset = 0u64;
    let mut first: Option<u64> = None;
    let mut seen: Vec<String> = Vec::new();
    let mut delivered_topics: Vec<String> = Vec::new();
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(e) => e,
            Err(mcap::McapError::BadMagic) if offset <= 8 => {
                return Err(LogError::Magic {
                    path: path.display().to_string(),
                }
                .into());
            }
            Err(e) => return Err(damaged(path, offset, e).into()),
        };
        match event {
            LinearReadEvent::ReadRequest(n) => {
                let read = file.read(reader.insert(n)).map_err(|e| io(path, e))?;
                offset += read as u64;
                reader.notify_read(read);
            }
            LinearReadEvent::Record { opcode, data } => {
                let record = match mcap::parse_record(opcode, data) {
                    Ok(r) => r,
                    Err(e) => return Err(damaged(path, offset, e).into()),
                };
                match record {
                    mcap::records::Record::Schema { header, .. } => {
                        schemas.insert(header.id, header.name);
                    }
                    mcap::records::Record::Channel(c) => {
                        let channel = Channel {
                            topic: c.topic.clone(),
                            type_name: schemas.get(&c.schema_id).cloned().unwrap_or_default(),
                            encoding: c.message_encoding.clone(),
                        };
                        if !seen.contains(&channel.topic) {
                            seen.push(channel.topic.clone());
                        }
                        let wanted = selection.topics.is_empty()
                            || selection.topics.contains(&channel.topic);
                        let wire = if wanted {
                            Some(wire_of(path, &channel)?)
                        } else {
                            None
                        };
                        channels.insert(c.id, (channel, wire));
                    }
                    mcap::records::Record::Message { header, data } => {
                        let first = *first.get_or_insert(header.log_time);
                        let Some((c, Some(wire))) = channels.get(&header.channel_id) else {
                            continue;
                        };
                        let (lo, hi) = selection.window_ns(first);
                        if lo.is_some_and(|lo| header.log_time < lo)
                            || hi.is_some_and(|hi| header.log_time > hi)
                        {
                            continue;
                        }
                        if !delivered_topics.contains(&c.topic) {
                            delivered_topics.push(c.topic.clone());
                        }
                        f(Record {
                            topic: &c.topic,
                            type_name: &c.type_name,
                            encoding: &c.encoding,
                            wire: *wire,
                            log_time_ns: header.log_time,
                            data: &data,
                        })?;
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(selection.check_topics(path, seen)?)
}

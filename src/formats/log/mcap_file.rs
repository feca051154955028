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

/// Where a reader's chunks are decompressed: [`read_chunked`] hands each chunk it will need
/// to [`unpack`](ChunkSink::unpack) (its compressed bytes, read from the file), up to a few
/// ahead, then asks for it back decompressed with [`unpacked`](ChunkSink::unpacked), in the
/// same order; the messages, in log-time order, go to [`message`](ChunkSink::message). A sink
/// that unpacks on other threads (the detector threads of `cli::log`) keeps the reading
/// thread to the file's index and offsets; [`read`] unpacks on the calling thread.
pub trait ChunkSink<E> {
    /// A chunk to decompress ([`Packed::unpack`]), in plan order.
    fn unpack(&mut self, packed: Packed) -> Result<(), E>;
    /// The chunk `pos` of the plan, decompressed (every chunk before it was asked for first).
    fn unpacked(&mut self, pos: usize) -> Result<Unpacked, E>;
    /// The next message.
    fn message(&mut self, record: Record<'_>) -> Result<(), E>;
}

/// Which messages of a chunk are wanted: the selected channels, the window (inclusive).
#[derive(Debug)]
struct Filter {
    path: String,
    channels: std::collections::HashSet<u16>,
    lo: Option<u64>,
    hi: Option<u64>,
}

/// One chunk's compressed bytes, to be decompressed anywhere ([`Packed::unpack`]).
#[derive(Debug)]
pub struct Packed {
    /// Its place in the reading's plan.
    pub pos: usize,
    offset: u64,
    compression: String,
    uncompressed_size: usize,
    bytes: Vec<u8>,
    filter: std::sync::Arc<Filter>,
}

/// One wanted message of an unpacked chunk.
#[derive(Debug, Clone, Copy)]
struct Indexed {
    log_time: u64,
    channel: u16,
    /// The message record's offset in the chunk.
    offset: usize,
    /// Its data.
    start: usize,
    end: usize,
}

/// A decompressed chunk and its wanted messages in log-time order.
#[derive(Debug)]
pub struct Unpacked {
    /// Its place in the reading's plan.
    pub pos: usize,
    data: Vec<u8>,
    messages: Vec<Indexed>,
}

impl Packed {
    /// Decompresses the chunk (zstd, lz4 or none) and indexes its wanted messages, sorted by
    /// log time then position (as the `mcap` crate's indexed reader yields them).
    pub fn unpack(self) -> Result<Unpacked, LogError> {
        let bad = |e: String| LogError::Damaged {
            path: self.filter.path.clone(),
            offset: self.offset,
            reason: e,
        };
        let n = self.uncompressed_size;
        let data = match self.compression.as_str() {
            "" => self.bytes,
            "zstd" | "lz4" => {
                let mut out = vec![0u8; n];
                let outcome = if self.compression == "zstd" {
                    zstd::stream::read::Decoder::with_buffer(&self.bytes[..])
                        .and_then(|mut d| d.read_exact(&mut out))
                } else {
                    lz4::Decoder::new(&self.bytes[..]).and_then(|mut d| d.read_exact(&mut out))
                };
                outcome.map_err(|e| {
                    bad(format!(
                        "the {} chunk does not decompress to its {n} bytes: {e}",
                        self.compression
                    ))
                })?;
                out
            }
            other => {
                return Err(bad(format!(
                    "chunk compression '{other}'; allowed: zstd, lz4 or none"
                )));
            }
        };
        if data.len() != n {
            return Err(bad(format!(
                "the chunk holds {} bytes, its index says {n}",
                data.len()
            )));
        }
        let mut messages = Vec::new();
        let mut at = 0usize;
        let mut sorted = true;
        while at < data.len() {
            let truncated = || {
                bad(format!(
                    "a record at byte {at} of the chunk runs past its end"
                ))
            };
            let head = data.get(at..at + 9).ok_or_else(truncated)?;
            let len = u64::from_le_bytes(head[1..9].try_into().expect("8 bytes"));
            let end = usize::try_from(len)
                .ok()
                .and_then(|l| (at + 9).checked_add(l))
                .filter(|&e| e <= data.len())
                .ok_or_else(truncated)?;
            if head[0] == mcap::records::op::MESSAGE {
                // channel id u16, sequence u32, log time u64, publish time u64, then the data.
                let body = &data[at + 9..end];
                if body.len() < 22 {
                    return Err(bad(format!(
                        "a message record at byte {at} of the chunk is {} bytes; allowed: ≥ 22",
                        body.len()
                    )));
                }
                let channel = u16::from_le_bytes([body[0], body[1]]);
                let log_time = u64::from_le_bytes(body[6..14].try_into().expect("8 bytes"));
                let f = &self.filter;
                if f.channels.contains(&channel)
                    && f.lo.is_none_or(|lo| log_time >= lo)
                    && f.hi.is_none_or(|hi| log_time <= hi)
                {
                    if messages
                        .last()
                        .is_some_and(|m: &Indexed| m.log_time > log_time)
                    {
                        sorted = false;
                    }
                    messages.push(Indexed {
                        log_time,
                        channel,
                        offset: at,
                        start: at + 9 + 22,
                        end,
                    });
                }
            }
            at = end;
        }
        if !sorted {
            // Stable: equal times keep their order in the chunk.
            messages.sort_by_key(|m| m.log_time);
        }
        Ok(Unpacked {
            pos: self.pos,
            data,
            messages,
        })
    }
}

/// Unpacks on the calling thread, a chunk at a time.
struct Inline<'f, E> {
    parked: std::collections::VecDeque<Packed>,
    f: &'f mut dyn FnMut(Record<'_>) -> Result<(), E>,
}

impl<E: From<LogError>> ChunkSink<E> for Inline<'_, E> {
    fn unpack(&mut self, packed: Packed) -> Result<(), E> {
        self.parked.push_back(packed);
        Ok(())
    }
    fn unpacked(&mut self, _pos: usize) -> Result<Unpacked, E> {
        let packed = self
            .parked
            .pop_front()
            .expect("a chunk is unpacked after it was packed");
        Ok(packed.unpack()?)
    }
    fn message(&mut self, record: Record<'_>) -> Result<(), E> {
        (self.f)(record)
    }
}

/// Delivers the selected messages of an MCAP file to `f`, in log-time order for an indexed
/// file and in file order otherwise, decompressing on this thread.
pub fn read<E: From<LogError>>(
    path: &Path,
    selection: &Selection,
    f: &mut dyn FnMut(Record<'_>) -> Result<(), E>,
) -> Result<(), E> {
    let mut sink = Inline {
        parked: std::collections::VecDeque::new(),
        f,
    };
    read_chunked(path, selection, 1, &mut sink)
}

/// Delivers the selected messages of an MCAP file to `sink`, in log-time order for an indexed
/// file (only the chunks that hold a selected topic inside the window are read; up to `ahead`
/// of them are handed to the sink before they are needed) and in file order otherwise (then
/// every message goes to [`ChunkSink::message`], the file read on this thread).
///
/// The order is the `mcap` crate's indexed reader's: chunks visited by start time then
/// position, a chunk loaded before any message later than its start, and the loaded messages
/// yielded by log time, then chunk position, then position in the chunk.
pub fn read_chunked<E: From<LogError>>(
    path: &Path,
    selection: &Selection,
    ahead: usize,
    sink: &mut dyn ChunkSink<E>,
) -> Result<(), E> {
    let mut file = std::fs::File::open(path).map_err(|e| io(path, e))?;
    let Some(summary) = summary(path, &mut file)? else {
        return linear(path, selection, &mut |r| sink.message(r));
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
    let (lo, hi) = selection.window_ns(first);
    let filter = std::sync::Arc::new(Filter {
        path: path.display().to_string(),
        channels: wires.keys().copied().collect(),
        lo,
        hi,
    });
    // The chunks to read, in the order they are visited.
    let mut plan: Vec<&mcap::records::ChunkIndex> = summary
        .chunk_indexes
        .iter()
        .filter(|c| {
            lo.is_none_or(|lo| c.message_end_time >= lo)
                && hi.is_none_or(|hi| c.message_start_time <= hi)
                && (c.message_index_offsets.is_empty()
                    || c.message_index_offsets
                        .keys()
                        .any(|id| filter.channels.contains(id)))
        })
        .collect();
    plan.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
    let fetch = |pos: usize, file: &mut std::fs::File| -> Result<Packed, LogError> {
        let c = plan[pos];
        let offset = c
            .compressed_data_offset()
            .map_err(|e| damaged(path, c.chunk_start_offset, format!("index: {e}")))?;
        let too_large = |what: &str, n: u64| {
            damaged(
                path,
                c.chunk_start_offset,
                format!(
                    "the chunk index gives a {what} size of {n} bytes; allowed: ≤ {RECORD_LIMIT}"
                ),
            )
        };
        let length = usize::try_from(c.compressed_size)
            .ok()
            .filter(|&n| n <= RECORD_LIMIT)
            .ok_or_else(|| too_large("compressed", c.compressed_size))?;
        let uncompressed_size = usize::try_from(c.uncompressed_size)
            .ok()
            .filter(|&n| n <= RECORD_LIMIT)
            .ok_or_else(|| too_large("decompressed", c.uncompressed_size))?;
        file.seek(SeekFrom::Start(offset))
            .map_err(|e| damaged(path, offset, e))?;
        let mut bytes = vec![0u8; length];
        file.read_exact(&mut bytes).map_err(|_| {
            damaged(
                path,
                offset,
                format!("the chunk index names {length} bytes here, beyond the end of the file (truncated)"),
            )
        })?;
        Ok(Packed {
            pos,
            offset,
            compression: c.compression.clone(),
            uncompressed_size,
            bytes,
            filter: filter.clone(),
        })
    };
    let ahead = ahead.max(1);
    let (mut fetched, mut loaded) = (0usize, 0usize);
    // The loaded chunks with messages left: (chunk, the next message's index).
    let mut open: Vec<(Unpacked, usize)> = Vec::new();
    loop {
        while fetched < plan.len() && fetched < loaded + ahead {
            sink.unpack(fetch(fetched, &mut file)?)?;
            fetched += 1;
        }
        let head = open
            .iter()
            .enumerate()
            .map(|(k, (u, i))| {
                let m = &u.messages[*i];
                ((m.log_time, plan[u.pos].chunk_start_offset, m.offset), k)
            })
            .min();
        if loaded < plan.len()
            && head.is_none_or(|((t, _, _), _)| plan[loaded].message_start_time < t)
        {
            let u = sink.unpacked(loaded)?;
            loaded += 1;
            if !u.messages.is_empty() {
                open.push((u, 0));
            }
            continue;
        }
        let Some((_, k)) = head else {
            break;
        };
        let (u, i) = &mut open[k];
        let m = u.messages[*i];
        *i += 1;
        if let (Some(c), Some(&wire)) = (channels.get(&m.channel), wires.get(&m.channel)) {
            sink.message(Record {
                topic: &c.topic,
                type_name: &c.type_name,
                encoding: &c.encoding,
                wire,
                log_time_ns: m.log_time,
                data: &u.data[m.start..m.end],
            })?;
        }
        if *i == u.messages.len() {
            open.swap_remove(k);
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

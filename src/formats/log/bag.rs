//! ROS 1 bags (format 2.0), read from the documented record layout
//! (<http://wiki.ros.org/Bags/Format/2.0>).
//!
//! A bag is `#ROSBAG V2.0\n` then records, each `header_len: u32`, a header of fields
//! (`field_len: u32`, `name=value`), `data_len: u32` and the data. The record's `op` field
//! says what it is: the bag header (0x03: `index_pos`, `conn_count`, `chunk_count`), chunks
//! (0x05: `compression` none, bz2 or lz4 frames, `size` uncompressed) holding connections
//! (0x07: `conn`, `topic`; data: `type`, `md5sum`, `message_definition`, …) and messages
//! (0x02: `conn`, `time`), and after `index_pos` the connections again and one chunk info
//! per chunk (0x06: `chunk_pos`, `start_time`, `end_time`, then per connection its count).
//!
//! A closed bag is read through that index: `log info` from the chunk infos alone, and only
//! the chunks that hold a selected topic in the time window are read and decompressed. A bag
//! whose index is missing (`index_pos` 0: the recorder was killed) or damaged is read from the
//! start; damage ends the reading with its byte offset, after the messages before it.

use super::wire::Wire;
use super::{LogError, LogInfo, Record, Selection, TopicInfo};
use std::collections::BTreeMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// The first bytes of every ROS 1 bag.
pub const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// Largest header or data field (and decompressed chunk) read: 1 GiB.
const LIMIT: u64 = 1 << 30;

const OP_MESSAGE: u8 = 0x02;
const OP_BAG_HEADER: u8 = 0x03;
const OP_CHUNK: u8 = 0x05;
const OP_CHUNK_INFO: u8 = 0x06;
const OP_CONNECTION: u8 = 0x07;

/// A record's header fields.
struct Fields(Vec<(String, Vec<u8>)>);

impl Fields {
    fn parse(bytes: &[u8]) -> Result<Fields, String> {
        let mut out = Vec::new();
        let mut at = 0;
        while at < bytes.len() {
            let len = le_u32(bytes, at).ok_or("a header field's length is cut short")? as usize;
            let field = bytes
                .get(at + 4..at + 4 + len)
                .ok_or("a header field runs past its header")?;
            let eq = field
                .iter()
                .position(|&b| b == b'=')
                .ok_or("a header field without '='")?;
            out.push((
                String::from_utf8_lossy(&field[..eq]).into_owned(),
                field[eq + 1..].to_vec(),
            ));
            at += 4 + len;
        }
        Ok(Fields(out))
    }

    fn get(&self, name: &str) -> Option<&[u8]> {
        self.0
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    fn need(&self, name: &str, size: usize) -> Result<&[u8], String> {
        match self.get(name) {
            Some(v) if v.len() == size => Ok(v),
            Some(v) => Err(format!(
                "field '{name}' has {} bytes; allowed: {size}",
                v.len()
            )),
            None => Err(format!("the record has no '{name}' field")),
        }
    }

    fn op(&self) -> Result<u8, String> {
        Ok(self.need("op", 1)?[0])
    }

    fn u32(&self, name: &str) -> Result<u32, String> {
        Ok(le_u32(self.need(name, 4)?, 0).unwrap_or(0))
    }

    fn u64(&self, name: &str) -> Result<u64, String> {
        let b = self.need(name, 8)?;
        Ok(u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
    }

    /// A ROS 1 `time` (sec, nsec) as nanoseconds.
    fn time(&self, name: &str) -> Result<u64, String> {
        let b = self.need(name, 8)?;
        let sec = u64::from(le_u32(b, 0).unwrap_or(0));
        let nsec = u64::from(le_u32(b, 4).unwrap_or(0));
        Ok(sec * 1_000_000_000 + nsec)
    }

    fn text(&self, name: &str) -> Result<String, String> {
        let v = self
            .get(name)
            .ok_or_else(|| format!("the record has no '{name}' field"))?;
        String::from_utf8(v.to_vec()).map_err(|_| format!("field '{name}' is not UTF-8"))
    }
}

fn le_u32(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// One record: its header fields and data.
struct RawRecord {
    fields: Fields,
    data: Vec<u8>,
}

/// Reads the record at the reader's position (`Ok(None)` at a clean end).
fn next_record(r: &mut impl Read, left: &mut u64) -> Result<Option<RawRecord>, String> {
    let mut len = [0u8; 4];
    match r.read(&mut len[..1]) {
        Ok(0) => return Ok(None),
        Ok(_) => {}
        Err(e) => return Err(e.to_string()),
    }
    r.read_exact(&mut len[1..])
        .map_err(|_| "the file ends inside a record's header length (truncated)")?;
    *left = left.saturating_sub(4);
    let mut take = |n: u64, what: &str| -> Result<Vec<u8>, String> {
        if n > LIMIT || n > *left {
            return Err(format!(
                "a record's {what} of {n} bytes runs past the end of the file ({} left; truncated)",
                *left
            ));
        }
        let mut buf = vec![0u8; n as usize];
        r.read_exact(&mut buf)
            .map_err(|_| format!("the file ends inside a record's {what} (truncated)"))?;
        *left -= n;
        Ok(buf)
    };
    let header = take(u64::from(u32::from_le_bytes(len)), "header")?;
    let data_len = take(4, "data length")?;
    let data = take(
        u64::from(u32::from_le_bytes([
            data_len[0],
            data_len[1],
            data_len[2],
            data_len[3],
        ])),
        "data",
    )?;
    Ok(Some(RawRecord {
        fields: Fields::parse(&header)?,
        data,
    }))
}

/// The records inside a chunk's decompressed data.
fn chunk_records(bytes: &[u8]) -> Result<Vec<RawRecord>, String> {
    let mut cursor = std::io::Cursor::new(bytes);
    let mut left = bytes.len() as u64;
    let mut out = Vec::new();
    while let Some(r) = next_record(&mut cursor, &mut left)? {
        out.push(r);
    }
    Ok(out)
}

fn decompress(chunk: &RawRecord) -> Result<Vec<u8>, String> {
    let compression = chunk.fields.text("compression")?;
    let size = u64::from(chunk.fields.u32("size")?);
    if size > LIMIT {
        return Err(format!(
            "a chunk of {size} bytes uncompressed; allowed: at most {LIMIT}"
        ));
    }
    let mut out = Vec::new();
    let read = match compression.as_str() {
        "none" => return Ok(chunk.data.clone()),
        "bz2" => bzip2::read::BzDecoder::new(chunk.data.as_slice())
            .take(size + 1)
            .read_to_end(&mut out),
        "lz4" => lz4::Decoder::new(chunk.data.as_slice())
            .and_then(|d| d.take(size + 1).read_to_end(&mut out)),
        other => {
            return Err(format!(
                "chunk compression '{other}'; allowed: none, bz2, lz4"
            ));
        }
    };
    read.map_err(|e| format!("{compression} chunk: {e}"))?;
    if out.len() as u64 != size {
        return Err(format!(
            "{compression} chunk decompresses to {} bytes, its header says {size}",
            out.len()
        ));
    }
    Ok(out)
}

/// A connection: one topic with its type.
#[derive(Clone)]
struct Connection {
    topic: String,
    type_name: String,
}

fn connection(r: &RawRecord) -> Result<(u32, Connection), String> {
    let conn = r.fields.u32("conn")?;
    let topic = r.fields.text("topic")?;
    let data = Fields::parse(&r.data)?;
    Ok((
        conn,
        Connection {
            topic,
            type_name: data.text("type").unwrap_or_default(),
        },
    ))
}

/// The bag's index: its connections and chunk infos (`None` when it has none to trust).
struct Index {
    connections: BTreeMap<u32, Connection>,
    /// Per chunk: its position, start and end time, and per connection the message count.
    chunks: Vec<(u64, u64, u64, BTreeMap<u32, u32>)>,
}

fn open(path: &Path) -> Result<(std::fs::File, u64), LogError> {
    let file = std::fs::File::open(path).map_err(|e| LogError::Open {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let size = file
        .metadata()
        .map_err(|e| LogError::Open {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?
        .len();
    Ok((file, size))
}

fn damaged(path: &Path, offset: u64, reason: impl Into<String>) -> LogError {
    LogError::Damaged {
        path: path.display().to_string(),
        offset,
        reason: reason.into(),
    }
}

/// Reads the bag header and, when `index_pos` points inside the file, the index after it.
fn index(path: &Path, file: &mut std::fs::File, size: u64) -> Result<Option<Index>, LogError> {
    file.seek(SeekFrom::Start(MAGIC.len() as u64))
        .map_err(|e| damaged(path, 0, e.to_string()))?;
    let mut left = size.saturating_sub(MAGIC.len() as u64);
    let header = next_record(file, &mut left)
        .map_err(|e| damaged(path, MAGIC.len() as u64, e))?
        .ok_or_else(|| damaged(path, MAGIC.len() as u64, "no bag header record"))?;
    let index_pos = (|| -> Result<u64, String> {
        if header.fields.op()? != OP_BAG_HEADER {
            return Err("the first record is not the bag header (op 0x03)".into());
        }
        header.fields.u64("index_pos")
    })()
    .map_err(|e| damaged(path, MAGIC.len() as u64, e))?;
    if index_pos == 0 || index_pos >= size {
        return Ok(None);
    }
    if file.seek(SeekFrom::Start(index_pos)).is_err() {
        return Ok(None);
    }
    let mut left = size - index_pos;
    let mut out = Index {
        connections: BTreeMap::new(),
        chunks: Vec::new(),
    };
    let parsed = (|| -> Result<(), String> {
        while let Some(r) = next_record(file, &mut left)? {
            match r.fields.op()? {
                OP_CONNECTION => {
                    let (id, c) = connection(&r)?;
                    out.connections.insert(id, c);
                }
                OP_CHUNK_INFO => {
                    let pos = r.fields.u64("chunk_pos")?;
                    let start = r.fields.time("start_time")?;
                    let end = r.fields.time("end_time")?;
                    let mut counts = BTreeMap::new();
                    for entry in r.data.chunks_exact(8) {
                        counts.insert(le_u32(entry, 0).unwrap_or(0), le_u32(entry, 4).unwrap_or(0));
                    }
                    out.chunks.push((pos, start, end, counts));
                }
                _ => {}
            }
        }
        Ok(())
    })();
    // A damaged index: read the bag from the start instead.
    if parsed.is_err() || out.chunks.is_empty() && out.connections.is_empty() {
        return Ok(None);
    }
    Ok(Some(out))
}

/// `log info` of a bag.
pub fn info(path: &Path) -> Result<LogInfo, LogError> {
    let (mut file, size) = open(path)?;
    if let Some(index) = index(path, &mut file, size)? {
        let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
        for c in index.connections.values() {
            topics.entry(c.topic.clone()).or_insert_with(|| TopicInfo {
                topic: c.topic.clone(),
                type_name: c.type_name.clone(),
                encoding: "ros1".into(),
                count: 0,
            });
        }
        for (_, _, _, counts) in &index.chunks {
            for (conn, n) in counts {
                if let Some(c) = index.connections.get(conn)
                    && let Some(t) = topics.get_mut(&c.topic)
                {
                    t.count += u64::from(*n);
                }
            }
        }
        let start = index.chunks.iter().map(|c| c.1).min().unwrap_or(0);
        let end = index.chunks.iter().map(|c| c.2).max().unwrap_or(0);
        let compression = chunk_compressions(path, &mut file, &index);
        return Ok(LogInfo::new(
            path,
            "ros1 bag",
            true,
            start,
            end,
            index.chunks.len(),
            compression,
            topics.into_values().collect(),
        ));
    }
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let (mut start, mut end) = (u64::MAX, 0u64);
    read(path, &Selection::default(), &mut |r: Record<'_>| {
        let t = topics
            .entry(r.topic.to_string())
            .or_insert_with(|| TopicInfo {
                topic: r.topic.to_string(),
                type_name: r.type_name.to_string(),
                encoding: "ros1".into(),
                count: 0,
            });
        t.count += 1;
        start = start.min(r.log_time_ns);
        end = end.max(r.log_time_ns);
        Ok::<(), LogError>(())
    })?;
    Ok(LogInfo::new(
        path,
        "ros1 bag",
        false,
        if start == u64::MAX { 0 } else { start },
        end,
        0,
        Vec::new(),
        topics.into_values().collect(),
    ))
}

/// The compressions of the chunks (their headers only are read).
fn chunk_compressions(path: &Path, file: &mut std::fs::File, index: &Index) -> Vec<String> {
    let _ = path;
    let mut out: Vec<String> = Vec::new();
    for (pos, ..) in &index.chunks {
        if file.seek(SeekFrom::Start(*pos)).is_err() {
            continue;
        }
        let mut len = [0u8; 4];
        if file.read_exact(&mut len).is_err() {
            continue;
        }
        let n = u32::from_le_bytes(len) as usize;
        if n > 4096 {
            continue;
        }
        let mut header = vec![0u8; n];
        if file.read_exact(&mut header).is_err() {
            continue;
        }
        if let Ok(f) = Fields::parse(&header)
            && let Ok(c) = f.text("compression")
            && !out.contains(&c)
        {
            out.push(c);
        }
    }
    out.sort();
    out
}

/// Delivers the selected messages of a bag to `f`: chunk by chunk in the index's order (a
/// recorder's chunks are in time order), messages in each chunk in file order.
pub fn read<E: From<LogError>>(
    path: &Path,
    selection: &Selection,
    f: &mut dyn FnMut(Record<'_>) -> Result<(), E>,
) -> Result<(), E> {
    let (mut file, size) = open(path)?;
    let index = index(path, &mut file, size)?;
    let mut connections: BTreeMap<u32, Connection> = BTreeMap::new();
    let wanted =
        |topic: &str| selection.topics.is_empty() || selection.topics.iter().any(|t| t == topic);
    let mut deliver = |connections: &BTreeMap<u32, Connection>,
                       first: u64,
                       records: Vec<RawRecord>,
                       offset: u64|
     -> Result<(), E> {
        let (lo, hi) = selection.window_ns(first);
        for r in records {
            let fields = &r.fields;
            let op = fields.op().map_err(|e| damaged(path, offset, e))?;
            if op != OP_MESSAGE {
                continue;
            }
            let conn = fields.u32("conn").map_err(|e| damaged(path, offset, e))?;
            let time = fields.time("time").map_err(|e| damaged(path, offset, e))?;
            let Some(c) = connections.get(&conn) else {
                continue;
            };
            if !wanted(&c.topic) || lo.is_some_and(|lo| time < lo) || hi.is_some_and(|hi| time > hi)
            {
                continue;
            }
            f(Record {
                topic: &c.topic,
                type_name: &c.type_name,
                encoding: "ros1",
                wire: Wire::Ros1,
                log_time_ns: time,
                data: &r.data,
            })?;
        }
        Ok(())
    };
    if let Some(index) = index {
        let mut known: Vec<String> = index
            .connections
            .values()
            .map(|c| c.topic.clone())
            .collect();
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
        let first = index.chunks.iter().map(|c| c.1).min().unwrap_or(0);
        let (lo, hi) = selection.window_ns(first);
        let ids: Vec<u32> = index
            .connections
            .iter()
            .filter(|(_, c)| wanted(&c.topic))
            .map(|(id, _)| *id)
            .collect();
        for (pos, start, end, counts) in &index.chunks {
            if lo.is_some_and(|lo| *end < lo) || hi.is_some_and(|hi| *start > hi) {
                continue;
            }
            if !counts.keys().any(|k| ids.contains(k)) {
                continue;
            }
            file.seek(SeekFrom::Start(*pos))
                .map_err(|e| damaged(path, *pos, e.to_string()))?;
            let mut left = size.saturating_sub(*pos);
            let chunk = next_record(&mut file, &mut left)
                .map_err(|e| damaged(path, *pos, e))?
                .ok_or_else(|| damaged(path, *pos, "the index names a chunk past the end"))?;
            if chunk.fields.op().ok() != Some(OP_CHUNK) {
                return Err(
                    damaged(path, *pos, "the index names a record that is not a chunk").into(),
                );
            }
            let records = decompress(&chunk)
                .and_then(|b| chunk_records(&b))
                .map_err(|e| damaged(path, *pos, e))?;
            deliver(&index.connections, first, records, *pos)?;
        }
        return Ok(());
    }
    // No index: every record from the start.
    file.seek(SeekFrom::Start(MAGIC.len() as u64))
        .map_err(|e| damaged(path, 0, e.to_string()))?;
    let mut file = std::io::BufReader::new(file);
    let mut left = size.saturating_sub(MAGIC.len() as u64);
    let mut first = None;
    let mut seen: Vec<String> = Vec::new();
    loop {
        let offset = size - left;
        let record = match next_record(&mut file, &mut left) {
            Ok(Some(r)) => r,
            Ok(None) => break,
            Err(e) => return Err(damaged(path, offset, e).into()),
        };
        let op = record.fields.op().map_err(|e| damaged(path, offset, e))?;
        let inner = match op {
            OP_CHUNK => decompress(&record)
                .and_then(|b| chunk_records(&b))
                .map_err(|e| damaged(path, offset, e))?,
            OP_MESSAGE | OP_CONNECTION => vec![record],
            _ => continue,
        };
        let mut messages = Vec::new();
        for r in inner {
            match r.fields.op().map_err(|e| damaged(path, offset, e))? {
                OP_CONNECTION => {
                    let (id, c) = connection(&r).map_err(|e| damaged(path, offset, e))?;
                    if !seen.contains(&c.topic) {
                        seen.push(c.topic.clone());
                    }
                    connections.insert(id, c);
                }
                OP_MESSAGE => {
                    if first.is_none() {
                        first = r.fields.time("time").ok();
                    }
                    messages.push(r);
                }
                _ => {}
            }
        }
        deliver(&connections, first.unwrap_or(0), messages, offset)?;
    }
    Ok(selection.check_topics(path, seen)?)
}

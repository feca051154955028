//! rosbag2's sqlite3 storage: a bag folder (its `metadata.yaml` beside one `.db3` file) or the
//! `.db3` file itself, as `ros2 bag record` wrote it before Iron and as Python `rosbags`
//! writes it by default. Read with `rusqlite` (SQLite compiled in), the database opened
//! read-only.
//!
//! The database holds a `topics` table (`id`, `name`, `type`, `serialization_format`, …) and
//! a `messages` table (`id`, `topic_id`, `timestamp` in ns since the epoch, `data` the
//! serialised message, CDR for ROS 2); its index on `timestamp` serves a time window, so a
//! window is read without scanning the rest.

use super::wire::Wire;
use super::{LogError, LogInfo, Record, Selection, TopicInfo};
use rusqlite::{Connection, OpenFlags};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The first bytes of an SQLite 3 database.
pub const MAGIC: &[u8] = b"SQLite format 3\0";

fn open_error(path: &Path, reason: impl std::fmt::Display) -> LogError {
    LogError::Open {
        path: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// A database that does not read as a rosbag2 one: what SQLite said.
fn damaged(path: &Path, e: rusqlite::Error) -> LogError {
    open_error(
        path,
        format!(
            "not a readable rosbag2 sqlite3 database ({e}); allowed: a .db3 file with the tables topics and messages"
        ),
    )
}

/// The storage files of a bag folder (those its `metadata.yaml` lists under
/// `relative_file_paths`, as `ros2 bag record --max-bag-size` splits a bag; else the `.db3`
/// and `.mcap` files in it, by name), or `path` itself when it is a file.
pub fn database(path: &Path) -> Result<Vec<PathBuf>, LogError> {
    let folder = if path.is_dir() {
        path.to_path_buf()
    } else if path.file_name().is_some_and(|n| n == "metadata.yaml") {
        path.parent().unwrap_or(Path::new(".")).to_path_buf()
    } else {
        return Ok(vec![path.to_path_buf()]);
    };
    let listed: Vec<PathBuf> = match std::fs::read_to_string(folder.join("metadata.yaml")) {
        // The storage files as `relative_file_paths:` lists them ("- name.db3" lines).
        Ok(yaml) => yaml
            .lines()
            .skip_while(|l| l.trim() != "relative_file_paths:")
            .skip(1)
            .map_while(|l| l.trim().strip_prefix("- "))
            .map(|f| folder.join(f.trim().trim_matches(['"', '\''])))
            .collect(),
        Err(_) => Vec::new(),
    };
    let files: Vec<PathBuf> = if listed.is_empty() {
        let mut found: Vec<PathBuf> = std::fs::read_dir(&folder)
            .map_err(|e| open_error(&folder, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().is_some_and(|e| {
                    e.eq_ignore_ascii_case("db3") || e.eq_ignore_ascii_case("mcap")
                })
            })
            .collect();
        found.sort();
        found
    } else {
        listed
    };
    if files.is_empty() {
        return Err(open_error(
            &folder,
            "a bag folder without a storage file; allowed: a folder with metadata.yaml and its .db3 or .mcap files",
        ));
    }
    Ok(files)
}

/// A topic of the database.
struct Topic {
    name: String,
    type_name: String,
    encoding: String,
}

fn connect(path: &Path) -> Result<Connection, LogError> {
    Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(|e| damaged(path, e))
}

fn topics(path: &Path, db: &Connection) -> Result<BTreeMap<i64, Topic>, LogError> {
    let mut query = db
        .prepare("SELECT id, name, type, serialization_format FROM topics")
        .map_err(|e| damaged(path, e))?;
    let rows = query
        .query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                Topic {
                    name: r.get(1)?,
                    type_name: r.get(2)?,
                    encoding: r.get(3)?,
                },
            ))
        })
        .map_err(|e| damaged(path, e))?;
    rows.collect::<Result<_, _>>().map_err(|e| damaged(path, e))
}

/// `log info` of a rosbag2 sqlite3 database.
pub fn info(path: &Path) -> Result<LogInfo, LogError> {
    let db = connect(path)?;
    let topics = topics(path, &db)?;
    let mut query = db
        .prepare("SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages GROUP BY topic_id")
        .map_err(|e| damaged(path, e))?;
    let counts: Vec<(i64, i64, i64, i64)> = query
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))
        .and_then(|rows| rows.collect())
        .map_err(|e| damaged(path, e))?;
    let mut by_name: BTreeMap<String, TopicInfo> = BTreeMap::new();
    for t in topics.values() {
        by_name.entry(t.name.clone()).or_insert_with(|| TopicInfo {
            topic: t.name.clone(),
            type_name: t.type_name.clone(),
            encoding: t.encoding.clone(),
            count: 0,
        });
    }
    let (mut start, mut end) = (u64::MAX, 0u64);
    for (id, n, first, last) in counts {
        if let Some(t) = topics.get(&id)
            && let Some(entry) = by_name.get_mut(&t.name)
        {
            entry.count += n.max(0) as u64;
            start = start.min(first.max(0) as u64);
            end = end.max(last.max(0) as u64);
        }
    }
    if start == u64::MAX {
        start = 0;
    }
    Ok(LogInfo::new(
        path,
        "rosbag2 sqlite3",
        true,
        start,
        end,
        0,
        Vec::new(),
        by_name.into_values().collect(),
    ))
}

/// Delivers the selected messages of a rosbag2 sqlite3 database to `f`, in timestamp order.
pub fn read<E: From<LogError>>(
    path: &Path,
    selection: &Selection,
    f: &mut dyn FnMut(Record<'_>) -> Result<(), E>,
) -> Result<(), E> {
    let db = connect(path)?;
    let topics = topics(path, &db)?;
    selection.check_topics(path, topics.values().map(|t| t.name.clone()).collect())?;
    let chosen: BTreeMap<i64, (&Topic, Wire)> = topics
        .iter()
        .filter(|(_, t)| selection.topics.is_empty() || selection.topics.contains(&t.name))
        .map(|(id, t)| {
            let wire = match t.encoding.as_str() {
                "cdr" => Ok(Wire::Cdr),
                "ros1" => Ok(Wire::Ros1),
                other => Err(LogError::Encoding {
                    path: path.display().to_string(),
                    topic: t.name.clone(),
                    encoding: other.to_string(),
                }),
            }?;
            Ok((*id, (t, wire)))
        })
        .collect::<Result<_, LogError>>()?;
    let first: Option<i64> = db
        .query_row("SELECT MIN(timestamp) FROM messages", [], |r| r.get(0))
        .map_err(|e| damaged(path, e))?;
    let Some(first) = first else {
        return Ok(());
    };
    let (from, to) = selection.window_ns(first.max(0) as u64);
    let ids: Vec<String> = chosen.keys().map(i64::to_string).collect();
    let sql = format!(
        "SELECT topic_id, timestamp, data FROM messages WHERE topic_id IN ({}) AND timestamp >= ?1 AND timestamp <= ?2 ORDER BY timestamp, id",
        ids.join(",")
    );
    let mut query = db.prepare(&sql).map_err(|e| damaged(path, e))?;
    let clamp = |v: Option<u64>, none: i64| v.map_or(none, |v| v.min(i64::MAX as u64) as i64);
    let mut rows = query
        .query([clamp(from, i64::MIN), clamp(to, i64::MAX)])
        .map_err(|e| damaged(path, e))?;
    while let Some(row) = rows.next().map_err(|e| damaged(path, e))? {
        let id: i64 = row.get(0).map_err(|e| damaged(path, e))?;
        let stamp: i64 = row.get(1).map_err(|e| damaged(path, e))?;
        let data = row.get_ref(2).map_err(|e| damaged(path, e))?;
        let data = data.as_blob().map_err(|e| {
            open_error(
                path,
                format!("messages.data of message at {stamp} ns: {e}; allowed: a blob"),
            )
        })?;
        let Some((topic, wire)) = chosen.get(&id) else {
            continue;
        };
        f(Record {
            topic: &topic.name,
            type_name: &topic.type_name,
            encoding: &topic.encoding,
            wire: *wire,
            log_time_ns: stamp.max(0) as u64,
            data,
        })?;
    }
    Ok(())
}

//! Output files and their atomic writing.
//!
//! Everything a command produces is first built in memory as [`OutputFile`]s; only then is it
//! written, each file to a temporary name beside its target and renamed into place once all
//! temporaries are written, so an interrupted or failed run never leaves a half-written file.

pub mod artifact;
pub mod drawing;
pub mod export;
pub mod print;
pub mod solid;

use std::path::{Path, PathBuf};
use thiserror::Error;

/// File format of an output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Scalable Vector Graphics.
    Svg,
    /// Portable Document Format.
    Pdf,
    /// Portable Network Graphics.
    Png,
    /// JSON.
    Json,
    /// Plain text.
    Txt,
    /// Drawing Exchange Format (AutoCAD R2000).
    Dxf,
    /// Binary stereolithography mesh.
    Stl,
    /// YAML (OpenCV FileStorage layout where stated).
    Yaml,
}

/// What a file is for (the manifest's `role`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FileRole {
    /// Artwork to print.
    Print,
    /// Cut paths for a laser, waterjet or plotter.
    Cut,
    /// Labels and engraving.
    Label,
    /// 3D models.
    Model,
    /// Tables of numbers (poses, object points).
    Table,
    /// Reports (bill of materials, design-rule check, manifest).
    Report,
}

/// One file to write, path relative to the output folder.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFile {
    /// Path relative to the output folder (`/`-separated).
    pub path: String,
    /// Contents.
    pub bytes: Vec<u8>,
    /// Format.
    pub format: Format,
    /// Role.
    pub role: FileRole,
    /// Material the file is for, where there is one.
    pub material: Option<String>,
    /// Units of the file's coordinates (`mm`, `px`, …), where it has any.
    pub units: Option<String>,
}

/// Why files could not be written.
#[derive(Debug, Error)]
pub enum OutputError {
    /// A design asked for a file outside its output folder.
    #[error(
        "out: {path} would lie outside the output folder; file names are made of the design's names, never of paths"
    )]
    Outside {
        /// The path asked for.
        path: String,
    },
    /// The folder already holds files and `--force` was not given.
    #[error(
        "out: {dir} already holds files and no manifest.json of an earlier artuga run (make, experiment); choose an empty or new folder, or pass --force to overwrite"
    )]
    NotEmpty {
        /// The folder.
        dir: String,
    },
    /// The folder holds an earlier run's files of another design.
    #[error(
        "out: {dir} holds the files of an earlier artuga run of {was} (its manifest.json), not of {now}; choose another folder, or pass --force to write into it anyway"
    )]
    OtherDesign {
        /// The folder.
        dir: String,
        /// The design kinds of the earlier manifest.
        was: String,
        /// The design kinds of this one.
        now: String,
    },
    /// A file to write exists and the earlier run's manifest does not list it.
    #[error(
        "out: {path} exists and artuga did not write it (it is not in {dir}/manifest.json); move it away, choose another folder, or pass --force to overwrite it"
    )]
    Foreign {
        /// The folder.
        dir: String,
        /// The file.
        path: String,
    },
    /// The target exists and is not a folder.
    #[error("{flag}: {dir} exists and is not a folder")]
    NotAFolder {
        /// The flag that named it (`out`, `draw`).
        flag: &'static str,
        /// The path.
        dir: String,
    },
    /// The target is a symbolic link to nothing.
    #[error(
        "{flag}: {dir} is a symbolic link to {target}, which does not exist; create it or choose another folder"
    )]
    Dangling {
        /// The flag that named it (`out`, `draw`).
        flag: &'static str,
        /// The link.
        dir: String,
        /// Where it points.
        target: String,
    },
    /// An I/O error.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// `tempfile`'s error without the temporary's path it adds (" at path …"): the caller names the
/// target instead.
fn without_path(e: std::io::Error) -> std::io::Error {
    let inner = e
        .get_ref()
        .and_then(|inner| inner.source())
        .and_then(|source| source.downcast_ref::<std::io::Error>());
    match inner {
        Some(inner) => match inner.raw_os_error() {
            Some(code) => std::io::Error::from_raw_os_error(code),
            None => std::io::Error::new(inner.kind(), inner.to_string()),
        },
        None => e,
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Whether `dir` holds anything but a `.gitkeep`.
fn holds_files(dir: &Path) -> Result<bool, OutputError> {
    match std::fs::read_dir(dir) {
        Ok(entries) => {
            for entry in entries {
                let entry = entry.map_err(io(dir))?;
                if entry.file_name() != ".gitkeep" {
                    return Ok(true);
                }
            }
            Ok(false)
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(io(dir)(e)),
    }
}

/// Checks that `dir`, the folder the flag `flag` names, is a folder or can be made one:
/// nothing there, a folder, or a link to a folder; a file, or a link that leads nowhere, is
/// refused.
pub fn check_folder(flag: &'static str, dir: &Path) -> Result<(), OutputError> {
    let Ok(meta) = std::fs::symlink_metadata(dir) else {
        return Ok(());
    };
    if dir.is_dir() {
        Ok(())
    } else if meta.file_type().is_symlink() && !dir.exists() {
        Err(OutputError::Dangling {
            flag,
            dir: dir.display().to_string(),
            target: std::fs::read_link(dir)
                .map(|t| t.display().to_string())
                .unwrap_or_default(),
        })
    } else {
        Err(OutputError::NotAFolder {
            flag,
            dir: dir.display().to_string(),
        })
    }
}

/// Checks that `dir` may receive output (new, empty but for `.gitkeep`, or `force`).
pub fn check_target(dir: &Path, force: bool) -> Result<(), OutputError> {
    check_folder("out", dir)?;
    if !force && holds_files(dir)? {
        return Err(OutputError::NotEmpty {
            dir: dir.display().to_string(),
        });
    }
    Ok(())
}

/// Writes one file atomically (temporary file beside it, then rename), holding its folder's
/// lock so that a `make` into the same folder neither mixes with it nor takes its temporary
/// for a killed run's.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let made = missing_folders([path.to_path_buf()]);
    let result = (|| {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
        let _lock = lock(parent)?;
        let temp = temporary(path, bytes)?;
        temp.persist(path).map_err(|e| io(path)(e.error))?;
        Ok(())
    })();
    if result.is_err() {
        remove_made(&made);
    }
    result
}

/// [`write_atomic`] for a file too large to hold in memory: `write` streams it into a
/// temporary beside `path`, which is renamed into place only when `write` succeeds (on an
/// error it is removed, and the folders made for it too: nothing half-written remains).
pub fn write_atomic_with<T, E: From<OutputError>>(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> Result<T, E>,
) -> Result<T, E> {
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let made = missing_folders([path.to_path_buf()]);
    let result = (|| {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
        let _lock = lock(parent)?;
        let mut temp = empty_temporary(path)?;
        let value = write(temp.as_file_mut())?;
        temp.persist(path).map_err(|e| io(path)(e.error))?;
        Ok(value)
    })();
    if result.is_err() {
        remove_made(&made);
    }
    result
}

/// The end of every temporary's name (`.NAME.RANDOM.artuga-partial`): what a run that was
/// killed leaves behind, removed by the next run into the same folder.
pub const TEMPORARY_SUFFIX: &str = ".artuga-partial";

/// `bytes` in a new temporary file beside `path` (its folder created): a random name created
/// exclusively, so nothing planted at a predictable name is followed, removed when dropped.
fn temporary(path: &Path, bytes: &[u8]) -> Result<tempfile::NamedTempFile, OutputError> {
    use std::io::Write;
    let mut temp = empty_temporary(path)?;
    // Through the plain file, so that an error names the target (`out/a.stl: No space left on
    // device`), not the temporary's random name.
    temp.as_file_mut().write_all(bytes).map_err(io(path))?;
    Ok(temp)
}

/// A new empty temporary file beside `path`, as [`temporary`] makes it.
fn empty_temporary(path: &Path) -> Result<tempfile::NamedTempFile, OutputError> {
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(io(parent))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(TEMPORARY_SUFFIX);
    // The mode a plain `File::create` gives (0666 less the umask), not tempfile's private
    // 0600: the outputs are for the user's other programs and colleagues to read.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    builder
        .tempfile_in(parent)
        .map_err(|e| io(path)(without_path(e)))
}

/// `text` as a file-name part: ASCII letters, digits, `_`, `-` and `.` kept, anything else
/// (`/`, `\\`, spaces, …) turned into `_`, and a leading `.` too, so that a name from a user's
/// file (a dictionary's `# name:` line) or flag is display text and never a path
/// (`../x` → `_._x`).
pub fn file_name_part(text: &str) -> String {
    let mut part: String = text
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if part.starts_with('.') {
        part.replace_range(..1, "_");
    }
    if part.is_empty() {
        part.push('_');
    }
    part
}

/// Refuses an output path that could leave the output folder: absolute, or with a `..`, a
/// root or a prefix component. Every path a design writes is relative and made of names.
fn check_inside(file: &OutputFile) -> Result<(), OutputError> {
    let path = Path::new(&file.path);
    let inside = !file.path.is_empty()
        && path
            .components()
            .all(|c| matches!(c, std::path::Component::Normal(_)));
    if inside {
        Ok(())
    } else {
        Err(OutputError::Outside {
            path: file.path.clone(),
        })
    }
}

/// The design kinds (`designs[].kind`) and the file paths a manifest lists, itself included.
fn manifest_contents(bytes: &[u8]) -> Option<(Vec<String>, Vec<String>)> {
    let manifest: serde_json::Value = serde_json::from_slice(bytes).ok()?;
    let kinds = manifest["designs"]
        .as_array()?
        .iter()
        .map(|d| d["kind"].as_str().map(str::to_string))
        .collect::<Option<Vec<_>>>()?;
    let mut paths = manifest["files"]
        .as_array()?
        .iter()
        .map(|f| f["path"].as_str().map(str::to_string))
        .collect::<Option<Vec<_>>>()?;
    paths.push("manifest.json".to_string());
    Some((kinds, paths))
}

/// Checks that `files` may be written into `dir` without `--force`, and returns the files of
/// the earlier run to remove afterwards. A folder that is new or empty (but for `.gitkeep`)
/// takes anything. A folder that holds files takes the files of a `manifest.json` only when
/// it holds the `manifest.json` of an earlier run of the same design kinds, and only files
/// that run wrote are replaced: a file to write that exists and is not in the earlier
/// manifest (someone else's) is an error. The earlier run's files that this one does not
/// write are returned, to be removed once the new ones are in place.
fn replaceable(dir: &Path, files: &[OutputFile]) -> Result<Vec<PathBuf>, OutputError> {
    check_folder("out", dir)?;
    if !holds_files(dir)? {
        return Ok(Vec::new());
    }
    let not_empty = || OutputError::NotEmpty {
        dir: dir.display().to_string(),
    };
    let new = files
        .iter()
        .find(|f| f.path == "manifest.json")
        .and_then(|f| manifest_contents(&f.bytes))
        .ok_or_else(not_empty)?;
    let old = std::fs::read(dir.join("manifest.json"))
        .or_else(|_| std::fs::read(dir.join(PENDING)))
        .ok()
        .and_then(|bytes| manifest_contents(&bytes))
        .ok_or_else(not_empty)?;
    if old.0 != new.0 {
        return Err(OutputError::OtherDesign {
            dir: dir.display().to_string(),
            was: old.0.join(" + "),
            now: new.0.join(" + "),
        });
    }
    for file in files {
        let target = dir.join(&file.path);
        if target.exists() && !old.1.contains(&file.path) {
            return Err(OutputError::Foreign {
                dir: dir.display().to_string(),
                path: target.display().to_string(),
            });
        }
    }
    Ok(old
        .1
        .iter()
        .filter(|path| !files.iter().any(|f| &f.path == *path))
        .map(|path| dir.join(path))
        .filter(|path| path.is_file())
        .collect())
}

/// Checks, before any work, that `files` may be written into `dir` as [`write_all`] will
/// (only their paths and the manifest's contents matter).
pub fn check_writable(dir: &Path, files: &[OutputFile], force: bool) -> Result<(), OutputError> {
    if force {
        check_target(dir, force)
    } else {
        replaceable(dir, files).map(|_| ())
    }
}

/// Where a run that writes a `manifest.json` lists, while it renames its files into place, the
/// files of the earlier run and its own (the manifest's shape): the folder holds a mix of both
/// then, and no `manifest.json`, so no reader takes it for a whole set; a rerun reads this to
/// know which files are artuga's to replace.
pub const PENDING: &str = ".artuga-pending.json";

/// Holds the folder's lock (an advisory `flock` on the folder itself) while alive: one artuga
/// run writes into a folder at a time; another waits.
struct FolderLock(#[allow(dead_code)] std::fs::File);

fn lock(dir: &Path) -> Result<FolderLock, OutputError> {
    let handle = std::fs::File::open(dir).map_err(io(dir))?;
    match handle.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => handle.lock().map_err(io(dir))?,
        // A file system without locks (some network mounts): written as before, unlocked.
        Err(std::fs::TryLockError::Error(e))
            if e.kind() == std::io::ErrorKind::Unsupported
                || e.raw_os_error() == Some(libc::ENOLCK) => {}
        Err(std::fs::TryLockError::Error(e)) => return Err(io(dir)(e)),
    }
    Ok(FolderLock(handle))
}

/// Removes the temporaries (`.NAME.RANDOM.artuga-partial`) that a killed run left in the
/// folders these files go to.
fn remove_leftovers(dir: &Path, files: &[OutputFile]) -> Result<(), OutputError> {
    let mut folders: Vec<PathBuf> = files
        .iter()
        .filter_map(|f| dir.join(&f.path).parent().map(Path::to_path_buf))
        .collect();
    folders.sort();
    folders.dedup();
    for folder in folders {
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries {
            let entry = entry.map_err(io(&folder))?;
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name.starts_with('.')
                && name.ends_with(TEMPORARY_SUFFIX)
                && entry.file_type().map_err(io(&folder))?.is_file()
            {
                let path = entry.path();
                std::fs::remove_file(&path).map_err(io(&path))?;
            }
        }
    }
    Ok(())
}

/// The listing [`PENDING`] holds: the new manifest with its `files` the union of the earlier
/// run's and its own, or `None` when there is no new manifest.
fn pending_listing(dir: &Path, files: &[OutputFile]) -> Option<Vec<u8>> {
    let new = files.iter().find(|f| f.path == "manifest.json")?;
    let mut manifest: serde_json::Value = serde_json::from_slice(&new.bytes).ok()?;
    let earlier = std::fs::read(dir.join("manifest.json"))
        .or_else(|_| std::fs::read(dir.join(PENDING)))
        .ok()
        .and_then(|bytes| manifest_contents(&bytes))
        .map(|(_, paths)| paths)
        .unwrap_or_default();
    let listed = manifest["files"].as_array_mut()?;
    for path in earlier {
        if path != "manifest.json" && !listed.iter().any(|f| f["path"] == path.as_str()) {
            listed.push(serde_json::json!({ "path": path }));
        }
    }
    serde_json::to_vec_pretty(&manifest).ok()
}

/// Writes every file under `dir` so that a reader sees either the earlier set or the whole new
/// one, whatever happens (an error, a full disk, a kill):
/// 1. the folder is locked (another artuga run writing into it waits), and the temporaries a
///    killed run left there are removed;
/// 2. every file goes to a temporary beside its target (those written are removed on any
///    error);
/// 3. the [`PENDING`] listing is written and the earlier `manifest.json` removed, then every
///    file but the manifest is renamed into place and the earlier run's files this one does
///    not write are removed;
/// 4. `manifest.json` is renamed into place last, and the listing removed.
///
/// Without `force`, `dir` must be new or empty, or hold an earlier run of the same design
/// (its `manifest.json`, or the listing of a run that was interrupted), whose files are then
/// replaced; files artuga did not write are never overwritten ([`OutputError::Foreign`]).
/// With `force`, files are written over whatever is there and nothing is removed.
pub fn write_all(dir: &Path, files: &[OutputFile], force: bool) -> Result<(), OutputError> {
    files.iter().try_for_each(check_inside)?;
    check_folder("out", dir)?;
    let made = missing_folders(files.iter().map(|f| dir.join(&f.path)));
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let result = write_locked(dir, files, force);
    if result.is_err() {
        remove_made(&made);
    }
    result
}

/// The folders on the way to each of `paths` that do not exist yet, outermost first: the ones
/// a write makes, to remove again if it fails.
fn missing_folders(paths: impl IntoIterator<Item = PathBuf>) -> Vec<PathBuf> {
    let mut made: Vec<PathBuf> = Vec::new();
    for mut folder in paths {
        let mut chain = Vec::new();
        while folder.pop() && !folder.as_os_str().is_empty() && !folder.exists() {
            chain.push(folder.clone());
        }
        for folder in chain.into_iter().rev() {
            if !made.contains(&folder) {
                made.push(folder);
            }
        }
    }
    made
}

/// Removes the folders [`missing_folders`] listed, innermost first, where they are empty
/// (`remove_dir` takes nothing else, so nothing of the user's is touched).
fn remove_made(made: &[PathBuf]) {
    for folder in made.iter().rev() {
        let _ = std::fs::remove_dir(folder);
    }
}

fn write_locked(dir: &Path, files: &[OutputFile], force: bool) -> Result<(), OutputError> {
    let _lock = lock(dir)?;
    remove_leftovers(dir, files)?;
    let stale = if force {
        check_target(dir, force)?;
        Vec::new()
    } else {
        replaceable(dir, files)?
    };
    let mut written = Vec::with_capacity(files.len());
    for file in files {
        let target = dir.join(&file.path);
        written.push((temporary(&target, &file.bytes)?, target));
    }
    let manifest = written
        .iter()
        .position(|(_, target)| *target == dir.join("manifest.json"))
        .map(|k| written.remove(k));
    if manifest.is_some() {
        if let Some(listing) = pending_listing(dir, files) {
            let path = dir.join(PENDING);
            temporary(&path, &listing)?
                .persist(&path)
                .map_err(|e| io(&path)(e.error))?;
        }
        let earlier = dir.join("manifest.json");
        match std::fs::remove_file(&earlier) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(&earlier)(e)),
            _ => {}
        }
    }
    for (temp, target) in written {
        temp.persist(&target).map_err(|e| io(&target)(e.error))?;
    }
    for path in stale {
        std::fs::remove_file(&path).map_err(io(&path))?;
    }
    if let Some((temp, target)) = manifest {
        temp.persist(&target).map_err(|e| io(&target)(e.error))?;
        let path = dir.join(PENDING);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(&path)(e)),
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(path: &str) -> OutputFile {
        OutputFile {
            path: path.to_string(),
            bytes: b"x".to_vec(),
            format: Format::Txt,
            role: FileRole::Report,
            material: None,
            units: None,
        }
    }

    fn manifest(kind: &str, paths: &[&str]) -> OutputFile {
        let files: Vec<_> = paths
            .iter()
            .map(|p| serde_json::json!({ "path": p }))
            .collect();
        OutputFile {
            path: "manifest.json".to_string(),
            bytes: serde_json::to_vec(
                &serde_json::json!({ "designs": [{ "kind": kind }], "files": files }),
            )
            .unwrap(),
            ..file("manifest.json")
        }
    }

    fn run(kind: &str, paths: &[&str]) -> Vec<OutputFile> {
        let mut files: Vec<_> = paths.iter().map(|p| file(p)).collect();
        files.push(manifest(kind, paths));
        files
    }

    #[test]
    fn a_rerun_replaces_its_own_files_and_never_anyone_elses() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        write_all(d, &run("marker", &["a.svg", "p/2.svg"]), false).unwrap();
        // The same design again: its files are replaced, the ones it no longer writes removed.
        write_all(d, &run("marker", &["a.svg", "b.svg"]), false).unwrap();
        assert!(d.join("b.svg").is_file() && !d.join("p/2.svg").exists());
        // A file of someone else's beside them is kept; one in the way is not overwritten.
        std::fs::write(d.join("mine.txt"), "mine").unwrap();
        write_all(d, &run("marker", &["a.svg"]), false).unwrap();
        assert_eq!(std::fs::read_to_string(d.join("mine.txt")).unwrap(), "mine");
        let e = write_all(d, &run("marker", &["a.svg", "mine.txt"]), false).unwrap_err();
        assert!(matches!(e, OutputError::Foreign { .. }), "{e}");
        assert!(e.to_string().contains("--force"), "{e}");
        assert_eq!(std::fs::read_to_string(d.join("mine.txt")).unwrap(), "mine");
        // Another design kind is refused, naming both.
        let e = write_all(d, &run("board", &["a.svg"]), false).unwrap_err();
        assert!(e.to_string().contains("of marker") && e.to_string().contains("not of board"));
        // No manifest (or an unreadable one): the folder is someone else's.
        std::fs::write(d.join("manifest.json"), "{").unwrap();
        let e = write_all(d, &run("marker", &["a.svg"]), false).unwrap_err();
        assert!(matches!(e, OutputError::NotEmpty { .. }), "{e}");
    }

    #[test]
    fn a_folder_with_files_needs_force_but_a_gitkeep_does_not_count() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(".gitkeep"), "").unwrap();
        write_all(dir.path(), &[file("a/b.txt")], false).unwrap();
        assert!(dir.path().join("a/b.txt").is_file());
        assert!(matches!(
            write_all(dir.path(), &[file("c.txt")], false),
            Err(OutputError::NotEmpty { .. })
        ));
        assert!(!dir.path().join("c.txt").exists());
        write_all(dir.path(), &[file("c.txt")], true).unwrap();
        let leftovers: Vec<_> = std::fs::read_dir(dir.path().join("a"))
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".artuga-partial"))
            .collect();
        assert!(leftovers.is_empty());
    }
}

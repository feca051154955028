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
    /// The folder already holds files and `--force` was not given.
    #[error(
        "out: {dir} already holds files; choose an empty or new folder, or pass --force to overwrite"
    )]
    NotEmpty {
        /// The folder.
        dir: String,
    },
    /// The target exists and is not a folder.
    #[error("out: {dir} exists and is not a folder")]
    NotAFolder {
        /// The path.
        dir: String,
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

/// Checks that `dir` may receive output (new, empty but for `.gitkeep`, or `force`).
pub fn check_target(dir: &Path, force: bool) -> Result<(), OutputError> {
    if dir.exists() && !dir.is_dir() {
        return Err(OutputError::NotAFolder {
            dir: dir.display().to_string(),
        });
    }
    if !force && holds_files(dir)? {
        return Err(OutputError::NotEmpty {
            dir: dir.display().to_string(),
        });
    }
    Ok(())
}

/// Writes one file atomically (temporary file beside it, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let temp = temp_path(path);
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
    }
    std::fs::write(&temp, bytes).map_err(io(&temp))?;
    std::fs::rename(&temp, path).map_err(|e| {
        let _ = std::fs::remove_file(&temp);
        io(path)(e)
    })
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.artuga-partial"))
}

/// Writes every file under `dir`: all to temporaries first, then all renamed into place.
pub fn write_all(dir: &Path, files: &[OutputFile], force: bool) -> Result<(), OutputError> {
    check_target(dir, force)?;
    let mut written: Vec<(PathBuf, PathBuf)> = Vec::new();
    let cleanup = |written: &[(PathBuf, PathBuf)]| {
        for (temp, _) in written {
            let _ = std::fs::remove_file(temp);
        }
    };
    for file in files {
        let target = dir.join(&file.path);
        let temp = temp_path(&target);
        let result = target
            .parent()
            .map(|p| std::fs::create_dir_all(p).map_err(io(p)))
            .unwrap_or(Ok(()))
            .and_then(|()| std::fs::write(&temp, &file.bytes).map_err(io(&temp)));
        if let Err(e) = result {
            cleanup(&written);
            return Err(e);
        }
        written.push((temp, target));
    }
    for (i, (temp, target)) in written.iter().enumerate() {
        if let Err(e) = std::fs::rename(temp, target) {
            cleanup(&written[i..]);
            return Err(io(target)(e));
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

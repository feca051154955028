//! What the commands share: reading inputs (text, cameras, boards, images, lengths), the loop
//! over input files (one error line per bad file, the exit code, a progress bar on a terminal)
//! and `--json` output of the library's report types.

use artuga::error::Error;
use artuga::model::camera::Camera;
use serde::{Serialize, Serializer};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Reads a text file; the error names the file.
pub fn read_text(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.display().to_string(),
        source,
    })
}

/// Reads a board file of any pattern (`board.json` / `board.yaml`).
pub fn read_any_board(path: &Path) -> Result<artuga::designs::board::Board, Error> {
    artuga::designs::board::description::parse_board(&path.display().to_string(), &read_text(path)?)
}

/// Reads a camera file (OpenCV or ROS YAML); `field` is the flag that named it.
pub fn read_camera(field: &str, path: &Path) -> Result<Camera, Error> {
    artuga::formats::camera_file::parse(&path.display().to_string(), &read_text(path)?)
        .map_err(|source| Error::camera(field, source))
}

/// A camera file read once and parsed for the images' size (files without a size, such as
/// OpenCV's ArUco tutorial cameras, take the image's); parsed again only when the size changes.
/// Shared by the detector threads over a log (the last camera behind a mutex).
pub struct CameraFile {
    name: String,
    text: String,
    last: std::sync::Mutex<Option<(u32, u32, Camera)>>,
}

impl CameraFile {
    /// Reads the file.
    pub fn read(path: &Path) -> Result<CameraFile, Error> {
        Ok(CameraFile {
            name: path.display().to_string(),
            text: read_text(path)?,
            last: std::sync::Mutex::new(None),
        })
    }

    /// The camera for `width × height` images (`--camera`'s error when it does not fit).
    pub fn for_image(&self, width: u32, height: u32) -> Result<Camera, Error> {
        // A thread that panicked holding the lock left a camera or none: either is valid.
        let last = || self.last.lock().unwrap_or_else(|p| p.into_inner());
        let known = *last();
        if let Some((w, h, camera)) = known
            && (w, h) == (width, height)
        {
            return Ok(camera);
        }
        let camera =
            artuga::formats::camera_file::parse_for_image(&self.name, &self.text, width, height)
                .map_err(|source| Error::camera("camera", source))?;
        *last() = Some((width, height, camera));
        Ok(camera)
    }
}

/// Reads `--length`: metres as a bare number, or a length with a unit.
pub fn length_m(text: &str) -> Result<f64, Error> {
    let bare: Result<f64, _> = text.trim().parse();
    let metres = match bare {
        Ok(v) => v,
        Err(_) => artuga::model::units::parse_length_mm("length", text)? / 1000.0,
    };
    if !(metres.is_finite() && metres > 0.0) {
        return Err(Error::invalid(
            "length",
            format!(
                "'{text}' must be a positive length (metres, e.g. 0.22, or with a unit, e.g. 22cm)"
            ),
        ));
    }
    Ok(metres)
}

/// Lays a flag, when given, over a value.
pub fn overlay<T: Clone>(value: &mut T, flag: &Option<T>) {
    if let Some(v) = flag {
        *value = v.clone();
    }
}

/// A report as pretty JSON, keys in alphabetical order (as every command's `--json` and report
/// file has always written them).
pub fn json_text(report: &impl Serialize) -> String {
    let value = serde_json::to_value(report).expect("reports serialise to JSON");
    serde_json::to_string_pretty(&value).expect("a JSON value prints")
}

/// Prints a report as pretty JSON on stdout ([`json_text`]).
pub fn print_json(report: &impl Serialize) {
    println!("{}", json_text(report));
}

/// A progress bar, hidden until [`show_progress`] (so that its first line is never
/// "0/0 …, 0s left"); `unit` names what is counted ("images", "samples").
pub fn progress_bar(what: &str, unit: &str) -> indicatif::ProgressBar {
    let bar =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::hidden());
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{eta}} left"
        ))
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// Draws `bar` on stderr from now on, once it has a length and a first item done, when stderr
/// is a terminal (logs and pipes stay clean).
pub fn show_progress(bar: &indicatif::ProgressBar) {
    if bar.is_hidden()
        && bar.length().is_some_and(|n| n > 0)
        && bar.position() > 0
        && bar.position() < bar.length().unwrap_or(0)
        && std::io::stderr().is_terminal()
    {
        bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    }
}

/// The kind of input files a command loops over, as its messages name them.
pub struct Noun {
    /// One of them, and the key of a failed entry's path (`image`, `cloud`).
    pub one: &'static str,
    /// The flag or argument that gives them (`images`, `clouds`).
    pub field: &'static str,
    /// What could not be done to any of them (`read`, `searched`).
    pub verb: &'static str,
}

/// Images, which a command reads (`detect`, `detect-board`, `track`).
pub const IMAGES: Noun = Noun {
    one: "image",
    field: "images",
    verb: "read",
};

/// Point clouds, which `lidar detect` searches.
pub const CLOUDS: Noun = Noun {
    one: "cloud",
    field: "clouds",
    verb: "searched",
};

/// One input's entry in a command's report: its result, or `{"<noun>": path, "error": "…"}`.
pub enum Entry<R> {
    /// The input was read and processed.
    Done(R),
    /// The input could not be read or processed; the rest were still.
    Failed {
        /// The entry's key (`image`, `cloud`).
        key: &'static str,
        /// The input's path as given.
        path: String,
        /// The one-line error.
        error: String,
    },
}

impl<R: Serialize> Serialize for Entry<R> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            Entry::Done(report) => report.serialize(serializer),
            Entry::Failed { key, path, error } => {
                let mut map = serializer.serialize_map(Some(2))?;
                map.serialize_entry(key, path)?;
                map.serialize_entry("error", error)?;
                map.end()
            }
        }
    }
}

/// Runs a command over its input files: `read` each (its error is that file's: one line on
/// stderr and a failed entry, and the loop goes on), then `process` it (its error stops the
/// command). A single input's own error is the command's error (one line, no summary after
/// it); when every input of several failed, the command fails naming them all.
pub fn each_input<T, R>(
    noun: &Noun,
    paths: &[PathBuf],
    mut read: impl FnMut(&Path) -> Result<T, Error>,
    mut process: impl FnMut(&Path, T) -> Result<R, Error>,
) -> Result<Vec<Entry<R>>, Error> {
    let bar = progress_bar(noun.field, noun.field);
    bar.set_length(paths.len() as u64);
    let mut entries = Vec::with_capacity(paths.len());
    let mut failures = 0;
    for path in paths {
        match read(path) {
            Ok(input) => entries.push(Entry::Done(process(path, input)?)),
            Err(e) if paths.len() == 1 => return Err(e),
            Err(e) => {
                bar.suspend(|| eprintln!("error: {e}"));
                failures += 1;
                entries.push(Entry::Failed {
                    key: noun.one,
                    path: path.display().to_string(),
                    error: e.to_string(),
                });
            }
        }
        bar.inc(1);
        show_progress(&bar);
    }
    bar.finish_and_clear();
    if failures == paths.len() {
        return Err(Error::invalid(
            noun.field,
            format!(
                "none of the {failures} {}(s) could be {}",
                noun.one, noun.verb
            ),
        ));
    }
    Ok(entries)
}

//! The crate's top-level error: every module's error, plus the few that belong to commands.
//! Every message is one line that names the field or file and says what is allowed.

use thiserror::Error;

/// Any error a library call made on a user's behalf can return.
#[derive(Debug, Error)]
pub enum Error {
    /// A length could not be read.
    #[error(transparent)]
    Length(#[from] crate::model::units::LengthError),
    /// A dictionary could not be read or built.
    #[error(transparent)]
    Dictionary(#[from] crate::model::dictionary::DictionaryError),
    /// A marker could not be built.
    #[error(transparent)]
    Marker(#[from] crate::model::marker::MarkerError),
    /// A page could not hold a design.
    #[error(transparent)]
    Print(#[from] crate::output::print::PrintError),
    /// A raster could not be made.
    #[error(transparent)]
    Png(#[from] crate::output::export::png::PngError),
    /// An image could not be read.
    #[error(transparent)]
    Image(#[from] crate::formats::image::ImageError),
    /// A point-cloud file could not be read, or a cloud not written.
    #[error(transparent)]
    CloudFile(#[from] crate::formats::cloud::CloudFileError),
    /// A point cloud could not be written.
    #[error(transparent)]
    CloudWrite(#[from] crate::formats::cloud::CloudWriteError),
    /// A palette name is unknown.
    #[error(transparent)]
    Palette(#[from] crate::formats::palette::UnknownPalette),
    /// A radiometric scale could not be read.
    #[error(transparent)]
    RadiometricScale(#[from] crate::formats::radiometric::ScaleError),
    /// A point cloud breaks its invariants (shape, finite values, at least one return).
    #[error(transparent)]
    CloudData(#[from] crate::formats::cloud::CloudError),
    /// A point cloud could not be searched for markers.
    #[error(transparent)]
    Lidar(#[from] crate::sensing::lidar::LidarError),
    /// A list of formats names one the design lacks, or none.
    #[error(transparent)]
    Format(#[from] crate::output::artifact::FormatError),
    /// Files could not be written.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// No dictionary has that name or path, or its file could not be read.
    #[error(transparent)]
    ResolveDictionary(#[from] crate::model::dictionary::ResolveError),
    /// A camera file could not be read, or does not fit the images.
    #[error("{field}: {source}")]
    Camera {
        /// The flag or field that named the camera.
        field: String,
        /// What is wrong with it.
        source: crate::model::camera::CameraError,
    },
    /// A point cloud could not be searched (no intensities, a broken shape).
    #[error("{cloud}: {source}")]
    LidarCloud {
        /// The cloud's file.
        cloud: String,
        /// What is wrong with it.
        source: crate::sensing::lidar::LidarError,
    },
    /// A configuration file is malformed.
    #[error("{path}: line {line}, column {column}: {message}")]
    Config {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A parameter has a value outside what is allowed.
    #[error("{field}: {message}")]
    Invalid {
        /// The flag or field.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A recorded flight (MCAP, ROS 1 bag) could not be read.
    #[error(transparent)]
    Log(#[from] crate::formats::log::LogError),
    /// A message in a recorded flight could not be decoded.
    #[error("{path}: {topic} at {log_time_ns} ns: {source}")]
    Message {
        /// The log.
        path: String,
        /// The message's topic.
        topic: String,
        /// The message's log time (ns since the epoch).
        log_time_ns: u64,
        /// What is wrong in it.
        source: Box<crate::formats::log::wire::WireError>,
    },
    /// An input file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl Error {
    /// A JSON file's parse error, with its line and column ([`Error::Config`]).
    pub fn json(path: &str, e: serde_json::Error) -> Error {
        Error::Config {
            path: path.to_string(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        }
    }

    /// The process exit code for this error: 2 for bad input, 1 for a failure to write.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Output(crate::output::OutputError::Io { .. })
            | Error::CloudWrite(crate::formats::cloud::CloudWriteError::Output(
                crate::output::OutputError::Io { .. },
            )) => 1,
            _ => 2,
        }
    }

    /// Shorthand for [`Error::Camera`].
    pub fn camera(field: impl AsRef<str>, source: crate::model::camera::CameraError) -> Error {
        Error::Camera {
            field: field.as_ref().to_string(),
            source,
        }
    }

    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(field: impl AsRef<str>, message: impl Into<String>) -> Error {
        Error::Invalid {
            field: field.as_ref().to_string(),
            message: message.into(),
        }
    }
}

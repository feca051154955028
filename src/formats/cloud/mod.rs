//! Point clouds: the LiDAR simulator's output and the LiDAR detector's input.
//!
//! Conventions:
//! - Positions are in metres, in the frame of the sensor that produced the cloud (for the
//!   simulated Ouster, its *sensor frame*: x forward, y left, z up, as Ouster documents it).
//! - A cloud is **organised** when it keeps the scan's grid (`height` rows of `width` columns,
//!   row-major, row = beam, as an Ouster frame is); a beam with no return is then a point whose
//!   position is NaN (PCL's convention, `is_dense = false`). An **unorganised** cloud has
//!   `height == 1`. Wherever it appears, a point at NaN (all three coordinates) or at
//!   (0, 0, 0) (Ouster's drivers write range 0 so) is no return ([`CloudPoint::is_return`]).
//! - `intensity` is the sensor's return strength (Ouster "signal", photon counts; other
//!   scanners their own scale); `reflectivity` (Ouster's calibrated 8/16-bit value) and `ring`
//!   (the beam index) are optional fields: a cloud either has them for every point or not at
//!   all, and the detector never needs them (solid-state scanners have no rings).
//!
//! Files: [`read()`] and [`write()`] choose the format by extension — `.pcd` ([`pcd`], PCL's
//! format), `.ply` ([`ply`]), `.csv` ([`csv`]); every reader checks the cloud with
//! [`PointCloud::validate`] and returns a one-line [`CloudFileError`].

use std::fmt;
use std::path::Path;

pub(crate) mod codec;
pub mod csv;
pub mod pcd;
pub mod ply;

pub use codec::{CloudFileError, Encoding, Position};

/// One return.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudPoint {
    /// x, y, z in metres, sensor frame; NaN for "no return" in an organised cloud.
    pub position: [f32; 3],
    /// Return strength (sensor units; the simulator's are Ouster signal counts).
    pub intensity: f32,
    /// Beam index (0 = top beam), when the cloud has rings.
    pub ring: u16,
    /// Calibrated reflectivity, when the cloud has it.
    pub reflectivity: u16,
}

impl CloudPoint {
    /// A point with only position and intensity (ring and reflectivity 0).
    pub fn new(x: f32, y: f32, z: f32, intensity: f32) -> CloudPoint {
        CloudPoint {
            position: [x, y, z],
            intensity,
            ring: 0,
            reflectivity: 0,
        }
    }

    /// A "no return" placeholder of an organised cloud.
    pub fn no_return(ring: u16) -> CloudPoint {
        CloudPoint {
            position: [f32::NAN; 3],
            intensity: 0.0,
            ring,
            reflectivity: 0,
        }
    }

    /// Whether the point is a return: all three coordinates finite and not all zero. Drivers
    /// write "no return" either way: NaN (PCL's organised clouds) or (0, 0, 0) (Ouster's
    /// range 0), and no surface lies at the sensor's own origin.
    pub fn is_return(&self) -> bool {
        self.position.iter().all(|v| v.is_finite()) && self.position != [0.0; 3]
    }
}

/// Which optional fields a cloud carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Fields {
    /// Every point has a meaningful `ring`.
    pub ring: bool,
    /// Every point has a meaningful `reflectivity`.
    pub reflectivity: bool,
}

/// A point cloud, organised (`height` > 1) or not (`height` == 1).
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    /// The points, row-major when organised.
    pub points: Vec<CloudPoint>,
    /// Columns of an organised cloud; the point count when unorganised.
    pub width: usize,
    /// Rows (beams) of an organised cloud; 1 when unorganised.
    pub height: usize,
    /// The optional fields present.
    pub fields: Fields,
}

/// Why a cloud could not be written.
#[derive(Debug, thiserror::Error)]
pub enum CloudWriteError {
    /// The cloud breaks its invariants.
    #[error(transparent)]
    Cloud(#[from] CloudError),
    /// The file's extension names no cloud format.
    #[error(transparent)]
    File(#[from] CloudFileError),
    /// Binary encoding was asked of a CSV file.
    #[error("encoding: CSV is text only; allowed: ascii for .csv (binary for .pcd and .ply)")]
    CsvBinary,
    /// The file could not be written.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
}

/// Why a cloud's shape or values are not usable.
#[derive(Debug, Clone, PartialEq)]
pub enum CloudError {
    /// `width × height` is not the number of points.
    Shape {
        /// Declared width.
        width: usize,
        /// Declared height.
        height: usize,
        /// Points present.
        points: usize,
    },
    /// A coordinate or intensity is not finite where it must be.
    NonFinite {
        /// Index of the first such point.
        index: usize,
        /// Which value ("x", "y", "z", "intensity").
        field: &'static str,
    },
    /// The cloud has no returns at all.
    Empty,
}

impl fmt::Display for CloudError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CloudError::Shape {
                width,
                height,
                points,
            } => write!(
                f,
                "cloud: width × height = {width} × {height} but {points} points; allowed: width × height = points"
            ),
            CloudError::NonFinite { index, field } => write!(
                f,
                "cloud: point {index} has a non-finite {field}; allowed: finite values (NaN only as a no-return point, all three coordinates)"
            ),
            CloudError::Empty => write!(f, "cloud: no points with a return; allowed: at least one"),
        }
    }
}

impl std::error::Error for CloudError {}

impl PointCloud {
    /// An unorganised cloud of `points`.
    pub fn unorganised(points: Vec<CloudPoint>, fields: Fields) -> PointCloud {
        PointCloud {
            width: points.len(),
            height: 1,
            points,
            fields,
        }
    }

    /// Whether the cloud keeps a scan grid.
    pub fn is_organised(&self) -> bool {
        self.height > 1
    }

    /// The points with a return.
    pub fn returns(&self) -> impl Iterator<Item = &CloudPoint> {
        self.points.iter().filter(|p| p.is_return())
    }

    /// Checks the invariants of the module docs: `width × height` points; finite intensities;
    /// finite positions, except NaN (all three) no-return points (PCL writes them in organised
    /// and in unorganised `is_dense false` clouds alike); at least one return (a point that
    /// [`CloudPoint::is_return`]: (0, 0, 0) is a no-return too).
    pub fn validate(&self) -> Result<(), CloudError> {
        if self.width.checked_mul(self.height) != Some(self.points.len()) {
            return Err(CloudError::Shape {
                width: self.width,
                height: self.height,
                points: self.points.len(),
            });
        }
        let mut returns = 0usize;
        for (index, p) in self.points.iter().enumerate() {
            if !p.intensity.is_finite() {
                return Err(CloudError::NonFinite {
                    index,
                    field: "intensity",
                });
            }
            let no_return = p.position.iter().all(|v| v.is_nan());
            if no_return {
                continue;
            }
            for (axis, v) in ["x", "y", "z"].iter().zip(p.position) {
                if !v.is_finite() {
                    return Err(CloudError::NonFinite { index, field: axis });
                }
            }
            returns += usize::from(p.is_return());
        }
        if returns == 0 {
            return Err(CloudError::Empty);
        }
        Ok(())
    }
}

/// A point-cloud file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CloudFormat {
    /// PCL's PCD v0.7 (`.pcd`).
    Pcd,
    /// Stanford PLY (`.ply`).
    Ply,
    /// Comma-separated values with a header row (`.csv`).
    Csv,
}

impl CloudFormat {
    /// The format of a path's extension (case-insensitive), or an error naming the allowed ones.
    pub fn of_path(path: &Path) -> Result<CloudFormat, CloudFileError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "pcd" => Ok(CloudFormat::Pcd),
            "ply" => Ok(CloudFormat::Ply),
            "csv" => Ok(CloudFormat::Csv),
            _ => Err(CloudFileError::file(
                &path.display().to_string(),
                format!("extension '{ext}' is not a point-cloud format; allowed: .pcd, .ply, .csv"),
            )),
        }
    }
}

/// Reads a cloud from bytes in `format`; `file` names the source in errors.
pub fn parse(file: &str, bytes: &[u8], format: CloudFormat) -> Result<PointCloud, CloudFileError> {
    match format {
        CloudFormat::Pcd => pcd::parse(file, bytes),
        CloudFormat::Ply => ply::parse(file, bytes),
        CloudFormat::Csv => csv::parse(file, bytes),
    }
}

/// The bytes of `cloud` in `format` (checked with [`PointCloud::validate`] first). CSV is text
/// only: [`Encoding::Binary`] with [`CloudFormat::Csv`] is an error.
pub fn to_bytes(
    cloud: &PointCloud,
    format: CloudFormat,
    encoding: Encoding,
) -> Result<Vec<u8>, CloudWriteError> {
    Ok(match (format, encoding) {
        (CloudFormat::Pcd, e) => pcd::to_bytes(cloud, e)?,
        (CloudFormat::Ply, e) => ply::to_bytes(cloud, e)?,
        (CloudFormat::Csv, Encoding::Ascii) => csv::to_bytes(cloud)?,
        (CloudFormat::Csv, Encoding::Binary) => {
            return Err(CloudWriteError::CsvBinary);
        }
    })
}

/// Reads the cloud file at `path`, its format chosen by extension (`.pcd`, `.ply`, `.csv`).
pub fn read(path: &Path) -> Result<PointCloud, CloudFileError> {
    let format = CloudFormat::of_path(path)?;
    let name = path.display().to_string();
    let bytes = std::fs::read(path)
        .map_err(|e| CloudFileError::file(&name, format!("cannot read the file: {e}")))?;
    parse(&name, &bytes, format)
}

/// Writes `cloud` to `path` (format by extension) atomically: a temporary file beside it, then
/// a rename, so a failed write leaves nothing half-written. Errors: the cloud is invalid or the
/// extension unknown (exit code 2), or the file cannot be written (exit code 1).
pub fn write(path: &Path, cloud: &PointCloud, encoding: Encoding) -> Result<(), CloudWriteError> {
    let bytes = to_bytes(cloud, CloudFormat::of_path(path)?, encoding)?;
    crate::output::write_atomic(path, &bytes)?;
    Ok(())
}

/// Clouds covering every shape and field set, with awkward values (for the format tests).
#[cfg(test)]
pub(crate) fn test_clouds() -> Vec<PointCloud> {
    let mut out = Vec::new();
    let values = [
        0.1f32,
        -1.0e-7,
        98_765.43,
        f32::MIN_POSITIVE,
        -0.0,
        3.4e38,
        1.0 / 3.0,
        -2.5e-38,
        7.0,
        0.0,
        65535.0,
        f32::from_bits(1),
    ];
    for (ring, reflectivity) in [(false, false), (true, false), (false, true), (true, true)] {
        let fields = Fields { ring, reflectivity };
        let point = |k: usize| CloudPoint {
            position: [values[k % 12], values[(k + 5) % 12], values[(k + 7) % 12]],
            intensity: values[(k + 3) % 12].abs(),
            ring: if ring { (k % 64) as u16 } else { 0 },
            reflectivity: if reflectivity {
                (k * 4099 % 65536) as u16
            } else {
                0
            },
        };
        out.push(PointCloud::unorganised(
            (0..25).map(point).collect(),
            fields,
        ));
        let mut grid: Vec<CloudPoint> = (0..24).map(point).collect();
        for k in [0, 5, 23] {
            grid[k] = CloudPoint {
                ring: if ring { (k / 6) as u16 } else { 0 },
                ..CloudPoint::no_return(0)
            };
        }
        out.push(PointCloud {
            points: grid,
            width: 6,
            height: 4,
            fields,
        });
    }
    out
}

/// Asserts two clouds are equal bit for bit (NaN positions included).
#[cfg(test)]
pub(crate) fn assert_bit_equal(a: &PointCloud, b: &PointCloud, what: &str) {
    assert_eq!(
        (a.width, a.height, a.fields),
        (b.width, b.height, b.fields),
        "{what}: shape"
    );
    assert_eq!(a.points.len(), b.points.len(), "{what}: count");
    for (k, (p, q)) in a.points.iter().zip(&b.points).enumerate() {
        let bits = |p: &CloudPoint| {
            (
                p.position.map(f32::to_bits),
                p.intensity.to_bits(),
                p.ring,
                p.reflectivity,
            )
        };
        assert_eq!(bits(p), bits(q), "{what}: point {k}: {p:?} vs {q:?}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_catches_shape_non_finite_and_empty() {
        let p = CloudPoint::new(1.0, 2.0, 3.0, 10.0);
        assert!(
            PointCloud::unorganised(vec![p], Fields::default())
                .validate()
                .is_ok()
        );
        let mut bad = PointCloud::unorganised(vec![p, p], Fields::default());
        bad.width = 3;
        assert!(matches!(bad.validate(), Err(CloudError::Shape { .. })));
        let nan = CloudPoint::no_return(0);
        // NaN in all three coordinates is "no return" in any cloud (issue 15: PCL writes
        // them in unorganised `is_dense false` clouds too); NaN in one is an error.
        let un = PointCloud::unorganised(vec![p, nan], Fields::default());
        assert!(un.validate().is_ok());
        let half = CloudPoint::new(f32::NAN, 2.0, 3.0, 1.0);
        let un = PointCloud::unorganised(vec![p, half], Fields::default());
        assert_eq!(
            un.validate(),
            Err(CloudError::NonFinite {
                index: 1,
                field: "x"
            })
        );
        // (0, 0, 0) is a no-return too: a cloud of only those has no returns.
        let zero = CloudPoint::new(0.0, 0.0, 0.0, 0.0);
        assert!(!zero.is_return());
        let only_zeros = PointCloud::unorganised(vec![zero, zero], Fields::default());
        assert_eq!(only_zeros.validate(), Err(CloudError::Empty));
        let org = PointCloud {
            points: vec![p, nan],
            width: 1,
            height: 2,
            fields: Fields::default(),
        };
        assert!(org.validate().is_ok());
        let empty = PointCloud {
            points: vec![nan, nan],
            width: 1,
            height: 2,
            fields: Fields::default(),
        };
        assert_eq!(empty.validate(), Err(CloudError::Empty));
        let mut inf = p;
        inf.position[2] = f32::INFINITY;
        assert!(matches!(
            PointCloud::unorganised(vec![inf], Fields::default()).validate(),
            Err(CloudError::NonFinite { field: "z", .. })
        ));
    }
}

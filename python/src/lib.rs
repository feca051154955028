//! `artuga._artuga`: the native half of the `artuga` Python package.
//!
//! Each function here is a thin layer over the library: it takes NumPy arrays and plain
//! values, calls the same library code the CLI calls, and returns the CLI's own report types
//! (`serde::Serialize`) as Python dicts and lists (through `pythonize`), so the Python results
//! and `--json` agree by construction. The public Python API (`python/artuga/__init__.py`)
//! wraps these dicts into typed, picklable objects.
//!
//! Errors are the library's one-line messages: `OSError` for files that cannot be read or
//! written, `ValueError` for everything else a caller gave. Detection and calibration run with
//! the GIL released (`Python::detach`), so Python threads detect in parallel.

#![deny(missing_docs)]

use artuga::error::Error;
use artuga::model::camera::Camera;
use artuga::model::image::{Gray8, GrayRef};
use numpy::{PyArrayMethods, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Arc;

/// A library error as the Python exception a caller expects, with the same one-line message.
fn raise(e: Error) -> PyErr {
    match &e {
        Error::Read { .. } | Error::Output(_) => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// `field: message` as a `ValueError`.
fn invalid(field: &str, message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{field}: {message}"))
}

/// A report as Python dicts and lists, through the JSON value `--json` prints (so fixed-size
/// arrays are lists, as in the CLI's JSON, not tuples).
fn to_python<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_value(value).map_err(|e| PyValueError::new_err(e.to_string()))?;
    pythonize::pythonize(py, &json).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A Python value (dicts, lists, numbers, strings) as JSON, for the library's serde readers.
fn from_python(value: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    pythonize::depythonize(value).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// An image the detector reads: borrowed from the array when it is C-contiguous 8-bit gray,
/// converted (as `artuga detect` converts the same pixels read from a file) otherwise.
enum Frame<'py> {
    /// A C-contiguous 2-D uint8 array, read in place.
    Borrowed(PyReadonlyArray2<'py, u8>),
    /// A converted copy.
    Owned(Gray8),
}

impl Frame<'_> {
    /// Width and height (px).
    fn dims(&self) -> (u32, u32) {
        match self {
            Frame::Borrowed(a) => {
                let s = a.shape();
                (s[1] as u32, s[0] as u32)
            }
            Frame::Owned(g) => (g.width, g.height),
        }
    }

    /// Runs `f` on the pixels (a borrowed array's in place), with the GIL released.
    fn with_gray<R: Send>(&self, py: Python<'_>, f: impl FnOnce(GrayRef<'_>) -> R + Send) -> R {
        let (width, height) = self.dims();
        let data = match self {
            Frame::Borrowed(a) => a.as_slice().expect("checked C-contiguous"),
            Frame::Owned(g) => &g.data,
        };
        py.detach(|| {
            f(GrayRef {
                width,
                height,
                data,
            })
        })
    }
}

/// The largest image accepted, as the file readers' limit.
fn check_size(width: usize, height: usize) -> PyResult<()> {
    if width == 0 || height == 0 {
        return Err(invalid(
            "image",
            format!("{height}x{width} is empty; allowed: at least 1x1 pixels"),
        ));
    }
    if (width as u64) * (height as u64) > artuga::model::image::MAX_PIXELS
        || width > u32::MAX as usize
        || height > u32::MAX as usize
    {
        return Err(invalid(
            "image",
            format!(
                "{height}x{width} is larger than the {} pixels allowed",
                artuga::model::image::MAX_PIXELS
            ),
        ));
    }
    Ok(())
}

/// A shape as NumPy prints it: `(5,)`, `(10, 10)`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The accepted arrays, for messages.
const ALLOWED_IMAGES: &str = "allowed: a 2-D uint8 or uint16 array (gray), or a 3-D uint8 or uint16 array of shape (H, W, 3) or (H, W, 4) (RGB or RGBA; BGR with order='bgr')";

/// Reads a NumPy image: 2-D uint8 (in place when C-contiguous), 2-D uint16 (stretched to 8 bits
/// as a 16-bit PNG is), 3-D uint8/uint16 RGB(A) or BGR(A) (BT.601 luma, as a colour file is).
fn frame<'py>(image: &Bound<'py, PyAny>, order: &str) -> PyResult<Frame<'py>> {
    let bgr = match order {
        "rgb" => false,
        "bgr" => true,
        other => {
            return Err(invalid(
                "order",
                format!("'{other}'; allowed: 'rgb' (PIL, imageio) or 'bgr' (cv2.imread)"),
            ));
        }
    };
    let Ok(array) = image.cast::<numpy::PyUntypedArray>() else {
        return Err(invalid(
            "image",
            format!(
                "a {} is not an array; {ALLOWED_IMAGES}",
                image.get_type().name()?
            ),
        ));
    };
    let shape = array.shape().to_vec();
    let dtype = array.dtype().str()?.to_string();
    let describe = || {
        format!(
            "dtype {dtype}, shape {}; {ALLOWED_IMAGES}",
            shape_text(&shape)
        )
    };
    if let Ok(a) = image.extract::<PyReadonlyArray2<'py, u8>>() {
        check_size(shape[1], shape[0])?;
        if a.is_c_contiguous() {
            return Ok(Frame::Borrowed(a));
        }
        let data: Vec<u8> = a.as_array().iter().copied().collect();
        return Ok(Frame::Owned(Gray8 {
            width: shape[1] as u32,
            height: shape[0] as u32,
            data,
        }));
    }
    if let Ok(a) = image.extract::<PyReadonlyArray2<'py, u16>>() {
        check_size(shape[1], shape[0])?;
        let data: Vec<u16> = a.as_array().iter().copied().collect();
        let buffer = image::ImageBuffer::from_raw(shape[1] as u32, shape[0] as u32, data)
            .expect("the size matches");
        return Ok(Frame::Owned(artuga::formats::image::from_dynamic(
            image::DynamicImage::ImageLuma16(buffer),
        )));
    }
    if shape.len() == 3 && (shape[2] == 3 || shape[2] == 4) {
        check_size(shape[1], shape[0])?;
        let (w, h) = (shape[1] as u32, shape[0] as u32);
        fn swap<T>(mut px: Vec<T>, channels: usize, bgr: bool) -> Vec<T> {
            if bgr {
                for p in px.chunks_exact_mut(channels) {
                    p.swap(0, 2);
                }
            }
            px
        }
        let dynamic = if let Ok(a) = image.extract::<PyReadonlyArray3<'py, u8>>() {
            let px = swap(
                a.as_array().iter().copied().collect::<Vec<u8>>(),
                shape[2],
                bgr,
            );
            if shape[2] == 3 {
                image::DynamicImage::ImageRgb8(
                    image::ImageBuffer::from_raw(w, h, px).expect("size"),
                )
            } else {
                image::DynamicImage::ImageRgba8(
                    image::ImageBuffer::from_raw(w, h, px).expect("size"),
                )
            }
        } else if let Ok(a) = image.extract::<PyReadonlyArray3<'py, u16>>() {
            let px = swap(
                a.as_array().iter().copied().collect::<Vec<u16>>(),
                shape[2],
                bgr,
            );
            if shape[2] == 3 {
                image::DynamicImage::ImageRgb16(
                    image::ImageBuffer::from_raw(w, h, px).expect("size"),
                )
            } else {
                image::DynamicImage::ImageRgba16(
                    image::ImageBuffer::from_raw(w, h, px).expect("size"),
                )
            }
        } else {
            return Err(invalid("image", describe()));
        };
        return Ok(Frame::Owned(artuga::formats::image::from_dynamic(dynamic)));
    }
    Err(invalid("image", describe()))
}

/// A camera from the Python `Camera`'s fields (a dict: width, height, fx, fy, cx, cy,
/// distortion), validated as a camera file's.
fn camera_of(value: &Bound<'_, PyAny>) -> PyResult<Camera> {
    let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        value
            .get_item(key)
            .map_err(|_| invalid("camera", format!("missing '{key}'")))
    };
    let distortion: Vec<f64> = get("distortion")?.extract()?;
    let distortion: [f64; 5] = distortion.try_into().map_err(|d: Vec<f64>| {
        invalid(
            "camera",
            format!(
                "{} distortion coefficients; allowed: 5 (k1 k2 p1 p2 k3)",
                d.len()
            ),
        )
    })?;
    Camera::new(
        get("width")?.extract()?,
        get("height")?.extract()?,
        get("fx")?.extract()?,
        get("fy")?.extract()?,
        get("cx")?.extract()?,
        get("cy")?.extract()?,
        distortion,
    )
    .map_err(|e| raise(Error::camera("camera", e)))
}

/// Refuses a camera calibrated for another image size.
fn check_camera_size(camera: Option<&Camera>, (width, height): (u32, u32)) -> PyResult<()> {
    match camera {
        Some(c) if (c.width, c.height) != (width, height) => Err(invalid(
            "camera",
            format!(
                "the camera is {}x{} px but the image is {width}x{height} px",
                c.width, c.height
            ),
        )),
        _ => Ok(()),
    }
}

/// A camera as the dict the Python `Camera` is built from.
fn camera_dict<'py>(py: Python<'py>, c: &Camera) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("width", c.width)?;
    d.set_item("height", c.height)?;
    d.set_item("fx", c.fx)?;
    d.set_item("fy", c.fy)?;
    d.set_item("cx", c.cx)?;
    d.set_item("cy", c.cy)?;
    d.set_item("distortion", c.distortion.to_vec())?;
    Ok(d)
}

/// The marker detector, holding its dictionary and settings.
#[pyclass(frozen, module = "artuga._artuga")]
struct Detector {
    dictionary: Arc<artuga::model::dictionary::Dictionary>,
    config: artuga::sensing::detect::DetectorConfig,
}

#[pymethods]
impl Detector {
    /// A detector of `dictionary` (a name or a dictionary file).
    #[new]
    #[pyo3(signature = (dictionary, border, inverted, refine))]
    fn new(dictionary: &str, border: usize, inverted: bool, refine: bool) -> PyResult<Detector> {
        if !(1..=16).contains(&border) {
            return Err(invalid(
                "border",
                format!("{border}; allowed: 1 to 16 cells"),
            ));
        }
        let dictionary =
            artuga::model::dictionary::resolve(dictionary).map_err(|e| raise(e.into()))?;
        let mut config = artuga::sensing::detect::DetectorConfig {
            inverted,
            refine,
            ..Default::default()
        };
        config.decode.border_cells = border;
        Ok(Detector { dictionary, config })
    }

    /// The markers in `image`, as `artuga detect --json`'s `detections`: with `camera` (a
    /// dict) and `length` (m), each one's pose.
    #[pyo3(signature = (image, camera, length_m, order))]
    fn detect<'py>(
        &self,
        py: Python<'py>,
        image: &Bound<'py, PyAny>,
        camera: Option<&Bound<'py, PyAny>>,
        length_m: Option<f64>,
        order: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let frame = frame(image, order)?;
        let camera = camera.map(camera_of).transpose()?;
        if camera.is_some() != length_m.is_some() {
            return Err(invalid(
                "length",
                "poses need both camera and length (the marker side)",
            ));
        }
        if let Some(l) = length_m
            && !(l.is_finite() && l > 0.0)
        {
            return Err(invalid(
                "length",
                format!("{l}; allowed: a positive length in metres"),
            ));
        }
        let (width, height) = frame.dims();
        check_camera_size(camera.as_ref(), (width, height))?;
        let reports = frame.with_gray(py, |gray| {
            artuga::sensing::detect::report::measure(
                gray,
                &self.dictionary,
                &self.config,
                camera.as_ref().zip(length_m),
                None,
            )
            .iter()
            .map(artuga::sensing::detect::report::Found::report)
            .collect::<Vec<_>>()
        });
        to_python(py, &reports)
    }
}

/// A length in metres from a number of metres or a text with a unit ("22cm").
#[pyfunction]
fn length_m(value: &Bound<'_, PyAny>) -> PyResult<f64> {
    let metres = if let Ok(v) = value.extract::<f64>() {
        v
    } else if let Ok(text) = value.extract::<String>() {
        match text.trim().parse::<f64>() {
            Ok(v) => v,
            Err(_) => {
                artuga::model::units::parse_length_mm("length", &text)
                    .map_err(|e| raise(e.into()))?
                    / 1000.0
            }
        }
    } else {
        return Err(invalid(
            "length",
            "allowed: metres (0.22) or a text with a unit ('22cm')",
        ));
    };
    if !(metres.is_finite() && metres > 0.0) {
        return Err(invalid(
            "length",
            format!(
                "{metres} must be a positive length (metres, e.g. 0.22, or with a unit, e.g. '22cm')"
            ),
        ));
    }
    Ok(metres)
}

/// Reads a camera file's text (OpenCV or ROS YAML; `name` for messages), for images of
/// `size` when the file gives none.
#[pyfunction]
#[pyo3(signature = (name, text, size=None))]
fn parse_camera<'py>(
    py: Python<'py>,
    name: &str,
    text: &str,
    size: Option<(u32, u32)>,
) -> PyResult<Bound<'py, PyDict>> {
    let camera = match size {
        Some((w, h)) => artuga::formats::camera_file::parse_for_image(name, text, w, h),
        None => artuga::formats::camera_file::parse(name, text),
    }
    .map_err(|e| raise(Error::camera("camera", e)))?;
    camera_dict(py, &camera)
}

/// A camera as OpenCV FileStorage YAML (`ros`: ROS camera_info YAML named `name`).
#[pyfunction]
#[pyo3(signature = (camera, ros, name))]
fn camera_text(camera: &Bound<'_, PyAny>, ros: bool, name: &str) -> PyResult<String> {
    let c = camera_of(camera)?;
    if ros {
        artuga::formats::camera_file::check_ros_camera_name(name)
            .map_err(|why| invalid("camera_name", why))?;
        Ok(artuga::formats::camera_file::to_ros_yaml(&c, name))
    } else {
        Ok(artuga::formats::camera_file::to_opencv_yaml(&c))
    }
}

/// A valid ROS camera name made of `text` (as `calibrate` names the camera after `--out`).
#[pyfunction]
fn ros_camera_name(text: &str) -> String {
    artuga::formats::camera_file::ros_camera_name(text)
}

/// Writes `bytes` to `path` atomically (a temporary beside it, renamed into place).
#[pyfunction]
fn write_file(path: std::path::PathBuf, bytes: &[u8]) -> PyResult<()> {
    artuga::output::write_atomic(&path, bytes).map_err(|e| raise(e.into()))
}

/// A board description (board.json or board.yaml text, any pattern; `name` for messages).
fn board_of(name: &str, text: &str) -> PyResult<artuga::designs::board::Board> {
    artuga::designs::board::description::parse_board(name, text).map_err(raise)
}

/// The board in `image`, as `artuga detect-board --json` reports it (`image` ""): the circle
/// board's centres, the checkerboard's inner corners, the AprilGrid's tags or the ChArUco
/// board's corners and markers.
#[pyfunction]
#[pyo3(signature = (image, board_name, board_text, camera, raw, order))]
fn detect_board<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    board_name: &str,
    board_text: &str,
    camera: Option<&Bound<'py, PyAny>>,
    raw: bool,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    use artuga::designs::board::Board;
    use artuga::estimation::board_detect::{BoardDetectorConfig, detect_board};
    use artuga::estimation::calibrate::report::{
        AprilGridReport, BoardReport, CharucoReport, CheckerReport,
    };
    let board = board_of(board_name, board_text)?;
    let camera = camera.map(camera_of).transpose()?;
    let frame = frame(image, order)?;
    let (width, height) = frame.dims();
    check_camera_size(camera.as_ref(), (width, height))?;
    match board {
        Board::Circles(board) => {
            let report = frame.with_gray(py, |gray| {
                let start = std::time::Instant::now();
                let found = detect_board(gray, &board, &BoardDetectorConfig::default());
                let time_ms = start.elapsed().as_secs_f64() * 1e3;
                let corrected = match &found {
                    Some(f) if !raw => artuga::estimation::calibrate::unbiased_centres(
                        &board,
                        &f.centres,
                        camera.as_ref(),
                    ),
                    _ => None,
                };
                BoardReport::new(
                    String::new(),
                    (width, height),
                    time_ms,
                    &board,
                    found.as_ref().map(|f| (f, corrected.as_deref())),
                )
            });
            to_python(py, &report)
        }
        Board::Checker(board) => {
            let report = frame.with_gray(py, |gray| {
                let start = std::time::Instant::now();
                let found = artuga::estimation::checker_detect::detect_checkerboard(gray, &board);
                let time_ms = start.elapsed().as_secs_f64() * 1e3;
                CheckerReport::new(
                    String::new(),
                    (width, height),
                    time_ms,
                    &board,
                    found.as_ref(),
                )
            });
            to_python(py, &report)
        }
        Board::AprilGrid(board) => {
            let report = frame.with_gray(py, |gray| {
                let start = std::time::Instant::now();
                let tags = artuga::estimation::aprilgrid_detect::grid_tags(gray, &board);
                let time_ms = start.elapsed().as_secs_f64() * 1e3;
                AprilGridReport::new(String::new(), (width, height), time_ms, &board, &tags)
            });
            to_python(py, &report)
        }
        Board::Charuco(board) => {
            let report = frame.with_gray(py, |gray| {
                let start = std::time::Instant::now();
                let found = artuga::estimation::charuco_detect::detect_charuco(gray, &board);
                let time_ms = start.elapsed().as_secs_f64() * 1e3;
                CharucoReport::new(String::new(), (width, height), time_ms, &board, &found)
            });
            to_python(py, &report)
        }
    }
}

/// Calibrates a camera from images of a board (any pattern): `artuga calibrate`'s report
/// (the images named `names`), with the camera, and the warnings (one line per skipped view).
#[pyfunction]
#[pyo3(signature = (images, names, board_name, board_text, model, order))]
fn calibrate<'py>(
    py: Python<'py>,
    images: &Bound<'py, PyList>,
    names: Vec<String>,
    board_name: &str,
    board_text: &str,
    model: &str,
    order: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>, Vec<String>)> {
    use artuga::estimation::calibrate;
    let board = board_of(board_name, board_text)?;
    let model = calibrate::Model::parse(model).map_err(raise)?;
    let frames: Vec<Frame<'py>> = images
        .iter()
        .enumerate()
        .map(|(i, image)| frame(&image, order).map_err(|e| invalid(&format!("images[{i}]"), e)))
        .collect::<PyResult<_>>()?;
    let grays: Vec<Gray8> = frames
        .iter()
        .map(|f| f.with_gray(py, |g| g.to_gray8()))
        .collect();
    let mut warnings = Vec::new();
    let result = py.detach(|| {
        let (views, (width, height)) = calibrate::views_of(
            &board,
            names.iter().cloned().zip(grays.into_iter().map(Ok)),
            |line| warnings.push(line),
        )?;
        let result = calibrate::calibrate_board(&board, &views, width, height, model)?;
        let coverage = calibrate::coverage_fraction(&views, width, height);
        let report =
            calibrate::report::CalibrationReport::of(&result, &board, &names, &views, coverage);
        Ok::<_, Error>((report, result.camera))
    });
    let (report, camera) = result.map_err(raise)?;
    Ok((to_python(py, &report)?, camera_dict(py, &camera)?, warnings))
}

/// The named cloud columns an array's last axis holds, in order.
const CLOUD_COLUMNS: [&str; 6] = ["x", "y", "z", "intensity", "ring", "reflectivity"];

/// A point cloud from an (N, K) or organised (H, W, K) float array whose columns are `fields`
/// (x, y, z and intensity required; ring and reflectivity optional).
fn cloud_of(
    points: &Bound<'_, PyAny>,
    fields: &[String],
) -> PyResult<artuga::formats::cloud::PointCloud> {
    use artuga::formats::cloud::{CloudPoint, Fields, PointCloud};
    let column = |name: &str| fields.iter().position(|f| f == name);
    for f in fields {
        if !CLOUD_COLUMNS.contains(&f.as_str()) {
            return Err(invalid(
                "fields",
                format!("'{f}'; allowed: {}", CLOUD_COLUMNS.join(", ")),
            ));
        }
    }
    let [x, y, z, i] = ["x", "y", "z", "intensity"].map(column);
    let (Some(x), Some(y), Some(z), Some(i)) = (x, y, z, i) else {
        return Err(invalid(
            "fields",
            format!("{fields:?} lacks one of x, y, z, intensity"),
        ));
    };
    let (ring, reflectivity) = (column("ring"), column("reflectivity"));
    let array = points.cast::<numpy::PyUntypedArray>().map_err(|_| {
        invalid(
            "points",
            "not a NumPy array; allowed: (N, K) or (H, W, K) float32 or float64",
        )
    })?;
    let shape = array.shape().to_vec();
    let values: Vec<f64> = if let Ok(a) = points.extract::<numpy::PyReadonlyArrayDyn<'_, f64>>() {
        a.as_array().iter().copied().collect()
    } else if let Ok(a) = points.extract::<numpy::PyReadonlyArrayDyn<'_, f32>>() {
        a.as_array().iter().map(|&v| f64::from(v)).collect()
    } else {
        return Err(invalid(
            "points",
            format!(
                "dtype {}; allowed: float32 or float64",
                array.dtype().str()?
            ),
        ));
    };
    let (width, height, k) = match shape[..] {
        [n, k] => (n, 1, k),
        [h, w, k] => (w, h, k),
        _ => {
            return Err(invalid(
                "points",
                format!(
                    "shape {}; allowed: (N, K) or organised (H, W, K)",
                    shape_text(&shape)
                ),
            ));
        }
    };
    if k != fields.len() {
        return Err(invalid(
            "points",
            format!(
                "{k} columns but fields names {} ({})",
                fields.len(),
                fields.join(", ")
            ),
        ));
    }
    let cloud_points: Vec<CloudPoint> = values
        .chunks_exact(k.max(1))
        .map(|row| CloudPoint {
            position: [row[x] as f32, row[y] as f32, row[z] as f32],
            intensity: row[i] as f32,
            ring: ring.map_or(0, |r| row[r].clamp(0.0, f64::from(u16::MAX)) as u16),
            reflectivity: reflectivity.map_or(0, |r| row[r].clamp(0.0, f64::from(u16::MAX)) as u16),
        })
        .collect();
    Ok(PointCloud {
        points: cloud_points,
        width,
        height,
        fields: Fields {
            ring: ring.is_some(),
            reflectivity: reflectivity.is_some(),
        },
    })
}

/// The ArTuga in a point cloud, as `artuga lidar detect --json`'s `detections`.
#[pyfunction]
#[pyo3(signature = (points, fields, dictionary, length_m, min_intensity, sensor, columns, seed))]
#[allow(clippy::too_many_arguments)]
fn lidar_detect<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    fields: Vec<String>,
    dictionary: &str,
    length_m: f64,
    min_intensity: Option<f32>,
    sensor: Option<&str>,
    columns: Option<usize>,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    use artuga::sensing::lidar::{LidarConfig, LidarDetector, report::LidarDetectionReport};
    let dictionary = artuga::model::dictionary::resolve(dictionary).map_err(|e| raise(e.into()))?;
    let sensor = artuga::model::lidar_sensors::chosen(sensor, columns, ("sensor", "columns"))
        .map_err(|(field, message)| invalid(field, message))?;
    let config = LidarConfig {
        side_m: length_m,
        min_intensity,
        seed,
        sensor,
        ..LidarConfig::default()
    };
    let detector = LidarDetector::new(&dictionary, config).map_err(|e| raise(e.into()))?;
    let cloud = cloud_of(points, &fields)?;
    let found = py.detach(|| detector.detect(&cloud)).map_err(|source| {
        raise(Error::LidarCloud {
            cloud: "points".into(),
            source,
        })
    })?;
    let reports: Vec<LidarDetectionReport> = found.iter().map(LidarDetectionReport::from).collect();
    to_python(py, &reports)
}

/// Fuses `input` (what `artuga fuse` reads: one entry or a list, as JSON text) with `weights`
/// ("paper", "table1", or a weights file's JSON text named `weights_name`): the fused report,
/// or a list of them.
#[pyfunction]
#[pyo3(signature = (input, weights, weights_name))]
fn fuse<'py>(
    py: Python<'py>,
    input: &str,
    weights: &str,
    weights_name: &str,
) -> PyResult<Bound<'py, PyAny>> {
    use artuga::estimation::fusion::{FusedReport, Weights, for_each_input, fuse};
    let weights = match weights {
        "paper" => Weights::paper(),
        "table1" => Weights::Equation3(Weights::paper_table()),
        text => Weights::parse_file(weights_name, text).map_err(raise)?,
    };
    let mut reports = Vec::new();
    let single = for_each_input("input", input.as_bytes(), |_, estimates| {
        reports.push(FusedReport::from(fuse(&estimates, &weights)?.as_ref()));
        Ok(())
    })
    .map_err(raise)?;
    if single {
        to_python(py, &reports[0])
    } else {
        to_python(py, &reports)
    }
}

/// `artuga make`: the design named `design` from its parameters (a dict with a template's
/// keys) into `out` (default `out/<the design's folder>`); the paths written, relative to it,
/// and the folder.
#[pyfunction]
#[pyo3(signature = (design, params, out, force))]
fn make<'py>(
    py: Python<'py>,
    design: &str,
    params: &Bound<'py, PyAny>,
    out: Option<std::path::PathBuf>,
    force: bool,
) -> PyResult<(Vec<String>, std::path::PathBuf)> {
    use artuga::designs::template::DesignKind;
    let kind = DesignKind::from_name(design).ok_or_else(|| {
        let names: Vec<&str> = DesignKind::NAMES.iter().map(|(n, _)| *n).collect();
        invalid(
            "design",
            format!("'{design}'; allowed: {}", names.join(", ")),
        )
    })?;
    let params = from_python(params)?;
    py.detach(|| {
        let (made, folder) = artuga::designs::make_from_value(kind, "make", params)?;
        let files = made.files()?;
        let dir = out.unwrap_or_else(|| std::path::Path::new("out").join(folder));
        artuga::output::write_all(&dir, &files, force)?;
        Ok((files.iter().map(|f| f.path.clone()).collect(), dir))
    })
    .map_err(raise)
}

/// A scene (visual or thermal) from a dict with its template keys (kebab-case).
fn scene_of<T: serde::de::DeserializeOwned + Default>(
    scene: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<T>> {
    let Some(scene) = scene else { return Ok(None) };
    serde_path_to_error::deserialize(from_python(scene)?)
        .map(Some)
        .map_err(|e| invalid(&format!("scene.{}", e.path()), e.into_inner()))
}

/// `artuga render visual|thermal` of a printed marker or the ArTuga kit (`kit`) of
/// `dictionary`, `id`, `size`: the image as a NumPy array (uint8 gray, uint8 RGB for a colour
/// palette, uint16 kelvin × 100 radiometric) and the truth (`<name>.truth.json`'s content).
#[pyfunction]
#[pyo3(signature = (modality, dictionary, id, size, kit, camera, distance, offset, turn, scene, blur, noise, illumination, clutter, seed))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    modality: &str,
    dictionary: String,
    id: usize,
    size: String,
    kit: bool,
    camera: Option<&Bound<'py, PyAny>>,
    distance: f64,
    offset: (f64, f64),
    turn: (f64, f64, f64),
    scene: Option<&Bound<'py, PyAny>>,
    blur: Option<f64>,
    noise: Option<f64>,
    illumination: Option<f64>,
    clutter: Option<u32>,
    seed: u64,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    use artuga::model::camera::CameraFromTarget;
    use artuga::model::target::Target;
    use artuga::simulation::render::thermal::{ThermalImage, ThermalScene};
    use artuga::simulation::render::visual::VisualScene;
    use artuga::simulation::render::{KitTarget, Renderer};
    use numpy::IntoPyArray;
    let thermal = match modality {
        "visual" => false,
        "thermal" => true,
        other => {
            return Err(invalid(
                "modality",
                format!(
                    "'{other}'; allowed: visual, thermal (LiDAR scans: the CLI's render lidar)"
                ),
            ));
        }
    };
    if !(distance.is_finite() && distance > 0.0) {
        return Err(invalid(
            "distance",
            format!("{distance} m must be a positive distance in metres"),
        ));
    }
    let camera = match camera {
        Some(c) => camera_of(c)?,
        None if thermal => Camera::thermal_preset(),
        None => Camera::visual_preset(),
    };
    let params = artuga::designs::artuga::ArtugaParams {
        dict: dictionary,
        id,
        size,
        ..Default::default()
    };
    let pose = CameraFromTarget::frontal(offset.0, offset.1, distance).rotated_in_target(
        nalgebra::UnitQuaternion::from_euler_angles(
            turn.1.to_radians(),
            turn.0.to_radians(),
            turn.2.to_radians(),
        ),
    );
    let visual_scene: Option<VisualScene> = if thermal { None } else { scene_of(scene)? };
    let thermal_scene: Option<ThermalScene> = if thermal { scene_of(scene)? } else { None };
    if thermal && (illumination.is_some() || clutter.is_some()) {
        return Err(invalid(
            "illumination",
            "illumination and clutter are the visual scene's; allowed for thermal: blur, noise (NETD, K)",
        ));
    }
    let rendered = py.detach(|| -> Result<_, String> {
        let renderer = Renderer::new(camera).map_err(|e| format!("camera: {e}"))?;
        let target: Box<dyn Target> = if kit {
            Box::new(KitTarget::new(
                &artuga::designs::artuga::Kit::new(&params).map_err(|e| e.to_string())?,
            ))
        } else {
            Box::new(params.marker().map_err(|e| e.to_string())?)
        };
        if thermal {
            let mut scene = match thermal_scene {
                Some(s) => s,
                None if kit => ThermalScene::for_stack(
                    &artuga::designs::artuga::Stack::new(&params).map_err(|e| e.to_string())?,
                    params.ambient_temperature,
                ),
                None => ThermalScene::default(),
            };
            if let Some(b) = blur {
                scene.blur_sigma_px = b;
            }
            if let Some(n) = noise {
                scene.netd_k = n;
            }
            let (image, truth) = renderer
                .thermal(target.as_ref(), &pose, &scene, seed)
                .map_err(|e| format!("scene: {e}"))?;
            Ok((Err(image), truth.to_json()))
        } else {
            let mut scene = visual_scene.unwrap_or_default();
            scene.blur_sigma_px = blur.unwrap_or(scene.blur_sigma_px);
            scene.noise_sigma = noise.unwrap_or(scene.noise_sigma);
            scene.illumination = illumination.unwrap_or(scene.illumination);
            scene.clutter = clutter.unwrap_or(scene.clutter);
            let (image, truth) = renderer
                .visual(target.as_ref(), &pose, &scene, seed)
                .map_err(|e| format!("scene: {e}"))?;
            Ok((Ok(image), truth.to_json()))
        }
    });
    let (image, truth) = rendered.map_err(PyValueError::new_err)?;
    let shape2 = |w: u32, h: u32| [h as usize, w as usize];
    let array = match image {
        Ok(g) | Err(ThermalImage::Display(g)) => g
            .data
            .into_pyarray(py)
            .reshape(shape2(g.width, g.height))?
            .into_any(),
        Err(ThermalImage::Colour(c)) => c
            .data
            .into_pyarray(py)
            .reshape([c.height as usize, c.width as usize, 3])?
            .into_any(),
        Err(ThermalImage::Radiometric(r)) => r
            .data
            .into_pyarray(py)
            .reshape(shape2(r.width, r.height))?
            .into_any(),
    };
    Ok((array, to_python(py, &truth)?))
}

/// An image file as `artuga detect` reads it: 8-bit gray (colour to BT.601 luma, 16-bit
/// stretched), as a 2-D uint8 array.
#[pyfunction]
fn read_gray<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyAny>> {
    use numpy::IntoPyArray;
    if let Err(e) = std::fs::File::open(&path) {
        return Err(PyOSError::new_err(format!("{}: {e}", path.display())));
    }
    let g = artuga::formats::image::read_gray(&path).map_err(|e| raise(e.into()))?;
    Ok(g.data
        .into_pyarray(py)
        .reshape([g.height as usize, g.width as usize])?
        .into_any())
}

/// The dictionary names built in.
#[pyfunction]
fn dictionaries() -> Vec<String> {
    artuga::model::dictionary::BUILTIN_NAMES
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// The native module.
#[pymodule]
fn _artuga(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Detector>()?;
    m.add_function(wrap_pyfunction!(length_m, m)?)?;
    m.add_function(wrap_pyfunction!(parse_camera, m)?)?;
    m.add_function(wrap_pyfunction!(camera_text, m)?)?;
    m.add_function(wrap_pyfunction!(write_file, m)?)?;
    m.add_function(wrap_pyfunction!(ros_camera_name, m)?)?;
    m.add_function(wrap_pyfunction!(detect_board, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(lidar_detect, m)?)?;
    m.add_function(wrap_pyfunction!(fuse, m)?)?;
    m.add_function(wrap_pyfunction!(make, m)?)?;
    m.add_function(wrap_pyfunction!(dictionaries, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(read_gray, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

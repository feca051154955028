//! A calibrated camera: pinhole intrinsics plus Brown–Conrady lens distortion, exactly OpenCV's
//! model, and the pose of a target in the camera frame.
//!
//! **Model** (OpenCV `calib3d`, after Brown 1966 and Conrady 1919): a point (X, Y, Z) of the
//! camera frame projects to the *normalised* coordinates x = X/Z, y = Y/Z; distortion moves them
//! to
//!
//! ```text
//! r² = x² + y²,  radial = 1 + k1 r² + k2 r⁴ + k3 r⁶
//! x_d = x · radial + 2 p1 x y + p2 (r² + 2 x²)
//! y_d = y · radial + p1 (r² + 2 y²) + 2 p2 x y
//! ```
//!
//! and the pixel is u = fx · x_d + cx, v = fy · y_d + cy. The inverse ([`Camera::undistort`]) is
//! Newton's method on that map (bounded iterations), as precise as the arithmetic for realistic
//! lenses.
//!
//! **Conventions.** Camera frame: OpenCV's — x right, y down, z forward (the optical axis),
//! metres. Pixels: OpenCV's — integer coordinates at pixel *centres*, x right, y down, so the
//! image spans u ∈ [−0.5, width − 0.5]. Transforms: `M_{a,b}` maps frame b into frame a;
//! [`CameraFromTarget`] is M_{camera,target}.
//!
//! **Files.** [`crate::formats::camera_file`] reads OpenCV FileStorage YAML (`camera_matrix` and
//! `distortion_coefficients` as `!!opencv-matrix`, `image_width`, `image_height`, as
//! `calibrateCamera` samples write them) and ROS `camera_info` YAML (`camera_matrix: {rows, cols,
//! data}`, `distortion_model: plumb_bob`). Both are parsed by one small reader of the YAML subset
//! these files use (block mappings, flow sequences, tags, comments), because OpenCV's `%YAML:1.0`
//! header is not valid YAML 1.2 for general-purpose parsers.

use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector3};
use thiserror::Error;

/// Most Newton iterations [`Camera::undistort`] takes.
pub const UNDISTORT_MAX_ITERATIONS: usize = 40;

/// Why a camera could not be built or read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CameraError {
    /// A parameter is outside what the model allows.
    #[error("{field}: {value} is out of range; allowed {allowed}")]
    Invalid {
        /// The parameter (`fx`, `width`, `k1`, `hfov`, …).
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A line of a camera file is malformed or holds a refused value.
    #[error("{source_name}: line {line}: {reason}")]
    Syntax {
        /// The file being read.
        source_name: String,
        /// 1-based line.
        line: usize,
        /// What is wrong (naming the key) and what is allowed.
        reason: String,
    },
    /// A camera file lacks a key it needs.
    #[error("{source_name}: missing key '{key}'; {hint}")]
    Missing {
        /// The file being read.
        source_name: String,
        /// The missing key.
        key: String,
        /// What the key holds.
        hint: String,
    },
}

/// A pinhole camera with OpenCV's Brown–Conrady distortion.
///
/// Pixels follow OpenCV's convention (integer coordinates at pixel centres, x right, y down); the
/// camera frame is OpenCV's (x right, y down, z forward, metres). `distortion` is
/// `[k1, k2, p1, p2, k3]` in OpenCV's order. Construct with [`Camera::new`] (validated) or a
/// preset; the fields are public for reading, and a hand-built invalid camera never panics, it
/// only projects to non-finite pixels.
///
/// ```
/// use artuga::model::camera::Camera;
/// let camera = Camera::visual_preset();
/// assert_eq!((camera.width, camera.height), (1440, 1080));
/// let p = camera.project(&nalgebra::Point3::new(0.0, 0.0, 2.0)).unwrap();
/// assert_eq!((p.x, p.y), (camera.cx, camera.cy));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Focal length along x (px).
    pub fx: f64,
    /// Focal length along y (px).
    pub fy: f64,
    /// Principal point x (px, OpenCV's pixel convention).
    pub cx: f64,
    /// Principal point y (px, OpenCV's pixel convention).
    pub cy: f64,
    /// Distortion `[k1, k2, p1, p2, k3]` (OpenCV's order; all zero for an ideal lens).
    pub distortion: [f64; 5],
}

fn invalid(field: &'static str, value: f64, allowed: &'static str) -> CameraError {
    CameraError::Invalid {
        field,
        value,
        allowed,
    }
}

pub(crate) const DISTORTION_NAMES: [&str; 5] = ["k1", "k2", "p1", "p2", "k3"];

impl Camera {
    /// A validated camera: `width`, `height` ≥ 1; `fx`, `fy` finite and > 0; `cx`, `cy` and
    /// every distortion coefficient finite.
    ///
    /// ```
    /// use artuga::model::camera::Camera;
    /// let c = Camera::new(640, 480, 628.2, 628.2, 324.1, 260.9, [0.1, -0.2, 0.0, 0.0, 0.0]).unwrap();
    /// assert_eq!(c.width, 640);
    /// let e = Camera::new(640, 480, -1.0, 628.2, 324.1, 260.9, [0.0; 5]).unwrap_err();
    /// assert_eq!(e.to_string(), "fx: -1 is out of range; allowed a finite focal length > 0 px");
    /// ```
    pub fn new(
        width: u32,
        height: u32,
        fx: f64,
        fy: f64,
        cx: f64,
        cy: f64,
        distortion: [f64; 5],
    ) -> Result<Camera, CameraError> {
        let camera = Camera {
            width,
            height,
            fx,
            fy,
            cx,
            cy,
            distortion,
        };
        camera.validate()?;
        Ok(camera)
    }

    /// Checks the invariants [`Camera::new`] enforces.
    pub fn validate(&self) -> Result<(), CameraError> {
        if self.width == 0 {
            return Err(invalid("width", 0.0, "≥ 1 px"));
        }
        if self.height == 0 {
            return Err(invalid("height", 0.0, "≥ 1 px"));
        }
        for (field, value) in [("fx", self.fx), ("fy", self.fy)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(field, value, "a finite focal length > 0 px"));
            }
        }
        for (field, value) in [("cx", self.cx), ("cy", self.cy)] {
            if !value.is_finite() {
                return Err(invalid(field, value, "a finite principal point (px)"));
            }
        }
        for (field, value) in DISTORTION_NAMES.iter().zip(self.distortion) {
            if !value.is_finite() {
                return Err(invalid(field, value, "a finite distortion coefficient"));
            }
        }
        Ok(())
    }

    /// An ideal camera (no distortion, square pixels) of `hfov_deg` horizontal field of view
    /// across the full image width: fx = fy = (width / 2) / tan(hfov / 2), principal point at the
    /// image centre, cx = (width − 1) / 2, cy = (height − 1) / 2. `hfov_deg` ∈ (0, 180).
    ///
    /// ```
    /// let c = artuga::model::camera::Camera::from_hfov(1440, 1080, 45.0).unwrap();
    /// assert!((c.fx - 1738.2).abs() < 0.1 && c.cx == 719.5 && c.cy == 539.5);
    /// ```
    pub fn from_hfov(width: u32, height: u32, hfov_deg: f64) -> Result<Camera, CameraError> {
        if !(hfov_deg.is_finite() && hfov_deg > 0.0 && hfov_deg < 180.0) {
            return Err(invalid(
                "hfov",
                hfov_deg,
                "a horizontal field of view in (0, 180) degrees",
            ));
        }
        let camera = Camera::ideal(width, height, hfov_deg);
        camera.validate()?;
        Ok(camera)
    }

    fn ideal(width: u32, height: u32, hfov_deg: f64) -> Camera {
        let f = (f64::from(width) / 2.0) / (hfov_deg.to_radians() / 2.0).tan();
        Camera {
            width,
            height,
            fx: f,
            fy: f,
            cx: (f64::from(width) - 1.0) / 2.0,
            cy: (f64::from(height) - 1.0) / 2.0,
            distortion: [0.0; 5],
        }
    }

    /// The ArTuga paper's visual camera (The Imaging Source DFM 37UX273-ML, see SENSORS.md):
    /// 1440 × 1080, 45° horizontal field of view, no distortion (fx = fy ≈ 1738.2 px).
    pub fn visual_preset() -> Camera {
        Camera::ideal(1440, 1080, 45.0)
    }

    /// The ArTuga paper's thermal camera (FLIR Boson 640, see SENSORS.md): 640 × 512, 50°
    /// horizontal field of view, no distortion (fx = fy ≈ 686.2 px).
    pub fn thermal_preset() -> Camera {
        Camera::ideal(640, 512, 50.0)
    }

    /// Whether every distortion coefficient is zero.
    pub fn is_ideal(&self) -> bool {
        self.distortion.iter().all(|&k| k == 0.0)
    }

    /// The pixel of a point in the camera frame (x right, y down, z forward, metres), with
    /// distortion; `None` when the point is not in front of the camera (z ≤ 0) or not finite.
    /// Points far outside the field of view go where the polynomial takes them (the model is not
    /// monotonic there); callers check that the pixel is in the image.
    pub fn project(&self, p: &Point3<f64>) -> Option<Point2<f64>> {
        if p.z <= 0.0 || !p.x.is_finite() || !p.y.is_finite() || !p.z.is_finite() {
            return None;
        }
        let (xd, yd) = self.distort(p.x / p.z, p.y / p.z);
        Some(Point2::new(self.fx * xd + self.cx, self.fy * yd + self.cy))
    }

    /// Normalised undistorted coordinates → normalised distorted coordinates (the model in the
    /// module doc).
    pub fn distort(&self, xn: f64, yn: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let r2 = xn * xn + yn * yn;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        (
            xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn),
            yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn,
        )
    }

    /// The Jacobian ∂(x_d, y_d)/∂(x, y) of [`Camera::distort`], as (dxx, dxy, dyx, dyy).
    fn distort_jacobian(&self, x: f64, y: f64) -> (f64, f64, f64, f64) {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let d_radial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
        let cross = 2.0 * x * y * d_radial + 2.0 * p1 * x + 2.0 * p2 * y;
        (
            radial + 2.0 * x * x * d_radial + 2.0 * p1 * y + 6.0 * p2 * x,
            cross,
            cross,
            radial + 2.0 * y * y * d_radial + 6.0 * p1 * y + 2.0 * p2 * x,
        )
    }

    /// Normalised distorted coordinates → normalised undistorted coordinates: the inverse of
    /// [`Camera::distort`] by Newton's method from (xd, yd), at most
    /// [`UNDISTORT_MAX_ITERATIONS`] steps, stopping when the residual is below 1e-15. It
    /// converges wherever the lens map is invertible (every realistic lens over its image);
    /// where it is not, the iterate with the smallest residual is returned. Non-finite input
    /// comes back unchanged.
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        if self.is_ideal() || !xd.is_finite() || !yd.is_finite() {
            return (xd, yd);
        }
        let (mut x, mut y) = (xd, yd);
        let mut best = (x, y, f64::INFINITY);
        for _ in 0..UNDISTORT_MAX_ITERATIONS {
            let (dx, dy) = self.distort(x, y);
            let (ex, ey) = (dx - xd, dy - yd);
            let residual = ex.abs().max(ey.abs());
            if !residual.is_finite() {
                break;
            }
            if residual < best.2 {
                best = (x, y, residual);
            }
            if residual < 1e-15 {
                break;
            }
            let (a, b, c, d) = self.distort_jacobian(x, y);
            let det = a * d - b * c;
            if !det.is_finite() || det.abs() < 1e-12 {
                break;
            }
            x -= (d * ex - b * ey) / det;
            y -= (a * ey - c * ex) / det;
        }
        (best.0, best.1)
    }

    /// The undistorted normalised coordinates (x/z, y/z of the ray) of a pixel.
    pub fn pixel_to_normalized(&self, px: Point2<f64>) -> Point2<f64> {
        let (x, y) = self.undistort((px.x - self.cx) / self.fx, (px.y - self.cy) / self.fy);
        Point2::new(x, y)
    }
}

/// The pose of a target in the camera frame: M_{camera,target}, so that
/// X_camera = M_{camera,target} · X_target.
///
/// The *target frame* is the marker frame of [`crate::model::marker`] in metres: origin at the target
/// centre, x right, y up as printed, z out of the face (towards a camera that sees it). The
/// *camera frame* is OpenCV's: x right, y down, z forward. A target seen frontally, upright,
/// therefore has the rotation diag(1, −1, −1) ([`CameraFromTarget::frontal`]). The rotation and
/// translation are OpenCV's `rvec`/`tvec` of `solvePnP` for the same object points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFromTarget(pub Isometry3<f64>);

impl CameraFromTarget {
    /// The target upright and facing the camera (its z axis along the camera's −z), its centre
    /// at (`x_m`, `y_m`, `z_m`) in the camera frame.
    ///
    /// ```
    /// use artuga::model::camera::CameraFromTarget;
    /// let pose = CameraFromTarget::frontal(0.0, 0.0, 2.0);
    /// let top_left = pose.transform_point(&nalgebra::Point3::new(-0.1, 0.1, 0.0));
    /// assert!((top_left - nalgebra::Point3::new(-0.1, -0.1, 2.0)).norm() < 1e-12); // y down
    /// ```
    pub fn frontal(x_m: f64, y_m: f64, z_m: f64) -> CameraFromTarget {
        let flip = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        CameraFromTarget(Isometry3::from_parts(
            Translation3::new(x_m, y_m, z_m),
            flip,
        ))
    }

    /// The same pose with the target turned about its own centre by `rotation`, expressed in
    /// the target frame (M_{camera,target} · R): e.g. a rotation about the target's x axis
    /// tilts its top edge away from or towards the camera.
    pub fn rotated_in_target(self, rotation: UnitQuaternion<f64>) -> CameraFromTarget {
        CameraFromTarget(self.0 * Isometry3::from_parts(Translation3::identity(), rotation))
    }

    /// From OpenCV's `rvec` (axis × angle, radians) and `tvec` (metres).
    pub fn from_rvec_tvec(rvec: Vector3<f64>, tvec: Vector3<f64>) -> CameraFromTarget {
        CameraFromTarget(Isometry3::from_parts(
            Translation3::from(tvec),
            UnitQuaternion::from_scaled_axis(rvec),
        ))
    }

    /// OpenCV's `rvec`: the rotation as axis × angle (radians, angle ∈ [0, π]).
    pub fn rvec(&self) -> Vector3<f64> {
        self.0.rotation.scaled_axis()
    }

    /// OpenCV's `tvec`: the target origin in the camera frame (metres).
    pub fn tvec(&self) -> Vector3<f64> {
        self.0.translation.vector
    }

    /// A point of the target frame in the camera frame.
    pub fn transform_point(&self, p: &Point3<f64>) -> Point3<f64> {
        self.0.transform_point(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The ubiquity_fiducials (ROS aruco_detect test) camera.
    fn realistic() -> Camera {
        crate::formats::camera_file::parse(
            "ubiquity_camera.yml",
            include_str!("../../tests/data/ubiquity_camera.yml"),
        )
        .unwrap()
    }

    /// OpenCV's ChArUco tutorial camera: strong k3 (digits as in the file).
    #[allow(clippy::excessive_precision)]
    fn charuco() -> Camera {
        Camera::new(
            640,
            480,
            452.51072219637672,
            456.76707935146891,
            317.70297317353277,
            277.75155919135995,
            [
                0.12136925618707872,
                -1.0854664722560681,
                0.00011786843796668460,
                -0.00046240686046485508,
                2.9542589406810080,
            ],
        )
        .unwrap()
    }

    #[test]
    fn undistort_inverts_distort_over_the_whole_image() {
        for camera in [realistic(), charuco()] {
            let mut worst: f64 = 0.0;
            let (w, h) = (f64::from(camera.width), f64::from(camera.height));
            let steps = 64;
            for j in 0..=steps {
                for i in 0..=steps {
                    let u = -0.5 + w * f64::from(i) / f64::from(steps);
                    let v = -0.5 + h * f64::from(j) / f64::from(steps);
                    let xd = (u - camera.cx) / camera.fx;
                    let yd = (v - camera.cy) / camera.fy;
                    let (x, y) = camera.undistort(xd, yd);
                    let (rx, ry) = camera.distort(x, y);
                    worst = worst.max((rx - xd).abs()).max((ry - yd).abs());
                    // And the other way round, from the undistorted point.
                    let (ux, uy) = camera.undistort(rx, ry);
                    worst = worst.max((ux - x).abs()).max((uy - y).abs());
                }
            }
            assert!(worst < 1e-12, "worst round-trip error {worst}");
        }
    }

    #[test]
    fn project_matches_a_hand_computation() {
        let camera = realistic();
        let p = Point3::new(0.3, -0.2, 1.5);
        let (x, y) = (0.2, -0.2 / 1.5);
        let [k1, k2, p1, p2, _] = camera.distortion;
        let r2 = x * x + y * y;
        let radial = 1.0 + k1 * r2 + k2 * r2 * r2;
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        let expected = Point2::new(camera.fx * xd + camera.cx, camera.fy * yd + camera.cy);
        let got = camera.project(&p).unwrap();
        assert!((got - expected).norm() < 1e-9, "{got} vs {expected}");
        // The image centre in numbers: x = 0.2 → 0.2 · 1.0053… ≈ 0.201 → u ≈ 858.
        assert!((got.x - 858.0).abs() < 2.0);
        assert!(camera.project(&Point3::new(0.0, 0.0, 0.0)).is_none());
        assert!(camera.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
        assert!(camera.project(&Point3::new(f64::NAN, 0.0, 1.0)).is_none());
    }

    #[test]
    fn pixel_to_normalized_inverts_project() {
        let camera = charuco();
        let p = Point3::new(-0.21, 0.17, 0.6);
        let px = camera.project(&p).unwrap();
        let n = camera.pixel_to_normalized(px);
        assert!((n.x - p.x / p.z).abs() < 1e-12 && (n.y - p.y / p.z).abs() < 1e-12);
    }

    #[test]
    fn presets_follow_the_sensor_table() {
        let v = Camera::visual_preset();
        assert_eq!((v.width, v.height, v.cx, v.cy), (1440, 1080, 719.5, 539.5));
        assert!((v.fx - 1738.23).abs() < 0.01 && v.fx == v.fy);
        let t = Camera::thermal_preset();
        assert_eq!((t.width, t.height, t.cx, t.cy), (640, 512, 319.5, 255.5));
        assert!((t.fx - 686.24).abs() < 0.01);
        assert!(Camera::from_hfov(640, 480, 180.0).is_err());
        assert!(Camera::from_hfov(640, 480, f64::NAN).is_err());
        assert!(Camera::from_hfov(0, 480, 60.0).is_err());
    }

    #[test]
    fn new_refuses_bad_values_naming_the_field() {
        let e = |r: Result<Camera, CameraError>| r.unwrap_err().to_string();
        assert!(e(Camera::new(0, 1, 1.0, 1.0, 0.0, 0.0, [0.0; 5])).starts_with("width:"));
        assert!(e(Camera::new(1, 1, 1.0, f64::NAN, 0.0, 0.0, [0.0; 5])).starts_with("fy: NaN"));
        assert!(e(Camera::new(1, 1, 1.0, 1.0, f64::INFINITY, 0.0, [0.0; 5])).starts_with("cx:"));
        let mut d = [0.0; 5];
        d[4] = f64::NAN;
        assert!(e(Camera::new(1, 1, 1.0, 1.0, 0.0, 0.0, d)).starts_with("k3:"));
    }

    #[test]
    fn yaml_round_trips_exactly_in_both_layouts() {
        for camera in [realistic(), charuco(), Camera::visual_preset()] {
            let opencv = crate::formats::camera_file::parse(
                "c.yml",
                &crate::formats::camera_file::to_opencv_yaml(&camera),
            )
            .unwrap();
            assert_eq!(opencv, camera);
            let ros = crate::formats::camera_file::parse(
                "c.yaml",
                &crate::formats::camera_file::to_ros_yaml(&camera, "my \"cam\""),
            )
            .unwrap();
            assert_eq!(ros, camera);
        }
    }

    #[test]
    fn yaml_errors_name_the_file_line_and_key() {
        let good = crate::formats::camera_file::to_ros_yaml(&Camera::visual_preset(), "cam");
        let cases = [
            (
                good.replace("data: [1738", "data: [-1738"),
                "line 7: camera_matrix: fx = -1738.",
            ),
            (
                good.replace("data: [1738", "data: [.nan, 1738"),
                "line 7: camera_matrix: rows × cols = 3 × 3 but data has 10 numbers",
            ),
            (
                good.replace("719.5, 0.0", "719.5x, 0.0"),
                "line 7: camera_matrix: '719.5x' is not a number",
            ),
            (
                good.replace("image_width: 1440\n", ""),
                "missing key 'image_width'",
            ),
            (
                good.replace("plumb_bob", "equidistant"),
                "line 8: distortion_model: 'equidistant' is not supported",
            ),
            (
                good.replace("image_height: 1080", "image_height: -3"),
                "line 2: image_height: '-3' is not a whole number",
            ),
            (
                good.replacen("  data: [1738", "data: [1738", 1),
                "line 4: camera_matrix: missing 'data'",
            ),
            (
                good.replace("1.0]\ndistortion_model", "1.0\ndistortion_model"),
                "line 7: camera_matrix: data: '[' is never closed by ']'",
            ),
            (
                good.replace("camera_name", "image_width"),
                "line 3: image_width: duplicate key",
            ),
            (
                good.replace(
                    "0.0, 0.0, 1.0]\ndistortion_model",
                    "0.0, 0.5, 1.0]\ndistortion_model",
                ),
                "line 7: camera_matrix: row 3 must be [0 0 1], found 0.5",
            ),
        ];
        for (text, expected) in cases {
            let message = crate::formats::camera_file::parse("cam.yaml", &text)
                .unwrap_err()
                .to_string();
            assert!(message.starts_with("cam.yaml: "), "{message}");
            assert!(message.contains(expected), "{message:?} lacks {expected:?}");
            assert!(!message.contains('\n'), "one line: {message:?}");
        }
        let fx = format!("data: [{:?}", Camera::visual_preset().fx);
        let nan_fx = good.replacen(&fx, "data: [.NaN", 1);
        let message = crate::formats::camera_file::parse("cam.yaml", &nan_fx)
            .unwrap_err()
            .to_string();
        assert!(message.contains("fx = NaN"), "{message}");
    }

    #[test]
    fn higher_distortion_terms_must_be_zero() {
        let text = |d: &str| {
            format!(
                "image_width: 10\nimage_height: 10\ncamera_matrix:\n  data: [5, 0, 4.5, 0, 5, 4.5, 0, 0, 1]\ndistortion_coefficients:\n  data: [{d}]\n"
            )
        };
        let eight =
            crate::formats::camera_file::parse("c", &text("0.1, 0.2, 0.01, 0.02, 0.3, 0, 0, 0"))
                .unwrap();
        assert_eq!(eight.distortion, [0.1, 0.2, 0.01, 0.02, 0.3]);
        let four = crate::formats::camera_file::parse("c", &text("0.1, 0.2, 0.01, 0.02")).unwrap();
        assert_eq!(four.distortion, [0.1, 0.2, 0.01, 0.02, 0.0]);
        let e =
            crate::formats::camera_file::parse("c", &text("0, 0, 0, 0, 0, 0.5, 0, 0")).unwrap_err();
        assert!(e.to_string().contains("k4 = 0.5 is not supported"), "{e}");
        let e = crate::formats::camera_file::parse("c", &text("0, 0, 0")).unwrap_err();
        assert!(e.to_string().contains("allowed 4, 5, 8, 12 or 14"), "{e}");
    }

    #[test]
    fn ubiquity_camera_round_trips_through_both_layouts() {
        // ROS aruco_detect test camera (../shared/realdata/ubiquity_fiducials/groundtruth.json).
        let c = realistic();
        assert_eq!(
            crate::formats::camera_file::parse(
                "u.yml",
                &crate::formats::camera_file::to_opencv_yaml(&c)
            )
            .unwrap(),
            c
        );
        assert_eq!(
            crate::formats::camera_file::parse(
                "u.yaml",
                &crate::formats::camera_file::to_ros_yaml(&c, "ubiquity")
            )
            .unwrap(),
            c
        );
        // A corner of the image: the lens moves it by tens of pixels, and back exactly.
        let n = c.pixel_to_normalized(Point2::new(-0.5, -0.5));
        let back = c.project(&Point3::new(n.x, n.y, 1.0)).unwrap();
        assert!((back - Point2::new(-0.5, -0.5)).norm() < 1e-9);
        let ideal = Point2::new(c.fx * n.x + c.cx, c.fy * n.y + c.cy);
        assert!((ideal - Point2::new(-0.5, -0.5)).norm() > 10.0);
    }

    proptest! {
        #[test]
        fn undistort_is_the_inverse_of_distort(
            k1 in -0.4f64..0.4, k2 in -0.3f64..0.3, p1 in -0.01f64..0.01,
            p2 in -0.01f64..0.01, k3 in -0.1f64..0.1, x in -0.6f64..0.6, y in -0.45f64..0.45,
        ) {
            // Only where the lens is one-to-one: beyond the radius where the radial map
            // r (1 + k1 r² + k2 r⁴ + k3 r⁶) stops growing (strong barrel distortion folds
            // back), two points distort to one and no inverse exists. A margin of 0.2 on the
            // slope keeps the tangential terms (≤ 0.01) from folding it either.
            let r = x.hypot(y);
            let one_to_one = (0..=100).all(|i| {
                let s = (r * f64::from(i) / 100.0).powi(2);
                1.0 + 3.0 * k1 * s + 5.0 * k2 * s * s + 7.0 * k3 * s * s * s > 0.2
            });
            prop_assume!(one_to_one);
            let camera = Camera::new(1440, 1080, 1500.0, 1500.0, 719.5, 539.5, [k1, k2, p1, p2, k3]).unwrap();
            let (xd, yd) = camera.distort(x, y);
            let (ux, uy) = camera.undistort(xd, yd);
            prop_assert!((ux - x).abs() < 1e-9 && (uy - y).abs() < 1e-9, "{ux} {uy} vs {x} {y}");
        }

        #[test]
        fn pose_rvec_tvec_round_trip(
            rx in -3.0f64..3.0, ry in -3.0f64..3.0, rz in -3.0f64..3.0,
            tx in -5.0f64..5.0, ty in -5.0f64..5.0, tz in 0.1f64..10.0,
        ) {
            let pose = CameraFromTarget::from_rvec_tvec(Vector3::new(rx, ry, rz), Vector3::new(tx, ty, tz));
            let again = CameraFromTarget::from_rvec_tvec(pose.rvec(), pose.tvec());
            let p = Point3::new(0.3, -0.2, 0.1);
            prop_assert!((pose.transform_point(&p) - again.transform_point(&p)).norm() < 1e-9);
            let back = pose.0.inverse() * pose.transform_point(&p);
            prop_assert!((back - p).norm() < 1e-9);
        }

        #[test]
        fn parse_yaml_never_panics(text in "\\PC{0,300}") {
            let _ = crate::formats::camera_file::parse("f.yml", &text);
        }

        #[test]
        fn edited_camera_files_never_panic(
            which in 0usize..2, at in 0usize..900, len in 0usize..8,
            insert in "[0-9a-z:#\\[\\]{},.!\"' _\\n-]{0,8}",
        ) {
            let camera = Camera::visual_preset();
            let text = if which == 0 { crate::formats::camera_file::to_opencv_yaml(&camera) } else { crate::formats::camera_file::to_ros_yaml(&camera, "c") };
            let chars: Vec<char> = text.chars().collect();
            let at = at % (chars.len() + 1);
            let end = (at + len).min(chars.len());
            let edited: String = chars[..at].iter().chain(insert.chars().collect::<Vec<_>>().iter()).chain(chars[end..].iter()).collect();
            match crate::formats::camera_file::parse("f.yml", &edited) {
                Ok(c) => prop_assert!(c.validate().is_ok()),
                Err(e) => prop_assert!(!e.to_string().contains('\n')),
            }
            let _ = crate::formats::camera_file::parse_for_image("f.yml", &edited, 1440, 1080);
        }
    }
}

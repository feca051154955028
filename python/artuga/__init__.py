"""artuga: fiducial markers for day and night, from Python.

The detectors, calibration, fusion, the renderer and the fabrication generator of the
``artuga`` crate, on NumPy arrays. Every function calls the same library code as the CLI and
returns what its ``--json`` reports, as typed objects:

========================================  ==================================================
artuga                                    the tool Python users know
========================================  ==================================================
``Detector(dictionary).detect(image)``    ``cv2.aruco.ArucoDetector(dict).detectMarkers``,
                                          ``pupil_apriltags.Detector(families).detect``
``Detection.corners`` (4, 2) float64      ``corners[i][0]`` of ``detectMarkers`` (same order:
                                          top-left, top-right, bottom-right, bottom-left)
``Detection.pose.rvec`` / ``.tvec``       ``cv2.solvePnP(..., SOLVEPNP_IPPE_SQUARE)``
``Camera.K``, ``Camera.dist``             ``cameraMatrix``, ``distCoeffs`` (1, 5)
``Camera.read`` / ``Camera.write``        ``cv2.FileStorage`` camera files (and ROS
                                          camera_info YAML)
``detect_board(image, board)``            ``cv2.findCirclesGrid(..., CALIB_CB_ASYMMETRIC_GRID)``
``calibrate(images, board)``              ``cv2.calibrateCamera``
``lidar.detect(points)``                  (none: the ArTuga in a LiDAR cloud)
``fuse(visual=..., thermal=..., ...)``    (none: the ArTuga paper's late fusion)
``make(design, out=..., **params)``       ``cv2.aruco.generateImageMarker``, ``CharucoBoard``
                                          ``.generateImage``
``render(...)``                           (none: a synthetic frame with its ground truth)
========================================  ==================================================

Units and frames are the CLI's: metres, OpenCV's pixel convention (integer = pixel centre),
poses M_{camera,marker} as OpenCV's rvec/tvec. Bad values raise ``ValueError`` and files that
cannot be read or written ``OSError``, each with the CLI's one-line message. Detection releases
the GIL, so threads detect in parallel; every result is a plain picklable object, so frames can
be spread over ``concurrent.futures`` processes (see the README).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _artuga
from . import lidar

__all__ = [
    "Board",
    "BoardDetection",
    "Calibration",
    "Camera",
    "Detection",
    "Detector",
    "Fused",
    "Made",
    "Pose",
    "Solution",
    "calibrate",
    "detect_board",
    "dictionaries",
    "fuse",
    "lidar",
    "make",
    "read_gray",
    "render",
]

__version__: str = _artuga.__version__

PathLike = Union[str, "os.PathLike[str]"]
Length = Union[float, str]


def _length_m(length: Length) -> float:
    return _artuga.length_m(length)


def dictionaries() -> List[str]:
    """The built-in dictionary names (as ``artuga dict list``)."""
    return list(_artuga.dictionaries())


def read_gray(path: PathLike) -> np.ndarray:
    """An image file as ``artuga detect`` reads it: a 2-D uint8 array (colour to BT.601 luma,
    16-bit stretched). Like ``cv2.imread(path, cv2.IMREAD_GRAYSCALE)``."""
    return _artuga.read_gray(os.fspath(path))


@dataclass(frozen=True)
class Camera:
    """A pinhole camera with OpenCV's k1 k2 p1 p2 k3 distortion (pixels; OpenCV's pixel
    convention). ``K`` and ``dist`` are the ``cameraMatrix`` and ``distCoeffs`` OpenCV takes."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: Tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    @property
    def K(self) -> np.ndarray:  # noqa: N802 (OpenCV's name)
        """The 3 × 3 camera matrix."""
        return np.array(
            [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]], dtype=np.float64
        )

    @property
    def dist(self) -> np.ndarray:
        """The distortion coefficients, shape (1, 5) as ``cv2.calibrateCamera`` returns them."""
        return np.array([self.distortion], dtype=np.float64)

    @classmethod
    def from_opencv(
        cls, K: np.ndarray, dist: Optional[np.ndarray], width: int, height: int  # noqa: N803
    ) -> "Camera":
        """A camera from OpenCV's ``cameraMatrix`` and ``distCoeffs`` (4 or 5 coefficients, or
        None) for images of ``width`` × ``height``; validated as a camera file is."""
        K = np.asarray(K, dtype=np.float64)
        if K.shape != (3, 3):
            raise ValueError(f"K: shape {K.shape}; allowed: (3, 3)")
        d = np.zeros(5) if dist is None else np.asarray(dist, dtype=np.float64).ravel()
        if d.size == 4:
            d = np.append(d, 0.0)
        if d.size != 5:
            raise ValueError(f"dist: {d.size} coefficients; allowed: 4 or 5 (k1 k2 p1 p2 [k3])")
        camera = cls(
            int(width), int(height), float(K[0, 0]), float(K[1, 1]), float(K[0, 2]),
            float(K[1, 2]), tuple(float(v) for v in d),
        )
        camera._native()  # validates
        return camera

    @classmethod
    def read(cls, path: PathLike, size: Optional[Tuple[int, int]] = None) -> "Camera":
        """Reads an OpenCV FileStorage YAML or ROS camera_info YAML camera file; ``size``
        (width, height) is the images' when the file gives none (OpenCV's ArUco tutorial
        files)."""
        path = os.fspath(path)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        return cls._from(_artuga.parse_camera(path, text, size))

    def write(self, path: PathLike, format: str = "opencv", name: Optional[str] = None) -> None:
        """Writes the camera as ``cv2.FileStorage`` YAML (``format="opencv"``) or ROS
        camera_info YAML (``format="ros"``, with ``camera_name`` ``name``, default the file's
        stem made a valid ROS name, as ``artuga calibrate`` names it), atomically."""
        if format not in ("opencv", "ros"):
            raise ValueError(f"format: '{format}'; allowed: opencv, ros")
        path = os.fspath(path)
        stem = name if name is not None else _artuga.ros_camera_name(Path(path).stem)
        text = _artuga.camera_text(self._native(), format == "ros", stem)
        _artuga.write_file(path, text.encode())

    def _native(self) -> Dict[str, Any]:
        return {
            "width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy,
            "cx": self.cx, "cy": self.cy, "distortion": list(self.distortion),
        }

    @classmethod
    def _from(cls, d: Dict[str, Any]) -> "Camera":
        return cls(d["width"], d["height"], d["fx"], d["fy"], d["cx"], d["cy"],
                   tuple(d["distortion"]))


def _camera(camera: Optional[Union[Camera, PathLike]], size: Tuple[int, int]) -> Optional[dict]:
    if camera is None:
        return None
    if not isinstance(camera, Camera):
        camera = Camera.read(camera, size)
    return camera._native()


@dataclass(frozen=True, eq=False)
class Solution:
    """One pose solution: OpenCV's rvec/tvec of M_{camera,marker} (metres) and the corners'
    RMS reprojection error (px)."""

    rvec: np.ndarray
    tvec: np.ndarray
    reprojection_error_px: float

    @classmethod
    def _from(cls, d: Dict[str, Any]) -> "Solution":
        return cls(np.array(d["rvec"], dtype=np.float64), np.array(d["tvec"], dtype=np.float64),
                   d["reprojection_error_px"])


@dataclass(frozen=True, eq=False)
class Pose(Solution):
    """A marker's pose: the better IPPE solution (``rvec``, ``tvec``), the mirrored one
    (``alternative``) and their ``ambiguity`` (best error / alternative error; near 1 is
    ambiguous). ``frame`` states the frames and units."""

    alternative: Optional[Solution] = None
    ambiguity: float = 0.0
    frame: str = ""

    @classmethod
    def _from(cls, d: Dict[str, Any]) -> "Pose":
        best = Solution._from(d)
        alt = d.get("alternative")
        return cls(best.rvec, best.tvec, best.reprojection_error_px,
                   Solution._from(alt) if alt is not None else None, d["ambiguity"], d["frame"])


@dataclass(frozen=True, eq=False)
class Detection:
    """One marker, as ``artuga detect --json`` reports it."""

    id: int
    """Dictionary id."""
    corners: np.ndarray
    """(4, 2) float64 sub-pixel corners, OpenCV's order (top-left, top-right, bottom-right,
    bottom-left of the marker as printed)."""
    hamming: int
    """Bits corrected."""
    confidence: float
    """The decoder's confidence (0..1)."""
    margin: float
    """The weakest data cell's distance from the threshold, as a fraction of the contrast."""
    erasures: int
    """Data cells too close to the threshold to count."""
    edge_residual_px: Optional[float]
    """RMS distance of the edge points from the fitted sides (None when unrefined)."""
    inverted: bool
    """Whether the marker was read light-on-dark."""
    pose: Optional[Pose]
    """The pose, with a camera and the marker length."""

    @classmethod
    def _from(cls, d: Dict[str, Any]) -> "Detection":
        return cls(
            d["id"], np.array(d["corners"], dtype=np.float64).reshape(4, 2), d["hamming"],
            d["confidence"], d["margin"], d["erasures"], d["edge_residual_px"], d["inverted"],
            Pose._from(d["pose"]) if d.get("pose") is not None else None,
        )


class Detector:
    """The marker detector of one dictionary (a built-in name, see :func:`dictionaries`, or a
    dictionary file: artuga .txt or OpenCV .yml).

    ``border``: black border width in cells (1 to 16; a border one cell wider is read too);
    ``inverted``: also find light-on-dark markers (black-hot thermal images); ``refine``: refine
    corners to sub-pixel edges. Like ``cv2.aruco.ArucoDetector(dictionary, parameters)``.
    A Detector is safe to share between threads and pickles as its settings.
    """

    def __init__(self, dictionary: str = "4x4_50", *, border: int = 1, inverted: bool = False,
                 refine: bool = True) -> None:
        self._settings = (os.fspath(dictionary), int(border), bool(inverted), bool(refine))
        self._native = _artuga.Detector(*self._settings)

    def __reduce__(self):
        dictionary, border, inverted, refine = self._settings
        return (_rebuild_detector, (dictionary, border, inverted, refine))

    def __repr__(self) -> str:
        d, b, i, r = self._settings
        return f"Detector({d!r}, border={b}, inverted={i}, refine={r})"

    def detect(self, image: np.ndarray, camera: Optional[Union[Camera, PathLike]] = None,
               length: Optional[Length] = None, order: str = "rgb") -> List[Detection]:
        """The markers in ``image``: a 2-D uint8 or uint16 array (gray; uint16 is stretched to
        8 bits as a 16-bit PNG is), or a 3-D uint8/uint16 (H, W, 3|4) RGB(A) array (BT.601
        luma; ``order="bgr"`` for ``cv2.imread``'s BGR). A C-contiguous uint8 array is read in
        place; others (slices, transposed views) are copied. With ``camera`` (a
        :class:`Camera` or a camera file) and ``length`` (the marker side: metres, or a text
        with a unit such as ``"22cm"``), each detection carries its pose."""
        size = _size_of(image)
        length_m = None if length is None else _length_m(length)
        found = self._native.detect(image, _camera(camera, size), length_m, order)
        return [Detection._from(d) for d in found]


def _rebuild_detector(dictionary: str, border: int, inverted: bool, refine: bool) -> Detector:
    return Detector(dictionary, border=border, inverted=inverted, refine=refine)


def _size_of(image: Any) -> Tuple[int, int]:
    shape = getattr(image, "shape", None)
    if shape is None or len(shape) < 2:
        return (0, 0)
    return (int(shape[1]), int(shape[0]))


@dataclass(frozen=True)
class Board:
    """A board's description (board.json or board.yaml, as ``artuga make board`` writes it):
    the asymmetric circle grid or the checkerboard."""

    name: str
    text: str

    @classmethod
    def read(cls, path: PathLike) -> "Board":
        """Reads board.json or board.yaml."""
        path = os.fspath(path)
        with open(path, encoding="utf-8") as f:
            return cls(path, f.read())


def _board(board: Union[Board, PathLike]) -> Board:
    return board if isinstance(board, Board) else Board.read(board)


@dataclass(frozen=True, eq=False)
class BoardDetection:
    """The board in one image, as ``artuga detect-board --json`` reports it."""

    found: bool
    """Whether the whole board was found (an AprilGrid: whether enough tags for a view,
    Kalibr's ``max(tagRows, tagCols) + 1``, were seen; a ChArUco board: whether its corners
    span two rows and two columns)."""
    pattern: str
    """``acircles``, ``checkerboard``, ``aprilgrid`` or ``charuco``."""
    points: Optional[np.ndarray]
    """(N, 2) float64: the board's points in OpenCV's order, the circle centres
    (``findCirclesGrid``'s, perspective corrected through the camera when one was given and
    not ``raw``) or the checkerboard's inner corners (``findChessboardCornersSB``'s); for an
    AprilGrid Kalibr's grid points, NaN where the tag was not seen; for a ChArUco board every
    ChArUco corner by id (OpenCV's ``getChessboardCorners()`` order), NaN where not found."""
    report: Dict[str, Any] = field(repr=False)
    """The whole report (``detect-board --json``'s entry without ``image``)."""

    @property
    def centres(self) -> Optional[np.ndarray]:
        """The circle centres (``points`` of a circle board; None for the other patterns)."""
        return self.points if self.pattern == "acircles" else None

    @property
    def corners(self) -> Optional[np.ndarray]:
        """The inner corners (``points`` of a checkerboard; None for the other patterns)."""
        return self.points if self.pattern == "checkerboard" else None

    @property
    def tags(self) -> List[Dict[str, Any]]:
        """An AprilGrid's tags seen: ``id``, ``point_ids`` and ``corners`` (Kalibr's order:
        bottom-left, bottom-right, top-right, top-left as printed); empty for the others."""
        return list(self.report.get("tags", []))

    @property
    def charuco_ids(self) -> Optional[np.ndarray]:
        """A ChArUco board's corner ids found, increasing (OpenCV's ``charucoIds``, flat int);
        None for the other patterns."""
        if self.pattern != "charuco":
            return None
        return np.array(self.report["charuco_ids"], dtype=np.int64)

    @property
    def charuco_corners(self) -> Optional[np.ndarray]:
        """A ChArUco board's corners found, (N, 2) float64 in the order of ``charuco_ids``
        (OpenCV's ``charucoCorners``); None for the other patterns."""
        if self.pattern != "charuco":
            return None
        return np.array(self.report["charuco_corners"], dtype=np.float64).reshape(-1, 2)

    @property
    def markers(self) -> List[Dict[str, Any]]:
        """A ChArUco board's markers seen: ``id`` and ``corners`` (OpenCV's order); empty for
        the others."""
        return list(self.report.get("markers", []))


def _aprilgrid_points(report: Dict[str, Any]) -> np.ndarray:
    """Kalibr's grid points of an AprilGrid report: (2 tagRows * 2 tagCols, 2), NaN unseen."""
    points = np.full((4 * report["tag_cols"] * report["tag_rows"], 2), np.nan)
    for tag in report["tags"]:
        points[tag["point_ids"]] = tag["corners"]
    return points


def detect_board(image: np.ndarray, board: Union[Board, PathLike],
                 camera: Optional[Union[Camera, PathLike]] = None, raw: bool = False,
                 order: str = "rgb") -> BoardDetection:
    """Finds the board in ``image`` (any array :meth:`Detector.detect` takes): the asymmetric
    circle grid, like ``cv2.findCirclesGrid(image, (cols, rows),
    flags=cv2.CALIB_CB_ASYMMETRIC_GRID)`` (with ``camera``, centres are corrected for the
    perspective bias through the lens unless ``raw``); the checkerboard, like
    ``cv2.findChessboardCornersSB(image, (cols - 1, rows - 1))``, 8- or 16-bit, white- or
    black-hot thermal frames included; Kalibr's AprilGrid, its tags and grid points as
    Kalibr's ``GridCalibrationTargetAprilgrid`` numbers them; or OpenCV's ChArUco board, like
    ``cv2.aruco.CharucoDetector(board).detectBoard(image)`` (``charuco_ids``,
    ``charuco_corners``, ``markers``; partial views too)."""
    b = _board(board)
    report = _artuga.detect_board(image, b.name, b.text, _camera(camera, _size_of(image)), raw,
                                  order)
    report.pop("image", None)
    pattern = report.get("pattern", "acircles")
    if pattern == "aprilgrid":
        points = _aprilgrid_points(report)
    elif pattern == "charuco":
        points = np.full(((report["squares_x"] - 1) * (report["squares_y"] - 1), 2), np.nan)
        if report["charuco_ids"]:
            points[report["charuco_ids"]] = report["charuco_corners"]
    else:
        points = report.get("corners" if pattern == "checkerboard" else "centres")
    return BoardDetection(
        bool(report.get("found")),
        pattern,
        None if points is None else np.array(points, dtype=np.float64).reshape(-1, 2),
        report,
    )


@dataclass(frozen=True, eq=False)
class Calibration:
    """A camera calibrated from board images: the :class:`Camera`, the RMS reprojection error
    (px), the warnings (views skipped) and the whole ``artuga calibrate`` report."""

    camera: Camera
    rms_px: float
    warnings: List[str]
    report: Dict[str, Any] = field(repr=False)


def calibrate(images: Sequence[Union[np.ndarray, PathLike]], board: Union[Board, PathLike],
              model: str = "pinhole-k5", order: str = "rgb") -> Calibration:
    """Calibrates a camera (Zhang + Levenberg–Marquardt) from images of a board (the circle
    grid, the checkerboard, an AprilGrid or a ChArUco board, whose partial views count): arrays (as :meth:`Detector.detect` takes) or image files. ``model``: ``pinhole-k5`` (k1 k2
    p1 p2 k3, OpenCV's default) or ``pinhole-k3``. Views without the board are skipped (a
    warning each). Like ``cv2.calibrateCamera``; ``result.camera.K`` and ``.dist`` are its
    ``cameraMatrix`` and ``distCoeffs``."""
    b = _board(board)
    arrays, names = [], []
    for i, image in enumerate(images):
        if isinstance(image, (str, os.PathLike)):
            names.append(os.fspath(image))
            arrays.append(read_gray(image))
        else:
            names.append(f"images[{i}]")
            arrays.append(image)
    report, camera, warnings = _artuga.calibrate(arrays, names, b.name, b.text, model, order)
    return Calibration(Camera._from(camera), report["rms_px"], list(warnings), report)


@dataclass(frozen=True, eq=False)
class Fused:
    """The fused marker position (reference frame, metres; None when no sensor saw it), the
    sensors that contributed and the weights used."""

    position: Optional[np.ndarray]
    contributed: List[str]
    weights: Optional[Dict[str, Dict[str, float]]]

    @classmethod
    def _from(cls, d: Dict[str, Any]) -> "Fused":
        p = d.get("position")
        return cls(None if p is None else np.array(p, dtype=np.float64), list(d["contributed"]),
                   d.get("weights"))


def _estimate(value: Any) -> Any:
    """A sensor's entry as ``artuga fuse`` reads it: a position, a dict, a Detection with a
    pose, a LiDAR detection, or None."""
    if value is None:
        return {"position": None}
    if isinstance(value, dict):
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in value.items()}
    if isinstance(value, Detection):
        if value.pose is None:
            raise ValueError("input: a Detection without a pose (detect with camera and length)")
        return {"position": value.pose.tvec.tolist()}
    if isinstance(value, lidar.LidarDetection):
        return {"position": value.centre.tolist(), "confidence": value.confidence}
    return {"position": np.asarray(value, dtype=np.float64).tolist()}


def fuse(entries: Optional[Union[Dict[str, Any], Sequence[Dict[str, Any]]]] = None, *,
         visual: Any = None, thermal: Any = None, lidar: Any = None,
         weights: Union[str, Dict[str, Any], PathLike] = "paper") -> Union[Fused, List[Fused]]:
    """The ArTuga paper's late fusion (eq. 1-3) of the visual, thermal and LiDAR positions.

    Either ``visual=``, ``thermal=``, ``lidar=`` (each a position [x, y, z], a dict
    ``{"position", "ref_from_sensor" (4 × 4), "confidence"}`` as ``artuga fuse`` reads, a
    :class:`Detection` with a pose, a :class:`lidar.LidarDetection`, or None), or ``entries``:
    one such dict of the three sensors or a list of them (a list gives a list). ``weights``:
    ``"paper"``, ``"table1"``, a weights dict or a weights JSON file (``artuga fuse
    --weights``)."""
    if entries is None:
        data: Any = {"visual": _estimate(visual), "thermal": _estimate(thermal),
                     "lidar": _estimate(lidar)}
    elif isinstance(entries, dict):
        data = {k: _estimate(v) for k, v in entries.items()}
    else:
        data = [{k: _estimate(v) for k, v in e.items()} for e in entries]
    if isinstance(weights, dict):
        weights_name, weights_text = "weights", json.dumps(weights)
    elif weights in ("paper", "table1"):
        weights_name, weights_text = str(weights), str(weights)
    else:
        weights_name = os.fspath(weights)
        with open(weights_name, encoding="utf-8") as f:
            weights_text = f.read()
    result = _artuga.fuse(json.dumps(data), weights_text, weights_name)
    if isinstance(result, list):
        return [Fused._from(r) for r in result]
    return Fused._from(result)


@dataclass(frozen=True)
class Made:
    """What :func:`make` wrote: the folder and the files in it (relative paths, the manifest
    last)."""

    folder: Path
    files: List[str]


def make(design: str = "kit", out: Optional[PathLike] = None, force: bool = False,
         **params: Any) -> Made:
    """``artuga make DESIGN``: writes a design's print and fabrication files. ``design``:
    ``marker``, ``sheet``, ``artuga`` (the fabrication kit), ``board``, ``array`` or ``kit``
    (the default kit, no parameters); ``params``: the design's template keys, with ``_`` for
    ``-`` (``make("marker", id=3, size="50mm", format="svg,pdf")``). ``out``: the folder
    (default ``out/<design folder>``, as the CLI); without ``force`` only an earlier make of the
    same design there is replaced. Nothing is half-written on an error."""
    keys = {k.replace("_", "-"): v for k, v in params.items()}
    files, folder = _artuga.make(design, keys, None if out is None else os.fspath(out), force)
    return Made(Path(folder), list(files))


def render(modality: str = "visual", *, dictionary: str = "4x4_50", id: int = 0,  # noqa: A002
           size: str = "220mm", kit: bool = False,
           camera: Optional[Union[Camera, PathLike]] = None, distance: float = 1.0,
           x: float = 0.0, y: float = 0.0, yaw: float = 0.0, tilt: float = 0.0,
           roll: float = 0.0, scene: Optional[Dict[str, Any]] = None,
           blur: Optional[float] = None, noise: Optional[float] = None,
           illumination: Optional[float] = None, clutter: Optional[int] = None,
           seed: int = 1) -> Tuple[np.ndarray, Dict[str, Any]]:
    """``artuga render visual|thermal``: a synthetic frame of a printed marker (or the ArTuga
    kit, ``kit=True``) and its ground truth (the ``.truth.json`` content: ids, corners in
    pixels, the pose). The marker's frame faces the camera at (``x``, ``y``, ``distance``) in
    the camera frame (metres), turned by ``tilt`` (about its x), ``yaw`` (y), ``roll`` (z) in
    degrees; ``camera`` defaults to the modality's preset (1440 × 1080 visual, 640 × 512
    thermal). ``scene``: the scene's keys (kebab-case, as ``--scene``'s TOML). The image is
    uint8 gray (uint8 RGB through a colour palette, uint16 kelvin × 100 radiometric)."""
    cam = None
    if camera is not None:
        cam = camera._native() if isinstance(camera, Camera) else Camera.read(camera)._native()
    scene_keys = None if scene is None else {k.replace("_", "-"): v for k, v in scene.items()}
    return _artuga.render(modality, dictionary, int(id), size, bool(kit), cam, float(distance),
                          (float(x), float(y)), (float(yaw), float(tilt), float(roll)),
                          scene_keys, blur, noise, illumination, clutter, int(seed))

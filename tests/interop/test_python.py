"""The Python bindings (python/, `import artuga`) against the CLI and against OpenCV.

`./scripts/test` builds the bindings into .venv (`maturin develop --release`) from the same
source as the binary under test, so the Python results must equal the CLI's `--json` exactly:
ids equal and corners within 1e-9 px (the same code on the same pixels; the tolerance only
allows for nothing at all, it is not a measurement tolerance). Images reach the bindings as a
user's code would load them: PNGs through cv2 (lossless, so the same pixels as the CLI's
decoder), JPEGs through `artuga.read_gray` (JPEG decoders differ by a gray level here and there,
which is a decoder's difference, not the bindings').

The real-photo tests read ../shared/realdata (or $ARTUGA_REALDATA) in place and skip loudly
(REAL DATA ABSENT) without it; .ci/run runs them with the data.
"""

from __future__ import annotations

import json
import pickle
import subprocess
import threading
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import artuga
from conftest import REALDATA, artuga_json, peer_module, run_artuga

cv2 = peer_module("cv2")

CORNER_TOLERANCE_PX = 1e-9


def same_detections(ours, cli) -> None:
    """Python detections equal the CLI's JSON detections: ids, corners, hamming, margin, pose."""
    assert [d.id for d in ours] == [d["id"] for d in cli]
    for d, c in zip(ours, cli):
        assert d.corners.shape == (4, 2) and d.corners.dtype == np.float64
        assert np.abs(d.corners - np.array(c["corners"])).max() <= CORNER_TOLERANCE_PX
        assert (d.hamming, d.erasures, d.inverted) == (c["hamming"], c["erasures"], c["inverted"])
        assert d.margin == c["margin"] and d.edge_residual_px == c["edge_residual_px"]
        if c["pose"] is None:
            assert d.pose is None
        else:
            assert np.abs(d.pose.rvec - c["pose"]["rvec"]).max() <= 1e-12
            assert np.abs(d.pose.tvec - c["pose"]["tvec"]).max() <= 1e-12
            alt = c["pose"]["alternative"]
            assert (d.pose.alternative is None) == (alt is None)


@pytest.fixture(scope="module")
def renders(tmp_path_factory) -> list[Path]:
    """Rendered scenes written by the CLI: a near marker with noise, a tilted far one, a
    thermal kit frame, and one with clutter."""
    out = tmp_path_factory.mktemp("renders")
    scenes = [
        ("visual", ["--distance", "1.5", "--yaw", "25", "--noise", "2", "--seed", "3"]),
        ("visual", ["--distance", "6", "--tilt", "40", "--blur", "0.8", "--id", "7"]),
        ("visual", ["--distance", "2", "--clutter", "30", "--dict", "6x6_250", "--id", "12"]),
        ("thermal", ["--distance", "3", "--kit", "--roll", "30"]),
    ]
    paths = []
    for i, (modality, flags) in enumerate(scenes):
        path = out / f"scene{i}.png"
        run_artuga("render", modality, *flags, "--out", path)
        paths.append(path)
    return paths


DICT_OF_SCENE = ["4x4_50", "4x4_50", "6x6_250", "4x4_50"]


def test_renders_equal_the_cli(renders):
    for path, dictionary in zip(renders, DICT_OF_SCENE):
        cli = artuga_json("detect", "--json", "--dict", dictionary, path)[0]["detections"]
        assert cli, f"the CLI finds the marker in {path.name}"
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        same_detections(artuga.Detector(dictionary).detect(image), cli)


def test_poses_equal_the_cli(renders, tmp_path):
    camera_file = tmp_path / "visual.yaml"
    run_artuga("camera", "preset", "visual", "--out", camera_file)
    cli = artuga_json("detect", "--json", "--dict", "4x4_50", "--camera", camera_file,
                      "--length", "22cm", renders[0])[0]["detections"]
    image = cv2.imread(str(renders[0]), cv2.IMREAD_UNCHANGED)
    camera = artuga.Camera.read(camera_file)
    ours = artuga.Detector().detect(image, camera=camera, length="22cm")
    same_detections(ours, cli)
    assert ours[0].pose is not None and ours[0].pose.tvec.shape == (3,)
    # A camera file path works as the camera too, and metres as the length.
    same_detections(artuga.Detector().detect(image, camera=camera_file, length=0.22), cli)


def test_the_render_equals_the_cli(renders):
    """`artuga.render` gives the CLI's render pixel for pixel, with the same truth."""
    image, truth = artuga.render("visual", distance=1.5, yaw=25, noise=2, seed=3)
    cli = cv2.imread(str(renders[0]), cv2.IMREAD_UNCHANGED)
    assert image.dtype == np.uint8 and np.array_equal(image, cli)
    assert truth == json.loads(renders[0].with_suffix(".truth.json").read_text())
    thermal, _ = artuga.render("thermal", distance=3, kit=True, roll=30)
    assert np.array_equal(thermal, cv2.imread(str(renders[3]), cv2.IMREAD_UNCHANGED))


def test_non_contiguous_arrays_read_the_same(renders):
    """A slice, a transposed view and a negative-stride view are copied and read the same as
    the contiguous array of the same pixels."""
    image = cv2.imread(str(renders[0]), cv2.IMREAD_UNCHANGED)
    detector = artuga.Detector()
    crop = image[100:900, 200:1300]
    assert not crop.flags["C_CONTIGUOUS"]
    same = lambda a, b: same_detections(a, [  # noqa: E731
        {"id": d.id, "corners": d.corners.tolist(), "hamming": d.hamming,
         "erasures": d.erasures, "inverted": d.inverted, "margin": d.margin,
         "edge_residual_px": d.edge_residual_px, "pose": None} for d in b])
    same(detector.detect(crop), detector.detect(np.ascontiguousarray(crop)))
    transposed = np.ascontiguousarray(image.T).T  # a Fortran-ordered view of the same pixels
    assert not transposed.flags["C_CONTIGUOUS"]
    same(detector.detect(transposed), detector.detect(image))
    flipped = image[::-1, ::-1]
    found = detector.detect(flipped)
    same(found, detector.detect(np.ascontiguousarray(flipped)))
    assert [d.id for d in found] == [0]


def test_rgb_bgr_and_uint16_inputs(renders):
    """Colour arrays are read through the BT.601 luma as colour files are; uint16 arrays are
    stretched as 16-bit PNGs are: the same detections as the CLI on the same files."""
    tmp = renders[0].parent
    gray = cv2.imread(str(renders[2]), cv2.IMREAD_UNCHANGED)
    rng = np.random.default_rng(5)
    # A colour image whose channels differ (so RGB vs BGR matters), written as a PNG.
    bgr = np.stack([gray, np.clip(gray.astype(int) + rng.integers(-30, 30, gray.shape), 0, 255),
                    255 - gray // 3], axis=-1).astype(np.uint8)
    colour_png = tmp / "colour.png"
    cv2.imwrite(str(colour_png), bgr)
    cli = artuga_json("detect", "--json", "--dict", "6x6_250", colour_png)[0]["detections"]
    detector = artuga.Detector("6x6_250")
    same_detections(detector.detect(bgr, order="bgr"), cli)
    same_detections(detector.detect(np.ascontiguousarray(bgr[..., ::-1])), cli)
    bgra = np.concatenate([bgr, np.full(gray.shape + (1,), 255, np.uint8)], axis=-1)
    same_detections(detector.detect(bgra, order="bgr"), cli)
    wide = (gray.astype(np.uint16) * 200 + 1000).astype(np.uint16)
    wide_png = tmp / "wide.png"
    cv2.imwrite(str(wide_png), wide)
    cli16 = artuga_json("detect", "--json", "--dict", "6x6_250", wide_png)[0]["detections"]
    assert cli16
    same_detections(detector.detect(wide), cli16)


def test_side_by_side_with_opencv(renders):
    """OpenCV's ArucoDetector and ours on the same arrays: the same ids, and corners within
    0.5 px of each other (OpenCV's sub-pixel refinement against ours on clean renders)."""
    for path, dictionary in zip(renders[:3], DICT_OF_SCENE[:3]):
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        theirs = cv2.aruco.ArucoDetector(
            cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, f"DICT_{dictionary.upper()}")),
            params).detectMarkers(image)
        ours = artuga.Detector(dictionary).detect(image)
        assert theirs[1] is not None, f"OpenCV finds the marker in {path.name}"
        assert sorted(int(i) for i in theirs[1].ravel()) == sorted(d.id for d in ours)
        for corners, marker_id in zip(theirs[0], theirs[1].ravel()):
            mine = next(d for d in ours if d.id == marker_id)
            assert np.abs(corners.reshape(4, 2) - mine.corners).max() < 0.5


def test_results_and_detectors_pickle(renders):
    image = cv2.imread(str(renders[0]), cv2.IMREAD_UNCHANGED)
    camera = artuga.Camera(1440, 1080, 1200.0, 1200.0, 719.5, 539.5)
    detector = pickle.loads(pickle.dumps(artuga.Detector("4x4_50", inverted=True)))
    found = detector.detect(image, camera=camera, length=0.22)
    back = pickle.loads(pickle.dumps(found))
    assert [d.id for d in back] == [d.id for d in found]
    assert np.array_equal(back[0].corners, found[0].corners)
    assert np.array_equal(back[0].pose.tvec, found[0].pose.tvec)
    assert pickle.loads(pickle.dumps(camera)) == camera


def _detect_file(path: str):
    """A worker of the process pool: a detector made in the worker, a frame read there."""
    return artuga.Detector("4x4_50").detect(cv2.imread(path, cv2.IMREAD_UNCHANGED))


def test_a_process_pool_over_frames(renders):
    """The README's ProcessPoolExecutor example: results come back from worker processes
    equal to the ones detected in this process."""
    paths = [str(p) for p in renders[:2]]
    with ProcessPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(_detect_file, paths))
    for path, found in zip(paths, results):
        local = _detect_file(path)
        assert [d.id for d in found] == [d.id for d in local]
        assert np.array_equal(found[0].corners, local[0].corners)


def test_threads_give_the_same_results(renders):
    """4 threads over 100 frames (the GIL released while detecting) give what 1 thread gives.
    Their speed is measured in benches/python_threads.py, not here."""
    frames = [cv2.imread(str(p), cv2.IMREAD_UNCHANGED) for p in renders[:3]]
    frames = [frames[i % 3] for i in range(100)]
    dictionary = ["4x4_50", "4x4_50", "6x6_250"]
    detectors = {d: artuga.Detector(d) for d in set(dictionary)}
    work = [(detectors[dictionary[i % 3]], f) for i, f in enumerate(frames)]
    key = lambda found: [(d.id, d.corners.tobytes()) for d in found]  # noqa: E731
    one = [key(det.detect(f)) for det, f in work]
    with ThreadPoolExecutor(max_workers=4) as pool:
        four = list(pool.map(lambda w: key(w[0].detect(w[1])), work))
    assert one == four
    assert all(one)


def test_the_gil_is_released_while_detecting(renders):
    """While one thread detects, another Python thread runs: it stamps the time as it counts,
    and stamps fall inside the middle 80 % of the detection (with the GIL held it could run
    only at the edges, where the interpreter hands the GIL over every switch interval).

    The switch interval is set to 1 ms for the test, and the frame grows (3x3, 6x6, 8x8 tiles
    of a 1440x1080 render; 8x8 is 99.5 Mpx, under the detector's 100 Mpx limit) until one
    detection lasts at least twenty switch intervals, so the window means the same on a fast
    machine as on a slow one; no speed is asserted."""
    import sys
    import time
    tile = cv2.imread(str(renders[2]), cv2.IMREAD_UNCHANGED)
    detector = artuga.Detector("6x6_250")
    interval = sys.getswitchinterval()
    sys.setswitchinterval(0.001)
    try:
        least = 20 * sys.getswitchinterval()
        for reps in (3, 6, 8):
            big = np.tile(tile, (reps, reps))
            stamps, done = [], threading.Event()

            def counter():
                while not done.is_set():
                    stamps.append(time.perf_counter())
                    time.sleep(0)

            thread = threading.Thread(target=counter)
            thread.start()
            time.sleep(0.05)
            t0 = time.perf_counter()
            detector.detect(big)
            t1 = time.perf_counter()
            done.set()
            thread.join()
            if t1 - t0 >= least:
                break
    finally:
        sys.setswitchinterval(interval)
    assert t1 - t0 >= least, f"even a {reps}x{reps} tiling detects in {1e3 * (t1 - t0):.0f} ms"
    inside = [t for t in stamps if t0 + 0.1 * (t1 - t0) < t < t1 - 0.1 * (t1 - t0)]
    assert inside, f"no stamp inside the {1e3 * (t1 - t0):.0f} ms detection"


def test_bad_input_raises_with_the_message(tmp_path):
    detector = artuga.Detector()
    cases = [
        (np.zeros((20, 20), np.float64), "image: dtype float64"),
        (np.zeros(20, np.uint8), "image: dtype uint8, shape (20,)"),
        (np.zeros((20, 20, 2), np.uint8), "shape (20, 20, 2)"),
        (np.zeros((0, 20), np.uint8), "image: 0x20 is empty"),
        ([[1, 2], [3, 4]], "image: a list is not an array"),
    ]
    for image, message in cases:
        with pytest.raises(ValueError) as e:
            detector.detect(image)
        assert message in str(e.value) and "\n" not in str(e.value), str(e.value)
        assert "allowed" in str(e.value)
    with pytest.raises(ValueError, match="dictionary|4x4_51"):
        artuga.Detector("4x4_51")
    with pytest.raises(ValueError, match="border: 0; allowed: 1 to 16"):
        artuga.Detector(border=0)
    with pytest.raises(ValueError, match="poses need both camera and length"):
        detector.detect(np.zeros((20, 20), np.uint8), length=0.2)
    with pytest.raises(ValueError, match="length"):
        detector.detect(np.zeros((20, 20), np.uint8),
                        camera=artuga.Camera(20, 20, 10.0, 10.0, 9.5, 9.5), length=-1)
    with pytest.raises(ValueError, match="fx: -1 is out of range"):
        detector.detect(np.zeros((20, 20), np.uint8),
                        camera=artuga.Camera(20, 20, -1.0, 10.0, 9.5, 9.5), length=0.2)
    with pytest.raises(ValueError, match="camera: the camera is 30x20 px but the image is 20x20"):
        detector.detect(np.zeros((20, 20), np.uint8),
                        camera=artuga.Camera(30, 20, 10.0, 10.0, 9.5, 9.5), length=0.2)
    with pytest.raises(ValueError, match="order: 'rbg'"):
        detector.detect(np.zeros((20, 20, 3), np.uint8), order="rbg")
    with pytest.raises(OSError, match="missing.png"):
        artuga.read_gray(tmp_path / "missing.png")
    with pytest.raises(OSError):
        artuga.Camera.read(tmp_path / "missing.yaml")
    nan_cloud = np.array([[0.0, 0.0, 1.0, 5.0], [np.nan, 1.0, 1.0, 5.0]])
    with pytest.raises(ValueError, match="points: .*NaN|not finite|point 1"):
        artuga.lidar.detect(nan_cloud)
    with pytest.raises(ValueError, match="points: dtype int64"):
        artuga.lidar.detect(np.zeros((10, 4), np.int64))
    with pytest.raises(ValueError, match="fields: 'colour'"):
        artuga.lidar.detect(np.zeros((10, 5)), fields=["x", "y", "z", "intensity", "colour"])
    with pytest.raises(ValueError, match="design: 'poster'"):
        artuga.make("poster", out=tmp_path / "x")
    with pytest.raises(ValueError, match="colour"):
        artuga.make("marker", out=tmp_path / "y", colour="red")
    assert not (tmp_path / "y").exists(), "nothing is written on an error"
    with pytest.raises(ValueError, match="distance"):
        artuga.render(distance=0)


def test_camera_files_are_what_cv2_filestorage_reads(tmp_path):
    camera = artuga.Camera(1440, 1080, 1210.5, 1208.25, 719.5, 541.0,
                           (0.1, -0.25, 0.001, -0.002, 0.05))
    path = tmp_path / "cam.yaml"
    camera.write(path)
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    assert np.array_equal(fs.getNode("camera_matrix").mat(), camera.K)
    assert np.array_equal(fs.getNode("distortion_coefficients").mat().reshape(1, 5), camera.dist)
    assert artuga.Camera.read(path) == camera
    # A camera file cv2 writes reads back as the same camera.
    theirs = tmp_path / "theirs.yml"
    fs = cv2.FileStorage(str(theirs), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 1440)
    fs.write("image_height", 1080)
    fs.write("camera_matrix", camera.K)
    fs.write("distortion_coefficients", camera.dist)
    fs.release()
    assert artuga.Camera.read(theirs) == camera
    ros = tmp_path / "cam.ros.yaml"
    camera.write(ros, format="ros", name="front_cam")
    assert artuga.Camera.read(ros) == camera
    assert peer_module("yaml").safe_load(ros.read_text())["camera_name"] == "front_cam"
    unnamed = tmp_path / "my-cam.v2.yaml"
    camera.write(unnamed, format="ros")
    assert peer_module("yaml").safe_load(unnamed.read_text())["camera_name"] == "my_cam_v2"
    with pytest.raises(ValueError, match="camera_name"):
        camera.write(tmp_path / "bad.yaml", format="ros", name="2 bad")
    assert not (tmp_path / "bad.yaml").exists()
    assert artuga.Camera.from_opencv(camera.K, camera.dist, 1440, 1080) == camera


def test_board_detection_and_calibration_equal_the_cli(tmp_path):
    board_dir = tmp_path / "board"
    run_artuga("make", "board", "--out", board_dir)
    board = board_dir / "board.json"
    views = []
    for i, (yaw, tilt, x) in enumerate([(0, 0, 0.0), (25, 10, 0.05), (-20, 15, -0.04),
                                        (10, -25, 0.03), (-30, -10, 0.0), (15, 30, -0.05)]):
        path = tmp_path / f"view{i}.png"
        run_artuga("render", "--design", board_dir / "manifest.json", "--distance", "0.9",
                   "--yaw", yaw, "--tilt", tilt, "--x", x, "--out", path)
        views.append(path)
    cli = artuga_json("detect-board", "--json", "--board", board, *views)
    for path, report in zip(views, cli):
        found = artuga.detect_board(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), board)
        assert found.found == report["found"] is True
        assert np.abs(found.centres - np.array(report["centres"])).max() <= CORNER_TOLERANCE_PX
    out = tmp_path / "cam.yaml"
    cli_report = artuga_json("calibrate", "--json", "--board", board, "--out", out, *views)
    result = artuga.calibrate([cv2.imread(str(p), cv2.IMREAD_UNCHANGED) for p in views], board)
    assert result.rms_px == cli_report["rms_px"]
    assert result.camera == artuga.Camera.read(out)
    assert result.camera.K.shape == (3, 3) and result.camera.dist.shape == (1, 5)
    # Paths work as views too, and give the same camera.
    assert artuga.calibrate(views, artuga.Board.read(board)).camera == result.camera


def pinhole_views(flat, tmp_path):
    """A printed board (its PNG) seen by a pinhole camera (1280 x 960, f 1000 px) tilted
    25-35 degrees about different axes, 0.6 m away: the print's corners projected, the print
    warped onto them. The six views' paths."""
    h, w = flat.shape
    k = np.array([[1000.0, 0, 640], [0, 1000.0, 480], [0, 0, 1]])
    metres = 0.3 / w
    src = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
    plane = np.array([[(u - w / 2) * metres, (v - h / 2) * metres, 0.0] for u, v in src])
    views = []
    for i, rvec in enumerate([(0.5, 0.0, 0.0), (0.0, 0.55, 0.0), (-0.45, 0.2, 0.1),
                              (0.2, -0.5, -0.1), (0.35, 0.35, 0.0), (-0.3, -0.35, 0.2)]):
        dst, _ = cv2.projectPoints(plane, np.array(rvec), np.array([0.0, 0.0, 0.6]), k, None)
        transform = cv2.getPerspectiveTransform(src, dst.reshape(4, 2).astype(np.float32))
        view = cv2.warpPerspective(flat, transform, (1280, 960), flags=cv2.INTER_AREA,
                                   borderValue=200)
        path = tmp_path / f"view{i}.png"
        cv2.imwrite(str(path), view)
        views.append(path)
    return views


def calibration_equals_the_cli(views, board, tmp_path):
    """calibrate through the bindings equals the CLI's on the same files, and finds the
    views' focal length."""
    out = tmp_path / "cam.yaml"
    cli_report = artuga_json("calibrate", "--json", "--board", board, "--out", out, *views)
    result = artuga.calibrate(views, board)
    assert result.rms_px == cli_report["rms_px"]
    assert result.camera == artuga.Camera.read(out)
    print(f"{board.parent.name} views through the bindings: fx {result.camera.K[0, 0]:.2f} "
          f"fy {result.camera.K[1, 1]:.2f} (true 1000), RMS {result.rms_px:.3f} px")
    # Six exact pinhole views: the focal length within 1 % (five distortion terms are fitted
    # too, from six views).
    assert abs(result.camera.K[0, 0] / 1000 - 1) < 0.01


def test_checkerboard_detection_and_calibration_equal_the_cli(tmp_path):
    """The checkerboard through the bindings, on six pinhole views of its print: read as the
    CLI reads the files; a 16-bit black-hot copy gives the same corners (the order rule puts
    the printed colours on the inverted squares: this board's order reversed); calibrate
    equals the CLI's."""
    board_dir = tmp_path / "board"
    run_artuga("make", "board", "--pattern", "checkerboard", "--squares", "10x7",
               "--square", "23.1mm", "--out", board_dir)
    board = board_dir / "board.json"
    flat = cv2.imread(str(board_dir / "checkerboard-10x7.png"), cv2.IMREAD_GRAYSCALE)
    views = pinhole_views(flat, tmp_path)
    cli = artuga_json("detect-board", "--json", "--board", board, *views)
    for path, report in zip(views, cli):
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        found = artuga.detect_board(image, board)
        assert found.found == report["found"] is True and found.pattern == "checkerboard"
        assert found.centres is None and found.corners.shape == (54, 2)
        assert np.abs(found.corners - np.array(report["corners"])).max() <= CORNER_TOLERANCE_PX
        black_hot = (65535 - image.astype(np.uint16) * 257).astype(np.uint16)
        inverted = artuga.detect_board(black_hot, board)
        assert inverted.found
        assert np.abs(inverted.corners[::-1] - found.corners).max() < 0.01
    calibration_equals_the_cli(views, board, tmp_path)


def test_aprilgrid_detection_and_calibration_equal_the_cli(tmp_path):
    """Kalibr's AprilGrid through the bindings, on six pinhole views of its print: the same
    tags and grid points as the CLI's report, every tag seen; calibrate equals the CLI's."""
    board_dir = tmp_path / "board"
    run_artuga("make", "board", "--pattern", "aprilgrid", "--tags", "6x4", "--tag", "30mm",
               "--spacing", "0.3", "--out", board_dir)
    board = board_dir / "board.json"
    [png] = board_dir.glob("aprilgrid-*.png")
    views = pinhole_views(cv2.imread(str(png), cv2.IMREAD_GRAYSCALE), tmp_path)
    cli = artuga_json("detect-board", "--json", "--board", board, *views)
    for path, report in zip(views, cli):
        found = artuga.detect_board(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), board)
        assert found.found == report["found"] is True and found.pattern == "aprilgrid"
        assert [t["id"] for t in found.tags] == [t["id"] for t in report["tags"]] == \
            list(range(24))
        assert found.points.shape == (96, 2) and not np.isnan(found.points).any()
        for tag in report["tags"]:
            got = found.points[tag["point_ids"]]
            assert np.abs(got - np.array(tag["corners"])).max() <= CORNER_TOLERANCE_PX
    calibration_equals_the_cli(views, board, tmp_path)


def test_charuco_detection_and_calibration_equal_the_cli(tmp_path):
    """OpenCV's ChArUco board through the bindings, on six pinhole views of its print: the same
    corner ids, corners and markers as the CLI's report; calibrate equals the CLI's."""
    board_dir = tmp_path / "board"
    run_artuga("make", "board", "--pattern", "charuco", "--squares", "5x7", "--square", "40mm",
               "--marker", "20mm", "--dict", "6x6_250", "--out", board_dir)
    board = board_dir / "board.json"
    [png] = board_dir.glob("charuco-*.png")
    views = pinhole_views(cv2.imread(str(png), cv2.IMREAD_GRAYSCALE), tmp_path)
    cli = artuga_json("detect-board", "--json", "--board", board, *views)
    for path, report in zip(views, cli):
        found = artuga.detect_board(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), board)
        assert found.found == report["found"] is True and found.pattern == "charuco"
        assert found.charuco_ids.tolist() == report["charuco_ids"] == list(range(24))
        assert [m["id"] for m in found.markers] == list(range(17))
        assert np.abs(found.charuco_corners - np.array(report["charuco_corners"])).max() <= \
            CORNER_TOLERANCE_PX
        assert found.points.shape == (24, 2) and not np.isnan(found.points).any()
    calibration_equals_the_cli(views, board, tmp_path)


def test_lidar_detection_equals_the_cli(tmp_path):
    cloud = tmp_path / "scan.pcd"
    run_artuga("render", "lidar", "--kit", "--distance", "2.5", "--out", cloud,
               "--encoding", "ascii")
    cli = artuga_json("lidar", "detect", "--json", cloud)[0]["detections"]
    assert cli
    o3d_points = _read_ascii_pcd(cloud)
    ours = artuga.lidar.detect(o3d_points["array"], fields=o3d_points["fields"])
    assert [d.id for d in ours] == [d["id"] for d in cli]
    for d, c in zip(ours, cli):
        assert np.abs(d.centre - c["centre"]).max() <= 1e-12
        assert np.abs(d.normal - c["normal"]).max() <= 1e-12
        assert d.report == c
    # Organised (H, W, K) arrays are read as organised clouds.
    h, w = o3d_points["height"], o3d_points["width"]
    if h > 1:
        grid = o3d_points["array"].reshape(h, w, -1)
        assert [d.id for d in artuga.lidar.detect(grid, fields=o3d_points["fields"])] == \
            [d["id"] for d in cli]


def _read_ascii_pcd(path: Path) -> dict:
    """An ASCII PCD's fields and points as float64 (the columns artuga.lidar.detect names)."""
    lines = path.read_text().splitlines()
    header = {}
    for i, line in enumerate(lines):
        key, _, value = line.partition(" ")
        header[key] = value.split()
        if key == "DATA":
            body = lines[i + 1:]
            break
    fields = header["FIELDS"]
    keep = [i for i, f in enumerate(fields) if f in artuga.lidar.FIELDS]
    data = np.array([[float(v) for v in row.split()] for row in body], dtype=np.float64)
    return {"fields": [fields[i] for i in keep], "array": np.ascontiguousarray(data[:, keep]),
            "width": int(header["WIDTH"][0]), "height": int(header["HEIGHT"][0])}


def test_fusion_equals_the_cli(tmp_path):
    entries = [
        {"visual": {"position": [0.01, -0.02, 1.5]}, "thermal": {"position": [0.0, 0.0, 1.52]},
         "lidar": {"position": [0.02, 0.01, 1.49], "confidence": 0.5}},
        {"visual": {"position": None}, "thermal": {"position": [0.1, 0.0, 3.0]},
         "lidar": {"position": None}},
    ]
    path = tmp_path / "in.json"
    path.write_text(json.dumps(entries))
    for weights in ("paper", "table1"):
        cli = artuga_json("fuse", path, "--weights", weights)
        ours = artuga.fuse(entries, weights=weights)
        assert len(ours) == len(cli)
        for f, c in zip(ours, cli):
            assert f.position.tolist() == c["position"] and f.contributed == c["contributed"]
            assert f.weights == c.get("weights")
    one = artuga.fuse(visual=[0.01, -0.02, 1.5], thermal=[0.0, 0.0, 1.52], lidar=None)
    single = tmp_path / "one.json"
    single.write_text(json.dumps({"visual": {"position": [0.01, -0.02, 1.5]},
                                  "thermal": {"position": [0.0, 0.0, 1.52]},
                                  "lidar": {"position": None}}))
    assert one.position.tolist() == artuga_json("fuse", single)["position"]


def test_make_writes_the_cli_files(tmp_path):
    run_artuga("make", "marker", "--id", "3", "--size", "50mm", "--format", "svg,pdf,png",
               "--out", tmp_path / "cli")
    made = artuga.make("marker", out=tmp_path / "py", id=3, size="50mm", format="svg,pdf,png")
    assert set(made.files) == {p.name for p in (tmp_path / "cli").iterdir()}
    for name in made.files:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    # Kebab-case keys are spelled with underscores.
    run_artuga("make", "board", "--cols", "4", "--rows", "11", "--spacing", "30mm",
               "--out", tmp_path / "cli-board")
    board = artuga.make("board", out=tmp_path / "py-board", cols=4, rows=11, spacing="30mm")
    assert (tmp_path / "py-board" / "board.json").read_bytes() == \
        (tmp_path / "cli-board" / "board.json").read_bytes()
    assert board.files[-1] == "manifest.json"


REAL_SETS = [
    ("aprilgrid_rs", "truth.json"),
    ("kerbaljeb_ece499", "groundtruth.json"),
    ("ubiquity_fiducials", "groundtruth.json"),
    ("opencv_contrib_aruco", "groundtruth.json"),
]


@pytest.mark.parametrize("folder,truth", REAL_SETS)
def test_real_photos_equal_the_cli(folder, truth):
    """On other people's photos (8- and 16-bit gray PNGs, RGB PNGs, JPEGs) the bindings give
    the CLI's detections."""
    root = REALDATA / folder
    if not (root / truth).is_file():
        pytest.skip(f"REAL DATA ABSENT: {root / truth} is missing (set ARTUGA_REALDATA or put "
                    f"../shared/realdata beside the repo)")
    entries = json.loads((root / truth).read_text())
    if isinstance(entries, dict):
        entries = [dict(image=k, **v) for k, v in entries.items()
                   if isinstance(v, dict) and "dict" in v]
    checked = 0
    for entry in entries:
        path = root / entry["image"]
        # A dictionary file of the set (tutorial_dict.yml) is named by its file name.
        dictionary = entry["dict"]
        if (root / dictionary).is_file():
            dictionary = str(root / dictionary)
        cli = artuga_json("detect", "--json", "--dict", dictionary, path)[0]["detections"]
        if path.suffix.lower() == ".png":
            image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
            order = "bgr"
        else:
            image, order = artuga.read_gray(path), "rgb"
        ours = artuga.Detector(dictionary).detect(image, order=order)
        print(f"{folder}/{entry['image']}: {image.dtype} {image.shape}: {len(ours)} markers "
              f"(CLI {len(cli)})")
        same_detections(ours, cli)
        checked += len(cli)
    assert checked > 0


def test_the_readme_python_blocks_run(tmp_path):
    """The README's Python blocks run as written, in a folder holding `frames/` (two renders),
    and print what they say: the first the marker of its render, the second every frame's."""
    import re
    import sys
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    section = readme.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 2, "the quick start and the process pool"
    frames = tmp_path / "frames"
    frames.mkdir()
    for i, flags in enumerate([["--distance", "2"], ["--distance", "3", "--id", "5"]]):
        run_artuga("render", *flags, "--out", frames / f"f{i}.png")
    outputs = []
    for i, block in enumerate(blocks):
        script = tmp_path / f"block{i}.py"
        script.write_text(block)
        result = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                                text=True, timeout=300)
        assert result.returncode == 0, f"README block {i} failed:\n{block}\n{result.stderr}"
        outputs.append(result.stdout)
    assert outputs[0].startswith("0 [[")
    assert (tmp_path / "marker-7" / "manifest.json").is_file()
    assert re.search(r"^f0\.png \[\(0, ", outputs[1], flags=re.M)
    assert re.search(r"^f1\.png \[\(5, ", outputs[1], flags=re.M)


def test_random_arrays_never_crash_the_interpreter():
    """A seeded sweep of arrays of every shape and dtype class through detect and lidar.detect:
    each gives a result or a ValueError naming the field, never a crash."""
    rng = np.random.default_rng(20)
    detector = artuga.Detector("4x4_50", inverted=True)
    dtypes = [np.uint8, np.uint16, np.int32, np.float32, np.float64, np.bool_, np.int8]
    for _ in range(300):
        ndim = int(rng.integers(0, 5))
        shape = tuple(int(v) for v in rng.integers(0, 40, ndim))
        dtype = dtypes[int(rng.integers(len(dtypes)))]
        data = (rng.random(shape) * 300).astype(dtype)
        if rng.random() < 0.3 and data.ndim >= 2:
            data = data[::2, ::-1]
        try:
            found = detector.detect(data)
            assert isinstance(found, list)
        except ValueError as e:
            assert str(e).startswith("image: ") and "\n" not in str(e)
        cloud = rng.normal(size=shape).astype(dtype)
        if cloud.size and rng.random() < 0.3 and np.issubdtype(cloud.dtype, np.floating):
            cloud.flat[int(rng.integers(cloud.size))] = np.nan
        try:
            artuga.lidar.detect(cloud)
        except ValueError as e:
            assert str(e).split(":")[0] in ("points", "fields", "cloud") and "\n" not in str(e), e

"""The grid boards calibrated back through distorted cameras, beside OpenCV on the same views.

Each pattern (checkerboard, AprilGrid, ChArUco) is rendered by `artuga render --design
<manifest>` through a distorted copy of each paper preset (visual 1440x1080: printed; thermal
640x512: the board's heated kit as built, white-hot), from 12 poses. `artuga calibrate` and
OpenCV's `calibrateCamera` (on OpenCV's own detections: `findChessboardCornersSB`, the
`DICT_APRILTAG_36h11` tags with their corners placed by board.json, or `CharucoDetector`'s
corners matched to the board by `CharucoBoard.matchImagePoints`, OpenCV 5's replacement for
`calibrateCameraCharuco`; the same distortion model as ours: k3 fixed) run on the same views. Ours must land within the issue's tolerances of
the truth (fx, fy within 0.2 %, cx, cy within 1 px, k1 within 0.01); OpenCV's result is printed
beside it (it is the peer's figure, not a requirement: measured, its cx on the thermal
checkerboard is 1.1 px off).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import peer_module, read_gray, run_artuga
from test_aprilgrid import opencv_tags, printed_order

cv2 = peer_module("cv2")
np = peer_module("numpy")

CAMERAS = {
    # The presets (45 and 50 degree horizontal fields) with barrel distortion.
    "visual": dict(width=1440, height=1080, fx=1738.2, fy=1738.2, cx=719.5, cy=539.5,
                   dist=[-0.1, 0.05, 0.0, 0.0, 0.0]),
    "thermal": dict(width=640, height=512, fx=686.2, fy=686.2, cx=319.5, cy=255.5,
                    dist=[-0.2, 0.1, 0.0, 0.0, 0.0]),
}
# (pattern, modality): the board's flags and the distance (m) at the poses' factor 1.
CASES = {
    ("checkerboard", "visual"): (["--pattern", "checkerboard", "--squares", "9x6",
                                  "--square", "30mm"], 0.75),
    ("checkerboard", "thermal"): (["--pattern", "checkerboard", "--squares", "9x6",
                                   "--square", "30mm"], 0.45),
    ("aprilgrid", "visual"): (["--pattern", "aprilgrid", "--tags", "4x3", "--tag", "50mm"], 0.75),
    # 80 mm tags at 0.7 m (10 px per cell). With the visual case's 50 mm tags at 0.45 m (7.6 px
    # per cell) the thermal render's blur leaves the tag corners 0.6-1.1 px off: measured, ours
    # calibrate to k1 -0.28 and cx 8 px off there while OpenCV reads none of the 12 views. That
    # is the thermal camera's resolution, not the board's.
    ("aprilgrid", "thermal"): (["--pattern", "aprilgrid", "--tags", "4x3", "--tag", "80mm"], 0.7),
    # 0.6 m: the 200 x 280 mm board then spans most of the image's height. At 0.75 m the views
    # leave the edges uncovered: measured, ours cy 1.16 px off and OpenCV's cx 1.46 px.
    ("charuco", "visual"): (["--pattern", "charuco", "--squares", "5x7", "--square", "40mm",
                             "--marker", "20mm", "--dict", "6x6_250"], 0.6),
    # Markers of 4x4 cells, 7.5 mm each, at 0.7 m (7.4 px per cell) for the same reason.
    ("charuco", "thermal"): (["--pattern", "charuco", "--squares", "6x5", "--square", "60mm",
                              "--marker", "45mm", "--dict", "4x4_50"], 0.7),
}
# (tilt, yaw, roll degrees, x, y as a fraction of the distance, distance factor)
POSES = [(-30, 0, 0, 0.0, 0.0, 1.0), (30, 0, 10, 0.05, 0.0, 1.1), (0, -30, -10, 0.0, 0.05, 0.9),
         (0, 30, 20, -0.05, 0.0, 1.2), (20, 20, 45, 0.1, 0.05, 1.0), (-20, -25, -30, -0.1, -0.05, 1.1),
         (25, -20, 90, 0.0, 0.1, 1.0), (-25, 25, 0, 0.1, -0.08, 1.3), (10, 35, 5, -0.12, 0.06, 1.2),
         (-35, 10, -15, 0.08, 0.1, 1.0), (15, -35, 30, -0.1, -0.1, 1.1), (0, 0, 0, 0.0, 0.0, 1.4)]


def opencv_charuco(gray, board_json: Path):
    """OpenCV 5's ChArUco calibration input for one view: `CharucoDetector`'s corners with the
    object points `matchImagePoints` gives them (what `calibrateCameraCharuco` did in OpenCV 4)."""
    p = json.loads(board_json.read_text())
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, p["dictionary"]))
    board = cv2.aruco.CharucoBoard(tuple(p["size"]), p["squareLength"], p["markerLength"],
                                   dictionary)
    board.setLegacyPattern(p["legacyPattern"])
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(gray)
    if ids is None:
        return None, None
    obj, img = board.matchImagePoints(corners, ids)
    return obj.reshape(-1, 3).astype(np.float32), img.reshape(-1, 2).astype(np.float32)


def camera_file(path: Path, c: dict) -> Path:
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", c["width"])
    fs.write("image_height", c["height"])
    fs.write("camera_matrix", np.array([[c["fx"], 0, c["cx"]], [0, c["fy"], c["cy"]], [0, 0, 1]]))
    fs.write("distortion_coefficients", np.array([c["dist"]]))
    fs.release()
    return path


@pytest.mark.parametrize("pattern,modality", list(CASES))
def test_a_grid_board_calibrates_back_beside_opencv(tmp_path, pattern, modality):
    kit = tmp_path / "kit"
    flags, distance = CASES[(pattern, modality)]
    run_artuga("make", "board", *flags, "--format", "dxf", "--out", kit)
    truth = CAMERAS[modality]
    cam = camera_file(tmp_path / "truth.yaml", truth)
    views = []
    for k, (tilt, yaw, roll, x, y, f) in enumerate(POSES):
        d = distance * f
        png = tmp_path / f"view{k:02}.png"
        run_artuga("render", modality, "--design", kit / "manifest.json", "--camera", cam,
                   "--distance", f"{d}", "--x", f"{x * d}", "--y", f"{y * d}", "--tilt", f"{tilt}",
                   "--yaw", f"{yaw}", "--roll", f"{roll}", "--seed", f"{k}", "--out", png)
        views.append(png)
    run_artuga("calibrate", *views, "--board", kit / "board.json", "--out", tmp_path / "cam.yaml")
    ours = json.loads((tmp_path / "cam.report.json").read_text())["camera"]
    # OpenCV on the same views, with its own detector.
    board = json.loads((kit / "board.json").read_text())
    objp = np.array(board["object_points_m"], dtype=np.float32)
    obj, img = [], []
    for png in views:
        gray = read_gray(png)
        if pattern == "checkerboard":
            found, corners = cv2.findChessboardCornersSB(gray, (8, 5))
            if found:
                obj.append(objp)
                img.append(corners.reshape(-1, 2).astype(np.float32))
        elif pattern == "charuco":
            o, i = opencv_charuco(gray, kit / "opencv_board.json")
            if o is not None and len(o) >= 6:
                obj.append(o)
                img.append(i)
        else:
            tags = opencv_tags(gray)
            o = [objp[p] for t, c in tags.items() for p in board["tag_point_ids"][t]]
            i = [px for c in tags.values() for px in printed_order(c)]
            if len(tags) >= 4:
                obj.append(np.array(o, dtype=np.float32))
                img.append(np.array(i, dtype=np.float32))
    size = (truth["width"], truth["height"])
    mine = {"fx": ours["fx"], "fy": ours["fy"], "cx": ours["cx"], "cy": ours["cy"],
            "k1": ours["distortion"][0]}
    beside = f"OpenCV read {len(obj)} of {len(views)} views"
    if len(obj) >= 3:
        rms, k, dist, _, _ = cv2.calibrateCamera(obj, img, size, None, None,
                                                 flags=cv2.CALIB_FIX_K3)
        beside += (f" (RMS {rms:.3f}): fx {k[0, 0]:.2f} fy {k[1, 1]:.2f} cx {k[0, 2]:.2f} "
                   f"cy {k[1, 2]:.2f} k1 {dist.ravel()[0]:.4f}")
    print(f"{pattern} {modality}: truth fx {truth['fx']} cx {truth['cx']} cy {truth['cy']} k1 "
          f"{truth['dist'][0]}; artuga fx {mine['fx']:.2f} fy {mine['fy']:.2f} cx {mine['cx']:.2f} "
          f"cy {mine['cy']:.2f} k1 {mine['k1']:.4f}; {beside}")
    assert abs(mine["fx"] / truth["fx"] - 1) < 0.002, mine
    assert abs(mine["fy"] / truth["fy"] - 1) < 0.002, mine
    assert abs(mine["cx"] - truth["cx"]) < 1.0, mine
    assert abs(mine["cy"] - truth["cy"]) < 1.0, mine
    assert abs(mine["k1"] - truth["dist"][0]) < 0.01, mine

"""Files for the calibration and ROS tools (#17), read by a strict YAML reader (PyYAML's
safe_load, as ROS's Python tools and Kalibr load them) and checked against our own geometry:

- `make board` writes `kalibr_target.yaml` (Kalibr's circlegrid target);
- `make array` writes `fiducial_map.txt` (fiducial_slam's map), `apriltag_bundle.yaml`
  (apriltag_ros's tag bundle, for AprilTag dictionaries) and, for dictionaries the ArUco
  library does not predefine, `markermap_dictionary.txt` named by `markermap.yml`;
- `calibrate` writes a ROS camera_info whose camera_name is a valid ROS name.
"""

from __future__ import annotations

import json
import re
import subprocess

import pytest

from conftest import artuga_bin, opencv_code, opencv_dict, peer_module, run_artuga, run_example

yaml = peer_module("yaml")
np = peer_module("numpy")
cv2 = peer_module("cv2")

# Poses are written in Rust's shortest round-trip form; quaternions and Euler angles are
# derived from the rotation, so they agree with M_g_mi to rounding (a few ulps of 1).
ROTATION = 1e-12
POSITION_M = 1e-15
ROS_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def quaternion_matrix(w, x, y, z):
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def test_kalibr_target_matches_the_board(tmp_path):
    out = tmp_path / "board"
    run_artuga("make", "board", "--cols", "5", "--rows", "9", "--out", out)
    target = yaml.safe_load((out / "kalibr_target.yaml").read_text())
    board = json.loads((out / "board.json").read_text())
    assert target == {"target_type": "circlegrid", "targetCols": 5, "targetRows": 9,
                      "spacingMeters": board["spacing_m"], "asymmetricGrid": True}
    # Kalibr's asymmetric layout, ((2c + r mod 2) s, r s, 0), is the board's object points.
    s = target["spacingMeters"]
    points = [((2 * c + r % 2) * s, r * s, 0.0)
              for r in range(target["targetRows"]) for c in range(target["targetCols"])]
    np.testing.assert_allclose(points, board["object_points_m"], rtol=0, atol=1e-15)
    manifest = json.loads((out / "manifest.json").read_text())
    assert "kalibr_target.yaml" in json.dumps(manifest)


@pytest.fixture(scope="module")
def apriltag_array(tmp_path_factory):
    out = tmp_path_factory.mktemp("tag_array") / "array"
    run_artuga("make", "array", "--dict", "apriltag_36h11", "--out", out)
    return out, json.loads((out / "array.json").read_text())


def test_apriltag_bundle_poses_are_the_pose_table(apriltag_array):
    out, table = apriltag_array
    bundle = yaml.safe_load((out / "apriltag_bundle.yaml").read_text())
    assert bundle["standalone_tags"] == []
    (only,) = bundle["tag_bundles"]
    layout = only["layout"]
    assert [t["id"] for t in layout] == [m["id"] for m in table["markers"]]
    for tag, marker in zip(layout, table["markers"]):
        g_mi = np.array(marker["M_g_mi"])
        assert tag["size"] == marker["side_m"]
        np.testing.assert_allclose([tag["x"], tag["y"], tag["z"]], g_mi[:3, 3], rtol=0, atol=POSITION_M)
        q = np.array([tag["qw"], tag["qx"], tag["qy"], tag["qz"]])
        assert abs(np.linalg.norm(q) - 1) < ROTATION
        np.testing.assert_allclose(quaternion_matrix(*q), g_mi[:3, :3], rtol=0, atol=ROTATION)


def test_fiducial_slam_map_lines_are_the_pose_table(apriltag_array):
    out, table = apriltag_array
    lines = (out / "fiducial_map.txt").read_text().splitlines()
    assert len(lines) == len(table["markers"])
    for line, marker in zip(lines, table["markers"]):
        fields = line.split()
        # fiducial_slam's loadMap scans "%d %lf %lf %lf %lf %lf %lf %lf %d".
        assert len(fields) == 9, line
        fid, numbers, observations = int(fields[0]), [float(f) for f in fields[1:8]], int(fields[8])
        assert fid == marker["id"] and observations >= 1
        g_mi = np.array(marker["M_g_mi"])
        np.testing.assert_allclose(numbers[:3], g_mi[:3, 3], rtol=0, atol=POSITION_M)
        rx, ry, rz = np.radians(numbers[3:6])
        np.testing.assert_allclose(rot_z(rz) @ rot_y(ry) @ rot_x(rx), g_mi[:3, :3], rtol=0, atol=ROTATION)
        assert numbers[6] == 0.0


def test_markermap_names_arucos_dictionary_or_writes_one(apriltag_array, tmp_path):
    out, _ = apriltag_array
    tag_map = cv2.FileStorage(str(out / "markermap.yml"), cv2.FILE_STORAGE_READ)
    assert tag_map.getNode("aruco_bc_dict").string() == "TAG36h11"
    tag_map.release()
    assert not (out / "markermap_dictionary.txt").exists()
    default = tmp_path / "array"
    run_artuga("make", "array", "--out", default)
    assert not (default / "apriltag_bundle.yaml").exists(), "4x4_50 is no AprilTag family"
    fs = cv2.FileStorage(str(default / "markermap.yml"), cv2.FILE_STORAGE_READ)
    assert fs.getNode("aruco_bc_dict").string() == "markermap_dictionary.txt"
    fs.release()
    # ArUco's Dictionary::loadFromFile format: "name N", "nbits B", then B-character codes.
    lines = (default / "markermap_dictionary.txt").read_text().splitlines()
    assert lines[0] == "name 4x4_50" and lines[1] == "nbits 16"
    reference = opencv_dict("4x4_50")
    codes = lines[2:]
    assert len(codes) == 50
    for i, code in enumerate(codes):
        assert code == "".join(str(int(b)) for b in opencv_code(reference, i).ravel()), i


@pytest.fixture(scope="module")
def board_samples(tmp_path_factory):
    return run_example("board_samples", tmp_path_factory.mktemp("board_samples"))


def calibrate(board_samples, out, *extra):
    truth = json.loads((board_samples / "truth.json").read_text())["visual"]
    files = [board_samples / v["file"] for v in truth["views"]]
    command = [str(artuga_bin()), "calibrate", *map(str, files), "--board",
               str(board_samples / "board.json"), "--out", str(out), *extra]
    return subprocess.run(command, capture_output=True, text=True, timeout=600)


def test_camera_info_has_a_valid_ros_camera_name(board_samples, tmp_path):
    result = calibrate(board_samples, tmp_path / "my-cam.v2.yaml")
    assert result.returncode == 0, result.stderr
    info = yaml.safe_load((tmp_path / "my-cam.v2.ros.yaml").read_text())
    assert info["camera_name"] == "my_cam_v2"
    assert ROS_NAME.match(info["camera_name"])
    assert isinstance(info["image_width"], int) and isinstance(info["image_height"], int)
    for key, shape in [("camera_matrix", (3, 3)), ("distortion_coefficients", (1, 5)),
                       ("rectification_matrix", (3, 3)), ("projection_matrix", (3, 4))]:
        m = info[key]
        assert (m["rows"], m["cols"]) == shape and len(m["data"]) == shape[0] * shape[1], key
        assert all(isinstance(v, float) for v in m["data"]), key
    assert info["distortion_model"] == "plumb_bob"

    named = calibrate(board_samples, tmp_path / "b.yaml", "--camera-name", "front_left")
    assert named.returncode == 0, named.stderr
    assert yaml.safe_load((tmp_path / "b.ros.yaml").read_text())["camera_name"] == "front_left"

    bad = calibrate(board_samples, tmp_path / "c.yaml", "--camera-name", "front-left")
    assert bad.returncode == 2
    assert len(bad.stderr.strip().splitlines()) == 1 and "camera-name" in bad.stderr, bad.stderr
    assert not (tmp_path / "c.yaml").exists()

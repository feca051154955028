"""OpenCV's FileStorage both ways for every YAML artuga reads (#17): cv2.FileStorage reads ours,
writes it back its own way, and artuga reads that copy to the same result.

FileStorage's writer wraps long sequences over several lines, writes `{ id:0, … }` flow
mappings without a blank after the colon, `!!opencv-matrix` tags, a lone `-` before a nested
block, and `%YAML 1.2` (OpenCV 5) where OpenCV 4 and the ArUco library write `%YAML:1.0`; the
copies here are written by cv2 (OpenCV 5.1), also with the older header, and in flow and block
style. The MarkerMap copy is written the way the ArUco library's `MarkerMap::saveToFile` does
(`aruco_bc_*` keys, a sequence of flow mappings `{ id, corners: [ [x, y, z] × 4 ] }`).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import peer_module, run_artuga, run_example

cv2 = peer_module("cv2")
np = peer_module("numpy")

# Our files and cv2's copies hold the same doubles (cv2 writes 17 significant digits, which
# round-trip), and the trackers are deterministic, so results agree to rounding alone.
SAME_M = 1e-9
SAME_PX = 1e-9


def is_matrix(node) -> bool:
    return node.isMap() and {"rows", "cols", "dt", "data"} <= set(node.keys())


def copy_node(fs, name: str, node, flow: bool) -> None:
    """Writes `node` (read by cv2) under `name` (empty inside sequences) with cv2's writer."""
    if is_matrix(node):
        fs.write(name, node.mat())
    elif node.isMap():
        fs.startWriteStruct(name, cv2.FILE_NODE_MAP | (cv2.FILE_NODE_FLOW if flow else 0))
        for key in node.keys():
            copy_node(fs, key, node.getNode(key), flow)
        fs.endWriteStruct()
    elif node.isSeq():
        fs.startWriteStruct(name, cv2.FILE_NODE_SEQ | (cv2.FILE_NODE_FLOW if flow else 0))
        for i in range(node.size()):
            copy_node(fs, "", node.at(i), flow)
        fs.endWriteStruct()
    elif node.isInt():
        fs.write(name, int(node.real()))
    elif node.isReal():
        fs.write(name, node.real())
    elif node.isString():
        fs.write(name, node.string())
    else:
        raise AssertionError(f"{name}: a node kind this copy does not handle")


def rewrite(source: Path, target: Path, flow: bool = False, old_header: bool = False) -> Path:
    """`source` as cv2.FileStorage reads it, written back by cv2.FileStorage into `target`."""
    reader = cv2.FileStorage(str(source), cv2.FILE_STORAGE_READ)
    assert reader.isOpened(), f"OpenCV cannot read our {source.name}"
    root = reader.root()
    assert root.isMap() and root.keys(), f"OpenCV reads nothing in our {source.name}"
    writer = cv2.FileStorage(str(target), cv2.FILE_STORAGE_WRITE)
    for key in root.keys():
        copy_node(writer, key, root.getNode(key), flow)
    writer.release()
    reader.release()
    if old_header:
        text = target.read_text()
        assert text.startswith("%YAML 1.2\n")
        target.write_text("%YAML:1.0\n" + text[len("%YAML 1.2\n"):])
    return target


def save_markermap_like_aruco(source: Path, target: Path) -> Path:
    """Our MarkerMap read by cv2 and written as ArUco 3's MarkerMap::saveToFile writes one."""
    reader = cv2.FileStorage(str(source), cv2.FILE_STORAGE_READ)
    markers = reader.getNode("aruco_bc_markers")
    assert markers.isSeq() and markers.size() == reader.getNode("aruco_bc_nmarkers").real()
    fs = cv2.FileStorage(str(target), cv2.FILE_STORAGE_WRITE)
    fs.write("aruco_bc_dict", reader.getNode("aruco_bc_dict").string())
    fs.write("aruco_bc_nmarkers", int(markers.size()))
    fs.write("aruco_bc_mInfoType", int(reader.getNode("aruco_bc_mInfoType").real()))
    fs.startWriteStruct("aruco_bc_markers", cv2.FILE_NODE_SEQ)
    for i in range(markers.size()):
        m = markers.at(i)
        corners = m.getNode("corners")
        assert corners.size() == 4
        fs.startWriteStruct("", cv2.FILE_NODE_MAP | cv2.FILE_NODE_FLOW)
        fs.write("id", int(m.getNode("id").real()))
        fs.startWriteStruct("corners", cv2.FILE_NODE_SEQ | cv2.FILE_NODE_FLOW)
        for k in range(4):
            point = corners.at(k)
            fs.startWriteStruct("", cv2.FILE_NODE_SEQ | cv2.FILE_NODE_FLOW)
            for a in range(3):
                fs.write("", point.at(a).real())
            fs.endWriteStruct()
        fs.endWriteStruct()
        fs.endWriteStruct()
    fs.endWriteStruct()
    fs.release()
    reader.release()
    return target


@pytest.fixture(scope="module")
def samples(tmp_path_factory) -> Path:
    return run_example("array_samples", tmp_path_factory.mktemp("array_samples"))


def track(samples: Path, array: Path, camera: Path):
    truth = json.loads((samples / "truth.json").read_text())
    images = [samples / t["file"] for t in truth]
    result = run_artuga("track", "--json", *images, "--array", array, "--camera", camera)
    return [np.array(r["camera_position"]) for r in json.loads(result.stdout)]


def test_track_reads_markermaps_and_cameras_that_opencv_wrote(samples, tmp_path):
    reference = track(samples, samples / "array.json", samples / "camera.yaml")
    # The map names ArUco's dictionary file written beside it (4x4_50 is OpenCV's only).
    dictionary = samples / "markermap_dictionary.txt"
    (tmp_path / dictionary.name).write_text(dictionary.read_text())
    aruco = save_markermap_like_aruco(samples / "markermap.yml", tmp_path / "aruco_map.yml")
    text = aruco.read_text()
    # The copy has what made the old reader refuse it: corner lists wrapped over lines.
    assert any(line.rstrip().endswith(",") for line in text.splitlines()), text[:400]
    old = tmp_path / "aruco_map_opencv4.yml"
    old.write_text("%YAML:1.0\n" + text[len("%YAML 1.2\n"):])
    block = rewrite(samples / "markermap.yml", tmp_path / "block_map.yml")
    camera = rewrite(samples / "camera.yaml", tmp_path / "camera_cv.yml")
    flow_camera = rewrite(samples / "camera.yaml", tmp_path / "camera_flow.yml", flow=True,
                          old_header=True)
    for array, cam in [(aruco, samples / "camera.yaml"), (old, camera), (block, flow_camera),
                       (samples / "markermap.yml", camera)]:
        positions = track(samples, array, cam)
        assert len(positions) == len(reference)
        for mine, ref in zip(positions, reference):
            assert np.linalg.norm(mine - ref) < SAME_M, (array.name, cam.name, mine, ref)


def test_every_array_yaml_we_write_is_read_by_opencv(tmp_path):
    out = tmp_path / "array"
    run_artuga("make", "array", "--out", out)
    for name in ["array.yaml", "markermap.yml"]:
        reader = cv2.FileStorage(str(out / name), cv2.FILE_STORAGE_READ)
        assert reader.isOpened(), name
        key = "markers" if name == "array.yaml" else "aruco_bc_markers"
        assert reader.getNode(key).size() == 9, name
        reader.release()
    reader = cv2.FileStorage(str(out / "array.yaml"), cv2.FILE_STORAGE_READ)
    first = reader.getNode("markers").at(0)
    assert first.getNode("M_mi_g").mat().shape == (4, 4)
    assert first.getNode("corners_g").mat().shape == (4, 3)
    reader.release()


def test_detect_board_reads_a_board_yaml_that_opencv_wrote(tmp_path):
    out = tmp_path / "board"
    run_artuga("make", "board", "--out", out)
    image = tmp_path / "board.png"
    run_artuga("render", "--design", out / "manifest.json", "--kind", "board", "--distance", "0.8",
               "--out", image)
    copies = [rewrite(out / "board.yaml", tmp_path / "board_cv.yaml"),
              rewrite(out / "board.yaml", tmp_path / "board_flow.yaml", flow=True, old_header=True)]
    # cv2 wraps the 44 x 3 object points over many lines.
    assert len(copies[0].read_text().splitlines()) > 20
    reference = json.loads(run_artuga("detect-board", "--json", image, "--board",
                                      out / "board.json").stdout)
    assert reference[0]["found"], reference
    for copy in copies:
        theirs = json.loads(run_artuga("detect-board", "--json", image, "--board", copy).stdout)
        a = np.array(reference[0]["centres"], dtype=float)
        b = np.array(theirs[0]["centres"], dtype=float)
        assert a.shape == b.shape and np.abs(a - b).max() < SAME_PX, copy.name


@pytest.mark.parametrize("named", [False, True])
def test_dictionaries_that_opencv_wrote_read_as_opencv_reads_them(tmp_path, named):
    """`Dictionary.writeDictionary` at the top level and under a name (OpenCV 4.7+): same codes."""
    dictionary = cv2.aruco.extendDictionary(30, 5)
    path = tmp_path / "mine.yml"
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    if named:
        dictionary.writeDictionary(fs, "mine")
    else:
        dictionary.writeDictionary(fs)
    fs.release()
    ours = json.loads(run_artuga("dict", "show", path, "--json").stdout)
    assert ours["bits"] == 5 and len(ours["codes"]) == 30
    for i, code in enumerate(ours["codes"]):
        bits = cv2.aruco.Dictionary.getBitsFromByteList(dictionary.bytesList[i:i + 1], 5)
        assert code == "".join(str(int(b)) for b in bits.ravel()), i

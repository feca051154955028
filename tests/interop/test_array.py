"""The spatial array with real peers: OpenCV builds a cv2.aruco.Board from our export and its
solvePnP agrees with `artuga track`; trimesh reads the body and plate models; ezdxf the film.

Renders: `examples/array_samples.rs` (the default array from 6 viewpoints at 1-1.5 m through the
visual preset, noise sigma 1 DN).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import peer_module, run_artuga, run_example

cv2 = peer_module("cv2")
np = peer_module("numpy")
trimesh = peer_module("trimesh")
ezdxf = peer_module("ezdxf")

# OpenCV's solvePnP (iterative LM on the matched corners of its own detector) and our joint
# tracker on the same image: the bound, held on the renders at 1.0-1.2 m. At 1.5 m
# OpenCV's own corners put its estimate ~1.3 mm off the truth (printed), so the two are
# compared with the truth instead there.
AGREEMENT_M = 0.001
AGREEMENT_UP_TO_M = 1.2
# Our own error on these clean-ish renders (noise sigma 1): the joint tracker's 1 m figure in
# tests/array.rs is 0.24 mm; 1 mm leaves room for the 1.5 m views.
TRUTH_M = 0.001


@pytest.fixture(scope="module")
def samples(tmp_path_factory) -> Path:
    return run_example("array_samples", tmp_path_factory.mktemp("array_samples"))


def track_json(*args):
    return json.loads(run_artuga("track", "--json", *args).stdout)


@pytest.mark.parametrize("array_file", ["array.json", "markermap.yml"])
def test_opencv_board_pnp_agrees_with_track(samples, array_file):
    spec = json.loads((samples / "opencv_board.json").read_text())
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, spec["dictionary"]))
    board = cv2.aruco.Board(np.array(spec["objPoints"], dtype=np.float32), dictionary,
                            np.array(spec["ids"], dtype=np.int32))
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(dictionary, params)
    fs = cv2.FileStorage(str(samples / "camera.yaml"), cv2.FILE_STORAGE_READ)
    k, dist = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat()
    truth = json.loads((samples / "truth.json").read_text())
    ours = track_json(*[samples / t["file"] for t in truth], "--array", samples / array_file,
                      "--camera", samples / "camera.yaml")
    compared = 0
    for t, report in zip(truth, ours):
        gray = cv2.imread(str(samples / t["file"]), cv2.IMREAD_GRAYSCALE)
        corners, ids, _ = detector.detectMarkers(gray)
        assert ids is not None and len(ids) >= 2, f"{t['file']}: OpenCV found {ids}"
        obj, img = board.matchImagePoints(corners, ids)
        ok, rvec, tvec = cv2.solvePnP(obj, img, k, dist)
        assert ok
        r, _ = cv2.Rodrigues(rvec)
        theirs = (-r.T @ tvec).ravel()
        mine = np.array(report["camera_position"])
        true = np.array(t["camera_position"])
        d = float(np.linalg.norm(mine - theirs))
        print(f"{t['file']} at {t['distance_m']} m ({array_file}): artuga vs OpenCV {d * 1000:.3f} mm; "
              f"to truth artuga {np.linalg.norm(mine - true) * 1000:.3f} mm, OpenCV {np.linalg.norm(theirs - true) * 1000:.3f} mm")
        assert np.linalg.norm(mine - true) < TRUTH_M
        if t["distance_m"] <= AGREEMENT_UP_TO_M:
            assert d < AGREEMENT_M
            compared += 1
    assert compared >= 4


def test_array_models_and_film_read_back(tmp_path):
    out = tmp_path / "array"
    run_artuga("make", "array", "--out", out)
    body = trimesh.load(out / "body.stl")
    assert body.is_watertight
    lo, hi = body.bounds
    assert (lo >= [-250.001, -250.001, -0.001]).all() and (hi <= [250.001, 250.001, 126.001]).all()
    plates = sorted(out.glob("plate-*.stl"))
    assert len(plates) == 9
    for p in plates:
        mesh = trimesh.load(p)
        assert mesh.is_watertight, p.name
        lo, hi = mesh.bounds
        assert (lo >= [-250.001, -250.001, -0.001]).all() and (hi <= [250.001, 250.001, 126.001]).all(), p.name
    film = ezdxf.readfile(out / "film-top-id0.dxf")
    cuts = [e for e in film.modelspace() if e.dxftype() == "LWPOLYLINE" and e.dxf.layer == "CUT"]
    assert cuts, "the film has cut paths"
    table = json.loads((out / "array.json").read_text())
    assert [m["id"] for m in table["markers"]] == list(range(9))
    for m in table["markers"]:
        mg = np.array(m["M_mi_g"])
        gm = np.array(m["M_g_mi"])
        assert np.allclose(mg @ gm, np.eye(4), atol=1e-12)

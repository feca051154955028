"""artuga's synthetic renders judged by OpenCV: the ground truth is OpenCV's projection, the edges
sit where that projection puts them, and OpenCV's ArUco detector reads the right ids with
corners near the truth.

The renders come from the example binary `examples/render_samples.rs`, built and run once per
module with `cargo run --release --example render_samples`: clean (no blur, no noise) renders of
220 mm markers of 4x4_50, 6x6_250 and apriltag_36h11 at 0.5-3 m and tilts up to 50 degrees,
seen by the ArTuga paper's visual camera (1440x1080, 45 deg), its thermal camera's geometry
(640x512, 50 deg) and a distorted 1280x960 camera (the ROS aruco_detect test camera); and 8-bit
thermal renders (white-hot, black-hot) of the ArTuga kit. `truth.json` holds each render's ids,
corners, rvec and tvec; `camera-*.yml` / `camera-*.yaml` the cameras.

Measured with OpenCV 5.1 (printed by the tests, -s):
- cv2.projectPoints of the marker corners equals artuga's truth to ~1e-12 px (same lens model);
- edge positions measured from the pixels by exact area sums agree with cv2.projectPoints of
  the marker's edges: mean offset per edge <= 0.035 px (the 4x4 supersampling resolves an
  axis-aligned edge to 1/32 px), single rows <= 0.15 px;
- cv2.aruco.ArucoDetector (CORNER_REFINE_SUBPIX) finds every marker with corners ~0.2 px RMS
  and at most ~0.5 px from the truth. The residual is OpenCV's: its cornerSubPix pulls the
  corners of a black square inwards by ~0.1 px even on a frontal view (the area sums above put
  our edges within 0.035 px of the truth).

OpenCV quirk: when the white quiet zone is in front of a darker background, OpenCV groups the
quiet-zone square with the marker's border (they are closer than minMarkerDistanceRate); if the
quiet-zone square touches the image border the marker is lost. The renders therefore keep the
quiet zone 12 px inside the image (the pose moves back in 5 % steps from 0.5 m when it cannot).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import detect, opencv_dict, peer_module, run_example

cv2 = peer_module("cv2")
np = peer_module("numpy")

SIDE_M = 0.22
BITS = {"4x4_50": 4, "6x6_250": 6, "apriltag_36h11": 6}
# 8-bit levels of the default visual scene: reflectance 0.1 and 0.9 at full scale 255.
BLACK_DN, WHITE_DN = 26.0, 230.0

REPORT: dict[str, str] = {}


def render_samples(out: Path) -> Path:
    """Writes the example's samples into `out`."""
    return run_example("render_samples", out)


@pytest.fixture(scope="module")
def samples(tmp_path_factory) -> Path:
    return render_samples(tmp_path_factory.mktemp("renders"))


@pytest.fixture(scope="module")
def truth(samples) -> dict:
    return json.loads((samples / "truth.json").read_text())


def intrinsics(camera: dict):
    k = np.array([[camera["fx"], 0.0, camera["cx"]], [0.0, camera["fy"], camera["cy"]], [0.0, 0.0, 1.0]])
    return k, np.array(camera["distortion"], float)


def project(points, sample: dict, camera: dict):
    """cv2.projectPoints of target-frame points (metres) at the sample's pose."""
    k, d = intrinsics(camera)
    pts = np.asarray(points, float).reshape(-1, 1, 3)
    projected, _ = cv2.projectPoints(pts, np.array(sample["rvec"]), np.array(sample["tvec"]), k, d)
    return projected.reshape(-1, 2)


def to_target(pixels, sample: dict, camera: dict):
    """Where the rays of pixels meet the target plane z = 0 (target frame, metres), by OpenCV."""
    k, d = intrinsics(camera)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-15)
    n = cv2.undistortPoints(np.asarray(pixels, float).reshape(-1, 1, 2), k, d, None, None, None,
                            criteria).reshape(-1, 2)
    rays = np.c_[n, np.ones(len(n))]
    r, _ = cv2.Rodrigues(np.array(sample["rvec"]))
    t = np.array(sample["tvec"])
    s = (r[:, 2] @ t) / (rays @ r[:, 2])
    return ((s[:, None] * rays - t) @ r)[:, :2]


def edge_offsets(sample: dict, camera: dict, image) -> list[list[float]]:
    """Per edge of the black border, the offsets (px) between the edge measured in the image and
    OpenCV's projection of it, one per scan line.

    On each image row (for steep edges; columns otherwise) crossing the middle of an edge, a
    window of pixels from inside the black border cell to inside the white quiet-zone cell is
    summed: with exact area coverage, (sum of black fractions) is the distance from the window's
    black end to the edge. Windows are kept only where both ends map (by cv2.undistortPoints and
    the pose) into that edge's border cell and quiet-zone cell, away from the other edges."""
    h = SIDE_M / 2
    cell = SIDE_M / (BITS[sample["dict"]] + 2)
    corners = np.array([(-h, h), (h, h), (h, -h), (-h, -h)])
    img = image.astype(float)
    height, width = img.shape
    out = []
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        along_axis = (b - a) / np.linalg.norm(b - a)
        outward = np.array([-along_axis[1], along_axis[0]])  # corners run clockwise (y up): left of travel
        t = np.linspace(0.1, 0.9, 1601)
        line3 = a + t[:, None] * (b - a)
        poly = project(np.c_[line3, np.zeros(len(t))], sample, camera)
        d = poly[-1] - poly[0]
        rows = abs(d[1]) > abs(d[0])
        along = poly[:, 1] if rows else poly[:, 0]
        windows = []
        for scan in range(int(np.ceil(along.min())), int(np.floor(along.max())) + 1):
            q = along - scan
            hits = np.nonzero((q[:-1] <= 0) != (q[1:] <= 0))[0]
            if len(hits) != 1:
                continue
            i = hits[0]
            f = q[i] / (q[i] - q[i + 1])
            cross = (poly[i] + f * (poly[i + 1] - poly[i]))[0 if rows else 1]
            windows.append((scan, cross))
        offsets = []
        pending = windows
        for w in range(12, 0, -1):
            if not pending:
                break
            ends = []
            for scan, cross in pending:
                c0, c1 = int(round(cross)) - w, int(round(cross)) + w
                for c in (c0 - 0.5, c1 + 0.5):
                    ends.append((c, scan) if rows else (scan, c))
            mapped = to_target(ends, sample, camera).reshape(-1, 2, 2)
            rest = []
            for (scan, cross), (e0, e1) in zip(pending, mapped):
                across = [(e - a) @ outward for e in (e0, e1)]
                run = [(e - a) @ along_axis for e in (e0, e1)]
                c0, c1 = int(round(cross)) - w, int(round(cross)) + w
                limit = width if rows else height
                ok = (all(abs(x) < 0.95 * cell for x in across) and across[0] * across[1] < 0
                      and all(cell <= r <= SIDE_M - cell for r in run) and c0 >= 0 and c1 < limit)
                if not ok:
                    rest.append((scan, cross))
                    continue
                values = img[scan, c0:c1 + 1] if rows else img[c0:c1 + 1, scan]
                black = 1.0 - np.clip((values - BLACK_DN) / (WHITE_DN - BLACK_DN), 0.0, 1.0)
                measured = (c0 - 0.5) + black.sum() if across[0] < 0 else (c1 + 0.5) - black.sum()
                offsets.append(measured - cross)
            pending = rest
        out.append(offsets)
    return out


def test_ground_truth_is_opencv_projection(truth):
    worst = 0.0
    for sample in truth["samples"]:
        h = SIDE_M / 2
        expected = project([(-h, h, 0), (h, h, 0), (h, -h, 0), (-h, -h, 0)], sample,
                           truth["cameras"][sample["camera"]])
        worst = max(worst, float(np.abs(expected - np.array(sample["corners_px"][0])).max()))
        assert sample["visible"] == [True], sample["file"]
    REPORT["projection"] = f"truth corners vs cv2.projectPoints: max {worst:.2e} px over {len(truth['samples'])} renders"
    assert worst < 1e-6


def test_camera_files_are_read_by_opencv(samples, truth):
    for name, camera in truth["cameras"].items():
        storage = cv2.FileStorage(str(samples / f"camera-{name}.yml"), cv2.FILE_STORAGE_READ)
        k = storage.getNode("camera_matrix").mat()
        d = storage.getNode("distortion_coefficients").mat().ravel()
        width = int(storage.getNode("image_width").real())
        height = int(storage.getNode("image_height").real())
        storage.release()
        expected_k, expected_d = intrinsics(camera)
        assert np.array_equal(k, expected_k), name
        assert np.array_equal(d, expected_d), name
        assert (width, height) == (camera["width"], camera["height"])


def test_rendered_edges_sit_on_the_projected_edges(samples, truth):
    stats = {}
    for sample in truth["samples"]:
        if sample["kind"] != "visual":
            continue
        camera = truth["cameras"][sample["camera"]]
        image = cv2.imread(str(samples / sample["file"]), cv2.IMREAD_GRAYSCALE)
        for edge, offsets in enumerate(edge_offsets(sample, camera, image)):
            assert len(offsets) >= 3, f"{sample['file']} edge {edge}: too few scan lines"
            offsets = np.array(offsets)
            s = stats.setdefault(sample["camera"], {"mean": 0.0, "row": 0.0, "n": 0})
            s["mean"] = max(s["mean"], abs(float(offsets.mean())))
            s["row"] = max(s["row"], float(np.abs(offsets).max()))
            s["n"] += len(offsets)
            assert abs(offsets.mean()) <= 0.035, f"{sample['file']} edge {edge}: mean offset {offsets.mean():+.4f} px"
            assert np.abs(offsets).max() <= 0.15, f"{sample['file']} edge {edge}: row offset {np.abs(offsets).max():.4f} px"
    REPORT["edges"] = "; ".join(
        f"{cam}: {s['n']} rows, worst edge mean {s['mean']:.4f} px, worst row {s['row']:.4f} px"
        for cam, s in stats.items())


def test_opencv_reads_our_renders_with_corners_near_the_truth(samples, truth):
    errors: dict[str, list[float]] = {}
    worst: dict[str, tuple[float, str]] = {}
    for sample in truth["samples"]:
        image = cv2.imread(str(samples / sample["file"]), cv2.IMREAD_GRAYSCALE)
        if sample["palette"] == "black-hot":
            image = 255 - image
        ids, found = detect(opencv_dict(sample["dict"]), image)
        assert ids == [sample["id"]], f"{sample['file']}: OpenCV found {ids}, expected [{sample['id']}]"
        error = np.linalg.norm(found[sample["id"]] - np.array(sample["corners_px"][0]), axis=1)
        key = sample["kind"] if sample["kind"] == "thermal" else f"visual/{sample['camera']}"
        errors.setdefault(key, []).extend(error.tolist())
        if error.max() > worst.get(key, (0.0, ""))[0]:
            worst[key] = (float(error.max()), sample["file"])
    lines = []
    for key, values in errors.items():
        rms = float(np.sqrt(np.mean(np.square(values))))
        lines.append(f"{key}: {len(values) // 4} markers, corner RMS {rms:.3f} px, worst {worst[key][0]:.3f} px ({worst[key][1]})")
    REPORT["opencv"] = "\n".join(lines)
    print("\n" + REPORT["opencv"])
    for key, (value, file) in worst.items():
        # Clean renders: within 0.5 px (0.6 with the distorted lens, where OpenCV's straight-edge
        # corner model meets slightly curved edges); the thermal kit is heat-blurred (sigma up
        # to 3 px) and its bare-aluminium seams shift the apparent edges: 1.5 px.
        limit = {"visual/visual": 0.5, "visual/thermal": 0.5, "visual/distorted": 0.6, "thermal": 1.5}[key]
        assert value <= limit, f"{key}: worst corner error {value:.3f} px in {file} (limit {limit})"


@pytest.fixture(scope="module", autouse=True)
def report_at_end():
    yield
    if REPORT:
        print("\nartuga renders vs OpenCV:")
        for value in REPORT.values():
            print(value)

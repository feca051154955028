"""The AprilGrid against Kalibr's conventions and OpenCV's AprilTag reader.

Kalibr itself cannot be run here: it is a ROS catkin workspace (C++ with Python bindings built
by catkin), not on PyPI — the PyPI package named `kalibr` is an unrelated LLM-routing library.
So its conventions are re-implemented below from its sources (ethz-asl/kalibr):
`GridCalibrationTargetAprilgrid::createGridPoints` (the point grid) and `computeObservation`
(a tag's four point indices, with `_cols` = 2 · tagCols), and the target YAML keys its
`kalibr_common` reader takes (`target_type`, `tagCols`, `tagRows`, `tagSize`, `tagSpacing`).
Our board files must give exactly those numbers.

OpenCV's `DICT_APRILTAG_36h11` reader (`markerBorderBits` 2, Kalibr's border) must find every
tag of our rasterised PDF (pdftoppm) and SVG (rsvg-convert) at the place our board.json gives:
a Kalibr AprilGrid prints each tag turned by a half turn from OpenCV's drawing of the id, so
OpenCV's corners 0, 1, 2, 3 are the tag's bottom-right, bottom-left, top-left, top-right as
printed (measured on the real Kalibr frames, src/designs/board/aprilgrid.rs).
"""

from __future__ import annotations

import json

import pytest

from conftest import (REALDATA, need_realdata, peer_module, rasterise_pdf, rasterise_svg,
                      read_gray, run_artuga)

cv2 = peer_module("cv2")
np = peer_module("numpy")
yaml = peer_module("yaml")

# (tagCols, tagRows, tag mm, spacing, dpi): Kalibr's default, a wide one, a tall one with a
# small spacing; rasterised so a tag cell is 6-12 px.
SIZES = [(6, 6, 88.0, 0.3, 30), (7, 3, 40.0, 0.25, 72), (2, 5, 25.0, 0.1, 100)]


def kalibr_points(tag_rows, tag_cols, size, spacing):
    """createGridPoints: _rows = 2 tagRows, _cols = 2 tagCols, point r * _cols + c."""
    rows, cols = 2 * tag_rows, 2 * tag_cols
    pts = []
    for r in range(rows):
        for c in range(cols):
            x = (c // 2) * (1 + spacing) * size + (c % 2) * size
            y = (r // 2) * (1 + spacing) * size + (r % 2) * size
            pts.append((x, y, 0.0))
    return np.array(pts)


def kalibr_tag_points(tag_id, tag_cols):
    """computeObservation's pIdx for a tag (corners bottom-left, bottom-right, top-right,
    top-left)."""
    cols = 2 * tag_cols
    base = (tag_id // (cols // 2)) * cols * 2 + (tag_id % (cols // 2)) * 2
    return [base, base + 1, base + cols + 1, base + cols]


def make(out, cols, rows, size, spacing, formats="svg,pdf"):
    run_artuga("make", "board", "--pattern", "aprilgrid", "--tags", f"{cols}x{rows}",
               "--tag", f"{size}mm", "--spacing", str(spacing), "--format", formats,
               "--out", out)
    return json.loads((out / "board.json").read_text())


@pytest.mark.parametrize("cols,rows,size,spacing,dpi", SIZES)
def test_board_files_follow_kalibr(tmp_path, cols, rows, size, spacing, dpi):
    board = make(tmp_path / "b", cols, rows, size, spacing)
    ours = np.array(board["object_points_m"])
    theirs = kalibr_points(rows, cols, size / 1000.0, spacing)
    assert ours.shape == theirs.shape
    # The files round to 1e-12 m.
    assert np.abs(ours - theirs).max() < 1e-11
    assert board["tag_point_ids"] == [kalibr_tag_points(i, cols) for i in range(cols * rows)]
    # Tag 0's bottom-left corner is the origin; ids grow along x, then rows along +y.
    assert board["tag_point_ids"][0][0] == 0
    if cols > 1:
        assert ours[board["tag_point_ids"][1][0]][0] > 0
    if rows > 1:
        assert ours[board["tag_point_ids"][cols][0]][1] > 0
    target = yaml.safe_load((tmp_path / "b" / "kalibr_target.yaml").read_text())
    assert target == {"target_type": "aprilgrid", "tagCols": cols, "tagRows": rows,
                      "tagSize": pytest.approx(size / 1000.0, abs=1e-12),
                      "tagSpacing": pytest.approx(spacing, abs=1e-12)}
    assert board["dictionary"] == "apriltag_36h11" and board["border_cells"] == 2


def opencv_tags(gray):
    params = cv2.aruco.DetectorParameters()
    params.markerBorderBits = 2
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11), params)
    corners, ids, _ = detector.detectMarkers(gray)
    if ids is None:
        return {}
    return {int(i): c.reshape(4, 2).astype(np.float64) for i, c in zip(ids.ravel(), corners)}


def printed_order(opencv_corners):
    """OpenCV's corners (the code's top-left, top-right, bottom-right, bottom-left) as Kalibr's
    (the printed tag's bottom-left, bottom-right, top-right, top-left): the half turn."""
    br, bl, tl, tr = opencv_corners
    return np.array([bl, br, tr, tl])


# OpenCV's cornerSubPix on the tag corners (X-junctions with the corner squares) against a
# homography of our object points fitted to all of them, on an anti-aliased raster: a tag on
# the wrong grid points or turned is a tag or a gap away (tens of px); measured below 0.15 px.
PLACE_PX = 0.5


@pytest.mark.parametrize("cols,rows,size,spacing,dpi", SIZES)
@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_opencv_finds_every_tag_of_our_print_where_board_json_puts_it(tmp_path, cols, rows, size,
                                                                       spacing, dpi, fmt):
    out = tmp_path / "b"
    board = make(out, cols, rows, size, spacing)
    stem = f"aprilgrid-{cols}x{rows}"
    if fmt == "pdf":
        png = rasterise_pdf(out / f"{stem}.pdf", dpi, tmp_path / "page")[0]
    else:
        png = rasterise_svg(out / f"{stem}.svg", dpi, tmp_path / "page.png")
    gray = read_gray(png)
    found = opencv_tags(gray)
    n = cols * rows
    assert sorted(found) == list(range(n)), f"OpenCV found ids {sorted(found)}"
    obj = np.array(board["object_points_m"])[:, :2]
    src, dst = [], []
    for tag_id, corners in found.items():
        for point, px in zip(board["tag_point_ids"][tag_id], printed_order(corners)):
            src.append(obj[point])
            dst.append(px)
    src, dst = np.array(src), np.array(dst)
    h, _ = cv2.findHomography(src, dst, 0)
    fitted = cv2.perspectiveTransform(src.reshape(-1, 1, 2), h).reshape(-1, 2)
    worst = np.abs(fitted - dst).max()
    # 1:1 on the page: a metre of the board frame is dpi / 0.0254 px; x right, y up.
    ppm = dpi / 0.0254
    print(f"{stem} {fmt} {dpi} dpi: {len(found)}/{n} tags, OpenCV's corners vs board.json max "
          f"{worst:.3f} px")
    assert worst < PLACE_PX
    e = cv2.perspectiveTransform(np.array([[[0.0, 0.0]], [[0.01, 0.0]], [[0.0, 0.01]]]), h)
    e = e.reshape(-1, 2)
    assert abs(np.linalg.norm(e[1] - e[0]) - 0.01 * ppm) < 0.01 * 0.01 * ppm
    assert e[1][0] > e[0][0] and abs(e[1][1] - e[0][1]) < 0.5, "x to the right on the page"
    assert e[2][1] < e[0][1] and abs(e[2][0] - e[0][0]) < 0.5, "y up on the page"
    # Our detector on the same raster: the same corners on the same grid points.
    report = json.loads(run_artuga("detect-board", "--json", png, "--board",
                                   out / "board.json").stdout)[0]
    assert report["found"] and len(report["tags"]) == n
    ours = {t["id"]: np.array(t["corners"]) for t in report["tags"]}
    agree = max(np.abs(ours[i] - printed_order(found[i])).max() for i in range(n))
    print(f"  ours vs OpenCV's cornerSubPix: max {agree:.3f} px")
    assert agree < PLACE_PX


@pytest.fixture
def iphone_board(tmp_path):
    board = make(tmp_path / "b", 11, 6, 88.0, 0.3, formats="svg")
    return tmp_path / "b" / "board.json", board


def test_our_detect_board_agrees_with_opencv_on_the_real_iphone_frame(iphone_board):
    """The iPhone photo of an 11 x 6 Kalibr AprilGrid (aprilgrid_rs): OpenCV and our
    detect-board see the same 66 ids, and ours puts each tag's corners on Kalibr's points."""
    image = REALDATA / "aprilgrid_rs" / "iphone.png"
    need_realdata(image)
    board_json, board = iphone_board
    found = opencv_tags(read_gray(image))
    report = json.loads(run_artuga("detect-board", "--json", image, "--board",
                                   board_json).stdout)[0]
    ours = {t["id"]: t for t in report["tags"]}
    assert sorted(ours) == sorted(found) == list(range(66))
    distances = []
    for tag_id, t in ours.items():
        assert t["point_ids"] == kalibr_tag_points(tag_id, 11)
        distances.extend(np.linalg.norm(np.array(t["corners"]) - printed_order(found[tag_id]),
                                        axis=1))
    distances = np.array(distances)
    # cornerSubPix started at our corners: they sit on the X-junctions the corner squares make.
    gray = read_gray(image)
    start = np.array([c for t in ours.values() for c in t["corners"]], np.float32).reshape(-1, 1, 2)
    moved = cv2.cornerSubPix(gray, start.copy(), (5, 5), (-1, -1),
                             (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-3))
    moved = np.linalg.norm((moved - start).reshape(-1, 2), axis=1)
    print(f"iphone.png: 66/66 tags; ours vs OpenCV's corners (cornerSubPix): median "
          f"{np.median(distances):.3f} px, 90 % {np.percentile(distances, 90):.3f} px, max "
          f"{distances.max():.3f} px; cornerSubPix from ours moves them at most {moved.max():.3f} px")
    # Two sub-pixel estimators (our edge fit, OpenCV's cornerSubPix from its own start) on a
    # photo of a monitor (moire, blur, ~100 px tags): a tag on the wrong points is ~130 px off.
    # Measured: median 0.32 px, 90 % 0.61 px; OpenCV's worst corner (3.4 px) is its own
    # refinement gone astray, as cornerSubPix from our corners moves none more than 0.93 px.
    assert np.median(distances) < 0.5 and np.percentile(distances, 90) < 1.0
    assert moved.max() < 1.5

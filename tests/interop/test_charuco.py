"""The ChArUco board against OpenCV's own: `cv2.aruco.CharucoBoard` and `CharucoDetector`
(OpenCV 5.x in the test venv).

- Our board files give OpenCV's object points: `getChessboardCorners()` (the ChArUco corners,
  ids in that order), `getObjPoints()` and `getIds()` (the markers), both layouts.
- OpenCV's `CharucoDetector` finds every ChArUco corner of our PDF (pdftoppm) and SVG
  (rsvg-convert) rasters with its id, where our object points put them (one homography), and our
  `detect-board` finds the same ids at the same places.
- A board from OpenCV's `CharucoBoard.generateImage`, and a perspective-warped copy, is read by
  our `detect-board` with OpenCV's ids, corners within a stated px of `CharucoDetector`'s; the
  same with `setLegacyPattern(True)` and an even row count (where the layouts differ).
- Real photos (`opencv_contrib_aruco`, OpenCV's ArUco tutorial test data: a 5 x 7 board,
  6x6_250, 0.04 m squares, 0.02 m markers): our ids and corners against `CharucoDetector`'s,
  computed here with cv2 on the same images (no stored reference).
"""

from __future__ import annotations

import json
import subprocess

import pytest

from conftest import (REALDATA, artuga_bin, need_realdata, peer_module, rasterise_pdf, rasterise_svg,
                      read_gray, run_artuga)

cv2 = peer_module("cv2")
np = peer_module("numpy")

# (squaresX, squaresY, square mm, marker mm, dictionary, legacy, dpi): the board, an
# even row count in both layouts, a 4x4 one with large markers.
SIZES = [(5, 7, 40.0, 20.0, "6x6_250", False, 50), (5, 6, 40.0, 20.0, "6x6_250", False, 50),
         (5, 6, 40.0, 20.0, "6x6_250", True, 50), (8, 5, 25.0, 18.0, "4x4_50", False, 72)]


def opencv_board(cols, rows, square_mm, marker_mm, dict_name, legacy):
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, f"DICT_{dict_name.upper()}"))
    board = cv2.aruco.CharucoBoard((cols, rows), square_mm / 1000.0, marker_mm / 1000.0,
                                   dictionary)
    board.setLegacyPattern(legacy)
    return board


def opencv_corners(board, gray):
    """CharucoDetector's corners by id (defaults: minMarkers 2, no camera: local homographies)."""
    corners, ids, _, marker_ids = cv2.aruco.CharucoDetector(board).detectBoard(gray)
    if ids is None:
        return {}, []
    corners = corners.reshape(-1, 2)
    markers = [] if marker_ids is None else sorted(marker_ids.ravel().tolist())
    return {int(i): corners[k] for k, i in enumerate(ids.ravel())}, markers


def make(out, cols, rows, square_mm, marker_mm, dict_name, legacy, formats="svg,pdf"):
    args = ["make", "board", "--pattern", "charuco", "--squares", f"{cols}x{rows}",
            "--square", f"{square_mm}mm", "--marker", f"{marker_mm}mm", "--dict", dict_name,
            "--format", formats, "--out", out]
    if legacy:
        args.append("--legacy")
    run_artuga(*args)
    return json.loads((out / "board.json").read_text())


def ours(image, board_json):
    """Our detect-board's corners by id, and the marker ids, on `image`."""
    report = json.loads(run_artuga("detect-board", "--json", image, "--board",
                                   board_json).stdout)[0]
    assert report["pattern"] == "charuco"
    corners = {i: np.array(c) for i, c in zip(report["charuco_ids"], report["charuco_corners"])}
    return corners, sorted(m["id"] for m in report["markers"])


@pytest.mark.parametrize("cols,rows,square,marker,dict_name,legacy,dpi", SIZES)
def test_board_files_give_opencvs_object_points(tmp_path, cols, rows, square, marker, dict_name,
                                                legacy, dpi):
    board = make(tmp_path / "b", cols, rows, square, marker, dict_name, legacy, formats="svg")
    cv_board = opencv_board(cols, rows, square, marker, dict_name, legacy)
    assert np.abs(np.array(board["object_points_m"])
                  - np.array(cv_board.getChessboardCorners())).max() < 1e-7
    assert np.abs(np.array(board["marker_corners_m"])
                  - np.array(cv_board.getObjPoints())).max() < 1e-7
    assert cv_board.getIds().ravel().tolist() == list(range(len(board["marker_corners_m"])))
    params = json.loads((tmp_path / "b" / "opencv_board.json").read_text())
    assert params["size"] == [cols, rows] and params["legacyPattern"] == legacy
    assert params["dictionary"] == f"DICT_{dict_name.upper()}"
    assert not (tmp_path / "b" / "kalibr_target.yaml").exists()


# OpenCV's corners (cornerSubPix) against a homography of our object points fitted to all of
# them, and against ours, on an anti-aliased raster of the print: a corner under the wrong id
# is a square (≥ 39 px here) away. rsvg-convert's rasters: measured at most 0.10 px from the
# homography. pdftoppm's at 50-72 dpi: 0.48 px, the raster's own (poppler puts the squares'
# edges on whole pixels: OpenCV's and our corners agree within 0.11 px there), hence the
# wider bound for the PDF's place only; ours against OpenCV's is held to PLACE_PX on both.
PLACE_PX = 0.5
PDF_PLACE_PX = 0.75


@pytest.mark.parametrize("cols,rows,square,marker,dict_name,legacy,dpi", SIZES)
@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_opencv_finds_every_corner_of_our_print_with_its_id(tmp_path, cols, rows, square, marker,
                                                            dict_name, legacy, dpi, fmt):
    out = tmp_path / "b"
    board = make(out, cols, rows, square, marker, dict_name, legacy)
    stem = f"charuco-{cols}x{rows}"
    if fmt == "pdf":
        png = rasterise_pdf(out / f"{stem}.pdf", dpi, tmp_path / "page")[0]
    else:
        png = rasterise_svg(out / f"{stem}.svg", dpi, tmp_path / "page.png")
    gray = read_gray(png)
    found, markers = opencv_corners(opencv_board(cols, rows, square, marker, dict_name, legacy),
                                    gray)
    n = (cols - 1) * (rows - 1)
    assert sorted(found) == list(range(n)), f"OpenCV found corner ids {sorted(found)}"
    assert markers == list(range(cols * rows // 2))
    obj = np.array(board["object_points_m"])[:, :2]
    src = np.array([obj[i] for i in sorted(found)])
    dst = np.array([found[i] for i in sorted(found)])
    h, _ = cv2.findHomography(src, dst, 0)
    worst = np.abs(cv2.perspectiveTransform(src.reshape(-1, 1, 2), h).reshape(-1, 2) - dst).max()
    mine, my_markers = ours(png, out / "board.json")
    assert sorted(mine) == sorted(found) and my_markers == markers
    agree = max(np.linalg.norm(mine[i] - found[i]) for i in found)
    print(f"{stem}{' legacy' if legacy else ''} {fmt} {dpi} dpi: {len(found)}/{n} corners; "
          f"OpenCV's vs board.json's homography max {worst:.3f} px, ours vs OpenCV's max "
          f"{agree:.3f} px")
    assert worst < (PDF_PLACE_PX if fmt == "pdf" else PLACE_PX) and agree < PLACE_PX
    # 1:1 on the page, x to the right and y down as OpenCV's object frame.
    ppm = dpi / 0.0254
    e = cv2.perspectiveTransform(np.array([[[0.0, 0.0]], [[0.01, 0.0]], [[0.0, 0.01]]]), h)
    e = e.reshape(-1, 2)
    assert abs(np.linalg.norm(e[1] - e[0]) - 0.01 * ppm) < 0.01 * 0.01 * ppm
    assert e[1][0] > e[0][0] and e[2][1] > e[0][1]


# OpenCV's generateImage boards: squares of 100 px (flat) or 60-100 px (warped). Both detectors
# refine the same saddles, with different windows; measured 0.000 px flat (hard edges), at most
# 0.076 px warped.
GENERATED_PX = 0.3


@pytest.mark.parametrize("cols,rows,legacy", [(5, 7, False), (5, 6, False), (5, 6, True),
                                              (4, 4, True)])
@pytest.mark.parametrize("warp", [False, True])
def test_our_detect_board_reads_opencvs_generated_board(tmp_path, cols, rows, legacy, warp):
    cv_board = opencv_board(cols, rows, 40.0, 20.0, "6x6_250", legacy)
    image = cv_board.generateImage((cols * 100 + 80, rows * 100 + 80), marginSize=40,
                                   borderBits=1)
    if warp:
        h, w = image.shape
        src = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
        dst = np.float32([[60, 30], [w + 20, 90], [w - 30, h + 40], [10, h - 20]])
        m = cv2.getPerspectiveTransform(src, dst)
        image = cv2.warpPerspective(image, m, (w + 100, h + 100), flags=cv2.INTER_LINEAR,
                                    borderValue=255)
    png = tmp_path / "generated.png"
    cv2.imwrite(str(png), image)
    make(tmp_path / "b", cols, rows, 40.0, 20.0, "6x6_250", legacy, formats="svg")
    found, markers = opencv_corners(cv_board, image)
    n = (cols - 1) * (rows - 1)
    assert sorted(found) == list(range(n))
    mine, my_markers = ours(png, tmp_path / "b" / "board.json")
    assert sorted(mine) == sorted(found) and my_markers == markers
    agree = max(np.linalg.norm(mine[i] - found[i]) for i in found)
    print(f"generateImage {cols}x{rows}{' legacy' if legacy else ''}"
          f"{' warped' if warp else ''}: {n}/{n} ids as OpenCV's, corners within {agree:.3f} px")
    assert agree < GENERATED_PX


def test_the_layouts_differ_for_even_rows_so_the_wrong_one_reads_nothing(tmp_path):
    """An OpenCV 4.6+ board read with a legacy board.json: its markers sit in other squares
    than that file says, so every corner's two markers predict it squares apart and none is
    reported (a wrong layout gives no corners, never wrong ones)."""
    cv_board = opencv_board(5, 6, 40.0, 20.0, "6x6_250", False)
    png = tmp_path / "generated.png"
    cv2.imwrite(str(png), cv_board.generateImage((580, 680), marginSize=40, borderBits=1))
    make(tmp_path / "b", 5, 6, 40.0, 20.0, "6x6_250", True, formats="svg")
    result = subprocess.run([str(artuga_bin()), "detect-board", "--json", str(png), "--board",
                             str(tmp_path / "b" / "board.json")], capture_output=True, text=True)
    assert result.returncode == 2, "no view in the only image"
    entry = json.loads(result.stdout)[0]
    assert entry["charuco_ids"] == [] and not entry["found"]


REAL = ["choriginal.jpg", "chocclusion_original.jpg", "img_00.jpg", "img_02.jpg", "img_03.jpg"]

# Real photos (640 x 480, squares of 40-60 px): both refine the same saddles with different
# windows (OpenCV's square, half-size up to 10 px; ours a disc): measured at most 0.243 px
# apart, medians 0.04-0.14 px.
REAL_PX = 0.5


def test_our_detect_board_agrees_with_opencv_on_the_real_photos(tmp_path):
    """OpenCV's tutorial photos of a 5 x 7 ChArUco board: every corner we report is one OpenCV
    reports, with its id, within REAL_PX; where our marker detector misses a marker that
    OpenCV's finds, the corners it touches would be missing too (OpenCV's minMarkers 2), which
    the test checks. Measured: every marker and corner OpenCV finds (img_00.jpg's marker 5, of
    2.9 px cells, was missed until the candidates' corners came from their sides' fitted lines)."""
    need_realdata(REALDATA / "opencv_contrib_aruco" / REAL[0])
    make(tmp_path / "b", 5, 7, 40.0, 20.0, "6x6_250", False, formats="svg")
    cv_board = opencv_board(5, 7, 40.0, 20.0, "6x6_250", False)
    total_cv = total_ours = 0
    for name in REAL:
        path = REALDATA / "opencv_contrib_aruco" / name
        found, markers = opencv_corners(cv_board, read_gray(path))
        mine, my_markers = ours(path, tmp_path / "b" / "board.json")
        missed = sorted(set(markers) - set(my_markers))
        distances = [np.linalg.norm(mine[i] - found[i]) for i in mine if i in found]
        print(f"{name}: OpenCV {len(found)} corners / {len(markers)} markers, ours {len(mine)} "
              f"/ {len(my_markers)} (markers missed {missed}); corners max "
              f"{max(distances):.3f} px, median {np.median(distances):.3f} px")
        assert set(my_markers) <= set(markers), "no marker OpenCV does not see"
        assert set(mine) <= set(found), "no corner id OpenCV does not report"
        # The corners we lack are exactly those of the markers we missed.
        lost = {c for c in found if c not in mine}
        touched = {c for c in found
                   if any(m in missed for m in corner_markers(cv_board, c))}
        assert lost == touched, f"{name}: lost {sorted(lost)}, of missed markers {sorted(touched)}"
        assert max(distances) < REAL_PX
        total_cv += len(found)
        total_ours += len(mine)
    print(f"real photos: {total_ours} of OpenCV's {total_cv} corners")
    # Measured: 112 of 112.
    assert total_ours == total_cv == 112


def corner_markers(cv_board, corner):
    """The markers in the white squares on ChArUco corner `corner`'s diagonal (OpenCV's
    nearest markers), from the board's own marker object points."""
    cols = cv_board.getChessboardSize()[0]
    square = cv_board.getSquareLength()
    i, j = divmod(corner, cols - 1)
    out = []
    for k, points in enumerate(cv_board.getObjPoints()):
        centre = np.array(points).reshape(-1, 3)[:, :2].mean(axis=0) / square
        c, r = int(centre[0]), int(centre[1])
        if c in (j, j + 1) and r in (i, i + 1):
            out.append(k)
    return out

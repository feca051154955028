"""The checkerboard with OpenCV: `findChessboardCornersSB` finds our printed boards (PDF through
pdftoppm, SVG through rsvg-convert) in our order, and our `detect-board` reads boards OpenCV
draws and warps, against the warp's exact corners.

Orientation (src/designs/board/checker.rs): corner 0 is the end of the board whose outer
diagonal square is white, seen from the front: findChessboardCornersSB's order. The classic
findChessboardCorners (and Kalibr, which calls it) starts at the other end: ours reversed.
"""

from __future__ import annotations

import json

import pytest

from conftest import peer_module, rasterise_pdf, rasterise_svg, read_gray, run_artuga

cv2 = peer_module("cv2")
np = peer_module("numpy")

# (squares x, squares y, square mm, dpi): three boards, rasterised so a square is 40-90 px.
SIZES = [(10, 7, 23.1, 100), (7, 4, 15.0, 150), (9, 6, 30.0, 72)]
# Two sub-pixel estimators (OpenCV's SB: a fitted corner model; ours: cornerSubPix-style
# gradient orthogonality) on one anti-aliased raster whose edges the rasteriser places to
# about a tenth of a pixel: they agree within 0.3 px (measured ~0.1 px).
AGREE_PX = 0.3


def detect(png, board_json):
    report = json.loads(run_artuga("detect-board", "--json", png, "--board", board_json).stdout)
    assert report[0]["found"], f"artuga did not find the board in {png}"
    return np.array(report[0]["corners"])


@pytest.mark.parametrize("cols,rows,square,dpi", SIZES)
@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_opencv_finds_our_printed_checkerboard_in_our_order(tmp_path, cols, rows, square, dpi, fmt):
    out = tmp_path / "board"
    run_artuga("make", "board", "--pattern", "checkerboard", "--squares", f"{cols}x{rows}",
               "--square", f"{square}mm", "--format", "svg,pdf", "--out", out)
    stem = f"checkerboard-{cols}x{rows}"
    if fmt == "pdf":
        png = rasterise_pdf(out / f"{stem}.pdf", dpi, tmp_path / "page")[0]
    else:
        png = rasterise_svg(out / f"{stem}.svg", dpi, tmp_path / "page.png")
    gray = read_gray(png)
    size = (cols - 1, rows - 1)
    found, theirs = cv2.findChessboardCornersSB(gray, size)
    assert found, f"findChessboardCornersSB did not find the {size} pattern"
    theirs = theirs.reshape(-1, 2)
    # Our order as printed: corner 0 top-left, along the row to the right, rows going down.
    assert theirs[0][0] < theirs[size[0] - 1][0] and theirs[0][1] < theirs[-1][1]
    ours = detect(png, out / "board.json")
    assert ours.shape == theirs.shape
    worst = np.abs(ours - theirs).max()
    print(f"{stem} {fmt} {dpi} dpi: ours vs findChessboardCornersSB max {worst:.3f} px")
    assert worst < AGREE_PX
    # The printed square size: neighbouring corners one square apart (1 % of the raster).
    step = np.linalg.norm(ours[1] - ours[0])
    assert abs(step - square / 25.4 * dpi) < 0.01 * step
    # The classic detector returns the same corners from the other end.
    found, classic = cv2.findChessboardCorners(gray, size)
    if found:
        classic = cv2.cornerSubPix(gray, classic, (5, 5), (-1, -1),
                                   (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-3))
        assert np.abs(classic.reshape(-1, 2)[::-1] - ours).max() < AGREE_PX


def opencv_board(cols, rows, square_px, margin_px, supersample):
    """A board drawn with OpenCV in gen_pattern.py's colouring (top-left square black), at
    `supersample` times the size; returns the image and its inner corners (in its pixels,
    pixel centres) row by row from the top-left."""
    s, m = square_px * supersample, margin_px * supersample
    img = np.full((rows * s + 2 * m, cols * s + 2 * m), 255, np.uint8)
    for r in range(rows):
        for c in range(cols):
            if (r + c) % 2 == 0:
                cv2.rectangle(img, (m + c * s, m + r * s), (m + (c + 1) * s - 1, m + (r + 1) * s - 1),
                              0, thickness=-1)
    corners = np.array([[m + (j + 1) * s - 0.5, m + (i + 1) * s - 0.5]
                        for i in range(rows - 1) for j in range(cols - 1)], np.float64)
    return img, corners


@pytest.mark.parametrize("seed", range(4))
def test_our_detector_reads_opencv_drawn_warped_boards(tmp_path, seed):
    cols, rows, square, margin, k = 8, 5, 40, 40, 4
    big, corners_big = opencv_board(cols, rows, square, margin, k)
    rng = np.random.default_rng(seed)
    h, w = big.shape
    src = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
    out_w, out_h = 640, 480
    jitter = rng.uniform(-60, 60, (4, 2))
    dst = np.float32([[40, 40], [600, 40], [600, 440], [40, 440]]) + jitter.astype(np.float32)
    # Warp the supersampled board to 4x the output, then area-average down by 4: edges
    # anti-aliased as a camera's pixels integrate them.
    scale = np.diag([k, k, 1.0])
    H_big = scale @ cv2.getPerspectiveTransform(src, dst)
    warped = cv2.warpPerspective(big, H_big, (out_w * k, out_h * k), flags=cv2.INTER_LINEAR,
                                 borderValue=255)
    image = cv2.resize(warped, (out_w, out_h), interpolation=cv2.INTER_AREA)
    # Truth: a point at pixel centre p of the big image is at (p + 0.5) continuous, mapped by
    # H_big to 4x-output continuous coordinates, divided by 4, minus 0.5 for pixel centres.
    pts = cv2.perspectiveTransform((corners_big + 0.5).reshape(-1, 1, 2), H_big).reshape(-1, 2)
    truth = pts / k - 0.5
    png = tmp_path / "warped.png"
    cv2.imwrite(str(png), image)
    board = tmp_path / "board"
    run_artuga("make", "board", "--pattern", "checkerboard", "--squares", f"{cols}x{rows}",
               "--square", "40mm", "--format", "png", "--dpi", "30", "--out", board)
    ours = detect(png, board / "board.json")
    # OpenCV's colouring puts the white outer square at the bottom-right: corner 0 is there,
    # and the list is the top-left-first truth reversed.
    truth = truth[::-1]
    worst = np.abs(ours - truth).max()
    found, sb = cv2.findChessboardCornersSB(image, (cols - 1, rows - 1))
    sb_worst = np.abs(sb.reshape(-1, 2) - truth).max() if found else float("nan")
    print(f"seed {seed}: ours max {worst:.3f} px, findChessboardCornersSB max {sb_worst:.3f} px")
    # The warp's interpolation and the 4x area average leave edges exact to ~0.05 px; the
    # estimator's error under this perspective is below 0.2 px.
    assert worst < 0.2
    if found:
        assert np.abs(sb.reshape(-1, 2) - ours).max() < AGREE_PX

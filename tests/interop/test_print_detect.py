"""Printed at 1:1, every artuga marker file is read back by OpenCV with the right id and size.

For each dictionary and ids {0, 1, last, 5 seeded-random others}, `artuga make marker` writes a
50 mm marker as SVG, PDF (A4) and PNG (300 dpi). Each file is turned into pixels by a peer, as a
printer would: the PNG is read as is, the PDF is rasterised by poppler (`pdftoppm -r 300`), the
SVG by librsvg (`rsvg-convert` at 300 dpi on white). OpenCV's ArucoDetector (sub-pixel corner
refinement) must then find exactly that id, with corners in OpenCV's order (top-left first, as
printed), and a side of 50 mm at 300 dpi. The worst side error per format is printed at the end.
"""

import random

import pytest

from conftest import (DICTIONARIES, MM_PER_INCH, PT_PER_MM, SIDE_ERRORS, corner_order_ok,
                      detect, is_rotation_symmetric, make_marker, opencv_code, opencv_dict,
                      pdf_page_sizes_pt, peer_module, rasterise_pdf, rasterise_svg, read_gray,
                      side_px)

cv2 = peer_module("cv2")
np = peer_module("numpy")

DPI = 300
PX_PER_MM = DPI / MM_PER_INCH
SIDE_MM = 50.0
# Side tolerance 0.1 mm = 1.18 px at 300 dpi. Expected error sources, all well below it: each
# rasteriser's anti-aliasing of an edge that falls inside a pixel (coverage quantised, <= 0.5 px
# per edge), poppler's fill rules (measured ~0.3 px shrink of the side) and the bias of OpenCV's
# cornerSubPix on an anti-aliased step (~0.1 px). A wrong cell size, a missing border cell or a
# mm/pt/px unit slip is at least 1/8 of a cell (> 0.7 mm) and fails clearly.
SIDE_TOLERANCE_MM = 0.1
# The PDF centres the design horizontally on the page: the marker's centre must be at half the
# page width. 0.1 mm (1.2 px) covers the rasterisers' sub-pixel edge bias (the page raster is
# rounded up to whole pixels on the right, which does not move the content).
CENTRE_TOLERANCE_MM = 0.1
RANDOM_IDS = 5
SEED = 20240611  # fixed: the same ids on every run and machine


def ids_to_print(name):
    """0, 1, the last id, and RANDOM_IDS distinct others drawn from an RNG seeded per dictionary."""
    count = opencv_dict(name).bytesList.shape[0]
    fixed = [0, 1, count - 1]
    rng = random.Random(f"{SEED}-{name}")
    others = rng.sample([i for i in range(count) if i not in fixed], RANDOM_IDS)
    return fixed + sorted(others)


def check_detection(name, marker_id, gray, fmt, where):
    """Detects in `gray`; asserts exactly [marker_id], corner order, side; returns the corners."""
    reference = opencv_dict(name)
    ids, found = detect(reference, gray)
    assert ids == [marker_id], f"{name} id {marker_id} {fmt}: OpenCV found ids {ids} in {where}"
    corners = found[marker_id]
    # A code equal to one of its own rotations (aruco_original id 1023 is 180-degree symmetric)
    # decodes with either corner order, so for it only the id (and the rotation-free side) count.
    if not is_rotation_symmetric(opencv_code(reference, marker_id)):
        assert corner_order_ok(corners), (
            f"{name} id {marker_id} {fmt}: corners not top-left first (rotated or mirrored print):\n{corners}")
    side_mm = side_px(corners) / PX_PER_MM
    error = side_mm - SIDE_MM
    SIDE_ERRORS.setdefault(fmt, []).append((error, name, marker_id))
    assert abs(error) <= SIDE_TOLERANCE_MM, (
        f"{name} id {marker_id} {fmt}: side {side_mm:.4f} mm, expected {SIDE_MM} +- {SIDE_TOLERANCE_MM}")
    return corners


@pytest.mark.parametrize("name", DICTIONARIES)
def test_marker_files_detect_at_true_size(name, tmp_path):
    """SVG, PDF (A4) and PNG of 8 ids of `name` each detect as exactly that id, oriented as
    printed, with a side of 50 +- 0.1 mm at 300 dpi; the PDF is A4 with the marker centred."""
    for marker_id in ids_to_print(name):
        out = tmp_path / str(marker_id)
        files = make_marker(out, name, marker_id, size=f"{SIDE_MM:g}mm", formats="svg,pdf,png",
                            page="A4", extra=("--dpi", str(DPI)))

        check_detection(name, marker_id, read_gray(files["png"]), "png", files["png"].name)

        svg_png = rasterise_svg(files["svg"], DPI, out / "svg-raster.png")
        check_detection(name, marker_id, read_gray(svg_png), "svg", "rsvg-convert raster")

        (page_w_pt, _), = pdf_page_sizes_pt(files["pdf"])
        (pdf_png,) = rasterise_pdf(files["pdf"], DPI, out / "pdf-raster")
        corners = check_detection(name, marker_id, read_gray(pdf_png), "pdf", "pdftoppm raster")
        # Pixel centres are at integer coordinates, so the page's middle is at width_px/2 - 0.5.
        centre_x_px = corners[:, 0].mean()
        expected_px = page_w_pt / PT_PER_MM * PX_PER_MM / 2 - 0.5
        assert abs(centre_x_px - expected_px) / PX_PER_MM <= CENTRE_TOLERANCE_MM, (
            f"{name} id {marker_id} pdf: marker centre x {centre_x_px:.2f} px, page middle {expected_px:.2f} px")

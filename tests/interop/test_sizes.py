"""Physical sizes read back from the files by independent parsers: SVG root attributes
(xml.etree), PDF page boxes (poppler's pdfinfo) and PNG IHDR/pHYs chunks (struct)."""

import json
import struct
import xml.etree.ElementTree as ET

import pytest

from conftest import (MM_PER_INCH, PT_PER_MM, detect, extent_mm, make_marker, opencv_dict,
                      pdf_page_sizes_pt, peer_module, png_chunks, rasterise_pdf, read_gray,
                      side_px)

cv2 = peer_module("cv2")
np = peer_module("numpy")

# SVG lengths are written with 4 decimals (rounding error <= 0.00005 mm); 0.001 mm leaves room
# for that and nothing else: a wrong extent formula is off by whole cells.
SVG_TOLERANCE_MM = 0.001
# pdfinfo prints page sizes with 6 significant digits (595.276 for 595.2756); 0.01 pt = 0.0035 mm.
PDF_TOLERANCE_PT = 0.01

# (dictionary, --size, size in mm, --border, --quiet-zone)
DESIGNS = [
    ("4x4_50", "50mm", 50.0, 1, 1),
    ("6x6_250", "37.5mm", 37.5, 1, 2),
    ("apriltag_36h11", "100mm", 100.0, 2, 0),
    ("7x7_50", "2in", 50.8, 1, 1),
    ("5x5_100", "3.7cm", 37.0, 1, 3),
]


def _mm(text):
    assert text.endswith("mm"), f"SVG length {text!r} is not in mm"
    return float(text[:-2])


@pytest.mark.parametrize("name,size,side,border,qz", DESIGNS, ids=[d[0] for d in DESIGNS])
def test_svg_root_size_is_design_extent_in_mm(name, size, side, border, qz, tmp_path):
    """SVG root width/height are the design extent (marker + quiet zone) in mm and the viewBox is
    0 0 W W in the same mm user units, so a viewer prints it at 1:1; the manifest agrees."""
    bits = opencv_dict(name).markerSize
    expected = extent_mm(side, bits, border, qz)
    out = tmp_path / "m"
    files = make_marker(out, name, 0, size=size, formats="svg",
                        extra=("--border", str(border), "--quiet-zone", str(qz)))
    root = ET.parse(files["svg"]).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert abs(_mm(root.get("width")) - expected) <= SVG_TOLERANCE_MM, root.get("width")
    assert abs(_mm(root.get("height")) - expected) <= SVG_TOLERANCE_MM, root.get("height")
    view_box = [float(v) for v in root.get("viewBox").split()]
    assert view_box[:2] == [0.0, 0.0]
    assert np.allclose(view_box[2:], [expected, expected], atol=SVG_TOLERANCE_MM), view_box
    parameters = json.loads((out / "manifest.json").read_text())["designs"][0]["parameters"]
    assert abs(parameters["side_mm"] - side) <= 1e-9
    assert abs(parameters["extent_mm"] - expected) <= 1e-9


def _fit_page_mm(extent, caption_lines=2):
    """The `fit` page for a marker, from print.rs's documented layout: 6 mm page margin, crop
    marks 2 + 5 mm outside the design, a caption block at least 140 mm wide and 4 + 8 mm
    (scale bar) + 4.5 mm per caption line high; a marker has 2 caption lines."""
    margin, frame, caption_w = 6.0, 2.0 + 5.0, 140.0
    caption_h = 4.0 + 8.0 + 4.5 * caption_lines
    return max(extent + 2 * frame, caption_w) + 2 * margin, extent + 2 * frame + caption_h + 2 * margin


# (--page, --size, expected page in mm (portrait))
PAGES = [
    ("A4", "50mm", (210.0, 297.0)),
    ("A3", "50mm", (297.0, 420.0)),
    ("Letter", "50mm", (215.9, 279.4)),
    ("300x400mm", "50mm", (300.0, 400.0)),
    ("fit", "50mm", _fit_page_mm(extent_mm(50.0, 4))),
    ("fit", "200mm", _fit_page_mm(extent_mm(200.0, 4))),
    ("auto", "50mm", (210.0, 297.0)),   # the smallest A-size that holds it
    ("auto", "220mm", (420.0, 594.0)),  # 293 mm design + marks: too wide for A3 -> A2
]


@pytest.mark.parametrize("page,size,expected_mm", PAGES, ids=[f"{p}-{s}" for p, s, _ in PAGES])
def test_pdf_page_size(page, size, expected_mm, tmp_path):
    """pdfinfo reads the PDF's page size as the requested page (A4 = 595.28 x 841.89 pt)."""
    files = make_marker(tmp_path / "m", "4x4_50", 0, size=size, formats="pdf", page=page)
    sizes = pdf_page_sizes_pt(files["pdf"])
    assert len(sizes) == 1, sizes
    expected_pt = (expected_mm[0] * PT_PER_MM, expected_mm[1] * PT_PER_MM)
    assert abs(sizes[0][0] - expected_pt[0]) <= PDF_TOLERANCE_PT, (sizes[0], expected_pt)
    assert abs(sizes[0][1] - expected_pt[1]) <= PDF_TOLERANCE_PT, (sizes[0], expected_pt)


def test_fit_page_holds_marker_at_true_size(tmp_path):
    """On a `fit` page the marker is still 1:1: pdftoppm at 300 dpi + OpenCV measure 50 mm
    (0.1 mm tolerance as in test_print_detect: rasteriser edge bias is ~0.3 px = 0.03 mm)."""
    files = make_marker(tmp_path / "m", "4x4_50", 3, size="50mm", formats="pdf", page="fit")
    (raster,) = rasterise_pdf(files["pdf"], 300, tmp_path / "fit")
    ids, found = detect(opencv_dict("4x4_50"), read_gray(raster))
    assert ids == [3]
    assert abs(side_px(found[3]) / (300 / MM_PER_INCH) - 50.0) <= 0.1


# (dictionary, --size, size in mm, --dpi, expected pHYs dots per metre = round(dpi / 0.0254))
PNGS = [
    ("4x4_50", "50mm", 50.0, 300, 11811),
    ("6x6_250", "37.5mm", 37.5, 600, 23622),
    ("apriltag_36h11", "100mm", 100.0, 72, 2835),
    ("4x4_50", "12mm", 12.0, 254, 10000),
]


@pytest.mark.parametrize("name,size,side,dpi,dots_per_metre", PNGS, ids=[f"{p[0]}-{p[3]}dpi" for p in PNGS])
def test_png_pixel_size_and_phys(name, size, side, dpi, dots_per_metre, tmp_path):
    """The PNG is 8-bit gray, round(extent_mm * dpi / 25.4) px square, and its pHYs chunk says
    `dpi` in dots per metre (unit 1 = metre) on both axes, so viewers and printers use 1:1."""
    bits = opencv_dict(name).markerSize
    files = make_marker(tmp_path / "m", name, 0, size=size, formats="png", extra=("--dpi", str(dpi)))
    chunks = png_chunks(files["png"])
    width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", chunks[b"IHDR"][0])
    expected_px = round(extent_mm(side, bits) * dpi / MM_PER_INCH)
    assert (width, height) == (expected_px, expected_px)
    assert (depth, colour, interlace) == (8, 0, 0), "expected 8-bit grayscale, not interlaced"
    assert b"pHYs" in chunks, "PNG has no pHYs chunk"
    x, y, unit = struct.unpack(">IIB", chunks[b"pHYs"][0])
    assert (x, y, unit) == (dots_per_metre, dots_per_metre, 1)
    assert read_gray(files["png"]).shape == (height, width)

"""A sheet of markers: every page rasterised by poppler, every id found exactly once."""

import pytest

from conftest import (detect, opencv_dict, pdf_page_sizes_pt, peer_module, rasterise_pdf,
                      rasterise_svg, read_gray, run_artuga)

cv2 = peer_module("cv2")
np = peer_module("numpy")

A4_PT = (595.2756, 841.8898)


@pytest.mark.parametrize("ids_arg,expected", [("0-11", list(range(12))), ("0-29", list(range(30)))],
                         ids=["12-ids", "30-ids-multipage"])
def test_sheet_pages_hold_each_id_once(ids_arg, expected, tmp_path):
    """`make sheet --dict 4x4_50 --ids ... --size 40mm --page A4`: all PDF pages are A4, and
    OpenCV finds over all pages (pdftoppm, 200 dpi) exactly the requested ids, each once; each
    per-page SVG (rsvg-convert) holds the same ids as its PDF page."""
    out = tmp_path / "sheet"
    run_artuga("make", "sheet", "--dict", "4x4_50", "--ids", ids_arg, "--size", "40mm",
               "--page", "A4", "--format", "pdf,svg", "--out", out)
    pdf = out / "sheet-4x4_50.pdf"
    sizes = pdf_page_sizes_pt(pdf)
    for size in sizes:  # 0.01 pt: pdfinfo's printing precision
        assert abs(size[0] - A4_PT[0]) <= 0.01 and abs(size[1] - A4_PT[1]) <= 0.01, sizes
    pages = rasterise_pdf(pdf, 200, tmp_path / "page", single=False)
    assert len(pages) == len(sizes)
    dictionary = opencv_dict("4x4_50")
    found = []
    for number, page in enumerate(pages, start=1):
        ids, _ = detect(dictionary, read_gray(page))
        found += ids
        svg = out / f"sheet-4x4_50-p{number}.svg"
        assert svg.is_file(), f"missing {svg.name}"
        svg_ids, _ = detect(dictionary, read_gray(rasterise_svg(svg, 200, tmp_path / f"svg{number}.png")))
        assert svg_ids == ids, f"page {number}: SVG ids {svg_ids} != PDF ids {ids}"
    assert sorted(found) == expected, f"found {sorted(found)}"
    assert not (set(p.name for p in out.glob("sheet-4x4_50-p*.svg"))
                - {f"sheet-4x4_50-p{n}.svg" for n in range(1, len(pages) + 1)}), "extra SVG pages"

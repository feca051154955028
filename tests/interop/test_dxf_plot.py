"""The ArTuga kit's cut DXFs as a plotter and a CAD auditor take them (#17).

`artuga make artuga` writes one DXF per material and sheet. Each must pass ezdxf's tolerant
loader (`recover`) and its auditor with nothing reported and nothing repaired, and its header
must state millimetres and limits that hold the drawing: LibreCAD's `dxf2pdf` sizes its page
from the paper-space limits ($PLIMMIN/$PLIMMAX), which the `dxf` crate leaves at AutoCAD's
imperial 12 x 9 (a 12 x 9 mm page for a 293 mm plate), at the scale $PSVPSCALE, which the
crate leaves at 0 (the drawing shrinks to a dot). Checked once by hand with LibreCAD 2.2's
`dxf2pdf` (Debian's librecad, QT_QPA_PLATFORM=offscreen; too heavy for CI): the kit's tape.dxf
printed on a 293.2 x 293.2 mm page (831 pt; LibreCAD rounds to whole points) with the drawing
292.5 mm across at 254 dpi, i.e. 1:1 within the line width.
"""

from __future__ import annotations

import re

import pytest

from conftest import peer_module, run_artuga

ezdxf = peer_module("ezdxf")
recover = peer_module("ezdxf.recover")
bbox = peer_module("ezdxf.bbox")

# Coordinates are written in Rust's shortest round-trip form and read back as doubles; the
# SVG states the page to 4 decimals, hence its tolerance.
EXACT_MM = 1e-9
SVG_MM = 1e-4


@pytest.fixture(scope="module")
def kit(tmp_path_factory):
    out = tmp_path_factory.mktemp("kit")
    run_artuga("make", "artuga", "--out", out)
    dxfs = sorted(out.glob("*.dxf"))
    assert len(dxfs) >= 3, dxfs
    return out, dxfs


def svg_page_mm(path):
    """The width and height (mm) of the SVG of the same drawing."""
    head = path.read_text()[:400]
    width = float(re.search(r'width="([0-9.]+)mm"', head).group(1))
    height = float(re.search(r'height="([0-9.]+)mm"', head).group(1))
    return width, height


def test_recover_and_audit_report_nothing_and_fix_nothing(kit):
    _, dxfs = kit
    for path in dxfs:
        doc, recovered = recover.readfile(path)
        audited = doc.audit()
        for report in (recovered, audited):
            assert not report.has_errors, (path.name, [e.message for e in report.errors])
            assert not report.has_fixes, (path.name, [f.message for f in report.fixes])


def test_header_is_metric_and_limits_hold_the_drawing(kit):
    out, dxfs = kit
    for path in dxfs:
        doc = ezdxf.readfile(path)
        h = doc.header
        assert (h["$INSUNITS"], h["$MEASUREMENT"]) == (4, 1), path.name
        # LibreCAD's print scale: at the dxf crate's 0, dxf2pdf draws the drawing as a dot.
        assert h["$PSVPSCALE"] == 1.0, path.name
        box = bbox.extents(doc.modelspace())
        assert box.has_data, path.name
        extmin, extmax = h["$EXTMIN"], h["$EXTMAX"]
        for axis in (0, 1):
            assert abs(extmin[axis] - box.extmin[axis]) < EXACT_MM, (path.name, extmin, box.extmin)
            assert abs(extmax[axis] - box.extmax[axis]) < EXACT_MM, (path.name, extmax, box.extmax)
        limmin, limmax = h["$LIMMIN"], h["$LIMMAX"]
        assert (h["$PLIMMIN"][0], h["$PLIMMIN"][1]) == (limmin[0], limmin[1]), path.name
        assert (h["$PLIMMAX"][0], h["$PLIMMAX"][1]) == (limmax[0], limmax[1]), path.name
        assert (limmin[0], limmin[1]) == (0.0, 0.0), path.name
        for axis in (0, 1):
            assert limmax[axis] >= extmax[axis] and limmin[axis] <= extmin[axis], path.name
        # The limits are the page of the same drawing's SVG (mm).
        svg = out / (path.stem + ".svg")
        if svg.is_file():
            width, height = svg_page_mm(svg)
            assert abs(limmax[0] - width) < SVG_MM and abs(limmax[1] - height) < SVG_MM, (
                path.name, limmax, (width, height))

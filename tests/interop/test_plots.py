"""The pictures people look at (#21 item 8): the experiments' plots and the printed pages keep
every text inside their viewBox, and the plots draw their legends, with series told apart.

Checked two ways: by the SVG's geometry (each <text> with a conservative Helvetica width of
0.6 em per character must lie inside the viewBox), and by rendering it with librsvg on a canvas
50 mm larger on every side (nothing may be drawn outside the original viewBox).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from conftest import peer_module, rasterise_svg, run_artuga

SVG = "{http://www.w3.org/2000/svg}"
PAD_MM = 50.0


def view_box(root) -> tuple[float, float, float, float]:
    x, y, w, h = (float(v) for v in root.get("viewBox").split())
    return x, y, w, h


def texts_outside(svg: Path) -> list[str]:
    root = ET.parse(svg).getroot()
    x0, y0, w, h = view_box(root)
    bad = []
    for t in root.iter(f"{SVG}text"):
        size = float(t.get("font-size"))
        x, y = float(t.get("x")), float(t.get("y"))
        text = "".join(t.itertext()).strip()
        right = x + 0.6 * size * len(text)
        top, bottom = y - size, y + 0.25 * size
        if x < x0 or right > x0 + w or top < y0 or bottom > y0 + h:
            bad.append(f"{svg.name}: {text!r} at ({x:.1f}, {y:.1f}) size {size} "
                       f"spans x {x:.1f}..{right:.1f}, y {top:.1f}..{bottom:.1f}; viewBox {w} x {h}")
    return bad


def ink_outside(svg: Path, tmp: Path) -> int:
    """Pixels drawn outside the viewBox when the SVG is rendered on a larger canvas."""
    cv2 = peer_module("cv2")
    text = svg.read_text()
    root = ET.fromstring(text)
    _, _, w, h = view_box(root)
    padded = re.sub(r'viewBox="[^"]*"', f'viewBox="{-PAD_MM} {-PAD_MM} {w + 2 * PAD_MM} {h + 2 * PAD_MM}"',
                    text, count=1)
    padded = re.sub(r'(<svg[^>]*?)width="[^"]*"', rf'\1width="{w + 2 * PAD_MM}mm"', padded, count=1)
    padded = re.sub(r'(<svg[^>]*?)height="[^"]*"', rf'\1height="{h + 2 * PAD_MM}mm"', padded, count=1)
    wide = tmp / f"padded-{svg.name}"
    wide.write_text(padded)
    dpi = 50
    png = rasterise_svg(wide, dpi, tmp / f"{svg.stem}.png")
    gray = cv2.imread(str(png), cv2.IMREAD_GRAYSCALE)
    px = dpi / 25.4
    inner = gray.copy()
    a, b = int(PAD_MM * px) - 1, int((PAD_MM + w) * px) + 1
    c, d = int(PAD_MM * px) - 1, int((PAD_MM + h) * px) + 1
    inner[c:d, a:b] = 255
    return int((inner < 200).sum())


@pytest.fixture(scope="module")
def pictures(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("pictures")
    run_artuga("experiment", "cage", "--samples", "4", "--seed", "2", "--out", out / "cage")
    run_artuga("experiment", "altitude", "--samples", "2", "--altitudes", "1,5.5",
               "--lighting-samples", "1", "--seed", "3", "--out", out / "altitude")
    run_artuga("experiment", "array", "--images", "1", "--seed", "1", "--out", out / "array")
    run_artuga("make", "board", "--format", "svg", "--out", out / "board")
    run_artuga("make", "sheet", "--format", "svg", "--out", out / "sheet")
    run_artuga("make", "array", "--format", "svg", "--out", out / "array-design")
    found = {p.relative_to(out).as_posix(): p for p in out.rglob("*.svg")}
    for must in ["cage/plot.svg", "altitude/plot.svg", "board/board-4x11.svg"]:
        assert must in found, sorted(found)
    return found


def test_no_text_leaves_the_viewbox(pictures, tmp_path):
    bad = [line for svg in pictures.values() for line in texts_outside(svg)]
    assert not bad, "\n".join(bad)
    for name in ["cage/plot.svg", "altitude/plot.svg", "board/board-4x11.svg", "sheet/sheet-4x4_50-p1.svg"]:
        assert ink_outside(pictures[name], tmp_path) == 0, name


def drawn_text(svg: Path) -> list[str]:
    return ["".join(t.itertext()).strip() for t in ET.parse(svg).getroot().iter(f"{SVG}text")]


def test_the_cage_plot_draws_its_legend_and_every_row_name(pictures):
    svg = pictures["cage/plot.svg"]
    text = drawn_text(svg)
    assert "xOy error" in text and "z error" in text, text
    joined = " ".join(text)
    for name in ["fusion (eq. 3 weights of this run)"]:
        assert all(word in joined for word in name.split()), (name, text)
    # xOy boxes are shaded, z boxes not: the two series differ in fill.
    root = ET.parse(svg).getroot()
    shading = [g for g in root.iter(f"{SVG}g") if g.get("id") == "shading"]
    assert shading and len(list(shading[0])) >= 2


def test_the_altitude_plot_tells_its_four_series_apart(pictures):
    svg = pictures["altitude/plot.svg"]
    text = drawn_text(svg)
    for name in ["visual", "thermal", "LiDAR", "TriOPS"]:
        assert name in text, text
    root = ET.parse(svg).getroot()
    groups = {g.get("id"): g for g in root.iter(f"{SVG}g")}
    symbols = groups["symbols"]
    # Circles (visual, and TriOPS's open ones), squares and triangles (paths).
    circles = [e for e in symbols if e.tag == f"{SVG}circle"]
    paths = [e for e in symbols if e.tag == f"{SVG}path"]
    assert {c.get("fill") for c in circles} >= {"#000000", "#FFFFFF"}, [c.get("fill") for c in circles]
    corners = {len(re.findall(r"[ML]", p.get("d"))) for p in paths}
    assert corners >= {3, 4}, corners
    widths = {e.get("stroke-width") for e in groups["plot"] if e.tag == f"{SVG}polyline"}
    assert len(widths) >= 4, widths

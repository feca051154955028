"""The ArTuga fabrication kit read back by the tools a fabricator would use.

ezdxf opens every DXF (units, entity kinds, layers, areas), rsvg-convert renders every SVG at its
size, trimesh loads every STL (watertight, volume), pdfinfo reads the PDF, and OpenCV detects the
marker's id in the visual, thermal and LiDAR-intensity previews of the as-built stack for every id
of four dictionaries.
"""

from __future__ import annotations

import json
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from conftest import (
    artuga_bin,
    detect,
    dxf_net_area,
    opencv_dict,
    pdf_page_sizes_pt,
    peer_module,
    rasterise_svg,
    read_gray,
    run_artuga,
)

cv2 = peer_module("cv2")
trimesh = peer_module("trimesh")

MATERIALS = ("aluminium", "cork", "tape")


@pytest.fixture(scope="module")
def kit(tmp_path_factory) -> Path:
    """The default kit (4x4_50 id 0, 220 mm), nominal geometry."""
    out = tmp_path_factory.mktemp("kit") / "k"
    run_artuga("make", "artuga", "--out", out)
    return out


@pytest.fixture(scope="module")
def bom(kit) -> dict:
    return json.loads((kit / "bom.json").read_text())


def material(bom: dict, name: str) -> dict:
    return next(m for m in bom["materials"] if m["material"] == name)


def test_dxf_files_open_in_ezdxf_with_mm_units_and_areas_that_add_up(kit, bom):
    plate = bom["plate_mm"][0] * bom["plate_mm"][1]
    areas = {}
    for name in MATERIALS:
        areas[name] = dxf_net_area(kit / f"{name}.dxf")
        expected = material(bom, name)["area_mm2"]
        # Nominal geometry: the files hold the pieces exactly (coordinates written to 1e-6 mm
        # or better), so 1e-6 relative is the writer's rounding, not a modelling tolerance.
        assert areas[name] == pytest.approx(expected, rel=1e-6), name
        sheets = sorted(kit.glob(f"{name}-sheet*.dxf"))
        assert len(sheets) == material(bom, name)["sheets"]
        assert sum(dxf_net_area(s) for s in sheets) == pytest.approx(expected, rel=1e-6), name
    # Aluminium and cork tile the plate.
    assert areas["aluminium"] + areas["cork"] == pytest.approx(plate, rel=1e-9)


def test_svg_files_render_at_their_size_in_rsvg(kit, tmp_path, bom):
    import xml.etree.ElementTree as ET

    for svg in sorted(kit.glob("*.svg")):
        root = ET.parse(svg).getroot()
        width_mm = float(root.get("width").removesuffix("mm"))
        height_mm = float(root.get("height").removesuffix("mm"))
        png = rasterise_svg(svg, 50, tmp_path / (svg.stem + ".png"))
        h, w = read_gray(png).shape
        # rsvg-convert rounds the raster size to whole pixels (0.5 mm at 50 dpi).
        assert abs(w - width_mm * 50 / 25.4) <= 1, svg.name
        assert abs(h - height_mm * 50 / 25.4) <= 1, svg.name
        if not svg.stem.endswith(tuple(f"sheet{i}" for i in range(1, 10))) and svg.stem != "labels":
            assert width_mm == pytest.approx(bom["plate_mm"][0], abs=1e-3), svg.name


def test_stl_models_are_watertight_with_the_volume_of_area_times_thickness(kit, bom):
    for name in MATERIALS:
        mesh = trimesh.load(kit / f"{name}.stl")
        assert mesh.is_watertight, name
        assert mesh.is_winding_consistent, name
        m = material(bom, name)
        # The tolerance: 0.1 % (the STL stores f32 coordinates).
        assert mesh.volume == pytest.approx(m["area_mm2"] * m["thickness_mm"], rel=1e-3), name
    bed = trimesh.load(kit / "bed.stl")
    assert bed.is_watertight
    assert bed.volume == pytest.approx(bom["bed_mm"][0] * bom["bed_mm"][1] * 3.0, rel=1e-3)
    # The assembly holds the bodies side by side (aluminium and cork share their walls), so
    # it is not one manifold; its volume is still the sum of the bodies'.
    assembly = trimesh.load(kit / "assembly.stl")
    total = sum(material(bom, n)["area_mm2"] * material(bom, n)["thickness_mm"] for n in MATERIALS)
    assert assembly.volume == pytest.approx(total + bed.volume, rel=1e-3)


def test_the_pdf_has_assembly_templates_and_bill_of_materials(kit):
    pages = pdf_page_sizes_pt(kit / "artuga-kit.pdf")
    # Assembly, three templates (auto page: the 293 mm plate needs A2), then an A4 BOM.
    assert len(pages) >= 5
    assert all(p == pytest.approx((1190.55, 1683.78), abs=0.05) for p in pages[:4])
    assert pages[-1] == pytest.approx((595.28, 841.89), abs=0.05)


def make_previews(out: Path, dict_name: str, marker_id: int) -> None:
    subprocess.run(
        [str(artuga_bin()), "make", "artuga", "--dict", dict_name, "--id", str(marker_id),
         "--size", "220mm", "--format", "png", "--dpi", "30", "--out", str(out)],
        check=True, capture_output=True,
    )


@pytest.mark.parametrize("dict_name", ["4x4_50", "5x5_100", "6x6_250", "aruco_original"])
def test_opencv_reads_every_id_in_all_three_modalities(dict_name, tmp_path):
    dictionary = opencv_dict(dict_name)
    count = len(dictionary.bytesList)
    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(lambda i: make_previews(tmp_path / str(i), dict_name, i), range(count)))
    failures = []
    for marker_id in range(count):
        for modality in ("visual", "thermal", "lidar"):
            gray = read_gray(tmp_path / str(marker_id) / f"preview-{modality}.png")
            ids, _ = detect(dictionary, gray)
            if ids != [marker_id]:
                failures.append((marker_id, modality, ids))
    print(f"{dict_name}: {count} ids x 3 modalities, {len(failures)} failures")
    assert not failures, failures[:10]

"""DXF read by ezdxf and STL read by trimesh: units, layers, exact geometry, watertight solids.

The files come from the example binary `examples/export_samples.rs` (not from a `make`
command), built and run once per module with `cargo run --release --example export_samples`:
`sample.dxf` (CUT: a 100 x 60 mm plate with a 20 x 10 mm hole and a circle r = 5 mm at
(80, 30); SCORE: a line; ENGRAVE: a text), `sample.stl` (the plate with its hole, 6 mm thick)
and `cube.stl` (a 10 mm cube).
"""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from conftest import peer_module, run_example

ezdxf = peer_module("ezdxf")
peer_module("ezdxf.recover")
trimesh = peer_module("trimesh")
np = peer_module("numpy")

OUTER = [(0.0, 0.0), (100.0, 0.0), (100.0, 60.0), (0.0, 60.0)]
HOLE = [(10.0, 10.0), (10.0, 20.0), (30.0, 20.0), (30.0, 10.0)]
NET_AREA_MM2 = 100 * 60 - 20 * 10
THICKNESS_MM = 6.0


def export_samples(out: Path) -> Path:
    """Writes the example's samples into `out`."""
    return run_example("export_samples", out)


@pytest.fixture(scope="module")
def samples(tmp_path_factory) -> Path:
    return export_samples(tmp_path_factory.mktemp("samples"))


@pytest.fixture(scope="module")
def dxf_doc(samples):
    return ezdxf.readfile(samples / "sample.dxf")


def signed_area(points) -> float:
    """Shoelace area, positive counter-clockwise (y up)."""
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(points, points[1:] + points[:1]))


# --------------------------------------------------------------------------- DXF (ezdxf)

def test_dxf_header_states_r2000_millimetres_and_metric(dxf_doc):
    """$ACADVER AC1015, $INSUNITS 4 (mm), $MEASUREMENT 1 (metric): without them LightBurn,
    LibreCAD and Fusion each guess the unit differently."""
    assert dxf_doc.dxfversion == "AC1015"
    assert dxf_doc.header["$ACADVER"] == "AC1015"
    assert dxf_doc.header["$INSUNITS"] == 4
    assert dxf_doc.header["$MEASUREMENT"] == 1


def test_dxf_has_one_coloured_layer_per_operation(dxf_doc):
    """CUT red (1), SCORE blue (5), ENGRAVE 7; no PRINT layer because nothing is printed."""
    colours = {layer.dxf.name: layer.color for layer in dxf_doc.layers}
    assert colours["CUT"] == 1 and colours["SCORE"] == 5 and colours["ENGRAVE"] == 7, colours
    assert "PRINT" not in colours
    used = {entity.dxf.layer for entity in dxf_doc.modelspace()}
    assert used == {"CUT", "SCORE", "ENGRAVE"}


def test_dxf_audit_finds_no_errors_and_makes_no_fixes(samples):
    """ezdxf's recover (the tolerant loader) and its auditor find nothing to report and nothing
    to repair: table heads carry handles (#17; the `dxf` crate 0.6 leaves them out and we add
    them), so no INVALID_TABLE_HANDLE fix either."""
    doc, recovered = ezdxf.recover.readfile(samples / "sample.dxf")
    auditor = doc.audit()
    for report in (recovered, auditor):
        assert not report.has_errors, [e.message for e in report.errors]
        assert not report.has_fixes, [f.message for f in report.fixes]


def test_dxf_cut_polylines_are_closed_exact_and_holes_come_first(dxf_doc):
    """Two closed LWPOLYLINEs on CUT, the hole before the outer ring (lasers cut in file
    order), vertices exactly the design's, net area outer - hole = 5800 mm^2."""
    cut = [e for e in dxf_doc.modelspace().query("LWPOLYLINE") if e.dxf.layer == "CUT"]
    assert len(cut) == 2
    assert all(e.closed for e in cut)
    rings = [[(float(x), float(y)) for x, y in e.get_points("xy")] for e in cut]
    assert rings == [HOLE, OUTER], rings
    assert abs(ezdxf.math.area(rings[1]) - ezdxf.math.area(rings[0]) - NET_AREA_MM2) < 1e-9
    # Orientation as designed: outer counter-clockwise, hole clockwise, so the signed sum is net.
    assert abs(sum(signed_area(r) for r in rings) - NET_AREA_MM2) < 1e-9


def test_dxf_circle_centre_and_radius(dxf_doc):
    circles = list(dxf_doc.modelspace().query("CIRCLE"))
    assert len(circles) == 1
    circle = circles[0]
    assert circle.dxf.layer == "CUT"
    assert tuple(circle.dxf.center)[:2] == (80.0, 30.0)
    assert circle.dxf.radius == 5.0


def test_dxf_score_line_and_engraved_text(dxf_doc):
    score = [e for e in dxf_doc.modelspace().query("LWPOLYLINE") if e.dxf.layer == "SCORE"]
    assert len(score) == 1 and not score[0].closed
    assert [(float(x), float(y)) for x, y in score[0].get_points("xy")] == [(0.0, 65.0), (100.0, 65.0)]
    assert score[0].dxf.const_width == 0
    texts = list(dxf_doc.modelspace().query("TEXT"))
    assert len(texts) == 1
    text = texts[0]
    assert text.dxf.layer == "ENGRAVE" and text.dxf.text == "ARTUGA"
    assert text.dxf.height == 5.0
    assert tuple(text.dxf.insert)[:2] == (5.0, 70.0)


def test_samples_are_byte_identical_across_runs(samples, tmp_path):
    """No time stamps or random GUIDs: a second run writes the same bytes."""
    again = export_samples(tmp_path / "again")
    for name in ("sample.dxf", "sample.stl", "cube.stl"):
        assert (samples / name).read_bytes() == (again / name).read_bytes(), name


# --------------------------------------------------------------------------- STL (trimesh)

@pytest.mark.parametrize("name,volume_mm3", [
    ("sample.stl", NET_AREA_MM2 * THICKNESS_MM),
    ("cube.stl", 1000.0),
])
def test_stl_is_a_watertight_solid_with_the_right_volume(samples, name, volume_mm3):
    """trimesh: watertight, consistently wound, outward (positive volume = design volume
    within 0.1 %), the binary header not starting with `solid`, stored normals = winding."""
    path = samples / name
    data = path.read_bytes()
    assert not data.startswith(b"solid"), data[:80]
    (count,) = struct.unpack("<I", data[80:84])
    assert len(data) == 84 + 50 * count

    mesh = trimesh.load(path, force="mesh")
    assert len(mesh.faces) == count
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert mesh.volume > 0
    assert abs(mesh.volume - volume_mm3) <= 1e-3 * volume_mm3, mesh.volume

    records = np.frombuffer(data[84:], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    assert (records["a"] == 0).all()
    stored = records["n"].astype(float)
    assert np.allclose(np.linalg.norm(stored, axis=1), 1.0, atol=1e-6)
    edges = records["v"].astype(float)
    computed = np.cross(edges[:, 1] - edges[:, 0], edges[:, 2] - edges[:, 0])
    computed /= np.linalg.norm(computed, axis=1, keepdims=True)
    assert (np.einsum("ij,ij->i", stored, computed) > 0.999).all()

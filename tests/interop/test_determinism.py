"""The same inputs give byte-identical files (DESIGN.md: Determinism)."""

import time

import pytest

from conftest import run_artuga

CASES = {
    "marker": ["make", "marker", "--dict", "apriltag_36h11", "--id", "17", "--size", "50mm",
               "--format", "svg,pdf,png", "--page", "A4"],
    "marker-fit": ["make", "marker", "--dict", "aruco_original", "--id", "1023", "--size", "2in",
                   "--format", "svg,pdf,png", "--page", "fit", "--dpi", "150"],
    "sheet": ["make", "sheet", "--dict", "4x4_50", "--ids", "0-20", "--size", "40mm",
              "--format", "pdf,svg", "--page", "A4"],
}


@pytest.mark.parametrize("case", CASES)
def test_two_runs_are_byte_identical(case, tmp_path):
    """Running the same make into two folders writes the same file names with the same bytes
    (svg, pdf, png, manifest.json): no timestamps, no output path, no unordered maps."""
    a, b = tmp_path / "a", tmp_path / "b"
    run_artuga(*CASES[case], "--out", a)
    time.sleep(1.1)  # a clock second apart, so an embedded timestamp would differ
    run_artuga(*CASES[case], "--out", b)
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    assert "manifest.json" in names
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), f"{name} differs between runs"

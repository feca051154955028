"""Shared helpers for the interop suite: artuga's files checked by independent peers.

The peers are OpenCV (cv2.aruco: the reference dictionaries and detector), poppler
(`pdftoppm`, `pdfinfo`) and librsvg (`rsvg-convert`). None of them is needed to run artuga;
they are the outside judges of what it writes.

Peer policy: on CI (env `CI` = true/1/yes) a missing peer FAILS the test that needs it, so a
broken CI image can never turn the suite green by skipping; elsewhere the test is skipped with
the reason. The binary under test comes from `ARTUGA_BIN` (default
`<repo>/target/release/artuga`); a missing binary always fails.

Tests write only into pytest's `tmp_path`.
"""

from __future__ import annotations

import importlib
import json
import os
import shutil
import struct
import subprocess
import zlib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# artuga's 22 predefined dictionary names (OpenCV's, lower case, without DICT_), in the order
# `artuga dict list` prints them. The OpenCV constant is cv2.aruco.DICT_<NAME.upper()>.
DICTIONARIES = [
    "4x4_50", "4x4_100", "4x4_250", "4x4_1000",
    "5x5_50", "5x5_100", "5x5_250", "5x5_1000",
    "6x6_50", "6x6_100", "6x6_250", "6x6_1000",
    "7x7_50", "7x7_100", "7x7_250", "7x7_1000",
    "aruco_original", "aruco_mip_36h12",
    "apriltag_16h5", "apriltag_25h9", "apriltag_36h10", "apriltag_36h11",
]

MM_PER_INCH = 25.4
PT_PER_MM = 72.0 / MM_PER_INCH

# Other people's real data (photos, scans, their files): $ARTUGA_REALDATA or ../shared/realdata
# beside the checkout, read in place and never copied into the repository. CI always has it.
REALDATA = Path(os.environ.get("ARTUGA_REALDATA") or (REPO.parent / "shared" / "realdata"))

# OpenCV's dictionary YAML from its ArUco tutorial test data (opencv_contrib, Apache-2.0; 35 codes
# of 6x6), in the real data.
TUTORIAL_DICT = REALDATA / "opencv_contrib_aruco" / "tutorial_dict.yml"


def need_realdata(what: Path) -> None:
    """Skips the calling module, loudly (scripts/test runs pytest with -rs), when the real data
    it reads is absent: a clone on its own still passes, and says what did not run."""
    if not what.is_file():
        pytest.skip(f"REAL DATA ABSENT: {what} is missing (set ARTUGA_REALDATA or put "
                    f"../shared/realdata beside the repo)", allow_module_level=True)


# --------------------------------------------------------------------------- peers

def on_ci() -> bool:
    """True when running on CI, where missing peers must fail instead of skip."""
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


def missing_peer(what: str) -> None:
    """Fails (on CI) or skips (elsewhere) because the peer `what` is not available."""
    message = f"peer not available: {what}"
    if on_ci():
        pytest.fail(f"{message} (CI=true: peers are required, install them in scripts/test)")
    pytest.skip(message)


def peer_module(name: str):
    """Imports a Python peer (cv2, numpy); usable at module level of a test file."""
    try:
        return importlib.import_module(name)
    except ImportError as error:  # pragma: no cover - depends on the machine
        message = f"peer not available: python module {name} ({error})"
        if on_ci():
            pytest.fail(message + " (CI=true: peers are required)", pytrace=False)
        pytest.skip(message, allow_module_level=True)


def peer_tool(name: str) -> str:
    """Path of a command-line peer (pdftoppm, pdfinfo, rsvg-convert), or fail/skip."""
    path = shutil.which(name)
    if path is None:
        missing_peer(f"command {name} (Debian: poppler-utils / librsvg2-bin)")
    return path


def _optional(name: str):
    """Imports a module for the helpers below, or None (tests then call peer_module themselves)."""
    try:
        return importlib.import_module(name)
    except ImportError:  # pragma: no cover - depends on the machine
        return None


# The helpers use these; every test module that needs them calls peer_module("cv2") first, so a
# missing cv2 fails (CI) or skips (elsewhere) that module before any helper runs.
cv2 = _optional("cv2")
np = _optional("numpy")


# --------------------------------------------------------------------------- artuga

def artuga_bin() -> Path:
    """The binary under test (ARTUGA_BIN or the release build); fails if it is missing."""
    path = Path(os.environ.get("ARTUGA_BIN", REPO / "target" / "release" / "artuga"))
    if not path.is_file():
        pytest.fail(f"artuga binary not found at {path}: run `cargo build --release` or set ARTUGA_BIN")
    return path


def run_artuga(*args: str | os.PathLike) -> subprocess.CompletedProcess:
    """Runs artuga with `args`; fails the test with its stderr if it exits non-zero."""
    command = [str(artuga_bin()), *map(str, args)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120)
    if result.returncode != 0:
        pytest.fail(f"{' '.join(command)} exited {result.returncode}:\n{result.stderr}")
    return result


def run_example(name: str, out: Path) -> Path:
    """Builds and runs the crate's example `name` with `out` as its argument (it writes sample
    files there); fails the test with its stderr if it fails."""
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.fail(f"cargo not found: the samples are written by `cargo run --example {name}`")
    command = [cargo, "run", "--quiet", "--release", "--example", name, "--", str(out)]
    result = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=1800)
    if result.returncode != 0:
        pytest.fail(f"{' '.join(command)} exited {result.returncode}:\n{result.stderr}")
    return out


def artuga_json(*args: str | os.PathLike):
    """Runs artuga and parses its stdout as JSON."""
    return json.loads(run_artuga(*args).stdout)


def make_marker(out: Path, dict_name: str, marker_id: int, *, size: str = "50mm",
                formats: str = "svg,pdf,png", page: str = "A4", extra: tuple = ()) -> dict[str, Path]:
    """`artuga make marker` into `out`; returns {format: path} of the files it must have written."""
    run_artuga("make", "marker", "--dict", dict_name, "--id", marker_id, "--size", size,
               "--format", formats, "--page", page, "--out", out, *extra)
    # A file dictionary is named after its file stem (tutorial_dict.yml -> tutorial_dict).
    stem = f"marker-{Path(dict_name).stem}-{marker_id}"
    files = {}
    for fmt in formats.split(","):
        path = out / f"{stem}.{fmt}"
        assert path.is_file(), f"artuga did not write {path.name}; folder holds {sorted(p.name for p in out.iterdir())}"
        files[fmt] = path
    return files


_dict_cache: dict[str, dict] = {}


def artuga_dict(name: str) -> dict:
    """`artuga dict show NAME --json`, cached per session (it does not change during a run)."""
    if name not in _dict_cache:
        _dict_cache[name] = artuga_json("dict", "show", name, "--json")
    return _dict_cache[name]


def extent_mm(side_mm: float, bits: int, border: int = 1, quiet_zone: int = 1) -> float:
    """Design extent: the marker side plus `quiet_zone` cells each side; a cell is side/(bits+2*border)."""
    cell = side_mm / (bits + 2 * border)
    return cell * (bits + 2 * border + 2 * quiet_zone)


# --------------------------------------------------------------------------- OpenCV

def opencv_dict(name: str):
    """OpenCV's predefined dictionary for an artuga name (e.g. 4x4_50 -> DICT_4X4_50)."""
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, "DICT_" + name.upper()))


def opencv_code(dictionary, marker_id: int):
    """The bits x bits grid OpenCV stores for `marker_id` (1 = white), unrotated."""
    return cv2.aruco.Dictionary.getBitsFromByteList(
        dictionary.bytesList[marker_id:marker_id + 1], dictionary.markerSize)


def is_rotation_symmetric(code) -> bool:
    """True if the code equals itself rotated by 90, 180 or 270 degrees (corner order ambiguous)."""
    return any(np.array_equal(np.rot90(code, k), code) for k in (1, 2, 3))


def detector(dictionary):
    """An ArucoDetector with sub-pixel corner refinement, otherwise OpenCV's defaults."""
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    return cv2.aruco.ArucoDetector(dictionary, params)


def detect(dictionary, gray):
    """Detects markers in a gray image: (ids as a sorted list, {id: 4x2 corner array})."""
    corners, ids, _ = detector(dictionary).detectMarkers(gray)
    if ids is None:
        return [], {}
    ids = [int(i) for i in ids.ravel()]
    found = {}
    for i, c in zip(ids, corners):
        found.setdefault(i, c.reshape(4, 2).astype(float))
    return sorted(ids), found


def side_px(corners) -> float:
    """Mean length of the 4 sides of a detected marker (px)."""
    return float(np.mean([np.linalg.norm(corners[k] - corners[(k + 1) % 4]) for k in range(4)]))


def corner_order_ok(corners) -> bool:
    """True if corners run top-left, top-right, bottom-right, bottom-left in the image (y down)."""
    x, y = corners[:, 0], corners[:, 1]
    return [int(np.argmin(x + y)), int(np.argmax(x - y)), int(np.argmax(x + y)), int(np.argmax(y - x))] == [0, 1, 2, 3]


def dxf_net_area(path: Path) -> float:
    """Signed area of every closed LWPOLYLINE on CUT (outer rings counter-clockwise, holes
    clockwise, so the sum is the net area) plus every CIRCLE; checks the entities on the way."""
    doc = peer_module("ezdxf").readfile(path)
    assert doc.dxfversion == "AC1015", f"{path.name}: {doc.dxfversion}"
    assert doc.header["$INSUNITS"] == 4, f"{path.name}: $INSUNITS"
    assert doc.header["$MEASUREMENT"] == 1, f"{path.name}: $MEASUREMENT"
    total = 0.0
    for entity in doc.modelspace():
        kind, layer = entity.dxftype(), entity.dxf.layer
        if layer == "CUT":
            assert kind in ("LWPOLYLINE", "CIRCLE"), f"{path.name}: {kind} on CUT"
            if kind == "LWPOLYLINE":
                assert entity.closed, f"{path.name}: open polyline on CUT"
                pts = [(p[0], p[1]) for p in entity.get_points("xy")]
                total += 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(pts, pts[1:] + pts[:1]))
            else:
                total += 3.141592653589793 * entity.dxf.radius ** 2
        else:
            assert layer == "ENGRAVE", f"{path.name}: unexpected layer {layer}"
            assert kind == "TEXT", f"{path.name}: {kind} on ENGRAVE"
    return total


def read_gray(path: Path):
    """Reads an image file as 8-bit gray (fails the test if it cannot be decoded)."""
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    assert image is not None, f"OpenCV cannot read {path}"
    return image


# --------------------------------------------------------------------------- rasterisers

def rasterise_pdf(pdf: Path, dpi: int, out_stem: Path, *, single: bool = True) -> list[Path]:
    """Rasterises a PDF with poppler's pdftoppm; returns the page PNGs in page order."""
    tool = peer_tool("pdftoppm")
    args = [tool, "-r", str(dpi), "-png"]
    if single:
        args.append("-singlefile")
    subprocess.run([*args, str(pdf), str(out_stem)], check=True, capture_output=True, timeout=120)
    if single:
        return [out_stem.with_name(out_stem.name + ".png")]
    pages = sorted(out_stem.parent.glob(out_stem.name + "-*.png"),
                   key=lambda p: int(p.stem.rsplit("-", 1)[1]))
    assert pages, f"pdftoppm wrote no pages for {pdf}"
    return pages


def rasterise_svg(svg: Path, dpi: int, out_png: Path) -> Path:
    """Rasterises an SVG with librsvg's rsvg-convert on white at `dpi` (its mm size honoured)."""
    tool = peer_tool("rsvg-convert")
    subprocess.run([tool, "--dpi-x", str(dpi), "--dpi-y", str(dpi), "--background-color", "white",
                    "--format", "png", "--output", str(out_png), str(svg)],
                   check=True, capture_output=True, timeout=120)
    return out_png


def pdf_page_sizes_pt(pdf: Path) -> list[tuple[float, float]]:
    """Every page's size in points as pdfinfo reports it."""
    tool = peer_tool("pdfinfo")
    text = subprocess.run([tool, "-f", "1", "-l", "9999", str(pdf)], check=True,
                          capture_output=True, text=True, timeout=60).stdout
    sizes = []
    for line in text.splitlines():
        if line.startswith("Page") and "size:" in line:
            dims = line.split("size:", 1)[1].split("pts")[0].split("x")
            sizes.append((float(dims[0]), float(dims[1])))
    assert sizes, f"pdfinfo printed no page size for {pdf}:\n{text}"
    return sizes


# --------------------------------------------------------------------------- PNG chunks

def png_chunks(path: Path) -> dict[bytes, list[bytes]]:
    """The chunks of a PNG file by type (CRCs checked), parsed with struct."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    chunks: dict[bytes, list[bytes]] = {}
    at = 8
    while at < len(data):
        (length,) = struct.unpack(">I", data[at:at + 4])
        kind = data[at + 4:at + 8]
        body = data[at + 8:at + 8 + length]
        (crc,) = struct.unpack(">I", data[at + 8 + length:at + 12 + length])
        assert crc == zlib.crc32(kind + body), f"bad CRC in {kind!r} chunk of {path}"
        chunks.setdefault(kind, []).append(body)
        at += 12 + length
    return chunks


# --------------------------------------------------------------------------- report

# Filled by test_print_detect: format -> list of (|side error| mm, dict, id). Printed at the end.
SIDE_ERRORS: dict[str, list[tuple[float, str, int]]] = {}


def pytest_terminal_summary(terminalreporter):
    """Prints the worst measured marker side error per format (also without -s)."""
    if not SIDE_ERRORS:
        return
    terminalreporter.section("artuga interop: detected marker side vs 50 mm")
    for fmt in sorted(SIDE_ERRORS):
        errors = SIDE_ERRORS[fmt]
        worst = max(errors, key=lambda e: abs(e[0]))
        mean = sum(abs(e[0]) for e in errors) / len(errors)
        terminalreporter.write_line(
            f"{fmt:>4}: {len(errors):3d} markers, worst error {worst[0]:+.4f} mm ({worst[1]} id {worst[2]}), "
            f"mean |error| {mean:.4f} mm")

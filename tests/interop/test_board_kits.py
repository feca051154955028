"""The heated multimodal kits of the grid boards (checkerboard, AprilGrid, ChArUco) read back by the tools
a fabricator and a calibrating engineer would use.

ezdxf reads the cut files; their pieces, filled even-odd, must be the printed board: cork where
the print is black, aluminium where it is white, and the two tile the plate. trimesh checks the
models. OpenCV finds the board in the kit's visual and thermal previews (the as-built plate seen
by each camera), so the same kit calibrates both.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from conftest import dxf_net_area, peer_module, read_gray, run_artuga

cv2 = peer_module("cv2")
ezdxf = peer_module("ezdxf")
trimesh = peer_module("trimesh")

DPI = 100
BOARDS = {
    "checkerboard": ["--pattern", "checkerboard", "--squares", "9x6", "--square", "30mm"],
    "aprilgrid": ["--pattern", "aprilgrid", "--tags", "4x3", "--tag", "40mm", "--spacing", "0.3"],
    "aprilgrid-tape": ["--pattern", "aprilgrid", "--tags", "3x2", "--tag", "80mm", "--tape"],
    "charuco": ["--pattern", "charuco", "--squares", "5x7", "--square", "40mm", "--marker", "20mm"],
}


@pytest.fixture(scope="module", params=sorted(BOARDS))
def kit(request, tmp_path_factory) -> tuple[str, Path]:
    out = tmp_path_factory.mktemp("boardkit") / request.param
    run_artuga("make", "board", *BOARDS[request.param], "--format", "png,dxf,stl",
               "--dpi", str(DPI), "--out", out)
    return request.param, out


def bom(out: Path) -> dict:
    return json.loads((out / "bom.json").read_text())


def materials(out: Path) -> list[str]:
    return [m["material"] for m in bom(out)["materials"]]


def rasterise_dxf(path: Path, size_px: tuple[int, int]) -> np.ndarray:
    """The CUT polylines of a plate-frame DXF filled even-odd (each ring XORed in), one pixel per
    1/DPI inch, row 0 at the top (y up in the DXF)."""
    h, w = size_px
    scale = DPI / 25.4
    filled = np.zeros((h, w), np.uint8)
    for entity in ezdxf.readfile(path).modelspace():
        if entity.dxf.layer != "CUT" or entity.dxftype() != "LWPOLYLINE":
            continue
        ring = np.array([[p[0] * scale, h - p[1] * scale] for p in entity.get_points("xy")])
        mask = np.zeros((h, w), np.uint8)
        # fillPoly with sub-pixel precision (shift 4): the ring in 1/16 px.
        cv2.fillPoly(mask, [np.round(ring * 16 - 8).astype(np.int32)], 1, shift=4)
        filled ^= mask
    return filled


def test_cut_files_are_the_printed_board_and_tile_the_plate(kit):
    name, out = kit
    print_png = next(out.glob(f"{name.split('-')[0]}-*.png"))
    ink = read_gray(print_png) < 128
    cork = rasterise_dxf(out / "cork.dxf", ink.shape).astype(bool)
    aluminium = rasterise_dxf(out / "aluminium.dxf", ink.shape).astype(bool)
    # Away from the print's edges (a 2 px band: the rasterisers' edge pixels and the corner
    # bridges, 0.6 mm squares = 2.4 px at 100 dpi), every pixel is one material, and the right one.
    edges = cv2.dilate(cv2.Canny(ink.astype(np.uint8) * 255, 50, 150), np.ones((5, 5), np.uint8)) > 0
    inside = ~edges
    inside[:2, :] = inside[-2:, :] = False
    inside[:, :2] = inside[:, -2:] = False
    wrong_cork = np.count_nonzero(inside & (cork != ink))
    wrong_aluminium = np.count_nonzero(inside & (aluminium == ink))
    both = np.count_nonzero(inside & cork & aluminium)
    print(f"{name}: {inside.sum()} px compared, cork wrong {wrong_cork}, aluminium wrong "
          f"{wrong_aluminium}, both {both}")
    assert wrong_cork == 0 and wrong_aluminium == 0 and both == 0
    # The nominal pieces tile the plate exactly (the files' coordinates carry 1e-6 mm).
    plate = bom(out)["plate_mm"]
    assert dxf_net_area(out / "cork.dxf") + dxf_net_area(out / "aluminium.dxf") == pytest.approx(
        plate[0] * plate[1], rel=1e-9)


def test_models_are_watertight_with_the_volume_of_area_times_thickness(kit):
    _, out = kit
    for m in bom(out)["materials"]:
        mesh = trimesh.load(out / f"{m['material']}.stl")
        assert mesh.is_watertight, m["material"]
        # 0.1 %: the STL stores f32 coordinates.
        assert mesh.volume == pytest.approx(m["area_mm2"] * m["thickness_mm"], rel=1e-3)


def test_tape_only_when_asked(kit):
    name, out = kit
    expected = ["aluminium", "cork", "tape"] if name.endswith("-tape") else ["aluminium", "cork"]
    assert materials(out) == expected
    assert (out / "tape.dxf").exists() == name.endswith("-tape")


def test_opencv_and_artuga_find_the_board_in_the_visual_and_thermal_previews(kit):
    name, out = kit
    board = json.loads((out / "board.json").read_text())
    points = len(board["object_points_m"])
    for modality in ("visual", "thermal"):
        preview = out / f"preview-{modality}.png"
        # OpenCV's adaptive threshold windows (3-23 px) lose cells larger than about 23 px, and
        # its ArUco detector misses AprilGrid tags whose corners touch the corner squares at some
        # scales, on the print as on the kit (issue #14): for it the previews are shrunk to 16 px
        # per tag cell, where it reads every tag of these kits and of their prints (15 and 17 px
        # too: this is not a knife edge), and a checkerboard to 40 %.
        if name in ("checkerboard", "charuco"):
            scale = 0.4
        else:
            scale = 16 / (board["tag_size_m"] * 1000 / 8 * DPI / 25.4)
        def shrunk(path):
            return cv2.resize(read_gray(path), None, fx=scale, fy=scale,
                              interpolation=cv2.INTER_AREA)

        gray = shrunk(preview)
        if name == "checkerboard":
            found, corners = cv2.findChessboardCornersSB(gray, (8, 5))
            assert found and len(corners) == 40, modality
        elif name == "charuco":
            dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250)
            charuco = cv2.aruco.CharucoBoard((5, 7), 0.04, 0.02, dictionary)
            _, ids, _, _ = cv2.aruco.CharucoDetector(charuco).detectBoard(gray)
            got = sorted(int(i) for i in (ids.ravel() if ids is not None else []))
            assert got == list(range(points)), (modality, got)
        else:
            dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
            detector = cv2.aruco.ArucoDetector(dictionary)

            def ids(image):
                _, found, _ = detector.detectMarkers(image)
                return sorted(int(i) for i in (found.ravel() if found is not None else []))

            printed = ids(shrunk(next(out.glob("aprilgrid-*.png"))))
            tags = board["tag_cols"] * board["tag_rows"]
            print(f"{name} {modality}: OpenCV reads {len(ids(gray))} tags, {len(printed)} on the "
                  f"print, of {tags}")
            assert ids(gray) == printed == list(range(tags)), (modality, ids(gray), printed)
        # Our own detector, on the same view.
        view = out / f"view-{modality}.png"
        cv2.imwrite(str(view), gray)
        found = json.loads(run_artuga("detect-board", view, "--board", out / "board.json",
                                      "--json").stdout)[0]
        assert found["found"], modality
        if "tags" in found:
            seen = [c for tag in found["tags"] for c in tag["corners"]]
        elif "charuco_corners" in found:
            seen = found["charuco_corners"]
        else:
            seen = found["corners"]
        print(f"{name} {modality}: artuga finds {len(seen)} of {points} points")
        assert len(seen) == points, (modality, len(seen), points)

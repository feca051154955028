"""The circle board with real peers: OpenCV finds our printed boards in our order, agrees with
our centres on renders, and calibrates to the same camera from our centres; ezdxf and trimesh
read the board's kit.

Print files: `artuga make board` at three sizes, rasterised by poppler (PDF) and librsvg (SVG)
at a resolution that makes the circles ~45 px across, because OpenCV's default blob detector
only keeps blobs of 25-5000 px^2 (a 12 mm circle at 300 dpi is ~15 800 px^2 and is dropped).
Renders: `examples/board_samples.rs` (18 visual and 18 thermal views through known distorted
cameras, noise sigma 1 DN).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from conftest import (peer_module, rasterise_pdf, rasterise_svg, read_gray, run_artuga,
                      run_example)

cv2 = peer_module("cv2")
np = peer_module("numpy")
ezdxf = peer_module("ezdxf")
trimesh = peer_module("trimesh")

# (cols, rows, spacing mm, diameter mm, dpi): three sizes, each rasterised so d ~ 45 px.
SIZES = [(4, 11, 30, 12, 95), (5, 7, 20, 8, 140), (3, 5, 40, 16, 72)]
# Two estimators of blob centres (OpenCV: thresholded-blob centroids over several thresholds;
# artuga: intensity-weighted centroid) on the same anti-aliased raster: the 0.5 px.
CENTRE_RMS_PX = 0.5


def detect_board_json(*args):
    return json.loads(run_artuga("detect-board", "--json", *args).stdout)


def opencv_grid(gray, cols, rows):
    found, centres = cv2.findCirclesGrid(gray, (cols, rows), flags=cv2.CALIB_CB_ASYMMETRIC_GRID)
    assert found, f"OpenCV did not find the {cols}x{rows} grid"
    return centres.reshape(-1, 2)


@pytest.mark.parametrize("cols,rows,spacing,diameter,dpi", SIZES)
@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_opencv_finds_our_printed_board_in_our_order(tmp_path, cols, rows, spacing, diameter, dpi, fmt):
    out = tmp_path / "board"
    run_artuga("make", "board", "--cols", cols, "--rows", rows, "--spacing", f"{spacing}mm",
               "--diameter", f"{diameter}mm", "--margin", "10mm", "--format", "svg,pdf",
               "--out", out)
    stem = f"board-{cols}x{rows}"
    if fmt == "pdf":
        png = rasterise_pdf(out / f"{stem}.pdf", dpi, tmp_path / "page")[0]
    else:
        png = rasterise_svg(out / f"{stem}.svg", dpi, tmp_path / "page.png")
    gray = read_gray(png)
    theirs = opencv_grid(gray, cols, rows)
    # Our order as printed: point 0 top-left, along the row to the right, rows going down.
    assert theirs[0][0] < theirs[cols - 1][0], "row 0 runs left to right"
    assert theirs[0][1] < theirs[cols * (rows - 1)][1], "rows go down the page"
    # Spacing on the raster: neighbours in a row are 2 * spacing apart.
    px_per_mm = dpi / 25.4
    row_step = np.linalg.norm(theirs[1] - theirs[0]) / px_per_mm
    assert abs(row_step - 2 * spacing) < 0.2, f"row step {row_step:.3f} mm, expected {2 * spacing}"
    ours = detect_board_json(png, "--board", out / "board.json", "--raw")[0]
    assert ours["found"], "artuga did not find the printed board"
    mine = np.array(ours["raw_centres"])
    rms = float(np.sqrt(np.mean(np.sum((mine - theirs) ** 2, axis=1))))
    print(f"{stem} {fmt} @ {dpi} dpi: artuga vs OpenCV centres RMS {rms:.3f} px")
    assert rms < CENTRE_RMS_PX


@pytest.fixture(scope="module")
def samples(tmp_path_factory) -> Path:
    return run_example("board_samples", tmp_path_factory.mktemp("board_samples"))


@pytest.mark.parametrize("modality", ["visual", "thermal"])
def test_opencv_and_artuga_agree_on_rendered_boards(samples, modality):
    truth = json.loads((samples / "truth.json").read_text())[modality]
    files = [samples / v["file"] for v in truth["views"]]
    reports = detect_board_json(*files, "--board", samples / "board.json", "--raw")
    compared = 0
    for report, path in zip(reports, files):
        gray = read_gray(path)
        if modality == "thermal":
            gray = 255 - gray  # white-hot: OpenCV's blob detector wants dark blobs
        found, centres = cv2.findCirclesGrid(gray, (4, 11), flags=cv2.CALIB_CB_ASYMMETRIC_GRID)
        if not (found and report["found"]):
            continue
        compared += 1
        rms = float(np.sqrt(np.mean(np.sum((np.array(report["raw_centres"]) - centres.reshape(-1, 2)) ** 2, axis=1))))
        assert rms < CENTRE_RMS_PX, f"{path.name}: artuga vs OpenCV RMS {rms:.3f} px (same order)"
    found_ours = sum(r["found"] for r in reports)
    print(f"{modality}: artuga found {found_ours}/{len(files)}, compared with OpenCV on {compared}")
    assert found_ours == len(files)
    assert compared >= 10


@pytest.mark.parametrize("modality", ["visual", "thermal"])
def test_opencv_calibrates_our_centres_to_our_camera(samples, tmp_path, modality):
    truth = json.loads((samples / "truth.json").read_text())[modality]
    files = [samples / v["file"] for v in truth["views"]]
    out = tmp_path / "cam.yaml"
    run_artuga("calibrate", *files, "--board", samples / "board.json", "--out", out)
    report = json.loads((tmp_path / "cam.report.json").read_text())
    ours = report["camera"]
    # OpenCV reads our camera file back.
    fs = cv2.FileStorage(str(out), cv2.FILE_STORAGE_READ)
    k = fs.getNode("camera_matrix").mat()
    assert abs(k[0, 0] - ours["fx"]) < 1e-6 and abs(k[1, 2] - ours["cy"]) < 1e-6
    # OpenCV's calibrateCamera on the same (raw) centres.
    reports = detect_board_json(*files, "--board", samples / "board.json", "--raw")
    board = json.loads((samples / "board.json").read_text())
    objp = np.array(board["object_points_m"], dtype=np.float32)
    image_points = [np.array(r["raw_centres"], dtype=np.float32) for r in reports if r["found"]]
    size = (truth["camera"]["width"], truth["camera"]["height"])
    rms, kcv, dist, _, _ = cv2.calibrateCamera([objp] * len(image_points), image_points, size, None, None)
    cv = {"fx": kcv[0, 0], "fy": kcv[1, 1], "cx": kcv[0, 2], "cy": kcv[1, 2], "k1": dist.ravel()[0]}
    t = truth["camera"]
    print(f"{modality}: truth fx {t['fx']:.3f} cx {t['cx']:.3f} k1 {t['distortion'][0]:.4f}; "
          f"artuga fx {ours['fx']:.3f} cx {ours['cx']:.3f} k1 {ours['distortion'][0]:.4f} RMS {report['rms_px']:.4f}; "
          f"OpenCV fx {cv['fx']:.3f} cx {cv['cx']:.3f} k1 {cv['k1']:.4f} RMS {rms:.4f}")
    # The tolerances, against OpenCV and against the truth.
    for ref in (cv, {"fx": t["fx"], "fy": t["fy"], "cx": t["cx"], "cy": t["cy"], "k1": t["distortion"][0]}):
        assert abs(ours["fx"] / ref["fx"] - 1) < 0.002
        assert abs(ours["fy"] / ref["fy"] - 1) < 0.002
        assert abs(ours["cx"] - ref["cx"]) < 1.0
        assert abs(ours["cy"] - ref["cy"]) < 1.0
        assert abs(ours["distortion"][0] - ref["k1"]) < 0.01
    assert report["rms_px"] < 0.15
    # `artuga detect --camera` reads both files calibrate wrote.
    for camera_file in (out, tmp_path / "cam.ros.yaml"):
        run_artuga("detect", files[0], "--dict", "4x4_50", "--camera", camera_file, "--length", "0.1")


def test_calibrate_extrinsic_recovers_the_stereo_transform(samples, tmp_path):
    truth = json.loads((samples / "truth.json").read_text())["stereo"]
    pairs = truth["pairs"]
    out = tmp_path / "extrinsic.json"
    run_artuga("calibrate-extrinsic", "--board", samples / "board.json",
               "--camera-a", samples / "visual" / "camera.yaml",
               "--camera-b", samples / "thermal" / "camera.yaml",
               "--images-a", *[samples / "stereo" / f"visual_{k:02}.png" for k in range(pairs)],
               "--images-b", *[samples / "stereo" / f"thermal_{k:02}.png" for k in range(pairs)],
               "--out", out)
    got = json.loads(out.read_text())
    r_true, _ = cv2.Rodrigues(np.array(truth["b_from_a"]["rvec"]))
    r_got, _ = cv2.Rodrigues(np.array(got["rvec"]))
    angle = math.degrees(np.linalg.norm(cv2.Rodrigues(r_got.T @ r_true)[0]))
    dt = np.linalg.norm(np.array(got["tvec"]) - np.array(truth["b_from_a"]["tvec"]))
    print(f"extrinsic from {len(got['pairs_used'])} pairs: {dt * 1000:.3f} mm, {angle:.4f} deg, RMS {got['rms_px']:.3f} px")
    # The tolerances: 1 mm and 0.1 degree.
    assert dt < 0.001 and angle < 0.1
    assert np.allclose(np.array(got["matrix"])[:3, 3], got["tvec"])


def test_the_board_kit_reads_back_in_ezdxf_and_trimesh(tmp_path):
    out = tmp_path / "board"
    run_artuga("make", "board", "--out", out)
    bom = json.loads((out / "bom.json").read_text())
    cork = ezdxf.readfile(out / "cork.dxf")
    assert cork.header["$INSUNITS"] == 4
    circles = [e for e in cork.modelspace() if e.dxftype() == "CIRCLE" and e.dxf.layer == "CUT"]
    assert len(circles) == 44 and all(abs(c.dxf.radius - 6.0) < 1e-9 for c in circles)
    centres = sorted((round(c.dxf.center.x, 6), round(c.dxf.center.y, 6)) for c in circles)
    # Neighbours along a row are 2 x 30 mm apart; rows 30 mm apart.
    xs = sorted({x for x, _ in centres})
    assert abs((xs[-1] - xs[0]) - 7 * 30) < 1e-6
    outline = [e for e in cork.modelspace() if e.dxftype() == "LWPOLYLINE" and e.dxf.layer == "CUT"]
    assert len(outline) == 1
    pts = np.array([p[:2] for p in outline[0].get_points()])
    size = pts.max(axis=0) - pts.min(axis=0)
    assert np.allclose(size, [262.0, 352.0], atol=1e-6)
    discs = []
    for sheet in sorted(out.glob("aluminium-sheet*.dxf")):
        doc = ezdxf.readfile(sheet)
        discs += [e for e in doc.modelspace() if e.dxftype() == "CIRCLE" and e.dxf.layer == "CUT"]
    assert len(discs) == 44 and all(abs(d.dxf.radius - 6.0) < 1e-9 for d in discs)
    # Models: watertight, volumes of the 96-gon circles used in the meshes.
    poly = 0.5 * 96 * 36.0 * math.sin(2 * math.pi / 96)
    plate = trimesh.load(out / "cork.stl")
    assert plate.is_watertight
    assert abs(plate.volume - (262 * 352 - 44 * poly) * 6) / plate.volume < 1e-3
    al = trimesh.load(out / "aluminium.stl")
    assert al.is_watertight and abs(al.volume - 44 * poly * 6) / al.volume < 1e-3
    assert bom["materials"][1]["pieces"] == 44

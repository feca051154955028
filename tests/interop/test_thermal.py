"""artuga's thermal path judged by OpenCV: our 16-bit radiometric PNG reads in OpenCV
(IMREAD_UNCHANGED) to the counts of the scene's temperatures, a 16-bit TIFF written by OpenCV
(libtiff) from those counts reads in `artuga detect --radiometric` to the same marker
temperatures as our PNG, and OpenCV's COLORMAP_JET is our `jet` table (within 1 level per
channel), so a frame coloured by cv2.applyColorMap reads with `artuga detect --palette jet`.

The renders come from `artuga render --kit --modality thermal` (the ArTuga paper's kit: 6 mm cork
and aluminium, 0.2 mm tape, 90 C bed, 20 C air; see src/model/heat.rs and src/simulation/render/thermal.rs for the model).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import peer_module, run_artuga

cv2 = peer_module("cv2")
np = peer_module("numpy")

# ThermalScene::default(): the paper's kit as the camera reads it (°C).
HOT_C, COLD_C, AMBIENT_C = 86.5, 43.9, 20.0


def render(tmp: Path, name: str, scene: str) -> Path:
    scene_file = tmp / f"{name}.toml"
    scene_file.write_text(scene)
    out = tmp / f"{name}.png"
    run_artuga("render", "--kit", "--modality", "thermal", "--distance", "1.4", "--yaw", "25",
               "--tilt", "-15", "--scene", scene_file, "--out", out)
    return out


def detect_json(image: Path, *flags: str) -> list:
    result = run_artuga("detect", image, "--dict", "4x4_50", "--json", *flags)
    return json.loads(result.stdout)[0]["detections"]


def test_opencv_reads_our_16_bit_png_and_we_read_its_tiff(tmp_path):
    png = render(tmp_path, "radiometric", 'output = "radiometric16"\nnetd-k = 0.04\n')
    counts = cv2.imread(str(png), cv2.IMREAD_UNCHANGED)
    assert counts.dtype == np.uint16 and counts.shape == (512, 640)
    kelvin = lambda c: round((c + 273.15) * 100)
    # The image corner is ambient air: 293.15 K × 100 counts/K, ± the 0.04 K NETD (4σ).
    assert abs(int(counts[0, 0]) - kelvin(AMBIENT_C)) <= 16
    # The hottest pixel is the tape (86.5 C as read) plus noise: the maximum of ~10^5 samples
    # of σ = 0.04 K noise lies ~4.5σ up; 0.25 K (6σ) allows it.
    assert abs(int(counts.max()) - kelvin(HOT_C)) <= 25
    tif = tmp_path / "opencv.tif"
    assert cv2.imwrite(str(tif), counts)
    again = cv2.imread(str(tif), cv2.IMREAD_UNCHANGED)
    assert again.dtype == np.uint16 and np.array_equal(again, counts)
    ours = detect_json(png, "--radiometric", "artuga")
    theirs = detect_json(tif, "--radiometric", "artuga")
    assert [d["id"] for d in ours] == [0]
    assert ours == theirs, "the same counts read the same from PNG and from OpenCV's TIFF"
    t = ours[0]["temperatures"]
    print(f"marker hot {t['hot_c']:.3f} C cold {t['cold_c']:.3f} C (scene {HOT_C}, {COLD_C})")
    # Cell medians of 3 × 3 means: the 0.04 K NETD averages to < 0.02 K; plus 0.05 K for the
    # scene's rounding to 0.1 K (ThermalScene::default is the prediction rounded).
    assert abs(t["hot_c"] - HOT_C) < 0.07 and abs(t["cold_c"] - COLD_C) < 0.07


def test_opencv_jet_is_our_jet_and_reads_with_palette_jet(tmp_path):
    gray_png = render(tmp_path, "white", 'netd-k = 0.04\n')
    jet_png = render(tmp_path, "jet", 'netd-k = 0.04\npalette = "jet"\n')
    gray = cv2.imread(str(gray_png), cv2.IMREAD_UNCHANGED)
    assert gray.dtype == np.uint8 and gray.ndim == 2
    theirs = cv2.applyColorMap(gray, cv2.COLORMAP_JET)
    ours = cv2.imread(str(jet_png), cv2.IMREAD_COLOR)
    diff = np.abs(theirs.astype(int) - ours.astype(int))
    print(f"jet: OpenCV vs artuga per channel: max {diff.max()}, mean {diff.mean():.3f} levels")
    # OpenCV interpolates its jet from a table; our tent formula is the same curve: measured
    # max 1 level (rounding) over all 256 levels.
    assert diff.max() <= 1
    opencv_jet = tmp_path / "opencv-jet.png"
    assert cv2.imwrite(str(opencv_jet), theirs)
    found = detect_json(opencv_jet, "--palette", "jet")
    assert [d["id"] for d in found] == [0]
    assert found[0]["inverted"] is False
    reference = detect_json(gray_png)
    corners = np.array(found[0]["corners"])
    expected = np.array(reference[0]["corners"])
    # Levels within 1 of the gray render's: corners within 0.05 px of the gray detection's.
    assert np.abs(corners - expected).max() < 0.05

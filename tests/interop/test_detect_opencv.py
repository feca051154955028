"""OpenCV's marker images, warped by known homographies, are detected by artuga with the right id
and corners: the reverse of test_print_detect (where OpenCV reads our files)."""

from __future__ import annotations

import json
import subprocess

import pytest

from conftest import artuga_bin, opencv_dict, peer_module

cv2 = peer_module("cv2")
np = peer_module("numpy")

CASES = [
    # (dictionary, ids, marker pixels per cell)
    ("4x4_50", [0, 17, 49], 12),
    ("6x6_250", [3, 101, 249], 10),
    ("apriltag_36h11", [0, 300, 586], 9),
    ("5x5_1000", [5, 500, 999], 11),
]


def scene(dictionary, marker_id: int, cell_px: int, seed: int):
    """A marker from generateImageMarker on a white page, warped by a random homography.
    Returns (image, the 4 outer-border corners in OpenCV's order, in output pixel coords)."""
    rng = np.random.default_rng(seed)
    bits = dictionary.markerSize
    side = (bits + 2) * cell_px
    marker = cv2.aruco.generateImageMarker(dictionary, marker_id, side, borderBits=1)
    pad = 2 * cell_px
    page = np.full((side + 2 * pad, side + 2 * pad), 255, np.uint8)
    page[pad:pad + side, pad:pad + side] = marker
    # The marker's outer edge in page pixel coordinates (pixel centres at integers).
    src = np.array([[pad - 0.5, pad - 0.5], [pad + side - 0.5, pad - 0.5],
                    [pad + side - 0.5, pad + side - 0.5], [pad - 0.5, pad + side - 0.5]], np.float64)
    out_w, out_h = 800, 600
    centre = np.array([out_w / 2, out_h / 2]) + rng.uniform(-120, 120, 2)
    scale = rng.uniform(0.6, 1.3)
    angle = rng.uniform(0, 2 * np.pi)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    dst = np.array([centre + scale * rot @ (p - src.mean(0)) for p in src])
    dst += rng.uniform(-0.12, 0.12, (4, 2)) * side * scale  # perspective
    h = cv2.getPerspectiveTransform(src.astype(np.float32), dst.astype(np.float32))
    image = cv2.warpPerspective(page, h, (out_w, out_h), flags=cv2.INTER_LINEAR,
                                borderMode=cv2.BORDER_CONSTANT, borderValue=255)
    # The corners through the same homography, in OpenCV's pixel-centre convention.
    pts = cv2.perspectiveTransform(src.reshape(1, 4, 2), h).reshape(4, 2)
    return image, pts


@pytest.mark.parametrize("dict_name,ids,cell_px", CASES)
def test_artuga_reads_opencv_markers_with_their_corners(dict_name, ids, cell_px, tmp_path):
    dictionary = opencv_dict(dict_name)
    truth = {}
    paths = []
    for k, marker_id in enumerate(ids):
        for seed in range(3):
            image, corners = scene(dictionary, marker_id, cell_px, 1000 * k + seed)
            path = tmp_path / f"{marker_id}-{seed}.png"
            cv2.imwrite(str(path), image)
            truth[str(path)] = (marker_id, corners)
            paths.append(str(path))
    out = subprocess.run([str(artuga_bin()), "detect", *paths, "--dict", dict_name, "--json"],
                         capture_output=True, text=True, check=True)
    worst = 0.0
    for report in json.loads(out.stdout):
        marker_id, corners = truth[report["image"]]
        ids_found = [d["id"] for d in report["detections"]]
        assert ids_found == [marker_id], (report["image"], ids_found)
        got = np.array(report["detections"][0]["corners"])
        err = float(np.max(np.linalg.norm(got - corners, axis=1)))
        worst = max(worst, err)
        # Bilinear warping blurs the edges by up to a pixel; 0.5 px is the bound for
        # corners on clean images.
        assert err < 0.5, (report["image"], err)
    print(f"{dict_name}: {len(paths)} warped OpenCV markers, worst corner error {worst:.3f} px")

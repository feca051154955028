"""artuga's PNG is OpenCV's marker image, pixel for pixel, when cells land on whole pixels.

At `--dpi 254` one pixel is exactly 0.1 mm; with `--size (bits+2)*2 mm` one cell is 2 mm = 20 px
and every edge of the design falls on a pixel boundary, so no anti-aliasing is needed. Then our
PNG must equal `cv2.aruco.generateImageMarker(dict, id, (bits+2)*20, borderBits=1)` with a 20 px
white frame (the 1-cell quiet zone) with ZERO differing pixels: no tolerance, because any
difference is a misplaced cell, a half-pixel offset or stray anti-aliasing.
"""

import pytest

from conftest import make_marker, opencv_dict, peer_module, read_gray

cv2 = peer_module("cv2")
np = peer_module("numpy")

CELL_PX = 20
CASES = [
    ("4x4_50", [0, 7, 49]),
    ("5x5_1000", [0, 512, 999]),
    ("6x6_250", [0, 123, 249]),
    ("7x7_100", [0, 42, 99]),
    ("aruco_original", [0, 1023]),
    ("aruco_mip_36h12", [0, 249]),
    ("apriltag_16h5", [0, 29]),
    ("apriltag_36h11", [0, 586]),
]


@pytest.mark.parametrize("name,ids", CASES, ids=[c[0] for c in CASES])
def test_png_equals_opencv_image_pixel_for_pixel(name, ids, tmp_path):
    """PNG at 254 dpi with 20 px cells == OpenCV's generateImageMarker padded by one white cell."""
    reference = opencv_dict(name)
    cells = reference.markerSize + 2
    for marker_id in ids:
        files = make_marker(tmp_path / str(marker_id), name, marker_id, size=f"{cells * 2}mm",
                            formats="png", extra=("--dpi", "254", "--quiet-zone", "1"))
        ours = read_gray(files["png"])
        expected = cv2.aruco.generateImageMarker(reference, marker_id, cells * CELL_PX, borderBits=1)
        expected = cv2.copyMakeBorder(expected, CELL_PX, CELL_PX, CELL_PX, CELL_PX,
                                      cv2.BORDER_CONSTANT, value=255)
        assert ours.shape == expected.shape, f"{name} id {marker_id}: {ours.shape} px != {expected.shape}"
        diff = np.abs(ours.astype(int) - expected.astype(int))
        differing = int((diff > 0).sum())
        assert differing == 0, (
            f"{name} id {marker_id}: {differing} pixels differ (max difference {int(diff.max())}), "
            f"first at (row, col) {tuple(int(v) for v in np.argwhere(diff > 0)[0])}")

"""artuga's 22 predefined dictionaries are OpenCV's, code for code and bit for bit."""

import pytest

from conftest import (DICTIONARIES, artuga_dict, artuga_json, opencv_code, opencv_dict,
                      peer_module)

cv2 = peer_module("cv2")
np = peer_module("numpy")

CELL_PX = 10  # pixels per cell in OpenCV's reference images: big enough to sample a cell centre


def test_dict_list_is_opencvs_22_dictionaries():
    """`dict list --json` names exactly OpenCV's 22 dictionaries, each with OpenCV's marker size
    (bits) and number of codes (rows of bytesList)."""
    listed = artuga_json("dict", "list", "--json")
    names = [entry["name"] for entry in listed]
    assert len(names) == len(set(names)) == 22, names
    assert set(names) == set(DICTIONARIES)
    for entry in listed:
        reference = opencv_dict(entry["name"])
        assert entry["bits"] == reference.markerSize, entry["name"]
        assert entry["codes"] == reference.bytesList.shape[0], entry["name"]


@pytest.mark.parametrize("name", DICTIONARIES)
def test_every_code_matches_opencv_marker_image(name):
    """For every id, artuga's code (`dict show --json`, row-major from the top-left, 1 = white)
    equals the inner grid of OpenCV's `generateImageMarker(dict, id, (bits+2)*10, borderBits=1)`
    sampled at cell centres, and OpenCV's border ring is black. Each cell of OpenCV's image is
    checked to be uniform first, which proves the sampling grid is aligned with its cells."""
    ours = artuga_dict(name)
    reference = opencv_dict(name)
    bits = reference.markerSize
    assert ours["bits"] == bits
    assert len(ours["codes"]) == reference.bytesList.shape[0]
    cells = bits + 2
    for marker_id, code in enumerate(ours["codes"]):
        image = cv2.aruco.generateImageMarker(reference, marker_id, cells * CELL_PX, borderBits=1)
        blocks = image.reshape(cells, CELL_PX, cells, CELL_PX).swapaxes(1, 2)
        assert (blocks == blocks[:, :, :1, :1]).all(), f"{name} id {marker_id}: OpenCV cells not uniform"
        grid = (image[CELL_PX // 2::CELL_PX, CELL_PX // 2::CELL_PX] > 127).astype(np.uint8)
        ring = np.ones_like(grid, dtype=bool)
        ring[1:-1, 1:-1] = False
        assert not grid[ring].any(), f"{name} id {marker_id}: OpenCV border is not black"
        expected = "".join(str(b) for b in grid[1:-1, 1:-1].ravel())
        assert code == expected, f"{name} id {marker_id}: artuga {code} != OpenCV {expected}"


def _min_distance_with_rotations(codes):
    """OpenCV's notion of a dictionary's minimum distance: the smallest Hamming distance between
    any code and any rotation (0/90/180/270) of another code, or a 90/180/270 rotation of itself."""
    n, b, _ = codes.shape
    weights = (1 << np.arange(b * b, dtype=np.uint64))[::-1]

    def pack(grids):
        return (grids.reshape(len(grids), -1).astype(np.uint64) * weights).sum(axis=1, dtype=np.uint64)

    base = pack(codes)
    rotations = [pack(np.rot90(codes, k, axes=(1, 2))) for k in range(4)]
    best = b * b
    for k in (1, 2, 3):  # a code against its own rotations
        best = min(best, int(np.bitwise_count(base ^ rotations[k]).min()))
    for start in range(0, n, 256):  # every pair (i, j != i), all rotations of j, in row blocks
        rows = base[start:start + 256, None]
        for k in range(4):
            d = np.bitwise_count(rows ^ rotations[k][None, :]).astype(np.int64)
            idx = np.arange(start, min(start + 256, n))
            d[idx - start, idx] = b * b + 1  # exclude i == j (handled above for k != 0)
            best = min(best, int(d.min()))
    return best


@pytest.mark.parametrize("name", DICTIONARIES)
def test_min_distance_is_computed_from_opencvs_codes(name):
    """`dict show --json` min_distance equals the minimum inter-marker distance (rotations
    included) computed here directly from OpenCV's codes; e.g. aruco_original is 0 because
    id 1023 equals itself rotated by 180 degrees."""
    reference = opencv_dict(name)
    codes = np.stack([opencv_code(reference, i) for i in range(reference.bytesList.shape[0])])
    assert artuga_dict(name)["min_distance"] == _min_distance_with_rotations(codes)

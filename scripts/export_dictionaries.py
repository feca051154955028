#!/usr/bin/env python3
"""Export OpenCV's 22 predefined ArUco dictionaries as artuga text files.

For each dictionary this script reads OpenCV's own code table
(``cv2.aruco.getPredefinedDictionary``), unpacks every marker id into its
bits x bits grid (1 = white, 0 = black, row-major from the top-left cell, top
row first), checks each grid against the image that
``cv2.aruco.generateImageMarker`` draws for that id (the script aborts if any
cell differs), computes the minimum Hamming distance including rotations, and
writes ``<out>/<name>.txt`` in the format the artuga Rust parser reads.

Usage (from the repository root, with a venv that has opencv-python-headless
and numpy installed):

    .venv/bin/python scripts/export_dictionaries.py [--out dictionaries]

The output is deterministic: running the script twice with the same OpenCV
version produces byte-identical files.
"""

import argparse
import os
import sys

import cv2
import numpy as np

# OpenCV attribute names (cv2.aruco.<attr>), in output order. The file name is
# the attribute name without the "DICT_" prefix, lower-cased.
DICTIONARIES = [
    "DICT_4X4_50",
    "DICT_4X4_100",
    "DICT_4X4_250",
    "DICT_4X4_1000",
    "DICT_5X5_50",
    "DICT_5X5_100",
    "DICT_5X5_250",
    "DICT_5X5_1000",
    "DICT_6X6_50",
    "DICT_6X6_100",
    "DICT_6X6_250",
    "DICT_6X6_1000",
    "DICT_7X7_50",
    "DICT_7X7_100",
    "DICT_7X7_250",
    "DICT_7X7_1000",
    "DICT_ARUCO_ORIGINAL",
    "DICT_ARUCO_MIP_36H12",
    "DICT_APRILTAG_16H5",
    "DICT_APRILTAG_25H9",
    "DICT_APRILTAG_36H10",
    "DICT_APRILTAG_36H11",
]

# Number of set bits for every byte value, used to popcount packed codes.
POPCOUNT8 = np.array([bin(v).count("1") for v in range(256)], dtype=np.uint8)

# Pixels per cell when rendering markers for verification.
CELL_PIXELS = 10


def file_name(attr):
    """Return the artuga dictionary name for an OpenCV attribute name."""
    assert attr.startswith("DICT_")
    return attr[len("DICT_"):].lower()


def extract_codes(dictionary):
    """Return all codes of ``dictionary`` as a (codes, bits, bits) uint8 array.

    Each grid is OpenCV's canonical (rotation 0) bit pattern as unpacked by
    ``cv2.aruco.Dictionary.getBitsFromByteList``: 1 = white, 0 = black,
    row-major from the top-left cell.
    """
    bits = dictionary.markerSize
    byte_list = dictionary.bytesList
    grids = []
    for marker_id in range(byte_list.shape[0]):
        grid = cv2.aruco.Dictionary.getBitsFromByteList(
            byte_list[marker_id:marker_id + 1], bits
        )
        grid = np.asarray(grid, dtype=np.uint8)
        if grid.shape != (bits, bits) or not np.all((grid == 0) | (grid == 1)):
            raise RuntimeError(
                f"unexpected bit grid for id {marker_id}: shape {grid.shape}"
            )
        grids.append(grid)
    return np.stack(grids)


def verify_against_images(dictionary, codes, name):
    """Check every code against ``cv2.aruco.generateImageMarker``.

    Each id is rendered with a one-cell black border at CELL_PIXELS pixels
    per cell and sampled at the cell centres. The border must be all black
    and the inner grid must equal the extracted code; otherwise a
    RuntimeError is raised.
    """
    bits = dictionary.markerSize
    side = (bits + 2) * CELL_PIXELS
    centre = CELL_PIXELS // 2
    for marker_id, code in enumerate(codes):
        image = cv2.aruco.generateImageMarker(dictionary, marker_id, side, borderBits=1)
        if image.shape != (side, side):
            raise RuntimeError(
                f"{name} id {marker_id}: image shape {image.shape}, expected {(side, side)}"
            )
        samples = image[centre::CELL_PIXELS, centre::CELL_PIXELS]
        if not np.all((samples == 0) | (samples == 255)):
            raise RuntimeError(f"{name} id {marker_id}: cell centre is neither black nor white")
        cells = (samples == 255).astype(np.uint8)
        border = np.ones_like(cells, dtype=bool)
        border[1:-1, 1:-1] = False
        if np.any(cells[border]):
            raise RuntimeError(f"{name} id {marker_id}: border is not all black")
        if not np.array_equal(cells[1:-1, 1:-1], code):
            raise RuntimeError(
                f"{name} id {marker_id}: generateImageMarker differs from getBitsFromByteList\n"
                f"image:\n{cells[1:-1, 1:-1]}\nbytes:\n{code}"
            )


def pack_codes(grids):
    """Pack (n, bits, bits) 0/1 grids into n uint64 values (row-major, MSB first)."""
    flat = grids.reshape(grids.shape[0], -1).astype(np.uint64)
    if flat.shape[1] > 64:
        raise ValueError("codes longer than 64 bits are not supported")
    weights = np.left_shift(
        np.uint64(1), np.arange(flat.shape[1] - 1, -1, -1, dtype=np.uint64)
    )
    return (flat * weights).sum(axis=1, dtype=np.uint64)


def popcount64(values):
    """Return the number of set bits of each element of a uint64 array."""
    as_bytes = values.view(np.uint8).reshape(values.shape + (8,))
    return POPCOUNT8[as_bytes].sum(axis=-1, dtype=np.int64)


def min_distance(codes, chunk=256):
    """Return the minimum Hamming distance of ``codes`` including rotations.

    This is the minimum of
      (a) hamming(code_i, rot_r(code_j)) over all pairs i < j and the four
          rotations r (0, 90, 180, 270 degrees), and
      (b) hamming(code_i, rot_r(code_i)) over all i and the three
          non-trivial rotations r.
    Because rotating both codes by the same angle preserves the distance,
    (a) over i < j equals the same minimum over all i != j, so the full
    (codes x 4 rotations x codes) matrix is evaluated with only the trivial
    (i, i, 0 degrees) entries excluded. Rows are processed in chunks.
    """
    n = codes.shape[0]
    # rotated[r, j] = code_j rotated by r * 90 degrees.
    rotated = np.stack([pack_codes(np.rot90(codes, k=r, axes=(1, 2))) for r in range(4)])
    base = rotated[0]
    best = None
    for start in range(0, n, chunk):
        stop = min(start + chunk, n)
        xor = np.bitwise_xor(base[start:stop, None, None], rotated[None, :, :])
        dist = popcount64(xor)  # shape (rows, 4, n)
        rows = np.arange(start, stop)
        dist[rows - start, 0, rows] = np.iinfo(np.int64).max
        value = int(dist.min())
        best = value if best is None else min(best, value)
    return best


def format_file(name, attr, codes, distance, max_correction_bits):
    """Return the text of one artuga dictionary file."""
    bits = codes.shape[1]
    lines = [
        "# artuga dictionary",
        f"# name: {name}",
        f"# bits: {bits}",
        f"# codes: {codes.shape[0]}",
        f"# min_distance: {distance}",
        f"# max_correction_bits: {max_correction_bits}",
        f"# source: OpenCV {cv2.__version__} cv2.aruco.{attr} (scripts/export_dictionaries.py)",
        "# One code per line, id 0 first: bits*bits characters '0'/'1', row-major from the top-left",
        "# cell (top row first), 1 = white, as cv2.aruco.generateImageMarker draws the id inside its border.",
    ]
    for code in codes:
        lines.append("".join("1" if bit else "0" for bit in code.reshape(-1)))
    return "\n".join(lines) + "\n"


def export(attr, out_dir):
    """Export one dictionary to ``out_dir`` and return its summary row."""
    name = file_name(attr)
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, attr))
    codes = extract_codes(dictionary)
    verify_against_images(dictionary, codes, name)
    distance = min_distance(codes)
    max_correction_bits = int(dictionary.maxCorrectionBits)
    text = format_file(name, attr, codes, distance, max_correction_bits)
    with open(os.path.join(out_dir, f"{name}.txt"), "w", encoding="ascii", newline="\n") as f:
        f.write(text)
    return name, codes.shape[1], codes.shape[0], distance, max_correction_bits


def main(argv=None):
    """Parse arguments, export all dictionaries and print a summary table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", default="dictionaries", help="output directory (default: dictionaries)"
    )
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)

    print(f"OpenCV {cv2.__version__}, numpy {np.__version__}")
    header = ("name", "bits", "codes", "min_distance", "max_correction_bits")
    print(f"{header[0]:<18} {header[1]:>4} {header[2]:>6} {header[3]:>12} {header[4]:>19}")
    for attr in DICTIONARIES:
        name, bits, count, distance, correction = export(attr, args.out)
        print(f"{name:<18} {bits:>4} {count:>6} {distance:>12} {correction:>19}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

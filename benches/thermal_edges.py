#!/usr/bin/env python3
"""How sharp a real LWIR camera's edges are: the point spread of the error budget's thermal optics.

Reads the real LWIR checkerboard frames of `realdata/vimslab_thermal_checkerboard` (640 x 480,
16-bit, 23.1 mm squares) with the corners of the set's peer reference (OpenCV's chessboard
corners), and fits, across the middle of every edge between two squares, an error function
a + b erf((s - s0) / (sqrt(2) sigma)) to the profile (nine profiles along the edge's middle 40 %,
averaged; bilinear samples every 0.25 px over +-6 px), keeping the edges it describes (RMS
residual under a tenth of the half-step). The fit's sigma over-reads a little (the
pixel's own aperture and the bilinear sampling), so the same fit is run on synthetic checkerboards
of known Gaussian blur at the frames' scale (24 px squares, turned 5 deg, 8 x 8 supersampled,
the corners from OpenCV's `findChessboardCorners` + `cornerSubPix`, as the real ones), and each
real sigma is mapped back through that curve.

Printed per frame: the square's width (px), the edges fitted, and the corrected sigma's 25th
percentile and median; then over all frames. The budget's `ThermalOptics::default()` takes the
25th percentile: the sharpest quarter of a real camera's edges, where the board's own heat spread
is least (the median includes the board's uneven heating).

    .venv/bin/python benches/thermal_edges.py [--realdata ../shared/realdata]

Only numpy and OpenCV are needed.
"""

import argparse
import json
import math
import os
import sys

import cv2
import numpy as np

SQUARE_MM = 23.1
OFFSETS = np.linspace(-6.0, 6.0, 49)
SIGMAS = np.arange(0.2, 5.0, 0.05)
SHIFTS = np.arange(-2.0, 2.01, 0.1)
MAX_MISFIT = 0.1
# The error function of every (sigma, shift, offset) of the fit's grid, once.
_ARGS = (OFFSETS[None, None, :] - SHIFTS[None, :, None]) / (math.sqrt(2.0) * SIGMAS[:, None, None])
ERF_TABLE = np.vectorize(math.erf)(_ARGS)


def bilinear(img, xs, ys):
    x0 = np.clip(np.floor(xs).astype(int), 0, img.shape[1] - 2)
    y0 = np.clip(np.floor(ys).astype(int), 0, img.shape[0] - 2)
    fx, fy = xs - x0, ys - y0
    return (img[y0, x0] * (1 - fx) * (1 - fy) + img[y0, x0 + 1] * fx * (1 - fy)
            + img[y0 + 1, x0] * (1 - fx) * fy + img[y0 + 1, x0 + 1] * fx * fy)


def fit_sigma(profile):
    """The sigma (px) of the best error-function fit (grid over sigma and shift, linear in a, b)
    and the fit's RMS residual over its half-step b."""
    e = ERF_TABLE
    n = len(OFFSETS)
    # Least squares of profile = a + b e per grid point, in closed form.
    se, see = e.sum(-1), (e * e).sum(-1)
    sp, sep = profile.sum(), (e * profile).sum(-1)
    det = n * see - se * se
    b = np.where(det > 0, (n * sep - se * sp) / np.where(det > 0, det, 1.0), 0.0)
    a = (sp - b * se) / n
    residual = (((a[..., None] + b[..., None] * e) - profile) ** 2).sum(-1)
    i, j = np.unravel_index(np.argmin(residual), residual.shape)
    rms = math.sqrt(residual[i, j] / n)
    return float(SIGMAS[i]), rms / max(abs(float(b[i, j])), 1e-9)


def edge_sigmas(img, corners):
    """(square widths, fitted sigmas) of the edges between a 9 x 6 grid of inner corners."""
    c = np.asarray(corners, dtype=float).reshape(6, 9, 2)
    widths, sigmas = [], []
    for r in range(6):
        for k in range(9):
            pairs = []
            if k < 8:
                pairs.append((c[r, k], c[r, k + 1]))
            if r < 5:
                pairs.append((c[r, k], c[r + 1, k]))
            for p, q in pairs:
                t = q - p
                length = float(np.linalg.norm(t))
                t /= length
                n = np.array([-t[1], t[0]])
                profiles = []
                for u in np.linspace(0.3, 0.7, 9):
                    m = p + u * length * t
                    pts = m[None, :] + OFFSETS[:, None] * n[None, :]
                    profiles.append(bilinear(img, pts[:, 0], pts[:, 1]))
                widths.append(length)
                sigma, misfit = fit_sigma(np.mean(profiles, 0))
                # An edge the step does not describe (uneven heating, a clipped or flat profile)
                # or at the grid's ends is no measurement of the point spread.
                if misfit < MAX_MISFIT and SIGMAS[0] < sigma < SIGMAS[-1] - 0.1:
                    sigmas.append(sigma)
    return widths, sigmas


def synthetic(true_sigma, square_px=24.3):
    """A 10 x 7 checkerboard blurred by `true_sigma` and its 54 inner corners as OpenCV finds them."""
    h, w, k = 480, 640, 8
    yy, xx = np.mgrid[0:h * k, 0:w * k] / k
    a = math.radians(5.0)
    u = ((xx - 320) * math.cos(a) + (yy - 240) * math.sin(a)) / square_px + 5
    v = (-(xx - 320) * math.sin(a) + (yy - 240) * math.cos(a)) / square_px + 3.5
    inside = (u >= 0) & (u < 10) & (v >= 0) & (v < 7)
    img = np.where(inside, ((np.floor(u) + np.floor(v)) % 2) * 30000 + 10000, 5000).astype(float)
    img = img.reshape(h, k, w, k).mean((1, 3))
    img = cv2.GaussianBlur(img, (0, 0), true_sigma)
    img += np.random.default_rng(1).normal(0.0, 50.0, img.shape)
    gray = cv2.normalize(img, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    # The inner corners where the geometry puts them, refined as OpenCV refines its own.
    corners = []
    for j in range(1, 7):
        for i in range(1, 10):
            du, dv = (i - 5) * square_px, (j - 3.5) * square_px
            corners.append([320 + du * math.cos(a) - dv * math.sin(a) - 0.5,
                            240 + du * math.sin(a) + dv * math.cos(a) - 0.5])
    corners = np.array(corners, dtype=np.float32).reshape(-1, 1, 2)
    corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1),
                               (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.01))
    return img, corners.reshape(-1, 2)


def measure(root):
    """The estimator's curve [(true, fitted sigma)], and per frame (name, square width px,
    corrected sigmas) of the real frames under `root` (the set's folder)."""
    curve = []
    for true_sigma in [0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5]:
        img, corners = synthetic(true_sigma)
        curve.append((true_sigma, float(np.median(edge_sigmas(img, corners)[1]))))
    fitted = [m for _, m in curve]
    truth = [t for t, _ in curve]
    with open(os.path.join(root, "peer_ref_opencv_chessboard.json")) as f:
        frames = json.load(f)
    per_frame = []
    for name, entry in sorted(frames.items()):
        if entry is None:
            continue
        img = cv2.imread(os.path.join(root, name), cv2.IMREAD_UNCHANGED).astype(float)
        widths, sigmas = edge_sigmas(img, entry["corners"])
        corrected = [float(np.interp(s, fitted, truth, left=0.0)) for s in sigmas]
        per_frame.append((name, float(np.median(widths)), corrected))
    return curve, per_frame


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = os.path.dirname(os.path.abspath(__file__))
    default = os.environ.get("ARTUGA_REALDATA", os.path.join(here, "..", "..", "shared", "realdata"))
    ap.add_argument("--realdata", default=default)
    args = ap.parse_args()
    root = os.path.join(args.realdata, "vimslab_thermal_checkerboard")
    ref = os.path.join(root, "peer_ref_opencv_chessboard.json")
    if not os.path.isfile(ref):
        sys.exit(f"REAL DATA ABSENT: {ref} (set ARTUGA_REALDATA or --realdata)")
    curve, per_frame = measure(root)
    print("estimator on synthetic boards (true -> fitted sigma, px): "
          + ", ".join(f"{t:.2f} -> {m:.2f}" for t, m in curve))
    everything = []
    print("| frame | square (px) | edges | sigma p25 (px) | sigma median (px) |")
    print("|---|---|---|---|---|")
    for name, width, sigmas in per_frame:
        everything.extend(sigmas)
        print(f"| {name} | {width:.1f} | {len(sigmas)} | "
              f"{np.percentile(sigmas, 25):.2f} | {np.median(sigmas):.2f} |")
    print(f"all frames: {len(everything)} edges, corrected sigma p25 "
          f"{np.percentile(everything, 25):.2f} px, median {np.median(everything):.2f} px, "
          f"p75 {np.percentile(everything, 75):.2f} px "
          f"(at about {24.5 / SQUARE_MM:.2f} px per mm on the board)")


if __name__ == "__main__":
    main()

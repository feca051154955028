#!/usr/bin/env python3
"""The thermal camera's reach with our detector and with OpenCV's, on the same frames.

The ArTuga paper's Fig. 14 has the thermal camera's detection rate falling above 6 m with a 22 cm
kit; our simulated altitude experiment held it to about 8 m before the point spread was measured
on real frames (`thermal_edges.py`). This script renders the default kit (22 cm, 4x4_50) through
the Boson 640 preset (640 x 512, 50 deg) with the error budget's thermal optics (point-spread
sigma 1.0 px, NETD 0.04 K: `ThermalOptics::default()`), looking down from each distance with a
random offset within the middle of the frame, a random turn about the marker's normal and up to
10 deg of tilt, and runs on every frame, in one go:

- artuga (`detect --dict 4x4_50 --json`, one call per distance);
- OpenCV 5 ArUco, default parameters + SUBPIX (what the paper's system ran: OpenCV's ArUco);
- OpenCV's ArUco-3 mode.

A detection counts when its id is the kit's and every corner is within 3 px of the truth (the
benches' "wrong reading" bound). Printed per distance: the cell's width in pixels, each
detector's rate, and the largest distance each reads at >= 99 % (the envelope's criterion).

    .venv/bin/python benches/thermal_reach.py [--samples 20] [--psf 1.0] [--sun 900]

`--sun` puts the kit in sunlight (the budget's outdoors term: the black cork warms far more than
the white tape, and the ground around the kit warms too).

Motion (the bolometer's smear, jitter) is not in these frames: `artuga render` draws a still
pose. The simulated altitude experiment has it; the comparison here is of the detectors.
"""

import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import real_photos as rp  # noqa: E402  (the shared peers and scoring)

WRONG_CORNER_PX = 3.0
HALF_FOV_DEG = 25.0  # the thermal preset's horizontal half field of view
CELLS = 6  # 4x4 bits and a one-cell border
SIDE_M = 0.22
PSF = [0.6]  # the point-spread sigma (px) of the renders: --psf
SUN = [0.0]  # sunlight on the kit (W/m2) of the renders, with 2 m/s of wind: --sun


def render(binary, folder, distance, k, rng):
    # Offsets within the middle half of the frame, so the marker is wholly in view at 3 m.
    reach = 0.25 * distance * math.tan(math.radians(HALF_FOV_DEG))
    x, y = rng.uniform(-reach, reach), rng.uniform(-reach, reach)
    name = os.path.join(folder, f"d{distance:.1f}_{k:03d}.png")
    cmd = [
        binary, "render", "thermal", "--kit", "--distance", f"{distance}",
        "--x", f"{x:.4f}", "--y", f"{y:.4f}",
        "--roll", f"{rng.uniform(0, 360):.2f}", "--tilt", f"{rng.uniform(-10, 10):.2f}",
        "--blur", f"{PSF[0]}", "--noise", "0.04", "--seed", str(k + 1), "--out", name, "--force",
    ]
    if SUN[0] > 0.0:
        # The kit outdoors as the budget's outdoors term puts it (`artuga render --sun --wind`,
        # the crate's heat model).
        cmd += ["--sun", f"{SUN[0]}", "--wind", "2"]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"artuga render failed ({out.returncode}): {out.stderr.strip()}")
    with open(name[:-4] + ".truth.json") as f:
        truth = json.load(f)
    return name, list(zip(truth["ids"], truth["corners_px"]))


def good(found, expected):
    """1 when the kit's marker is read with every corner within the bound, else 0; and the
    number of wrong readings (a wrong id, or the right id with a corner off)."""
    hits, wrong, errors = rp.score(found, expected)
    off = sum(1 for e in errors if e > WRONG_CORNER_PX) > 0
    return (1 if hits and not off else 0), wrong + (1 if off else 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default="target/release/artuga")
    ap.add_argument("--samples", type=int, default=20, help="frames per distance")
    ap.add_argument("--distances", default="3:11:0.5", help="start:stop:step in metres")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--psf", type=float, default=1.0,
                    help="point-spread sigma (px); 1.0 is the budget's ThermalOptics")
    ap.add_argument("--sun", type=float, default=0.0,
                    help="sunlight on the kit (W/m2), with the budget's 2 m/s of wind: the "
                         "scene's temperatures from the crate's heat model (render --sun --wind)")
    args = ap.parse_args()
    PSF[0] = args.psf
    SUN[0] = args.sun
    start, stop, step = (float(v) for v in args.distances.split(":"))
    distances = [round(start + i * step, 3) for i in range(int(round((stop - start) / step)) + 1)]
    rng = random.Random(args.seed)
    rp.cv2.setNumThreads(1)
    peers = {
        "OpenCV": rp.opencv_detector("4x4_50", 1, False),
        "OpenCV ArUco-3": rp.opencv_detector("4x4_50", 1, True),
    }
    focal = 320.0 / math.tan(math.radians(HALF_FOV_DEG))
    names = ["artuga", *peers]
    rows, wrong = [], {n: 0 for n in names}
    with tempfile.TemporaryDirectory() as folder:
        for d in distances:
            frames = [render(args.bin, folder, d, k, rng) for k in range(args.samples)]
            ours = rp.run_artuga(args.bin, [f for f, _ in frames], "4x4_50", 1)
            rates = {n: 0 for n in names}
            for f, expected in frames:
                results = {"artuga": ours[f][0]}
                gray = rp.gray8(f)
                for n, det in peers.items():
                    results[n] = rp.run_opencv(det, gray, 1)[0]
                for n in names:
                    hit, bad = good(results[n], expected)
                    rates[n] += hit
                    wrong[n] += bad
            cell = SIDE_M / CELLS * focal / d
            rows.append((d, cell, {n: rates[n] / args.samples for n in names}))
    print(f"machine: {rp.machine()}")
    print(f"{args.samples} frames per distance, Boson 640 preset, PSF sigma {args.psf} px, "
          f"NETD 0.04 K, sun {args.sun:.0f} W/m2")
    print("| distance (m) | cell (px) | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for d, cell, r in rows:
        print(f"| {d:.1f} | {cell:.2f} | " + " | ".join(f"{r[n]:.2f}" for n in names) + " |")
    for n in names:
        reach = [d for d, _, r in rows if r[n] >= 0.99]
        # The largest distance of the first unbroken run at >= 99 % from the nearest distance.
        last = None
        for d, _, r in rows:
            if r[n] < 0.99:
                break
            last = d
        print(f"{n}: reads >= 99 % up to {last} m (any distance at >= 99 %: "
              f"{max(reach) if reach else None} m); wrong readings {wrong[n]}")


if __name__ == "__main__":
    main()

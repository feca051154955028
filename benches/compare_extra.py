#!/usr/bin/env python3
"""artuga against OpenCV (and AprilTag 3 on AprilGrids) on the extra rendered scenes, in one run.

The scenes come from `cargo run --release --example bench_scenes -- DIR --extra` (written to
DIR/extra; run for you when missing): 120 scenes of one weak-dictionary marker (`aruco_original`
and `4x4_1000` in turn) with a shortest side of about 12-30 px, and 40 board scenes (a Kalibr
AprilGrid, 6 x 6 tag36h11 with two-cell borders and corner squares, and a 7 x 5 ArUco
chessboard of 4x4_50 markers meeting at their corners), through the same renderer and scene
model (light, clutter, glare, blur, noise) as the main bench. Issue #14 asks for these beside
`compare_opencv.py`'s table.

    .venv/bin/python benches/compare_extra.py [--scenes /tmp/artuga-bench] [--repeat 3]

Peers, single-threaded, on the same files, as `real_photos.py` runs them (its helpers are used):
artuga (`detect --border B --json`, one call per group, `time_ms`), OpenCV default + SUBPIX with
`markerBorderBits` = the scene's border, OpenCV's ArUco-3 mode, and AprilTag 3 (`pupil-apriltags`,
`quad_decimate` 1 and 2) for tag36h11. Scoring per marker wholly in the image: a detection of a
listed id is matched to that marker; an id not in the scene is a wrong id; a matched detection
with a corner more than 3 px from the truth is a wrong corner (the issue's "wrong reading" is
either). Corner RMS over the matched detections; time is the median per image.
"""

import argparse
import math
import os
import statistics
import subprocess
import sys
import json

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import real_photos as rp  # noqa: E402  (the shared peers and scoring)

WRONG_CORNER_PX = 3.0
SMALL_SIDE_PX = 25.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", default="/tmp/artuga-bench")
    ap.add_argument("--bin", default="target/release/artuga")
    ap.add_argument("--repeat", type=int, default=3, help="timings per image per peer (median kept)")
    args = ap.parse_args()
    folder = os.path.join(args.scenes, "extra")
    truth_path = os.path.join(folder, "truth.json")
    if not os.path.isfile(truth_path):
        subprocess.run(
            ["cargo", "run", "--release", "--example", "bench_scenes", "--", args.scenes, "--extra"],
            check=True,
        )
    with open(truth_path) as f:
        entries = json.load(f)
    rp.cv2.setNumThreads(1)
    groups = {}
    for e in entries:
        groups.setdefault((e["family"], e["dict"], e["border"]), []).append(e)
    rows = []
    for (family, d, border), group in groups.items():
        files = [os.path.join(folder, e["file"]) for e in group]
        ours = rp.run_artuga(args.bin, files, d, border)
        detectors = {
            "OpenCV default+SUBPIX": rp.opencv_detector(d, border, False),
            "OpenCV ArUco-3": rp.opencv_detector(d, border, True),
        }
        if d in rp.APRILTAG_FAMILIES and rp.pupil_apriltags is not None:
            for dec in (1, 2):
                detectors[f"AprilTag 3 dec {dec}"] = rp.pupil_apriltags.Detector(
                    families=rp.APRILTAG_FAMILIES[d], nthreads=1, quad_decimate=dec
                )
        tally = {}
        for e, path in zip(group, files):
            expected = [(m["id"], m["corners_px"]) for m in e["markers"]]
            gray = rp.gray8(path)
            results = {"artuga": ours[path]}
            for name, det in detectors.items():
                run = rp.run_apriltag if name.startswith("AprilTag") else rp.run_opencv
                results[name] = run(det, gray, args.repeat)
            for name, (found, ms) in results.items():
                t = tally.setdefault(name, {"found": 0, "expected": 0, "big_found": 0, "big": 0,
                                            "wrong_ids": 0, "wrong_corners": 0, "errors": [], "ms": []})
                hits, wrong, errors = rp.score(found, expected)
                t["found"] += hits
                t["expected"] += len(expected)
                t["wrong_ids"] += wrong
                t["errors"] += errors
                t["wrong_corners"] += sum(
                    1 for k in range(0, len(errors), 4) if max(errors[k:k + 4]) > WRONG_CORNER_PX
                )
                t["ms"].append(ms)
                big = [(i, c) for (i, c), m in zip(expected, e["markers"]) if m["side_px"] >= SMALL_SIDE_PX]
                t["big"] += len(big)
                t["big_found"] += rp.score(found, big)[0] if big else 0
        for name, t in tally.items():
            rows.append((family, d, name, t))
    print(f"Machine: {rp.machine()}; repeat {args.repeat} (median per image).\n")
    print("| family | dict | peer | found / expected | rate | rate, side >= 25 px | wrong ids | "
          "wrong corners (> 3 px) | corner RMS (px) | median ms per frame |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for family, d, name, t in rows:
        rms = math.sqrt(statistics.mean(v * v for v in t["errors"])) if t["errors"] else float("nan")
        big = f"{t['big_found'] / t['big']:.3f} ({t['big']})" if t["big"] else "-"
        print(f"| {family} | {d} | {name} | {t['found']} / {t['expected']} | "
              f"{t['found'] / max(t['expected'], 1):.3f} | {big} | {t['wrong_ids']} | "
              f"{t['wrong_corners']} | {rms:.3f} | {statistics.median(t['ms']):.2f} |")
    if rp.pupil_apriltags is None:
        print("\nAprilTag 3 NOT RUN: pupil-apriltags is not installed in this venv.")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The Python bindings' speed: threads, the in-place read, and OpenCV on the same arrays.

Run from the repository root after `./scripts/test` (which builds the bindings into .venv):

    .venv/bin/python benches/python_threads.py [--frames 100] [--repeat 5]

On the same 1440 x 1080 rendered frames (the CLI's renders: markers at 1.5-6 m, noise, blur,
clutter), in one run, each figure the median of --repeat runs:
- artuga, 1 thread, then 4 threads of a ThreadPoolExecutor over the frames (the GIL is
  released while detecting, so the threads run on separate cores): wall time per frame and the
  speed-up 1 thread / 4 threads (bounded by the machine's cores);
- the same frames as non-contiguous views (a transposed copy's .T), which the bindings copy
  before detecting: the cost of the copy, per frame;
- OpenCV's cv2.aruco.ArucoDetector (default + CORNER_REFINE_SUBPIX) from Python on the same
  arrays, one thread (cv2.setNumThreads(1)), then 4 Python threads (cv2 releases the GIL too).
Results are checked equal between 1 and 4 threads before any time is printed.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np

import artuga

REPO = Path(__file__).resolve().parents[1]
SCENES = [
    ["--distance", "1.5", "--yaw", "25", "--noise", "2"],
    ["--distance", "3", "--tilt", "35", "--noise", "3", "--blur", "0.8"],
    ["--distance", "6", "--roll", "20", "--noise", "1.5"],
    ["--distance", "2", "--clutter", "30", "--noise", "2"],
]


def renders(binary: Path, folder: Path) -> list:
    frames = []
    for i, flags in enumerate(SCENES):
        path = folder / f"scene{i}.png"
        subprocess.run([str(binary), "render", *flags, "--seed", str(i + 1), "--out", str(path)],
                       check=True, capture_output=True)
        frames.append(cv2.imread(str(path), cv2.IMREAD_UNCHANGED))
    return frames


def timed(run, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--bin", default=os.environ.get("ARTUGA_BIN", REPO / "target/release/artuga"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base = renders(Path(args.bin), Path(tmp))
    frames = [base[i % len(base)] for i in range(args.frames)]
    views = [np.ascontiguousarray(f.T).T for f in frames]
    detector = artuga.Detector("4x4_50")
    key = lambda found: [(d.id, d.corners.tobytes()) for d in found]  # noqa: E731
    one = [key(detector.detect(f)) for f in frames]
    with ThreadPoolExecutor(4) as pool:
        four = list(pool.map(lambda f: key(detector.detect(f)), frames))
    if one != four or not all(one):
        sys.exit("the 4-thread results differ from the 1-thread ones (or a frame found nothing)")

    def ours(threads: int, data) -> float:
        if threads == 1:
            return timed(lambda: [detector.detect(f) for f in data], args.repeat)
        with ThreadPoolExecutor(threads) as pool:
            return timed(lambda: list(pool.map(detector.detect, data)), args.repeat)

    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    opencv = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50),
                                     params)
    cv2.setNumThreads(1)

    def theirs(threads: int) -> float:
        if threads == 1:
            return timed(lambda: [opencv.detectMarkers(f) for f in frames], args.repeat)
        with ThreadPoolExecutor(threads) as pool:
            return timed(lambda: list(pool.map(opencv.detectMarkers, frames)), args.repeat)

    n = len(frames)
    rows = [
        ("artuga, 1 thread", ours(1, frames)),
        ("artuga, 4 threads", ours(4, frames)),
        ("artuga, 1 thread, non-contiguous views (copied)", ours(1, views)),
        ("OpenCV ArucoDetector, 1 thread", theirs(1)),
        ("OpenCV ArucoDetector, 4 Python threads", theirs(4)),
    ]
    load = os.getloadavg()
    print(f"{n} frames 1440x1080, median of {args.repeat}; {os.cpu_count()} cores, "
          f"load {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}")
    print("| run | ms per frame | frames/s |")
    print("|---|---|---|")
    for name, seconds in rows:
        print(f"| {name} | {1e3 * seconds / n:.2f} | {n / seconds:.1f} |")
    t = dict(rows)
    print(f"speed-up of 4 threads over 1: {t['artuga, 1 thread'] / t['artuga, 4 threads']:.2f}")
    print(f"copy of a non-contiguous frame: "
          f"{1e3 * (t['artuga, 1 thread, non-contiguous views (copied)'] - t['artuga, 1 thread']) / n:+.2f} ms")
    print(f"artuga / OpenCV time, 1 thread: "
          f"{t['artuga, 1 thread'] / t['OpenCV ArucoDetector, 1 thread']:.2f}")


if __name__ == "__main__":
    main()

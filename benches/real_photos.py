#!/usr/bin/env python3
"""artuga's detector against OpenCV and AprilTag 3 on every real photo set in ../shared/realdata.

Run from the repository root after `cargo build --release`:

    .venv/bin/python benches/real_photos.py [--realdata ../shared/realdata] [--repeat 3]

Peers, single-threaded, on the same files in one run:
- artuga: one `target/release/artuga detect <files> --dict D [--border B] --json` call per set
  and dictionary; `time_ms` per image is detection only (decoding the file excluded);
- OpenCV default: `cv2.aruco.ArucoDetector`, default parameters + CORNER_REFINE_SUBPIX
  (`markerBorderBits` = the set's border), `cv2.setNumThreads(1)`;
- OpenCV ArUco-3: the same with `useAruco3Detection = True`;
- AprilTag 3 (`pupil-apriltags`, one thread, `quad_decimate` 1 and 2), AprilTag families only.
OpenCV and AprilTag are timed around the detection call alone, on the image already loaded as
8-bit gray (16-bit frames stretched as artuga stretches them: min..max to 0..255).

Scoring, per set: found / expected (a detection counts when its id is one the source lists, once
per listed marker), wrong ids (any other id, or a listed id more often than listed), corner
error where the source gives corners (mean and worst distance, px), median time per frame. The
sets and what their sources expect are in ../shared/realdata/README.md.
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time

import cv2
import numpy as np

try:
    import pupil_apriltags
except ImportError:  # the table says so instead of silently dropping the column
    pupil_apriltags = None

OPENCV_DICTS = {
    "4x4_50": cv2.aruco.DICT_4X4_50,
    "4x4_1000": cv2.aruco.DICT_4X4_1000,
    "5x5_1000": cv2.aruco.DICT_5X5_1000,
    "6x6_250": cv2.aruco.DICT_6X6_250,
    "apriltag_36h11": cv2.aruco.DICT_APRILTAG_36h11,
    "aruco_original": cv2.aruco.DICT_ARUCO_ORIGINAL,
}
APRILTAG_FAMILIES = {"apriltag_36h11": "tag36h11"}


def machine():
    model = "unknown"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    nproc = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    return f"{nproc} cores, {model}; load average {load}; OpenCV {cv2.__version__}"


def sets(root):
    """(set, image path, dict, border, expected [(id, corners or None)]) for every image."""
    out = []
    folder = os.path.join(root, "opencv_contrib_aruco")
    gt = json.load(open(os.path.join(folder, "groundtruth.json")))
    for name, entry in gt.items():
        if name.startswith("_"):
            continue
        if "expected_id_multiset" in entry:
            expected = [(i, None) for i in entry["expected_id_multiset"]]
        else:
            expected = [(m["id"], m["corners"]) for m in entry["markers"]]
        d = entry["dict"]
        if d.endswith(".yml"):
            d = os.path.join(folder, d)
        out.append(("opencv_contrib_aruco", os.path.join(folder, name), d, 1, expected))
    folder = os.path.join(root, "ubiquity_fiducials")
    gt = json.load(open(os.path.join(folder, "groundtruth.json")))
    for name, entry in gt.items():
        if name in ("_about", "camera"):
            continue
        if "expected_ids" in entry:
            expected = [(i, None) for i in entry["expected_ids"]]
        else:
            expected = [(m["id"], m["corners"]) for m in entry["markers"]]
        out.append(("ubiquity_fiducials", os.path.join(folder, name), entry["dict"], 1, expected))
    folder = os.path.join(root, "kerbaljeb_ece499")
    for entry in json.load(open(os.path.join(folder, "groundtruth.json"))):
        expected = [(i, None) for i in entry["ids"]]
        out.append(("kerbaljeb_ece499", os.path.join(folder, entry["image"]), entry["dict"], 1, expected))
    folder = os.path.join(root, "aprilgrid_rs")
    for entry in json.load(open(os.path.join(folder, "truth.json"))):
        expected = [(i, None) for i in entry["ids"]]
        # Kalibr prints its tags with a two-cell black border.
        out.append(("aprilgrid_rs", os.path.join(folder, entry["image"]), "apriltag_36h11", 2, expected))
    return out


def gray8(path):
    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2GRAY if image.shape[2] == 4 else cv2.COLOR_BGR2GRAY)
    if image.dtype != np.uint8:
        image = cv2.normalize(image, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    return image


def opencv_dictionary(name):
    if name in OPENCV_DICTS:
        return cv2.aruco.getPredefinedDictionary(OPENCV_DICTS[name])
    fs = cv2.FileStorage(name, cv2.FILE_STORAGE_READ)
    d = cv2.aruco.Dictionary()
    d.readDictionary(fs.root())
    return d


def opencv_detector(name, border, aruco3):
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    params.markerBorderBits = border
    params.useAruco3Detection = aruco3
    return cv2.aruco.ArucoDetector(opencv_dictionary(name), params)


def timed(fn, repeat):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append((time.perf_counter() - start) * 1e3)
    return result, statistics.median(times)


def run_opencv(detector, gray, repeat):
    (corners, ids, _), ms = timed(lambda: detector.detectMarkers(gray), repeat)
    found = []
    if ids is not None:
        for c, i in zip(corners, ids.ravel()):
            found.append((int(i), c.reshape(4, 2).astype(float).tolist()))
    return found, ms


def run_apriltag(detector, gray, repeat):
    tags, ms = timed(lambda: detector.detect(gray), repeat)
    # pupil-apriltags lists the corners as (OpenCV's) top-right, top-left, bottom-left,
    # bottom-right (checked on the bench's rendered tag36h11 scenes): swapped in pairs.
    found = []
    for t in tags:
        c = t.corners.tolist()
        found.append((int(t.tag_id), [c[1], c[0], c[3], c[2]]))
    return found, ms


def run_artuga(binary, files, dict_name, border):
    cmd = [binary, "detect", *files, "--dict", dict_name, "--border", str(border), "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"artuga failed ({out.returncode}): {out.stderr.strip()[:2000]}")
    return {
        r["image"]: ([(d["id"], d["corners"]) for d in r["detections"]], r["time_ms"])
        for r in json.loads(out.stdout)
    }


def score(found, expected):
    """(found, wrong, corner errors) of one image."""
    left = list(expected)
    hits, wrong, errors = 0, 0, []
    for fid, corners in found:
        match = [k for k, (eid, _) in enumerate(left) if eid == fid]
        if not match:
            wrong += 1
            continue
        # The listed marker of that id nearest to this detection.
        def distance(k):
            truth = left[k][1]
            if truth is None:
                return 0.0
            return max(math.dist(corners[j], truth[j]) for j in range(4))
        k = min(match, key=distance)
        if left[k][1] is not None:
            errors.extend(math.dist(corners[j], left[k][1][j]) for j in range(4))
        left.pop(k)
        hits += 1
    return hits, wrong, errors


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--realdata", default=os.environ.get("ARTUGA_REALDATA", "../shared/realdata"))
    ap.add_argument("--bin", default="target/release/artuga")
    ap.add_argument("--repeat", type=int, default=3, help="timings per image per peer (median kept)")
    args = ap.parse_args()
    if not os.path.isfile(os.path.join(args.realdata, "README.md")):
        sys.exit(f"no real data at {args.realdata} (set --realdata or ARTUGA_REALDATA)")
    cv2.setNumThreads(1)
    images = sets(args.realdata)
    peers = ["artuga", "OpenCV default+SUBPIX", "OpenCV ArUco-3", "AprilTag 3 dec 1", "AprilTag 3 dec 2"]
    # per (set, peer): [found, expected, wrong, errors, times]
    table = {}
    groups = {}
    for s, path, d, border, expected in images:
        groups.setdefault((s, d, border), []).append((path, expected))
    for (s, d, border), entries in groups.items():
        ours = run_artuga(args.bin, [p for p, _ in entries], d, border)
        detectors = {
            "OpenCV default+SUBPIX": opencv_detector(d, border, False),
            "OpenCV ArUco-3": opencv_detector(d, border, True),
        }
        if d in APRILTAG_FAMILIES and pupil_apriltags is not None:
            for dec in (1, 2):
                detectors[f"AprilTag 3 dec {dec}"] = pupil_apriltags.Detector(
                    families=APRILTAG_FAMILIES[d], nthreads=1, quad_decimate=dec
                )
        for path, expected in entries:
            gray = gray8(path)
            results = {"artuga": ours[path]}
            for peer, det in detectors.items():
                if peer.startswith("AprilTag"):
                    results[peer] = run_apriltag(det, gray, args.repeat)
                else:
                    results[peer] = run_opencv(det, gray, args.repeat)
            line = []
            for peer in peers:
                if peer not in results:
                    continue
                found, ms = results[peer]
                hits, wrong, errors = score(found, expected)
                row = table.setdefault((s, peer), [0, 0, 0, [], []])
                row[0] += hits
                row[1] += len(expected)
                row[2] += wrong
                row[3].extend(errors)
                row[4].append(ms)
                line.append(f"{peer} {hits}/{len(expected)} wrong {wrong} {ms:.1f} ms")
            print(f"{os.path.basename(path)}: " + "; ".join(line), file=sys.stderr)
    print(f"Machine: {machine()}; repeat {args.repeat} (median per image).\n")
    print("| set | peer | found / expected | rate | wrong ids | corner error mean / worst (px) | median ms per frame |")
    print("|---|---|---|---|---|---|---|")
    for s in dict.fromkeys(k[0] for k in table):
        for peer in peers:
            if (s, peer) not in table:
                continue
            found, expected, wrong, errors, times = table[(s, peer)]
            err = (
                f"{statistics.mean(errors):.2f} / {max(errors):.2f}" if errors else "(no corners given)"
            )
            print(
                f"| {s} | {peer} | {found} / {expected} | {found / expected:.3f} | {wrong} | {err} | {statistics.median(times):.2f} |"
            )
    if pupil_apriltags is None:
        print("\nAprilTag 3 NOT RUN: pupil-apriltags is not installed in this venv.")


if __name__ == "__main__":
    main()

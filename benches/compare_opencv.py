#!/usr/bin/env python3
"""artuga's detector against OpenCV 5's ArucoDetector on the same rendered scenes, in one run.

Run from the repository root after `cargo build --release`:

    .venv/bin/python benches/compare_opencv.py [--scenes /tmp/artuga-bench] [--repeat 3]

It builds nothing: it expects `target/release/artuga` and the scene set written by
`cargo run --release --example bench_scenes -- DIR` (run for you when DIR is missing).

Peers, both single-threaded, on identical files:
- artuga: ONE `artuga detect <all files of a dictionary> --dict D --json` call per dictionary;
  its `time_ms` per image is detection only (decoding the PNG excluded).
- OpenCV: `cv2.aruco.ArucoDetector` with default parameters plus
  `cornerRefinementMethod = CORNER_REFINE_SUBPIX`, `cv2.setNumThreads(1)`; only
  `detectMarkers` is timed (time.perf_counter), on the image already loaded as 8-bit gray.
The two alternate dictionary by dictionary, so machine noise falls on both alike; with
`--repeat R` every image is timed R times per peer and its median time kept.

Scoring (truth.json of the scene set):
- detected: a detection with the scene's id whose corners are within half a side of the truth
  (mean corner distance); any other detection is a false positive (wrong id, misplaced, or any
  detection on a no-marker scene);
- wrong corners: detected, but with a corner more than 3 px from the truth (the issue's other
  wrong reading), listed by scene after the table;
- corner RMS: sqrt(mean squared corner distance) over the 4 corners of every scene both peers
  detect;
- time: median per image over all scenes (marker and empty) of each resolution;
- pose: on the `pose_set` scenes (visual preset, 1 m, blur <= 1, noise <= 4), artuga's pose from
  a second `artuga detect --camera visual.yaml --length 0.22` call (not timed) and OpenCV's
  `solvePnP(SOLVEPNP_IPPE_SQUARE)` on its corners; median |error| across (x, y) and in z (mm).

It prints one table (Markdown) with the issue's targets, then the misses, corner errors and false
positives by category, so a missed target says where it is missed, and last AprilTag 3
(`pupil-apriltags`, decimate 1 and 2) on the tag36h11 scenes beside artuga's results of the run. "glare saturating the
marker": 0.1 x illumination + the glare blob reaches full scale at one of the marker's corners
or its centre (part of the black border or cells is pure white there).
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

OPENCV_DICTS = {
    "4x4_50": cv2.aruco.DICT_4X4_50,
    "5x5_100": cv2.aruco.DICT_5X5_100,
    "6x6_250": cv2.aruco.DICT_6X6_250,
    "7x7_1000": cv2.aruco.DICT_7X7_1000,
    "apriltag_36h11": cv2.aruco.DICT_APRILTAG_36h11,
    "aruco_original": cv2.aruco.DICT_ARUCO_ORIGINAL,
}
MARKER_SIDE_M = 0.22
SMALL_SIDE_PX = 25.0


def machine():
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    nproc = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    return f"{nproc} cores (nproc), {model}; load average {load}; OpenCV {cv2.__version__}"


def run_artuga(binary, files, dict_name, extra=()):
    cmd = [binary, "detect", *files, "--dict", dict_name, "--json", *extra]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode not in (0,):
        sys.exit(f"artuga failed ({out.returncode}): {out.stderr.strip()[:2000]}")
    reports = json.loads(out.stdout)
    by_file = {}
    for r in reports:
        if "error" in r:
            sys.exit(f"artuga could not read {r['image']}: {r['error']}")
        by_file[os.path.basename(r["image"])] = r
    return by_file


def opencv_detector(dict_name):
    dictionary = cv2.aruco.getPredefinedDictionary(OPENCV_DICTS[dict_name])
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    return cv2.aruco.ArucoDetector(dictionary, params)


def run_opencv(detector, gray):
    start = time.perf_counter()
    corners, ids, _ = detector.detectMarkers(gray)
    ms = (time.perf_counter() - start) * 1e3
    found = []
    if ids is not None:
        for c, i in zip(corners, ids.ravel()):
            found.append({"id": int(i), "corners": c.reshape(4, 2).astype(float).tolist()})
    return found, ms


# The wrong reading: a wrong id, or a corner farther than this from the truth (px).
WRONG_CORNER_PX = 3.0


def corner_distances(found, truth):
    return [math.dist(found[k], truth[k]) for k in range(4)]


def score(entry, detections):
    """(matched detection or None, [false positive detections])."""
    if entry["id"] is None:
        return None, list(detections)
    match, fps = None, []
    for d in detections:
        ok = d["id"] == entry["id"] and statistics.mean(
            corner_distances(d["corners"], entry["corners_px"])
        ) < 0.5 * entry["mean_side_px"]
        if ok and match is None:
            match = d
        else:
            fps.append(d)
    return match, fps


def gained_5_pts(ours, theirs, scenes):
    """Whether `ours` scenes found is at least 5 percentage points of `scenes` above `theirs`:
    compared in whole scenes (100 x gain >= 5 x scenes), since in floating point 319 / 360 -
    301 / 360, exactly 0.05, compares below 0.05."""
    return 100 * (ours - theirs) >= 5 * scenes


def glare_on_marker(entry):
    """The largest black level (fraction of full scale: 0.1 x illumination + the glare blob) at
    the marker's corners and centre, or None without glare: >= 1 means the glare saturates part
    of the marker (its black border or cells turn white there)."""
    p = entry["params"]
    g = p["glare"]
    if g is None:
        return None
    pts = entry["corners_px"] + [np.mean(entry["corners_px"], axis=0).tolist()]
    black = 0.1 * p["illumination"]
    return max(
        black + g["peak"] * math.exp(-math.dist(q, g["centre_px"]) ** 2 / (2 * g["sigma_px"] ** 2))
        for q in pts
    )


def scene_rms(matches, entries):
    sq = [
        d * d
        for e in entries
        for d in corner_distances(matches[e["file"]]["corners"], e["corners_px"])
    ]
    return math.sqrt(statistics.mean(sq)) if sq else float("nan")


def fmt_glare(entry):
    level = glare_on_marker(entry)
    return "no" if level is None else f"{level:.2f}"


def categories(entry):
    """The difficulty labels of a marker scene (a scene may have several)."""
    p = entry["params"]
    labels = [entry["camera"]]
    level = glare_on_marker(entry)
    if level is not None:
        labels.append("glare" if level < 1.0 else "glare saturating the marker")
    if entry["side_px"] < SMALL_SIDE_PX:
        labels.append("small<25px")
    elif entry["side_px"] < 40:
        labels.append("side25-40px")
    if p["light"] != "normal":
        labels.append(p["light"])
    if p["blur_sigma_px"] > 1.5:
        labels.append("blur>1.5")
    if p["noise_sigma"] > 6:
        labels.append("noise>6")
    if p.get("tilt_deg", 0) > 50:
        labels.append("tilt>50")
    if p["clutter"] > 0:
        labels.append("clutter")
    labels.append(entry["dict"])
    return labels


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", default="/tmp/artuga-bench")
    ap.add_argument("--bin", default="target/release/artuga")
    ap.add_argument("--repeat", type=int, default=3, help="timings per image per peer (median kept)")
    ap.add_argument("--raw", help="also write every scene's detections and times to this JSON file")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    if not os.path.exists(args.bin):
        sys.exit(f"{args.bin} is missing: run `cargo build --release` first")
    if not os.path.exists(os.path.join(args.scenes, "truth.json")):
        print(f"{args.scenes} has no scene set: generating it", file=sys.stderr)
        subprocess.run(
            ["cargo", "run", "--release", "--example", "bench_scenes", "--", args.scenes],
            check=True,
        )
    with open(os.path.join(args.scenes, "truth.json")) as f:
        truth = json.load(f)
    by_dict = {}
    for e in truth:
        by_dict.setdefault(e["dict"], []).append(e)

    ours, theirs = {}, {}  # file -> (detections, [ms...])
    for dict_name, entries in by_dict.items():
        files = [os.path.join(args.scenes, e["file"]) for e in entries]
        grays = {e["file"]: cv2.imread(p, cv2.IMREAD_GRAYSCALE) for e, p in zip(entries, files)}
        detector = opencv_detector(dict_name)
        run_opencv(detector, grays[entries[0]["file"]])  # warm-up
        for r in range(args.repeat):
            reports = run_artuga(args.bin, files, dict_name)
            for e in entries:
                rep = reports[e["file"]]
                ours.setdefault(e["file"], (rep["detections"], []))[1].append(rep["time_ms"])
            for e in entries:
                found, ms = run_opencv(detector, grays[e["file"]])
                theirs.setdefault(e["file"], (found, []))[1].append(ms)

    # Pose subset: artuga with the camera (separate, untimed call); OpenCV's IPPE_SQUARE.
    pose_entries = [e for e in truth if e.get("pose_set")]
    ours_pose = {}
    for dict_name in sorted({e["dict"] for e in pose_entries}):
        files = [os.path.join(args.scenes, e["file"]) for e in pose_entries if e["dict"] == dict_name]
        cam = os.path.join(args.scenes, "visual.yaml")
        ours_pose.update(run_artuga(args.bin, files, dict_name, ["--camera", cam, "--length", str(MARKER_SIDE_M)]))
    fs = cv2.FileStorage(os.path.join(args.scenes, "visual.yaml"), cv2.FILE_STORAGE_READ)
    K, dist = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat()
    h = MARKER_SIDE_M / 2
    object_points = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64)

    peers = {"artuga": ours, "OpenCV": theirs}
    stats = {}
    misses = {name: [] for name in peers}
    fp_list = {name: [] for name in peers}
    matched = {name: {} for name in peers}
    for name, results in peers.items():
        for e in truth:
            dets, _ = results[e["file"]]
            m, fps = score(e, dets)
            if m is not None:
                matched[name][e["file"]] = m
            elif e["id"] is not None:
                misses[name].append(e)
            for d in fps:
                fp_list[name].append((e, d))
    marker_scenes = [e for e in truth if e["id"] is not None]
    big = [e for e in marker_scenes if e["side_px"] >= SMALL_SIDE_PX]
    big_unsat = [e for e in big if (glare_on_marker(e) or 0.0) < 1.0]
    both = [e for e in marker_scenes if e["file"] in matched["artuga"] and e["file"] in matched["OpenCV"]]
    for name, results in peers.items():
        s = {}
        s["found"] = sum(e["file"] in matched[name] for e in marker_scenes)
        s["rate"] = s["found"] / len(marker_scenes)
        s["rate_big"] = sum(e["file"] in matched[name] for e in big) / len(big)
        s["fp"] = len(fp_list[name])
        s["fp_scenes"] = len({e["file"] for e, _ in fp_list[name]})
        # (scene, worst corner distance) of the detections with a corner past WRONG_CORNER_PX.
        worst = {e["file"]: (e, max(corner_distances(matched[name][e["file"]]["corners"], e["corners_px"])))
                 for e in marker_scenes if e["file"] in matched[name]}
        s["wrong_corners"] = sorted((w for w in worst.values() if w[1] > WRONG_CORNER_PX),
                                    key=lambda w: w[0]["file"])
        s["rms"] = scene_rms(matched[name], both)
        s["rate_big_unsat"] = sum(e["file"] in matched[name] for e in big_unsat) / len(big_unsat)
        for w, h_ in ((1440, 1080), (640, 512)):
            times = [statistics.median(results[e["file"]][1]) for e in truth if (e["width"], e["height"]) == (w, h_)]
            s[f"t{w}"] = statistics.median(times)
        # Pose at 1 m.
        lat, dep = [], []
        for e in pose_entries:
            t = np.array(e["tvec"])
            if name == "artuga":
                m = None
                rep = ours_pose.get(e["file"])
                if rep is not None:
                    m, _ = score(e, rep["detections"])
                if m is None or m.get("pose") is None:
                    continue
                est = np.array(m["pose"]["tvec"])
            else:
                m = matched[name].get(e["file"])
                if m is None:
                    continue
                ok, _, tvec = cv2.solvePnP(
                    object_points, np.array(m["corners"], dtype=np.float64), K, dist,
                    flags=cv2.SOLVEPNP_IPPE_SQUARE,
                )
                if not ok:
                    continue
                est = tvec.ravel()
            d = (est - t) * 1e3
            lat.append(math.hypot(d[0], d[1]))
            dep.append(abs(d[2]))
        s["pose_n"] = len(lat)
        s["pose_xy"] = statistics.median(lat) if lat else float("nan")
        s["pose_z"] = statistics.median(dep) if dep else float("nan")
        stats[name] = s

    if args.raw:
        with open(args.raw, "w") as f:
            json.dump({n: {k: {"detections": v[0], "time_ms": v[1]} for k, v in r.items()}
                       for n, r in peers.items()}, f)
    a, o = stats["artuga"], stats["OpenCV"]
    ratio = lambda x, y: x / y if y else float("nan")
    yes = lambda ok: "met" if ok else "**missed**"
    n_empty = len(truth) - len(marker_scenes)
    n_vis = sum(1 for e in truth if e["width"] == 1440)
    n_th = len(truth) - n_vis
    rows = [
        (f"detection rate, all {len(marker_scenes)} marker scenes", f"{a['rate']:.3f}", f"{o['rate']:.3f}",
         f"{(a['rate'] - o['rate']) * 100:+.1f} pts", ">= OpenCV + 5 pts", yes(gained_5_pts(a["found"], o["found"], len(marker_scenes)))),
        (f"detection rate, {len(big)} scenes with side >= 25 px", f"{a['rate_big']:.3f}", f"{o['rate_big']:.3f}",
         f"{(a['rate_big'] - o['rate_big']) * 100:+.1f} pts", ">= 0.95", yes(a["rate_big"] >= 0.95)),
        (f"(info) detection rate, {len(big_unsat)} scenes with side >= 25 px and no glare saturating the marker",
         f"{a['rate_big_unsat']:.3f}", f"{o['rate_big_unsat']:.3f}",
         f"{(a['rate_big_unsat'] - o['rate_big_unsat']) * 100:+.1f} pts", "", ""),
        (f"false positives (detections; on {n_empty} empty + marker scenes)", f"{a['fp']} ({a['fp_scenes']} scenes)",
         f"{o['fp']} ({o['fp_scenes']} scenes)", "", "0", yes(a["fp"] == 0)),
        (f"wrong corners: detections of the right id with a corner > {WRONG_CORNER_PX:g} px from the truth",
         f"{len(a['wrong_corners'])}", f"{len(o['wrong_corners'])}", "", "0", yes(not a["wrong_corners"])),
        (f"corner RMS error (px), {len(both)} scenes both detect", f"{a['rms']:.3f}", f"{o['rms']:.3f}",
         f"{ratio(a['rms'], o['rms']):.2f}", "<= 0.3 and <= 0.8 x OpenCV",
         yes(a["rms"] <= 0.3 and a["rms"] <= 0.8 * o["rms"])),
        (f"median time per image (ms), 1440x1080 ({n_vis} images)", f"{a['t1440']:.2f}", f"{o['t1440']:.2f}",
         f"{ratio(a['t1440'], o['t1440']):.3f}", "ratio <= 0.333", yes(ratio(a["t1440"], o["t1440"]) <= 1 / 3)),
        (f"median time per image (ms), 640x512 ({n_th} images)", f"{a['t640']:.2f}", f"{o['t640']:.2f}",
         f"{ratio(a['t640'], o['t640']):.3f}", "ratio <= 0.333", yes(ratio(a["t640"], o["t640"]) <= 1 / 3)),
        (f"pose at 1 m, median error across x,y (mm), on {len(pose_entries)} scenes (found: artuga {a['pose_n']}, OpenCV {o['pose_n']})",
         f"{a['pose_xy']:.3f}", f"{o['pose_xy']:.3f}", f"{ratio(a['pose_xy'], o['pose_xy']):.2f}", "<= 2 mm",
         yes(a["pose_xy"] <= 2.0)),
        ("pose at 1 m, median error in z (mm)", f"{a['pose_z']:.3f}", f"{o['pose_z']:.3f}",
         f"{ratio(a['pose_z'], o['pose_z']):.2f}", "<= 5 mm", yes(a["pose_z"] <= 5.0)),
    ]
    print(f"Machine: {machine()}")
    print(f"Scenes: {args.scenes} ({len(marker_scenes)} with a marker, {n_empty} without); "
          f"timings: median of {args.repeat} per image, then median over images")
    print()
    print("| metric | artuga | OpenCV | artuga vs OpenCV | target | artuga |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print()

    # Where the misses are.
    labels = {}
    for e in marker_scenes:
        for l in categories(e):
            labels.setdefault(l, []).append(e)
    print("Median time per image (ms) by rendered noise sigma (all scenes of the resolution; "
          "artuga / OpenCV = ratio of the medians, and the median of the per-image ratios):")
    print()
    print("| resolution | noise sigma (DN) | images | artuga | OpenCV | ratio of medians | median per-image ratio |")
    print("|---|---|---|---|---|---|---|")
    for w, h_ in ((1440, 1080), (640, 512)):
        for lo, hi in ((1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 7), (7, 8), (1, 8)):
            es = [e for e in truth if (e["width"], e["height"]) == (w, h_)
                  and lo <= e["params"]["noise_sigma"] < hi + (1e-9 if hi == 8 else 0)]
            if not es:
                continue
            t = {n: [statistics.median(peers[n][e["file"]][1]) for e in es] for n in peers}
            per = statistics.median(x / y for x, y in zip(t["artuga"], t["OpenCV"]))
            ma, mo = statistics.median(t["artuga"]), statistics.median(t["OpenCV"])
            label = "all" if (lo, hi) == (1, 8) else f"{lo}-{hi}"
            print(f"| {w}x{h_} | {label} | {len(es)} | {ma:.2f} | {mo:.2f} | {ma / mo:.3f} | {per:.3f} |")
    print()
    print("Misses and corner RMS by category (a scene counts in each of its categories; RMS over "
          "the category's scenes both detect):")
    print()
    print("| category | scenes | artuga missed | OpenCV missed | both detect | artuga RMS px | OpenCV RMS px |")
    print("|---|---|---|---|---|---|---|")
    missed = {n: {e["file"] for e in misses[n]} for n in peers}
    both_files = {e["file"] for e in both}
    for l, es in sorted(labels.items(), key=lambda kv: -sum(e["file"] in missed["artuga"] for e in kv[1])):
        common = [e for e in es if e["file"] in both_files]
        rms = {n: scene_rms(matched[n], common) for n in peers}
        print(f"| {l} | {len(es)} | {sum(e['file'] in missed['artuga'] for e in es)} "
              f"| {sum(e['file'] in missed['OpenCV'] for e in es)} | {len(common)} "
              f"| {rms['artuga']:.3f} | {rms['OpenCV']:.3f} |")
    print()
    print("Per-scene corner RMS (px) on the scenes both detect: median / 90th percentile / max")
    for n in peers:
        per = sorted(scene_rms(matched[n], [e]) for e in both)
        print(f"  {n}: {statistics.median(per):.3f} / {per[int(0.9 * (len(per) - 1))]:.3f} / {per[-1]:.3f}")
    worst = sorted(both, key=lambda e: -scene_rms(matched["artuga"], [e]))[:10]
    print("  artuga's 10 worst (artuga RMS / OpenCV RMS):")
    for e in worst:
        p = e["params"]
        print(f"    {e['file']} {e['camera']} {e['dict']} side {e['side_px']:.0f} px: "
              f"{scene_rms(matched['artuga'], [e]):.2f} / {scene_rms(matched['OpenCV'], [e]):.2f}; "
              f"tilt {p['tilt_deg']:.0f} light {p['light']} glare {fmt_glare(e)} "
              f"blur {p['blur_sigma_px']:.2f} noise {p['noise_sigma']:.1f} clutter {p['clutter']}")
    print()
    for n in peers:
        big_miss = [e for e in misses[n] if e["side_px"] >= SMALL_SIDE_PX]
        print(f"{n}: missed {len(misses[n])} scenes, {len(big_miss)} of them with side >= 25 px:")
        for e in big_miss:
            p = e["params"]
            print(f"  {e['file']} {e['camera']} {e['dict']} id {e['id']} side {e['side_px']:.0f} px "
                  f"range {p['range_m']:.2f} m tilt {p['tilt_deg']:.0f} light {p['light']} "
                  f"({p['illumination']:.2f}) glare {fmt_glare(e)} "
                  f"blur {p['blur_sigma_px']:.2f} noise {p['noise_sigma']:.1f} clutter {p['clutter']}")
    print()
    for n in peers:
        print(f"{n}: {len(stats[n]['wrong_corners'])} wrong corners (> {WRONG_CORNER_PX:g} px):")
        for e, worst in stats[n]["wrong_corners"]:
            print(f"  {e['file']} {e['camera']} {e['dict']} side {e['side_px']:.0f} px: worst corner {worst:.2f} px; "
                  f"glare {fmt_glare(e)} blur {e['params']['blur_sigma_px']:.2f}")
    for n in peers:
        print(f"{n}: {len(fp_list[n])} false positives:")
        for e, d in fp_list[n]:
            kind = "empty scene" if e["id"] is None else (
                f"wrong id (truth {e['id']})" if d["id"] != e["id"] else "misplaced")
            p = e["params"]
            print(f"  {e['file']} {e['camera']} {e['dict']}: id {d['id']} ({kind}); light {p['light']} "
                  f"glare {'yes' if p['glare'] else 'no'} clutter {p['clutter']} noise {p['noise_sigma']:.1f}")
    apriltag_table(truth, ours, args)


def apriltag_table(truth, ours, args):
    """AprilTag 3 (`pupil-apriltags`, one thread, quad_decimate 1 and 2) on the tag36h11 scenes,
    beside artuga's results of the same run: found by side band, false positives, median time."""
    try:
        import pupil_apriltags
    except ImportError:
        print("\nAprilTag 3 NOT RUN: pupil-apriltags is not installed in this venv.")
        return
    entries = [e for e in truth if e["dict"] == "apriltag_36h11"]
    results = {"artuga": {e["file"]: ours[e["file"]] for e in entries}}
    for dec in (1, 2):
        detector = pupil_apriltags.Detector(families="tag36h11", nthreads=1, quad_decimate=dec)
        found = {}
        for e in entries:
            gray = cv2.imread(os.path.join(args.scenes, e["file"]), cv2.IMREAD_GRAYSCALE)
            times = []
            for _ in range(args.repeat):
                start = time.perf_counter()
                tags = detector.detect(gray)
                times.append((time.perf_counter() - start) * 1e3)
            # pupil-apriltags lists the corners as (OpenCV's) top-right, top-left, bottom-left,
            # bottom-right (checked against the truth of these scenes): swapped in pairs.
            dets = [{"id": int(t.tag_id), "corners": [t.corners[k].tolist() for k in (1, 0, 3, 2)]}
                    for t in tags]
            found[e["file"]] = (dets, times)
        results[f"AprilTag 3 dec {dec}"] = found
    bands = [("< 25 px", 0, SMALL_SIDE_PX), ("25-40 px", SMALL_SIDE_PX, 40), (">= 40 px", 40, 1e9)]
    marker = [e for e in entries if e["id"] is not None]
    print(f"\nAprilTag 3 on the {len(marker)} tag36h11 marker scenes and "
          f"{len(entries) - len(marker)} empty ones (same run, repeat {args.repeat}):\n")
    head = " | ".join(f"found, side {b[0]}" for b in bands)
    print(f"| peer | found | {head} | false positives | median ms 1440x1080 | median ms 640x512 |")
    print("|---|---|" + "---|" * len(bands) + "---|---|---|")
    for name, res in results.items():
        hits = {e["file"] for e in marker if score(e, res[e["file"]][0])[0] is not None}
        fps = sum(len(score(e, res[e["file"]][0])[1]) for e in entries)
        cells = []
        for _, lo, hi in bands:
            band = [e for e in marker if lo <= e["side_px"] < hi]
            cells.append(f"{sum(e['file'] in hits for e in band)} / {len(band)}")
        t = {w: statistics.median(statistics.median(res[e["file"]][1]) for e in entries if e["width"] == w)
             for w in (1440, 640)}
        print(f"| {name} | {len(hits)} / {len(marker)} | {' | '.join(cells)} | {fps} | "
              f"{t[1440]:.2f} | {t[640]:.2f} |")


if __name__ == "__main__":
    main()

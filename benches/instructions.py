#!/usr/bin/env python3
"""Instructions the detector executes per image, counted by valgrind's callgrind: a cost
that the machine's load does not move, for comparing two builds on a shared, noisy machine.

Run from the repository root after `cargo build --release` (valgrind must be installed,
`apt-get install valgrind`):

    .venv/bin/python benches/instructions.py --bin A [--bin B ...] [--set low640|real]
        [--scenes /tmp/artuga-bench] [--realdata ../shared/realdata]

Each build runs `artuga detect <files> --dict D --json` under callgrind once per dictionary of
the set, and the instructions of `artuga::sensing::detect::detect_traced` (inclusive: the whole
detector, image decoding and JSON excluded) are summed and divided by the images. The first
image of each call also builds the dictionary's lookup once (the same in every build).

Sets:
- `low640` (default): the bench's 640 x 512 scenes with rendered noise sigma 1-3 DN, the
  bands where the time ratio to OpenCV is the largest (benches/README.md);
- `real`: every photo of ../shared/realdata that `benches/real_photos.py` reads.

It is not a time: a build that executes fewer instructions can still wait longer on memory. The
wall-clock comparisons stay `compare_opencv.py` and `real_photos.py`; this one says whether a
change cut work when their medians move by less than the machine's noise.
"""

import argparse
import collections
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

SYMBOL = "artuga::sensing::detect::detect_traced"


def low640(scenes):
    with open(os.path.join(scenes, "truth.json")) as f:
        truth = json.load(f)
    groups = collections.defaultdict(list)
    for e in truth:
        if e["width"] == 640 and 1.0 <= e["params"]["noise_sigma"] < 3.0:
            groups[(e["dict"], 1)].append(os.path.join(scenes, e["file"]))
    return groups


def real(realdata):
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import real_photos  # noqa: E402 (its set list, so that both scripts read the same photos)

    groups = collections.defaultdict(list)
    for _, path, dict_name, border, _ in real_photos.sets(realdata):
        groups[(dict_name, border)].append(path)
    return groups


def instructions(binary, files, dict_name, border):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "callgrind.out")
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", binary, "detect",
               *files, "--dict", dict_name, "--border", str(border), "--json"]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit(f"{binary} failed under callgrind: {run.stderr.strip()[-2000:]}")
        annotated = subprocess.run(["callgrind_annotate", "--inclusive=yes", out],
                                   capture_output=True, text=True, check=True).stdout
    for line in annotated.splitlines():
        # "  1,234,567 (12.34%)  file:artuga::sensing::detect::detect_traced [binary]"
        m = re.match(r"\s*([\d,]+)\s+\([^)]*\)\s+\S*?:?" + re.escape(SYMBOL) + r"(\s|$)", line)
        if m:
            return int(m.group(1).replace(",", ""))
    sys.exit(f"{SYMBOL} not found in {binary}'s profile (a stripped binary?)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", action="append", required=True, help="a build (repeat to compare)")
    ap.add_argument("--set", choices=["low640", "real"], default="low640")
    ap.add_argument("--scenes", default="/tmp/artuga-bench")
    ap.add_argument("--realdata", default="../shared/realdata")
    args = ap.parse_args()
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        sys.exit("valgrind is not installed: apt-get install valgrind")
    groups = low640(args.scenes) if args.set == "low640" else real(args.realdata)
    images = sum(len(v) for v in groups.values())
    if images == 0:
        sys.exit(f"no images in the {args.set} set")
    base = None
    for binary in args.bin:
        total = sum(instructions(binary, files, d, b) for (d, b), files in sorted(groups.items()))
        per = total / images / 1e6
        ratio = "" if base is None else f" ({per / base:.3f} of the first)"
        base = base or per
        print(f"{binary}: {per:.3f} M instructions per image in the detector, "
              f"{images} images of the {args.set} set{ratio}")


if __name__ == "__main__":
    main()

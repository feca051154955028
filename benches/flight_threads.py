#!/usr/bin/env python3
"""How fast a recorded flight is processed against how long it lasted, by detector threads.

Runs `artuga fuse FLIGHT` (the three detectors over the visual, thermal and LiDAR topics and
the fusion) with each `--threads` value, `--repeat` times each, the values alternating run by
run; prints the median wall and CPU time, the messages per second, the ratio to the flight's
real time (its duration / the wall time: > 1 is faster than it was recorded) and the speed-up
over the first thread count, with the load average before and after. The outputs of every
run must be byte-identical (the threads change nothing but the time). Standard library only.

    python3 benches/flight_threads.py --flight /tmp/f600.mcap [--seconds 600] [--threads 1,2]
        [--repeat 3] [--artuga target/release/artuga] [--command fuse|visual|thermal|lidar]

A missing FLIGHT is made first by `artuga experiment flight --seconds SECONDS` (10 m -> 1 m;
600 s is 4.5 GB and about 10 CPU minutes to render).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

TOPICS = {"visual": "/camera/image_raw", "thermal": "/thermal/image_raw",
          "lidar": "/ouster/points"}


def command(artuga: str, flight: Path, what: str, threads: int) -> list[str]:
    if what == "fuse":
        return [artuga, "fuse", str(flight), "--visual-topic", TOPICS["visual"],
                "--thermal-topic", TOPICS["thermal"], "--lidar-topic", TOPICS["lidar"],
                "--threads", str(threads)]
    if what == "lidar":
        return [artuga, "lidar", "detect", str(flight), "--topic", TOPICS["lidar"], "--csv",
                "--threads", str(threads)]
    return [artuga, "detect", str(flight), "--topic", TOPICS[what], "--dict", "4x4_50",
            "--length", "0.22", "--csv", "--threads", str(threads)]


def thread_cpu(pid: int, seen: dict[int, float]) -> None:
    """Records in `seen` the CPU seconds so far of each thread of `pid` (Linux /proc)."""
    tick = os.sysconf("SC_CLK_TCK")
    try:
        tasks = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return
    for tid in tasks:
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        # utime and stime: fields 14 and 15 of stat, 12 and 13 after the command name.
        seen[int(tid)] = (int(fields[11]) + int(fields[12])) / tick


def timed(cmd: list[str]) -> tuple[float, float, float, str]:
    """Wall seconds, CPU seconds (user + system of the child), the CPU seconds of its main
    thread (the reading thread; sampled every 0.1 s, so up to 0.1 s short) and the SHA-256 of
    stdout."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    threads: dict[int, float] = {}
    with subprocess.Popen(cmd, stdout=subprocess.PIPE) as child:
        digest = hashlib.sha256()
        os.set_blocking(child.stdout.fileno(), False)
        while True:
            chunk = child.stdout.read()
            if chunk:
                digest.update(chunk)
            if child.poll() is not None:
                rest = child.stdout.read()
                if rest:
                    digest.update(rest)
                break
            thread_cpu(child.pid, threads)
            time.sleep(0.1)
        if child.returncode != 0:
            raise subprocess.CalledProcessError(child.returncode, cmd)
        reader = threads.get(child.pid, 0.0)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, reader, digest.hexdigest()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--flight", type=Path, required=True)
    p.add_argument("--seconds", type=float, default=600.0)
    p.add_argument("--threads", default="1,2")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--command", default="fuse", choices=["fuse", "visual", "thermal", "lidar"])
    p.add_argument("--artuga", default=os.path.join(
        os.environ.get("CARGO_TARGET_DIR", "target"), "release", "artuga"))
    a = p.parse_args()
    if not a.flight.exists():
        subprocess.run([a.artuga, "experiment", "flight", "--seconds", str(a.seconds),
                        "--out", str(a.flight)], check=True)
    info = json.loads(subprocess.run([a.artuga, "log", "info", str(a.flight), "--json"],
                                     capture_output=True, check=True).stdout)
    wanted = set(TOPICS.values()) if a.command == "fuse" else {TOPICS[a.command]}
    messages = sum(t["count"] for t in info["topics"] if t["topic"] in wanted)
    duration = info["duration_s"]
    threads = [int(t) for t in a.threads.split(",")]
    load_before = os.getloadavg()
    runs: dict[int, list[tuple[float, float, float]]] = {t: [] for t in threads}
    digests = set()
    for _ in range(a.repeat):
        for t in threads:
            wall, cpu, reader, digest = timed(command(a.artuga, a.flight, a.command, t))
            runs[t].append((wall, cpu, reader))
            digests.add(digest)
            print(f"  threads {t}: {wall:.1f} s wall, {cpu:.1f} s CPU, reading thread "
                  f"{reader:.1f} s", file=sys.stderr)
    load_after = os.getloadavg()
    size_gb = a.flight.stat().st_size / 1e9
    print(f"flight: {a.flight} ({size_gb:.2f} GB), {duration:.1f} s, {messages} messages "
          f"on the {a.command} topics; `{a.command}`, {a.repeat} run(s) per thread count")
    print(f"machine: {os.cpu_count()} cores; load average before "
          f"{' '.join(f'{v:.2f}' for v in load_before)}, after "
          f"{' '.join(f'{v:.2f}' for v in load_after)}")
    print(f"outputs identical across thread counts and runs: {len(digests) == 1}")
    print()
    # On t idle cores the wall time is at least the reading thread's CPU time and the CPU
    # time over min(t, cores): the bound says what the threads allow whatever the load.
    print("| threads | wall s (runs) | wall s (median) | CPU s (median) | reading thread CPU s "
          "| messages/s | x real time | speed-up | idle-core bound s (speed-up) |")
    print("|---|---|---|---|---|---|---|---|---|")
    base = statistics.median(w for w, _, _ in runs[threads[0]])
    base_cpu = statistics.median(c for _, c, _ in runs[threads[0]])
    cores = os.cpu_count() or 1
    for t in threads:
        wall = statistics.median(w for w, _, _ in runs[t])
        cpu = statistics.median(c for _, c, _ in runs[t])
        reader = statistics.median(r for _, _, r in runs[t])
        bound = cpu if t == 1 else max(reader, cpu / min(t, cores))
        print(f"| {t} | {', '.join(f'{w:.1f}' for w, _, _ in runs[t])} | {wall:.1f} | "
              f"{cpu:.1f} | {reader:.1f} | {messages / wall:.0f} | {duration / wall:.1f} | "
              f"{base / wall:.2f} | {bound:.1f} ({base_cpu / bound:.2f}) |")
    return 0 if len(digests) == 1 else 1


if __name__ == "__main__":
    sys.exit(main())

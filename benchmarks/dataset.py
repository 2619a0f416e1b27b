"""A dataset replay on this machine's cores: eight recordings with ``--jobs 2`` against ``--jobs 1``, paired.

    python benchmarks/dataset.py [--recordings 8] [--messages 20000] [--rounds 1] [--robots 1000] [--hours 1]

Writes one recording (``--messages`` tension messages at 1 kHz, an orientation every tenth), copies it
``--recordings`` times into a folder, and runs ``snake-statics replay FOLDER --out-dir ... --jobs J`` as a
process (its local Dask cluster's start included), ``--rounds`` times in the order 1, 2, 2, 1 (drift of this
noisy machine falls on both sides alike). Prints each run's wall time, the ratio (target: at most 0.6), the
rate per core (tension messages a second: end to end with one process, and inside the workers from the
summary's seconds), and how many machines of two cores like this one replay a fleet's day of data at that
rate, with the arithmetic. The CPU seconds of each run (the command and its workers) against its wall time
say how many cores it had on average, and the load average before it what else the machine was running.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from snake_statics_core.io import messages as M
from snake_statics_core.io.bag import jazzy_typestore, write_messages

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "msg_examples" / "config" / "experiment_12link.yaml"


def make_recording(path: Path, n: int) -> None:
    """``n`` tension messages at 1 kHz (a slow sweep) with the base turning, an orientation every tenth."""
    types = M.rosbags_types(jazzy_typestore())
    t0 = 1_700_000_000 * 10**9
    items = []
    for i in range(n):
        t = t0 + i * 1_000_000
        if i % 10 == 0:
            a = np.pi * i / n
            items.append(("base_orientation", t - 1,
                          M.orientation(types, t - 1, np.array([np.sin(a / 2), 0, 0, np.cos(a / 2)]))))
        s = i / n
        items.append(("cable_tensions", t,
                      M.tensions(types, t, np.array([0.98 + 2 * s, 0.98, 0.98 + s, 1.96 + 2 * (1 - s)]))))
    write_messages(path, items)


def _cpu_of_children() -> float:
    """CPU seconds of the processes this one waited for, and of theirs (a local cluster's workers)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(folder: Path, out: Path, jobs: int) -> tuple[float, float, list[dict[str, str]]]:
    """One dataset replay as a process: its wall time [s], the CPU seconds of it and its workers, and its summary's
    rows."""
    summary = out.with_suffix(".csv")
    cpu = _cpu_of_children()
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "snake_statics_core", "replay", str(folder), "--config", str(CONFIG),
                           "--out-dir", str(out), "--jobs", str(jobs), "--summary", str(summary)],
                          capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t
    cpu = _cpu_of_children() - cpu
    if proc.returncode != 0:
        raise SystemExit(f"the replay failed ({proc.returncode}): {proc.stderr}")
    with open(summary, newline="") as fh:
        rows = list(csv.DictReader(fh))
    shutil.rmtree(out)
    summary.unlink()
    return wall, cpu, rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", type=int, default=8)
    ap.add_argument("--messages", type=int, default=20_000, help="tension messages in each recording")
    ap.add_argument("--rounds", type=int, default=1, help="pairs of runs in each order (1, 2, then 2, 1)")
    ap.add_argument("--robots", type=int, default=1000, help="the fleet")
    ap.add_argument("--hours", type=float, default=1.0, help="hours of 1 kHz tensions each robot records a day")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "data"
        folder.mkdir()
        make_recording(folder / "rec_0", args.messages)
        for i in range(1, args.recordings):
            shutil.copytree(folder / "rec_0", folder / f"rec_{i}")
        walls: dict[int, list[float]] = {1: [], 2: []}
        inside: dict[int, list[float]] = {1: [], 2: []}
        tensions = 0
        for k in range(args.rounds):
            for jobs in (1, 2, 2, 1):
                load = os.getloadavg()[0]          # others' work on the cores shows here (a shared machine)
                wall, cpu, rows = run(folder, Path(tmp) / f"out_{k}_{jobs}_{len(walls[jobs])}", jobs)
                walls[jobs].append(wall)
                inside[jobs].append(sum(float(r["seconds"]) for r in rows))
                tensions = sum(int(r["tensions"]) for r in rows)
                print(f"  --jobs {jobs}: {wall:.1f} s ({args.recordings} recordings, {tensions} tension messages; "
                      f"{inside[jobs][-1]:.1f} s inside the workers; CPU {cpu:.1f} s = {cpu / wall:.2f} cores on "
                      f"average; load average {load:.1f} before)", flush=True)
    one, two = statistics.median(walls[1]), statistics.median(walls[2])
    ratio = [b / a for a, b in zip(walls[1], walls[2])]
    print(f"{args.recordings} recordings, paired in one run: --jobs 1 {one:.1f} s, --jobs 2 {two:.1f} s (medians): "
          f"--jobs 2 / --jobs 1 = {two / one:.2f} (pairs: {', '.join(f'{r:.2f}' for r in ratio)}; target <= 0.6)")
    per_core = tensions / two / 2            # both cores busy, the cluster's start included: a fleet's machine
    worker = tensions / statistics.median(inside[1])
    print(f"rate per core: {per_core:,.0f} tension messages/s with --jobs 2 on two cores, end to end "
          f"({tensions / one:,.0f}/s with --jobs 1; inside one worker {worker:,.0f}/s)")
    day = args.robots * args.hours * 3600 * 1000                 # tension messages a day, 1 kHz
    cores = day / (86400 * per_core)                             # cores busy all day at the rate per core
    print(f"fleet: {args.robots} robots x {args.hours:g} h/day x 3,600 s/h x 1,000 messages/s = {day:.3g} tension "
          f"messages a day; / (86,400 s/day x {per_core:,.0f} messages/s a core) = {cores:.1f} cores busy all "
          f"day -> {math.ceil(cores / 2)} machines of two cores like this one ({math.ceil(cores / 2 * 3)} to "
          f"finish in 8 h)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

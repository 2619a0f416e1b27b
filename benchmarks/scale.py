"""Large inputs: rows/s and peak memory of ``solve --input`` and ``replay``, end to end as processes.

    python benchmarks/scale.py [--rows 100000] [--messages 20000,300000] [--no-play]

Writes two CSVs (random rows: tensions 0.5-6 N and random base orientations;
hard rows: tensions 0.5-5 N, ground-mounted, where the chain bends most) for
the 12-link robot, and recordings of tension messages at 1 kHz with an
orientation every 100 ms, then runs ``snake-statics solve --input`` on the
CSVs and ``replay``, ``replay --csv`` and ``play`` on each recording, each as
its own process with one BLAS thread, and prints the wall time, the rate and
the peak resident memory of that process: memory must not grow with the
recording.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from snake_statics_core.io import messages as M  # noqa: E402
from snake_statics_core.io.bag import jazzy_typestore, write_messages  # noqa: E402

CONFIG = ROOT / "msg_examples" / "config" / "experiment_12link.yaml"


def timed(cmd: list[str]) -> tuple[float, int, subprocess.CompletedProcess]:
    """Wall time [s] and peak RSS [KiB] of one child process."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    code = ("import resource, subprocess, sys, time; t = time.perf_counter(); "
            "r = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
            "print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, r.returncode); "
            "sys.stderr.write(r.stderr[-2000:])")
    res = subprocess.run([sys.executable, "-c", code, *cmd], capture_output=True, text=True, env=env, check=False)
    wall, rss, rc = res.stdout.split()
    return float(wall), int(rss), res


def _recording(path: Path, n: int) -> None:
    """n tension messages at 1 kHz (a slow sweep) with an orientation every 100 ms."""
    ts = jazzy_typestore()
    types = M.rosbags_types(ts)
    t0 = 1_700_000_000 * 10**9
    s = np.linspace(0.0, 1.0, n)
    tensions = np.column_stack([0.98 + 2 * s, np.full_like(s, 0.98), 0.98 + s, 1.96 + 2 * (1 - s)])
    items = [("cable_tensions", t0 + i * 10**6, M.tensions(types, t0 + i * 10**6, tensions[i])) for i in range(n)]
    items += [("base_orientation", t0 + i * 10**8 - 1, M.orientation(types, t0 + i * 10**8 - 1,
                                                                      np.array([0.0, 0.0, 0.0, 1.0])))
              for i in range(n // 100 + 1)]
    write_messages(path, items)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=100_000)
    ap.add_argument("--messages", default="20000,300000",
                    help="tension messages of each recording, comma-separated (memory must not grow with them)")
    ap.add_argument("--no-play", action="store_true", help="leave out play (it needs rclpy and DDS)")
    args = ap.parse_args(argv)
    exe = str(Path(sys.executable).parent / "snake-statics")
    rng = np.random.default_rng(1)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cases = {"random (tensions 0.5-6 N, random base orientations)": (rng.uniform(0.5, 6.0, (args.rows, 4)),
                                                                          rng.normal(size=(args.rows, 4))),
                 "hard (tensions 0.5-5 N, ground-mounted)": (rng.uniform(0.5, 5.0, (args.rows, 4)),
                                                            np.tile([0.0, 0.0, 0.0, 1.0], (args.rows, 1)))}
        for name, (T, q) in cases.items():
            q = q / np.linalg.norm(q, axis=1, keepdims=True)
            data = tmp / "rows.csv"
            np.savetxt(data, np.hstack([T, q]), delimiter=",", fmt="%.9g", comments="",
                       header="tension_1,tension_2,tension_3,tension_4,qx,qy,qz,qw")
            wall, rss, res = timed([exe, "solve", "--config", str(CONFIG), "--input", str(data), "--output",
                                    str(tmp / "out.csv"), "--force"])
            print(f"solve --input, {name}: {args.rows} rows in {wall:.2f} s = {args.rows / wall:.0f} rows/s end to "
                  f"end, peak RSS {rss / 1024:.0f} MiB (exit {res.stdout.split()[2]})")
        for n in (int(v) for v in args.messages.split(",")):
            rec = tmp / f"rec{n}"
            _recording(rec, n)
            runs = {"replay": [exe, "replay", str(rec), "--config", str(CONFIG), "--out", str(tmp / f"out{n}")],
                    "replay --csv": [exe, "replay", str(rec), "--config", str(CONFIG), "--out", str(tmp / f"outc{n}"),
                                     "--csv", str(tmp / f"out{n}.csv")]}
            if not args.no_play:
                runs["play (no subscriber, --rate 1e9)"] = [exe, "play", str(rec), "--rate", "1e9", "--wait", "0"]
            for what, cmd in runs.items():
                wall, rss, res = timed(cmd)
                print(f"{what}: {n} tension messages in {wall:.2f} s = {n / wall:.0f} messages/s end to end, peak RSS "
                      f"{rss / 1024:.0f} MiB (exit {res.stdout.split()[2]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())

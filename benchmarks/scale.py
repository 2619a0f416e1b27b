"""Large inputs: rows/s and peak memory of ``solve --input`` and ``replay``, end to end as processes.

    python benchmarks/scale.py [--rows 100000] [--messages 150000]

Writes a CSV of random rows (tensions 0.5-6 N, random base orientations,
12-link robot) and a recording of random tension messages at 1 kHz with an
orientation every 100 ms, then runs ``snake-statics solve --input`` and
``snake-statics replay`` on them, each as its own process with one BLAS
thread, and prints the wall time, the rate and the peak resident memory of
that process.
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=100_000)
    ap.add_argument("--messages", type=int, default=150_000)
    args = ap.parse_args(argv)
    exe = str(Path(sys.executable).parent / "snake-statics")
    rng = np.random.default_rng(1)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        T = rng.uniform(0.5, 6.0, (args.rows, 4))
        q = rng.normal(size=(args.rows, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        data = tmp / "rows.csv"
        np.savetxt(data, np.hstack([T, q]), delimiter=",", fmt="%.9g", comments="",
                   header="tension_1,tension_2,tension_3,tension_4,qx,qy,qz,qw")
        wall, rss, res = timed([exe, "solve", "--config", str(CONFIG), "--input", str(data), "--output",
                                str(tmp / "out.csv")])
        print(f"solve --input: {args.rows} random rows in {wall:.2f} s = {args.rows / wall:.0f} rows/s end to end, "
              f"peak RSS {rss / 1024:.0f} MiB (exit {res.stdout.split()[2]})")
        ts = jazzy_typestore()
        types = M.rosbags_types(ts)
        t0 = 1_700_000_000 * 10**9
        s = np.linspace(0.0, 1.0, args.messages)
        tensions = np.column_stack([0.98 + 2 * s, np.full_like(s, 0.98), 0.98 + s, 1.96 + 2 * (1 - s)])
        items = [("cable_tensions", t0 + i * 10**6, M.tensions(types, t0 + i * 10**6, tensions[i]))
                 for i in range(args.messages)]
        items += [("base_orientation", t0 + i * 10**8 - 1, M.orientation(types, t0 + i * 10**8 - 1,
                                                                          np.array([0.0, 0.0, 0.0, 1.0])))
                  for i in range(args.messages // 100 + 1)]
        write_messages(tmp / "rec", items)
        del items
        wall, rss, res = timed([exe, "replay", str(tmp / "rec"), "--config", str(CONFIG), "--out",
                                str(tmp / "replayed")])
        print(f"replay: {args.messages} tension messages in {wall:.2f} s = {args.messages / wall:.0f} messages/s "
              f"end to end, peak RSS {rss / 1024:.0f} MiB (exit {res.stdout.split()[2]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())

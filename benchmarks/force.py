"""Speed of the tip-load tools: estimate-force end to end, and the compliance per solve.

    python benchmarks/force.py [--rows 1000]
    python benchmarks/force.py --memory 20000,200000


Writes a measured-data CSV of the 12-link robot under hidden tip forces (up
to 0.1 N; tip noise 0.3 mm, angles 0.3 deg; random tensions 0.5-3 N and
base orientations) and times ``snake-statics estimate-force`` on it as a
separate process, with the tip and the angles, the angles only, and the tip
only; then the time of one tip compliance against one warm Newton solve.

``--memory`` instead runs ``estimate-force`` (tip and angles) on files of
the given numbers of rows (one generated block of the smallest, repeated)
and prints each process's wall time and peak resident memory: the memory
must not grow with the file (the target: 200,000 rows within 25 MiB of the
20,000-row peak).
"""

from __future__ import annotations

import argparse
import csv
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from snake_statics_core import make_load, solve  # noqa: E402
from snake_statics_core.analysis.compliance import tip_compliance  # noqa: E402
from snake_statics_core.io import load_robot_params  # noqa: E402
from benchmarks.scale import timed  # noqa: E402
from tests.test_force_cli import measured_csv  # noqa: E402

CONFIG = ROOT / "msg_examples" / "config" / "experiment_12link.yaml"


def write_data(path: Path, params, n: int, seed: int, tip: bool, angles: bool) -> np.ndarray:
    """The tests' generated data (tests/test_force_cli.py), rows without an equilibrium left out."""
    return measured_csv(path, params, n, seed, tip=tip, angles=angles, converged_only=True)


def memory(sizes: list[int]) -> None:
    """Peak memory of estimate-force (tip and angles) against the file's rows: one block, repeated."""
    params = load_robot_params(CONFIG)
    exe = Path(sys.executable).parent / "snake-statics"
    with tempfile.TemporaryDirectory() as tmp:
        block = Path(tmp) / "block.csv"
        write_data(block, params, min(sizes), 1, True, True)
        head, *rows = block.read_text().splitlines(keepends=True)
        peaks = {}
        for n in sizes:
            data = Path(tmp) / f"rows_{n}.csv"
            with data.open("w") as fh:
                fh.write(head)
                for i in range(n // len(rows)):
                    fh.writelines(rows)
                fh.writelines(rows[:n % len(rows)])
            cmd = [str(exe), "estimate-force", str(data), "--config", str(CONFIG), "--output",
                   str(Path(tmp) / "forces.csv"), "--force", "--tip-sigma", "0.0003", "--theta-sigma",
                   str(math.radians(0.3))]
            wall, rss, res = timed(cmd)
            peaks[n] = rss / 1024
            print(f"estimate-force, tip and angles, {n} rows: {wall:.1f} s ({n / wall:.0f} rows/s), peak "
                  f"{peaks[n]:.1f} MiB, exit {res.returncode}")
        low = min(sizes)
        for n in sizes:
            if n != low:
                print(f"{n} rows against {low}: {peaks[n] - peaks[low]:+.1f} MiB")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1000)
    ap.add_argument("--memory", default=None, metavar="ROWS,ROWS",
                    help="only the peak memory of estimate-force against the file's rows")
    args = ap.parse_args(argv)
    if args.memory:
        memory([int(v) for v in args.memory.split(",")])
        return 0
    params = load_robot_params(CONFIG)
    exe = Path(sys.executable).parent / "snake-statics"
    with tempfile.TemporaryDirectory() as tmp:
        for label, tip, angles in (("tip and angles", True, True), ("angles only", False, True),
                                   ("tip only", True, False)):
            data = Path(tmp) / f"{label.replace(' ', '_')}.csv"
            F = write_data(data, params, args.rows, 1, tip, angles)
            out = Path(tmp) / "forces.csv"
            cmd = [str(exe), "estimate-force", str(data), "--config", str(CONFIG), "--output", str(out), "--force",
                   "--tip-sigma", "0.0003", "--theta-sigma", str(math.radians(0.3))]
            t0 = time.perf_counter()
            res = subprocess.run(cmd, capture_output=True, text=True, check=False)
            wall = time.perf_counter() - t0
            rows = list(csv.DictReader(out.open())) if out.exists() else []
            done = [i for i, r in enumerate(rows) if r["est_force_converged"] == "true"]
            err = np.array([[float(rows[i][f"est_force_{a}"]) for a in "xyz"] for i in done]) - F[done]
            cov = np.array([[[float(rows[i]["cov_force_" + "".join(sorted(a + b, key="xyz".index))]) for b in "xyz"]
                             for a in "xyz"] for i in done])
            d2 = np.einsum("ni,nij,nj->n", err, np.linalg.inv(cov), err)
            print(f"estimate-force, {label}: {len(F)} rows in {wall:.2f} s ({len(F) / wall:.0f} rows/s), exit "
                  f"{res.returncode}; converged {len(done)}; Mahalanobis^2 median {np.median(d2):.2f} "
                  f"(chi^2_3: 2.37), below 7.815: {100 * np.mean(d2 < 7.815):.1f} % (chi^2_3: 95 %)")
    load = make_load(params, [1.0, 2.0, 0.5, 3.0], [0.3, 0.1, 0.0, 0.95])
    res = solve(params, load)
    reps = 300
    t0 = time.perf_counter()
    for _ in range(reps):
        solve(params, load, theta0=res.theta + 1e-3)
    t_solve = (time.perf_counter() - t0) / reps
    t0 = time.perf_counter()
    for _ in range(reps):
        tip_compliance(params, load, res.theta)
    t_c = (time.perf_counter() - t0) / reps
    print(f"one tip compliance: {1e6 * t_c:.0f} us; one warm Newton solve (1e-3 rad off): {1e6 * t_solve:.0f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())

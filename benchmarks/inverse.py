"""Inverse statics timed beside the forward solve, on the 12-link robot, in one run.

    python benchmarks/inverse.py [--rows 1000] [--json OUT.json]

Prints, one thread (BLAS pinned to one core):
- the forward solve's figures: one solve (cold, from the shape without gravity, as every command solves) and
  the batched solve, per sample;
- one target warm from the previous one: median and p95 over a smooth 1,000-row trajectory of targets reached
  by construction (the forward tips of a slow tension sweep), and a cold single target (workspace sample
  included);
- the ``inverse --input`` path on that trajectory as a CSV: in-process (the command's own function, reading and
  writing the files; rows per second) and end to end (``python -m snake_statics_core inverse``, interpreter
  start-up included);
- the same trajectory with ``--max-compliance`` (a bound that binds on part of it).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")          # one core, before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from snake_statics_core.analysis.inverse import (InverseOptions, inverse_problem, solve_inverse,  # noqa: E402
                                                 solve_inverse_sequence)
from snake_statics_core.cli.parser import build_parser, run  # noqa: E402
from snake_statics_core.model import paper_data  # noqa: E402
from snake_statics_core.solvers import solve_batch  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "msg_examples" / "config" / "experiment_12link.yaml"


def trajectory(params, gravity, rows: int) -> np.ndarray:
    """Targets reached by construction: the forward tips of a slow sweep through tensions in 0.5-3 N."""
    s = np.linspace(0.0, 1.0, rows)[:, None]
    T = np.hstack([1 + 2 * s, 0.5 + 1.5 * np.sin(3 * s) ** 2, 3 - 2 * s, 1 + s])
    res = solve_batch(params, T, np.tile(gravity, (rows, 1)))
    assert res.converged.all()
    return res.tips


def per_call(fn, n: int) -> np.ndarray:
    out = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        fn(i)
        out[i] = time.perf_counter() - t0
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1000)
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    params = paper_data.experiment_robot()
    prob = inverse_problem(params)
    g = prob.gravity
    targets = trajectory(params, g, args.rows)
    fig: dict[str, float] = {}

    # the forward solve, for scale
    rng = np.random.default_rng(0)
    T = rng.uniform(0.5, 3.0, (args.rows, 4))
    G = np.tile(g, (args.rows, 1))
    solve_batch(params, T[:1], G[:1])
    one = per_call(lambda i: solve_batch(params, T[i:i + 1], G[i:i + 1]), args.rows)
    t0 = time.perf_counter()
    solve_batch(params, T, G)
    fig["forward_one_median_us"] = float(np.median(one) * 1e6)
    fig["forward_batch_per_row_us"] = (time.perf_counter() - t0) / args.rows * 1e6

    # one target warm from the previous one
    seq = solve_inverse_sequence(params, prob.options, targets, G).results
    warm = per_call(lambda i: solve_inverse(prob, targets[i + 1], start=seq[i]), args.rows - 1)
    fig["warm_target_median_ms"] = float(np.median(warm) * 1e3)
    fig["warm_target_p95_ms"] = float(np.percentile(warm, 95) * 1e3)
    cold = per_call(lambda i: solve_inverse(prob, targets[i * (args.rows // 20)]), 20)
    fig["cold_target_median_ms"] = float(np.median(cold) * 1e3)
    t0 = time.perf_counter()
    solve_inverse_sequence(params, prob.options, targets, G)
    fig["sequence_rows_per_s"] = args.rows / (time.perf_counter() - t0)
    assert all(r.reachable for r in seq)

    # the command's path on a CSV: in-process and end to end
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / "targets.csv", Path(tmp) / "tensions.csv"
        src.write_text("tip_x,tip_y,tip_z\n" + "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in targets.tolist()))
        cli = ["inverse", "--config", str(CONFIG), "--input", str(src), "--output", str(out), "--force"]
        import contextlib
        import io
        with contextlib.redirect_stdout(io.StringIO()):
            t0 = time.perf_counter()
            assert run(build_parser().parse_args(cli)) == 0
            fig["command_in_process_rows_per_s"] = args.rows / (time.perf_counter() - t0)
            t0 = time.perf_counter()
            assert run(build_parser().parse_args(cli + ["--max-compliance", "0.6"])) == 0
            fig["command_bound_in_process_rows_per_s"] = args.rows / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "snake_statics_core", *cli], check=True, capture_output=True)
        fig["command_end_to_end_s"] = time.perf_counter() - t0

    print(f"12-link robot, ground-mounted, {args.rows} rows; one thread")
    print(f"  forward solve: one {fig['forward_one_median_us']:.1f} us (median), batched "
          f"{fig['forward_batch_per_row_us']:.1f} us a row")
    print(f"  inverse, one target warm from the previous: median {fig['warm_target_median_ms']:.3f} ms, "
          f"p95 {fig['warm_target_p95_ms']:.3f} ms; a cold target {fig['cold_target_median_ms']:.1f} ms "
          f"(workspace sample included)")
    print(f"  inverse trajectory (solve_inverse_sequence): {fig['sequence_rows_per_s']:.0f} rows/s")
    print(f"  inverse --input (the command in-process, files read and written): "
          f"{fig['command_in_process_rows_per_s']:.0f} rows/s; with --max-compliance 0.6: "
          f"{fig['command_bound_in_process_rows_per_s']:.0f} rows/s; end to end (interpreter start included) "
          f"{fig['command_end_to_end_s']:.2f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The joint-friction step on a long random history, against an independent minimiser.

    python benchmarks/joint_friction.py [--rows 20000] [--seed 0] [--tau-c 2e-3] [--oracle-every 20]
                                        [--sweep-rows 2000] [--json OUT.json]

The 12-link experimental robot with Coulomb friction tau_c in every joint;
the rows are random tension sets (uniform 0.1-2 N) and base orientations
(uniform), one history: each row is reached from the state before it
(solvers/joint_friction.py), so every row is a jump. Per row: the step, its
status, and the frictionless cold solve (whether a stable frictionless
equilibrium exists). Printed: the rows by status; the rows with a stable
frictionless equilibrium that reached no state (the code before left 83 of
20,000 so with 'the active set did not settle'); every k-th row and every row
without a state compared with the tests' independent minimiser (L-BFGS-B of
V + tau_c sum |theta - theta_prev| from theta_prev, the moving joints'
balance finished by scipy's root), the largest disagreement; the step's CPU
time (median, p95) and iterations, and its CPU time on a slow sweep (the
solvers benchmark's: straight lines between random tension sets and
orientations, 50 samples each). One thread.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")          # one core, before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from snake_statics_core import Load, solve  # noqa: E402
from snake_statics_core.model import paper_data  # noqa: E402
from snake_statics_core.solvers.joint_friction import history_step  # noqa: E402
from snake_statics_core.solvers.result import SolveStatus  # noqa: E402
from snake_statics_core.model.loads import gravity_in_base  # noqa: E402
from tests.test_joint_friction import friction_oracle, random_rows  # noqa: E402
from solvers import sweep  # noqa: E402  (benchmarks/solvers.py)

HALF_PI = np.pi / 2


def _sweep_times(params, n, seed, tau_c):
    """CPU time [s] of each step of a slow sweep (one history)."""
    T, q = sweep(n, np.random.default_rng(seed), True)
    g = gravity_in_base(q, params.gravity)
    prev, times = None, []
    for i in range(n):
        t = time.process_time()
        res = history_step(params, Load(T[i], g[i]), prev, tau_c)
        if prev is not None:
            times.append(time.process_time() - t)
        prev = res.theta if res.converged else None
    return np.array(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tau-c", type=float, default=2e-3, help="[N m] joint friction")
    ap.add_argument("--oracle-every", type=int, default=20, help="compare every k-th row with the minimiser")
    ap.add_argument("--sweep-rows", type=int, default=2000, help="samples of the slow sweep timed")
    ap.add_argument("--json", help="write the figures as JSON")
    args = ap.parse_args(argv)
    params = paper_data.experiment_robot()
    T, g = random_rows(params, args.rows, args.seed)
    status, unreached, times, iterations = Counter(), [], [], []
    compared, worst, unpolished, limit_agrees, limit_rows = 0, 0.0, 0, 0, 0
    prev = None
    for i in tqdm(range(args.rows), desc="rows", unit="row", disable=not sys.stderr.isatty()):
        load = Load(T[i], g[i])
        t = time.process_time()
        res = history_step(params, load, prev, args.tau_c)
        dt = time.process_time() - t
        if prev is not None:
            times.append(dt)
            iterations.append(res.iterations)
            status[res.status.value] += 1
            cold = solve(params, load)
            if not res.converged and cold.converged and not cold.unstable:
                unreached.append((i, res.status.value, res.message))
            if not res.converged or i % args.oracle_every == 0:
                expected, polished = friction_oracle(params, load, prev, args.tau_c)
                if res.converged:
                    compared += 1
                    unpolished += not polished
                    if polished:
                        worst = max(worst, float(np.abs(expected - res.theta).max()))
                else:
                    limit_rows += 1
                    limit_agrees += bool(np.any(np.abs(expected) >= HALF_PI - 1e-9))
        prev = res.theta if res.converged else None
    steps = np.array(times)
    swept = _sweep_times(params, args.sweep_rows, args.seed, args.tau_c)
    print(f"{args.rows} random rows (tensions 0.1-2 N, any orientation) as one history, 12-link robot, "
          f"tau_c = {args.tau_c:g} N m, seed {args.seed}")
    print("  steps by status: " + ", ".join(f"{k} {v}" for k, v in sorted(status.items())))
    print(f"  rows with a stable frictionless equilibrium and no state: {len(unreached)}")
    for row in unreached[:10]:
        print(f"    row {row[0]}: {row[1]}: {row[2]}")
    print(f"  without a state: {limit_rows}, the minimiser on the joints' limit too in {limit_agrees}")
    print(f"  compared with the minimiser: {compared} rows, largest difference {worst:.1e} rad"
          + (f" ({unpolished} left unpolished by it)" if unpolished else ""))
    print(f"  step (CPU time): median {np.median(steps) * 1e3:.2f} ms, p95 {np.percentile(steps, 95) * 1e3:.2f} ms; "
          f"iterations mean {np.mean(iterations):.1f}, max {np.max(iterations)}")
    print(f"  step on a slow sweep of {args.sweep_rows} samples: median {np.median(swept) * 1e3:.2f} ms, "
          f"p95 {np.percentile(swept, 95) * 1e3:.2f} ms")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "rows": args.rows, "seed": args.seed, "tau_c": args.tau_c, "status": dict(status),
            "unreached_with_stable_equilibrium": len(unreached), "without_state": limit_rows,
            "without_state_minimiser_on_limit": limit_agrees, "compared": compared, "max_abs_diff_rad": worst,
            "step_median_s": float(np.median(steps)), "step_p95_s": float(np.percentile(steps, 95)),
            "sweep_step_median_s": float(np.median(swept)), "sweep_step_p95_s": float(np.percentile(swept, 95)),
            "mean_iterations": float(np.mean(iterations))}, indent=2))
    return 0 if not unreached and limit_agrees == limit_rows else 1


if __name__ == "__main__":
    raise SystemExit(main())

"""Equilibrium solvers timed against each other on the same samples, in one run.

    python benchmarks/solvers.py [--samples 400] [--json OUT.json]

For the 6-link steel robot of Table 2 (ground-mounted) and the 12-link
experimental robot (any base orientation), the samples are a slow sweep
through random tension sets (0.5-9 N) and, for the 12-link robot, random
base orientations. Timed per solve: the paper's Gauss-Seidel solver
(omega = 1 and 0.1), Newton cold (from the shape without gravity), Newton
warm (from the previous sample of the sweep), the batched Newton solver
(all samples in one call, repeated; median and p95 over the runs, solves
per second from the median run), and the generic baseline a user would write:
scipy.optimize.root on the same residuals with a numerical Jacobian. One
thread (BLAS pinned to one core); median and p95 per solve, solves per
second, ratio to the paper's solver with omega = 1, and the largest
disagreement with Newton cold. Then robots of one, two and three segments of
the experimental robot's 12 links (four cables ending on each segment): the
warm single solve and the batched (cold) solve per sample, each as a ratio
to the 12-link robot's in the same run, the three robots taking turns in
every round.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")          # one core, before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import root  # noqa: E402

from snake_statics_core import Load, gravity_in_base, joint_torques  # noqa: E402
from snake_statics_core.model import paper_data  # noqa: E402
from snake_statics_core.model.params import RobotParams  # noqa: E402
from snake_statics_core.model.equations import no_gravity_angles  # noqa: E402
from snake_statics_core.solvers import SolverOptions, solve_batch, solve_gauss_seidel, solve_newton  # noqa: E402


def sweep(n: int, rng: np.random.Generator, random_orientation: bool, segment: int = 50, n_cables: int = 4):
    """n samples along straight lines between random waypoints (tensions and base orientations)."""
    k = n // segment + 2
    way_t = rng.uniform(0.5, 9.0, (k, n_cables))
    way_q = rng.normal(size=(k, 4)) if random_orientation else np.tile([0.0, 0.0, 0.0, 1.0], (k, 1))
    way_q /= np.linalg.norm(way_q, axis=1, keepdims=True)
    for j in range(1, k):                     # the short way between waypoints
        if way_q[j] @ way_q[j - 1] < 0:
            way_q[j] *= -1
    s = np.arange(n) / segment
    i, f = s.astype(int), (s % 1.0)[:, None]
    T = way_t[i] * (1 - f) + way_t[i + 1] * f
    q = way_q[i] * (1 - f) + way_q[i + 1] * f
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return T, q


def _time_each(fn, n):
    times, results = [], []
    for i in range(n):
        t = time.perf_counter()
        results.append(fn(i))
        times.append(time.perf_counter() - t)
    return np.array(times), results


def bench_robot(name, params, n, rng, random_orientation, slow_every, repeats):
    T, q = sweep(n, rng, random_orientation)
    g = gravity_in_base(q, params.gravity)
    loads = [Load(T[i], g[i]) for i in range(n)]
    rows = {}
    # warm-up (imports, caches)
    solve_newton(params, loads[0])
    solve_batch(params, T[:8], g[:8])

    t_cold, cold = _time_each(lambda i: solve_newton(params, loads[i]), n)
    reference = np.array([r.theta for r in cold])
    ok = np.array([r.converged for r in cold])

    def record(label, times, thetas, converged, idx, typical=np.mean):
        diff = np.max(np.abs(thetas[converged] - reference[idx][converged])) if np.any(converged) else np.nan
        rows[label] = {"samples": int(len(idx)), "median_s": float(np.median(times)),
                       "p95_s": float(np.percentile(times, 95)), "solves_per_s": float(1.0 / typical(times)),
                       "converged": int(np.count_nonzero(converged)), "max_abs_diff_rad": float(diff)}

    slow = np.arange(0, n, slow_every)
    for omega in (1.0, 0.1):
        t, res = _time_each(lambda j: solve_gauss_seidel(params, loads[slow[j]], SolverOptions(solver="gauss_seidel", omega=omega)), len(slow))
        record(f"paper Gauss-Seidel, omega={omega:g}", t, np.array([r.theta for r in res]),
               np.array([r.converged for r in res]), slow)
    record("Newton, cold (no-gravity start)", t_cold, reference, ok, np.arange(n))

    prev = [cold[0].theta]

    def warm(i):
        r = solve_newton(params, loads[i], theta0=prev[0]) if i else cold[0]
        prev[0] = r.theta
        return r

    t_warm, res = _time_each(warm, n)
    record("Newton, warm (previous sample)", t_warm[1:], np.array([r.theta for r in res])[1:],
           np.array([r.converged for r in res])[1:], np.arange(1, n))

    per = []                                  # the whole batch in one call, repeated
    for _ in range(repeats):
        t = time.perf_counter()
        batch = solve_batch(params, T, g)
        per.append((time.perf_counter() - t) / n)
    record(f"Newton, batched (one call, {repeats} runs)", np.array(per), batch.theta, batch.converged, np.arange(n),
           typical=np.median)

    def baseline(j):
        i = slow[j]
        return root(lambda th: joint_torques(params, loads[i], th), no_gravity_angles(params, T[i]),
                    method="hybr", tol=1e-12)

    t, res = _time_each(baseline, len(slow))
    record("scipy.optimize.root, numerical Jacobian", t, np.array([r.x for r in res]),
           np.array([r.success for r in res]), slow)
    base = rows["paper Gauss-Seidel, omega=1"]["median_s"]
    for r in rows.values():
        r["speedup_vs_paper_omega1"] = base / r["median_s"]
    # how far the default stopping rule leaves the angles from the root (a tolerance 1e4 times tighter)
    tight = solve_batch(params, T, g, SolverOptions(tolerance=1e-14))
    both = batch.converged & tight.converged
    root_error = float(np.max(np.abs(batch.theta[both] - tight.theta[both]))) if both.any() else float("nan")
    return {"robot": name, "n_samples": n, "rows": rows, "root_error_rad": root_error,
            "mean_iterations": float(np.mean(batch.iterations))}


def segmented_robot(segments: int) -> RobotParams:
    """``segments`` segments of the experimental robot's 12 links, four cables ending on each segment's last
    link (each segment's turned by 90 deg / segments from the one before)."""
    p = paper_data.experiment_robot()
    angles = [s * math.pi / (2 * segments) + j * math.pi / 2 for s in range(segments) for j in range(4)]
    return RobotParams(n_links=12 * segments, link_length=p.link_length, contact_radius=p.contact_radius,
                       cable_radius=p.cable_radius, orientation_angle=p.orientation_angle, link_mass=p.link_mass,
                       base_offset=p.base_offset, tip_offset=p.tip_offset, segment_links=(12,) * segments,
                       cable_angles=tuple(angles), cable_segment=tuple(s + 1 for s in range(segments) for _ in range(4)))


def bench_segments(n: int, rng: np.random.Generator, repeats: int) -> list[dict]:
    """Warm single Newton solves and batched solves of 1, 2 and 3 segments of 12 links, any orientation; the
    robots take turns in every round (the machine's load then falls on all alike), medians over the rounds."""
    robots = []
    for segments in (1, 2, 3):
        params = segmented_robot(segments)
        T, q = sweep(n, rng, True, n_cables=params.n_cables)
        g = gravity_in_base(q, params.gravity)
        loads = [Load(T[i], g[i]) for i in range(n)]
        solve_newton(params, loads[0])
        solve_batch(params, T[:8], g[:8])
        robots.append((segments, params, T, g, loads, {"warm": [], "batch": [], "converged": 0}))
    for _ in range(repeats):
        for segments, params, T, g, loads, got in robots:
            theta = solve_newton(params, loads[0]).theta
            times = []
            converged = 0
            for i in range(1, n):
                t = time.perf_counter()
                r = solve_newton(params, loads[i], theta0=theta)
                times.append(time.perf_counter() - t)
                theta, converged = r.theta, converged + r.converged
            got["warm"].append(float(np.median(times)))
            got["converged"] = converged
            t = time.perf_counter()
            batch = solve_batch(params, T, g)
            got["batch"].append((time.perf_counter() - t) / n)
            got["batch_converged"], got["iterations"] = int(batch.converged.sum()), float(np.mean(batch.iterations))
    return [{"robot": f"{params.n_links} links, {segments} segment(s), {params.n_cables} cables",
             "warm_median_s": float(np.median(got["warm"])), "warm_converged": int(got["converged"]) + 1,
             "batch_per_sample_s": float(np.median(got["batch"])), "batch_converged": got["batch_converged"],
             "mean_iterations": got["iterations"]} for segments, params, T, g, loads, got in robots]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=400, help="samples per robot (slow solvers: every 8th)")
    ap.add_argument("--seed", type=int, default=2023)
    ap.add_argument("--repeats", type=int, default=7, help="runs of the batched call (median and p95 of them)")
    ap.add_argument("--json", help="write the figures as JSON")
    ap.add_argument("--segments-only", action="store_true", help="only the robots of several segments")
    ap.add_argument("--default-allocator", action="store_true",
                    help="leave glibc's thresholds alone (the command line raises them: allocator.py)")
    args = ap.parse_args(argv)
    if not args.default_allocator:
        from snake_statics_core.cli.allocator import keep_freed_memory
        print(f"allocator thresholds raised as the command line does: {keep_freed_memory()}")
    rng = np.random.default_rng(args.seed)
    out = []
    if not args.segments_only:
        out += [bench_robot("6-link, Table 2, steel, ground-mounted", paper_data.simulation_robot("spatial", "steel"),
                            args.samples, rng, False, 8, args.repeats),
                bench_robot("12-link experimental robot, any orientation", paper_data.experiment_robot(),
                            args.samples, rng, True, 8, args.repeats)]
        for block in out:
            print(f"\n{block['robot']} ({block['n_samples']} sweep samples, one thread)")
            print(f"  {'solver':<42}{'n':>5}{'median':>11}{'p95':>11}{'solves/s':>11}{'x paper':>9}{'max diff':>10}")
            for label, r in block["rows"].items():
                print(f"  {label:<42}{r['samples']:>5}{r['median_s'] * 1e6:>9.0f}us{r['p95_s'] * 1e6:>9.0f}us"
                      f"{r['solves_per_s']:>11.0f}{r['speedup_vs_paper_omega1']:>9.1f}{r['max_abs_diff_rad']:>10.1e}")
            print(f"  batched Newton: {block['mean_iterations']:.2f} iterations per sample on average; angles within "
                  f"{block['root_error_rad']:.1e} rad of a solve with xtol = 1e-14 (the default xtol is 1e-10)")
        rows = out[1]["rows"]
        warm = rows["Newton, warm (previous sample)"]
        batch = next(r for label, r in rows.items() if label.startswith("Newton, batched"))
        print("\n12-link targets: warm >= 30x the paper's solver (omega=1): "
              f"{warm['speedup_vs_paper_omega1']:.0f}x; single warm solve <= 1 ms median: {warm['median_s'] * 1e3:.2f} ms; "
              f"batched >= 20,000 solves/s: {batch['solves_per_s']:.0f}/s")
    segments = bench_segments(args.samples, rng, args.repeats)
    print(f"\nrobots of several segments ({args.samples} sweep samples each, any orientation, one thread)")
    print(f"  {'robot':<36}{'warm':>10}{'x 12':>7}{'batched':>11}{'x 12':>7}{'iterations':>12}{'converged':>11}")
    one = segments[0]
    for r in segments:
        print(f"  {r['robot']:<36}{r['warm_median_s'] * 1e6:>8.0f}us{r['warm_median_s'] / one['warm_median_s']:>7.2f}"
              f"{r['batch_per_sample_s'] * 1e6:>9.1f}us{r['batch_per_sample_s'] / one['batch_per_sample_s']:>7.2f}"
              f"{r['mean_iterations']:>12.2f}{r['warm_converged']:>6}/{args.samples}")
    two = segments[1]
    print(f"24-link two-segment targets: warm single solve within 3x the 12-link one: "
          f"{two['warm_median_s'] / one['warm_median_s']:.2f}x; batched within 4x: "
          f"{two['batch_per_sample_s'] / one['batch_per_sample_s']:.2f}x")
    if args.json:
        Path(args.json).write_text(json.dumps({"solvers": out, "segments": segments}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

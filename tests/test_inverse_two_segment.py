"""The least total tension on the two-segment robot (8 cables): a minimum where the KKT conditions hold, and where
they do not, an answer that says why and is what it says (at the edge of the branch of equilibria the forward
solve lands on, or next to a fold), with the command's warning.

Measured on 80 random targets reached by construction (range 0.1-10 N, ground and random orientations): 31
answers are KKT points; 39 end at the edge of the branch (every step that lowers the total puts the cold-started
forward solve on another equilibrium, 6-17 cm away, while the equilibrium continued from the answer is stable and
moves as d p/d T says), 7 next to a fold, 3 otherwise (no step, the iteration limit). Descents from 24 other starts
each found a KKT point for one of 9 such targets only (at a far higher total), and scipy's SLSQP and trust-constr
end at edges too: the least total of those branches is at their edge, not attained.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from snake_statics_core import solve_batch
from snake_statics_core.analysis.inverse import (DescentEnd, InverseOptions, InverseStatus, inverse_problem,
                                                 solve_inverse)
from snake_statics_core.cli.inverse import not_a_minimum
from snake_statics_core.io import load_robot_params
from snake_statics_core.model.loads import true_tensions
from snake_statics_core.solvers import SolverOptions

from .conftest import config
from .test_inverse import _cli, ask

TWO = load_robot_params(config("two_segment_12link"))
RANGE = (0.1, 10.0)
#: the targets of the report: each ends at the edge of its branch (ground-mounted, the default range)
EDGE_TARGETS = ((-0.082, 0.0, 0.1292), (-0.06, 0.02, 0.13), (-0.03, 0.02, 0.15))


def reached_target(prob, rng, lo=0.3, hi=8.0):
    """A target reached by construction: the stable equilibrium's tip of random tensions in range."""
    while True:
        T = rng.uniform(lo, hi, TWO.n_cables)
        res = solve_batch(TWO, true_tensions(TWO, T)[None], prob.gravity[None])
        if res.converged[0] and not res.unstable[0]:
            return res.tips[0], T


def tip(prob, u):
    """The forward model's (cold-started) tip of commanded tensions ``u``, or None (no stable equilibrium)."""
    res = solve_batch(TWO, true_tensions(TWO, np.asarray(u, dtype=float))[None], prob.gravity[None])
    return res.tips[0] if res.converged[0] and not res.unstable[0] else None


def slsqp_total(prob, target, x0):
    """The least total commanded tension scipy's SLSQP finds from ``x0`` with the tip on ``target`` (its own
    finite differences of the forward solve), or inf where it fails or ends off the target."""
    def miss(u):
        p = tip(prob, np.clip(u, *RANGE))
        return (p - target) * 1e3 if p is not None else np.full(3, 1e3)
    res = minimize(lambda u: u.sum(), np.asarray(x0, dtype=float), jac=lambda u: np.ones_like(u), method="SLSQP",
                   constraints=[{"type": "eq", "fun": miss}], bounds=[RANGE] * len(x0),
                   options={"ftol": 1e-10, "maxiter": 300})
    end = tip(prob, np.clip(res.x, *RANGE)) if res.success else None
    return float(res.fun) if end is not None and np.linalg.norm(end - target) < 1e-8 else math.inf


def lowering_steps(out):
    """The first-order steps from the answer that lower the total: the steepest on its face (the tensions off their
    bounds moving, on the null space of d p/d T) and, for each tension at its floor whose multiplier has the wrong
    sign, the step off it with the free ones compensating (least norm). (name, step (n_cables,)) pairs."""
    A, u = out.point.A, out.tensions
    floor = u <= RANGE[0] + 1e-9
    free = ~floor
    AF = A[:, free]
    null = np.linalg.svd(AF)[2][np.linalg.matrix_rank(AF):].T
    steps = []
    face = -null @ (null.T @ np.ones(free.sum()))
    if np.linalg.norm(face) > 1e-7:
        d = np.zeros(u.size)
        d[free] = face
        steps.append(("face", d))
    for j in np.flatnonzero(floor & (out.kkt.bound_multipliers < -1e-7)):
        d = np.zeros(u.size)
        d[j] = 1.0
        d[free] = -np.linalg.lstsq(AF, A[:, j], rcond=None)[0]
        if d.sum() < -1e-9:
            steps.append((f"off the floor of cable {j + 1}", d))
    return steps


def what_a_step_meets(prob, out, d, h=1e-6):
    """'fold' where the equilibrium continued from the answer (warm from its angles, no stable search) is no stable
    one a step of ``h`` [N] along ``d`` away; 'edge' where it is, but the cold-started solve lands on another (more
    than 1e-6 m from it) or on none; 'stays' otherwise (the step lowers the total on the branch)."""
    u = np.clip(out.tensions + h * d / np.abs(d).max(), *RANGE)
    T = true_tensions(TWO, u)[None]
    warm = solve_batch(TWO, T, prob.gravity[None], SolverOptions(stable_search=False), theta0=out.theta[None])
    if not (warm.converged[0] and not warm.unstable[0]):
        return "fold"
    cold = tip(prob, u)
    return "edge" if cold is None or np.linalg.norm(cold - warm.tips[0]) > 1e-6 else "stays"


def test_the_answers_are_minima_or_say_why():
    """Targets reached by construction: where the KKT conditions hold, SLSQP started from the answer and from points
    about it on its branch ends no lower; where they do not, the command's warning says it is no minimum, and where
    the answer says it is at the edge of its branch or next to a fold, every step that lowers the total from it
    leaves the branch (checked with the forward solves) and it is flagged ill-conditioned."""
    rng, near = np.random.default_rng(12), np.random.default_rng(1)
    minima, edges = 0, 0
    for k in range(12):
        q = None if k % 2 else rng.normal(size=4)
        prob = inverse_problem(TWO, None if q is None else q / np.linalg.norm(q), InverseOptions(tension_range=RANGE))
        target, _ = reached_target(prob, rng)
        out = solve_inverse(prob, target)
        assert out.status is InverseStatus.REACHED and np.linalg.norm(tip(prob, out.tensions) - target) <= 1e-6
        kkt = out.kkt
        assert (kkt.end is DescentEnd.KKT) == kkt.satisfied
        if kkt.satisfied:
            minima += 1
            assert not_a_minimum(out) is None
            starts = [out.tensions] + [np.clip(out.tensions * (1 + 0.05 * near.uniform(-1, 1, TWO.n_cables)), *RANGE)
                                       for _ in range(3)]
            totals = [slsqp_total(prob, target, x0) for x0 in starts]
            assert any(math.isfinite(t) for t in totals), totals          # the comparison is not empty
            assert out.tensions.sum() <= min(totals) + 1e-6, (out.tensions.sum(), totals)
            continue
        warning = not_a_minimum(out)
        assert warning is not None and warning.startswith("warning: not a minimum")
        assert kkt.stationarity > 1e-7 or np.any(kkt.bound_multipliers[kkt.at_lower] < -1e-7)
        if kkt.end not in (DescentEnd.BRANCH_EDGE, DescentEnd.FOLD):
            continue                                     # (the iteration limit, or no step: said, nothing more)
        edges += 1
        steps = lowering_steps(out)
        assert steps
        met = [(name, what_a_step_meets(prob, out, d)) for name, d in steps]
        assert all(m != "stays" for _, m in met), met
        assert out.ill_conditioned
    assert minima >= 3 and edges >= 3, (minima, edges)


@pytest.mark.parametrize("target", EDGE_TARGETS)
def test_the_command_says_an_answer_at_the_edge_of_its_branch_is_no_minimum(target):
    prob = inverse_problem(TWO)
    out = solve_inverse(prob, target)
    assert out.reachable and not out.kkt.satisfied and out.kkt.end is DescentEnd.BRANCH_EDGE
    met = [what_a_step_meets(prob, out, d) for _, d in lowering_steps(out)]
    assert met and all(m == "edge" for m in met), met
    warning, js = ask("two_segment_12link", target, "not a minimum")
    assert len(warning) == 1 and "edge of the branch" in warning[0]
    assert js["kkt_satisfied"] is False and js["descent_end"] == "branch_edge"


def test_a_target_file_counts_the_answers_that_are_no_minimum(tmp_path):
    src, dst = tmp_path / "t.csv", tmp_path / "o.csv"
    src.write_text("tip_x,tip_y,tip_z\n" + "".join(",".join(map(str, t)) + "\n" for t in EDGE_TARGETS))
    res = _cli("--config", config("two_segment_12link"), "--input", src, "--output", dst)
    assert res.returncode == 0, res.stderr
    assert "3 not a minimum" in res.stdout and "line(s) 2, 3, 4" in res.stdout
    plain = tmp_path / "p.csv"
    plain.write_text("tip_x,tip_y,tip_z\n-0.082,0,0.1292\n")
    res = _cli("--config", config("experiment_12link"), "--input", plain, "--output", tmp_path / "q.csv")
    assert res.returncode == 0 and "not a minimum" not in res.stdout

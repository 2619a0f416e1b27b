"""Coulomb friction in the rolling joints: the incremental step against independent solutions.

Independent checks: scipy's L-BFGS-B minimises the friction-regularised potential from theta_prev (split
variables, the joints' range as bounds) and scipy's root finishes the moving joints' balance it identifies;
without a potential, every active set of a small robot is enumerated and solved by scipy's root; the band
conditions are checked with the paper's wrench balance (tests/wrench_balance.py).
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize, root

from snake_statics_core.errors import Rejection
from snake_statics_core import Load, gravity_in_base, make_load, solve
from snake_statics_core.model.equations import JointEquations
from snake_statics_core.model.loads import potential_energy, torque_scale
from snake_statics_core.solvers import SolveStatus, joint_friction
from snake_statics_core.solvers.joint_friction import RTOL, band_violation, held_unstable, history_step, incremental_step
from snake_statics_core.solvers.result import BatchSolveResult

from .conftest import config
from .test_properties import quaternions, robots, tension_sets
from .wrench_balance import joint_axis_moments

HALF_PI = math.pi / 2


def friction_oracle(params, load, prev, tau_c):
    """(theta, polished): argmin V(prev + u - v) + tau_c sum(u + v) over u, v >= 0 with theta in [-pi/2, pi/2],
    by L-BFGS-B from theta_prev with the exact gradient (tau); then, where its stuck joints (|x| <= 1e-6) and
    moving ones are clear, the moving joints' balance tau_j + tau_c sign(x_j) = 0 solved by scipy's root
    (polished True: to about 1e-12 rad; False: L-BFGS-B's own answer, to about 1e-6)."""
    nj = prev.size
    eq = JointEquations.from_load(params, load)

    def f(z):
        theta = prev + z[:nj] - z[nj:]
        tau = eq.residual(theta).tau
        return (float(potential_energy(params, load, theta)) + tau_c * z.sum(),
                np.concatenate([tau + tau_c, -tau + tau_c]))

    bounds = [(0.0, HALF_PI - a) for a in prev] + [(0.0, HALF_PI + a) for a in prev]
    res = minimize(f, np.zeros(2 * nj), jac=True, method="L-BFGS-B", bounds=bounds,
                   options={"ftol": 1e-15, "gtol": 1e-13, "maxiter": 20000, "maxcor": 50})
    theta = prev + res.x[:nj] - res.x[nj:]
    moving = np.abs(theta - prev) > 1e-6
    if not moving.any():
        return prev.copy(), True
    if np.any(np.abs(theta) >= HALF_PI - 1e-9):                       # on the joints' limit: as it is
        return theta, False
    sign = np.sign(theta - prev)[moving]

    def balance(y):
        th = prev.copy()
        th[moving] = y
        return eq.residual(th).tau[moving] + tau_c * sign

    sol = root(balance, theta[moving], method="hybr", options={"xtol": 1e-13})
    polished = prev.copy()
    polished[moving] = sol.x
    tau = eq.residual(polished).tau
    ok = (np.abs(balance(sol.x)).max() < 1e-13 and np.all(np.sign(polished - prev)[moving] == sign)
          and np.all(np.abs(tau[~moving]) <= tau_c * (1 + 1e-9)) and np.abs(polished - theta).max() < 1e-4)
    return (polished, True) if ok else (theta, False)


def _assert_in_band(params, load, prev, theta, tau_c, atol=1e-10, independent=True):
    """The band conditions at ``theta``: by the paper's wrench balance (independent of the joint residual),
    or (``independent`` False, a hundred times faster) by the joint residual."""
    tau = joint_axis_moments(params, load, theta) if independent else \
        JointEquations.from_load(params, load).residual(theta).tau
    stuck = theta == prev
    assert np.all(np.abs(tau[stuck]) <= tau_c + atol), (tau[stuck], tau_c)
    np.testing.assert_allclose(tau[~stuck], -tau_c * np.sign(theta - prev)[~stuck], rtol=0.0, atol=atol)


def random_rows(params, n, seed, tensions=(0.1, 2.0)):
    """n random tension sets [N] (uniform) and base orientations (uniform on the sphere): each row a jump."""
    rng = np.random.default_rng(seed)
    T = rng.uniform(*tensions, (n, params.n_cables))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return T, gravity_in_base(q, params.gravity)


def _prev(params, T):
    return solve(params, make_load(params, T)).theta


@pytest.mark.parametrize("T_from,T_to,tau_c", [
    ([0.98, 0.98, 0.98, 1.96], [0.98, 0.98, 0.98, 2.6], 2e-3),        # loading: some joints move, some stick
    ([0.98, 0.98, 0.98, 2.6], [0.98, 0.98, 0.98, 1.96], 2e-3),        # unloading: the reversal
    ([1.2, 0.9, 1.5, 2.0], [1.4, 0.8, 1.6, 2.4], 1e-3),                # both bending planes
    ([1.2, 0.9, 1.5, 2.0], [1.25, 0.9, 1.5, 2.05], 5e-2),               # a small change inside the band: all stick
])
def test_the_incremental_step_equals_an_independent_minimisation(experiment_robot, T_from, T_to, tau_c):
    p = experiment_robot
    prev = _prev(p, T_from)
    load = make_load(p, T_to)
    res = incremental_step(p, load, prev, tau_c)
    assert res.converged, res.message
    expected, polished = friction_oracle(p, load, prev, tau_c)
    assert polished
    np.testing.assert_allclose(res.theta, expected, rtol=0.0, atol=1e-9)
    tau = JointEquations.from_load(p, load).residual(res.theta).tau
    stuck = np.isclose(res.theta, prev, rtol=0.0, atol=1e-14)
    assert np.all(np.abs(tau[stuck]) <= tau_c * (1 + 1e-9))           # inside the band
    moved = ~stuck
    np.testing.assert_allclose(tau[moved], -tau_c * np.sign(res.theta - prev)[moved], atol=1e-10)


def test_a_stuck_joint_and_a_moving_one_in_one_step(experiment_robot):
    p = experiment_robot
    prev = _prev(p, [0.98, 0.98, 0.98, 1.96])
    res = incremental_step(p, make_load(p, [0.98, 0.98, 0.98, 2.6]), prev, 2e-3)
    stuck = np.isclose(res.theta, prev, rtol=0.0, atol=1e-14)
    assert stuck.any() and (~stuck).any()


def solve_history(params, loads, tau_c):
    """The history by its definition (docs/CONVENTIONS.md, "Joint friction"): the first at rest, each later one
    reached from the one before; after a sample without a state the next starts at rest again."""
    out, prev = [], None
    for load in loads:
        res = history_step(params, load, prev, tau_c)
        out.append(res)
        prev = res.theta if res.converged else None
    return out


def test_up_and_down_again_leaves_the_robot_elsewhere_than_where_it_started(experiment_robot):
    """Hysteresis: a sweep up and back down ends short of the start, by friction; without friction it returns."""
    p = experiment_robot
    sweep = [[0.98, 0.98, 0.98, t] for t in (1.96, 2.3, 2.6, 2.3, 1.96)]
    loads = [make_load(p, T) for T in sweep]
    with_friction = solve_history(p, loads, 2e-3)
    without = solve_history(p, loads, 0.0)
    assert all(r.converged for r in with_friction + without)
    assert np.abs(with_friction[-1].theta - with_friction[0].theta).max() > 1e-3
    np.testing.assert_allclose(without[-1].theta, without[0].theta, atol=1e-9)
    np.testing.assert_allclose(with_friction[0].theta, without[0].theta, atol=1e-12)     # at rest, frictionless


def _friction_robot(tmp_path, tau_c=2e-3):
    from .conftest import config
    path = tmp_path / "robot.yaml"
    path.write_text(config("experiment_12link").read_text().rstrip("\n") + f"\n    joint_friction: {tau_c!r}\n")
    return path


SWEEP = [[0.98, 0.98, 0.98, t] for t in (1.96, 2.3, 2.6, 2.3, 1.96)]


def test_every_path_runs_the_same_history(tmp_path, capsys):
    """solve --input runs the CSV as a history, the estimator (node, replay) carries the state, a time jump
    starts at rest again; all equal solve_history."""
    import csv
    from types import SimpleNamespace as NS
    from snake_statics_core.app.estimator import Estimator
    from snake_statics_core.cli.parser import main
    from snake_statics_core.io.config import load_robot_params
    robot_file = _friction_robot(tmp_path)
    p = load_robot_params(robot_file)
    expected = np.array([r.theta for r in solve_history(p, [make_load(p, T) for T in SWEEP], p.joint_friction)])
    rows = tmp_path / "rows.csv"
    rows.write_text("tension_1,tension_2,tension_3,tension_4\n" + "".join(",".join(map(repr, T)) + "\n" for T in SWEEP))
    assert main(["solve", "--config", str(robot_file), "--input", str(rows), "--output", str(tmp_path / "o.csv")]) == 0
    got = np.array([[float(r[f"est_theta_{k + 1}"]) for k in range(11)] for r in csv.DictReader(open(tmp_path / "o.csv"))])
    np.testing.assert_allclose(got, expected, atol=1e-10)

    def msg(i, T):
        return NS(header=NS(stamp=NS(sec=1, nanosec=1000 * (i + 1))), name=[], effort=list(T), position=[], velocity=[])

    live = Estimator(p)
    one = np.array([live.tension_message(msg(i, T), 0.0).estimate.theta for i, T in enumerate(SWEEP)])
    np.testing.assert_allclose(one, expected, atol=1e-10)
    chunk = Estimator(p)
    batch = chunk.estimate([chunk.prepare(msg(i, T), 0.0) for i, T in enumerate(SWEEP)], 0.0, covariance=False)
    np.testing.assert_allclose(batch.theta, expected, atol=1e-10)
    back = live.tension_message(NS(header=NS(stamp=NS(sec=0, nanosec=5)), name=[], effort=SWEEP[-1], position=[],
                                   velocity=[]), 0.0)                 # time went back: at rest again, frictionless
    np.testing.assert_allclose(back.estimate.theta, solve(p, make_load(p, SWEEP[-1])).theta, atol=1e-12)
    assert live.counts.totals["time_jumps"] == 1


def test_rows_of_one_stamp_are_one_instant_in_solve_and_in_the_replay(tmp_path):
    """Equal stamps are never two steps: solve --input reaches each row of a stamp from where that instant began
    (the history going on from its first row), the estimator drops the message as duplicate_stamp; the first row
    of the stamp has one answer everywhere. On the code before, solve --input took the repeat as a step."""
    import csv
    from types import SimpleNamespace as NS
    from snake_statics_core.app.estimator import Estimator
    from snake_statics_core.cli.parser import main
    from snake_statics_core.io.config import load_robot_params
    robot_file = _friction_robot(tmp_path)
    p = load_robot_params(robot_file)
    A, B, B2, C = SWEEP[0], SWEEP[2], [0.98, 0.98, 0.98, 2.0], SWEEP[3]
    stamps = [1.0, 2.0, 2.0, 3.0]
    rows = tmp_path / "rows.csv"
    rows.write_text("stamp,tension_1,tension_2,tension_3,tension_4\n" + "".join(
        f"{t!r}," + ",".join(map(repr, T)) + "\n" for t, T in zip(stamps, (A, B, B2, C))))
    assert main(["solve", "--config", str(robot_file), "--input", str(rows), "--output", str(tmp_path / "o.csv")]) == 0
    got = np.array([[float(r[f"est_theta_{k + 1}"]) for k in range(11)] for r in csv.DictReader(open(tmp_path / "o.csv"))])
    hist = lambda samples: np.array([r.theta for r in solve_history(p, [make_load(p, T) for T in samples],   # noqa: E731
                                                                    p.joint_friction)])
    np.testing.assert_allclose(got[[0, 1, 3]], hist([A, B, C]), atol=1e-10)     # the repeat is not a step
    np.testing.assert_allclose(got[2], hist([A, B2])[-1], atol=1e-10)          # from where the instant began
    assert np.max(np.abs(got[2] - hist([A, B, B2])[-1])) > 1e-6                 # (a step would differ)

    def msg(t, T):
        return NS(header=NS(stamp=NS(sec=int(t), nanosec=0)), name=[], effort=list(T), position=[], velocity=[])

    live = Estimator(p)
    answers = [live.tension_message(msg(t, T), 0.0) for t, T in zip(stamps, (A, B, B2, C))]
    assert answers[2].estimate is None and answers[2].rejection is Rejection.DUPLICATE_STAMP
    np.testing.assert_allclose([answers[i].estimate.theta for i in (0, 1, 3)], got[[0, 1, 3]], atol=1e-10)


def test_what_does_not_model_joint_friction_says_so(tmp_path, capsys):
    from snake_statics_core.cli.parser import main
    from .conftest import ROOT
    robot_file = _friction_robot(tmp_path)
    code = main(["estimate-force", str(ROOT / "msg_examples" / "measured" / "paper_table3.csv"), "--config",
                 str(robot_file), "--output", str(tmp_path / "f.csv"), "--tip-sigma", "0.001", "--theta-sigma", "0.01"])
    err = capsys.readouterr().err
    assert code == 1 and "does not model joint friction" in err and err.count("\n") == 1
    rows = tmp_path / "back.csv"
    rows.write_text("stamp,tension_1,tension_2,tension_3,tension_4\n2.0,1,1,1,2\n1.0,1,1,1,2.2\n")
    code = main(["solve", "--config", str(robot_file), "--input", str(rows), "--output", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert code == 1 and "back.csv:3" in err and "time order" in err


def test_the_estimators_force_estimate_refuses_joint_friction(tmp_path):
    from snake_statics_core.app.estimator import Estimator, EstimatorSettings
    from snake_statics_core.errors import Rejection
    from snake_statics_core.io.config import load_robot_params
    p = load_robot_params(_friction_robot(tmp_path))
    est = Estimator(p, EstimatorSettings(measured_tip_sigma=1e-3))
    out = est.measurement(10**9, np.array([0.0, -0.1, 0.08]), None, 0.0)
    assert out.rejection is Rejection.WRENCH_JOINT_FRICTION and out.force is None


# ---- the step's termination (a random history where the old active set cycled) -------------------------

def test_a_random_history_settles_where_the_old_active_set_cycled(experiment_robot):
    """300 random rows (tensions 0.1-2 N, any orientation) as one history with 2 mN m: every row with a stable
    frictionless equilibrium reaches a state, equal to the independent minimiser's from its theta_prev and
    in the band (by the wrench balance on every 10th row and the rows below); a row without one is
    NO_EQUILIBRIUM with the minimiser on the limit. (The active set of the code before cycled on rows 93,
    151, 165 and 290 of this history, 'the active set did not settle', reported as no equilibrium.)"""
    p, tau_c = experiment_robot, 2e-3
    cycled = {93, 151, 165, 290}
    T, g = random_rows(p, 300, seed=9)
    prev, reached = None, 0
    for i in range(len(T)):
        load = Load(T[i], g[i])
        res = history_step(p, load, prev, tau_c)
        if prev is not None:
            cold = solve(p, load)
            if cold.converged and not cold.unstable:
                assert res.status is SolveStatus.CONVERGED, (i, res.message)
            expected, polished = friction_oracle(p, load, prev, tau_c)
            if res.converged:
                reached += 1
                np.testing.assert_allclose(res.theta, expected, rtol=0.0, atol=1e-9 if polished else 1e-5,
                                           err_msg=f"row {i}")
                _assert_in_band(p, load, prev, res.theta, tau_c, independent=i in cycled or i % 10 == 0)
            else:
                assert res.status is SolveStatus.AT_LIMIT, (i, res.message)
                assert np.any(np.abs(expected) >= HALF_PI - 1e-9), i               # it falls to the stops too
        prev = res.theta if res.converged else None
    assert reached >= 290


def test_without_a_potential_the_step_is_one_of_the_enumerated_solutions():
    """Cable friction and a tip moment (no potential) on the 6-link robot (5 joints): every active set (each
    joint stuck, moving forward or back: 3^5) solved by scipy's root from theta_prev; the step's state is one
    of the consistent solutions found, and in the band by the wrench balance."""
    from dataclasses import replace
    from snake_statics_core.io import load_robot_params
    p = replace(load_robot_params(config("sim_spatial_steel")), mu=0.1)
    tau_c = 2e-3
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(6):
        T0, T1 = rng.uniform(0.5, 6.0, (2, 4))
        q = rng.normal(size=4)
        g = gravity_in_base(q / np.linalg.norm(q), p.gravity)
        moment = rng.normal(size=3) * 2e-3
        prev = solve(p, Load(T0, g, p.mu)).theta
        load = Load(T1, g, p.mu, None, moment)
        res = incremental_step(p, load, prev, tau_c)
        assert res.converged, res.message
        _assert_in_band(p, load, prev, res.theta, tau_c)
        eq = JointEquations.from_load(p, load)
        found = []
        for pattern in itertools.product((0, 1, -1), repeat=p.n_joints):
            s = np.array(pattern, dtype=float)
            moving = s != 0
            if not moving.any():
                if np.all(np.abs(eq.residual(prev).tau) <= tau_c):
                    found.append(prev.copy())
                continue

            def balance(y, moving=moving, s=s):
                th = prev.copy()
                th[moving] = y
                return eq.residual(th).tau[moving] + tau_c * s[moving]

            for a in (0.02, 0.2, 0.6):
                sol = root(balance, (prev + a * s)[moving], method="hybr", options={"xtol": 1e-13})
                th = prev.copy()
                th[moving] = sol.x
                if (np.abs(balance(sol.x)).max() < 1e-12 and np.all(np.abs(th) < HALF_PI)
                        and np.all(np.sign(th - prev)[moving] == s[moving])
                        and np.all(np.abs(eq.residual(th).tau[~moving]) <= tau_c)):
                    found.append(th)
        assert found
        assert min(np.abs(th - res.theta).max() for th in found) < 1e-9
        checked += 1
    assert checked == 6


def test_without_a_potential_a_random_history_settles(experiment_robot):
    """Cable friction mu = 0.2 and random tip moments (no potential): 150 random rows as one history, every
    row with a stable frictionless equilibrium reaches a state in the band (the wrench balance)."""
    from dataclasses import replace
    p, tau_c = replace(experiment_robot, mu=0.2), 2e-3
    T, g = random_rows(p, 150, seed=4, tensions=(0.0, 3.0))
    moments = np.random.default_rng(5).normal(size=(len(T), 3)) * 0.01
    prev = None
    for i in range(len(T)):
        load = Load(T[i], g[i], p.mu, None, moments[i])
        res = history_step(p, load, prev, tau_c)
        if prev is not None and res.converged:
            _assert_in_band(p, load, prev, res.theta, tau_c, independent=i % 10 == 0)
        elif prev is not None:
            cold = solve(p, load)
            assert not (cold.converged and not cold.unstable), (i, res.message)
            assert res.status is SolveStatus.AT_LIMIT, (i, res.message)
        prev = res.theta if res.converged else None


def test_a_robot_that_falls_to_its_joint_stops_has_no_equilibrium(experiment_robot):
    """Almost no tension (the frictionless model has no equilibrium): the step from a bent state descends to
    the joints' limit, NO_EQUILIBRIUM (not FAILED), where the independent minimiser ends too."""
    p = experiment_robot
    prev = _prev(p, [0.98, 0.98, 0.98, 1.96])
    load = make_load(p, [0.01, 0.0, 0.0, 0.0])
    res = incremental_step(p, load, prev, 2e-3)
    assert res.status is SolveStatus.AT_LIMIT and not res.converged
    assert "limit" in res.message and np.any(np.abs(res.theta) >= HALF_PI - 1e-12)
    expected, _ = friction_oracle(p, load, prev, 2e-3)
    assert np.any(np.abs(expected) >= HALF_PI - 1e-9)


# ---- a failure is not a missing equilibrium ------------------------------------------------------------

def failing(monkeypatch):
    """Every incremental step cut to one iteration: a step that does not settle (a solver failure)."""
    monkeypatch.setattr(joint_friction, "incremental_step",
                        functools.partial(joint_friction.incremental_step, max_iterations=1))


def test_a_results_status_is_typed_and_kept_by_the_batches(experiment_robot):
    import pickle
    from snake_statics_core.solvers.result import SolveResult
    p = experiment_robot
    none = solve(p, make_load(p, [0.01, 0.0, 0.0, 0.0]))                 # the frictionless solvers' none
    assert none.status.no_equilibrium and _prev_result(p).status is SolveStatus.CONVERGED
    failed = SolveResult(none.theta, False, 3, float("nan"), "did not settle", "newton", status=SolveStatus.FAILED)
    one, many = BatchSolveResult.of_many([failed], "newton"), BatchSolveResult.of_many([none, failed], "newton")
    assert one.failed.tolist() == [True] and not BatchSolveResult.of_many([none], "newton").failed[0]
    assert many.failed.tolist() == [False, True] and many.status[0] == none.status
    assert many.sample(1).status is SolveStatus.FAILED and pickle.loads(pickle.dumps(failed)).status is SolveStatus.FAILED
    with pytest.raises(ValueError, match="cannot have converged"):
        SolveResult(none.theta, True, 3, 0.0, "?", "newton", status=SolveStatus.FAILED)


def _prev_result(p):
    return solve(p, make_load(p, [0.98, 0.98, 0.98, 1.96]))


def test_a_step_cut_short_is_a_failure_not_a_missing_equilibrium(experiment_robot):
    p = experiment_robot
    res = incremental_step(p, make_load(p, [1.5, 0.5, 1.0, 2.6]), _prev_result(p).theta, 2e-3, max_iterations=1)
    assert res.status is SolveStatus.FAILED and not res.converged and "solver failure" in res.message
    assert BatchSolveResult.of_many([res], "newton").failed[0]


def test_the_estimator_and_solve_count_a_solver_failure_apart(tmp_path, capsys, monkeypatch):
    """A step that fails is counted as solver_failed, not no_equilibrium (the node's diagnostics and the
    replay count these keys), and solve --input names its lines apart."""
    from types import SimpleNamespace as NS
    from snake_statics_core.app.estimator import Estimator
    from snake_statics_core.cli.parser import main
    from snake_statics_core.errors import Rejection
    from snake_statics_core.io.config import load_robot_params
    robot_file = _friction_robot(tmp_path)
    p = load_robot_params(robot_file)
    failing(monkeypatch)
    rows = [[0.98, 0.98, 0.98, 1.96], [1.5, 0.5, 1.0, 2.6], [0.01, 0.0, 0.0, 0.0]]
    est = Estimator(p)
    outs = [est.tension_message(NS(header=NS(stamp=NS(sec=1, nanosec=i + 1)), name=[], effort=T, position=[],
                                   velocity=[]), 0.0) for i, T in enumerate(rows)]
    assert outs[0].rejection is None and outs[1].rejection is Rejection.SOLVER_FAILED
    assert "solver failed" in outs[1].message
    assert outs[2].rejection is Rejection.NO_EQUILIBRIUM                  # at rest again: the frictionless none
    assert est.rejections.totals["solver_failed"] == 1 and est.rejections.totals["no_equilibrium"] == 1
    path = tmp_path / "rows.csv"
    path.write_text("tension_1,tension_2,tension_3,tension_4\n" + "".join(",".join(map(repr, T)) + "\n" for T in rows))
    code = main(["solve", "--config", str(robot_file), "--input", str(path), "--output", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1, err
    assert "1 row(s) of" in err and "have no equilibrium (line(s) 4)" in err and "where the solver failed " \
        "(line(s) 3)" in err


# ---- stability of a state held by friction -----------------------------------------------------------

def test_a_state_held_by_friction_is_flagged_the_same_in_every_row(tmp_path, capsys):
    """The straight robot upright under equal tensions is an unstable frictionless equilibrium. With 2 mN m of
    joint friction the band holds it: stable at rest (row 1) and after a step that moves nothing (row 2).
    With friction within the band's tolerance of 0 it is unstable in both rows. (The code before: unstable in
    row 1, the frictionless solver's flag, and never in a later row.)"""
    import csv
    from snake_statics_core.cli.parser import main
    from snake_statics_core.io.config import load_robot_params
    for tau_c, unstable in ((2e-3, False), (1e-16, True)):
        robot_file = _friction_robot(tmp_path, tau_c)
        p = load_robot_params(robot_file)
        load = make_load(p, [1.0, 1.0, 1.0, 1.0])
        assert solve(p, load).unstable                                   # without friction
        assert tau_c > RTOL * torque_scale(p, load) or unstable
        history = solve_history(p, [load, load], tau_c)
        assert [r.unstable for r in history] == [unstable, unstable], [r.message for r in history]
        np.testing.assert_array_equal(history[1].theta, history[0].theta)
        rows = tmp_path / "same.csv"
        rows.write_text("stamp,tension_1,tension_2,tension_3,tension_4\n1,1,1,1,1\n2,1,1,1,1\n")
        out = tmp_path / f"o{tau_c}.csv"
        assert main(["solve", "--config", str(robot_file), "--input", str(rows), "--output", str(out)]) == 0
        capsys.readouterr()
        flags = [r["est_unstable"] for r in csv.DictReader(open(out))]
        assert flags == [str(unstable).lower()] * 2


def test_the_stability_rule_reads_the_joints_at_the_bands_edge(experiment_robot):
    """held_unstable: a joint strictly inside its band is held; the joints at its edge (every joint that
    moved) need a reduced d tau/d theta without negative eigenvalues."""
    p = experiment_robot
    load = make_load(p, [1.0, 1.0, 1.0, 1.0])
    cold = solve(p, load)
    eq = JointEquations.from_load(p, load)
    terms = eq.residual(cold.theta)
    H = eq.jacobian(terms, cold.theta)
    still = np.zeros(p.n_joints)
    assert not held_unstable(H, still, terms.tau, 2e-3, 1e-12)            # every joint held
    assert held_unstable(H, still, terms.tau, 0.0, 1e-12)                 # no band: the frictionless rule
    assert held_unstable(H, np.full(p.n_joints, 1e-3), terms.tau, 2e-3, 1e-12)   # all moved: at the edge
    w, V = np.linalg.eigh(H)
    falling = np.abs(V[:, 0]) > 0.2                                       # the joints of the falling mode
    assert held_unstable(H, np.where(falling, 1e-3, 0.0), terms.tau, 2e-3, 1e-12)
    assert not held_unstable(H, np.where(falling, 0.0, 1e-3), terms.tau, 2e-3, 1e-12) or \
        np.linalg.eigvalsh(H[np.ix_(~falling, ~falling)])[0] < 0


def test_repeating_a_sample_keeps_the_state_and_its_flag(experiment_robot):
    """A sample repeated (the same load again) moves no joint and keeps the state's flag, row after row."""
    p, tau_c = experiment_robot, 2e-3
    T, g = random_rows(p, 60, seed=12)
    prev = None
    for i in range(len(T)):
        load = Load(T[i], g[i])
        res = history_step(p, load, prev, tau_c)
        if res.converged:
            again = history_step(p, load, res.theta, tau_c)
            assert again.converged and again.message.startswith("converged: 0 of"), again.message
            np.testing.assert_array_equal(again.theta, res.theta)
            assert again.unstable == res.unstable, i
            assert float(band_violation(np.zeros(p.n_joints), again.terms.tau, tau_c).max()) <= \
                RTOL * torque_scale(p, load)
        prev = res.theta if res.converged else None


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robots(), tension_sets, tension_sets, quaternions, st.floats(0.0, 5e-3),
       st.one_of(st.just(None), st.tuples(st.floats(0.0, 0.3), st.lists(st.floats(-0.01, 0.01), min_size=3,
                                                                         max_size=3))))
def test_the_step_reaches_a_state_in_the_band_or_the_joint_stops(params, T0, T1, q, tau_c, no_potential):
    """Any robot, any two loads, any friction: from the first load's equilibrium the step's state is in the
    band by the wrench balance, or NO_EQUILIBRIUM on the joints' limit; with a potential it never fails
    (without one, cable friction mu [1/rad] and a tip moment [N m] drawn, a failure is reported as such)."""
    from dataclasses import replace
    moment = None
    if no_potential is not None:
        params, moment = replace(params, mu=no_potential[0]), no_potential[1]
    first = solve(params, make_load(params, T0, q))
    if not first.converged:
        return
    load = make_load(params, T1, q, tip_moment=moment)
    res = incremental_step(params, load, first.theta, tau_c)
    if no_potential is None:
        assert res.status is not SolveStatus.FAILED, res.message
    if res.converged:
        _assert_in_band(params, load, first.theta, res.theta, tau_c, atol=1e-9 * torque_scale(params, load))
    elif res.status is SolveStatus.AT_LIMIT:
        assert np.any(np.abs(res.theta) >= HALF_PI - 1e-12)
    else:
        assert "did not settle" in res.message

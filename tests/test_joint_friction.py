"""Coulomb friction in the rolling joints: the incremental step against an independent solution."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from snake_statics_core import make_load, solve
from snake_statics_core.model.equations import JointEquations
from snake_statics_core.model.loads import potential_energy
from snake_statics_core.solvers.joint_friction import incremental_step, solve_history


def _oracle(params, load, prev, tau_c):
    """argmin V(prev + u - v) + tau_c sum(u + v) over u, v >= 0, by L-BFGS-B with the exact gradient (tau)."""
    nj = prev.size
    eq = JointEquations.from_load(params, load)

    def f(z):
        theta = prev + z[:nj] - z[nj:]
        tau = eq.residual(theta).tau
        return (float(potential_energy(params, load, theta)) + tau_c * z.sum(),
                np.concatenate([tau + tau_c, -tau + tau_c]))

    res = minimize(f, np.zeros(2 * nj), jac=True, method="L-BFGS-B", bounds=[(0.0, 0.6)] * (2 * nj),
                   options={"ftol": 1e-15, "gtol": 1e-13, "maxiter": 20000, "maxcor": 50})
    return prev + res.x[:nj] - res.x[nj:]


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
    expected = _oracle(p, load, prev, tau_c)
    np.testing.assert_allclose(res.theta, expected, atol=2e-6)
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


# ---- a failure is not a missing equilibrium ------------------------------------------------------------

def test_a_results_status_is_typed_and_kept_by_the_batches(experiment_robot):
    import pickle
    from snake_statics_core.solvers.result import BatchSolveResult, SolveResult, SolveStatus
    p = experiment_robot
    none = solve(p, make_load(p, [0.01, 0.0, 0.0, 0.0]))                 # the frictionless solvers' none
    assert none.status is SolveStatus.NO_EQUILIBRIUM and _solve_ok(p).status is SolveStatus.CONVERGED
    failed = SolveResult(none.theta, False, 3, float("nan"), "did not settle", "newton", status=SolveStatus.FAILED)
    one, many = BatchSolveResult.of(failed), BatchSolveResult.of_many([none, failed], "newton")
    assert one.failed.tolist() == [True] and not BatchSolveResult.of(none).failed[0]
    assert many.failed.tolist() == [False, True] and many.status(0) is SolveStatus.NO_EQUILIBRIUM
    assert many.sample(1).status is SolveStatus.FAILED and pickle.loads(pickle.dumps(failed)).status is SolveStatus.FAILED
    with pytest.raises(ValueError, match="contradicts"):
        SolveResult(none.theta, True, 3, 0.0, "?", "newton", status=SolveStatus.FAILED)


def _solve_ok(p):
    return solve(p, make_load(p, [0.98, 0.98, 0.98, 1.96]))


def _failed_step(params, load, theta_prev, tau_c, **options):
    """A joint-friction step that did not settle (a solver failure), in place of the real one."""
    from snake_statics_core.solvers.result import SolveResult, SolveStatus
    return SolveResult(np.asarray(theta_prev, dtype=float), False, 1, float("nan"), "the active set did not settle",
                       "newton", status=SolveStatus.FAILED)


def test_the_estimator_and_solve_count_a_solver_failure_apart(tmp_path, capsys, monkeypatch):
    """A step that fails is counted as solver_failed, not no_equilibrium (the node's diagnostics and the
    replay count these keys), and solve --input names its lines apart."""
    from types import SimpleNamespace as NS
    from snake_statics_core.app import estimator
    from snake_statics_core.cli.parser import main
    from snake_statics_core.errors import Rejection
    from snake_statics_core.io.config import load_robot_params
    from snake_statics_core.solvers import joint_friction
    robot_file = _friction_robot(tmp_path)
    p = load_robot_params(robot_file)
    monkeypatch.setattr(estimator, "incremental_step", _failed_step)
    monkeypatch.setattr(joint_friction, "incremental_step", _failed_step)
    rows = [[0.98, 0.98, 0.98, 1.96], [1.5, 0.5, 1.0, 2.6], [0.01, 0.0, 0.0, 0.0]]
    est = estimator.Estimator(p)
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

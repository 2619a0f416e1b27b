"""The estimator's predicted warm start: an accelerator only (the same equilibria as cold solves)."""

from __future__ import annotations

from types import SimpleNamespace as NS

import numpy as np

from snake_statics_core import make_load, solve
from snake_statics_core.app.estimator import Estimator, EstimatorSettings


def _msg(i, tensions):
    st = 10**9 + i * 10**6
    return NS(header=NS(stamp=NS(sec=st // 10**9, nanosec=st % 10**9)), name=[f"cable_{j + 1}" for j in range(4)],
              effort=list(tensions), position=[], velocity=[])


def test_a_slow_ramp_is_solved_in_one_newton_step_and_equals_cold_solves(experiment_robot):
    est = Estimator(experiment_robot, EstimatorSettings())
    iterations = []
    for i in range(60):
        s = i / 2000
        T = [0.98 + 2.0 * s, 0.98, 0.98 + s, 1.96 + 2.0 * (1 - s)]
        out = est.tension_message(_msg(i, T), 0.0)
        cold = solve(experiment_robot, make_load(experiment_robot, T))
        np.testing.assert_allclose(out.estimate.theta, cold.theta, atol=1e-10)
        iterations.append(out.result.iterations)
    assert all(k == 1 for k in iterations[1:]), iterations       # the predictor lands within the chord test


def test_a_jump_falls_back_and_still_equals_the_cold_solve(experiment_robot):
    est = Estimator(experiment_robot, EstimatorSettings())
    for i, T in enumerate(([0.98, 0.98, 0.98, 1.96], [4.0, 0.5, 0.5, 0.5], [0.5, 4.0, 0.5, 0.5])):
        out = est.tension_message(_msg(i, T), 0.0)
        cold = solve(experiment_robot, make_load(experiment_robot, T))
        assert out.estimate is not None
        np.testing.assert_allclose(out.estimate.theta, cold.theta, atol=1e-10)


def test_warm_up_leaves_the_estimator_as_it_was(experiment_robot):
    """warm_up runs the pipeline on a twin: no counts, no history, no warm start left behind."""
    warmed, fresh = Estimator(experiment_robot), Estimator(experiment_robot)
    outcome = warmed.warm_up()
    assert outcome.estimate is not None                  # equal 1 N tensions have an equilibrium here
    assert warmed.counts.totals == {} and warmed.rejections.totals == {} and warmed.last is None
    T = [0.98, 0.98, 0.98, 1.96]
    a, b = warmed.tension_message(_msg(0, T), 0.0), fresh.tension_message(_msg(0, T), 0.0)
    assert a.result.iterations == b.result.iterations
    np.testing.assert_array_equal(a.estimate.theta, b.estimate.theta)
    np.testing.assert_array_equal(a.estimate.tip_covariance, b.estimate.tip_covariance)

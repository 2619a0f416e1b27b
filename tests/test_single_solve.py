"""The single solve reads its one row itself (for speed); it must say what the batch's row says, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from snake_statics_core import gravity_in_base
from snake_statics_core.errors import InputError
from snake_statics_core.io.config import load_robot_params
from snake_statics_core.model.loads import Load
from snake_statics_core.solvers.newton import solve_newton, solve_newton_batch

from .conftest import config


@pytest.mark.parametrize("robot", ["experiment_12link", "two_segment_12link", "sim_spatial_steel"])
def test_a_single_solve_is_the_batch_s_row(robot):
    p = load_robot_params(config(robot))
    rng = np.random.default_rng(7)
    for i in range(150):
        T = rng.uniform(0.0, 6.0, p.n_cables)
        q = rng.normal(size=4)
        g = gravity_in_base(q / np.linalg.norm(q), p.gravity)
        F = 0.05 * rng.normal(size=3) if i % 3 == 0 else None
        M = 1e-3 * rng.normal(size=3) if i % 5 == 0 else None
        load = Load(T, g, 0.05 if i % 7 == 0 else None, F, M)
        start = None if i % 2 else rng.uniform(-0.5, 0.5, p.n_joints)
        a = solve_newton(p, load, theta0=start)
        b = solve_newton_batch(p, T[None], g[None], theta0=None if start is None else start[None],
                               friction=load.friction, tip_force=None if F is None else F[None],
                               tip_moment=None if M is None else M[None]).sample(0)
        assert np.array_equal(a.theta, b.theta) and a.status is b.status and a.converged == b.converged
        assert (a.iterations, a.unstable, a.message) == (b.iterations, b.unstable, b.message)
        assert type(a.iterations) is int and type(a.residual) is float and type(a.unstable) is bool
        assert np.array_equal(a.residual, b.residual, equal_nan=True)
        if b.jacobian is None:
            assert a.jacobian is None and a.shape is None and a.terms is None
        else:
            assert np.array_equal(a.jacobian, b.jacobian)
            assert all(np.array_equal(x, y) for x, y in zip(a.shape, b.shape))
            assert np.array_equal(a.terms.blocks, b.terms.blocks) and a.terms.force == b.terms.force


def test_a_bad_start_is_an_input_error(experiment_robot):
    load = Load(np.ones(4), np.zeros(3))
    with pytest.raises(InputError):
        solve_newton(experiment_robot, load, theta0=np.full(experiment_robot.n_joints, 2.0))

"""The propagated tip covariance against a Monte Carlo estimate."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from snake_statics_core import chain_frames, gravity_in_base, make_load, solve, solve_batch
from snake_statics_core.analysis.uncertainty import input_sensitivity, tip_covariance


def test_tip_covariance_matches_monte_carlo(experiment_robot):
    p = experiment_robot
    rng = np.random.default_rng(42)
    q = np.array([0.2, 0.1, 0.05, 1.0])
    q /= np.linalg.norm(q)
    T = np.array([1.5, 2.0, 0.98, 3.0])
    load = make_load(p, T, q)
    res = solve(p, load)
    cov_q = np.diag([0.01, 0.02, 0.005]) ** 2
    cov = tip_covariance(p, load, res.theta, q, tension_stddev=0.02, orientation_covariance=cov_q)
    n = 3000
    Tn = T + rng.normal(0.0, 0.02, (n, 4))
    tilt = Rotation.from_rotvec(rng.multivariate_normal(np.zeros(3), cov_q, n))
    qn = (tilt * Rotation.from_quat(q)).as_quat()           # world-frame tilt of q_wb
    batch = solve_batch(p, Tn, gravity_in_base(qn, p.gravity), theta0=np.tile(res.theta, (n, 1)))
    assert batch.converged.all()
    frames = chain_frames(p, batch.theta)
    R0 = chain_frames(p, res.theta).rotations[-1]
    rot = Rotation.from_matrix(frames.rotations[:, -1] @ R0.T).as_rotvec()
    mc = np.cov(np.hstack([frames.tip, rot]).T)
    sd, sd_mc = np.sqrt(np.diag(cov)), np.sqrt(np.diag(mc))
    np.testing.assert_allclose(sd, sd_mc, rtol=0.08)        # ~2.6% sampling error on a std at n=3000
    corr = cov / np.outer(sd, sd)
    corr_mc = mc / np.outer(sd_mc, sd_mc)
    np.testing.assert_allclose(corr, corr_mc, atol=0.08)


def test_sensitivity_matches_finite_differences(experiment_robot):
    p = experiment_robot
    q = np.array([0.1, -0.2, 0.0, 1.0]) / np.linalg.norm([0.1, -0.2, 0.0, 1.0])
    T = np.array([2.0, 1.0, 1.5, 3.0])
    res = solve(p, make_load(p, T, q))
    D = input_sensitivity(p, make_load(p, T, q), res.theta, q)
    eps = 1e-6
    for j in range(4):
        dT = np.zeros(4)
        dT[j] = eps
        hi = solve(p, make_load(p, T + dT, q), theta0=res.theta).theta
        lo = solve(p, make_load(p, T - dT, q), theta0=res.theta).theta
        np.testing.assert_allclose(D[:, j], (hi - lo) / (2 * eps), atol=1e-6)
    for a in range(3):
        v = np.zeros(3)
        v[a] = eps
        qh = (Rotation.from_rotvec(v) * Rotation.from_quat(q)).as_quat()
        ql = (Rotation.from_rotvec(-v) * Rotation.from_quat(q)).as_quat()
        hi = solve(p, make_load(p, T, qh), theta0=res.theta).theta
        lo = solve(p, make_load(p, T, ql), theta0=res.theta).theta
        np.testing.assert_allclose(D[:, 4 + a], (hi - lo) / (2 * eps), atol=1e-6)


def test_a_batch_of_covariances_equals_one_at_a_time(experiment_robot):
    """The replay's chunks take every row at once; the node takes one: the same numbers."""
    from snake_statics_core.model.loads import Load
    p = experiment_robot.replace(tension_gain=(1.0, 1.1, 0.9, 1.0), base_tilt=(0.02, -0.01, 0.0))
    rng = np.random.default_rng(5)
    T = rng.uniform(0.5, 3.0, (6, 4))
    q = Rotation.from_rotvec(rng.normal(0.0, 0.3, (6, 3))).as_quat()
    loads = [make_load(p, T[i], q[i]) for i in range(6)]
    theta = np.array([solve(p, load).theta for load in loads])
    q_cov = np.array([np.diag(rng.uniform(1e-6, 1e-4, 3)) for _ in range(6)])
    each = np.array([tip_covariance(p, loads[i], theta[i], q[i], tension_stddev=0.02, orientation_covariance=q_cov[i])
                     for i in range(6)])
    batch = Load(np.array([ld.tensions for ld in loads]), np.array([ld.gravity for ld in loads]), p.mu)
    together = tip_covariance(p, batch, theta, q, tension_stddev=0.02, orientation_covariance=q_cov)
    np.testing.assert_allclose(together, each, rtol=1e-10, atol=1e-12 * np.abs(each).max())


def test_the_compiled_solve_refuses_shapes_it_would_overrun():
    import pytest
    from snake_statics_core.model import kernel
    from snake_statics_core.model.geometry import small_solve
    with pytest.raises(ValueError, match="one"):
        small_solve(np.ones((5, 11, 11)), np.ones((5, 11, 7)))
    with pytest.raises(ValueError, match="A holds 9 doubles, 121 needed"):
        kernel.solve(11, 7, np.eye(3), np.ones(3), np.empty(3))

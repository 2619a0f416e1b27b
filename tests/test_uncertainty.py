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


def _reference_covariance(p, load, theta, q, tension_stddev, orientation_covariance):
    """The tip covariance in numpy array operations, apart from the compiled loop: J D Sigma D^T J^T with
    D = -H^-1 [d tau/d T, d tau/d g d g/d delta] from the equations' own tension and gravity Jacobians."""
    from snake_statics_core.model.equations import JointEquations, tip_jacobian
    from snake_statics_core.model.geometry import quaternion_to_matrix, skew
    eq = JointEquations.from_load(p, load)
    terms = eq.residual(theta)
    H = eq.jacobian(terms, theta)
    nc = p.n_cables
    d_tau_du = np.empty(theta.shape + (nc + 3,))
    d_tau_du[..., :nc] = eq.tension_jacobian(terms)
    if p.calibrated_tensions:
        d_tau_du[..., :nc] *= np.where(np.asarray(load.tensions) > 0.0, np.asarray(p.tension_gain), 0.0)[..., None, :]
    R = quaternion_to_matrix(q)
    if p.tilt_matrix is not None:
        R = R @ p.tilt_matrix
    g_norm = np.linalg.norm(load.gravity, axis=-1)
    A = np.swapaxes(R, -1, -2) @ skew(np.array([0.0, 0.0, -1.0])) * np.asarray(g_norm)[..., None, None]
    d_tau_du[..., nc:] = -np.cross(terms.w, terms.Q) @ A                 # tau_k holds -g . (w_k x Q_k)
    D = -np.linalg.solve(H, d_tau_du)
    sigma = np.zeros(theta.shape[:-1] + (nc + 3, nc + 3))
    sigma[..., :nc, :nc] = np.diag(np.broadcast_to(tension_stddev, (nc,)) ** 2)
    sigma[..., nc:, nc:] = orientation_covariance
    J = tip_jacobian(p, theta) @ D
    cov = J @ sigma @ np.swapaxes(J, -1, -2)
    return D, 0.5 * (cov + np.swapaxes(cov, -1, -2))


def test_the_compiled_covariance_equals_the_array_formulas(experiment_robot):
    """The compiled sensitivity and covariance loop against the same formulas in numpy (above), one sample
    and a batch, with calibrated tensions (one floored at 0 N), a base tilt, cable friction and a tip force."""
    from snake_statics_core.model.loads import Load
    rng = np.random.default_rng(8)
    robots = [experiment_robot,
              experiment_robot.replace(tension_gain=(1.0, 1.1, 0.9, 1.0), tension_bias=(0.0, 0.0, -5.0, 0.0),
                                       base_tilt=(0.02, -0.01, 0.0)),
              experiment_robot.replace(mu=0.04, tip_force=(0.05, 0.0, -0.1))]
    for p in robots:
        T = rng.uniform(0.5, 3.0, (5, 4))
        q = Rotation.from_rotvec(rng.normal(0.0, 0.5, (5, 3))).as_quat()
        loads = [make_load(p, T[i], q[i]) for i in range(5)]
        theta = np.array([solve(p, load).theta for load in loads])
        q_cov = np.array([np.diag(rng.uniform(1e-6, 1e-4, 3)) for _ in range(5)])
        batch = Load(np.array([ld.tensions for ld in loads]), np.array([ld.gravity for ld in loads]), p.mu)
        D_ref, cov_ref = _reference_covariance(p, batch, theta, q, 0.02, q_cov)
        scale = np.abs(cov_ref).max()
        together = tip_covariance(p, batch, theta, q, tension_stddev=0.02, orientation_covariance=q_cov)
        np.testing.assert_allclose(together, cov_ref, rtol=1e-11, atol=1e-14 * scale)
        np.testing.assert_allclose(input_sensitivity(p, batch, theta, q), D_ref, rtol=1e-11, atol=1e-14)
        for i in range(5):
            one = tip_covariance(p, loads[i], theta[i], q[i], tension_stddev=0.02, orientation_covariance=q_cov[i])
            np.testing.assert_allclose(one, cov_ref[i], rtol=1e-11, atol=1e-14 * scale)

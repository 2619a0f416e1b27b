"""External tip force and moment: statics, both solvers, compliance, pretension and force estimation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from snake_statics_core import (Load, SolverOptions, chain_frames, gravity_in_base, joint_torque_jacobian, joint_torques, make_load,
                                potential_energy, solve, solve_batch)
from snake_statics_core.analysis.compliance import (LevelStatus, opposing_pairs, pretension_sweep,
                                           principal_compliance, tip_compliance)
from snake_statics_core.errors import InputError, ParameterError
from snake_statics_core.analysis.force_estimation import estimate_tip_forces
from snake_statics_core.model.equations import JointEquations
from snake_statics_core.model.equations import no_gravity_angles
from snake_statics_core.model.loads import torque_scale

from .test_properties import SETTINGS, quaternions, robots, tension_sets
from .wrench_balance import joint_axis_moments, link_wrench_residuals

vectors = st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3)
moments = st.lists(st.floats(-0.01, 0.01), min_size=3, max_size=3)


@SETTINGS
@given(robots(), tension_sets, quaternions, vectors, moments, st.integers(0, 2**32 - 1))
def test_tip_load_jacobian_matches_finite_differences(params, tensions, q, force, moment, seed):
    load = make_load(params, tensions, q, tip_force=force, tip_moment=moment)
    theta = np.random.default_rng(seed).uniform(-1.2, 1.2, params.n_joints)
    eps = 1e-7
    H = joint_torque_jacobian(params, load, theta)
    H_fd = np.array([(joint_torques(params, load, theta + e) - joint_torques(params, load, theta - e)) / (2 * eps)
                     for e in np.eye(params.n_joints) * eps]).T
    np.testing.assert_allclose(H, H_fd, atol=1e-6 * max(1e-6, np.max(np.abs(H))))


@SETTINGS
@given(robots(), tension_sets, quaternions, vectors, st.integers(0, 2**32 - 1))
def test_tip_force_is_the_gradient_of_the_potential(params, tensions, q, force, seed):
    load = make_load(params, tensions, q, tip_force=force)
    theta = np.random.default_rng(seed).uniform(-1.2, 1.2, params.n_joints)
    eps = 1e-6
    grad = np.array([(potential_energy(params, load, theta + e) - potential_energy(params, load, theta - e))
                     / (2 * eps) for e in np.eye(params.n_joints) * eps])
    tau = joint_torques(params, load, theta)
    np.testing.assert_allclose(tau, grad, atol=1e-6 * max(1e-6, np.max(np.abs(tau))))
    H = joint_torque_jacobian(params, load, theta)
    np.testing.assert_allclose(H, H.T, atol=1e-12 * max(1e-12, np.max(np.abs(H))))     # conservative


def test_a_tip_moment_has_no_potential(experiment_robot):
    load = make_load(experiment_robot, [1, 1, 1, 2], tip_moment=[0.0, 0.001, 0.0])
    with pytest.raises(InputError, match="no potential"):
        potential_energy(experiment_robot, load, np.zeros(experiment_robot.n_joints))


@SETTINGS
@given(robots(), tension_sets, quaternions, vectors, moments, st.sampled_from([0.0, 0.2]), st.integers(0, 2**32 - 1))
def test_joint_equations_with_tip_loads_are_the_wrench_balance(params, tensions, q, force, moment, mu, seed):
    base = make_load(params, tensions, q, tip_force=force, tip_moment=moment)
    load = Load(base.tensions, base.gravity, mu, base.tip_force, base.tip_moment)
    theta = np.random.default_rng(seed).uniform(-1.2, 1.2, params.n_joints)
    theta[np.abs(theta) < 1e-3] = 0.01
    scale = torque_scale(params, load)
    eq = JointEquations(params, load.tensions, load.gravity, mu, load.tip_force, load.tip_moment)
    terms = eq.residual(theta)
    np.testing.assert_allclose(terms.tau, joint_axis_moments(params, load, theta), rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(terms.tau, joint_torques(params, load, theta), rtol=0, atol=0)
    np.testing.assert_allclose(eq.jacobian(terms, theta), joint_torque_jacobian(params, load, theta), rtol=0, atol=0)
    tile = lambda v: np.tile(v, (2, 1))                       # noqa: E731
    batch = JointEquations(params, tile(load.tensions), tile(load.gravity), mu, tile(load.tip_force),
                           tile(load.tip_moment))
    thetas = np.stack([theta, -0.5 * theta])
    bt = batch.residual(thetas)
    for i in range(2):
        single = eq.residual(thetas[i])
        np.testing.assert_allclose(bt.tau[i], single.tau, rtol=0, atol=1e-14 * scale)
        np.testing.assert_allclose(batch.jacobian(bt, thetas)[i], eq.jacobian(single, thetas[i]), rtol=0,
                                   atol=1e-14 * scale)


def test_both_solvers_agree_and_balance_every_link_under_tip_loads(experiment_robot):
    rng = np.random.default_rng(12)
    for _ in range(25):
        load = make_load(experiment_robot, rng.uniform(0.5, 6.0, 4), rng.normal(size=4),
                         tip_force=rng.uniform(-0.1, 0.1, 3), tip_moment=rng.uniform(-0.003, 0.003, 3))
        a, b = solve(experiment_robot, load), solve(experiment_robot, load, SolverOptions(solver="gauss_seidel"))
        assert a.converged and b.converged, (a.message, b.message)
        np.testing.assert_allclose(a.theta, b.theta, atol=1e-9)
        forces, moments_ = link_wrench_residuals(experiment_robot, load, a.theta)   # independent 3-D balance
        assert np.max(np.abs(forces)) < 1e-12 and np.max(np.abs(moments_)) < 1e-12


@pytest.mark.parametrize("solver", ["newton", "gauss_seidel"])
@pytest.mark.parametrize("q", [(0, 0, 0, 1), (1, 0, 0, 0), (0.3, 0.2, 0.1, 0.9), (0.7071, 0, 0, 0.7071)])
def test_a_tip_mass_and_its_weight_as_a_force_are_the_same_load(experiment_robot, solver, q):
    m = 0.01
    heavy = experiment_robot.replace(tip_mass=m)
    weight = m * gravity_in_base(np.asarray(q) / np.linalg.norm(q), experiment_robot.gravity)
    a = solve(heavy, make_load(heavy, [1.0, 1.0, 1.0, 2.0], q), SolverOptions(solver=solver))
    b = solve(experiment_robot, make_load(experiment_robot, [1.0, 1.0, 1.0, 2.0], q, tip_force=weight), SolverOptions(solver=solver))
    assert a.converged and b.converged, (a.message, b.message)
    np.testing.assert_allclose(a.theta, b.theta, atol=1e-9, rtol=0)


def test_the_robots_constant_tip_load_adds_to_the_samples(experiment_robot):
    loaded = experiment_robot.replace(tip_force=(0.02, -0.01, 0.0), tip_moment=(0.0, 0.0, 0.001))
    a = solve(loaded, make_load(loaded, [1, 2, 1, 2], tip_force=[0.01, 0.0, 0.0]))
    b = solve(experiment_robot, make_load(experiment_robot, [1, 2, 1, 2], tip_force=[0.03, -0.01, 0.0],
                                          tip_moment=[0.0, 0.0, 0.001]))
    np.testing.assert_allclose(a.theta, b.theta, atol=1e-12)
    batch = solve_batch(loaded, [[1, 2, 1, 2]], [[0, 0, -9.8]], tip_force=[[0.01, 0.0, 0.0]])
    np.testing.assert_allclose(batch.theta[0], a.theta, atol=1e-12)


@pytest.mark.parametrize("bad, words", [((0.1, 0.2), "3 values"), ((0.1, math.nan, 0.0), "finite"),
                                        ("abc", "real number")])
def test_bad_tip_loads_are_named(experiment_robot, bad, words):
    with pytest.raises(ParameterError, match=words):
        experiment_robot.replace(tip_force=bad)
    with pytest.raises(InputError):
        make_load(experiment_robot, [1, 1, 1, 1], tip_force=bad if not isinstance(bad, str) else [1.0, 2.0])


def _tip(params, T, q, force):
    res = solve(params, make_load(params, T, q, tip_force=force))
    assert res.converged
    return chain_frames(params, res.theta).tip


@pytest.mark.parametrize("case", [([0.98, 0.98, 0.98, 1.96], (0, 0, 0, 1), None),     # Table 3, experiment 1
                                  ([1.0, 2.0, 0.5, 3.0], (0.3, 0.1, 0.0, 0.95), None),
                                  ([2.0, 1.0, 3.0, 1.5], (1, 0, 0, 0), [0.02, -0.03, 0.01]),
                                  ([1.5, 1.5, 1.5, 1.5], (0, 0, 0, 1), None)])        # straight
def test_compliance_matches_finite_differences_of_equilibria(experiment_robot, case):
    T, q, force = case
    p = experiment_robot
    load = make_load(p, T, q, tip_force=force)
    res = solve(p, load)
    C = tip_compliance(p, load, res.theta)
    h = 1e-5
    F0 = np.zeros(3) if force is None else np.asarray(force)
    C_fd = np.column_stack([(_tip(p, T, q, F0 + h * e) - _tip(p, T, q, F0 - h * e)) / (2 * h) for e in np.eye(3)])
    assert np.max(np.abs(C - C_fd)) <= 0.01 * np.max(np.abs(C))            # within 1 %
    np.testing.assert_allclose(C, C.T, rtol=0, atol=1e-12 * np.max(np.abs(C)))
    assert np.linalg.eigvalsh(C).min() >= -1e-12 * np.max(np.abs(C))       # positive semidefinite
    pc = principal_compliance(C)
    assert np.all(np.diff(pc.compliance) <= 0) and pc.asymmetry < 1e-12


def test_a_straight_robot_is_rigid_along_its_axis(experiment_robot):
    load = make_load(experiment_robot, [1.5] * 4, gravity=False)
    pc = principal_compliance(tip_compliance(experiment_robot, load, np.zeros(experiment_robot.n_joints)))
    assert pc.rigid.tolist() == [False, False, True] and math.isinf(pc.stiffness[2])
    assert abs(pc.directions[2, 2]) == pytest.approx(1.0)                 # the rigid direction is z
    assert np.all(np.isfinite(pc.stiffness[:2]))


def test_at_an_unstable_equilibrium_the_direction_that_gives_way_is_not_rigid(experiment_robot):
    """Standing straight up on equal 1 N tensions the 12-link robot is an unstable equilibrium: its compliance has
    a negative eigenvalue, the direction in which it buckles (a negative stiffness), reported as it is; only the
    axis it cannot stretch along is rigid."""
    p = experiment_robot
    load = make_load(p, [1.0] * 4, (0.0, 0.0, 0.0, 1.0))
    theta = np.zeros(p.n_joints)                                       # straight: an equilibrium by symmetry
    assert np.linalg.eigvalsh(joint_torque_jacobian(p, load, theta)).min() < 0.0      # unstable
    pc = principal_compliance(tip_compliance(p, load, theta))
    gives = pc.compliance < -1e-6 * np.max(np.abs(pc.compliance))
    assert gives.any() and not pc.rigid[gives].any() and np.all(pc.stiffness[gives] < 0.0)
    assert pc.rigid.sum() == 1 and abs(pc.directions[2, pc.rigid][0]) == pytest.approx(1.0)   # z, the axis


def test_with_friction_the_compliance_is_the_force_balance_not_symmetric(experiment_robot):
    p, T, q = experiment_robot, [1.0, 2.0, 0.5, 3.0], (0.3, 0.1, 0.0, 0.95)
    base = make_load(p, T, q)
    mu = 0.3

    def tip(force):
        res = solve(p, Load(base.tensions, base.gravity, mu, np.asarray(force)))
        return chain_frames(p, res.theta).tip

    theta = solve(p, Load(base.tensions, base.gravity, mu)).theta
    C = tip_compliance(p, Load(base.tensions, base.gravity, mu), theta)
    h = 1e-5
    C_fd = np.column_stack([(tip(h * e) - tip(-h * e)) / (2 * h) for e in np.eye(3)])
    assert np.max(np.abs(C - C_fd)) <= 0.01 * np.max(np.abs(C))
    assert principal_compliance(C).asymmetry > 1e-6


def test_pretension_stiffens_the_tip_at_a_fixed_bending(experiment_robot):
    p = experiment_robot
    T = [2.0, 2.0, 2.0, 4.0]
    assert opposing_pairs(p) == [(0, 2), (1, 3)]
    sweep = pretension_sweep(p, T, (0, 0, 0, 1), np.linspace(0.0, 6.0, 5))
    assert sweep.feasible.all() and set(sweep.status) == {LevelStatus.HELD}
    np.testing.assert_allclose(sweep.tensions[0], T)
    np.testing.assert_allclose(sweep.tip[:, :2], np.tile(sweep.tip[0, :2], (5, 1)), atol=1e-9)   # bending held
    np.testing.assert_allclose(sweep.tensions[:, 0] - sweep.tensions[0, 0], sweep.levels)       # pair (1, 3)
    soft = np.array([pc.compliance[0] for pc in sweep.principal])
    assert np.all(np.diff(soft) < 0)                                       # stiffer with every level
    for k in range(5):                                                     # the compliance of the held shape
        load = make_load(p, sweep.tensions[k])
        np.testing.assert_allclose(sweep.compliance[k], tip_compliance(p, load, sweep.theta[k]), rtol=1e-12)
    # Table 3, experiment 1 sags under gravity: holding that sag at a higher pretension needs
    # cable 2 to push; a negative level needs cables 1 and 3 to push
    sag = pretension_sweep(p, [0.98, 0.98, 0.98, 1.96], (0, 0, 0, 1), [-1.0, 0.0, 3.0])
    assert sag.status == (LevelStatus.NEEDS_PUSH, LevelStatus.HELD, LevelStatus.NEEDS_PUSH)
    assert np.isnan(sag.tensions[[0, 2]]).all() and sag.principal[0] is None


def test_without_gravity_the_held_bending_is_the_cable_only_bending(experiment_robot):
    p = experiment_robot
    sweep = pretension_sweep(p, [1.0, 1.5, 0.5, 2.0], (0, 0, 0, 1), [0.0, 2.0], gravity=False)
    assert sweep.feasible.all()
    np.testing.assert_allclose(no_gravity_angles(p, sweep.tensions[1]), no_gravity_angles(p, sweep.tensions[0]),
                               atol=1e-8)


def _hidden_force_data(params, n, seed, sigma_tip, sigma_theta):
    rng = np.random.default_rng(seed)
    T = rng.uniform(0.5, 3.0, (n, params.n_cables))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    g = gravity_in_base(q, params.gravity)
    F = rng.uniform(-0.1, 0.1, (n, 3))
    res = solve_batch(params, T, g, tip_force=F)
    ok = res.converged & ~res.unstable
    tip = chain_frames(params, res.theta[ok]).tip
    return (T[ok], g[ok], F[ok], tip + sigma_tip * rng.normal(size=tip.shape),
            res.theta[ok] + sigma_theta * rng.normal(size=res.theta[ok].shape))


@pytest.mark.parametrize("channels", ["tip_and_angles", "angles"])
def test_estimated_forces_are_consistent_with_their_covariance(experiment_robot, channels):
    """Hidden forces up to 0.1 N, tip noise 0.3 mm, angles 0.3 deg, 5 seeds x 60 samples: the
    Mahalanobis distances follow chi^2 with 3 degrees of freedom."""
    s_tip, s_th = 3e-4, math.radians(0.3)
    d2, best = [], []
    for seed in range(5):
        T, g, F, tips, thetas = _hidden_force_data(experiment_robot, 60, seed, s_tip, s_th)
        if channels == "angles":
            tips = np.full_like(tips, np.nan)
        est = estimate_tip_forces(experiment_robot, T, g, tips, thetas, sigma_tip=s_tip, sigma_theta=s_th)
        assert est.converged.mean() >= 0.98
        c = est.converged
        err = est.force[c] - F[c]
        d2.extend(np.einsum("ni,nij,nj->n", err, np.linalg.inv(est.covariance[c]), err))
        best.extend(np.sqrt(np.linalg.eigvalsh(est.covariance[c])[:, 0]))
    d2 = np.asarray(d2)
    # chi^2_3: median 2.366 (its sampling sd over ~300 samples is about 0.15), 95 % below 7.815 and
    # 99 % below 11.34. The linearised covariance is a little optimistic in the far tail (over 1200
    # samples 93.6 % fell below 7.815), so the tail bounds leave room for that, not for a wrong scale.
    assert 1.9 < np.median(d2) < 2.9, np.median(d2)
    assert 0.90 < np.mean(d2 < 7.815) < 0.985
    assert np.mean(d2 < 11.34) > 0.96
    assert np.median(best) < 0.005                                          # best direction: a few mN


def test_force_estimation_needs_three_values_and_the_noise(experiment_robot):
    p = experiment_robot
    T, g = np.ones((1, 4)), np.array([[0.0, 0.0, -9.8]])
    two = np.full((1, p.n_joints), np.nan)
    two[0, :2] = 0.1
    with pytest.raises(InputError, match="at least 3"):
        estimate_tip_forces(p, T, g, np.full((1, 3), np.nan), two, sigma_theta=0.01)
    with pytest.raises(InputError, match="sigma_tip"):
        estimate_tip_forces(p, T, g, np.zeros((1, 3)), np.full((1, p.n_joints), np.nan))
    with pytest.raises(InputError, match="sigma_theta"):
        estimate_tip_forces(p, T, g, np.zeros((1, 3)), np.zeros((1, p.n_joints)), sigma_tip=1e-3, sigma_theta=-1.0)

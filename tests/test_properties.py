"""Property tests of the model and both solvers (hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from snake_statics_core import (RobotParams, SolverOptions, chain_frames, joint_torque_jacobian, joint_torques, make_load,
                                potential_energy, solve)
from snake_statics_core.model.loads import torque_scale
from snake_statics_core.model.geometry import axis_rotation, matrix_to_quaternion, quaternion_to_matrix

from .wrench_balance import joint_axis_moments, link_wrench_residuals

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def robots(draw):
    R = draw(st.floats(0.004, 0.03))
    r = R * draw(st.floats(0.2, 0.75))
    L = draw(st.floats(0.008, 0.03))
    # keep the link thick enough at every cable (RobotParams checks it)
    L = max(L, 2 * R - 2 * math.sqrt(R * R - r * r) + 0.002)
    return RobotParams(
        n_links=draw(st.integers(2, 14)), link_length=L, contact_radius=R, cable_radius=r,
        orientation_angle=draw(st.sampled_from([0.0, math.pi / 2, draw(st.floats(-1.5, 1.5))])),
        link_mass=draw(st.floats(0.0, 0.01)), base_offset=draw(st.floats(0.0, 0.02)),
        tip_offset=draw(st.floats(0.0, 0.01)), tip_mass=draw(st.sampled_from([0.0, 0.002])))


quaternions = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 0.1)
tension_sets = st.lists(st.floats(0.0, 8.0), min_size=4, max_size=4)


@SETTINGS
@given(robots(), tension_sets, quaternions, st.sampled_from(["newton", "gauss_seidel"]))
def test_solution_balances_every_link_or_is_reported(params, tensions, q, solver):
    load = make_load(params, tensions, q)
    res = solve(params, load, SolverOptions(solver=solver))
    assert isinstance(res.converged, bool) and res.message
    if not res.converged:
        return                                   # reported, not returned as a result
    assert np.all(np.isfinite(res.theta)) and np.all(np.abs(res.theta) < math.pi / 2)
    forces, moments = link_wrench_residuals(params, load, res.theta)
    assert np.max(np.abs(forces)) <= 1e-9 * max(1.0, sum(tensions))
    # <=: with a denormal tension (5e-324 N) and no mass the scale underflows to 0 and so does the residual
    assert np.max(np.abs(moments)) <= 1e-8 * torque_scale(params, load)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robots(), tension_sets, quaternions)
def test_two_solvers_agree(params, tensions, q):
    load = make_load(params, tensions, q)
    a = solve(params, load, SolverOptions(solver="newton"))
    b = solve(params, load, SolverOptions(solver="gauss_seidel", omega=1.0))
    if a.converged and b.converged and not np.allclose(a.theta, b.theta, atol=1e-9, rtol=0):
        # A heavy, slack robot can have several equilibria (it may fall to either
        # side); then each solver's answer must still be one, and they are far apart
        # (a near miss would be imprecision, not another equilibrium).
        assert np.max(np.abs(a.theta - b.theta)) > 1e-3
        for res in (a, b):
            assert np.max(np.abs(joint_torques(params, load, res.theta))) < 1e-9 * max(1.0, sum(tensions))


@pytest.mark.parametrize("robot", ["sim_spatial_steel", "sim_planar_titanium", "experiment_12link"])
def test_two_solvers_agree_on_random_realistic_loads(robot):
    """Tensions of the paper's order (0.5-9 N), any base orientation: one equilibrium, both find it."""
    from snake_statics_core.io import load_robot_params
    from .conftest import config
    params = load_robot_params(config(robot))
    rng = np.random.default_rng(20231)
    for _ in range(100):
        T = rng.uniform(0.5, 9.0, 4)
        q = rng.normal(size=4)
        load = make_load(params, T, q)
        a = solve(params, load, SolverOptions(solver="newton"))
        b = solve(params, load, SolverOptions(solver="gauss_seidel"))
        assert a.converged and b.converged, (T, q, a.message, b.message)
        np.testing.assert_allclose(a.theta, b.theta, atol=1e-9, rtol=0)


@SETTINGS
@given(robots(), tension_sets, quaternions, st.floats(-math.pi, math.pi))
def test_turning_the_base_about_the_world_vertical_changes_nothing(params, tensions, q, yaw):
    q = np.asarray(q) / np.linalg.norm(q)
    R_yaw = axis_rotation(np.array([0.0, 0.0, 1.0]), yaw)
    q_turned = matrix_to_quaternion(R_yaw @ quaternion_to_matrix(q))
    a = solve(params, make_load(params, tensions, q))
    b = solve(params, make_load(params, tensions, q_turned))
    assert a.converged == b.converged
    if a.converged:
        np.testing.assert_allclose(a.theta, b.theta, atol=1e-9)


@SETTINGS
@given(robots(), st.floats(0.01, 10.0), st.sampled_from(["newton", "gauss_seidel"]))
def test_equal_tensions_without_gravity_give_a_straight_robot(params, t, solver):
    res = solve(params, make_load(params, [t] * 4, gravity=False), SolverOptions(solver=solver))
    assert res.converged
    np.testing.assert_allclose(res.theta, 0.0, atol=1e-12)
    frames = chain_frames(params, res.theta)
    height = params.base_offset + params.n_links * params.link_length + params.tip_offset
    np.testing.assert_allclose(frames.tip, [0.0, 0.0, height], atol=1e-12)


@SETTINGS
@given(robots(), tension_sets, quaternions, st.integers(0, 2**32 - 1))
def test_analytic_jacobian_and_gradient_match_finite_differences(params, tensions, q, seed):
    load = make_load(params, tensions, q)
    theta = np.random.default_rng(seed).uniform(-1.2, 1.2, params.n_joints)
    eps = 1e-6
    eye = np.eye(params.n_joints) * eps
    H = joint_torque_jacobian(params, load, theta)
    H_fd = np.array([(joint_torques(params, load, theta + e) - joint_torques(params, load, theta - e)) / (2 * eps)
                     for e in eye]).T
    scale = max(1e-6, np.max(np.abs(H)))
    np.testing.assert_allclose(H, H_fd, atol=1e-6 * scale)
    grad_fd = np.array([(potential_energy(params, load, theta + e) - potential_energy(params, load, theta - e))
                        / (2 * eps) for e in eye])
    tau = joint_torques(params, load, theta)
    np.testing.assert_allclose(tau, grad_fd, atol=1e-6 * max(1e-6, np.max(np.abs(tau))))


def test_residual_of_a_perturbed_solution_is_not_zero(experiment_robot):
    """The wrench check is not vacuous: off the equilibrium it reports the imbalance."""
    load = make_load(experiment_robot, [0.98, 0.98, 0.98, 1.96])
    res = solve(experiment_robot, load)
    _, moments = link_wrench_residuals(experiment_robot, load, res.theta + 0.01)
    assert np.max(np.abs(moments)) > 1e-4


def test_batch_agrees_with_single_solves(experiment_robot):
    from snake_statics_core import gravity_in_base, solve_batch
    rng = np.random.default_rng(7)
    T = rng.uniform(0.5, 6.0, (40, 4))
    q = rng.normal(size=(40, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    batch = solve_batch(experiment_robot, T, gravity_in_base(q, 9.8))
    assert batch.converged.all()
    for i in range(0, 40, 7):
        single = solve(experiment_robot, make_load(experiment_robot, T[i], q[i]))
        np.testing.assert_allclose(batch.theta[i], single.theta, atol=1e-12)


@pytest.mark.parametrize("solver", ["newton", "gauss_seidel"])
def test_no_equilibrium_is_reported_not_returned(experiment_robot, solver):
    # a ground-mounted robot with almost no tension collapses: no equilibrium in (-pi/2, pi/2)
    res = solve(experiment_robot, make_load(experiment_robot, [0.01, 0.0, 0.0, 0.0]), SolverOptions(solver=solver))
    assert not res.converged
    assert "no equilibrium" in res.message


@pytest.mark.parametrize("solver", ["newton", "gauss_seidel"])
def test_no_tension_no_gravity_is_undetermined(experiment_robot, solver):
    res = solve(experiment_robot, make_load(experiment_robot, [0.0] * 4, gravity=False), SolverOptions(solver=solver))
    assert not res.converged and "undetermined" in res.message


@pytest.mark.parametrize("solver", ["newton", "gauss_seidel"])
def test_hanging_robot_without_tension_is_straight(experiment_robot, solver):
    res = solve(experiment_robot, make_load(experiment_robot, [0.0] * 4, (1.0, 0.0, 0.0, 0.0)), SolverOptions(solver=solver))
    assert res.converged
    np.testing.assert_allclose(res.theta, 0.0, atol=1e-12)
    if solver == "newton":       # with R > L/2 the untensioned hanging chain is unstable: say so
        assert "unstable" in res.message


@SETTINGS
@given(robots(), tension_sets, quaternions, st.floats(0.01, 0.5), st.integers(0, 2**32 - 1))
def test_friction_jacobian_matches_finite_differences(params, tensions, q, mu, seed):
    from snake_statics_core import Load
    base = make_load(params, tensions, q)
    load = Load(base.tensions, base.gravity, mu)
    theta = np.random.default_rng(seed).uniform(-1.2, 1.2, params.n_joints)
    theta[np.abs(theta) < 1e-3] = 0.01              # |theta| has a kink at 0
    eps = 1e-7
    H = joint_torque_jacobian(params, load, theta)
    H_fd = np.array([(joint_torques(params, load, theta + e) - joint_torques(params, load, theta - e)) / (2 * eps)
                     for e in np.eye(params.n_joints) * eps]).T
    np.testing.assert_allclose(H, H_fd, atol=1e-6 * max(1e-6, np.max(np.abs(H))))


@pytest.mark.parametrize("mu", [0.05, 0.3])
def test_friction_solvers_agree_and_balance(experiment_robot, mu):
    from snake_statics_core import Load
    rng = np.random.default_rng(5)
    for _ in range(20):
        base = make_load(experiment_robot, rng.uniform(0.5, 6.0, 4), rng.normal(size=4))
        load = Load(base.tensions, base.gravity, mu)
        a, b = solve(experiment_robot, load), solve(experiment_robot, load, SolverOptions(solver="gauss_seidel"))
        assert a.converged and b.converged, (a.message, b.message)
        np.testing.assert_allclose(a.theta, b.theta, atol=1e-9)
        _, moments = link_wrench_residuals(experiment_robot, load, a.theta)
        assert np.max(np.abs(moments)) < 1e-10
    # Without gravity each joint balances its own cables, and friction scales them all
    # alike: the shape is unchanged. With gravity the distal joints are softer.
    for gravity, same in ((False, True), (True, False)):
        base = make_load(experiment_robot, [0.98, 0.98, 0.98, 3.0], gravity=gravity)
        free = solve(experiment_robot, base).theta
        rough = solve(experiment_robot, Load(base.tensions, base.gravity, mu)).theta
        assert np.allclose(free, rough, atol=1e-12) == same


@SETTINGS
@given(robots(), tension_sets, quaternions, st.sampled_from([0.0, 0.2]), st.integers(0, 2**32 - 1))
def test_joint_equations_are_the_wrench_balance(params, tensions, q, mu, seed):
    """The one model's residual equals minus the moment about each rolling axis of every load distal of
    it, computed from 3-D vectors by the independent wrench balance (at any angles, not only at an
    equilibrium), for one sample and as a batch, and the Jacobian matches its own finite differences."""
    from snake_statics_core import Load
    from snake_statics_core.model.equations import JointEquations
    base = make_load(params, tensions, q)
    load = Load(base.tensions, base.gravity, mu)
    theta = np.random.default_rng(seed).uniform(-1.2, 1.2, params.n_joints)
    theta[np.abs(theta) < 1e-3] = 0.01              # friction: |theta| has a kink at 0
    equations = JointEquations(params, load.tensions, load.gravity, mu)
    # (+ the least normal double: with subnormal masses, 5e-324 kg, the scale underflows to 0 while the oracle and
    # the engine round their last subnormal bit apart)
    scale = torque_scale(params, load) + np.finfo(float).tiny
    terms = equations.residual(theta)
    np.testing.assert_allclose(terms.tau, joint_axis_moments(params, load, theta), rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(terms.tau, joint_torques(params, load, theta), rtol=0, atol=0)
    H = equations.jacobian(terms, theta)
    np.testing.assert_allclose(H, joint_torque_jacobian(params, load, theta), rtol=0, atol=0)
    batch = JointEquations(params, np.tile(load.tensions, (3, 1)), np.tile(load.gravity, (3, 1)), mu)
    thetas = np.stack([theta, 0.5 * theta, -theta])
    batch_terms = batch.residual(thetas)
    for i in range(3):
        single = equations.residual(thetas[i])
        np.testing.assert_allclose(batch_terms.tau[i], single.tau, rtol=0, atol=1e-14 * scale)
        np.testing.assert_allclose(batch.jacobian(batch_terms, thetas)[i], equations.jacobian(single, thetas[i]),
                                   rtol=0, atol=1e-14 * scale)
    eps = 1e-7
    H_fd = np.array([(equations.residual(theta + e).tau - equations.residual(theta - e).tau) / (2 * eps)
                     for e in np.eye(params.n_joints) * eps]).T
    np.testing.assert_allclose(H, H_fd, atol=1e-6 * max(1e-6, np.max(np.abs(H))))

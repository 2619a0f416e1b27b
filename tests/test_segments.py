"""Robots of several segments (docs/CONVENTIONS.md, "Segments"), held to the independent model.

tests/independent_statics.py shares no code with the product: it builds the chain from rotation matrices and
finds equilibria by minimising the potential with scipy. Here random robots of 2-3 segments of 3-8 links,
each segment with its own bending planes, per-cable radii and per-link masses, at any base orientation, are
solved by the product and looked up in the oracle; the one-segment keys and their lists give the same robot
bit for bit; the paper's solver agrees with Newton's; the compliance is the finite difference of the tip.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from snake_statics_core.analysis.compliance import opposing_pairs, tip_compliance
from snake_statics_core.diagnosis.effects import effect
from snake_statics_core.errors import ParameterError
from snake_statics_core.io.config import load_robot_params
from snake_statics_core.model.equations import JointEquations
from snake_statics_core.model.kinematics import chain_frames
from snake_statics_core.model.loads import make_load, potential_energy
from snake_statics_core.model.params import RobotParams
from snake_statics_core.solvers import DEFAULT_OPTIONS, solve, solve_batch

from . import independent_statics as oracle
from .conftest import config


def random_keys(rng: np.random.Generator) -> dict:
    """The parameter-file keys of a random robot of 2-3 segments of 3-8 links: four cables per segment (a
    quarter turn apart, each segment's turned), each cable its own radius, each link its own mass."""
    count = int(rng.integers(2, 4))
    links = [int(rng.integers(3, 9)) for _ in range(count)]
    angles, ends = [], []
    for s in range(count):
        turn = rng.uniform(0.0, math.pi / 2)
        angles += [turn + q * math.pi / 2 for q in range(4)]
        ends += [s + 1] * 4
    n = sum(links)
    return dict(n_links=n, link_length=0.012, contact_radius=0.006, segment_links=links,
                segment_orientation_angle=[float(a) for a in rng.uniform(-1.5, 1.5, count)],
                cable_angles=[float(a) for a in angles], cable_radii=[float(r) for r in rng.uniform(2e-3, 4e-3, 4 * count)],
                cable_segment=ends, link_masses=[float(m) for m in rng.uniform(1e-3, 1e-2, n - 1)],
                tip_mass=float(rng.uniform(0.0, 5e-3)), gravity=9.8)


def product(keys: dict) -> RobotParams:
    return RobotParams(**{k: tuple(v) if isinstance(v, list) else v for k, v in keys.items()})


def random_orientation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


@pytest.mark.parametrize("seed", range(12))
def test_equilibria_of_random_segmented_robots_are_the_independent_models(seed):
    rng = np.random.default_rng(seed)
    keys = random_keys(rng)
    p, rob = product(keys), oracle.robot(**keys)
    T = rng.uniform(0.5, 8.0, p.n_cables)
    q = random_orientation(rng)
    res = solve(p, make_load(p, T, q))
    assert res.converged, res.message
    # the product's equilibrium is one of the oracle's (started there, the oracle's own descent stays)
    found = oracle.equilibria(rob, T, q, starts=("no_gravity", "zero", res.theta))
    assert found, "the oracle finds no stable equilibrium"
    gap = min(float(np.max(np.abs(e.theta - res.theta))) for e in found)
    assert gap < 1e-8, gap
    nearest = min(found, key=lambda e: float(np.max(np.abs(e.theta - res.theta))))
    np.testing.assert_allclose(chain_frames(p, res.theta).tip, nearest.tip_position, rtol=0, atol=1e-10)


@pytest.mark.parametrize("seed", range(6))
def test_frames_and_potential_of_random_segmented_robots_are_the_independent_models(seed):
    rng = np.random.default_rng(100 + seed)
    keys = random_keys(rng)
    p, rob = product(keys), oracle.robot(**keys)
    T = rng.uniform(0.0, 8.0, p.n_cables)
    q = random_orientation(rng)
    load = make_load(p, T, q)
    for _ in range(5):
        theta = rng.uniform(-1.2, 1.2, p.n_joints)
        centres, rotations = oracle.link_frames(rob, theta)
        frames = chain_frames(p, theta)
        np.testing.assert_allclose(frames.positions, centres, rtol=0, atol=1e-14)
        np.testing.assert_allclose(frames.rotations, rotations, rtol=0, atol=1e-13)
        # the potential is defined up to a constant: compare differences between two shapes
        other = rng.uniform(-1.2, 1.2, p.n_joints)
        mine = float(potential_energy(p, load, theta) - potential_energy(p, load, other))
        theirs = float(oracle.potential(rob, theta, T, q) - oracle.potential(rob, other, T, q))
        assert abs(mine - theirs) <= 1e-12 * max(1.0, abs(theirs)), (mine, theirs)


def test_a_cable_pulls_on_no_joint_beyond_the_link_it_ends_on():
    p = load_robot_params(config("two_segment_12link"))
    assert p.crossed == (5, 5, 5, 5, 11, 11, 11, 11)
    eq = JointEquations.from_load(p, make_load(p, np.zeros(8), gravity=False))
    theta = np.random.default_rng(3).uniform(-0.8, 0.8, p.n_joints)
    base = eq.residual(theta).tau.copy()
    for j in range(8):
        T = np.zeros(8)
        T[j] = 2.0
        tau = JointEquations.from_load(p, make_load(p, T, gravity=False)).residual(theta).tau - base
        assert np.all(tau[p.crossed[j]:] == 0.0), (j, tau)
        assert np.any(tau[:p.crossed[j]] != 0.0), (j, tau)


def test_the_one_segment_keys_and_their_lists_are_the_same_robot_bit_for_bit(experiment_robot):
    p = experiment_robot
    listed = RobotParams(n_links=12, link_length=p.link_length, contact_radius=p.contact_radius,
                         cable_radii=(p.cable_radius,) * 4, segment_links=(12,),
                         segment_orientation_angle=(p.orientation_angle,), cable_segment=(1, 1, 1, 1),
                         link_masses=(p.link_mass,) * 11, base_offset=p.base_offset, tip_offset=p.tip_offset)
    assert listed == p
    for name in ("joint_axes", "bend_directions", "hole_offsets", "hole_heights", "masses"):
        assert np.array_equal(getattr(listed, name), getattr(p, name)), name
    rng = np.random.default_rng(0)
    T, q = rng.uniform(0.5, 5.0, (64, 4)), np.tile([0.0, 0.0, 0.0, 1.0], (64, 1))
    g = np.tile([0.0, 0.0, -9.8], (64, 1))
    a, b = solve_batch(p, T, g), solve_batch(listed, T, g)
    assert np.array_equal(a.theta, b.theta) and np.array_equal(a.iterations, b.iterations)


def test_the_papers_solver_agrees_with_newtons_on_segmented_robots():
    gs = dataclasses.replace(DEFAULT_OPTIONS, solver="gauss_seidel", tolerance=1e-12, max_iterations=5000)
    agreed = 0
    for seed in range(10):
        rng = np.random.default_rng(200 + seed)
        p = product(random_keys(rng))
        load = make_load(p, rng.uniform(0.5, 6.0, p.n_cables), random_orientation(rng))
        a, b = solve(p, load), solve(p, load, gs)
        assert a.converged, a.message
        if not b.converged:                 # Gauss-Seidel may stall where Newton does not; it says so
            continue
        # an equilibrium of the same equations: Newton started there stays (under gravity at a random
        # mounting the robot can have several, and the two may reach different ones)
        again = solve(p, load, theta0=b.theta)
        np.testing.assert_allclose(again.theta, b.theta, rtol=0, atol=1e-9)
        agreed += bool(np.max(np.abs(b.theta - a.theta)) < 1e-9)
    assert agreed >= 6, agreed


def test_the_compliance_of_a_segmented_robot_is_the_finite_difference_of_its_tip():
    p = load_robot_params(config("two_segment_12link"))
    T = np.array([0.5, 0.5, 0.5, 3.0, 0.5, 2.5, 0.5, 0.5])
    q = np.array([0.0, 0.0, 0.0, 1.0])
    res = solve(p, make_load(p, T, q))
    C = tip_compliance(p, make_load(p, T, q), res.theta)
    step = 1e-4                                                     # [N]
    fd = np.zeros((3, 3))
    for b in range(3):
        f = np.zeros(3)
        f[b] = step
        plus = solve(p, make_load(p, T, q, tip_force=f), theta0=res.theta)
        minus = solve(p, make_load(p, T, q, tip_force=-f), theta0=res.theta)
        fd[:, b] = (chain_frames(p, plus.theta).tip - chain_frames(p, minus.theta).tip) / (2 * step)
    assert np.linalg.norm(C - fd) <= 0.01 * np.linalg.norm(fd), (C, fd)


def test_the_antagonistic_pairs_are_within_a_segment():
    p = load_robot_params(config("two_segment_12link"))
    assert opposing_pairs(p) == [(0, 2), (1, 3), (4, 6), (5, 7)]


def test_common_values_follow_their_lists_and_a_change_is_refused_where_they_differ():
    p = load_robot_params(config("two_segment_12link"))
    assert p.cable_radius == 0.0075 and p.orientation_angle == math.pi / 2 and p.link_mass is None
    assert p.masses[0] == 0.0 and p.masses[1] == 0.0038 and p.masses[-1] == 0.0026
    turned = p.replace(orientation_angle=1.2)                  # a common alpha changes every segment's
    assert turned.segment_orientation_angle == (1.2, 1.2) and turned.cable_angles == p.cable_angles
    with pytest.raises(ParameterError, match="link_mass: this robot gives link_masses with different values"):
        p.replace(link_mass=0.003)
    heavier = p.replace(link_masses=tuple(2 * m for m in p.link_masses))
    assert heavier.link_mass is None and heavier.masses[-1] == 0.0052
    with pytest.raises(ParameterError, match="cable_angles must list every cable's angle"):
        RobotParams(n_links=6, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
                    orientation_angle=0.0, segment_links=(3, 3), cable_segment=(1, 1, 2, 2))
    # pickled by its parameters: the same robot comes back
    import pickle
    assert pickle.loads(pickle.dumps(p)) == p


def test_the_diagnosis_effects_change_the_segmented_robots_lists():
    p = load_robot_params(config("two_segment_12link"))
    mass = effect("link_mass", p)
    assert mass.nominal[0] == pytest.approx(np.mean(p.link_masses))
    changed = mass.apply(np.array([1.5 * mass.nominal[0]]), p)
    np.testing.assert_allclose(changed.link_masses, 1.5 * np.asarray(p.link_masses), rtol=1e-15)
    alpha = effect("orientation_angle", p)
    assert alpha.labels == ("orientation_angle_1", "orientation_angle_2")
    bent = alpha.apply(np.array([1.5, 1.3]), p)
    assert bent.segment_orientation_angle == (1.5, 1.3) and bent.cable_angles == p.cable_angles
    assert alpha.report(np.array([1.5, 1.3])) == {"orientation_angle": [1.5, 1.3]}
    radius = effect("cable_radius", p)
    assert radius.apply(np.array([0.007]), p).cable_radius == 0.007
    uneven = p.replace(cable_radii=(0.0075,) * 4 + (0.006,) * 4)
    r = effect("cable_radius", uneven)
    assert r.upper[0] < uneven.contact_radius * np.mean(uneven.cable_radii) / 0.0075
    scaled = r.apply(np.array([1.1 * r.nominal[0]]), uneven)
    np.testing.assert_allclose(scaled.cable_radii, 1.1 * np.asarray(uneven.cable_radii), rtol=1e-15)


def test_a_pretension_sweep_of_two_segments_holds_both_segment_ends():
    from snake_statics_core.analysis.compliance import pretension_sweep
    p = load_robot_params(config("two_segment_12link"))
    T = np.array([0.5, 0.5, 0.5, 3.0, 0.5, 2.5, 0.5, 0.5])
    sweep = pretension_sweep(p, T, [0.0, 0.0, 0.0, 1.0], [0.0, 0.5, 1.0])
    assert sweep.feasible.all(), sweep.status
    ends = [chain_frames(p, th) for th in sweep.theta]
    for f in ends[1:]:
        np.testing.assert_allclose(f.positions[5, :2], ends[0].positions[5, :2], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.tip[:2], ends[0].tip[:2], rtol=0, atol=1e-9)
    # raising the pretension stiffens the tip in every direction
    assert np.all(np.diff([np.linalg.eigvalsh(0.5 * (C + C.T)).max() for C in sweep.compliance]) < 0.0)


@pytest.mark.parametrize("name,x", [
    ("link_mass", None),                               # the links 1.5 x heavier than nominal (ratios kept)
    ("orientation_angle", np.array([math.pi / 2, math.pi / 2 - math.radians(8.0)])),   # the distal planes off
])
def test_a_hidden_effect_on_a_segmented_robot_is_found_blind(name, x):
    from snake_statics_core.diagnosis import diagnose

    from .test_diagnosis import noisy, stable_samples
    p = load_robot_params(config("two_segment_12link"))
    if x is None:
        x = np.array([1.5 * np.mean(p.link_masses)])
    rng = np.random.default_rng(11)
    data = noisy(*stable_samples(name, x, p, 30, rng), rng)
    result = diagnose(p, data, seed=11)
    assert result.cause == name, result.summary()
    std = np.sqrt(np.diag(result.fit.covariance))
    assert np.all(np.abs(result.fit.x - x) <= 3.0 * std + 1e-3 * np.max(np.abs(x))), (result.fit.x, x, std)
    # the calibrated file changes the list the robot gives, and reads back as the fitted robot
    from snake_statics_core.app.calibration import calibrated_parameter_file, calibrated_params
    text = calibrated_parameter_file(config("two_segment_12link"), "data.csv", result, what="calibrated")
    fitted = calibrated_params(text, "calibrated")
    assert fitted == effect(name, p).apply(result.fit.x, p)
    assert " link_mass:" not in text and " orientation_angle:" not in text       # the lists alone, as given

"""Inverse statics: the tensions that put the tip on a target, held to the forward model, to an independent
forward model, to KKT and a general-purpose optimiser, to dense forward samples; and the ``inverse`` command."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import minimize

from snake_statics_core import RobotParams, solve_batch
from snake_statics_core.analysis.compliance import tip_compliance
from snake_statics_core.analysis.inverse import (COMMAND_PRECISION, CONDITION_TOLERANCE, REACH_TOLERANCE,
                                                 DescentEnd, InverseOptions, InverseStatus, box_qp,
                                                 command_displacement,
                                                 compliance_range, inverse_problem, solve_inverse,
                                                 solve_inverse_sequence, workspace_sample)
from snake_statics_core.analysis import inverse as inv
from snake_statics_core.errors import InputError
from snake_statics_core.io import load_robot_params
from snake_statics_core.model.loads import Load, base_gravity, true_tensions
from snake_statics_core.model.paper_data import experiment_robot
from snake_statics_core.solvers import SolverOptions

from tests import independent_statics as ind
from .conftest import CEILING, GROUND, WALL, config

ROBOT = experiment_robot()
RANGE = (0.1, 10.0)


def random_orientation(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def forward(params, tensions, gravity):
    """The forward model's tip and largest compliance of commanded ``tensions`` (readings) under gravity."""
    T = true_tensions(params, np.asarray(tensions, dtype=float))[None]
    res = solve_batch(params, T, np.asarray(gravity, dtype=float)[None])
    assert res.converged[0] and not res.unstable[0]
    C = tip_compliance(params, Load(T, np.asarray(gravity)[None], params.mu), res.theta, terms=res.terms())[0]
    return res.tips[0], float(np.linalg.eigvalsh(0.5 * (C + C.T))[-1])


def reached_target(params, prob, rng, lo=0.3, hi=8.0):
    """A target reached by construction: the stable equilibrium's tip of random tensions in range."""
    while True:
        T = rng.uniform(lo, hi, params.n_cables)
        res = solve_batch(params, true_tensions(params, T)[None], prob.gravity[None])
        if res.converged[0] and not res.unstable[0]:
            return res.tips[0], T


# ---- truth: reached targets ---------------------------------------------------------------------------------------
def test_targets_reached_by_construction_are_reached_in_range_under_any_orientation():
    rng = np.random.default_rng(7)
    for k in range(12):
        q = (GROUND, CEILING, WALL)[k % 3] if k < 3 else random_orientation(rng)
        prob = inverse_problem(ROBOT, q, InverseOptions(tension_range=RANGE))
        target, _ = reached_target(ROBOT, prob, rng)
        out = solve_inverse(prob, target)
        assert out.status is InverseStatus.REACHED and out.reachable and out.distance <= REACH_TOLERANCE
        assert np.all(out.tensions >= RANGE[0]) and np.all(out.tensions <= RANGE[1])
        tip, lam = forward(ROBOT, out.tensions, prob.gravity)
        assert np.linalg.norm(tip - target) <= 1e-6
        assert lam == pytest.approx(out.largest_compliance, rel=1e-9)
        assert out.kkt is not None and out.kkt.satisfied
        assert not out.ill_conditioned and out.precision_displacement < CONDITION_TOLERANCE


def test_the_independent_forward_model_puts_the_tip_on_the_target():
    """The returned tensions' equilibrium by the tests' own energy minimisation (no code shared)."""
    rob = ind.robot_from_yaml(config("experiment_12link"))
    rng = np.random.default_rng(3)
    for q in (GROUND, CEILING, tuple(random_orientation(rng))):
        prob = inverse_problem(ROBOT, q, InverseOptions(tension_range=RANGE))
        target, _ = reached_target(ROBOT, prob, rng)
        out = solve_inverse(prob, target)
        found = ind.equilibria(rob, out.tensions, q, starts=("no_gravity", out.theta))
        assert any(np.linalg.norm(e.tip_position - target) <= 1e-6 for e in found), [e.tip_position for e in found]


def test_a_robot_with_more_cables_and_calibrated_load_cells():
    """Six cables (any layout, no opposing pairs assumed), load cells with gain and bias: readings returned."""
    params = RobotParams(n_links=8, link_length=0.012, contact_radius=0.02, cable_radius=0.0075,
                         orientation_angle=math.pi / 2, link_mass=0.0038, base_offset=0.013, tip_offset=0.005,
                         cable_angles=(0.1, 1.2, 2.0, 3.3, 4.1, 5.4),
                         tension_gain=(1.1, 0.9, 1.0, 1.05, 0.95, 1.2), tension_bias=(0.05, -0.02, 0.0, 0.1, 0.0, -0.05))
    rng = np.random.default_rng(11)
    prob = inverse_problem(params, CEILING, InverseOptions(tension_range=(0.2, 8.0)))
    for _ in range(3):
        target, _ = reached_target(params, prob, rng)
        out = solve_inverse(prob, target)
        assert out.reachable and out.kkt.satisfied
        assert np.all(out.tensions >= 0.2 - 1e-12) and np.all(out.tensions <= 8.0 + 1e-12)
        np.testing.assert_allclose(true_tensions(params, out.tensions), out.cable_tensions, rtol=0, atol=1e-12)
        tip, _ = forward(params, out.tensions, prob.gravity)
        assert np.linalg.norm(tip - target) <= 1e-6
        # the objective is the commanded (readings') total: compare with a general-purpose optimiser
        assert out.tensions.sum() <= _slsqp_total(params, prob, target, out.tensions, (0.2, 8.0)) + 1e-6


def _slsqp_total(params, prob, target, x0, bounds):
    """The least total commanded tension scipy's SLSQP finds from ``x0`` (inf where it fails)."""
    def tip(u):
        res = solve_batch(params, true_tensions(params, np.clip(u, *bounds))[None], prob.gravity[None])
        return res.tips[0] if res.converged[0] else np.full(3, 1.0)
    res = minimize(lambda u: u.sum(), np.asarray(x0, dtype=float), jac=lambda u: np.ones_like(u), method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda u: (tip(u) - target) * 1e3}],
                   bounds=[bounds] * len(x0), options={"ftol": 1e-14, "maxiter": 500})
    return float(res.fun) if res.success and np.linalg.norm(tip(res.x) - target) < 1e-8 else math.inf


def test_the_least_total_tension_is_a_minimum_kkt_and_a_general_optimiser_agree():
    rng = np.random.default_rng(5)
    prob = inverse_problem(ROBOT, None, InverseOptions(tension_range=RANGE))
    for _ in range(6):
        target, T0 = reached_target(ROBOT, prob, rng)
        out = solve_inverse(prob, target)
        kkt = out.kkt
        assert kkt.satisfied and kkt.stationarity <= 1e-7 and kkt.end is DescentEnd.KKT
        assert np.all(kkt.bound_multipliers[kkt.at_lower] >= -1e-7)          # raising a floored tension costs
        assert np.all(kkt.bound_multipliers[kkt.at_upper] <= 1e-7)
        # no feasible direction lowers the total: from the generating tensions and from the answer, SLSQP ends no lower
        for x0 in (T0, out.tensions):
            assert out.tensions.sum() <= _slsqp_total(ROBOT, prob, target, x0, RANGE) + 1e-6


def test_a_descent_ended_by_its_iteration_limit_records_the_point_it_returns():
    """The KKT record describes the answer, not the point before the last step: from (0.3, ...) N on the family of
    the issue's target, one iteration lands on the least total (cable 1 at its floor), and the record says so."""
    prob = inverse_problem(ROBOT)
    target = np.array([-0.082, 0.0, 0.1292])
    start = inv._restore(prob, np.array([0.3, 4.75, 2.1, 4.75]), np.array([1, 2, 3]), target, None, iterations=30)
    assert start is not None and start.T[0] == 0.3
    desc = inv._descend(prob, inv._Objective.TOTAL, start, target=target, max_iterations=1)
    assert desc.iterations == 1 and desc.pt.T[0] == pytest.approx(0.1)
    assert desc.kkt.at_lower.tolist() == [True, False, False, False]
    assert desc.kkt.satisfied and desc.kkt.end is DescentEnd.KKT
    two = inv._descend(prob, inv._Objective.TOTAL, start, target=target, max_iterations=2)
    assert two.kkt.stationarity == pytest.approx(desc.kkt.stationarity, abs=1e-12)


def test_the_papers_robot_target_of_the_issue():
    """Ground-mounted, the tip at (-82.0, 0, 129.2) mm: the least total of the one-parameter family with cable 1 at
    the floor, the compliance the same along the family (measured before any code: 11.7-12.4 N, 0.53 m/N)."""
    prob = inverse_problem(ROBOT)
    out = solve_inverse(prob, [-0.082, 0.0, 0.1292])
    assert out.reachable and out.tensions[0] == pytest.approx(0.1)
    assert out.tensions.sum() == pytest.approx(11.70, abs=0.01)
    low, high = compliance_range(prob, out)
    assert low <= out.largest_compliance <= high
    assert low == pytest.approx(0.5357, abs=2e-3) and high == pytest.approx(0.5357, abs=2e-3)


def test_the_compliance_range_holds_the_family_sampled_by_hand():
    """Four cables: fix cable 2 at values across its range and solve for the other three (a point of the family
    each); their compliances lie within the range, and its ends are met by some of them within a few percent."""
    prob = inverse_problem(ROBOT, None, InverseOptions(tension_range=(0.1, 12.0)))
    target = [-0.0274, 0.0193, 0.1571]
    out = solve_inverse(prob, target)
    low, high = compliance_range(prob, out)
    assert low < high
    seen = []
    for step in (0.05, -0.05):                          # march cable 2 from the answer both ways, small steps
        pt = inv._evaluate(prob, out.cable_tensions)
        while pt is not None:
            T = pt.T.copy()
            T[1] += step
            if not prob.lo[1] <= T[1] <= prob.hi[1]:
                break
            pt = inv._restore(prob, T, np.array([0, 2, 3]), np.asarray(target), None, iterations=30)
            if pt is not None:
                seen.append(pt.lam)
    assert len(seen) > 5
    assert min(seen) >= low * (1 - 1e-6) and max(seen) <= high * (1 + 1e-6)
    assert min(seen) <= low * 1.03 and max(seen) >= high * 0.97


def test_the_compliance_gradient_agrees_with_finite_differences_of_the_whole_solve():
    prob = inverse_problem(ROBOT, WALL, InverseOptions(tension_range=RANGE))
    pt = inv._evaluate(prob, np.array([1.3, 2.2, 0.7, 1.9]))
    grad = inv._lam_gradient(prob, pt)
    for j in range(4):
        h = 1e-4
        plus, minus = pt.T.copy(), pt.T.copy()
        plus[j] += h
        minus[j] -= h
        fd = (inv._evaluate(prob, plus).lam - inv._evaluate(prob, minus).lam) / (2 * h)
        assert grad[j] == pytest.approx(fd, rel=1e-5, abs=1e-9 * abs(pt.lam))


def test_the_tension_jacobian_agrees_with_finite_differences_of_the_whole_solve():
    prob = inverse_problem(ROBOT, CEILING, InverseOptions(tension_range=RANGE))
    pt = inv._evaluate(prob, np.array([0.8, 2.0, 1.1, 3.0]))
    for j in range(4):
        h = 1e-5
        plus, minus = pt.T.copy(), pt.T.copy()
        plus[j] += h
        minus[j] -= h
        fd = (inv._evaluate(prob, plus).tip - inv._evaluate(prob, minus).tip) / (2 * h)
        np.testing.assert_allclose(pt.A[:, j], fd, rtol=1e-6, atol=1e-12)


# ---- truth: the compliance bound ----------------------------------------------------------------------------------
def test_with_a_compliance_bound_the_bound_holds_and_the_tip_beats_the_scaled_tensions():
    target = np.array([-0.0274, 0.0193, 0.1571])
    free = solve_inverse(inverse_problem(ROBOT), target)
    for bound in (0.76, 0.5, 0.1):
        prob = inverse_problem(ROBOT, None, InverseOptions(max_compliance=bound))
        out = solve_inverse(prob, target)
        tip, lam = forward(ROBOT, out.tensions, prob.gravity)                # the compliance solve reports
        assert lam <= bound * 1.01 and out.compliance_met
        assert np.linalg.norm(tip - out.tip) <= 1e-9
        # the simple feasible alternative: the target's own tensions scaled up until the bound holds
        for s in np.geomspace(1.0, 1e3, 2000):
            alt_tip, alt_lam = forward(ROBOT, free.tensions * s, prob.gravity)
            if alt_lam <= bound:
                break
        assert out.distance <= np.linalg.norm(alt_tip - target) + 1e-9
        if free.largest_compliance <= bound:
            assert out.reachable and out.tensions.sum() == pytest.approx(free.tensions.sum(), abs=1e-9)
        else:
            assert lam == pytest.approx(bound, rel=1e-6)                      # the bound binds


def test_a_bound_the_range_cannot_meet_says_so():
    prob = inverse_problem(ROBOT, None, InverseOptions(tension_range=(0.1, 2.0), max_compliance=1e-4))
    out = solve_inverse(prob, [-0.0274, 0.0193, 0.1571])
    assert out.status is InverseStatus.NO_STIFFNESS and not out.compliance_met


# ---- truth: unreachable targets -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def dense_sample():
    """10,000 random tension sets in RANGE, ground-mounted: their stable equilibria's tips."""
    rng = np.random.default_rng(2024)
    g = base_gravity(ROBOT, np.array([GROUND]))
    T = rng.uniform(*RANGE, (10_000, 4))
    res = solve_batch(ROBOT, T, np.repeat(g, len(T), axis=0))
    return res.tips[res.converged & ~res.unstable]


@pytest.mark.parametrize("target", [(0.3, 0.0, 0.1), (0.0, 0.0, 0.2), (0.05, 0.05, 0.02), (-0.02, 0.1, -0.05)])
def test_an_unreachable_target_gets_the_closest_tip_no_dense_sample_beats(dense_sample, target):
    prob = inverse_problem(ROBOT, None, InverseOptions(tension_range=RANGE))
    out = solve_inverse(prob, target)
    assert out.status is InverseStatus.CLOSEST and not out.reachable
    dense = float(np.min(np.linalg.norm(dense_sample - np.asarray(target), axis=1)))
    assert out.distance <= dense + 1e-6
    tip, _ = forward(ROBOT, out.tensions, prob.gravity)
    assert np.linalg.norm(tip - out.tip) <= 1e-9
    assert np.all(out.tensions >= RANGE[0]) and np.all(out.tensions <= RANGE[1])


# ---- trajectories and warm starts ---------------------------------------------------------------------------------
def test_a_trajectory_warm_from_row_to_row_equals_each_row_cold():
    params = ROBOT
    s = np.linspace(0.0, 1.0, 40)[:, None]
    T = np.hstack([1 + 2 * s, 0.5 + 1.5 * np.sin(3 * s) ** 2, 3 - 2 * s, 1 + s])
    g = np.repeat(base_gravity(params, np.array([GROUND])), len(s), axis=0)
    targets = solve_batch(params, T, g).tips
    options = InverseOptions(tension_range=RANGE)
    seq = solve_inverse_sequence(params, options, targets, g)
    prob = inverse_problem(params, None, options)
    for i in (0, 13, 27, 39):
        cold = solve_inverse(prob, targets[i])
        np.testing.assert_allclose(seq.results[i].tensions, cold.tensions, rtol=0, atol=1e-6)
    assert all(r.reachable and r.kkt.satisfied for r in seq.results)
    # in chunks: the second chunk starts from the first's last answer and sample, with the same answers
    first = solve_inverse_sequence(params, options, targets[:20], g[:20])
    second = solve_inverse_sequence(params, options, targets[20:], g[20:], start=first.start, sample=first.sample)
    np.testing.assert_allclose(np.array([r.tensions for r in first.results + second.results]),
                               np.array([r.tensions for r in seq.results]), rtol=0, atol=1e-12)


def test_a_workspace_sample_is_reused_only_for_its_own_gravity_and_range():
    a = inverse_problem(ROBOT, GROUND)
    sample = workspace_sample(a, 64)
    assert sample.fits(a)
    assert not sample.fits(inverse_problem(ROBOT, CEILING))
    assert not sample.fits(inverse_problem(ROBOT, GROUND, InverseOptions(tension_range=(0.2, 5.0))))


# ---- where the inverse is not defined ----------------------------------------------------------------------------
def test_joint_friction_has_no_inverse():
    with pytest.raises(InputError, match="joint_friction .* not defined"):
        inverse_problem(ROBOT.replace(joint_friction=1e-3))


def test_without_gravity_a_zero_floor_has_no_least_total():
    with pytest.raises(InputError, match="ratios only"):
        inverse_problem(ROBOT, None, InverseOptions(tension_range=(0.0, 5.0), gravity=False))
    prob = inverse_problem(ROBOT, None, InverseOptions(tension_range=(0.1, 5.0), gravity=False))
    target, _ = reached_target(ROBOT, prob, np.random.default_rng(1))
    out = solve_inverse(prob, target)
    assert out.reachable and out.kkt.satisfied


def test_cable_friction_and_a_tip_moment_are_inverted_too():
    params = ROBOT.replace(mu=0.05, tip_moment=(0.0, 0.002, 0.0))
    prob = inverse_problem(params, WALL, InverseOptions(tension_range=RANGE))
    target, _ = reached_target(params, prob, np.random.default_rng(9))
    out = solve_inverse(prob, target)
    tip, _ = forward(params, out.tensions, prob.gravity)
    assert out.reachable and np.linalg.norm(tip - target) <= 1e-6


def test_the_gauss_seidel_solver_serves_the_inverse_too():
    """A forward solver that keeps no engine blocks: the sensitivities are formed at its answers, and the answer
    is Newton's (the same equilibria, each solver to its own tolerance)."""
    rng = np.random.default_rng(21)
    newton = inverse_problem(ROBOT, CEILING, InverseOptions(tension_range=RANGE))
    seidel = inverse_problem(ROBOT, CEILING, InverseOptions(tension_range=RANGE,
                                                            solver=SolverOptions(solver="gauss_seidel")))
    target, _ = reached_target(ROBOT, newton, rng)
    out, ref = solve_inverse(seidel, target), solve_inverse(newton, target)
    assert out.reachable and out.kkt.satisfied
    np.testing.assert_allclose(out.tensions, ref.tensions, rtol=1e-6)
    tip, _ = forward(ROBOT, out.tensions, seidel.gravity)
    assert np.linalg.norm(tip - target) <= 1e-6


@pytest.mark.parametrize("bad", [(0.0, 0.0), (2.0, 1.0), (-1.0, 3.0), (0.1, 2e5), (math.nan, 1.0)])
def test_a_bad_range_is_refused(bad):
    with pytest.raises(InputError, match="tension range"):
        InverseOptions(tension_range=bad)


def test_a_target_out_of_the_physical_range_is_refused():
    with pytest.raises(InputError, match="target"):
        solve_inverse(inverse_problem(ROBOT), [math.inf, 0.0, 0.1])


# ---- the box QP -----------------------------------------------------------------------------------------------------
def test_the_box_qp_agrees_with_a_general_optimiser():
    rng = np.random.default_rng(0)
    for _ in range(40):
        n = int(rng.integers(1, 7))
        M = rng.normal(size=(n + 2, n))
        G, g = M.T @ M + 1e-3 * np.eye(n), rng.normal(size=n) * 3
        lo, hi = -rng.uniform(0, 1, n), rng.uniform(0, 1, n)
        x = box_qp(G, g, lo, hi)
        ref = minimize(lambda y: 0.5 * y @ G @ y + g @ y, np.zeros(n), jac=lambda y: G @ y + g, method="L-BFGS-B",
                       bounds=list(zip(lo, hi)), options={"ftol": 1e-15, "gtol": 1e-12})
        assert np.all(x >= lo) and np.all(x <= hi)
        assert 0.5 * x @ G @ x + g @ x <= ref.fun + 1e-9


# ---- conditioning: an answer next to a fold says so --------------------------------------------------------------
TWO = load_robot_params(config("two_segment_12link"))
FOLD_TARGET = (-0.06, 0.02, 0.13)       # reached with a largest compliance of about 4e4 m/N: H nearly singular
TARGET_OF_ISSUE = (-0.082, 0.0, 0.1292)


def _moved(params, prob, result, tensions):
    """[m] how far the forward solve of commanded ``tensions`` (k, nc) puts the tip from the answer's (inf: no stable
    equilibrium)."""
    res = solve_batch(params, true_tensions(params, np.asarray(tensions, dtype=float)),
                      np.tile(prob.gravity, (len(tensions), 1)))
    d = np.linalg.norm(np.asarray(res.tips) - result.tip, axis=1)
    return np.where(res.converged & ~res.unstable, d, np.inf)


def six_digits(tensions):
    """The tensions as the text output prints them (%.6g)."""
    return np.array([float(f"{v:.6g}") for v in tensions])


def test_the_fold_answer_is_flagged_and_its_printed_tensions_land_elsewhere():
    prob = inverse_problem(TWO)
    out = solve_inverse(prob, FOLD_TARGET)
    assert out.reachable and out.largest_compliance > 1e3
    assert out.ill_conditioned and out.precision_displacement > CONDITION_TOLERANCE
    assert _moved(TWO, prob, out, [six_digits(out.tensions)])[0] > CONDITION_TOLERANCE   # what the user sees
    assert _moved(TWO, prob, out, [out.tensions])[0] <= 1e-9                               # to the bit: on target


def test_a_closest_tip_at_a_joint_limit_is_flagged_and_its_printed_tensions_have_no_equilibrium():
    """The closest tip to a target far below the base bends joint 1 to its stop (1.5e-7 rad from pi/2): tensions a
    part in a million off toward the stop have no equilibrium inside the limits, nor have the six printed digits.
    The answer says so (before the check's third corner it kept the tip corner's equilibria and went unflagged)."""
    prob = inverse_problem(ROBOT)
    out = solve_inverse(prob, (0.0, 0.0, -1.0))
    assert not out.reachable and math.pi / 2 - float(np.max(np.abs(out.theta))) < 1e-5
    assert math.isinf(_moved(ROBOT, prob, out, [six_digits(out.tensions)])[0])          # what the user sees
    assert out.ill_conditioned and math.isinf(out.precision_displacement)


def test_the_flag_is_honest_rounded_tensions_move_the_tip_only_where_it_is_raised():
    """Targets reached by construction on both robots: where the flag is raised, tensions off by the stated
    precision (the six digits printed, and four random signs of COMMAND_PRECISION, none of them the flag's own
    corner) move the tip beyond CONDITION_TOLERANCE in most answers; where it is not, in none."""
    rng = np.random.default_rng(12)
    flagged, moved_flagged, quiet, moved_quiet = 0, 0, 0, []
    for params, n in ((ROBOT, 10), (TWO, 36)):
        for k in range(n):
            prob = inverse_problem(params, None if k % 2 else random_orientation(rng),
                                   InverseOptions(tension_range=RANGE))
            target, _ = reached_target(params, prob, rng)
            out = solve_inverse(prob, target)
            if not out.reachable:
                continue
            u = out.tensions
            trials = [six_digits(u)] + [u * (1.0 + COMMAND_PRECISION * rng.choice([-1.0, 1.0], u.size))
                                        for _ in range(4)]
            far = float(np.max(_moved(params, prob, out, trials)))
            if out.ill_conditioned:
                flagged += 1
                moved_flagged += far > CONDITION_TOLERANCE
            else:
                quiet += 1
                moved_quiet.append(far)
                assert params is TWO or out.precision_displacement < 0.1 * CONDITION_TOLERANCE
    assert flagged >= 5 and quiet >= 15, (flagged, quiet)
    assert moved_flagged >= 0.75 * flagged, (moved_flagged, flagged)
    assert max(moved_quiet) <= CONDITION_TOLERANCE, max(moved_quiet)


def test_the_precision_displacement_is_the_first_order_move_where_the_model_is_smooth():
    """Away from folds the forward solves at the corner move the tip as d p/d u says (the 12-link robot)."""
    prob = inverse_problem(ROBOT)
    out = solve_inverse(prob, TARGET_OF_ISSUE)
    M = out.point.A * (np.asarray(ROBOT.tension_gain) * np.abs(out.tensions))[None, :]
    w = np.linalg.eigh(M @ M.T)[1][:, -1]
    first_order = COMMAND_PRECISION * float(np.linalg.norm(M @ np.where(M.T @ w >= 0, 1.0, -1.0)))
    assert out.precision_displacement == pytest.approx(first_order, rel=1e-3)
    assert command_displacement(prob, out.tensions, out.tip, out.point.A, precision=1e-3) == \
        pytest.approx(1e3 * first_order, rel=0.05)


def test_the_command_warns_of_an_ill_conditioned_answer(tmp_path):
    warning, out = ask("two_segment_12link", FOLD_TARGET, "ill-conditioned")
    assert len(warning) == 1 and "fold" in warning[0]
    assert out["ill_conditioned"] is True and out["precision_displacement"] > CONDITION_TOLERANCE
    src, dst = tmp_path / "t.csv", tmp_path / "o.csv"
    src.write_text("tip_x,tip_y,tip_z\n" + ",".join(map(str, FOLD_TARGET)) + "\n")
    assert _cli("--config", config("two_segment_12link"), "--input", src, "--output", dst).returncode == 0
    header, row = (line.split(",") for line in dst.read_text().splitlines())
    assert dict(zip(header, row))["ill_conditioned"] == "true"
    plain = _cli("--config", config("experiment_12link"), "--tip", "-0.082,0,0.1292")
    assert "warning" not in plain.stdout


# ---- the command ----------------------------------------------------------------------------------------------------
def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "snake_statics_core", "inverse", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, check=False)


def ask(robot: str, target, warning: str) -> tuple[list[str], dict]:
    """The command on one target of robot config ``robot``, as text and as JSON: the text's lines that start
    'warning: <warning>', and the JSON object."""
    tip = ",".join(map(str, target))
    res = _cli("--config", config(robot), "--tip", tip)
    assert res.returncode == 0, res.stderr
    lines = [line for line in res.stdout.splitlines() if line.startswith(f"warning: {warning}")]
    return lines, json.loads(_cli("--config", config(robot), "--tip", tip, "--json").stdout)


def test_the_command_prints_the_answer_as_json():
    res = _cli("--config", config("experiment_12link"), "--tip", "-0.082,0,0.1292", "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    for key in ("tensions", "tip_position", "distance", "reachable", "theta", "tip_compliance", "largest_compliance",
                "compliance_range", "iterations", "status", "ill_conditioned", "precision_displacement"):
        assert key in out
    assert out["reachable"] and out["status"] == "reached"
    assert out["ill_conditioned"] is False and 0.0 < out["precision_displacement"] < CONDITION_TOLERANCE
    assert sum(out["tensions"]) == pytest.approx(11.70, abs=0.01)
    lo, hi = out["compliance_range"]
    assert lo <= out["largest_compliance"] <= hi


def test_the_command_says_an_unreachable_target_with_exit_0():
    res = _cli("--config", config("experiment_12link"), "--tip", "0.3,0,0.1", "--tension-range", "0.1,10", "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert not out["reachable"] and out["distance"] > 0.1 and out["compliance_range"] is None


def test_a_target_file_gives_a_tension_file(tmp_path):
    params = load_robot_params(config("experiment_12link"))
    rng = np.random.default_rng(4)
    qs = [GROUND, CEILING, GROUND]
    rows = []
    for i, q in enumerate(qs):
        prob = inverse_problem(params, q, InverseOptions(tension_range=RANGE))
        target, _ = reached_target(params, prob, rng)
        rows.append([0.1 * i, *target, *q])
    rows.append([0.3, 0.3, 0.0, 0.1, *GROUND])                          # not reachable
    src = tmp_path / "targets.csv"
    src.write_text("stamp,tip_x,tip_y,tip_z,qx,qy,qz,qw\n" + "".join(",".join(repr(float(v)) for v in r) + "\n"
                                                                     for r in rows))
    before = src.read_bytes()
    out = tmp_path / "tensions.csv"
    res = _cli("--config", config("experiment_12link"), "--input", src, "--output", out, "--tension-range", "0.1,10")
    assert res.returncode == 0, res.stderr
    assert src.read_bytes() == before
    lines = out.read_text().splitlines()
    header = lines[0].split(",")
    assert header == ["stamp", "tip_x", "tip_y", "tip_z", "qx", "qy", "qz", "qw", "tension_1", "tension_2", "tension_3",
                      "tension_4", "est_tip_x", "est_tip_y", "est_tip_z", "distance", "reachable", "largest_compliance",
                      "ill_conditioned", "precision_displacement"]
    for line, row in zip(lines[1:], rows):
        cells = dict(zip(header, line.split(",")))
        T = [float(cells[f"tension_{j}"]) for j in range(1, 5)]
        g = base_gravity(params, np.array(row[4:]))
        tip, lam = forward(params, T, g)
        if cells["reachable"] == "true":
            assert np.linalg.norm(tip - np.array(row[1:4])) <= 1e-6
        else:
            assert float(cells["distance"]) > 0.1
        assert float(cells["largest_compliance"]) == pytest.approx(lam, rel=1e-9)
        if cells["reachable"] == "true":
            assert cells["ill_conditioned"] == "false" and float(cells["precision_displacement"]) < CONDITION_TOLERANCE
    assert [line.split(",")[16] for line in lines[1:]] == ["true", "true", "true", "false"]
    # the closest tip to (0.3, 0, 0.1) is where Levenberg-Marquardt met the edge of the cold solve's branch: the
    # tensions 1e-6 lower land the tip 0.25 m away, and the row says so
    assert [line.split(",")[18] for line in lines[1:]] == ["false", "false", "false", "true"]
    again = _cli("--config", config("experiment_12link"), "--input", src, "--output", out)
    assert again.returncode == 1 and again.stderr.count("\n") == 1 and "--force" in again.stderr


@pytest.mark.parametrize("args,needle", [
    (["--tip", "0,0"], "--tip"),
    (["--tip", "0,0,0.1", "--tension-range", "3,1"], "--tension-range"),
    (["--tip", "0,0,0.1", "--max-compliance", "-1"], "--max-compliance"),
    (["--tip", "0,0,0.1", "--output", "x.csv"], "--output"),
    (["--input", "targets.csv"], "--output"),
    (["--tip", "0,0,0.1", "--max-compliance", "1e-6", "--tension-range", "0.1,1"], "--max-compliance"),
])
def test_every_failure_is_one_error_line(tmp_path, args, needle):
    res = _cli("--config", config("experiment_12link"), *args, cwd=tmp_path)
    assert res.returncode == 1, res.stdout
    assert res.stderr.startswith("error: ") and res.stderr.count("\n") == 1 and needle in res.stderr


def test_a_robot_with_joint_friction_is_one_error_line(tmp_path):
    cfg = tmp_path / "robot.yaml"
    cfg.write_text(config("experiment_12link").read_text() + "    joint_friction: 0.002\n")
    res = _cli("--config", cfg, "--tip", "0,0,0.15")
    assert res.returncode == 1 and res.stderr.count("\n") == 1 and "joint_friction" in res.stderr


@pytest.mark.parametrize("text,needle", [
    ("tip_x,tip_y\n0,0\n", "missing column(s) tip_z"),
    ("tip_x,tip_y,tip_z,speed\n0,0,0.1,1\n", "unknown column 'speed'"),
    ("tip_x,tip_y,tip_z\n0,0,0.1\n0,zero,0.1\n", ":3: column 'tip_y'"),
    ("tip_x,tip_y,tip_z,qx,qy\n0,0,0.1,0,0\n", "need qz, qw"),
    ("tip_x,tip_y,tip_z\n0,0,5000\n", "within +-1000 m"),
    ("tip_x,tip_y,tip_z\n", "no data rows"),
])
def test_a_bad_target_file_names_its_line_and_column(tmp_path, text, needle):
    src = tmp_path / "t.csv"
    src.write_text(text)
    res = _cli("--config", config("experiment_12link"), "--input", src, "--output", tmp_path / "o.csv")
    assert res.returncode == 1 and res.stderr.count("\n") == 1 and needle in res.stderr, res.stderr
    assert not (tmp_path / "o.csv").exists()

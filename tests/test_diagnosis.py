"""Diagnosis: hidden effects in generated data must be found blind; the paper's Table 3."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from snake_statics_core.diagnosis.effects import EFFECTS, effect, predict
from snake_statics_core.errors import InputError
from snake_statics_core.model.geometry import axis_rotation, matrix_to_quaternion
from snake_statics_core.diagnosis import diagnose
from snake_statics_core.model.measured import MeasuredSet
from snake_statics_core.solvers import SolverOptions

from .conftest import ROOT, config

TIP_NOISE = 0.3e-3                 # [m] per coordinate
THETA_NOISE = math.radians(0.3)    # [rad]


def _mountings(rng: np.random.Generator, n: int) -> np.ndarray:
    """Ground, ceiling and wall mountings (base z horizontal along +-x or +-y), each with a random yaw."""
    tilts = [np.eye(3), axis_rotation(np.array([1.0, 0.0, 0.0]), math.pi),
             axis_rotation(np.array([1.0, 0.0, 0.0]), math.pi / 2), axis_rotation(np.array([1.0, 0.0, 0.0]), -math.pi / 2),
             axis_rotation(np.array([0.0, 1.0, 0.0]), math.pi / 2), axis_rotation(np.array([0.0, 1.0, 0.0]), -math.pi / 2)]
    out = []
    for i in range(n):
        yaw = axis_rotation(np.array([0.0, 0.0, 1.0]), rng.uniform(-math.pi, math.pi))
        out.append(matrix_to_quaternion(yaw @ tilts[i % len(tilts)]))
    return np.array(out)


def stable_samples(name: str, x, params, n: int, rng: np.random.Generator):
    """n samples (tensions, q_wb, theta, tips) of the model under an effect, every one a stable equilibrium:
    random tensions 0.8-5 N and the mountings of :func:`_mountings`; a real robot rests only in a stable
    equilibrium, so other tensions are drawn where it would not."""
    tensions = rng.uniform(0.8, 5.0, (n, params.n_cables))
    q = _mountings(rng, n)
    res, tips = predict(effect(name, params), x, params, tensions, q)
    for _ in range(100):
        bad = ~res.converged | res.unstable
        if not bad.any():
            break
        tensions[bad] = rng.uniform(0.8, 5.0, (int(bad.sum()), params.n_cables))
        res, tips = predict(effect(name, params), x, params, tensions, q)
    assert res.converged.all() and not res.unstable.any()
    return tensions, q, res.theta, tips


def noisy(tensions, q, theta, tips, rng: np.random.Generator) -> MeasuredSet:
    """The measured set of exact samples: TIP_NOISE per tip coordinate, THETA_NOISE per angle."""
    return MeasuredSet(tensions, q, tips + rng.normal(0.0, TIP_NOISE, tips.shape),
                       theta + rng.normal(0.0, THETA_NOISE, theta.shape))


def hidden_effect(seed: int, params, n: int = 30):
    """Seed -> (effect name, true parameters, measured data). Seed k hides EFFECTS[k mod len(EFFECTS)]."""
    rng = np.random.default_rng(seed)
    name = EFFECTS[seed % len(EFFECTS)]
    if name == "link_mass":
        x = np.array([params.link_mass * rng.choice([rng.uniform(0.3, 0.7), rng.uniform(1.3, 1.8)])])
    elif name == "tip_payload":
        x = np.array([rng.uniform(3e-3, 10e-3)])
    elif name == "base_tilt":
        v = rng.normal(size=3)
        x = v / np.linalg.norm(v) * math.radians(rng.uniform(3.0, 8.0))
    elif name == "tension_bias":
        x = rng.uniform(0.1, 0.3, params.n_cables) * rng.choice([-1.0, 1.0], params.n_cables)
    elif name == "cable_friction":
        x = np.array([rng.uniform(0.05, 0.2)])
    elif name == "tension_gain":                       # one load cell reads 8-15 % off
        x = np.ones(params.n_cables)
        x[rng.integers(params.n_cables)] = 1.0 + rng.choice([-1.0, 1.0]) * rng.uniform(0.08, 0.15)
    elif name == "orientation_angle":                  # the planes 4-12 deg short of orthogonal
        x = np.array([params.orientation_angle - math.radians(rng.uniform(4.0, 12.0))])
    elif name in ("contact_radius", "cable_radius", "link_length"):   # 4-10 % off
        x = np.array([getattr(params, name) * (1.0 + rng.choice([-1.0, 1.0]) * rng.uniform(0.04, 0.10))])
    elif name in ("base_offset", "tip_offset"):        # 2-5 mm off
        x = np.array([getattr(params, name) + rng.choice([-1.0, 1.0]) * rng.uniform(2e-3, 5e-3)])
    elif name == "joint_friction":                     # 1-3 mN m of Coulomb friction per joint
        x = np.array([rng.uniform(1e-3, 3e-3)])
    elif name == "measurement_frame":                  # a tracker registered 2-4 deg and 1-3 mm off
        axis, shift = rng.normal(size=3), rng.normal(size=3)
        x = np.concatenate([axis / np.linalg.norm(axis) * math.radians(rng.uniform(2.0, 4.0)),
                            shift / np.linalg.norm(shift) * rng.uniform(1e-3, 3e-3)])
    else:
        x = np.zeros(0)
    return name, x, noisy(*stable_samples(name, x, params, n, rng), rng)


def _identifiable(name: str, x_true, x_est, cov):
    """The quantities the data pin down: (true, estimate, std) per quantity.

    For tension_bias only the differences of opposing cables (1-3, 2-4) are
    pinned down: a common offset of a pair mostly changes the joints' stiffness.
    """
    if name == "tension_bias":
        A = np.array([[1.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, -1.0]])
    else:
        A = np.eye(len(x_true))
    std = np.sqrt(np.diag(A @ cov @ A.T))
    return A @ x_true, A @ x_est, std


def test_hidden_effect_is_found_blind(hidden_seed, experiment_robot):
    name, truth, data = hidden_effect(hidden_seed, experiment_robot)
    result = diagnose(experiment_robot, data, seed=hidden_seed)
    assert result.cause == name, (name, truth, result.summary())
    report = result.to_json()
    json.dumps(report)                                              # serialisable as it is
    if name == "none":
        assert report["parameters"] == {} and report["gain"]["tip_rmse_reduction"] == 0.0
        return
    q_true, q_est, q_std = _identifiable(name, truth, result.fit.x, result.fit.covariance)
    scale = np.max(np.abs(q_true))
    assert np.all(np.abs(q_est - q_true) <= 3.0 * q_std + 1e-3 * scale), (q_true, q_est, q_std)
    assert np.linalg.norm(q_est - q_true) <= 0.25 * np.linalg.norm(q_true), (q_true, q_est)
    assert report["gain"]["tip_rmse_reduction"] > 0.0
    assert report["gain"]["held_out_extended_tip_rmse"] < report["gain"]["held_out_baseline_tip_rmse"]
    key = effect(name, experiment_robot).key
    assert key in report["parameters"] and key in report["uncertainty"]
    if name == "tension_bias":          # the weak direction shows as uncertainty, not as a confident number
        common = np.array([[0.5, 0.0, 0.5, 0.0], [0.0, 0.5, 0.0, 0.5]])
        common_std = np.sqrt(np.diag(common @ result.fit.covariance @ common.T))
        assert np.all(common_std > np.min(q_std))


def test_table3_without_gravity_names_link_mass():
    """Section 4.2.1: the model without gravity; the cause is the links' weight (the paper weighed 3.8 g)."""
    from snake_statics_core.cli.parser import main
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "d.json"
        code = main(["diagnose", str(ROOT / "msg_examples" / "measured" / "paper_table3.csv"), "--config",
                     str(config("experiment_12link_no_gravity")), "--json", str(out), "--report", str(Path(tmp) / "r")])
        assert code == 0
        report = json.loads(out.read_text())
        assert (Path(tmp) / "r" / "shapes.png").stat().st_size > 10_000
        assert (Path(tmp) / "r" / "loop.png").stat().st_size > 10_000
    assert report["cause"] == "link_mass"
    assert report["parameters"]["link_mass"] == pytest.approx(3.8e-3, abs=0.2e-3)
    assert report["gain"]["tip_rmse_reduction"] > 0.9
    # Section 4.2.1: the paper's mean tip errors without gravity: 67.04 (G-M) and 29.12 mm (C-M)
    by_mount = report["baseline"]["by_mounting"]
    assert set(by_mount) == {"ground", "ceiling"}
    assert report["baseline"]["tip_rmse"] > 0.03 and report["extended"]["tip_rmse"] < 0.005


def test_indistinguishable_causes_are_reported(experiment_robot):
    """One angle at one tension set and mounting: a link mass and a tip mass fit it alike."""
    rng = np.random.default_rng(4)
    n = 8
    T = np.tile([0.98, 0.98, 0.98, 2.94], (n, 1))
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    res, _ = predict(effect("tip_payload", experiment_robot), [6e-3], experiment_robot, T, q)
    thetas = np.full((n, 11), np.nan)
    thetas[:, 1] = res.theta[:, 1] + rng.normal(0, THETA_NOISE, n)
    data = MeasuredSet(T, q, np.full((n, 3), np.nan), thetas)
    result = diagnose(experiment_robot, data, effects=("link_mass", "tip_payload"))
    assert result.cause in ("link_mass", "tip_payload")
    assert result.ambiguous_with and "joint angles" in result.advice
    assert "cannot be told apart" in result.summary()


def test_too_few_samples_is_an_error(experiment_robot, tmp_path, capsys):
    from snake_statics_core.cli.parser import main
    path = tmp_path / "one.csv"
    path.write_text("tension_1,tension_2,tension_3,tension_4,theta_2\n1,1,1,2,0.3\n")
    code = main(["diagnose", str(path), "--config", str(config("experiment_12link")), "--json",
                 str(tmp_path / "o.json")])
    err = capsys.readouterr().err
    assert code == 1 and err.startswith("error: ") and "needs at least 2" in err
    path.write_text("tension_1,tension_2,tension_3,tension_4,theta_2\n1,1,1,2,0.3\n1,1,2,2,0.3\n")
    code = main(["diagnose", str(path), "--config", str(config("experiment_12link")), "--json",
                 str(tmp_path / "o.json")])
    err = capsys.readouterr().err
    assert code == 1 and "too few for base_tilt (3 parameters), tension_bias (4 parameters)" in err
    with pytest.raises(InputError):
        diagnose(experiment_robot, MeasuredSet(np.ones((3, 4)), np.tile([0, 0, 0, 1.0], (3, 1)),
                                               np.full((3, 3), np.nan), np.full((3, 11), np.nan)))


def test_diagnose_rejects_bad_options(tmp_path, capsys):
    from snake_statics_core.cli.parser import main
    base = ["diagnose", str(ROOT / "msg_examples" / "measured" / "paper_table3.csv"), "--config",
            str(config("experiment_12link")), "--json", str(tmp_path / "o.json")]
    assert main(base + ["--effects", "gremlins"]) == 1
    assert "--effects: unknown effect 'gremlins'" in capsys.readouterr().err
    assert main(base + ["--effects"]) == 1
    assert "--effects: give at least one effect" in capsys.readouterr().err
    assert main(base + ["--tip-sigma", "-1"]) == 1
    assert "--tip-sigma must be from 1e-09 to 1 m" in capsys.readouterr().err


EXTENSIONS = {"link_mass": [6e-3], "tip_payload": [5e-3], "base_tilt": [0.05, -0.08, 0.03],
              "tension_bias": [0.2, -0.1, 0.15, -0.2], "cable_friction": [0.12], "tension_gain": [1.0, 0.9, 1.1, 1.0],
              "orientation_angle": [math.radians(80.0)], "contact_radius": [0.0215], "cable_radius": [0.007],
              "link_length": [0.0125], "base_offset": [0.016], "tip_offset": [0.002],
              "measurement_frame": [0.03, -0.04, 0.02, 0.0015, -0.002, 0.001], "joint_friction": [2e-3]}


def test_every_effect_has_a_case():
    assert set(EXTENSIONS) == set(EFFECTS[1:])


@pytest.mark.parametrize("name,x", sorted(EXTENSIONS.items()))
def test_every_extension_is_solved_by_both_solvers(experiment_robot, name, x):
    rng = np.random.default_rng(9)
    T = rng.uniform(0.8, 5.0, (6, 4))
    q = _mountings(rng, 6)
    eff = effect(name, experiment_robot)
    a, tips_a = predict(eff, x, experiment_robot, T, q, options=SolverOptions(solver="newton"))
    b, tips_b = predict(eff, x, experiment_robot, T, q, options=SolverOptions(solver="gauss_seidel"))
    assert a.converged.all() and b.converged.all()
    np.testing.assert_allclose(a.theta, b.theta, atol=1e-9)
    np.testing.assert_allclose(tips_a, tips_b, atol=1e-10)
    none, tips_none = predict(effect("none", experiment_robot), [], experiment_robot, T, q)
    # the extension changes the shape (an offset moves the tip alone)
    assert np.max(np.abs(a.theta - none.theta)) > 1e-3 or np.max(np.abs(tips_a - tips_none)) > 1e-3


def test_a_degenerate_design_is_named_and_no_unidentifiable_parameter_is_a_cause(experiment_robot):
    """Ten identical samples, all cables at the same tension: the summary says what cannot be known,
    and a tension bias that equal tensions cannot reveal is never named."""
    import numpy as np
    from snake_statics_core import chain_frames, gravity_in_base, solve_batch
    from snake_statics_core.diagnosis import diagnose
    from snake_statics_core.model.measured import MeasuredSet
    rng = np.random.default_rng(3)
    T = np.full((10, 4), 1.5)
    q = np.tile([0.0, 0.0, 0.0, 1.0], (10, 1))
    res = solve_batch(experiment_robot, T, gravity_in_base(q, 9.8))
    tips = chain_frames(experiment_robot, res.theta).tip + 3e-4 * rng.normal(size=(10, 3))
    data = MeasuredSet(T, q, tips, np.full((10, 11), np.nan))
    result = diagnose(experiment_robot, data, effects=("tension_bias", "link_mass"))
    text = " ".join(result.warnings)
    assert "same tensions and orientation" in text and "equal tensions in all cables" in text
    assert result.cause != "tension_bias"
    assert "tension_bias" in result.unidentifiable
    doc = result.to_json()
    assert doc["warnings"] and "tension_bias" in doc["unidentifiable"] and "warning:" in result.summary()


def test_the_verdict_against_the_given_noise_is_calibrated(request, experiment_robot):
    """Nothing hidden, the true noise given: explained in about 99 % of seeds (a 1 % test). CI runs 6 seeds;
    --diagnosis-seeds N runs N."""
    from snake_statics_core.diagnosis import diagnose
    n_seeds = max(6, request.config.getoption("--diagnosis-seeds") // 2)
    explained, p_values = [], []
    for k in range(n_seeds):
        seed = len(EFFECTS) * k                        # seed % len(EFFECTS) == 0 hides nothing
        name, _, data = hidden_effect(seed, experiment_robot, n=12)
        assert name == "none"
        result = diagnose(experiment_robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE, seed=seed,
                          effects=("link_mass", "tip_payload"))
        fit = result.to_json()["fit"]
        explained.append(fit["explained"])
        p_values.append(fit["p_value"])
    # P(more than one failure in 6 at 1 %) = 0.15 %; with many seeds, the rate is near 1 %
    assert sum(not e for e in explained) <= max(1, round(0.03 * n_seeds)), p_values


def test_a_misfit_of_many_times_the_noise_is_never_called_noise(experiment_robot):
    """An effect outside the allowed candidates: explained is false and the summary says so."""
    from snake_statics_core.diagnosis import diagnose
    name, truth, data = hidden_effect(3, experiment_robot)          # seed 3 hides base_tilt
    assert name == "base_tilt"
    result = diagnose(experiment_robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE,
                      effects=("cable_friction",))
    doc = result.to_json()
    assert doc["fit"]["explained"] is False and doc["fit"]["residual_to_noise"] > 3
    assert doc["fit_nominal"]["p_value"] < 1e-6
    if result.cause == "none":
        assert "a cause outside the list" in result.summary()
    assert "NOT consistent with the given noise" in result.summary()
    estimated = diagnose(experiment_robot, data, effects=("cable_friction",)).to_json()
    assert estimated["fit"]["explained"] is None and "relative" in estimated["fit"]["noise"]


def test_two_hidden_causes_are_both_named_and_explain_the_data(experiment_robot):
    """A 10 g tip payload and a base tilted 4 deg about y (24 samples, noise given): one cause left
    2.4 mm, 8 times the noise; both together explain the data."""
    from snake_statics_core.diagnosis import diagnose
    rng = np.random.default_rng(101)
    x = np.array([0.010, 0.0, math.radians(4.0), 0.0])
    data = noisy(*stable_samples("tip_payload+base_tilt", x, experiment_robot, 24, rng), rng)
    result = diagnose(experiment_robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE, seed=1)
    doc = result.to_json()
    assert sorted(doc["causes"]) == ["base_tilt", "tip_payload"], result.summary()
    assert doc["fit"]["explained"] is True and doc["fit_nominal"]["explained"] is False
    assert doc["parameters"]["tip_mass"] == pytest.approx(0.010, abs=3 * doc["uncertainty"]["tip_mass"] + 2e-4)
    assert doc["parameters"]["base_tilt"][1] == pytest.approx(math.radians(4.0), abs=math.radians(0.5))
    assert len(doc["selection"]) == 2 and doc["selection"][1]["held_out_score"] < doc["selection"][0]["held_out_score"]


@pytest.mark.parametrize("name,x", [("orientation_angle", [math.radians(80.0)]), ("contact_radius", [0.0215]),
                                    ("link_mass+cable_friction", [0.0057, 0.1])])
def test_geometry_and_pairs_are_named_and_explained(experiment_robot, name, x):
    """Cases a single-candidate diagnosis got wrong (24 samples, four mountings, the noise given):
    alpha 80 deg where the file says 90, R = 21.5 mm where it says 20, a heavier link with friction."""
    rng = np.random.default_rng(5)
    data = noisy(*stable_samples(name, x, experiment_robot, 24, rng), rng)
    result = diagnose(experiment_robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE, seed=1)
    doc = result.to_json()
    assert sorted(doc["causes"]) == sorted(name.split("+")), result.summary()
    assert doc["fit"]["explained"] is True and doc["fit_nominal"]["explained"] is False
    eff = effect(result.cause, experiment_robot)
    truth = dict(zip(name.split("+"), x))
    for label, value, std in zip(eff.labels, result.fit.x, result.fit.std):
        key = {"mu": "cable_friction"}.get(label, label)
        assert abs(value - truth[key]) <= 4.0 * std, (label, value, truth[key], std)


def test_nothing_hidden_names_no_cause_among_every_candidate(request, experiment_robot):
    """With twelve candidates, the best of them always fits the noise a little better: the selection must
    not name it (BIC, held-out error and a multiplicity-corrected likelihood-ratio test). CI runs 6 data
    sets; --diagnosis-seeds N runs N."""
    n_seeds = max(6, request.config.getoption("--diagnosis-seeds") // 2)
    named = []
    for k in range(n_seeds):
        seed = len(EFFECTS) * k
        name, _, data = hidden_effect(seed, experiment_robot, n=24)
        assert name == "none"
        result = diagnose(experiment_robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE, seed=seed)
        named.append(result.cause)
    # each data set names a cause with probability about 1 %: more than one in 6 has P < 0.2 %
    assert sum(c != "none" for c in named) <= max(1, round(0.03 * n_seeds)), named

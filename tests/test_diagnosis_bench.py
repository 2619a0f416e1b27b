"""Diagnosis on bench data: a second cause after the first, outliers, repeats and the robot's history.

Each test hides a situation in generated data and requires the diagnosis to find it, blind.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from snake_statics_core.diagnosis import diagnose
from snake_statics_core.diagnosis.statistics import identifiable
from snake_statics_core.io.config import load_robot_params
from snake_statics_core.model.measured import MeasuredSet

from .conftest import config
from .test_diagnosis import THETA_NOISE, TIP_NOISE, noisy, stable_samples

NO_GRAVITY = config("experiment_12link_no_gravity")


def _repeat(k: int, *arrays):
    return [np.repeat(a, k, axis=0) for a in arrays]


def test_a_cause_unidentifiable_alone_is_named_second_on_top_of_the_first():
    """Link mass ignored (the nominal file's 0) and cable friction: friction alone is not identifiable, on
    top of the link mass it is, and both together explain the data."""
    nominal = load_robot_params(NO_GRAVITY)
    rng = np.random.default_rng(13)
    data = noisy(*stable_samples("link_mass+cable_friction", np.array([0.0038, 0.05]), nominal, 12, rng), rng)
    result = diagnose(nominal, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE, seed=1)
    alone = {c.name: c for c in result.candidates}["cable_friction"]
    assert not identifiable(alone)                                    # alone: refused as unidentifiable
    assert result.causes == ("link_mass", "cable_friction"), result.summary()
    assert result.verdict["explained"] is True
    assert "cable_friction" not in result.unidentifiable
    mu = result.to_json()["parameters"]["mu"]
    assert abs(mu - 0.05) < 0.02


def test_one_swapped_marker_is_the_only_outlier_and_nothing_else_is_named():
    robot = load_robot_params(config("experiment_12link"))
    rng = np.random.default_rng(21)
    data = noisy(*stable_samples("none", np.zeros(0), robot, 30, rng), rng)
    tips = np.array(data.tips)
    tips[17] += [0.0, 0.0056, -0.0057]                                # 8 mm off: another marker's position
    bad = MeasuredSet(data.tensions, data.orientations, tips, data.thetas, stamps=0.5 * np.arange(30))
    for sigma in ((TIP_NOISE, THETA_NOISE), (None, None)):           # noise given, and estimated
        result = diagnose(robot, bad, sigma_tip=sigma[0], sigma_theta=sigma[1])
        assert result.causes == () and [o["sample"] for o in result.outliers] == [17], result.summary()
        assert result.outliers[0]["stamp"] == 8.5 and result.outliers[0]["dof"] == 14
        if sigma[0]:
            assert result.verdict["explained"] is True
    doc = result.to_json()
    assert doc["outliers"][0]["sample"] == 17 and doc["n_samples"] == 29
    kept = diagnose(robot, bad, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE, keep_outliers=True)
    assert kept.outliers == () and kept.verdict["explained"] is False


def test_nothing_is_an_outlier_in_clean_data():
    robot = load_robot_params(config("experiment_12link"))
    for seed in (31, 32, 33):
        rng = np.random.default_rng(seed)
        data = noisy(*stable_samples("none", np.zeros(0), robot, 30, rng), rng)
        result = diagnose(robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE)
        assert result.outliers == () and result.causes == ()


def test_repeats_measure_the_noise_and_give_an_absolute_verdict():
    """8 tension sets measured 3 times each, noise not given, a hidden 6 g tip payload."""
    robot = load_robot_params(config("experiment_12link"))
    rng = np.random.default_rng(22)
    T, q, th, tips = stable_samples("tip_payload", np.array([0.006]), robot, 8, rng)
    data = noisy(*_repeat(3, T, q, th, tips), rng)
    result = diagnose(robot, data)
    assert result.causes == ("tip_payload",)
    assert result.noise_source == {"tip": "repeats", "theta": "repeats"}
    assert abs(result.sigma_tip / TIP_NOISE - 1) < 0.3 and abs(result.sigma_theta / THETA_NOISE - 1) < 0.3
    assert result.verdict["explained"] is True and "the noise the repeats measure" in result.summary()
    doc = json.loads(json.dumps(result.to_json()))
    assert doc["noise"]["source"] == "repeats" and doc["operating_points"] == 8
    given = diagnose(robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE).to_json()
    assert given["noise"]["source"] == "given" and given["noise"]["repeats"]["disagree"] is False


def test_repeats_that_disagree_far_beyond_the_given_noise_are_said_first():
    """The same inputs three times, the tip 2 mm higher, lower, and in between: a state that depends on the
    path (hysteresis) or drift, which no static model fits."""
    robot = load_robot_params(config("experiment_12link"))
    rng = np.random.default_rng(23)
    T, q, th, tips = stable_samples("none", np.zeros(0), robot, 8, rng)
    data = noisy(*_repeat(3, T, q, th, tips), rng)
    shift = np.tile([[0.0, 0.0, 0.002], [0.0, 0.0, -0.002], [0.0, 0.0, 0.0]], (8, 1))
    data = MeasuredSet(data.tensions, data.orientations, data.tips + shift, data.thetas)
    result = diagnose(robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE)
    assert result.history["disagree"] is True and result.history["ratio"] > 3
    assert result.summary().splitlines()[1].startswith("the repeated inputs disagree by")
    assert "hysteresis" in result.summary()


def test_one_operating_point_repeated_names_no_cause():
    """Six identical rows: nothing can be checked on held-out operating points, and nothing is named."""
    robot = load_robot_params(config("experiment_12link"))
    rng = np.random.default_rng(24)
    T, q, th, tips = stable_samples("base_tilt", np.array([0.05, 0.0, 0.0]), robot, 1, rng)
    data = MeasuredSet(*_repeat(6, T, q, tips + 1e-4, th + 1e-3))
    result = diagnose(robot, data)
    assert result.causes == () and result.operating_points == 1
    assert "no effect can be checked on held-out operating points" in result.summary()


def test_the_command_line_reports_outliers_and_keeps_them_when_asked(tmp_path, capsys):
    from snake_statics_core.cli.parser import main
    robot_file = config("experiment_12link")
    robot = load_robot_params(robot_file)
    rng = np.random.default_rng(21)
    data = noisy(*stable_samples("none", np.zeros(0), robot, 20, rng), rng)
    tips = np.array(data.tips)
    tips[4] += [0.008, 0.0, 0.0]
    head = ",".join([f"tension_{j + 1}" for j in range(4)] + ["qx", "qy", "qz", "qw", "tip_x", "tip_y", "tip_z"])
    rows = [",".join(repr(float(v)) for v in np.concatenate([data.tensions[i], data.orientations[i], tips[i]]))
            for i in range(20)]
    csv = tmp_path / "m.csv"
    csv.write_text(head + "\n" + "\n".join(rows) + "\n")
    for extra, expected in (([], [4]), (["--keep-outliers"], [])):
        out = tmp_path / f"d{len(extra)}.json"
        assert main(["diagnose", str(csv), "--config", str(robot_file), "--json", str(out), "--tip-sigma",
                     repr(TIP_NOISE), "--effects", "base_tilt", *extra]) == 0, capsys.readouterr().err
        assert [o["sample"] for o in json.loads(out.read_text())["outliers"]] == expected


def test_a_tracker_registered_off_base_link_is_named_with_its_rotation_and_translation(tmp_path):
    """Tips measured in a frame 3 deg and about 2 mm off base_link: measurement_frame, both parts named; the
    calibrated file moves measured tips back into base_link for every command."""
    import math
    from snake_statics_core.app.calibration import calibrated_parameter_file
    from snake_statics_core.io.config import parameter_text_values, robot_params_from_mapping
    from snake_statics_core.model.measured import tips_as_measured, tips_in_base
    robot = load_robot_params(config("experiment_12link"))
    rng = np.random.default_rng(41)
    axis = np.array([0.3, -0.8, 0.5]) / np.linalg.norm([0.3, -0.8, 0.5])
    x = np.concatenate([axis * math.radians(3.0), [0.0012, -0.0014, 0.0008]])
    data = noisy(*stable_samples("measurement_frame", x, robot, 24, rng), rng)
    result = diagnose(robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE)
    assert result.causes == ("measurement_frame",), result.summary()
    fitted = np.array(result.to_json()["parameters"]["measurement_frame"])
    std = np.array(result.to_json()["uncertainty"]["measurement_frame"])
    assert np.all(np.abs(fitted - x) < 4 * std + 1e-9), (fitted, x, std)
    assert result.verdict["explained"] is True
    values = parameter_text_values(calibrated_parameter_file(config("experiment_12link"), "data", result,
                                                             what="test"))
    calibrated = robot_params_from_mapping(values)
    np.testing.assert_allclose(calibrated.frame_rotation, fitted[:3])
    p = np.array([[0.01, -0.02, 0.1]])
    np.testing.assert_allclose(tips_in_base(calibrated, tips_as_measured(calibrated, p)), p, atol=1e-15)


def test_a_sweep_up_and_down_is_marked_loaded_and_unloaded_and_drawn_as_a_loop(tmp_path):
    """The report shows the history: repeats joined, each sample's last tension change, and the loop."""
    from snake_statics_core.cli.report import write_report
    from snake_statics_core.diagnosis.effects import effect, predict
    from snake_statics_core.diagnosis.statistics import loading, operating_points
    robot = load_robot_params(config("experiment_12link"))
    up = np.linspace(1.0, 3.0, 6)
    sweep = np.concatenate([up, up[::-1][1:], up[1:]])                   # up, down, up: 16 samples
    T = np.column_stack([np.full_like(sweep, 0.98), np.full_like(sweep, 0.98), np.full_like(sweep, 0.98), sweep])
    q = np.tile([0.0, 0.0, 0.0, 1.0], (len(sweep), 1))
    res, tips = predict(effect("none", robot), [], robot, T, q)
    lag = 0.0015 * np.sign(np.gradient(sweep))[:, None] * [0.0, 1.0, 0.0]   # the tip lags behind the sweep
    data = MeasuredSet(T, q, tips + lag, np.full_like(res.theta, np.nan), stamps=np.arange(len(sweep)) * 1.0)
    marks = loading(data)
    assert marks[0] == 0 and list(marks[1:6]) == [1] * 5 and list(marks[6:11]) == [-1] * 5
    assert int(operating_points(data).max()) + 1 == 6                       # each tension visited 2-3 times
    result = diagnose(robot, data, sigma_tip=TIP_NOISE)
    assert result.history is not None and result.history["disagree"] is True
    files = write_report(result, tmp_path / "rep")
    assert {f.name for f in files} == {"summary.txt", "diagnosis.json", "residuals.png", "shapes.png", "loop.png"}
    assert all(f.stat().st_size > 10_000 for f in files if f.suffix == ".png")


def test_sweeps_of_a_robot_with_joint_friction_name_the_friction_torque_and_are_explained():
    """Up/down sweeps of two cables, ground and wall mounted, 52 samples (24 repeat inputs), a hidden
    Coulomb friction of 2 mN m in every joint: the repeats disagree (said first), joint_friction is named,
    and the history model explains the data. The rows are shuffled in the file: the stamps order them."""
    import math
    from snake_statics_core.diagnosis.effects import effect, predict
    from snake_statics_core.model.geometry import axis_rotation, matrix_to_quaternion
    robot = load_robot_params(config("experiment_12link"))
    rng = np.random.default_rng(51)
    levels = np.linspace(1.0, 3.2, 7)
    sweep = np.concatenate([levels, levels[::-1][1:], levels[1:]])
    T = []
    for cable in (3, 1):
        for t in sweep:
            row = [0.98] * 4
            row[cable] = t
            T.append(row)
    T = np.array(T + T[:52 - len(T)])
    n = len(T)
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    q[n // 2:] = matrix_to_quaternion(axis_rotation(np.array([1.0, 0.0, 0.0]), math.pi / 2))
    res, tips = predict(effect("joint_friction", robot), [2e-3], robot, T, q)
    assert res.converged.all()
    shuffle = rng.permutation(n)
    data = MeasuredSet(T[shuffle], q[shuffle], (tips + rng.normal(0, TIP_NOISE, tips.shape))[shuffle],
                       (res.theta + rng.normal(0, THETA_NOISE, res.theta.shape))[shuffle],
                       stamps=np.arange(n, dtype=float)[shuffle])
    result = diagnose(robot, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE)
    assert result.causes == ("joint_friction",), result.summary()
    tau, std = result.to_json()["parameters"]["joint_friction"], result.to_json()["uncertainty"]["joint_friction"]
    assert abs(tau - 2e-3) < 4 * std + 1e-6
    assert result.verdict["explained"] is True and result.history["disagree"] is True
    assert result.summary().splitlines()[1].startswith("the repeated inputs disagree")


#: Three causes at once on the robot whose file ignores the link mass: the links weigh 3.8 g, load cell 2 reads
#: 1/0.9 of its tension (gain 0.9) and the tracker is registered 3 deg about y off base_link.
THREE = "link_mass+tension_gain+measurement_frame"
THREE_X = np.array([0.0038, 1.0, 0.9, 1.0, 1.0, 0.0, np.radians(3.0), 0.0, 0.0, 0.0, 0.0])


def test_three_causes_with_only_force_ratios_seen_are_named_and_explained():
    """With the link mass ignored every force of the nominal model is a free one: the weights and the gains
    times one factor give the same shapes, so the gains alone were 'not identifiable' and the selection
    named tension_bias in their place, leaving 4-6 times the noise unexplained. The factor is fixed by the
    cells' mean gain: the three are named, the ratios recovered, the scale said to be unknown."""
    nominal = load_robot_params(NO_GRAVITY)
    rng = np.random.default_rng(0)
    data = noisy(*stable_samples(THREE, THREE_X, nominal, 24, rng), rng)
    result = diagnose(nominal, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE, seed=1)
    doc = result.to_json()
    assert sorted(result.causes) == sorted(THREE.split("+")), result.summary()
    assert doc["fit"]["explained"] is True and doc["fit_nominal"]["explained"] is False
    gain, gain_sd = np.array(doc["parameters"]["tension_gain"]), np.array(doc["uncertainty"]["tension_gain"])
    assert abs(gain.mean() - 1.0) < 1e-12                          # the scale: the file's mean gain
    truth = THREE_X[1:5] / THREE_X[1:5].mean()                     # what the data fix: the gains' ratios
    assert np.all(np.abs(gain - truth) < 4 * gain_sd + 1e-4), (gain, truth, gain_sd)
    mass, mass_sd = doc["parameters"]["link_mass"], doc["uncertainty"]["link_mass"]
    assert abs(mass - 0.0038 / THREE_X[1:5].mean()) < 4 * mass_sd + 1e-6     # in the same scale
    assert abs(doc["parameters"]["measurement_frame"][1] - np.radians(3.0)) < np.radians(0.2)
    assert any("the data fix the forces' ratios only" in w for w in doc["warnings"])


#: A load cell's bias for its gain: on the 12-link robot a 6 g tip payload, load cell 2 reading 0.25 N high
#: (tension_bias -0.25 N) and the tracker 3 deg about y. Seed 1: alone, the cells' gains fit better than their
#: biases, and forward selection picked them first.
TWIN = "tip_payload+tension_bias+measurement_frame"
TWIN_X = np.array([0.006, 0.0, -0.25, 0.0, 0.0, 0.0, np.radians(3.0), 0.0, 0.0, 0.0, 0.0])


def twin_data(seed: int = 1, n: int = 24) -> MeasuredSet:
    robot = load_robot_params(config("experiment_12link"))
    rng = np.random.default_rng(seed)
    return noisy(*stable_samples(TWIN, TWIN_X, robot, n, rng), rng)


def test_a_cause_picked_for_its_near_twin_gives_way_once_the_others_are_chosen():
    """Forward selection kept its first pick, tension_gain, added the tracker and the payload and ended 5 times
    the noise unexplained; re-tested against the candidates in its place once the other two were chosen, the
    gain gives way to the bias: the right three, explained, the bias recovered."""
    robot = load_robot_params(config("experiment_12link"))
    result = diagnose(robot, twin_data(), sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE, seed=1)
    doc = result.to_json()
    assert sorted(result.causes) == sorted(TWIN.split("+")), result.summary()
    assert doc["fit"]["explained"] is True and doc["fit_nominal"]["explained"] is False
    assert [st["added"] for st in doc["selection"] if "added" in st][0] == "tension_gain"
    swap = [st for st in doc["selection"] if "replaced" in st]
    assert [(st["replaced"], st["by"]) for st in swap] == [("tension_gain", "tension_bias")]
    assert swap[0]["significant"] is True and swap[0]["likelihood_ratio"] > swap[0]["threshold"]
    bias, sd = np.array(doc["parameters"]["tension_bias"]), np.array(doc["uncertainty"]["tension_bias"])
    assert abs((bias[1] - bias[3]) - (-0.25)) < 4 * np.hypot(sd[1], sd[3]) + 1e-3    # what the data pin down
    assert doc["parameters"]["tip_mass"] == pytest.approx(0.006, abs=4 * doc["uncertainty"]["tip_mass"] + 2e-4)

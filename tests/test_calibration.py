"""The calibrated model back into every command: diagnose --write-config, and each calibrated key
(base_tilt, tension_gain, tension_bias, mu, geometry) in solve, solve --input, estimate-force, replay
and the estimator."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from snake_statics_core.cli.parser import main
from snake_statics_core.diagnosis.effects import effect, predict
from snake_statics_core.model.geometry import axis_rotation
from snake_statics_core.io import load_robot_params
from snake_statics_core.io.config import read_parameter_file
from snake_statics_core.model.kinematics import chain_frames
from snake_statics_core.solvers import solve_batch
from snake_statics_core.model.loads import gravity_in_base

from .conftest import config
from .test_diagnosis import THETA_NOISE, TIP_NOISE, _mountings, stable_samples

NOMINAL = config("experiment_12link")
#: One calibration of every kind (values like a diagnosis finds them).
CALIBRATION = {"base_tilt": [0.01, -0.05, 0.02], "tension_gain": [1.0, 0.9, 1.05, 1.0],
               "tension_bias": [0.05, -0.1, 0.0, 0.08], "mu": 0.08, "contact_radius": 0.0205}


def _stable_samples(name, x, params, n, seed):
    rng = np.random.default_rng(seed)
    return (rng, *stable_samples(name, x, params, n, rng))


def _write_csv(path, T, q, tips=None, thetas=None):
    header = [f"tension_{j + 1}" for j in range(4)] + ["qx", "qy", "qz", "qw"]
    if tips is not None:
        header += ["tip_x", "tip_y", "tip_z"]
    if thetas is not None:
        header += [f"theta_{k + 1}" for k in range(thetas.shape[1])]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for i in range(len(T)):
            row = list(T[i]) + list(q[i])
            row += [] if tips is None else list(tips[i])
            row += [] if thetas is None else list(thetas[i])
            w.writerow([repr(float(v)) for v in row])


def _read_estimates(path, n_joints=11):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    theta = np.array([[float(r[f"est_theta_{k + 1}"]) for k in range(n_joints)] for r in rows])
    tips = np.array([[float(r[f"est_tip_{a}"]) for a in "xyz"] for r in rows])
    return rows, theta, tips


def _calibrated_file(tmp_path, **values):
    node, nominal = read_parameter_file(NOMINAL)
    from snake_statics_core.io.config import parameter_file_text
    path = tmp_path / "calibrated.yaml"
    path.write_text(parameter_file_text(node, {**nominal, **values}))
    return path


def test_the_calibrated_keys_mean_what_the_conventions_say(tmp_path):
    """An oracle written from docs/CONVENTIONS.md alone: true = gain x measured + bias, gravity turned by
    Rot(v)^T after the IMU, friction mu, the corrected geometry."""
    cal = load_robot_params(_calibrated_file(tmp_path, **CALIBRATION))
    nominal = load_robot_params(NOMINAL)
    rng = np.random.default_rng(4)
    T = rng.uniform(0.8, 5.0, (8, 4))
    q = _mountings(rng, 8)
    v = np.array(CALIBRATION["base_tilt"])
    rot = axis_rotation(v / np.linalg.norm(v), np.linalg.norm(v))
    g = np.einsum("ij,ni->nj", rot, gravity_in_base(q, 9.8))                # Rot(v)^T g, row by row
    T_true = T * CALIBRATION["tension_gain"] + CALIBRATION["tension_bias"]
    oracle = solve_batch(nominal.replace(contact_radius=0.0205), T_true, g, friction=0.08)
    res, tips = predict(effect("none", cal), [], cal, T, q)
    assert oracle.converged.all() and res.converged.all()
    np.testing.assert_allclose(res.theta, oracle.theta, atol=1e-10)
    # and they change the answer: a test that cannot fail otherwise
    plain, _ = predict(effect("none", nominal), [], nominal, T, q)
    assert np.max(np.abs(plain.theta - res.theta)) > 1e-2


def test_every_command_runs_the_calibrated_model(tmp_path, capsys):
    cal_path = _calibrated_file(tmp_path, **CALIBRATION)
    cal = load_robot_params(cal_path)
    rng = np.random.default_rng(8)
    _, T, q, theta, tips = _stable_samples("none", [], cal, 6, 8)
    # solve, one sample
    capsys.readouterr()
    assert main(["solve", "--config", str(cal_path), "--tensions", ",".join(repr(float(v)) for v in T[0]),
                 "--orientation", ",".join(repr(float(v)) for v in q[0]), "--json"]) == 0
    np.testing.assert_allclose(json.loads(capsys.readouterr().out)["theta"], theta[0], atol=1e-9)
    # solve --input
    data = tmp_path / "in.csv"
    _write_csv(data, T, q)
    assert main(["solve", "--config", str(cal_path), "--input", str(data), "--output", str(tmp_path / "o.csv")]) == 0
    _, est_theta, est_tips = _read_estimates(tmp_path / "o.csv")
    np.testing.assert_allclose(est_theta, theta, atol=1e-9)
    np.testing.assert_allclose(est_tips, tips, atol=1e-12)
    # estimate-force: data of the calibrated robot with no force give a force within its noise of zero
    meas = tmp_path / "meas.csv"
    _write_csv(meas, T, q, tips=tips + rng.normal(0.0, TIP_NOISE, tips.shape))
    assert main(["estimate-force", str(meas), "--config", str(cal_path), "--output", str(tmp_path / "f.csv"),
                 "--tip-sigma", repr(TIP_NOISE)]) == 0
    assert np.median(_force_chi2(tmp_path / "f.csv")) < 8.0          # chi^2_3 of zero force: median 2.4
    assert main(["estimate-force", str(meas), "--config", str(NOMINAL), "--output", str(tmp_path / "g.csv"),
                 "--tip-sigma", repr(TIP_NOISE)]) == 0
    assert np.median(_force_chi2(tmp_path / "g.csv")) > 30.0         # the nominal model sees a force
    capsys.readouterr()


def _force_chi2(path):
    """F^T C^-1 F per row of an estimate-force output: the force against zero."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    chi2 = []
    for r in rows:
        F = np.array([float(r[f"est_force_{a}"]) for a in "xyz"])
        c = [float(r[f"cov_force_{k}"]) for k in ("xx", "xy", "xz", "yy", "yz", "zz")]
        C = np.array([[c[0], c[1], c[2]], [c[1], c[3], c[4]], [c[2], c[4], c[5]]])
        chi2.append(float(F @ np.linalg.solve(C, F)))
    return chi2


def test_replay_and_the_estimator_run_the_calibrated_model(tmp_path):
    from snake_statics_core.io import messages as M
    from snake_statics_core.io.bag import jazzy_typestore, write_messages
    from snake_statics_core.app.replay import replay
    cal = load_robot_params(_calibrated_file(tmp_path, **CALIBRATION))
    _, T, q, theta, _ = _stable_samples("none", [], cal, 5, 9)
    types = M.rosbags_types(jazzy_typestore())
    s = 1_700_000_000 * 10**9
    items = []
    for i in range(len(T)):
        t = s + i * 10**8
        items.append(("base_orientation", t, M.orientation(types, t, q[i])))
        items.append(("cable_tensions", t + 1000, M.tensions(types, t + 1000, T[i])))
    write_messages(tmp_path / "rec", items)
    out = replay(tmp_path / "rec", cal, None)
    assert out.converged.all()
    np.testing.assert_allclose(out.theta, theta, atol=1e-9)


def test_diagnose_write_config_closes_the_loop(tmp_path, capsys):
    """A base tilted 3 deg and a load cell reading 10 % high: the calibrated file explains the data,
    and solve --input with it reproduces the diagnosis' own fit."""
    nominal = load_robot_params(NOMINAL)
    x = np.array([0.0, math.radians(3.0), 0.0, 1.0, 1.0, 1.0 / 1.1, 1.0])
    rng, T, q, theta, tips = _stable_samples("base_tilt+tension_gain", x, nominal, 24, 12)
    tips_m = tips + rng.normal(0.0, TIP_NOISE, tips.shape)
    theta_m = theta + rng.normal(0.0, THETA_NOISE, theta.shape)
    data = tmp_path / "measured.csv"
    _write_csv(data, T, q, tips_m, theta_m)
    out = tmp_path / "calibrated.yaml"
    assert main(["diagnose", str(data), "--config", str(NOMINAL), "--json", str(tmp_path / "d.json"),
                 "--tip-sigma", repr(TIP_NOISE), "--theta-sigma", repr(THETA_NOISE),
                 "--effects", "base_tilt", "tension_gain", "link_mass", "tension_bias",
                 "--write-config", str(out)]) == 0
    doc = json.loads((tmp_path / "d.json").read_text())
    assert sorted(doc["causes"]) == ["base_tilt", "tension_gain"], doc["summary"]
    assert doc["fit"]["explained"] is True
    text = out.read_text()
    assert text.startswith("# ") and "causes: " in text
    node, values = read_parameter_file(out)
    assert node == "/**"                         # serves the node under any namespace, like the shipped files
    _, nominal_values = read_parameter_file(NOMINAL)
    assert {k: v for k, v in values.items() if k not in ("base_tilt", "tension_gain")} == nominal_values
    np.testing.assert_allclose(values["base_tilt"], doc["parameters"]["base_tilt"], rtol=0, atol=0)
    cal = load_robot_params(out)
    assert cal.tension_gain[2] == pytest.approx(1 / 1.1, abs=0.01)
    from snake_statics_core.io.urdf import robot_urdf             # the calibrated robot description, beside it
    urdf = out.with_suffix(".urdf").read_text()
    assert urdf == robot_urdf(cal, comment="calibrated.yaml by snake-statics diagnose")
    # every command with the calibrated file: solve --input gives the diagnosis' in-sample prediction
    assert main(["solve", "--config", str(out), "--input", str(data), "--output", str(tmp_path / "o.csv")]) == 0
    _, _, est_tips = _read_estimates(tmp_path / "o.csv")
    extended = doc["extended"]["in_sample"]["tip_rmse"]
    rms = float(np.sqrt(np.mean(np.sum((est_tips - tips_m) ** 2, axis=1))))
    assert rms == pytest.approx(extended, rel=1e-6)
    assert rms < 2.0 * math.sqrt(3) * TIP_NOISE
    # an existing output is kept without --force
    assert main(["diagnose", str(data), "--config", str(NOMINAL), "--json", str(tmp_path / "e.json"),
                 "--write-config", str(out)]) == 1
    assert "--write-config" in capsys.readouterr().err


def test_a_physically_invalid_fit_is_refused_and_reported(tmp_path):
    """The tip is pulled up by 6 g's weight (a negative tip mass would fit): tip_payload is refused,
    and nothing explains the data."""
    from snake_statics_core.diagnosis import diagnose
    from snake_statics_core.model.measured import MeasuredSet
    nominal = load_robot_params(NOMINAL)
    rng = np.random.default_rng(21)
    n = 16
    T = rng.uniform(0.8, 5.0, (n, 4))
    q = _mountings(rng, n)
    g = gravity_in_base(q, nominal.gravity)
    lift = -0.006 * g                                            # up, whatever the mounting
    res = solve_batch(nominal, T, g, tip_force=lift)
    assert res.converged.all()
    tips = chain_frames(nominal, res.theta).tip
    data = MeasuredSet(T, q, tips + rng.normal(0.0, TIP_NOISE, tips.shape),
                       res.theta + rng.normal(0.0, THETA_NOISE, res.theta.shape))
    result = diagnose(nominal, data, sigma_tip=TIP_NOISE, sigma_theta=THETA_NOISE, effects=("tip_payload",))
    doc = result.to_json()
    assert doc["causes"] == [] and doc["fit"]["explained"] is False
    assert [r["effect"] for r in doc["refused"]] == ["tip_payload"]
    assert "tip_mass below 0" in doc["refused"][0]["reason"]
    assert "refused: tip_payload" in result.summary()
    assert "a cause outside the list" in result.summary()


def test_the_node_runs_the_calibrated_model(tmp_path):
    """The node reads the calibrated keys from the same file (a tilted, ceiling-mounted IMU sample)."""
    pytest.importorskip("rclpy")
    from sensor_msgs.msg import Imu, JointState
    from snake_statics_ros.node import SnakeStaticsNode
    from .ros_harness import Harness, overrides_from_file
    from .test_node import imu_msg, tensions_msg
    cal_path = _calibrated_file(tmp_path, **CALIBRATION)
    cal = load_robot_params(cal_path)
    T, q = np.array([1.2, 0.9, 1.1, 2.0]), np.array([1.0, 0.0, 0.0, 0.0])
    res, _ = predict(effect("none", cal), [], cal, T[None], q[None])
    h = Harness(SnakeStaticsNode, overrides_from_file(cal_path))
    try:
        got = h.record(JointState, "joint_states")
        pub_t, pub_q = h.publisher(JointState, "cable_tensions"), h.publisher(Imu, "base_orientation")
        h.wait_for_subscribers("cable_tensions")
        h.wait_for_subscribers("base_orientation")
        assert h.spin_until(lambda: h.node.count_subscribers("joint_states") > 0)
        pub_q.publish(imu_msg(q, sec=10, nanosec=0))
        h.spin_for(0.3)
        pub_t.publish(tensions_msg(T, sec=10, nanosec=500))
        assert h.spin_until(lambda: len(got) > 0, timeout=5.0)
        np.testing.assert_allclose(got[-1].position, res.theta[0], atol=1e-9)
        values = {p.name: p.value for p in h.node.get_parameters(["base_tilt", "tension_gain", "tension_bias",
                                                                   "mu", "contact_radius"])}
        assert list(values["tension_gain"]) == CALIBRATION["tension_gain"] and values["mu"] == CALIBRATION["mu"]
    finally:
        h.close()

"""Offline replay of the tip-load outputs: tip_compliance, estimated_tip_wrench, tip_wrench_covariance.

The written recording is read back with the independent mcap / mcap-ros2-support readers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from snake_statics_core import chain_frames, gravity_in_base, solve_batch
from snake_statics_core.analysis.force_estimation import estimate_tip_forces
from snake_statics_core.io import messages as M
from snake_statics_core.io.bag import jazzy_typestore, write_messages
from snake_statics_core.app.replay import replay
from snake_statics_core.app.estimator import EstimatorSettings

TS = jazzy_typestore()
TYPES = M.rosbags_types(TS)
T0 = 2_000_000_000_000
S_TIP, S_TH = 3e-4, math.radians(0.3)


def _recording(params, n=6, seed=4):
    """Tensions, one orientation, and for each sample a tip and an angle measurement of a hidden force."""
    rng = np.random.default_rng(seed)
    q = np.array([0.0, 0.0, 0.0, 1.0])
    T = rng.uniform(0.8, 3.0, (n, 4))
    F = rng.uniform(-0.08, 0.08, (n, 3))
    g = np.tile(gravity_in_base(q, params.gravity), (n, 1))
    res = solve_batch(params, T, g, tip_force=F)
    assert res.converged.all()
    tips = chain_frames(params, res.theta).tip + S_TIP * rng.normal(size=(n, 3))
    thetas = res.theta + S_TH * rng.normal(size=res.theta.shape)
    items = [("base_orientation", T0 - 10, M.orientation(TYPES, T0 - 10, q))]
    for i in range(n):
        t = T0 + i * 100_000_000
        items.append(("cable_tensions", t, M.tensions(TYPES, t, T[i])))
        items.append(("measured_joint_states", t + 2_000_000, M.measured_joints(TYPES, t + 1_000_000, thetas[i])))
        items.append(("measured_tip_pose", t + 3_000_000, M.measured_tip(TYPES, t + 1_000_000, tips[i])))
    return items, T, g, tips, thetas


def test_replay_writes_the_estimated_wrench_of_every_measurement(tmp_path, experiment_robot):
    mcap_reader = pytest.importorskip("mcap.reader")
    decoder = pytest.importorskip("mcap_ros2.decoder")
    items, T, g, tips, thetas = _recording(experiment_robot)
    write_messages(tmp_path / "in", items)
    res = replay(tmp_path / "in", experiment_robot, tmp_path / "out",
                 settings=EstimatorSettings(measured_tip_sigma=S_TIP, measured_theta_sigma=S_TH))
    assert res.converged.all() and not res.rejected
    # each measurement message is estimated on its own: angles, then the tip, per sample
    n = len(T)
    nan3, nanj = np.full((n, 3), np.nan), np.full_like(thetas, np.nan)
    by_angles = estimate_tip_forces(experiment_robot, T, g, nan3, thetas, sigma_tip=S_TIP, sigma_theta=S_TH)
    by_tip = estimate_tip_forces(experiment_robot, T, g, tips, nanj, sigma_tip=S_TIP, sigma_theta=S_TH)
    path = next((tmp_path / "out").glob("*.mcap"))
    got: dict[str, list] = {}
    with path.open("rb") as fh:
        reader = mcap_reader.make_reader(fh, decoder_factories=[decoder.DecoderFactory()])
        for _, channel, message, ros_msg in reader.iter_decoded_messages(
                topics=["/estimated_tip_wrench", "/tip_wrench_covariance", "/tip_compliance"]):
            got.setdefault(channel.topic, []).append((message.log_time, ros_msg))
    assert len(got["/tip_compliance"]) == n and len(got["/estimated_tip_wrench"]) == 2 * n
    wrenches = [m for _, m in got["/estimated_tip_wrench"]]
    covs = [m for _, m in got["/tip_wrench_covariance"]]
    for i in range(n):
        for k, est in ((2 * i, by_angles), (2 * i + 1, by_tip)):
            w = wrenches[k]
            assert w.header.stamp.sec * 10**9 + w.header.stamp.nanosec == T0 + i * 100_000_000 + 1_000_000
            assert w.header.frame_id == "base_link" and (w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z) == (0.0, 0.0, 0.0)   # not estimated: zero, never NaN
            f = [w.wrench.force.x, w.wrench.force.y, w.wrench.force.z]
            # to the estimator's tolerance (other rows share its batch here): 1e-6 of mN-sized errors
            np.testing.assert_allclose(f, est.force[i], rtol=1e-6, atol=1e-9)
            np.testing.assert_allclose(np.reshape(covs[k].data, (3, 3)), est.covariance[i], rtol=1e-5)
            assert [d.label for d in covs[k].layout.dim] == ["force", "force"]


def test_a_rejected_measurement_says_its_key_and_what_to_set(experiment_robot):
    """The node logs this message: the documented key (wrench_no_noise, not the outcome's own word) and, where a
    setting is missing, which one."""
    from types import SimpleNamespace
    from snake_statics_core.app.estimator import Estimator
    est = Estimator(experiment_robot, EstimatorSettings())                 # no measurement noise set
    stamp = SimpleNamespace(sec=5, nanosec=0)
    tensions = SimpleNamespace(header=SimpleNamespace(stamp=stamp, frame_id=""), name=[], position=[], velocity=[],
                               effort=[0.98, 0.98, 0.98, 1.96])
    assert est.tension_message(tensions, now=0.0).ok
    out = est.measurement(5_000_000_000, np.array([0.0, -0.1, 0.09]), None, now=0.0)
    assert out.rejection.value == "wrench_no_noise" and "measured_tip_sigma" in out.message, out.message
    assert out.message.startswith("estimated_tip_wrench: wrench_no_noise: "), out.message


def test_measurements_without_their_noise_are_counted_not_dropped(tmp_path, experiment_robot):
    items, *_ = _recording(experiment_robot, n=3)
    write_messages(tmp_path / "in", items)
    res = replay(tmp_path / "in", experiment_robot, tmp_path / "out",
                 settings=EstimatorSettings(measured_theta_sigma=S_TH))
    assert res.rejected == {"wrench_no_noise": 3}
    late = replay(tmp_path / "in", experiment_robot, None,
                  settings=EstimatorSettings(measured_tip_sigma=S_TIP, measured_theta_sigma=S_TH,
                                             max_measurement_age=1e-4))   # measurements are 1 ms after their tensions
    assert late.rejected == {"wrench_no_tensions": 6}

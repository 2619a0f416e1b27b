"""Offline replay of recordings (rosbags), and the live path through the node."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from snake_statics_core import make_load, solve, tip_pose
from snake_statics_core.errors import DataFormatError
from snake_statics_core.io import messages as M
from snake_statics_core.io.bag import jazzy_typestore, recording_messages, write_messages
from snake_statics_core.io.conversions import measured_tip_from_message
from snake_statics_core.app.estimator import EstimatorSettings
from snake_statics_core.app.measured import measured_samples
from snake_statics_core.app.replay import replay

from .conftest import CEILING, GROUND, ROOT, WALL, config

TS = jazzy_typestore()
TYPES = M.rosbags_types(TS)
T0 = 1_000_000_000_000


def _items(n=30, *, orientation=True, nan_at=None, dup_at=None, back_at=None):
    rng = np.random.default_rng(3)
    items = []
    quats = [GROUND, WALL, CEILING]
    for i in range(n):
        t = T0 + i * 50_000_000
        if orientation and i % 10 == 0:
            items.append(("base_orientation", t - 1000, M.orientation(TYPES, t - 1000, np.array(quats[(i // 10) % 3]))))
        tension = rng.uniform(0.9, 4.0, 4)
        if i == nan_at:
            tension[2] = math.nan
        stamp = t
        if i == dup_at:
            stamp = T0 + (i - 1) * 50_000_000
        if i == back_at:
            stamp = T0 - 5
        items.append(("cable_tensions", t, M.tensions(TYPES, stamp, tension)))
    return items


def _direct(params, rec_items):
    """Each tension message solved directly, with the orientation it should be paired with."""
    out = {}
    q = np.array(GROUND)
    for topic, _, msg in sorted(rec_items, key=lambda it: it[1]):
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        if topic == "base_orientation":
            o = msg.orientation
            q = np.array([o.x, o.y, o.z, o.w])
        else:
            res = solve(params, make_load(params, msg.effort, q))
            out[stamp] = (res.theta, tip_pose(params, res.theta)[0])
    return out


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_replay_equals_direct_solves(tmp_path, experiment_robot, storage):
    items = _items()
    write_messages(tmp_path / "in", items, storage=storage)
    res = replay(tmp_path / "in", experiment_robot, tmp_path / "out", storage=storage)
    assert res.converged.all() and not res.rejected
    direct = _direct(experiment_robot, items)
    assert sorted(direct) == res.stamps.tolist()
    for i, stamp in enumerate(res.stamps):
        np.testing.assert_allclose(res.theta[i], direct[int(stamp)][0], atol=1e-10)
        np.testing.assert_allclose(res.tips[i], direct[int(stamp)][1], atol=1e-12)
    # the written recording: all inputs plus three outputs per tension message, stamps copied
    from rosbags.highlevel import AnyReader
    with AnyReader([tmp_path / "out"], default_typestore=TS) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {"/cable_tensions": 30, "/base_orientation": 3, "/joint_states": 30, "/tip_pose": 30,
                          "/backbone": 30, "/tip_pose_with_covariance": 30, "/tip_compliance": 30}
        covs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                if c.topic == "/tip_pose_with_covariance"]
        tips = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                if c.topic == "/tip_pose"]
        compliance = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                      if c.topic == "/tip_compliance"]
    from snake_statics_core.analysis.compliance import tip_compliance
    q = res.orientations[-1]
    C_last = tip_compliance(experiment_robot, make_load(experiment_robot, items[-1][2].effort, q), res.theta[-1])
    np.testing.assert_allclose(np.asarray(compliance[-1].data).reshape(3, 3), C_last, rtol=1e-10)
    assert [d.label for d in compliance[-1].layout.dim] == ["position", "force"]
    from snake_statics_core.analysis.uncertainty import tip_covariance      # what the node publishes, by default noise
    cov_last = tip_covariance(experiment_robot, make_load(experiment_robot, items[-1][2].effort, q), res.theta[-1], q,
                              tension_stddev=0.01)
    np.testing.assert_allclose(np.asarray(covs[-1].pose.covariance).reshape(6, 6), cov_last, rtol=1e-9, atol=1e-18)
    assert covs[-1].header.frame_id == "base_link"
    got = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: m for m in tips}
    for stamp, (_, tip) in direct.items():
        p = got[stamp].pose.position
        np.testing.assert_allclose([p.x, p.y, p.z], tip, atol=1e-12)
        assert got[stamp].header.frame_id == "base_link"
    meta = (tmp_path / "out" / "metadata.yaml").read_text()
    assert "version: 9" in meta and "offered_qos_profiles" in meta and "reliability: reliable" in meta


def test_single_file_recording_and_csv(tmp_path, experiment_robot, capsys):
    write_messages(tmp_path / "in", _items(10))
    single = tmp_path / "in" / "in.mcap"
    from snake_statics_core.cli.parser import main
    code = main(["replay", str(single), "--config", str(config("experiment_12link")), "--out",
                 str(tmp_path / "out"), "--csv", str(tmp_path / "est.csv"), "--storage", "sqlite3"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "10 of 10 tension messages estimated" in out
    lines = (tmp_path / "est.csv").read_text().splitlines()
    assert len(lines) == 11 and lines[0].startswith("stamp,est_theta_1")


def test_bad_messages_are_counted_not_dropped_silently(tmp_path, experiment_robot):
    write_messages(tmp_path / "in", _items(30, nan_at=5, dup_at=12, back_at=20))
    res = replay(tmp_path / "in", experiment_robot, None)
    # the time jump back is a restart: processed and counted, not rejected; the message after
    # it goes forward again and is paired like any other
    assert len(res.stamps) == 28 and res.counts["time_jumps"] == 1
    assert res.rejected == {"tensions_not_finite": 1, "duplicate_stamp": 1}


def test_stale_orientation_is_counted(tmp_path, experiment_robot):
    items = _items(30)      # orientations every 0.5 s
    write_messages(tmp_path / "in", items)
    res = replay(tmp_path / "in", experiment_robot, None, settings=EstimatorSettings(max_orientation_age=0.2))
    assert "orientation_stale" in res.rejected
    assert int(np.count_nonzero(res.converged)) + sum(res.rejected.values()) == 30


def test_missing_topic_wrong_type_and_truncation(tmp_path, experiment_robot):
    write_messages(tmp_path / "no_tensions", [it for it in _items(5) if it[0] != "cable_tensions"])
    with pytest.raises(DataFormatError, match="no topic /cable_tensions"):
        replay(tmp_path / "no_tensions", experiment_robot, None)
    pose = M.measured_tip(TYPES, T0, np.zeros(3))
    write_messages(tmp_path / "wrong", [("cable_tensions", T0, pose)])
    with pytest.raises(DataFormatError, match="expected sensor_msgs/msg/JointState"):
        replay(tmp_path / "wrong", experiment_robot, None)
    write_messages(tmp_path / "good", _items(30))
    cut = tmp_path / "cut"
    shutil.copytree(tmp_path / "good", cut)
    data = (cut / "good.mcap").read_bytes()
    (cut / "good.mcap").write_bytes(data[: len(data) // 2])
    with pytest.raises(DataFormatError):
        replay(cut, experiment_robot, None)
    with pytest.raises(DataFormatError, match="no such recording"):
        replay(tmp_path / "absent", experiment_robot, None)


def test_topic_names_are_configurable(tmp_path, experiment_robot):
    from snake_statics_core.io.bag import TopicNames
    items = [("/arm/tensions" if t == "cable_tensions" else t, s, m) for t, s, m in _items(5, orientation=False)]
    write_messages(tmp_path / "in", items)
    res = replay(tmp_path / "in", experiment_robot, tmp_path / "out",
                 topics=TopicNames(cable_tensions="/arm/tensions", tip_pose="arm/tip"))
    assert res.converged.all() and len(res.stamps) == 5
    assert "/arm/tip" in (tmp_path / "out" / "metadata.yaml").read_text()


def test_output_must_not_exist(tmp_path, experiment_robot):
    from snake_statics_core.errors import OutputError
    write_messages(tmp_path / "in", _items(3))
    (tmp_path / "out").mkdir()
    with pytest.raises(OutputError, match="exists"):
        replay(tmp_path / "in", experiment_robot, tmp_path / "out")


def test_an_interrupted_replay_leaves_nothing_behind(tmp_path, experiment_robot):
    write_messages(tmp_path / "in", _items(40))

    def interrupt(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        replay(tmp_path / "in", experiment_robot, tmp_path / "out", progress=interrupt)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


# ---- the bundled examples -------------------------------------------------------------------

EXAMPLES = ROOT / "msg_examples"


def _measured_tips(path) -> dict[int, np.ndarray]:
    return dict(measured_tip_from_message(msg) for key, _, msg in recording_messages(path) if key == "measured_tip_pose")


def test_bundled_recordings_are_small_and_complete(experiment_robot):
    total = sum(f.stat().st_size for f in (EXAMPLES / "recordings").rglob("*") if f.is_file())
    assert total < 5 * 2**20
    for name in ("sweep_ground", "sweep_ceiling"):
        res = replay(EXAMPLES / "recordings" / name, experiment_robot, None)
        assert len(res.stamps) > 500 and res.converged.all()
        assert set(res.rejected) == {"wrench_no_noise"}     # no message refused; no noise given for the wrench
        tensions, _, tips, thetas, rejected = measured_samples(EXAMPLES / "recordings" / name, experiment_robot)
        assert len(tips) == 3 and np.isfinite(tips).all() and np.isfinite(thetas).any(axis=1).all()   # Table 3's
        tips_by_stamp = _measured_tips(EXAMPLES / "recordings" / name)                                # three
        assert len(tips_by_stamp) == 3 and set(tips_by_stamp) <= set(res.stamps.tolist())             # experiments
    res = replay(EXAMPLES / "recordings" / "turning_base", experiment_robot, None)
    assert res.counts["orientations"] > 1000


def test_sweep_measurements_match_the_paper(experiment_robot):
    """At Table 3's payloads the replayed estimates are the paper's Est. columns."""
    res = replay(EXAMPLES / "recordings" / "sweep_ceiling", experiment_robot, None)
    measured = _measured_tips(EXAMPLES / "recordings" / "sweep_ceiling")
    index = {int(s): i for i, s in enumerate(res.stamps)}
    first = sorted(measured)[0]
    tip = res.tips[index[first]] * 1000
    np.testing.assert_allclose(tip, [0.0, -35.87, 155.18], atol=0.006)      # Table 3, C-M Est.1, x/y/z [mm]
    np.testing.assert_allclose(measured[first] * 1000, [0.05, -38.40, 155.12], atol=1e-9)  # C-M Exp.1


def test_example_messages_parse_into_ros_messages():
    rclpy = pytest.importorskip("rclpy")  # noqa: F841
    import importlib
    import yaml
    files = sorted((EXAMPLES / "messages").glob("*.yaml"))
    assert {f.stem for f in files} >= {"cable_tensions", "base_orientation", "joint_states", "tip_pose", "backbone",
                                       "tip_pose_with_covariance"}

    def fill(msg, values):
        for key, value in values.items():
            current = getattr(msg, key)
            if isinstance(value, dict):
                fill(current, value)
            elif isinstance(value, list) and value and isinstance(value[0], dict):
                cls = type(msg).SLOT_TYPES[list(msg.get_fields_and_field_types()).index(key)].value_type
                module = importlib.import_module(".".join(cls.namespaces))
                setattr(msg, key, [fill(getattr(module, cls.name)(), v) for v in value])
            else:
                setattr(msg, key, value)
        return msg

    for f in files:
        msgtype = f.read_text().splitlines()[0].split()[1]
        pkg, _, name = msgtype.split("/")
        cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
        fill(cls(), yaml.safe_load(f.read_text()))


def test_batched_cdr_is_byte_identical_to_rosbags(experiment_robot):
    """The replay's fast encoder writes exactly what rosbags makes of the shared builders' messages."""
    from snake_statics_core import chain_frames
    from snake_statics_core.model.geometry import matrix_to_quaternion
    from snake_statics_core.io.cdr import CDR_TYPES, encode_outputs
    from snake_statics_core.app.estimates import pack_estimates
    from snake_statics_core.solvers import BatchSolveResult
    rng = np.random.default_rng(11)
    theta = rng.uniform(-0.6, 0.6, (25, 11))
    stamps = rng.integers(1, 2**40, 25) * 1000 + rng.integers(0, 1000, 25)
    fr = chain_frames(experiment_robot, theta)
    quats = matrix_to_quaternion(fr.rotations)
    backbone = np.concatenate([np.zeros((25, 1, 3)), fr.positions, fr.tip[:, None, :]], axis=1)
    path_q = np.concatenate([np.tile([0.0, 0.0, 0.0, 1.0], (25, 1, 1)), quats, quats[:, -1:, :]], axis=1)
    solved = BatchSolveResult(theta, np.ones(25, dtype=bool), np.zeros(25, dtype=np.int64), np.zeros(25), ("",) * 25,
                              "newton")
    from snake_statics_core.model.kinematics import backbone_points
    batch = pack_estimates(experiment_robot, stamps, solved, (backbone_points(experiment_robot, theta), path_q))
    ests = [batch.row(i) for i in range(25)]
    np.testing.assert_array_equal(batch.backbone, backbone)
    np.testing.assert_array_equal(batch.path_orientations, path_q)
    for frame in ("base_link", "a_much_longer_frame_name_x"):
        fast = encode_outputs(TS, ests[0], frame, stamps, theta, backbone, path_q)
        builders = {"joint_states": M.joint_state, "tip_pose": M.tip_pose, "backbone": M.backbone}
        for key, msgtype in CDR_TYPES.items():
            for i, est in enumerate(ests):
                assert fast[key][i] == bytes(TS.serialize_cdr(builders[key](TYPES, est, frame), msgtype)), (key, i)
    # one row at a time (the live node's path: kept buffers, written in place), the covariance message too,
    # in an order that would show a number left behind by the row before
    from dataclasses import replace
    from snake_statics_core.io.cdr import COVARIANCE_TYPE, OutputEncoder
    covs = rng.normal(size=(25, 6, 6))
    encoder = OutputEncoder(TS, replace(ests[0], tip_covariance=covs[0]), "base_link")
    builders["tip_pose_with_covariance"] = M.tip_pose_with_covariance
    types = {**CDR_TYPES, "tip_pose_with_covariance": COVARIANCE_TYPE}
    for i in [3, 0, 24, 3, 7]:
        for keys in (None, {"tip_pose"}, {"backbone", "tip_pose_with_covariance"}):
            row = encoder.encode(stamps[i:i + 1], theta[i:i + 1], backbone[i:i + 1], path_q[i:i + 1], covs[i:i + 1],
                                 keys=keys)
            assert set(row) == (set(types) if keys is None else keys)
            est = replace(ests[i], tip_covariance=covs[i])
            for key, data in row.items():
                assert data == [bytes(TS.serialize_cdr(builders[key](TYPES, est, "base_link"), types[key]))], (key, i)


@pytest.mark.parametrize("name", ["SIGTERM", "SIGHUP", "SIGQUIT"])
def test_a_signal_during_replay_exits_128_plus_it_and_leaves_no_output(tmp_path, name):
    """A signal from outside, while the output recording is being written (SIGHUP and SIGQUIT left hidden
    partial files behind forever)."""
    import signal
    import subprocess
    import sys
    import time
    rng = np.random.default_rng(0)
    items = [("cable_tensions", T0 + i * 1_000_000, M.tensions(TYPES, T0 + i * 1_000_000, rng.uniform(1, 3, 4)))
             for i in range(20_000)]
    write_messages(tmp_path / "in", items)
    before = sorted(p.name for p in (tmp_path / "in").iterdir())
    proc = subprocess.Popen([sys.executable, "-m", "snake_statics_core", "replay", str(tmp_path / "in"), "--config",
                             str(config("experiment_12link")), "--out", str(tmp_path / "out")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        partial = []
        while proc.poll() is None and not partial:         # wait until the output is being written
            partial = [p for p in tmp_path.iterdir() if p.name.startswith(".out.partial-")]
            time.sleep(0.005)
        assert partial, "the replay ended before its output was written"
        signum = getattr(signal, name)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
    finally:                                               # (a failed test leaves no process behind)
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 128 + signum, err
    assert err.startswith("error: terminated") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]
    assert sorted(p.name for p in (tmp_path / "in").iterdir()) == before


def test_a_recordings_tensions_read_from_their_bytes_as_rosbags_reads_them():
    """The replay and diagnose take cable_tensions as the node does, as bytes read by the compiled reader
    (io.conversions.TensionInput): for random JointStates serialised by rosbags (names in any order, a driver's
    other joints among them, or none) the bytes give what the fields of rosbags' own deserialisation give (an
    independent reader): the same tensions, or the same rejection."""
    from snake_statics_core.errors import RejectedInput
    from snake_statics_core.io.conversions import TensionInput
    rng = np.random.default_rng(17)
    reader = TensionInput(("cable_1", "cable_2", "cable_3", "cable_4"))
    js = TS.types["sensor_msgs/msg/JointState"]
    header, stamp = TS.types["std_msgs/msg/Header"], TS.types["builtin_interfaces/msg/Time"]
    pool = ["cable_1", "cable_2", "cable_3", "cable_4", "wrist", "ü_joint"]
    for i in range(300):
        names = list(rng.permutation(pool)[:int(rng.integers(3, 7))]) if i % 3 else []
        n = len(names) or int(rng.integers(3, 6))
        msg = js(header=header(stamp=stamp(sec=int(rng.integers(0, 2**31)), nanosec=int(rng.integers(0, 10**9))),
                               frame_id=["", "base_link", "x"][i % 3]),
                 name=names, position=rng.normal(size=n * int(rng.integers(0, 2))),
                 velocity=rng.normal(size=n * int(rng.integers(0, 2))), effort=rng.uniform(-0.2, 5, n))
        data = bytes(TS.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
        outcome = []
        for given in (data, TS.deserialize_cdr(data, "sensor_msgs/msg/JointState")):
            out = np.full(4, np.nan)
            try:
                outcome.append((reader.read(given, out), out.tolist()))
            except RejectedInput as err:
                outcome.append((err.reason, str(err)))
        assert outcome[0] == outcome[1], (i, outcome)


def test_a_recorded_tension_message_that_is_no_joint_state_is_a_damaged_recording(tmp_path, capsys):
    """Bytes on cable_tensions that do not read as a JointState: one error line naming the recording,
    no output and no traceback."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from snake_statics_core.cli.parser import main
    good = bytes(TS.serialize_cdr(M.tensions(TYPES, T0, np.array([1.0, 1.0, 1.0, 2.0])), "sensor_msgs/msg/JointState"))
    with Writer(tmp_path / "in", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/cable_tensions", "sensor_msgs/msg/JointState", typestore=TS)
        writer.write(conn, T0, good)
        writer.write(conn, T0 + 10**6, good[:30])                    # cut short inside the names
    rc = main(["replay", str(tmp_path / "in"), "--config", str(config("experiment_12link")), "--out",
               str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc != 0 and not (tmp_path / "out").exists()
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and "in" in lines[0] and "Traceback" not in err, err


def test_a_replay_that_writes_nothing_gives_the_rows_of_one_that_writes(tmp_path, experiment_robot):
    """Without an output recording the replay makes no output messages, covariances or compliances; its
    rows, counts and rejections are those of the replay that writes them."""
    write_messages(tmp_path / "in", _items(40, nan_at=5, dup_at=9))
    quiet = replay(tmp_path / "in", experiment_robot, None)
    written = replay(tmp_path / "in", experiment_robot, tmp_path / "out")
    assert quiet.n_written == 0 and written.n_written > 0
    for name in ("stamps", "theta", "tips", "converged", "orientations", "unstable"):
        np.testing.assert_array_equal(getattr(quiet, name), getattr(written, name), err_msg=name)
    assert quiet.counts == written.counts and quiet.rejected == written.rejected

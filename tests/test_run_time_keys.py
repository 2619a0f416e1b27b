"""A parameter file's run-time keys on the command line: checked as the node checks them, used by every command
that has the setting (its flag overriding), and the rest named once as ignored (docs/CONVENTIONS.md, "Command
line": "The node's keys in a parameter file")."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from snake_statics_core import chain_frames, gravity_in_base, solve_batch
from snake_statics_core.cli.parser import main
from snake_statics_core.io import messages as M
from snake_statics_core.io.bag import jazzy_typestore, write_messages

from .conftest import config

TYPES = M.rosbags_types(jazzy_typestore())
T0 = 2_000_000_000_000
S_TIP = 3e-4
TENSIONS = "1.0,0.2,0.5,0.1"
TARGET = "0.0662,0.0083,-0.0600"         # [m] about the tip of TENSIONS on the 12-link robot


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def robot_file(path, **keys) -> str:
    """The 12-link robot's parameter file with run-time ``keys`` added (YAML text as given)."""
    text = config("experiment_12link").read_text()
    extra = "".join(f"    {k}: {v}\n" for k, v in keys.items())
    path.write_text(text.rstrip("\n") + "\n" + extra)
    return str(path)


def recording(path, params, n=4, seed=3, frame="base_link"):
    """Tensions and a measured tip per sample (a hidden tip force), the tips in ``frame``."""
    rng = np.random.default_rng(seed)
    q = np.array([0.0, 0.0, 0.0, 1.0])
    T = rng.uniform(0.8, 3.0, (n, 4))
    F = rng.uniform(-0.05, 0.05, (n, 3))
    res = solve_batch(params, T, np.tile(gravity_in_base(q, params.gravity), (n, 1)), tip_force=F)
    assert res.converged.all()
    tips = chain_frames(params, res.theta).tip + S_TIP * rng.normal(size=(n, 3))
    items = [("base_orientation", T0 - 10, M.orientation(TYPES, T0 - 10, q))]
    for i in range(n):
        t = T0 + i * 100_000_000
        items.append(("cable_tensions", t, M.tensions(TYPES, t, T[i])))
        items.append(("measured_tip_pose", t + 3_000_000, M.measured_tip(TYPES, t, tips[i], frame)))
    write_messages(path, items)
    return str(path)


def measured_csv(path, params, n=8, seed=5, orientation=True):
    """Tensions (and an orientation) per row with the measured tip of the model, tips 0.3 mm noisy."""
    rng = np.random.default_rng(seed)
    T = rng.uniform(0.5, 3.0, (n, 4))
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    res = solve_batch(params, T, gravity_in_base(q, params.gravity))
    tips = chain_frames(params, res.theta).tip + S_TIP * rng.normal(size=(n, 3))
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([f"tension_{j + 1}" for j in range(4)] + (["qx", "qy", "qz", "qw"] if orientation else [])
                   + ["tip_x", "tip_y", "tip_z"])
        for i in range(n):
            w.writerow([*T[i], *(q[i] if orientation else []), *tips[i]])
    return str(path)


def commands(tmp_path, cfg, experiment_robot):
    """Every command that reads --config, as a user runs it (outputs in tmp_path)."""
    rec = recording(tmp_path / "rec", experiment_robot)
    data = measured_csv(tmp_path / "m.csv", experiment_robot)
    inputs = tmp_path / "in.csv"
    inputs.write_text("tension_1,tension_2,tension_3,tension_4\n1,0.5,0.2,0.1\n")
    targets = tmp_path / "targets.csv"
    targets.write_text(f"tip_x,tip_y,tip_z\n{TARGET}\n")
    return {
        "solve": ["solve", "--config", cfg, "--tensions", TENSIONS, "--json"],
        "solve --input": ["solve", "--config", cfg, "--input", str(inputs), "--output", str(tmp_path / "s.csv")],
        "stiffness": ["stiffness", "--config", cfg, "--tensions", TENSIONS, "--steps", "2", "--figure",
                      str(tmp_path / "st.png"), "--json"],
        "estimate-force": ["estimate-force", data, "--config", cfg, "--output", str(tmp_path / "f.csv"),
                           "--tip-sigma", "0.0003"],
        "replay": ["replay", rec, "--config", cfg, "--out", str(tmp_path / "out")],
        "replay --out-dir": ["replay", rec, "--config", cfg, "--out-dir", str(tmp_path / "outs"), "--jobs", "1"],
        "diagnose": ["diagnose", data, "--config", cfg, "--json", str(tmp_path / "d.json"), "--effects",
                     "link_mass"],
        "urdf": ["urdf", "--config", cfg, "--output", str(tmp_path / "r.urdf")],
        "inverse": ["inverse", "--config", cfg, "--tip", TARGET, "--json"],
        "inverse --input": ["inverse", "--config", cfg, "--input", str(targets), "--output", str(tmp_path / "i.csv")],
    }


@pytest.mark.parametrize("key, value, words", [
    ("solver", "foo", "solver must be one of newton, gauss_seidel, got 'foo'"),
    ("tolerance", "-1.0", "tolerance must be from 0 to 0.001, got -1.0"),
    ("max_orientation_age", "1", "max_orientation_age must be a double"),     # rclpy refuses an integer too
    ("orientation_timeout", "wait", "orientation_timeout must be one of reject, hold"),
    ("measured_tip_sigma", "5.0", "measured_tip_sigma must be"),
    ("base_orientation", "[0.0, 0.0, 0.0, 2.0]", "base_orientation"),
    ("frame_prefix", "'1/'", "frame_prefix + base_frame must be a frame name"),
    ("marker_rate", "-1.0", "marker_rate must be from 0 to 1000"),
    ("publish_markers", "1", "publish_markers must be true or false"),
])
def test_every_command_refuses_a_run_time_key_the_node_refuses(capsys, tmp_path, experiment_robot, key, value,
                                                                words):
    cfg = robot_file(tmp_path / "robot.yaml", **{key: value})
    for name, argv in commands(tmp_path, cfg, experiment_robot).items():
        code, out, err = run(capsys, *argv)
        assert code == 1 and err.startswith(f"error: {cfg} (/**): ") and words in err, (name, err)
        assert err.count("\n") == 1, (name, err)
    assert not any(p.name in ("s.csv", "st.png", "f.csv", "out", "d.json", "r.urdf", "i.csv")
                   for p in tmp_path.iterdir())


def test_solve_uses_the_file_s_solver_and_its_flag_overrides_it(capsys, tmp_path):
    cfg = robot_file(tmp_path / "robot.yaml", solver="gauss_seidel", tolerance="1.0e-11")
    code, out, err = run(capsys, "solve", "--config", cfg, "--tensions", TENSIONS, "--json")
    assert code == 0 and err == "", err
    assert json.loads(out)["solver"] == "gauss_seidel"
    code, out, _ = run(capsys, "solve", "--config", cfg, "--tensions", TENSIONS, "--json", "--solver", "newton")
    assert code == 0 and json.loads(out)["solver"] == "newton"
    rows = tmp_path / "in.csv"
    rows.write_text("tension_1,tension_2,tension_3,tension_4\n1,0.5,0.2,0.1\n")
    code, out, err = run(capsys, "solve", "--config", cfg, "--input", str(rows), "--output", str(tmp_path / "o.csv"))
    assert code == 0 and "with 'gauss_seidel'" in out, err
    # the file's iteration limit reaches the solver: one Newton step converges nothing
    cfg = robot_file(tmp_path / "one.yaml", max_iterations=1)
    code, _, err = run(capsys, "solve", "--config", cfg, "--tensions", TENSIONS)
    assert code == 1 and "no equilibrium" in err


def test_inverse_takes_the_file_s_tension_command_keys_and_its_flags_override_them(capsys, tmp_path):
    """The node's command_tension_range and command_max_compliance are the inverse's defaults too."""
    cfg = robot_file(tmp_path / "robot.yaml", command_tension_range="[0.3, 5.0]", command_max_compliance="0.0")
    code, out, err = run(capsys, "inverse", "--config", cfg, "--tip", TARGET, "--json")
    assert code == 0 and err == "", err
    tensions = json.loads(out)["tensions"]
    assert min(tensions) >= 0.3 - 1e-12 and max(tensions) <= 5.0 + 1e-12
    code, out, err = run(capsys, "inverse", "--config", cfg, "--tip", TARGET, "--json", "--tension-range", "0.5,6")
    assert code == 0, err
    assert min(json.loads(out)["tensions"]) >= 0.5 - 1e-12
    bad = robot_file(tmp_path / "bad.yaml", command_tension_range="[5.0, 1.0]")
    code, _, err = run(capsys, "inverse", "--config", bad, "--tip", TARGET)
    assert code == 1 and err.startswith(f"error: {bad}") and "command_tension_range" in err and err.count("\n") == 1
    # the file's solver reaches the inverse's forward solves (Gauss-Seidel keeps no blocks: formed for it)
    gs = robot_file(tmp_path / "gs.yaml", solver="gauss_seidel")
    answers = []
    for argv in (["--config", gs], ["--config", str(config("experiment_12link"))]):
        code, out, err = run(capsys, "inverse", *argv, "--tip", TARGET, "--json", "--tension-range", "0.05,6")
        assert code == 0 and err == "", err
        answers.append(json.loads(out))
    assert answers[0]["status"] == answers[1]["status"] == "reached"
    assert np.allclose(answers[0]["tensions"], answers[1]["tensions"], rtol=1e-8)


def test_the_file_s_gravity_and_base_orientation_are_every_solving_command_s_defaults(capsys, tmp_path):
    wall = "[0.7071067811865476, 0.0, 0.0, 0.7071067811865476]"
    cfg = robot_file(tmp_path / "robot.yaml", gravity_compensation="false", base_orientation=wall)
    plain = str(config("experiment_12link"))

    def solved(*argv):
        code, out, err = run(capsys, "solve", "--tensions", TENSIONS, "--json", *argv)
        assert code == 0, err
        return json.loads(out)["theta"]

    flags = solved("--config", plain, "--no-gravity", "--orientation", wall.strip("[]").replace(" ", ""))
    assert solved("--config", cfg) == flags
    # --gravity overrides the file's false (the orientation then matters)
    assert solved("--config", cfg, "--gravity") == solved("--config", plain, "--orientation",
                                                          wall.strip("[]").replace(" ", ""))
    code, out, err = run(capsys, "stiffness", "--config", cfg, "--tensions", TENSIONS, "--steps", "2", "--figure",
                         str(tmp_path / "a.png"), "--json")
    code2, out2, err2 = run(capsys, "stiffness", "--config", plain, "--tensions", TENSIONS, "--steps", "2",
                            "--figure", str(tmp_path / "b.png"), "--json", "--no-gravity")
    assert code == code2 == 0, err + err2
    assert json.loads(out)["levels"] == json.loads(out2)["levels"]


def test_a_csv_without_orientation_columns_takes_the_file_s_base_orientation(capsys, tmp_path, experiment_robot):
    wall = "[0.7071067811865476, 0.0, 0.0, 0.7071067811865476]"
    cfg = robot_file(tmp_path / "robot.yaml", base_orientation=wall)
    rows = tmp_path / "in.csv"
    rows.write_text("tension_1,tension_2,tension_3,tension_4\n1.0,0.2,0.5,0.1\n")
    code, _, err = run(capsys, "solve", "--config", cfg, "--input", str(rows), "--output", str(tmp_path / "o.csv"))
    assert code == 0, err
    row = next(csv.DictReader((tmp_path / "o.csv").open()))
    code, out, err = run(capsys, "solve", "--config", str(config("experiment_12link")), "--tensions", TENSIONS,
                         "--orientation", wall.strip("[]").replace(" ", ""), "--json")
    assert code == 0, err
    assert [float(row[f"est_theta_{k + 1}"]) for k in range(11)] == json.loads(out)["theta"]


def test_replay_estimates_wrenches_with_the_file_s_measurement_noise(capsys, tmp_path, experiment_robot):
    rec = recording(tmp_path / "rec", experiment_robot)
    plain = str(config("experiment_12link"))
    code, out, err = run(capsys, "replay", rec, "--config", plain, "--out", str(tmp_path / "a"))
    assert code == 0 and "4 x wrench_no_noise" in out, out + err
    cfg = robot_file(tmp_path / "robot.yaml", measured_tip_sigma=repr(S_TIP))
    for argv in (["--out", str(tmp_path / "b")], ["--out-dir", str(tmp_path / "c"), "--jobs", "1"]):
        code, out, err = run(capsys, "replay", rec, "--config", cfg, *argv)
        assert code == 0 and "wrench_no_noise" not in out and err == "", out + err
    code, out, err = run(capsys, "estimate-force", measured_csv(tmp_path / "m.csv", experiment_robot), "--config",
                         cfg, "--output", str(tmp_path / "f.csv"))
    assert code == 0 and "8 of 8 rows" in out, err
    code, out, err = run(capsys, "diagnose", str(tmp_path / "m.csv"), "--config", cfg, "--json",
                         str(tmp_path / "d.json"), "--effects", "link_mass")
    assert code == 0, err
    noise = json.loads((tmp_path / "d.json").read_text())["noise"]
    assert noise["tip_sigma"] == S_TIP and noise["sources"] == {"tip": "given"}


def test_replay_and_diagnose_take_the_file_s_frame_prefix(capsys, tmp_path, experiment_robot):
    rec = recording(tmp_path / "rec", experiment_robot, frame="left/base_link")
    cfg = robot_file(tmp_path / "robot.yaml", frame_prefix="left/", measured_tip_sigma=repr(S_TIP))
    code, out, err = run(capsys, "replay", rec, "--config", cfg, "--out", str(tmp_path / "a"))
    assert code == 0 and "not used" not in out, out + err
    code, out, err = run(capsys, "diagnose", rec, "--config", cfg, "--json", str(tmp_path / "d.json"),
                         "--effects", "link_mass")
    assert code == 0, err
    # without the prefix the tips are in a frame the robot does not publish
    plain = robot_file(tmp_path / "plain.yaml", measured_tip_sigma=repr(S_TIP))
    code, out, err = run(capsys, "replay", rec, "--config", plain, "--out", str(tmp_path / "b"))
    assert code == 0 and "4 x measurement_frame_id" in out, out


def test_keys_a_command_has_no_use_for_are_named_once(capsys, tmp_path, experiment_robot):
    cfg = robot_file(tmp_path / "robot.yaml", publish_markers="false", tension_stddev="0.02", solver="newton",
                     executor="single_threaded")
    code, out, err = run(capsys, "solve", "--config", cfg, "--tensions", TENSIONS)
    assert code == 0
    assert err == f"note: {cfg}: not used by solve, ignored: publish_markers, tension_stddev, executor\n"
    code, out, err = run(capsys, "replay", recording(tmp_path / "rec", experiment_robot), "--config", cfg, "--out",
                         str(tmp_path / "o"))
    assert code == 0 and err == f"note: {cfg}: not used by replay, ignored: publish_markers, executor\n"
    code, out, err = run(capsys, "urdf", "--config", cfg, "--output", str(tmp_path / "r.urdf"))
    assert code == 0 and err.count("\n") == 1 and "not used by urdf, ignored: publish_markers, tension_stddev" in err


def test_flags_are_checked_and_named_over_a_good_file(capsys, tmp_path, experiment_robot):
    rec = recording(tmp_path / "rec", experiment_robot)
    cfg = robot_file(tmp_path / "robot.yaml", max_orientation_age=math.pi)
    code, _, err = run(capsys, "replay", rec, "--config", cfg, "--out", str(tmp_path / "o"),
                       "--max-orientation-age", "-1")
    assert code == 1 and err.startswith("error: --max-orientation-age: ") and err.count("\n") == 1
    code, _, err = run(capsys, "replay", rec, "--config", cfg, "--out", str(tmp_path / "o"), "--base-frame", "1x")
    assert code == 1 and err.startswith("error: --base-frame must be a frame name")


@pytest.mark.parametrize("key, value", [
    ("solver", "foo"), ("tolerance", "-1.0"), ("max_orientation_age", "1"), ("tip_mass", "0"),
    ("tension_gain", "[1, 1, 1, 1]"), ("use_sim_time", "5"),
])
def test_a_file_the_node_refuses_every_command_refuses(capsys, tmp_path, experiment_robot, key, value):
    """The node (as a process) and the command line read the same file alike: the node stops with one error
    line naming the key, and so does every command (an integer for a double: rclpy refuses its type)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    pytest.importorskip("rclpy")
    from .ros_harness import next_domain_id

    cfg = robot_file(tmp_path / "robot.yaml", **{key: value})
    node = subprocess.run([str(Path(sys.executable).parent / "snake_statics_node"), "--ros-args", "--params-file",
                           cfg], env=dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id())), capture_output=True,
                          text=True, timeout=60)
    assert node.returncode == 1 and node.stderr.startswith("error: ") and key in node.stderr, node.stderr
    for argv in (["solve", "--config", cfg, "--tensions", TENSIONS],
                 ["replay", recording(tmp_path / "rec", experiment_robot), "--config", cfg, "--out",
                  str(tmp_path / "out")]):
        code, _, err = run(capsys, *argv)
        assert code == 1 and err.startswith(f"error: {cfg} (/**): {key} ") and err.count("\n") == 1, err


def test_replay_takes_the_file_s_held_orientation_rate_and_its_flag_overrides_it(capsys, tmp_path, experiment_robot):
    """A held orientation's covariance grows at the file's held_orientation_rate, as at the flag's."""
    rec = recording(tmp_path / "rec", experiment_robot)
    hold = {"max_orientation_age": "0.05", "orientation_timeout": "hold"}
    outputs = {}
    for name, keys, flags in (("file", {"held_orientation_rate": "0.5"}, []),
                              ("flag", {}, ["--held-orientation-rate", "0.5"]),
                              ("over", {"held_orientation_rate": "2.0"}, ["--held-orientation-rate", "0.5"]),
                              ("none", {}, [])):
        cfg = robot_file(tmp_path / f"{name}.yaml", **hold, **keys)
        out = tmp_path / name
        code, stdout, err = run(capsys, "replay", rec, "--config", cfg, "--out", str(out), *flags)
        assert code == 0 and err == "", stdout + err
        outputs[name] = pose_covariances(next(out.glob("*.mcap")))
    assert outputs["file"] == outputs["flag"] == outputs["over"] != outputs["none"]


def pose_covariances(path) -> list[tuple[float, ...]]:
    """The covariances of a replay's tip_pose_with_covariance, read by the independent mcap readers."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as fh:
        return [tuple(msg.pose.covariance) for _, _, _, msg in make_reader(
            fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/tip_pose_with_covariance"])]


def test_every_bundled_parameter_file_reads_as_every_command_reads_it(capsys, tmp_path):
    """Each kind of key of the schema has its rule (a robot of several segments gives lists of integers)."""
    from pathlib import Path

    from snake_statics_core.io import config as cfg_module
    from snake_statics_core.io.parameters import PARAMETERS

    assert {p.kind for p in PARAMETERS.values()} <= set(cfg_module._KINDS)
    for path in sorted((Path(__file__).resolve().parent.parent / "msg_examples" / "config").glob("*.yaml")):
        cfg_module.load_parameter_file(path)
        p = cfg_module.load_robot_params(path)
        code, out, err = run(capsys, "solve", "--config", str(path), "--tensions", ",".join(["1.0"] * p.n_cables))
        assert code == 0 and "error" not in err, (path.name, err)

"""Inputs at the edge of a double: one normalisation of quaternions for every path, bounded counts."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from .conftest import config
from .test_files_and_errors import one_error_line, run

ROBOT = str(config("experiment_12link"))
TENSIONS = "1.0,1.2,0.9,2.0"


@pytest.mark.parametrize("q", [(1e200, 1e200, 0.0, 0.0), (1e160, 0.0, 0.0, 0.0), (-1e300, 0.0, 0.0, 1e300)])
def test_a_huge_quaternion_in_a_csv_is_the_orientation_it_means(capsys, tmp_path, q):
    """The CSV path normalised |q| directly: 1e200 overflowed to inf and the row was solved as the identity."""
    path = tmp_path / "in.csv"
    path.write_text("tension_1,tension_2,tension_3,tension_4,qx,qy,qz,qw\n"
                    + TENSIONS + "," + ",".join(repr(v) for v in q) + "\n")
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(path), "--output", str(tmp_path / "o.csv"))
    assert code == 0, err
    row = next(csv.DictReader((tmp_path / "o.csv").open()))
    code, out, err = run(capsys, "solve", "--config", ROBOT, "--tensions", TENSIONS, "--orientation",
                         ",".join(repr(v) for v in q), "--json")
    assert code == 0, err
    tip = json.loads(out)["tip_position"]
    np.testing.assert_allclose([float(row[f"est_tip_{a}"]) for a in "xyz"], tip, rtol=0, atol=1e-12)


@pytest.mark.parametrize("args, words", [
    (["stiffness", "--config", ROBOT, "--tensions", TENSIONS, "--steps", "100000000"], "--steps must be from 2 to"),
    (["diagnose", str(config("experiment_12link").parent.parent / "measured" / "paper_table3.csv"), "--config",
      ROBOT, "--json", "d.json", "--folds", "100"], "--folds must be from 2 to the number of samples (6)"),
])
def test_every_count_an_option_takes_is_bounded(capsys, tmp_path, monkeypatch, args, words):
    """--steps 100000000 grew to 22.7 GB; --folds 100 was accepted with 6 samples."""
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *args)
    one_error_line(code, err, words)


def test_a_batch_of_a_large_robot_is_sliced_to_its_jacobians_memory():
    """At n_links 1000 a slice of 2048 rows needed 16 GB of Jacobians: MemoryError."""
    from snake_statics_core.solvers import BATCH_BYTES, batch_rows
    for nj in (11, 100, 999):
        assert 1 <= batch_rows(nj) and batch_rows(nj) * 8 * nj * nj <= max(BATCH_BYTES, 8 * nj * nj)
    assert batch_rows(999) < batch_rows(100) < batch_rows(11)


def test_a_large_robot_solves_a_csv(capsys, tmp_path):
    import yaml
    body = yaml.safe_load(open(ROBOT))
    body[next(iter(body))]["ros__parameters"]["n_links"] = 200
    robot = tmp_path / "r.yaml"
    robot.write_text(yaml.safe_dump(body))
    rows = np.random.default_rng(0).uniform(0.5, 3.0, (20, 4))
    (tmp_path / "in.csv").write_text("tension_1,tension_2,tension_3,tension_4\n"
                                     + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))
    code, out, err = run(capsys, "solve", "--config", str(robot), "--input", str(tmp_path / "in.csv"), "--output",
                         str(tmp_path / "o.csv"))
    assert code in (0, 1) and "internal error" not in err and "MemoryError" not in err, err
    assert (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("args, words", [
    (["solve", "--config", ROBOT, "--tensions", "1e308,1,1,2", "--json"], "tensions must be at most"),
    (["solve", "--config", ROBOT, "--tensions", TENSIONS, "--tip-force", "1e308,0,0"], "tip_force must be within"),
    (["stiffness", "--config", ROBOT, "--tensions", TENSIONS, "--pretension-range", "0,1e300"],
     "--pretension-range must be"),
])
def test_a_value_beyond_the_physical_range_is_one_error_line_and_no_warning(capsys, args, words):
    """1e308 N overflowed inside the solve: 2 to 14 lines of RuntimeWarnings on stderr, some with rc 0."""
    code, _, err = run(capsys, *args)
    one_error_line(code, err, words)


@pytest.mark.parametrize("sigma, tip, words", [
    ("1e300", None, "--tip-sigma must be from"), ("1e-300", None, "--tip-sigma must be from"),
    ("5e-4", 1e300, "a tip coordinate must be within"),
])
def test_estimate_force_refuses_a_noise_or_tip_no_instrument_gives(capsys, tmp_path, sigma, tip, words):
    """A sigma of 1e300 gave NaN covariances marked converged; 1e-300 m or a tip of 1e300 m chi^2 = inf."""
    path = tmp_path / "m.csv"
    path.write_text("tension_1,tension_2,tension_3,tension_4,tip_x,tip_y,tip_z\n"
                    f"1.0,1.2,0.9,2.0,0.0,{-0.1 if tip is None else tip!r},0.09\n")
    code, _, err = run(capsys, "estimate-force", str(path), "--config", ROBOT, "--output", str(tmp_path / "o.csv"),
                       "--tip-sigma", sigma)
    one_error_line(code, err, words)
    assert not (tmp_path / "o.csv").exists()



def test_a_valid_long_output_name_is_written(capsys, tmp_path):
    """A 249-character output name made a temporary name beyond 255 bytes: an internal error."""
    _csv = tmp_path / "in.csv"
    _csv.write_text("tension_1,tension_2,tension_3,tension_4\n" + TENSIONS + "\n")
    out = tmp_path / ("o" * 245 + ".csv")
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(_csv), "--output", str(out))
    assert code == 0, err
    assert out.exists() and [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_huge_csv_cell_is_one_error_line_naming_the_line(capsys, tmp_path):
    path = tmp_path / "in.csv"
    path.write_text("tension_1,tension_2,tension_3,tension_4\n" + TENSIONS + "\n" + '"' + "1" * 1_000_000 + '",1,1,2\n')
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(path), "--output", str(tmp_path / "o.csv"))
    one_error_line(code, err, "in.csv:3:")


def test_yaml_nested_deep_is_one_error_line(capsys, tmp_path):
    path = tmp_path / "deep.yaml"
    path.write_text("a: " + "[" * 100_000 + "]" * 100_000 + "\n")
    code, _, err = run(capsys, "solve", "--config", str(path), "--tensions", TENSIONS)
    one_error_line(code, err, "nested too deep")


def test_a_robot_parameter_beyond_its_range_is_one_error_line(capsys, tmp_path):
    """link_mass: 1e308 gave 14 lines of warnings and a LinAlgError (the command line and the node)."""
    text = open(ROBOT).read().replace("link_mass: 0.0038", "link_mass: 1.0e+308")
    assert "1.0e+308" in text
    path = tmp_path / "heavy.yaml"
    path.write_text(text)
    code, _, err = run(capsys, "solve", "--config", str(path), "--tensions", TENSIONS)
    one_error_line(code, err, "link_mass must be within")


def test_every_connection_of_an_input_topic_is_type_checked(capsys, tmp_path):
    """An Imu connection on /cable_tensions before the JointState one was never checked (only the last): its
    messages reached the tension conversion, an internal error."""
    from rosbags.rosbag2 import Writer
    from snake_statics_core.io import messages as M
    from snake_statics_core.io.bag import jazzy_typestore
    ts = jazzy_typestore()
    types = M.rosbags_types(ts)
    t0 = 1_700_000_000 * 10**9
    with Writer(tmp_path / "mixed", version=9) as writer:
        imu = writer.add_connection("/cable_tensions", "sensor_msgs/msg/Imu", typestore=ts)
        js = writer.add_connection("/cable_tensions", "sensor_msgs/msg/JointState", typestore=ts)
        writer.write(imu, t0, ts.serialize_cdr(M.orientation(types, t0, np.array([0.0, 0.0, 0.0, 1.0])),
                                               "sensor_msgs/msg/Imu"))
        for i in range(1, 4):
            writer.write(js, t0 + i, ts.serialize_cdr(M.tensions(types, t0 + i, np.array([1.0] * 4)),
                                                      "sensor_msgs/msg/JointState"))
    code, _, err = run(capsys, "replay", str(tmp_path / "mixed"), "--config", ROBOT, "--out", str(tmp_path / "o"))
    one_error_line(code, err, "has type sensor_msgs/msg/Imu")


def test_one_gravity_for_every_row_is_every_row_s_in_each_solver():
    """A gravity given once (3,) beside many rows stands for every row's, in every solver that takes rows: Newton's
    batch beyond one slice (its slices once each got a (1, 3) gravity and refused), the paper's solver, a
    history under joint friction and the inverse's trajectory, each equal to the same gravity repeated per row."""
    from dataclasses import replace

    from snake_statics_core.analysis.inverse import InverseOptions, solve_inverse_sequence
    from snake_statics_core.errors import InputError
    from snake_statics_core.model import paper_data
    from snake_statics_core.solvers import SolverOptions, batch_rows, solve_batch, solve_sequence

    robot = paper_data.experiment_robot()
    g = np.array([0.3, -1.2, -9.7])

    def rows(n):
        s = np.linspace(0.0, 1.0, n)[:, None]
        return np.hstack([1 + 2 * s, 0.5 + np.sin(3 * s) ** 2, 3 - 2 * s, 1 + s])

    T = rows(batch_rows(robot.n_joints) + 5)
    once, each = solve_batch(robot, T, g), solve_batch(robot, T, np.tile(g, (len(T), 1)))
    assert np.array_equal(once.theta, each.theta) and once.converged.all()
    T = rows(3)
    paper = SolverOptions(solver="gauss_seidel")
    once, each = solve_batch(robot, T, g, paper), solve_batch(robot, T, np.tile(g, (3, 1)), paper)
    assert np.array_equal(once.theta, each.theta) and once.converged.all()
    stiff = replace(robot, joint_friction=2e-3)
    (once, _), (each, _) = solve_sequence(stiff, T, g), solve_sequence(stiff, T, np.tile(g, (3, 1)))
    assert np.array_equal(once.theta, each.theta) and once.converged.all()
    targets = solve_batch(robot, T[:2], np.tile(g, (2, 1))).tips
    options = InverseOptions(tension_range=(0.2, 6.0))
    once = solve_inverse_sequence(robot, options, targets, g)
    each = solve_inverse_sequence(robot, options, targets, np.tile(g, (2, 1)))
    assert [r.tensions.tolist() for r in once.results] == [r.tensions.tolist() for r in each.results]
    with pytest.raises(InputError, match="one row per target"):
        solve_inverse_sequence(robot, options, targets, np.tile(g, (3, 1)))

"""Bad input: clear errors that name the field, and non-zero exits."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from snake_statics_core import InputError, ParameterError, RobotParams, make_load
from snake_statics_core.cli.parser import main
from snake_statics_core.errors import DataFormatError, InputError
from snake_statics_core.io import load_robot_params, read_measured_csv

from .conftest import config

GOOD = dict(n_links=6, link_length=0.012, contact_radius=0.006, cable_radius=0.0035, orientation_angle=0.0)


@pytest.mark.parametrize("change,words", [
    (dict(cable_radius=0.006), "cable_radius must be smaller than contact_radius"),
    (dict(cable_radius=0.007), "r < R is required"),
    (dict(n_links=1), "n_links must be >= 2"),
    (dict(n_links=6.0), "n_links must be an integer"),
    (dict(link_length=-0.01), "link_length must be > 0"),
    (dict(link_mass=-1.0), "link_mass must be >= 0"),
    (dict(orientation_angle=2.0), "orientation_angle must be in [-pi/2, pi/2]"),
    (dict(gravity=math.nan), "gravity must be finite"),
    (dict(link_length=0.001, contact_radius=0.02, cable_radius=0.019), "too short"),
    (dict(cable_angles=("a", 0.0)), "cable_angles[0] must be a real number"),
])
def test_impossible_parameters_are_named(change, words):
    with pytest.raises(ParameterError) as err:
        RobotParams(**{**GOOD, **change})
    assert words in str(err.value)


@pytest.mark.parametrize("tensions,words", [
    ([1.0, 2.0, 3.0], "tensions must have 4 values"),
    ([1.0, math.nan, 3.0, 1.0], "tensions must be finite"),
    ([1.0, -2.0, 3.0, 1.0], "cable(s) [2]"),
])
def test_bad_tensions(tensions, words):
    with pytest.raises(InputError) as err:
        make_load(RobotParams(**GOOD), tensions)
    assert words in str(err.value)


@pytest.mark.parametrize("q", [[0, 0, 0, 0], [math.nan, 0, 0, 1], [0, 0, 1]])
def test_bad_quaternions(q):
    with pytest.raises(InputError, match="orientation"):
        make_load(RobotParams(**GOOD), [1, 1, 1, 1], q)


def test_non_unit_quaternion_is_normalised():
    a = make_load(RobotParams(**GOOD), [1, 1, 1, 1], [0, 0, 0, 2])
    np.testing.assert_allclose(a.gravity, [0, 0, -9.8])


def _yaml(tmp_path, body: str):
    path = tmp_path / "robot.yaml"
    path.write_text(body)
    return path


BASE_YAML = """/**:
  ros__parameters:
    n_links: 6
    link_length: 0.012
    contact_radius: 0.006
    cable_radius: 0.0035
    orientation_angle: 0.0
"""


def test_wildcard_node_name_and_defaults(tmp_path):
    p = load_robot_params(_yaml(tmp_path, BASE_YAML))
    assert p.n_links == 6 and p.gravity == 9.8 and p.base_offset == 0.0


@pytest.mark.parametrize("body,words", [
    (BASE_YAML.replace("    cable_radius: 0.0035\n", ""), "cable_radius (or cable_radii, one per cable) must be given"),
    (BASE_YAML + "    link_lenght: 0.01\n", "unknown parameter(s) link_lenght"),
    (BASE_YAML.replace("0.0035", "0.0065"), "cable_radius must be smaller"),
    (BASE_YAML.replace("n_links: 6", "n_links: six"), "n_links must be an integer"),
    ("snake: [1, 2]", "no 'ros__parameters'"),
    ("a: b: c", "not valid YAML"),
    (BASE_YAML + "    link_length: 0.013\n", "found duplicate key 'link_length'"),
    (BASE_YAML.replace("n_links: 6", "n_links: 100000"), "n_links must be <= 1000"),
    (BASE_YAML + "    tip_force: 0.1\n", "tip_force must be a list (3 numbers [N]"),
    (BASE_YAML + "    tip_force: [0.1, 0.2]\n", "tip_force must have 3 values"),
    (BASE_YAML + "    tension_gain: [1.0, 1.0]\n", "tension_gain must have one value per cable (4), got 2"),
    (BASE_YAML + "    tension_gain: [1.0, 0.0, 1.0, 1.0]\n", "tension_gain must be > 0"),
    (BASE_YAML + "    tension_bias: 0.1\n", "tension_bias must be a list (one number per cable"),
    (BASE_YAML + "    segment_links: [3, 2]\n", "segment_links must be links per segment, each >= 1, adding up to "
                                             "n_links (6), got [3, 2]"),
    (BASE_YAML + "    segment_links: 6\n", "segment_links must be a list (links per segment"),
    (BASE_YAML + "    segment_links: [3, 3]\n", "cable_angles must list every cable's angle on a robot of several "
                                             "segments"),
    (BASE_YAML + "    segment_links: [3, 3]\n    cable_angles: [0.0, 1.0]\n", "cable_segment must give, for each "
                                                                             "cable"),
    (BASE_YAML + "    segment_links: [3, 3]\n    cable_angles: [0.0, 1.0]\n    cable_segment: [1, 3]\n",
     "cable_segment[1] must be a segment, 1 to 2, got 3"),
    (BASE_YAML + "    segment_links: [1, 5]\n    cable_angles: [0.0, 1.0]\n    cable_segment: [1, 2]\n",
     "cable_segment[0]: cable 1 would end on link 1, the base"),
    (BASE_YAML + "    segment_links: [3, 3]\n    cable_angles: [0.0, 1.0]\n    cable_segment: [1.0, 2]\n",
     "cable_segment[0] must be an integer"),
    (BASE_YAML + "    segment_orientation_angle: [0.1, 0.2]\n", "segment_orientation_angle must have one value per "
                                                              "segment (1), got 2"),
    (BASE_YAML + "    cable_radii: [0.003, 0.003, 0.003]\n", "cable_radii must have one value per cable (4), got 3"),
    (BASE_YAML + "    cable_radii: [0.003, 0.003, 0.003, 0.003]\n", "give cable_radius or cable_radii, not both"),
    (BASE_YAML + "    link_masses: [0.01, 0.01, 0.01, 0.01, -0.01]\n", "link_masses[4] must be >= 0"),
    (BASE_YAML + "    link_masses: [0.01]\n", "link_masses must have one value per link of 2..n (5), got 1"),
    (BASE_YAML + "    base_tilt: [0.0, 3.2, 0.0]\n", "base_tilt must be a rotation vector of less than pi rad"),
    (BASE_YAML + "    mu: -0.1\n", "mu must be >= 0"),
])
def test_parameter_file_errors_name_file_and_key(tmp_path, body, words):
    path = _yaml(tmp_path, body)
    with pytest.raises(DataFormatError) as err:
        load_robot_params(path)
    assert words in str(err.value) and str(path) in str(err.value)


def test_numbers_are_read_as_ros_2_reads_them(tmp_path):
    """YAML 1.2 floats (12e-3 is a string to YAML 1.1 and to plain PyYAML, a double to ROS 2)."""
    body = BASE_YAML.replace("0.012", "12e-3").replace("0.0035", "35e-4") + "    tip_force: [.5, 1e-2, -0.]\n"
    p = load_robot_params(_yaml(tmp_path, body))
    assert p.link_length == 0.012 and p.cable_radius == 0.0035 and p.n_links == 6
    assert p.tip_force == (0.5, 0.01, -0.0)


def test_a_non_utf8_parameter_file_is_one_clear_error(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_bytes(BASE_YAML.encode() + b"    # caf\xe9\n")
    with pytest.raises(DataFormatError, match="not UTF-8"):
        load_robot_params(path)


def test_bundled_parameter_files_are_the_papers_robots():
    from snake_statics_core.model import paper_data
    for name in ["experiment_12link"] + [f"sim_{k}_{m}" for k in ("planar", "spatial")
                                          for m in paper_data.MATERIAL_DENSITY]:
        assert load_robot_params(config(name)) == paper_data.robot(name)


def _csv(tmp_path, text):
    path = tmp_path / "data.csv"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text,words", [
    ("tension_1,tension_2,tension_3,tip_x,tip_y,tip_z\n1,1,1,0,0,0.1\n", "missing column(s) tension_4"),
    ("tension_1,tension_2,tension_3,tension_4,tip_x,tip_y,tip_z,colour\n1,1,1,1,0,0,0.1,red\n",
     "unknown column 'colour'"),
    ("tension_1,tension_2,tension_3,tension_4,tip_x,tip_y,tip_z\n1,1,nan,1,0,0,0.1\n", ":2: column 'tension_3'"),
    ("tension_1,tension_2,tension_3,tension_4,tip_x,tip_y,tip_z\n1,1,1,1,0,0,0.1\n1,x,1,1,0,0,0.1\n",
     ":3: column 'tension_2': not a number"),
    ("tension_1,tension_2,tension_3,tension_4,tip_x,tip_y\n1,1,1,1,0,0\n", "need tip_z"),
    ("tension_1,tension_2,tension_3,tension_4,theta_12\n1,1,1,1,0.1\n", "joints 1..5"),
    ("tension_1,tension_2,tension_3,tension_4,theta_2\n1,1,1,1,\n", ":2: the row measures neither"),
    ("tension_1,tension_2,tension_3,tension_4,tip_x,tip_y,tip_z\n1,-1,1,1,0,0,0.1\n", "must be >= 0 N"),
    ("tension_1,tension_2,tension_3,tension_4,qx,qy,qz,qw,theta_1\n1,1,1,1,0,0,0,0,0.1\n", "cannot be normalised"),
])
def test_csv_errors_name_line_and_column(tmp_path, text, words):
    with pytest.raises(DataFormatError) as err:
        read_measured_csv(_csv(tmp_path, text), n_cables=4, n_joints=5)
    assert words in str(err.value)


def test_csv_reads_partial_measurements(tmp_path):
    data = read_measured_csv(_csv(tmp_path, "theta_2,tension_4,tension_3,tension_2,tension_1,stamp\n"
                                            "0.1,4,3,2,1,0.5\n,1,1,1,1,1.0\n"),
                             n_cables=4, n_joints=5, require_measurement=False)
    np.testing.assert_allclose(data.tensions[0], [1, 2, 3, 4])
    assert data.theta_measured.tolist() == [[False, True, False, False, False], [False] * 5]
    assert not data.tip_measured.any()


# ---- command line --------------------------------------------------------------------------

def run_cli(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_solve_json_contract(capsys):
    code, out, err = run_cli(capsys, "solve", "--config", str(config("experiment_12link")),
                             "--tensions", "0.98,0.98,0.98,1.96", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert set(doc) >= {"theta", "tip_position", "tip_orientation", "converged", "iterations"}
    assert len(doc["theta"]) == 11 and doc["converged"] is True and isinstance(doc["iterations"], int)
    # Table 3, G-M Est.1, x/y/z [mm]
    np.testing.assert_allclose(np.array(doc["tip_position"]) * 1000, [0.0, -106.23, 86.79], atol=0.006)
    assert abs(np.linalg.norm(doc["tip_orientation"]) - 1.0) < 1e-12


@pytest.mark.parametrize("argv, words", [
    (["solve", "--tensions", "1,1,1,1", "--output", "{tmp}/o.csv"], "--output applies to --input"),
    (["solve", "--tensions", "1,1,1,1", "--force"], "--force applies to --output"),
    (["solve", "--input", "{rows}", "--output", "{tmp}/o.csv", "--json"], "--json applies to --tensions"),
    (["inverse", "--tip", "-0.05,0.01,0.14", "--force"], "--force applies to --output"),
    (["urdf", "--force"], "--force applies to --output"),
])
def test_a_flag_of_the_other_mode_is_refused_not_ignored(capsys, tmp_path, argv, words):
    """A flag that does nothing in the mode given (it belongs to the other) is one error line, not silently
    dropped: nothing is written."""
    rows = tmp_path / "rows.csv"
    rows.write_text("tension_1,tension_2,tension_3,tension_4\n1,2,0.5,3\n")
    argv = [a.format(tmp=tmp_path, rows=rows) for a in argv] + ["--config", str(config("experiment_12link"))]
    code, out, err = run_cli(capsys, *argv)
    assert code == 1 and err.startswith("error: ") and words in err and err.count("\n") == 1, err
    assert not (tmp_path / "o.csv").exists() and out == ""


def test_cli_orientation_and_no_gravity(capsys):
    base = ["solve", "--config", str(config("experiment_12link")), "--tensions", "0.98,0.98,0.98,1.96", "--json"]
    _, out, _ = run_cli(capsys, *base, "--orientation", "1,0,0,0", "--solver", "gauss_seidel")
    np.testing.assert_allclose(np.array(json.loads(out)["tip_position"]) * 1000, [0.0, -35.87, 155.18],
                               atol=0.006)   # Table 3, C-M Est.1, x/y/z [mm]
    _, out, _ = run_cli(capsys, *base, "--no-gravity")
    np.testing.assert_allclose(np.degrees(json.loads(out)["theta"][1]), 8.97, atol=0.006)  # Table 3, Est*.1, theta_2


@pytest.mark.parametrize("extra,words", [
    (["--tensions", "1,2,3"], "tensions must have 4 values"),
    (["--tensions", "1,nan,3,4"], "tensions must be finite"),
    (["--tensions=-1,2,3,4"], "tensions must be >= 0 N"),
    (["--tensions", "1,2,3,4", "--orientation", "0,0,0,0"], "cannot be normalised"),
    (["--tensions", "0.01,0,0,0"], "no equilibrium"),
])
def test_cli_bad_input_exits_nonzero_with_one_line(capsys, extra, words):
    code, out, err = run_cli(capsys, "solve", "--config", str(config("experiment_12link")), "--json", *extra)
    assert code == 1 and out == ""
    assert err.startswith("error: ") and words in err and err.count("\n") == 1


def test_cli_impossible_geometry(capsys, tmp_path):
    path = _yaml(tmp_path, BASE_YAML.replace("0.0035", "0.0065"))
    code, _, err = run_cli(capsys, "solve", "--config", str(path), "--tensions", "1,1,1,1")
    assert code == 1 and "cable_radius must be smaller than contact_radius" in err


def test_cli_batch_csv(capsys, tmp_path):
    src = _csv(tmp_path, "stamp,tension_1,tension_2,tension_3,tension_4,qx,qy,qz,qw\n"
                         "1.0,0.98,0.98,0.98,1.96,0,0,0,1\n2.0,0.98,0.98,0.98,1.96,1,0,0,0\n")
    dst = tmp_path / "out.csv"
    code, out, err = run_cli(capsys, "solve", "--config", str(config("experiment_12link")),
                             "--input", str(src), "--output", str(dst))
    assert code == 0, err
    import csv
    rows = list(csv.DictReader(dst.open()))
    assert rows[0]["stamp"] == "1.0" and rows[1]["est_converged"] == "true"
    # Table 3, G-M Est.1 and C-M Est.1, y and z [mm]
    assert float(rows[0]["est_tip_y"]) * 1000 == pytest.approx(-106.23, abs=0.006)
    assert float(rows[1]["est_tip_z"]) * 1000 == pytest.approx(155.18, abs=0.006)


def test_cli_batch_marks_rows_without_equilibrium(capsys, tmp_path):
    src = _csv(tmp_path, "tension_1,tension_2,tension_3,tension_4\n0.98,0.98,0.98,1.96\n0.01,0,0,0\n")
    dst = tmp_path / "out.csv"
    code, _, err = run_cli(capsys, "solve", "--config", str(config("experiment_12link")),
                           "--input", str(src), "--output", str(dst))
    assert code == 1 and "line(s) 3" in err
    import csv
    rows = list(csv.DictReader(dst.open()))
    assert rows[1]["est_converged"] == "false" and rows[1]["est_tip_x"] == ""


def test_reproduce_prints_every_table(capsys):
    code, out, _ = run_cli(capsys, "reproduce")
    assert code == 0
    for words in ("Table 1", "Table 2", "Table 3", "tip error reduction by gravity"):
        assert words in out


def test_python_dash_m_and_usage_error():
    res = subprocess.run([sys.executable, "-m", "snake_statics_core", "solve", "--config",
                          str(config("experiment_12link")), "--tensions", "1,1,1,2", "--json"],
                         capture_output=True, text=True, check=False)
    assert res.returncode == 0 and json.loads(res.stdout)["converged"]
    res = subprocess.run([sys.executable, "-m", "snake_statics_core", "solve"], capture_output=True, text=True,
                         check=False)
    assert res.returncode == 2 and "--config" in res.stderr


@pytest.mark.parametrize("argv, words", [
    (["solve"], "required: --config"),
    (["estimate-force", "x.csv", "--config", "c.yaml", "--output", "o.csv", "--tip-sigma", "abc"],
     "argument --tip-sigma: invalid number value: 'abc'"),
    (["bogus"], "invalid choice: 'bogus'"),
])
def test_a_usage_error_is_one_error_line_with_status_2(capsys, argv, words):
    """argparse's usage errors read as every other failure: one line naming the option (its usage block was printed
    first), exit status 2."""
    with pytest.raises(SystemExit) as stop:
        main(argv)
    out, err = capsys.readouterr()
    assert stop.value.code == 2 and err.startswith("error: ") and words in err and err.count("\n") == 1, err


def test_a_huge_finite_quaternion_is_normalised_not_zeroed():
    """|q| of (1e300, 0, 0, 1e300) overflows; scaled first, it is the 90 deg turn about x it means."""
    from snake_statics_core.model.geometry import normalize_quaternion
    np.testing.assert_allclose(normalize_quaternion([1e300, 0.0, 0.0, 1e300]),
                               [math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)], atol=1e-15)


@pytest.mark.parametrize("names,words", [
    ("cable_1", "cable_names must be a list"), (["a", "", "c", "d"], "non-empty names"),
    (["a", "b", "a", "d"], "must not repeat"), ([1, 2, 3, 4], "cable_names must be a list"),
])
def test_cable_names_are_checked(names, words):
    from snake_statics_core.app.estimator import EstimatorSettings
    with pytest.raises(InputError, match=words):
        EstimatorSettings(cable_names=names)


def test_the_replay_reads_cable_names_from_the_parameter_file(tmp_path):
    """A recording of a driver whose cables are named otherwise is replayed with the file's cable_names."""
    from dataclasses import replace
    from rosbags.rosbag2 import Reader
    from snake_statics_core.io import messages as M
    from snake_statics_core.io.bag import jazzy_typestore, write_messages
    robot = tmp_path / "robot.yaml"
    robot.write_text(config("experiment_12link").read_text().rstrip("\n") + "\n    cable_names: [m4, m3, m2, m1]\n")
    ts = jazzy_typestore()
    js = replace(M.tensions(M.rosbags_types(ts), 10 * 10**9, [0.98, 0.98, 0.98, 1.96]), name=["m1", "m2", "m3", "m4"])
    write_messages(tmp_path / "in", [("/cable_tensions", 10 * 10**9, js)])
    assert main(["replay", str(tmp_path / "in"), "--out", str(tmp_path / "out"), "--config", str(robot)]) == 0
    with Reader(tmp_path / "out") as reader:
        conn = [c for c in reader.connections if c.topic == "/tip_pose"]
        (_, _, raw), = list(reader.messages(connections=conn))
    p = ts.deserialize_cdr(raw, "geometry_msgs/msg/PoseStamped").pose.position
    # the file names the cables in reverse: m4's 1.96 N is cable 1's
    from snake_statics_core import solve, tip_pose
    params = load_robot_params(robot)
    expected = tip_pose(params, solve(params, make_load(params, [1.96, 0.98, 0.98, 0.98])).theta)[0]
    np.testing.assert_allclose([p.x, p.y, p.z], expected, atol=1e-12)
    assert abs(expected[0]) > 0.05                  # not the same tip as by index (cable 4 pulling): x = 0 there


def _joint_state_cdr(order: str, frame: bytes = b"base_link", names: tuple[bytes, ...] = (b"cable_1", b"c2"),
                     position: tuple[float, ...] = (), effort: tuple[float, ...] = (1.5, -0.0, float("nan"))) -> bytes:
    """A sensor_msgs/JointState as XCDR1 bytes, laid out by hand (``order`` '<' or '>'): each field aligned to
    its size from the payload's start, the strings with their terminator, no padding after the last field."""
    import struct
    out = bytearray(struct.pack(order + "iI", 7, 9))

    def align(n: int) -> None:
        out.extend(b"\0" * (-len(out) % n))

    def string(text: bytes) -> None:
        align(4)
        out.extend(struct.pack(order + "I", len(text) + 1) + text + b"\0")

    def doubles(values: tuple[float, ...]) -> None:
        align(4)
        out.extend(struct.pack(order + "I", len(values)))
        if values:
            align(8)
            out.extend(struct.pack(order + f"{len(values)}d", *values))

    string(frame)
    align(4)
    out.extend(struct.pack(order + "I", len(names)))
    for name in names:
        string(name)
    doubles(position)
    doubles(())
    doubles(effort)
    return (b"\0\1\0\0" if order == "<" else b"\0\0\0\0") + bytes(out)


@pytest.mark.parametrize("order", ["<", ">"])
def test_the_compiled_tension_reader_reads_both_byte_orders_and_names_the_field_of_every_fault(order):
    """io.conversions.TensionInput (io/cdrread.c): the stamp and the efforts by name, bit for bit (a negative
    zero among them), in either byte order, positions skipped, a driver's other joints left alone; each way
    the bytes can fail to be a JointState is a tensions_cdr rejection naming that field, and each way its
    content can fail is the rejection of that reason."""
    import struct
    from snake_statics_core.errors import RejectedInput, Rejection
    from snake_statics_core.io.conversions import TensionInput
    reader = TensionInput(("c2", "cable_1"))
    out = np.empty(2)
    assert reader.read(_joint_state_cdr(order, position=(3.0, 4.0), effort=(1.5, -0.0)), out) == 7 * 10**9 + 9
    assert out.view(np.uint64).tolist() == np.array([-0.0, 1.5]).view(np.uint64).tolist()
    driver = _joint_state_cdr(order, names=(b"wrist", b"cable_1", b"c2"), effort=(9.0, 2.0, 3.0), frame="ü".encode())
    assert reader.read(driver, out) and out.tolist() == [3.0, 2.0]
    good = _joint_state_cdr(order)
    u32 = order + "I"
    names_at = 4 + 8 + 4 + len(b"base_link") + 1 + 2         # the name count (aligned to 4)
    faults = {
        "not a CDR encapsulation header": [b"", good[:11], b"\1" + good[1:], good[:1] + b"\2" + good[2:]],
        "cut short at header.frame_id": [good[:12] + b"\0"],
        "header.frame_id is not a terminated string": [good[:12] + struct.pack(u32, 0) + good[16:],
                                                       good[:12] + struct.pack(u32, 2**31) + good[16:],
                                                       good[:12] + struct.pack(u32, 9) + good[16:]],
        "header.frame_id is not UTF-8": [good[:16] + b"\xff" + good[17:]],
        "cut short at name": [good[:names_at]],
        "name holds more strings": [good[:names_at] + struct.pack(u32, 2**30) + good[names_at + 4:]],
        r"name\[1\] is not a terminated string": [good[:names_at + 16] + struct.pack(u32, 45) + good[names_at + 20:]],
        "cut short at position": [good[:names_at + 16 + 7]],
        "effort holds more values": [good[:-8]],
    }
    for words, cases in faults.items():
        for bad in cases:
            with pytest.raises(RejectedInput, match=f"JointState CDR: {words}") as err:
                reader.read(bad, out)
            assert err.value.reason is Rejection.TENSIONS_CDR
    content = {
        Rejection.TENSIONS_FIELDS: _joint_state_cdr(order, names=(b"c2", b"cable_1"), effort=(1.0,)),
        Rejection.TENSIONS_NAMES: _joint_state_cdr(order, names=(b"c2", b"c2", b"cable_1"), effort=(1.0, 1.0, 1.0)),
        Rejection.TENSIONS_NAME_MISSING: _joint_state_cdr(order, names=(b"c2", b"x"), effort=(1.0, 1.0)),
        Rejection.TENSIONS_COUNT: _joint_state_cdr(order, names=(), effort=(1.0, 2.0, 3.0)),
        Rejection.TENSIONS_NOT_FINITE: _joint_state_cdr(order, names=(), effort=(1.0, float("nan"))),
        Rejection.TENSIONS_NEGATIVE: _joint_state_cdr(order, names=(), effort=(1.0, -0.5)),
        Rejection.TENSIONS_OUT_OF_RANGE: _joint_state_cdr(order, names=(), effort=(1.0, 1e6)),
    }
    for reason, data in content.items():
        with pytest.raises(RejectedInput) as err:
            reader.read(data, out)
        assert err.value.reason is reason, (reason, str(err.value))
        assert str(err.value).startswith("cable_tensions: ")


def test_every_input_s_stamp_follows_one_rule():
    """A stamp the outputs could not carry unchanged is rejected, for every input: nanosec >= 1e9 (never folded
    into the seconds), seconds beyond int32 or negative, and the unset stamp 0; a stamp at the int32 and
    uint32 edges that is a valid Time is kept as it is."""
    from types import SimpleNamespace as NS
    from snake_statics_core.errors import RejectedInput, Rejection
    from snake_statics_core.io.conversions import (TensionInput, check_stamp, measured_tip_from_message,
                                                   orientation_from_message)
    assert check_stamp(2**31 - 1, 999_999_999) == (2**31 - 1) * 10**9 + 999_999_999
    for sec, nanosec in ((1, 2 * 10**9), (2**31 - 1, 2**32 - 1), (1, 10**9), (2**31, 0), (-1, 5), (0, 0), (1.0, 0)):
        header = NS(stamp=NS(sec=sec, nanosec=nanosec), frame_id="base_link")
        cases = [(lambda: TensionInput(("a",)).read(NS(header=header, name=[], effort=[1.0]), np.empty(1)),
                  Rejection.TENSIONS_STAMP),
                 (lambda: orientation_from_message(NS(header=header, orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0),
                                                      orientation_covariance=[0.0] * 9)), Rejection.ORIENTATION_STAMP),
                 (lambda: measured_tip_from_message(NS(header=header, pose=NS(position=NS(x=0.0, y=0.0, z=0.1)))),
                  Rejection.MEASUREMENT_STAMP)]
        for call, reason in cases:
            with pytest.raises(RejectedInput) as err:
                call()
            assert err.value.reason is reason, (sec, nanosec, reason)


@pytest.mark.parametrize("changes,words", [
    ({"tolerance": 5e-324}, "tolerance must be 0 (the solver's default) or in [1e-15, 1e-3)"),
    ({"tolerance": 1e-16}, "below, rounding keeps a solve from stopping"),
    ({"max_iterations": 2**63 - 1}, "max_iterations must be an integer from 0 to 1000000"),
])
def test_solver_settings_no_solve_can_meet_are_refused(changes, words):
    """A tolerance below the rounding of the angles made every solve end 'not converged' (the node logged 'no
    equilibrium' for every message); an iteration limit of 2**63 - 1 could hold it on one message for ever."""
    from snake_statics_core.solvers import SolverOptions
    with pytest.raises(InputError, match=re.escape(words)):
        SolverOptions(**changes)
    SolverOptions(tolerance=1e-15, max_iterations=1_000_000)          # the edges themselves are taken

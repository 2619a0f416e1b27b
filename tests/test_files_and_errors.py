"""Files are safe and every failure is one line: the cases of a careless or hostile user."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from snake_statics_core.cli.parser import main
from snake_statics_core.errors import Rejection
from snake_statics_core.io import messages as M
from snake_statics_core.io.bag import jazzy_typestore, write_messages

from .conftest import ROOT, config

ROBOT = str(config("experiment_12link"))
TYPES = M.rosbags_types(jazzy_typestore())
T0 = 1_700_000_000 * 10**9


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(code, err, words, status=1):
    assert code == status and err.startswith("error: ") and err.count("\n") == 1, err
    assert words in err, err


def _recording(path, n=5, tensions=(0.98, 0.98, 0.98, 1.96)):
    items = [("cable_tensions", T0 + i * 10**7, M.tensions(TYPES, T0 + i * 10**7, np.array(tensions)))
             for i in range(n)]
    write_messages(path, items)
    return path


def test_no_command_writes_to_its_inputs(capsys, tmp_path):
    bag = _recording(tmp_path / "in")
    mcap = next(bag.glob("*.mcap"))
    before = mcap.read_bytes()
    code, _, err = run(capsys, "replay", str(mcap), "--config", ROBOT, "--out", str(tmp_path / "o"), "--csv", str(mcap))
    one_error_line(code, err, "is the input")
    assert mcap.read_bytes() == before and not (tmp_path / "o").exists()
    data = tmp_path / "data.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4,tip_x,tip_y,tip_z\n1,1,1,2,0,-0.05,0.14\n"
                    "1,1,1,3,0,-0.06,0.13\n1,2,1,2,0,0.01,0.15\n", encoding="utf-8")
    text = data.read_text()
    code, _, err = run(capsys, "diagnose", str(data), "--config", ROBOT, "--json", str(data), "--force")
    one_error_line(code, err, "is the input")
    link = tmp_path / "link.csv"
    link.symlink_to(data)                                  # a path that resolves to the input
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(data), "--output", str(link), "--force")
    one_error_line(code, err, "is the input")
    assert data.read_text() == text


@pytest.mark.parametrize("target, words", [("missing_dir/out.csv", "does not exist"), (".", "is a directory")])
def test_outputs_in_a_missing_directory_or_on_a_directory(capsys, tmp_path, target, words):
    data = tmp_path / "in.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4\n1,1,1,2\n", encoding="utf-8")
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(data), "--output", str(tmp_path / target))
    one_error_line(code, err, words)


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_a_full_disk_is_one_line_and_leaves_nothing(capsys, tmp_path):
    data = tmp_path / "in.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4\n1,1,1,2\n", encoding="utf-8")
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(data), "--output", "/dev/full", "--force")
    one_error_line(code, err, "not a regular file")
    assert Path("/dev/full").is_char_device()


def test_a_write_error_is_one_line_and_leaves_nothing(capsys, tmp_path, monkeypatch):
    """An OS error while the output is written (a full disk): one line, no partial file, no target."""
    import errno
    import snake_statics_core.io.outputs as outputs
    data = tmp_path / "in.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4\n1,1,1,2\n", encoding="utf-8")

    def full(*args):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(outputs, "_rename", full)
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(data), "--output", str(tmp_path / "o.csv"))
    one_error_line(code, err, "No space left on device")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv"]


def test_a_csv_with_a_byte_order_mark_reads(capsys, tmp_path):
    data = tmp_path / "excel.csv"
    data.write_bytes(b"\xef\xbb\xbftension_1,tension_2,tension_3,tension_4\n0.98,0.98,0.98,1.96\n")
    code, out, err = run(capsys, "solve", "--config", ROBOT, "--input", str(data), "--output",
                         str(tmp_path / "o.csv"))
    assert code == 0, err


@pytest.mark.parametrize("extra, words", [
    (["--max-orientation-age", "-1"], "max_orientation_age must be finite and >= 0"),
    (["--max-orientation-age", "nan"], "max_orientation_age must be finite and >= 0"),
    (["--base-frame", "bad frame!"], "--base-frame must be a frame name"),
    (["--tip-sigma", "inf"], "--tip-sigma must be from 1e-09 to 1 m"),
    (["--topics", "tip_pose=/cable_tensions"], "would both be /cable_tensions"),
    (["--topics", "tip_pose=/a", "backbone=/a"], "would both be /a"),
])
def test_replay_options_are_validated_like_the_nodes(capsys, tmp_path, extra, words):
    bag = _recording(tmp_path / "in")
    code, _, err = run(capsys, "replay", str(bag), "--config", ROBOT, "--out", str(tmp_path / "o"), *extra)
    one_error_line(code, err, words)
    assert not (tmp_path / "o").exists()


def test_diagnose_refuses_an_infinite_noise(capsys, tmp_path):
    data = tmp_path / "d.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4,tip_x,tip_y,tip_z\n1,1,1,2,0,-0.05,0.14\n",
                    encoding="utf-8")
    code, _, err = run(capsys, "diagnose", str(data), "--config", ROBOT, "--json", str(tmp_path / "o.json"),
                       "--tip-sigma", "inf")
    one_error_line(code, err, "--tip-sigma must be from 1e-09 to 1 m")


def test_replay_that_estimates_nothing_fails(capsys, tmp_path):
    bag = _recording(tmp_path / "in", tensions=(0.01, 0.0, 0.0, 0.0))
    code, out, err = run(capsys, "replay", str(bag), "--config", ROBOT, "--out", str(tmp_path / "o"))
    one_error_line(code, err, "not one of its 5 tension messages could be estimated")
    assert "5 x no_equilibrium" in out


def test_a_recording_of_a_live_node_is_replayed_with_its_outputs_replaced(capsys, tmp_path):
    bag = _recording(tmp_path / "in")
    code, _, err = run(capsys, "replay", str(bag), "--config", ROBOT, "--out", str(tmp_path / "first"))
    assert code == 0, err
    code, out, err = run(capsys, "replay", str(tmp_path / "first"), "--config", ROBOT, "--out", str(tmp_path / "second"))
    assert code == 0, err
    assert "replaced the recording's own /backbone, /joint_states, /tip_compliance, /tip_pose" in out
    from rosbags.highlevel import AnyReader
    with AnyReader([tmp_path / "second"], default_typestore=jazzy_typestore()) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/tip_pose"] == 5 and counts["/cable_tensions"] == 5


def test_the_same_slack_tensions_have_no_equilibrium_everywhere(capsys, tmp_path, experiment_robot):
    """solve, replay and the node's estimator agree on (0.01, 0, 0, 0): no equilibrium, even after a warm start."""
    from types import SimpleNamespace as NS
    from snake_statics_core.app.estimator import Estimator
    from snake_statics_core.app.replay import replay
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--tensions", "0.01,0,0,0")
    one_error_line(code, err, "no equilibrium")
    items = [("cable_tensions", T0, M.tensions(TYPES, T0, np.array([1.0, 1.0, 1.0, 1.0]))),
             ("cable_tensions", T0 + 10**7, M.tensions(TYPES, T0 + 10**7, np.array([0.01, 0.0, 0.0, 0.0])))]
    write_messages(tmp_path / "in", items)
    assert replay(tmp_path / "in", experiment_robot, None).rejected == {"no_equilibrium": 1}
    est = Estimator(experiment_robot)

    def msg(sec, effort):
        return NS(header=NS(stamp=NS(sec=sec, nanosec=0)), name=[], effort=effort, position=[], velocity=[])

    assert est.tension_message(msg(1, [1.0, 1.0, 1.0, 1.0]), now=0.0).ok        # the warm start exists
    assert est.tension_message(msg(2, [0.01, 0.0, 0.0, 0.0]), now=0.0).rejection is Rejection.NO_EQUILIBRIUM


def _with_friction(tmp_path) -> str:
    """The 12-link robot with a little cable friction: no potential, so an unstable root is kept (there is no
    descent on V to a stable one); the nominal robot's nearly slack sample finds its stable equilibrium."""
    path = tmp_path / "mu.yaml"
    path.write_text(open(ROBOT).read().replace("    gravity: 9.8", "    gravity: 9.8\n    mu: 0.01", 1))
    return str(path)


def test_an_unstable_root_gives_way_to_a_stable_equilibrium_on_every_path(capsys, tmp_path):
    """The nearly slack sample: solve and solve --input both find the stable equilibrium (issue 18: 6)."""
    code, out, _ = run(capsys, "solve", "--config", ROBOT, "--tensions", "0.98,0.98,0.98,1.0045", "--json")
    one = json.loads(out)
    assert code == 0 and one["unstable"] is False
    data = tmp_path / "in.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4\n0.98,0.98,0.98,1.0045\n", encoding="utf-8")
    code, out, err = run(capsys, "solve", "--config", ROBOT, "--input", str(data), "--output", str(tmp_path / "o.csv"))
    assert code == 0, err
    cells = (tmp_path / "o.csv").read_text().splitlines()[1].split(",")
    assert cells[-1] == "false"
    np.testing.assert_allclose([float(v) for v in cells[4:15]], one["theta"], atol=1e-9)


def test_unstable_flags_reach_every_output(capsys, tmp_path):
    robot = _with_friction(tmp_path)
    code, out, _ = run(capsys, "solve", "--config", robot, "--tensions", "0.98,0.98,0.98,1.0045", "--json")
    assert code == 0 and json.loads(out)["unstable"] is True
    data = tmp_path / "in.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4\n0.98,0.98,0.98,1.0045\n0.98,0.98,0.98,1.96\n",
                    encoding="utf-8")
    code, out, err = run(capsys, "solve", "--config", robot, "--input", str(data), "--output", str(tmp_path / "o.csv"))
    assert code == 0, err
    rows = (tmp_path / "o.csv").read_text().splitlines()
    assert rows[1].endswith("true,true") and rows[2].endswith("true,false") and "unstable" in out


def test_an_unexpected_error_is_one_line_without_debug(capsys, monkeypatch):
    import snake_statics_core.cli.parser as cli
    monkeypatch.setitem(cli.COMMANDS, "reproduce", lambda args: 1 / 0)
    code, _, err = run(capsys, "reproduce")
    one_error_line(code, err, "internal error (ZeroDivisionError")
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "reproduce"])


@pytest.mark.parametrize("setup, words", [
    (lambda d: ["--ros-args", "--params-file", str(d / "missing.yaml")], "error: "),
    (lambda d: (d / "bad.yaml").write_text("a: b: c") and ["--ros-args", "--params-file", str(d / "bad.yaml")],
     "error: "),
    (lambda d: ["--ros-args", "--params-file", ROBOT, "-p", "tolerance:=5.0"], "error: "),
    (lambda d: ["--ros-args", "--params-file", ROBOT, "-p", "solver:=magic"], "error: invalid parameter: solver"),
    (lambda d: (d / "twice.yaml").write_text(open(ROBOT).read().replace("n_links: 12", "n_links: 12\n    n_links: 6"))
     and ["--ros-args", "--params-file", str(d / "twice.yaml")], "duplicate key 'n_links'"),
])
def test_the_node_fails_to_start_with_one_line(tmp_path, setup, words):
    exe = Path(sys.executable).parent / "snake_statics_node"
    if not exe.exists():
        pytest.skip("the node's entry point is installed with the package")
    args = setup(tmp_path)
    res = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=60,
                         env=dict(os.environ, ROS_DOMAIN_ID="201"))
    assert res.returncode == 1, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert lines[-1].startswith("error: ") and words in res.stderr and "Traceback" not in res.stderr, res.stderr


def test_play_refuses_a_topic_filter_that_matches_nothing():
    exe = Path(sys.executable).parent / "snake-statics"
    res = subprocess.run([str(exe), "play", str(ROOT / "msg_examples" / "recordings" / "sweep_ground"),
                          "--topics", "/nothing", "--wait", "0"], capture_output=True, text=True, timeout=60,
                         env=dict(os.environ, ROS_DOMAIN_ID="202"))
    assert res.returncode == 1 and res.stderr.startswith("error: --topics: /nothing not in")
    assert res.stderr.count("\n") == 1 and "published" not in res.stdout


def test_the_diagnosis_summary_of_angles_alone_reads(experiment_robot):
    from snake_statics_core.diagnosis import diagnose
    from .test_diagnosis import hidden_effect
    _, _, data = hidden_effect(0, experiment_robot, n=8)
    data = type(data)(data.tensions, data.orientations, np.full_like(data.tips, np.nan), data.thetas)
    first = diagnose(experiment_robot, data, effects=("link_mass",)).summary().splitlines()[0]
    assert first.startswith("the nominal model misses the angles by")


def test_an_infinite_measured_tip_in_a_recording_is_rejected_not_taken_as_unmeasured(tmp_path, experiment_robot):
    from snake_statics_core.app.replay import replay
    items = [("cable_tensions", T0, M.tensions(TYPES, T0, np.array([1.0, 1.0, 1.0, 2.0]))),
             ("measured_tip_pose", T0 + 1, M.measured_tip(TYPES, T0, np.array([0.0, math.inf, 0.1])))]
    write_messages(tmp_path / "in", items)
    assert replay(tmp_path / "in", experiment_robot, None).rejected == {"measurement_values": 1}


def test_a_number_list_may_start_with_a_minus_sign(capsys):
    """argparse alone takes '-0.3,...' for an option; the command line attaches it to its option."""
    import json as _json
    from snake_statics_core.cli.parser import main as core_main
    from .conftest import config as _config
    assert core_main(["solve", "--config", str(_config("experiment_12link")), "--tensions", "1,1,1,2",
                      "--orientation", "-0.0,0,0,1", "--tip-force", "-0.01,0,0", "--json"]) == 0
    doc = _json.loads(capsys.readouterr().out)
    assert doc["converged"] is True


def test_a_closed_pipe_ends_quietly(capsys):
    """`snake-statics ... | head`: the reader going away is not an internal error."""
    import argparse
    from snake_statics_core.cli import parser as cli

    def writes_to_a_closed_pipe(args):
        raise BrokenPipeError(32, "Broken pipe")

    status = cli.run(argparse.Namespace(command="gone", debug=False), {"gone": writes_to_a_closed_pipe})
    assert status == 141
    assert "error" not in capsys.readouterr().err


@pytest.mark.parametrize("stop", [KeyboardInterrupt, OSError])
def test_a_replay_interrupted_after_its_recording_leaves_neither_output(capsys, tmp_path, monkeypatch, stop):
    """--out and --csv appear together or not at all: interrupted (or failing) while the CSV is written, after
    the recording is complete, nothing is left and a rerun is not refused."""
    from snake_statics_core.io.writers import StampedEstimatesWriter
    rec = _recording(tmp_path / "in")

    def broken(*args, **kwargs):
        raise stop() if stop is KeyboardInterrupt else stop(28, "No space left on device")

    monkeypatch.setattr(StampedEstimatesWriter, "write", broken)
    code, _, err = run(capsys, "replay", str(rec), "--config", ROBOT, "--out", str(tmp_path / "o"), "--csv",
                       str(tmp_path / "o.csv"))
    assert code in (1, 130) and err.count("\n") == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]            # no recording, no CSV, no partial file
    if stop is KeyboardInterrupt:
        assert "no output was left behind" in err
    monkeypatch.undo()
    code, _, err = run(capsys, "replay", str(rec), "--config", ROBOT, "--out", str(tmp_path / "o"), "--csv",
                       str(tmp_path / "o.csv"))
    assert code == 0, err
    assert (tmp_path / "o" / "metadata.yaml").exists() and (tmp_path / "o.csv").exists()


def test_a_diagnosis_failing_at_its_report_leaves_no_json_config_or_urdf(capsys, tmp_path, monkeypatch):
    import snake_statics_core.cli.report as report
    data = ROOT / "msg_examples" / "measured" / "paper_table3.csv"
    calls = []

    def broken(*args, **kwargs):
        calls.append(1)
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "_write_files", broken)
    code, _, err = run(capsys, "diagnose", str(data), "--config", str(config("experiment_12link_no_gravity")),
                       "--json", str(tmp_path / "d.json"), "--write-config", str(tmp_path / "c.yaml"),
                       "--report", str(tmp_path / "rep"), "--effects", "link_mass")
    assert calls and code == 130 and "no output was left behind" in err, err
    assert list(tmp_path.iterdir()) == []


def test_force_keeps_a_files_permissions_and_writes_through_a_symbolic_link(capsys, tmp_path):
    data = tmp_path / "in.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4\n1,1,1,2\n", encoding="utf-8")
    private = tmp_path / "private.csv"
    private.write_text("old\n")
    private.chmod(0o600)
    target = tmp_path / "real.csv"
    target.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(target.name)
    for out in (private, link):
        code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(data), "--output", str(out), "--force")
        assert code == 0, err
    assert private.stat().st_mode & 0o777 == 0o600 and private.read_text().startswith("tension_1,")
    assert link.is_symlink() and target.read_text().startswith("tension_1,")


@pytest.mark.parametrize("exe", ["snake_statics_node", "snake-statics"])
def test_ctrl_c_during_start_up_is_at_most_one_line(exe):
    """SIGINT at any moment of start-up once the executable runs (its imports, rcl's init, the warm-up): no
    traceback, at most one line. The executables are the project's wrappers (bin/): a generated console script
    imported the package outside any handler, and a SIGINT there was a traceback."""
    import signal
    import time
    args = (["--ros-args", "--params-file", ROBOT] if exe == "snake_statics_node" else
            ["solve", "--config", ROBOT, "--tensions", "1,1,1,2"])
    for delay in (0.05, 0.15, 0.3, 0.6, 1.0):
        proc = subprocess.Popen([str(Path(sys.executable).parent / exe), *args], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True,
                                env=dict(os.environ, ROS_DOMAIN_ID=str(100 + os.getpid() % 50)))
        try:
            time.sleep(delay)
            proc.send_signal(signal.SIGINT)
            _, err = proc.communicate(timeout=30)
        finally:                   # (a failed wait leaves no node behind, answering a later test's domain)
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        if proc.returncode == 1 and err.startswith("Fatal Python error: init_import_site"):
            continue        # the interpreter's own start-up (site and the environment's .pth files, the ROS wheels'
            #                 bootstrapper among them): on a busy machine 0.05 s lands there, before any of ours
        lines = [line for line in err.splitlines() if line.strip() and "[INFO]" not in line]
        assert "Traceback" not in err and len(lines) <= 1, (delay, err)
        # (-2: the signal came before the interpreter took it over, on a busy machine: it died silently)
        assert proc.returncode in (0, 1, 130) or proc.returncode == -signal.SIGINT and not lines, \
            (delay, proc.returncode, err)
        assert proc.returncode != 1 or lines[0].startswith("error: "), (delay, err)


def test_a_malformed_metadata_yaml_is_one_line_for_every_reader(capsys, tmp_path):
    import shutil
    rec = tmp_path / "rec"
    shutil.copytree(ROOT / "msg_examples" / "recordings" / "turning_base", rec)
    for text in ("rosbag2_bagfile_information: [\n", "x: 1\n"):
        (rec / "metadata.yaml").write_text(text)
        for args in (["replay", str(rec), "--config", ROBOT, "--out", str(tmp_path / "o")],
                     ["diagnose", str(rec), "--config", ROBOT, "--json", str(tmp_path / "d.json")]):
            code, _, err = run(capsys, *args)
            one_error_line(code, err, "cannot open the recording")
    from snake_statics_core.errors import DataFormatError
    from snake_statics_ros.player import load_messages
    with pytest.raises(DataFormatError, match="cannot open the recording"):
        load_messages(rec)


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc, a directory nobody can write in")
def test_an_unwritable_directory_is_refused_before_any_work(capsys, tmp_path):
    """Root may write anywhere a permission check looks: the directory is probed by writing in it."""
    data = tmp_path / "in.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4\n1,1,1,2\n", encoding="utf-8")
    table3 = str(ROOT / "msg_examples" / "measured" / "paper_table3.csv")
    cases = [(["solve", "--config", ROBOT, "--input", str(data), "--output", "/proc/x.csv"], "--output"),
             (["diagnose", table3, "--config", ROBOT, "--json", str(tmp_path / "d.json"), "--report", "/proc/rep"],
              "--report"),
             (["replay", str(ROOT / "msg_examples" / "recordings" / "turning_base"), "--config", ROBOT, "--out",
               "/proc/rec"], "--out"),
             (["urdf", "--config", ROBOT, "--output", "/proc/r.urdf"], "--output")]
    for args, what in cases:
        code, out, err = run(capsys, *args)
        one_error_line(code, err, f"{what} /proc/")
        assert "cannot write in /proc" in err and out == ""           # nothing computed, nothing printed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv"]


def test_the_compiled_csv_numbers_are_pythons_percent_17g_byte_for_byte():
    """io.csvtext.rows writes each number as '%.17g' % x does, or as repr(x) (the same C function underneath): random
    magnitudes, random bit patterns (subnormals, NaNs, infinities among them) and the edge values; it refuses
    what is not a C-contiguous float64 array of the sizes given."""
    from snake_statics_core.io import csvtext
    rng = np.random.default_rng(17)
    bits = rng.integers(0, 2**64, 70_000, dtype=np.uint64).view(np.float64)
    edges = [0.0, -0.0, 1.0, -1.0, 0.1, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, math.nan, math.inf,
             -math.inf, 1e16, 1e17, 123456789012345678.0, 2.0 ** 53 + 1]
    values = np.concatenate([rng.normal(size=70_000) * 10.0 ** rng.integers(-40, 40, 70_000), bits, edges])
    values = values[: len(values) // 7 * 7].reshape(-1, 7)
    assert csvtext.rows(len(values), 7, values) == [",".join("%.17g" % x for x in row) for row in values.tolist()]
    assert csvtext.rows(len(values), 7, values, True) == [",".join(map(repr, row)) for row in values.tolist()]
    assert csvtext.rows(0, 7, np.empty((0, 7))) == []
    with pytest.raises(ValueError, match="needed"):
        csvtext.rows(3, 7, values[:2])
    with pytest.raises(TypeError, match="float64"):
        csvtext.rows(1, 2, np.ones(2, dtype=np.float32))
    with pytest.raises(TypeError, match="float64"):
        csvtext.rows(1, 2, np.ones(2, dtype=np.int64))


def test_the_compiled_csv_numbers_in_the_exact_integer_range_are_percent_17g_byte_for_byte():
    """Magnitudes in [1e-5, 2^53) are formatted in 128-bit integers (io/csvtext.c, g17_exact), not by dtoa: random
    bit patterns with every binary exponent of that range and both signs, the exact ties of the 18th digit (m/4
    and m/2 for m near 2^53, which round half to even), the powers of ten and of two and their neighbours (where
    the decimal exponent's estimate is one low, or the rounding carries into a new digit), and the range's ends."""
    from snake_statics_core.io import csvtext
    rng = np.random.default_rng(2023)
    n = 70_000
    exponents = rng.integers(1023 - 18, 1023 + 54, n).astype(np.uint64) << np.uint64(52)
    bits = rng.integers(0, 2**52, n, dtype=np.uint64) | exponents | (rng.integers(0, 2, n).astype(np.uint64) << np.uint64(63))
    m = rng.integers(2**51, 2**53, n // 2).astype(np.float64)
    p10, p2 = 10.0 ** np.arange(-6, 17), 2.0 ** np.arange(-18, 54)
    edges = np.concatenate([p10, p2, np.nextafter(p10, 0), np.nextafter(p10, np.inf), np.nextafter(p2, 0), -p10,
                            [1e-5, 9.9999999999999995e-06, 2.0 ** 53 - 1, 2.0 ** 53, 0.1, 1 / 3, 2251799813685247.75,
                             2251799813685246.25]])
    values = np.concatenate([bits.view(np.float64), m / 4, m / 2, edges])
    values = values[: len(values) // 7 * 7].reshape(-1, 7)
    assert csvtext.rows(len(values), 7, values) == [",".join("%.17g" % x for x in row) for row in values.tolist()]


def test_a_ctrl_c_at_start_up_whose_keyboardinterrupt_was_discarded_still_stops_the_node(monkeypatch):
    """A SIGINT before rclpy's handler is in place whose KeyboardInterrupt Python discarded (raised inside a
    finalizer, as importlib's module-lock callback: "Exception ignored"): the executable recorded it, and the
    node, started, exits instead of spinning (once in about 150 spawns a node ran on after a Ctrl-C)."""
    import random
    from snake_statics_ros import node, node_main

    def spun(n):
        raise AssertionError("the node spun after a Ctrl-C")

    monkeypatch.setattr(node, "spin", spun)
    monkeypatch.setattr(node_main, "_SIGINTS", [2])
    monkeypatch.setenv("ROS_DOMAIN_ID", str(random.randrange(100, 200)))
    assert node.main(["snake_statics_node", "--ros-args", "--params-file", ROBOT]) == 0


def test_a_ctrl_c_that_a_c_extension_turned_into_another_error_is_still_the_interruption(capsys, monkeypatch):
    """rclpy's compiled module, imported while a SIGINT arrives, raises ImportError from the KeyboardInterrupt
    it caught (seen on a busy machine): the start-up and the command line take it as the interruption."""
    from snake_statics_ros import node_main

    def chained():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as err:
            raise ImportError("initialization failed") from err

    try:
        chained()
    except ImportError as err:
        assert node_main.interrupted(err)
    assert not node_main.interrupted(ImportError("a real one"))
    # numpy's import, interrupted, raises an ImportError that has lost the KeyboardInterrupt: the SIGINT
    # the process received says it
    monkeypatch.setattr(node_main, "_SIGINTS", [2])
    assert node_main.interrupted(ImportError('PyCapsule_Import could not import module "datetime"'))
    monkeypatch.setattr(node_main, "_SIGINTS", [])
    from snake_statics_core.cli import parser
    args = parser.build_parser().parse_args(["solve", "--config", ROBOT, "--tensions", "1,1,1,2"])
    assert parser.run(args, {"solve": lambda a: chained()}) == 130
    assert capsys.readouterr().err.startswith("error: interrupted; no output was left behind")
    assert parser.run(args, {"solve": lambda a: (_ for _ in ()).throw(ImportError("a real one"))}) == 1
    assert "internal error (ImportError: a real one)" in capsys.readouterr().err
    # deeper in the chain, a SIGTERM's too, and behind the project's own error (a read that an interruption
    # cut short is not a corrupt recording)
    from snake_statics_core.cli.signals import Terminated
    from snake_statics_core.errors import DataFormatError

    def deeper(first, outer):
        try:
            chained() if first is None else (_ for _ in ()).throw(first)
        except BaseException as err:
            try:
                raise RuntimeError("cleaning up") from err
            except RuntimeError as again:
                raise outer from again

    assert parser.run(args, {"solve": lambda a: deeper(None, ValueError("x"))}) == 130
    assert capsys.readouterr().err.count("\n") == 1
    assert parser.run(args, {"solve": lambda a: deeper(Terminated(15), ValueError("x"))}) == 143
    assert capsys.readouterr().err.startswith("error: terminated; no output was left behind")
    assert parser.run(args, {"solve": lambda a: deeper(None, DataFormatError("in.mcap: corrupt"))}) == 130
    assert "corrupt" not in capsys.readouterr().err
    assert parser.run(args, {"solve": lambda a: deeper(ValueError("y"), DataFormatError("in.mcap: corrupt"))}) == 1
    assert capsys.readouterr().err == "error: in.mcap: corrupt\n"


@pytest.mark.parametrize("name", ["SIGTERM", "SIGINT"])
def test_a_signal_whose_exception_python_discards_still_ends_the_command(tmp_path, capsys, monkeypatch, name):
    """A signal whose handler runs inside a finalizer: Python drops the exception and prints it, "Exception
    ignored in ..." with a traceback (a replay under SIGHUP once ran on to its end, kept its output and
    exited 0; later it ended right, after that traceback). The signal is recorded: the command's next progress
    update raises it, and without one it ends the command before its outputs are kept; 128 + the signal (130
    for Ctrl-C), one error line and nothing left behind, either way. Other exceptions Python discards are
    still printed by the hook that was in place."""
    import os
    import signal
    from snake_statics_core.cli import parser
    from snake_statics_core.cli.progress import progress
    from snake_statics_core.io.outputs import atomic_output
    signum = getattr(signal, name)
    raised_inside: list[bool] = []

    class SignalledWhenCollected:
        def __del__(self):
            raised_inside.append(True)
            os.kill(os.getpid(), signum)
            for _ in range(1000):                     # the handler runs here: its exception is discarded
                pass
            raised_inside[-1] = False                 # (not reached when it was raised inside)

    def command(with_progress):
        def run(args):
            with atomic_output(tmp_path / "out.txt") as tmp:
                tmp.write_text("written\n")
                SignalledWhenCollected()             # collected at once
                with progress("work", "row", 2) as update:
                    if with_progress:
                        update(1)
                        raise AssertionError("the update went on past the signal")
            return 0
        return run

    printed = []
    monkeypatch.setattr(sys, "unraisablehook", lambda info: printed.append(info.exc_type))
    args = parser.build_parser().parse_args(["solve", "--config", ROBOT, "--tensions", "1,1,1,2"])
    for with_progress in (True, False):
        assert parser.run(args, {"solve": command(with_progress)}) == 128 + signum
        assert raised_inside.pop() is True
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and "no output was left behind" in err
        assert printed == []
        assert sorted(p.name for p in tmp_path.iterdir()) == []
    assert parser.run(args, {"solve": lambda a: 0}) == 0         # nothing stays recorded for the next command

    class FailsWhenCollected:
        def __del__(self):
            raise ValueError("a finalizer's own error")

    FailsWhenCollected()
    assert printed == [ValueError]


def test_the_node_says_nothing_of_a_ctrl_c_python_discarded_and_everything_else(monkeypatch):
    """The executables' hook for exceptions Python discards: a KeyboardInterrupt after a SIGINT (the start-up
    acts on the recorded SIGINT) is not printed; anything else, or a KeyboardInterrupt without a SIGINT, goes
    to the hook that was in place."""
    from snake_statics_ros import node_main
    printed = []
    monkeypatch.setattr(sys, "unraisablehook", node_main.quiet_discarded_interrupts(
        lambda info: printed.append(info.exc_type)))

    class Raises:
        def __init__(self, err):
            self.err = err

        def __del__(self):
            raise self.err

    monkeypatch.setattr(node_main, "_SIGINTS", [2])
    Raises(KeyboardInterrupt())
    assert printed == []
    Raises(ValueError("a finalizer's own error"))
    assert printed == [ValueError]
    monkeypatch.setattr(node_main, "_SIGINTS", [])
    Raises(KeyboardInterrupt())
    assert printed == [ValueError, KeyboardInterrupt]


def test_a_ctrl_c_while_the_command_line_is_parsed_is_one_line(capsys, monkeypatch):
    """Between the import and a command's own handler (the parser being built, the arguments read): seen on
    a busy machine once the imports had got faster; one line and 130, from both entry points."""
    from snake_statics_core.cli import parser
    from snake_statics_ros import cli, node_main

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", interrupt)
    assert node_main.cli_main(["solve", "--config", ROBOT, "--tensions", "1,1,1,2"]) == 130
    assert capsys.readouterr().err == "error: interrupted during start-up\n"
    monkeypatch.setattr(parser, "build_parser", interrupt)
    assert parser.main(["solve", "--config", ROBOT, "--tensions", "1,1,1,2"]) == 130
    assert capsys.readouterr().err == "error: interrupted\n"


def test_the_csv_reader_keeps_line_numbers_across_blank_rows_batches_and_chunks(tmp_path, monkeypatch):
    """Rows are read a batch of lines at a time and parsed in chunks: blank rows (or only separators) are
    skipped wherever they fall, every row keeps its line number in the file, and a bad cell past several
    batches is named by its line."""
    from snake_statics_core.errors import DataFormatError
    from snake_statics_core.io import measured
    monkeypatch.setattr(measured, "_READ_BYTES", 64)           # a few lines a batch
    lines = ["tension_1,tension_2,tension_3,tension_4"]
    want = []
    for i in range(200):
        if i % 7 == 3:
            lines.append(",,," if i % 2 else "   ")
        else:
            lines.append(f"{1 + i % 5},1,1,2")
            want.append(len(lines))
    path = tmp_path / "rows.csv"
    path.write_text("\n".join(lines) + "\n")
    got = [int(v) for data in measured.iter_measured_csv(path, n_cables=4, n_joints=11, require_measurement=False,
                                                         chunk_rows=16) for v in data.lines]
    assert got == want
    rows = [r for data in measured.iter_measured_csv(path, n_cables=4, n_joints=11, require_measurement=False,
                                                     chunk_rows=16) for r in data.rows]
    assert rows == [lines[n - 1] for n in want]
    lines[150] = "1,x,1,2"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFormatError, match=r"rows\.csv:151: column 'tension_2'"):
        list(measured.iter_measured_csv(path, n_cables=4, n_joints=11, require_measurement=False, chunk_rows=16))


def test_each_thread_keeps_its_own_output_group():
    """A worker process runs tasks in threads: one task's outputs went into another's group, so a task that
    failed after another had finished had its outputs put in place anyway. Each thread's group is its own."""
    import tempfile
    import threading
    from snake_statics_core.io.outputs import output_group, write_text
    folder = Path(tempfile.mkdtemp())
    a_open, b_open, a_wrote, b_done = (threading.Event() for _ in range(4))

    def task_a() -> None:
        try:
            with output_group():
                a_open.set()
                b_open.wait(60)
                write_text(folder / "a.txt", "a")          # while b's group is open too
                a_wrote.set()
                b_done.wait(60)
                raise RuntimeError("task a fails after b finished")
        except RuntimeError:
            pass

    def task_b() -> None:
        a_open.wait(60)
        with output_group():
            b_open.set()
            a_wrote.wait(60)
            write_text(folder / "b.txt", "b")
        b_done.set()

    threads = [threading.Thread(target=task_a), threading.Thread(target=task_b)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert sorted(p.name for p in folder.iterdir()) == ["b.txt"]      # a's output discarded with a's failure


def test_leftover_partials_are_the_temporary_names_of_the_outputs_given():
    import tempfile
    from snake_statics_core.io.outputs import leftover_partials
    folder = Path(tempfile.mkdtemp())
    long = "x" * 250                                  # its temporary name is shortened to fit in 255 bytes
    made = [folder / ".rec.partial-123", folder / ".rec.csv.partial-9", folder / f".{long[:243]}.partial-77"]
    for p in made:
        p.mkdir()
    for p in (folder / ".other.partial-1", folder / ".rec.partial-x", folder / "rec"):
        p.mkdir()
    assert leftover_partials([folder / "rec", folder / "rec.csv", folder / long]) == sorted(made)


def test_the_entry_points_only_define_their_command_when_a_spawned_process_imports_them():
    """multiprocessing's spawn (a local Dask cluster's workers) runs the parent's main module as __mp_main__:
    the executables and ``python -m snake_statics_core`` ran their command again there, and each worker of
    ``replay --out-dir`` started a dataset replay of its own."""
    import runpy
    for script in sorted((ROOT / "bin").iterdir()):
        runpy.run_path(str(script), run_name="__mp_main__")          # returns: nothing ran (no SystemExit)
    runpy.run_module("snake_statics_core.__main__", run_name="__mp_main__")

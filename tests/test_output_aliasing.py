"""No output of a command is, or lies inside, one of its inputs or another of its outputs (a file of a recording
stands for the whole recording): refused before any work, the inputs left as they were."""

from __future__ import annotations

import shutil

import pytest

from .conftest import ROOT, config
from .test_files_and_errors import one_error_line, run

RECORDING = ROOT / "msg_examples" / "recordings" / "sweep_ceiling"
ROBOT = str(config("experiment_12link"))


@pytest.fixture()
def recording(tmp_path):
    """A copy of a shipped recording (the shipped one is never a test's output target)."""
    copy = tmp_path / "sg"
    shutil.copytree(RECORDING, copy)
    return copy


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir()}


@pytest.mark.parametrize("command", ["replay", "diagnose"])
def test_a_file_of_the_input_recording_is_an_input(capsys, tmp_path, recording, command):
    """Given as its .mcap file, the recording's metadata.yaml is an input too: never overwritten, even with --force."""
    before = _snapshot(recording)
    mcap = str(next(recording.glob("*.mcap")))
    meta = str(recording / "metadata.yaml")
    if command == "replay":
        code, _, err = run(capsys, "replay", mcap, "--config", ROBOT, "--out", str(tmp_path / "o"), "--csv", meta,
                           "--force")
    else:
        code, _, err = run(capsys, "diagnose", mcap, "--config", ROBOT, "--json", meta, "--force")
    one_error_line(code, err, "lies inside it")
    assert _snapshot(recording) == before


def test_a_replay_never_writes_inside_its_input_recording(capsys, recording):
    code, _, err = run(capsys, "replay", str(recording), "--config", ROBOT, "--out", str(recording / "new"))
    one_error_line(code, err, "lies inside it")
    assert not (recording / "new").exists()


@pytest.mark.parametrize("clash", ["write_config", "json"])
def test_the_outputs_of_a_diagnosis_never_overwrite_one_another(capsys, tmp_path, clash):
    report = tmp_path / "rep"
    data = str(ROOT / "msg_examples" / "measured" / "paper_table3.csv")
    if clash == "write_config":          # the calibrated file would be replaced by the summary
        extra = ["--json", str(tmp_path / "d.json"), "--write-config", str(report / "summary.txt")]
    else:                                # the JSON would be replaced by a figure
        extra = ["--json", str(report / "shapes.png")]
    code, _, err = run(capsys, "diagnose", data, "--config", ROBOT, "--report", str(report), *extra)
    one_error_line(code, err, "would overwrite one another")
    assert not report.exists()


def test_replay_csv_inside_the_output_recording_is_refused(capsys, tmp_path, recording):
    out = tmp_path / "o"
    code, _, err = run(capsys, "replay", str(recording), "--config", ROBOT, "--out", str(out), "--csv",
                       str(out / "e.csv"))
    one_error_line(code, err, "would overwrite one another")
    assert not out.exists()


def test_a_report_in_a_missing_directory_is_refused_like_every_other_output(capsys, tmp_path):
    data = str(ROOT / "msg_examples" / "measured" / "paper_table3.csv")
    code, _, err = run(capsys, "diagnose", data, "--config", ROBOT, "--json", str(tmp_path / "d.json"), "--report",
                       str(tmp_path / "missing" / "rep"))
    one_error_line(code, err, "does not exist")
    assert not (tmp_path / "missing").exists() and not (tmp_path / "d.json").exists()


def test_a_damaged_chunk_is_an_error_naming_the_topic_not_a_silent_loss(capsys, tmp_path, recording):
    """XOR some bytes of a chunk: the reader skipped it and the replay said '80 of 80 estimated' of 720."""
    mcap = next(recording.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    for i in range(30000, 30400, 7):
        data[i] ^= 0x5A
    mcap.write_bytes(bytes(data))
    code, _, err = run(capsys, "replay", str(recording), "--config", ROBOT, "--out", str(tmp_path / "o"))
    one_error_line(code, err, "messages the recording lists could be read")
    assert "topic /" in err and "missing" in err and not (tmp_path / "o").exists()

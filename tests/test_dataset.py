"""A dataset of recordings replayed at once on a local Dask cluster of processes (``replay REC... --out-dir``).

Real processes throughout: the command runs as a process and starts its own cluster; no test asserts on
timing, and each waits on conditions with generous time-outs (a busy two-core machine).
"""

from __future__ import annotations

import csv
import fcntl
import os
import pty
import shutil
import signal
import struct
import termios
import threading

from snake_statics_core.cli.parser import main
from snake_statics_core.errors import Rejection

from .dataset_support import (BUNDLED, CONFIG, alive_in_group, bundled_dataset, command, files, finish, hidden,
                              single_replays, tension_recording, wait_for)


def _summary(path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_four_recordings_on_two_workers_are_byte_identical_to_single_replays(tmp_path):
    recordings = bundled_dataset(tmp_path / "data")
    single_replays(recordings, tmp_path / "ref")
    proc = command("replay", str(tmp_path / "data"), "--config", CONFIG, "--out-dir", str(tmp_path / "out"),
                   "--csv-dir", str(tmp_path / "csv"), "--jobs", "2", "--summary", str(tmp_path / "summary.csv"))
    code, out, err = finish(proc)
    assert code == 0, err
    assert err == ""                                       # not a terminal: no bar, and nothing else
    assert "4 recordings: 4 replayed on 2 local processes" in out
    ref = files(tmp_path / "ref")
    assert files(tmp_path / "out") == {k: v for k, v in ref.items() if "/" in k}          # the recordings
    assert files(tmp_path / "csv") == {k: v for k, v in ref.items() if k.endswith(".csv")}   # and the CSVs
    assert hidden(tmp_path / "out") == [] and hidden(tmp_path / "csv") == []

    rows = _summary(tmp_path / "summary.csv")
    assert [r["recording"] for r in rows] == [str(r) for r in recordings]
    assert list(rows[0]) == ["recording", "status", "messages", "tensions", "estimates", "written",
                             *(f"rejected_{r.value}" for r in Rejection), "seconds", "error"]
    for row in rows:
        assert row["status"] == "replayed" and row["error"] == ""
        assert int(row["estimates"]) == int(row["tensions"]) > 500
        assert int(row["messages"]) < int(row["written"])
        assert float(row["seconds"]) > 0
    assert {r["rejected_wrench_no_noise"] for r in rows[:2]} == {"6"}   # the sweeps' measurements: no noise given

    # run again: every recording's outputs are complete, so none is replayed
    before = files(tmp_path / "out")
    code, out, err = finish(command("replay", str(tmp_path / "data"), "--config", CONFIG, "--out-dir",
                                    str(tmp_path / "out"), "--csv-dir", str(tmp_path / "csv"), "--summary",
                                    str(tmp_path / "again.csv")))
    assert code == 0, err
    assert "0 replayed, 4 skipped (outputs complete)" in out
    assert {r["status"] for r in _summary(tmp_path / "again.csv")} == {"skipped"}
    assert files(tmp_path / "out") == before

    # --force replays them again: the same bytes, nothing set aside left
    code, out, err = finish(command("replay", *map(str, recordings[:2]), "--config", CONFIG, "--out-dir",
                                    str(tmp_path / "out"), "--csv-dir", str(tmp_path / "csv"), "--jobs", "2",
                                    "--force"))
    assert code == 0, err
    assert "2 replayed" in out
    assert files(tmp_path / "out") == before and hidden(tmp_path / "out") == []


def test_a_damaged_recording_among_good_ones_is_its_error_line_and_exit_1(tmp_path):
    recordings = bundled_dataset(tmp_path / "data")
    damaged = recordings[1]                                  # sweep_ground: its mcap cut in half
    mcap = next(damaged.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    good = [r for r in recordings if r != damaged]
    single_replays(good, tmp_path / "ref", csv=False)
    code, out, err = finish(command("replay", str(tmp_path / "data"), "--config", CONFIG, "--out-dir",
                                    str(tmp_path / "out"), "--jobs", "2", "--summary", str(tmp_path / "s.csv")))
    assert code == 1
    lines = err.splitlines()
    assert len(lines) == 2, err
    assert lines[0].startswith(f"error: {damaged}: ")                 # the recording's own one line
    assert lines[1].startswith("error: 1 of 4 recordings failed") and str(damaged) in lines[1]
    assert files(tmp_path / "out") == files(tmp_path / "ref")          # the others complete, the damaged one absent
    assert hidden(tmp_path / "out") == []
    rows = {r["recording"]: r for r in _summary(tmp_path / "s.csv")}
    assert rows[str(damaged)]["status"] == "failed" and rows[str(damaged)]["error"] == lines[0][len("error: "):]
    assert all(rows[str(r)]["status"] == "replayed" for r in good)

    # the damaged recording alone, as a single replay: the same error
    code, _, single_err = finish(command("replay", str(damaged), "--config", CONFIG, "--out", str(tmp_path / "one")))
    assert code == 1 and single_err.strip() == lines[0]


def test_ctrl_c_stops_the_tasks_and_the_cluster_and_leaves_no_temporary_output(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    for i in range(4):
        tension_recording(data / f"rec_{i}", 8000, seed=i)
    proc = command("replay", str(data), "--config", CONFIG, "--out-dir", str(tmp_path / "out"), "--csv-dir",
                   str(tmp_path / "out"), "--jobs", "2")
    try:
        wait_for(lambda: (tmp_path / "out").is_dir() and hidden(tmp_path / "out"), 600,
                 "an output being written", proc)
        os.killpg(proc.pid, signal.SIGINT)                   # as a terminal's Ctrl-C: the whole group
        code, out, err = finish(proc)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert code == 130, err
    assert err.startswith("error: interrupted") and err.count("\n") == 1, err
    assert hidden(tmp_path / "out") == []                     # nothing partial
    done = {p.name for p in (tmp_path / "out").iterdir() if not p.name.endswith(".csv")}
    assert {p.name[:-4] for p in (tmp_path / "out").iterdir() if p.name.endswith(".csv")} == done   # both, or none
    if done:                                                # finished before the Ctrl-C: kept whole, and said so
        assert "which are kept" in err
        single_replays([data / name for name in sorted(done)], tmp_path / "ref")
        assert files(tmp_path / "out") == files(tmp_path / "ref")
    wait_for(lambda: not alive_in_group(proc.pid), 120, "the cluster's processes to end")


def test_ctrl_c_while_the_cluster_starts_is_the_one_line_too(tmp_path):
    """The Ctrl-C reaches the workers before they ignore SIGINT and the command while the cluster is half
    started: it printed the workers' tracebacks, and one of the cluster's own at exit."""
    bundled_dataset(tmp_path / "data")
    proc = command("replay", str(tmp_path / "data"), "--config", CONFIG, "--out-dir", str(tmp_path / "out"),
                   "--jobs", "2")
    try:
        wait_for(lambda: len(alive_in_group(proc.pid)) > 1, 600, "the cluster's first process", proc)
        os.killpg(proc.pid, signal.SIGINT)
        code, out, err = finish(proc)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert code == 130, err
    assert err.startswith("error: interrupted") and err.count("\n") == 1, err
    assert not (tmp_path / "out").exists() or hidden(tmp_path / "out") == []
    wait_for(lambda: not alive_in_group(proc.pid), 120, "the cluster's processes to end")


def test_progress_shows_recordings_and_messages_per_second_on_a_terminal(tmp_path):
    bundled_dataset(tmp_path / "data")
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 200, 0, 0))   # a terminal 200 columns wide
    proc = command("replay", str(tmp_path / "data"), "--config", CONFIG, "--out-dir", str(tmp_path / "out"),
                   "--jobs", "2", stderr=slave)                  # stderr a terminal: the bar is shown
    os.close(slave)
    shown = []

    def read() -> None:
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:
                return
            if not chunk:
                return
            shown.append(chunk.decode(errors="replace"))

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    code, out, _ = finish(proc)
    reader.join(timeout=60)
    os.close(master)
    text = "".join(shown)
    assert code == 0, text
    assert "msg/s" in text and "4/4 recordings" in text and "rec/s" in text, text


# ---- before any work: the task list and its checks (in this process: no cluster is started) ---------------

def test_outputs_are_named_after_their_recordings_and_checked_before_any_work(tmp_path, capsys):
    recordings = bundled_dataset(tmp_path / "data")
    other = tmp_path / "other"
    shutil.copytree(recordings[0], other / recordings[0].name)
    base = ["--config", CONFIG]

    def fails(*args: str) -> str:
        code = main(["replay", *args])
        captured = capsys.readouterr()
        assert code in (1, 2), captured
        return captured.err

    assert "would both be written as" in fails(str(recordings[0]), str(other), *base, "--out-dir", str(tmp_path / "o"))
    assert "given twice" in fails(str(tmp_path / "data"), str(recordings[0]), *base, "--out-dir", str(tmp_path / "o"))
    assert "no such recording or folder" in fails(str(tmp_path / "nope"), *base, "--out-dir", str(tmp_path / "o"))
    empty = tmp_path / "empty"
    empty.mkdir()
    assert "nor a folder holding recordings" in fails(str(empty), *base, "--out-dir", str(tmp_path / "o"))
    assert "lies inside, the input" in fails(str(tmp_path / "data"), *base, "--out-dir", str(tmp_path / "data" / "x"))
    assert "--out takes one recording" in fails(*map(str, recordings[:2]), *base, "--out", str(tmp_path / "o"))
    assert "--jobs is for a dataset replay" in fails(str(recordings[0]), *base, "--out", str(tmp_path / "o"),
                                                      "--jobs", "2")
    assert "--csv-dir" in fails(str(recordings[0]), *base, "--out-dir", str(tmp_path / "o"), "--csv", "x.csv")
    assert "--jobs is for the local cluster" in fails(str(recordings[0]), *base, "--out-dir", str(tmp_path / "o"),
                                                       "--jobs", "2", "--scheduler", "tcp://127.0.0.1:8786")
    assert "--jobs must be" in fails(str(recordings[0]), *base, "--out-dir", str(tmp_path / "o"), "--jobs", "0")
    assert "--scheduler: expected" in fails(str(recordings[0]), *base, "--out-dir", str(tmp_path / "o"),
                                            "--scheduler", "127.0.0.1:8786")
    out = tmp_path / "o"
    out.mkdir()
    (out / recordings[0].name).write_text("not a recording")
    assert "exists and is not a recording" in fails(str(recordings[0]), *base, "--out-dir", str(out))
    assert "would overwrite" in fails(str(recordings[1]), *base, "--out-dir", str(out), "--summary",
                                      str(out / recordings[1].name))
    assert not (tmp_path / "o" / recordings[1].name).exists()


def test_outputs_partly_there_need_force(tmp_path, capsys):
    recordings = bundled_dataset(tmp_path / "data")[:1]
    single_replays(recordings, tmp_path / "out", csv=False)              # an earlier run without --csv-dir
    code = main(["replay", str(recordings[0]), "--config", CONFIG, "--out-dir", str(tmp_path / "out"), "--csv-dir",
                 str(tmp_path / "csv")])
    err = capsys.readouterr().err
    assert code == 1 and "outputs are partly there" in err and "--force" in err


def test_a_recording_replayed_as_a_task_is_the_single_replay_and_fails_as_it_does(tmp_path, experiment_robot,
                                                                                  capsys):
    """The task's own function, here without a cluster: the same files, and the same error for a recording
    that estimates nothing (every tension negative), none of whose outputs is kept."""
    from snake_statics_core.io import messages as M
    from snake_statics_core.io.bag import jazzy_typestore, write_messages
    from snake_statics_core.parallel import ReplayJob, Status, find_recordings, plan_dataset, replay_recording
    shutil.copytree(BUNDLED / "sweep_ceiling", tmp_path / "data" / "sweep_ceiling")
    recordings = [tmp_path / "data" / "sweep_ceiling"]
    types = M.rosbags_types(jazzy_typestore())
    bad = tmp_path / "data" / "all_negative"
    write_messages(bad, [("cable_tensions", 10**9 + i, M.tensions(types, 10**9 + i, [-1.0, 1, 1, 1]))
                         for i in range(5)])
    single_replays(recordings, tmp_path / "ref")
    tasks = plan_dataset(find_recordings([tmp_path / "data"]), tmp_path / "out", tmp_path / "out")
    assert [t.out.name for t in tasks] == ["all_negative", "sweep_ceiling"]
    results = [replay_recording(t, ReplayJob(experiment_robot)) for t in tasks]
    assert [r.status for r in results] == [Status.FAILED, Status.REPLAYED]
    assert results[0].error == f"{bad}: not one of its 5 tension messages could be estimated (5 rejected)"
    assert results[0].estimates == 0 and results[0].rejected == {"tensions_negative": 5}
    assert files(tmp_path / "out") == files(tmp_path / "ref")
    capsys.readouterr()
    code = main(["replay", str(bad), "--config", CONFIG, "--out", str(tmp_path / "single")])
    assert code == 1 and capsys.readouterr().err == f"error: {results[0].error}\n"
    assert not (tmp_path / "single").exists()

"""A dataset replayed on a Dask cluster started as separate processes (``replay ... --scheduler ADDRESS``).

``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1, the scheduler on a port the system chose
(it writes its address into a scheduler file); every process is ended when the test ends, failed or not.
The workers run without a nanny, so a worker's process is the one that writes its recordings (their
temporary names carry its PID) and a killed worker stays dead: its tasks go to the other.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pytest

from .dataset_support import (CONFIG, bundled_dataset, command, files, finish, hidden, single_replays,
                              tension_recording, wait_for)

distributed = pytest.importorskip("distributed")


class Cluster:
    """The scheduler and its workers, each a process of its own session, logging into ``logs``."""

    def __init__(self, tmp_path) -> None:
        self.tmp, self.procs, self.logs = tmp_path, [], []
        self.address = ""

    def start(self, n_workers: int = 2) -> "Cluster":
        file = self.tmp / "scheduler.json"
        self._spawn("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--dashboard-address",
                    "127.0.0.1:0", "--scheduler-file", str(file))
        wait_for(lambda: file.is_file() and file.stat().st_size > 0 and "address" in file.read_text(), 300,
                 "the scheduler's address")
        self.address = json.loads(file.read_text())["address"]
        self.workers = [self._spawn("worker", self.address, "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny",
                                    "--no-dashboard", "--name", f"w{i}") for i in range(n_workers)]
        with distributed.Client(self.address, timeout=300) as client:
            client.wait_for_workers(n_workers, timeout=300)
        return self

    def _spawn(self, *args: str) -> subprocess.Popen:
        log = open(self.tmp / f"dask-{len(self.procs)}.log", "w")
        self.logs.append(log)
        proc = subprocess.Popen([sys.executable, "-m", "dask", *args], stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
        self.procs.append(proc)
        return proc

    def stop(self) -> None:
        for proc in reversed(self.procs):
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in reversed(self.procs):
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=60)
        for log in self.logs:
            log.close()


@pytest.fixture
def cluster(tmp_path):
    running = Cluster(tmp_path)
    try:
        yield running.start()
    finally:
        running.stop()


def test_a_cluster_of_separate_processes_writes_the_same_bytes(tmp_path, cluster):
    """The paths given relative to the command's directory, which is not the workers'."""
    recordings = bundled_dataset(tmp_path / "data")
    single_replays(recordings, tmp_path / "ref")
    assert os.getcwd() != str(tmp_path)                           # (the workers' directory)
    code, out, err = finish(command("replay", *(f"data/{r.name}" for r in recordings), "--config", CONFIG,
                                    "--out-dir", "out", "--csv-dir", "out", "--scheduler", cluster.address,
                                    "--summary", "s.csv", cwd=tmp_path))
    assert code == 0, err
    assert f"4 replayed on the Dask cluster at {cluster.address}" in out
    assert (tmp_path / "s.csv").read_text().splitlines()[1].startswith("data/sweep_ceiling,replayed,")
    assert files(tmp_path / "out") == files(tmp_path / "ref")
    assert hidden(tmp_path / "out") == []


def test_a_worker_killed_in_the_middle_has_its_recordings_retried_on_the_other(tmp_path, cluster):
    data = tmp_path / "data"
    data.mkdir()
    recordings = [tension_recording(data / f"rec_{i}", 6000, seed=i) for i in range(6)]
    victim = cluster.workers[0]
    proc = command("replay", str(data), "--config", CONFIG, "--out-dir", str(tmp_path / "out"), "--csv-dir",
                   str(tmp_path / "out"), "--scheduler", cluster.address, "--summary", str(tmp_path / "s.csv"))
    try:
        # the victim is writing a recording: a temporary output that carries its PID
        wait_for(lambda: (tmp_path / "out").is_dir() and any(p.name.endswith(f".partial-{victim.pid}")
                                                             for p in (tmp_path / "out").iterdir()),
                 600, "the first worker to write a recording", proc)
        writing = sorted(p.name for p in (tmp_path / "out").iterdir() if p.name.endswith(f".partial-{victim.pid}"))
        victim.kill()
        victim.wait(timeout=60)
        code, out, err = finish(proc)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert code == 0, err
    assert "6 replayed" in out and "0 failed" in out
    assert hidden(tmp_path / "out") == []                       # the killed worker's temporary outputs removed
    single_replays(recordings, tmp_path / "ref")
    assert files(tmp_path / "out") == files(tmp_path / "ref")   # every output complete: the same bytes
    killed_in = {name[1:].split(".partial-")[0].removesuffix(".csv") for name in writing}
    assert killed_in and killed_in <= {r.name for r in recordings}


def test_an_unreachable_scheduler_is_one_error_line(tmp_path):
    import socket
    recordings = bundled_dataset(tmp_path / "data")
    with socket.socket() as s:                                  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "3s"}
    code, _, err = finish(command("replay", str(recordings[0]), "--config", CONFIG, "--out-dir", str(tmp_path / "o"),
                                  "--scheduler", f"tcp://127.0.0.1:{port}", env=env))
    assert code == 1
    assert err.startswith(f"error: --scheduler tcp://127.0.0.1:{port}: cannot connect") and err.count("\n") == 1, err
    assert not (tmp_path / "o").exists()

"""What the dataset tests share: recordings to replay, the single replay of each, the command as a process."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .conftest import ROOT, config

CONFIG = str(config("experiment_12link"))
BUNDLED = ROOT / "msg_examples" / "recordings"
#: [s] how long a command of these tests may take on a busy two-core machine before the test gives up on it
TIMEOUT = 900


def bundled_dataset(folder: Path) -> list[Path]:
    """Four recordings of the bundled size in ``folder``: the three bundled ones and the first again under
    another name."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("sweep_ground", "sweep_ceiling", "turning_base"):
        shutil.copytree(BUNDLED / name, folder / name)
    shutil.copytree(BUNDLED / "sweep_ground", folder / "sweep_ground_again")
    return sorted(folder.iterdir())


def tension_recording(path: Path, n: int, seed: int) -> Path:
    """A recording of ``n`` tension messages at 1 kHz with an orientation every tenth (seeded tensions)."""
    from snake_statics_core.io import messages as M
    from snake_statics_core.io.bag import jazzy_typestore, write_messages
    types = M.rosbags_types(jazzy_typestore())
    rng = np.random.default_rng(seed)
    t0 = 1_700_000_000 * 10**9
    items = []
    for i in range(n):
        t = t0 + i * 1_000_000
        if i % 10 == 0:
            a = 0.3 * np.sin(i / n * np.pi)
            items.append(("base_orientation", t - 1, M.orientation(types, t - 1,
                                                                   np.array([np.sin(a / 2), 0, 0, np.cos(a / 2)]))))
        items.append(("cable_tensions", t, M.tensions(types, t, rng.uniform(0.8, 3.0, 4))))
    write_messages(path, items)
    return path


def single_replays(recordings: list[Path], ref: Path, csv: bool = True) -> None:
    """Each recording replayed alone (``replay REC --out REF/NAME [--csv REF/NAME.csv]``), in this process."""
    from snake_statics_core.cli.parser import main
    ref.mkdir(parents=True, exist_ok=True)
    for rec in recordings:
        args = ["replay", str(rec), "--config", CONFIG, "--out", str(ref / rec.name)]
        if csv:
            args += ["--csv", str(ref / f"{rec.name}.csv")]
        assert main(args) == 0, rec


def files(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` by its relative path, with its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def hidden(folder: Path) -> list[str]:
    """Names under ``folder`` that start with a dot (temporary outputs, set-aside recordings)."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob(".*"))


def command(*args: str, **kwargs) -> subprocess.Popen:
    """``python -m snake_statics_core ARGS`` as a process of its own group (a Ctrl-C test signals the group)."""
    options = dict(stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    return subprocess.Popen([sys.executable, "-m", "snake_statics_core", *args], **{**options, **kwargs})


def finish(proc: subprocess.Popen, timeout: float = TIMEOUT) -> tuple[int, str, str]:
    """Wait for ``proc``; on a time-out, kill its whole group and fail."""
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        kill_group(proc)
        out, err = proc.communicate()
        raise AssertionError(f"the command did not end within {timeout} s:\n{out}\n{err}")
    return proc.returncode, out, err


def kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL every process of ``proc``'s group (its workers too)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def alive_in_group(pgid: int) -> list[str]:
    """Processes of group ``pgid`` still running (zombies, which are dead, left out)."""
    res = subprocess.run(["ps", "-o", "pid=,stat=,args=", "-g", str(pgid)], capture_output=True, text=True,
                         check=False)
    return [line for line in res.stdout.splitlines() if line.split() and not line.split()[1].startswith("Z")]


def wait_for(condition, timeout: float, what: str, proc: subprocess.Popen | None = None) -> None:
    """Poll ``condition`` until it holds; fail after ``timeout`` or when ``proc`` ended first."""
    deadline = time.monotonic() + timeout
    while not condition():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the command ended before {what}: {proc.communicate()}")
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting for {what} after {timeout} s")
        time.sleep(0.02)

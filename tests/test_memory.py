"""Memory flat in the input's length: solve --input and replay hold one solver batch of the engine's blocks at a
time, however many rows or messages (tracemalloc counts every Python and numpy allocation, so the peaks compare
exactly, whatever else the machine runs)."""

from __future__ import annotations

import tracemalloc

import numpy as np

from snake_statics_core.cli.parser import main
from snake_statics_core.io import messages as M
from snake_statics_core.io.bag import jazzy_typestore, write_messages

from .conftest import config

ROBOT = str(config("experiment_12link"))
MIB = 2 ** 20


def peak(argv: list[str]) -> float:
    """[MiB] the peak of traced allocations while the command runs."""
    tracemalloc.start()
    try:
        code = main(argv)
        return tracemalloc.get_traced_memory()[1] / MIB if code == 0 else float("nan")
    finally:
        tracemalloc.stop()


def rows_csv(path, n: int) -> str:
    rng = np.random.default_rng(n)
    T = rng.uniform(0.5, 5.0, (n, 4))
    path.write_text("tension_1,tension_2,tension_3,tension_4\n" + "".join(",".join(repr(float(v)) for v in t) + "\n"
                                                                      for t in T))
    return str(path)


def recording(path, n: int) -> str:
    types = M.rosbags_types(jazzy_typestore())
    rng = np.random.default_rng(n)
    t0 = 1_000_000_000_000
    level = np.array([0.0, 0.0, 0.0, 1.0])
    items = [("base_orientation", t0 + i * 1_000_000 - 1, M.orientation(types, t0 + i * 1_000_000 - 1, level))
             for i in range(0, n, 100)]                              # an orientation every 100 ms
    items += [("cable_tensions", t0 + i * 1_000_000, M.tensions(types, t0 + i * 1_000_000, rng.uniform(0.5, 5.0, 4)))
              for i in range(n)]
    items.sort(key=lambda item: item[1])
    write_messages(path, items)
    return str(path)


def test_solve_input_memory_does_not_grow_with_the_rows(tmp_path, capsys):
    """Three chunks or twelve: the same peak (one chunk being written while the next is read)."""
    small = peak(["solve", "--config", ROBOT, "--input", rows_csv(tmp_path / "a.csv", 6_000), "--output",
                  str(tmp_path / "a_out.csv"), "--compliance"])
    large = peak(["solve", "--config", ROBOT, "--input", rows_csv(tmp_path / "b.csv", 24_000), "--output",
                  str(tmp_path / "b_out.csv"), "--compliance"])
    capsys.readouterr()
    assert large - small < 8.0, (small, large)         # chunks of 8,192 rows joined from slices: +60 MiB


def test_replay_memory_does_not_grow_with_the_messages(tmp_path, capsys):
    small = peak(["replay", recording(tmp_path / "a", 5_000), "--config", ROBOT, "--out", str(tmp_path / "a_out")])
    large = peak(["replay", recording(tmp_path / "b", 15_000), "--config", ROBOT, "--out", str(tmp_path / "b_out")])
    capsys.readouterr()
    assert large - small < 8.0, (small, large)


def test_every_batch_solved_is_at_most_one_solver_batch(tmp_path, capsys, monkeypatch):
    """solve --input and replay hand the solver chunks it solves in one call (their blocks are never joined)."""
    from snake_statics_core.solvers import NewtonBatch, batch_rows

    sizes = []
    for entry in ("__call__", "rows"):                  # (Newton's batch: every caller's, the estimator's rows)
        def counting(self, T, *args, _solve=getattr(NewtonBatch, entry), **kwargs):
            sizes.append(len(T))
            return _solve(self, T, *args, **kwargs)

        monkeypatch.setattr(NewtonBatch, entry, counting)
    assert main(["solve", "--config", ROBOT, "--input", rows_csv(tmp_path / "a.csv", 9_000), "--output",
                 str(tmp_path / "a_out.csv")]) == 0
    assert main(["replay", recording(tmp_path / "r", 9_000), "--config", ROBOT, "--out", str(tmp_path / "r_out")]) == 0
    capsys.readouterr()
    most = batch_rows(11)
    assert sum(sizes) >= 18_000 and max(sizes) <= most, (max(sizes), most)

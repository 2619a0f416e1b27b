"""estimate-force reads, estimates and writes a chunk at a time, as solve --input does (memory flat in the rows;
the figures: benchmarks/force.py --memory)."""

from __future__ import annotations

import math

import pytest

import snake_statics_core.cli.estimate_force as command
import snake_statics_core.io.measured as measured
import snake_statics_core.io.writers as writers
from snake_statics_core.cli.parser import main
from snake_statics_core.io import load_robot_params

from .conftest import config
from .test_force_cli import measured_csv

ROBOT = config("experiment_12link")


def test_estimate_force_writes_each_chunk_before_it_reads_the_next(tmp_path, monkeypatch, capsys):
    """With a chunk of FORCE_CHUNK rows read at a time, every row block is written while at most that chunk
    has been read, and the output is byte for byte that of reading the file whole (the rows are estimated in
    the same blocks of FORCE_CHUNK: a row's last digits depend on the batch it is solved in)."""
    data = tmp_path / "data.csv"
    measured_csv(data, load_robot_params(ROBOT), 600, 3, tip=True, angles=True, converged_only=True)
    argv = ["estimate-force", str(data), "--config", str(ROBOT), "--tip-sigma", "0.0003", "--theta-sigma",
            str(math.radians(0.3))]
    rows = len(data.read_text().splitlines()) - 1
    whole = main([*argv, "--output", str(tmp_path / "whole.csv")])     # (1: a row without a fit, marked)
    assert whole in (0, 1), capsys.readouterr().err
    read, seen = [0], []
    reader, write = measured.iter_measured_csv, writers.ForceEstimatesWriter.write

    def counting_reader(*args, **kwargs):
        for chunk in reader(*args, **kwargs):
            read[0] += len(chunk)
            yield chunk

    def recording_write(self, lines, *args):
        seen.append((read[0], len(lines)))
        write(self, lines, *args)

    monkeypatch.setattr(command, "READ_CHUNK", command.FORCE_CHUNK)
    monkeypatch.setattr(measured, "iter_measured_csv", counting_reader)
    monkeypatch.setattr(writers.ForceEstimatesWriter, "write", recording_write)
    assert main([*argv, "--output", str(tmp_path / "chunked.csv")]) == whole, capsys.readouterr().err
    written = 0
    for read_so_far, n in seen:
        assert read_so_far <= written + command.FORCE_CHUNK, seen      # never more than the chunk in hand
        assert n <= command.FORCE_CHUNK
        written += n
    assert written == rows and len(seen) == -(-rows // command.FORCE_CHUNK) >= 2
    assert (tmp_path / "chunked.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()


def test_a_bad_row_in_a_later_chunk_is_one_error_line_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    data = tmp_path / "data.csv"
    measured_csv(data, load_robot_params(ROBOT), 200, 4, tip=True, angles=False, converged_only=True)
    lines = data.read_text().splitlines()
    header = lines[0].split(",")
    cells = lines[150].split(",")
    for c in ("tip_x", "tip_y", "tip_z"):
        cells[header.index(c)] = ""
    lines[150] = ",".join(cells)
    data.write_text("\n".join(lines) + "\n")
    monkeypatch.setattr(command, "READ_CHUNK", 64)
    out = tmp_path / "forces.csv"
    code = main(["estimate-force", str(data), "--config", str(ROBOT), "--output", str(out), "--tip-sigma", "0.0003"])
    err = capsys.readouterr().err
    assert code == 1 and err.startswith("error: ") and err.count("\n") == 1, err
    assert f"{data}:151: the row measures" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.csv"]

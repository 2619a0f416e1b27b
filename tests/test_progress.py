"""Long commands show tqdm's bar (rate, ETA) on a terminal and nothing elsewhere."""

from __future__ import annotations

import io
import sys

import numpy as np

from .conftest import config
from .test_files_and_errors import run


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _csv(path, n=3000):
    rows = np.random.default_rng(0).uniform(0.5, 3.0, (n, 4))
    path.write_text("tension_1,tension_2,tension_3,tension_4\n"
                    + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))


def test_solve_input_shows_a_bar_with_a_rate_on_a_terminal(tmp_path, monkeypatch):
    from snake_statics_core.cli.parser import main
    _csv(tmp_path / "in.csv")
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    code = main(["solve", "--config", str(config("experiment_12link")), "--input", str(tmp_path / "in.csv"),
                 "--output", str(tmp_path / "o.csv")])
    assert code == 0
    shown = terminal.getvalue()
    assert "solve" in shown and "3.00k/3.00k" in shown and "row/s" in shown, shown


def test_nothing_is_shown_when_stderr_is_not_a_terminal(capsys, tmp_path):
    _csv(tmp_path / "in.csv", 300)
    code, _, err = run(capsys, "solve", "--config", str(config("experiment_12link")), "--input",
                       str(tmp_path / "in.csv"), "--output", str(tmp_path / "o.csv"))
    assert code == 0 and err == ""


def test_diagnose_and_estimate_force_show_a_bar_on_a_terminal(tmp_path, monkeypatch):
    from snake_statics_core.cli.parser import main
    from .conftest import ROOT
    table3 = str(ROOT / "msg_examples" / "measured" / "paper_table3.csv")
    for args, words in ((["diagnose", table3, "--config", str(config("experiment_12link_no_gravity")), "--json",
                          str(tmp_path / "d.json"), "--effects", "link_mass", "base_tilt"], ("diagnose", "fit/s")),
                        (["estimate-force", table3, "--config", str(config("experiment_12link")), "--output",
                          str(tmp_path / "f.csv"), "--tip-sigma", "0.001", "--theta-sigma", "0.01"],
                         ("estimate-force", "row/s"))):
        terminal = _Terminal()
        monkeypatch.setattr(sys, "stderr", terminal)
        assert main(args) in (0, 1)
        monkeypatch.undo()
        shown = terminal.getvalue()
        assert all(w in shown for w in words), shown


def test_the_replay_bar_counts_the_recordings_messages_of_their_total(tmp_path, monkeypatch):
    """The bar moved by the messages written (inputs and outputs: 4,687) against the recording's 1,087, then
    set its total to whatever it had reached: now it counts the input messages copied, of all of them."""
    from snake_statics_core.cli.parser import main
    from .conftest import ROOT
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    code = main(["replay", str(ROOT / "msg_examples" / "recordings" / "sweep_ground"), "--config",
                 str(config("experiment_12link")), "--out", str(tmp_path / "o")])
    assert code == 0
    shown = terminal.getvalue()
    assert "1.09k/1.09k" in shown and "4.69k" not in shown, shown

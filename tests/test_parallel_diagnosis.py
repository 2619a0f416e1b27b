"""``diagnose --jobs N``: the candidate fits of each step on a local Dask cluster, the JSON bit for bit one job's."""

from __future__ import annotations

from snake_statics_core.cli.parser import main

from .conftest import ROOT, config
from .dataset_support import command, finish

TABLE3 = str(ROOT / "msg_examples" / "measured" / "paper_table3.csv")
NO_GRAVITY = str(config("experiment_12link_no_gravity"))
#: enough candidates for a first step and a forward step (link mass is named first, then each other is tried)
EFFECTS = ("link_mass", "tip_payload", "base_tilt", "tension_bias", "cable_friction")


def test_diagnose_on_two_processes_writes_the_json_of_one_job_bit_for_bit(tmp_path):
    one = ["diagnose", TABLE3, "--config", NO_GRAVITY, "--effects", *EFFECTS, "--json"]
    code, out_one, err = finish(command(*one, str(tmp_path / "one.json")))
    assert code == 0, err
    code, out_two, err = finish(command(*one, str(tmp_path / "two.json"), "--jobs", "2"))
    assert code == 0, err
    assert err == ""
    assert (tmp_path / "two.json").read_bytes() == (tmp_path / "one.json").read_bytes()
    assert out_two == out_one
    assert '"cause": "link_mass"' in (tmp_path / "one.json").read_text()


def test_diagnose_parallel_options_are_checked(tmp_path, capsys):
    base = ["diagnose", TABLE3, "--config", NO_GRAVITY, "--effects", "link_mass", "--json", str(tmp_path / "d.json")]
    assert main([*base, "--jobs", "0"]) == 1
    assert "--jobs must be a whole number" in capsys.readouterr().err
    assert main([*base, "--scheduler", "localhost"]) == 1
    assert "--scheduler: expected a Dask scheduler's address" in capsys.readouterr().err
    assert main([*base, "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1"]) == 1
    assert "--jobs is for the local cluster" in capsys.readouterr().err
    assert not (tmp_path / "d.json").exists()

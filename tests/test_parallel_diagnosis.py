"""``diagnose --jobs N``: the candidate fits of each step on a local Dask cluster, the JSON bit for bit one job's."""

from __future__ import annotations

import numpy as np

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


def test_a_replacement_step_on_two_processes_writes_the_json_of_one_job_bit_for_bit(tmp_path):
    """The re-test of a chosen cause against the candidates in its place runs its fits through the same
    runner: with a load cell's gain picked for its bias and then replaced, two jobs write one job's JSON."""
    import json
    from .test_diagnosis import THETA_NOISE, TIP_NOISE
    from .test_diagnosis_bench import twin_data
    data = twin_data()
    rows = ["tension_1,tension_2,tension_3,tension_4,qx,qy,qz,qw,tip_x,tip_y,tip_z,"
            + ",".join(f"theta_{k + 1}" for k in range(data.thetas.shape[1]))]
    rows += [",".join(repr(float(v)) for v in np.concatenate([data.tensions[i], data.orientations[i], data.tips[i],
                                                             data.thetas[i]])) for i in range(len(data))]
    csv = tmp_path / "twin.csv"
    csv.write_text("\n".join(rows) + "\n")
    one = ["diagnose", str(csv), "--config", str(config("experiment_12link")), "--tip-sigma", repr(TIP_NOISE),
           "--theta-sigma", repr(THETA_NOISE), "--seed", "1", "--effects", "tip_payload", "tension_bias",
           "tension_gain", "measurement_frame", "--json"]
    code, out_one, err = finish(command(*one, str(tmp_path / "one.json")))
    assert code == 0, err
    code, out_two, err = finish(command(*one, str(tmp_path / "two.json"), "--jobs", "2"))
    assert code == 0 and err == "", err
    assert (tmp_path / "two.json").read_bytes() == (tmp_path / "one.json").read_bytes()
    assert out_two == out_one
    steps = json.loads((tmp_path / "one.json").read_text())["selection"]
    assert [(st["replaced"], st["by"]) for st in steps if "replaced" in st] == [("tension_gain", "tension_bias")]

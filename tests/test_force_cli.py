"""Command line of the tip loads: solve --tip-force, batch compliance, stiffness, estimate-force."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from snake_statics_core import chain_frames, gravity_in_base, make_load, solve, solve_batch
from snake_statics_core.cli.parser import main
from snake_statics_core.analysis.compliance import tip_compliance

from .conftest import config

ROBOT = str(config("experiment_12link"))


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_solve_with_a_tip_force_reports_the_compliance(capsys, experiment_robot):
    code, out, err = run(capsys, "solve", "--config", ROBOT, "--tensions", "0.98,0.98,0.98,1.96",
                         "--tip-force", "0,0.02,-0.01", "--json")
    assert code == 0, err
    doc = json.loads(out)
    load = make_load(experiment_robot, [0.98, 0.98, 0.98, 1.96], tip_force=[0, 0.02, -0.01])
    res = solve(experiment_robot, load)
    np.testing.assert_allclose(doc["theta"], res.theta, atol=1e-12)
    np.testing.assert_allclose(doc["tip_compliance"], tip_compliance(experiment_robot, load, res.theta), rtol=1e-10)
    assert doc["unstable"] is False
    principal = doc["tip_compliance_principal"]
    assert principal["compliance"] == sorted(principal["compliance"], reverse=True)
    assert all(s is None or s > 0 for s in principal["stiffness"])


def test_a_straight_robot_reports_its_rigid_axis_as_null_stiffness(capsys):
    code, out, _ = run(capsys, "solve", "--config", ROBOT, "--tensions", "1,1,1,1", "--no-gravity", "--json")
    assert code == 0
    principal = json.loads(out)["tip_compliance_principal"]
    assert principal["rigid"] == [False, False, True] and principal["stiffness"][2] is None


@pytest.mark.parametrize("extra, words", [
    (["--tip-force", "0,nan,0"], "--tip-force must be 3 finite numbers"),
    (["--tip-force", "0,inf,0"], "--tip-force must be 3 finite numbers"),
    (["--tip-force", "0,1"], "--tip-force must have 3 comma-separated values"),
    (["--tip-force", "a,b,c"], "--tip-force must be comma-separated numbers"),
    (["--tip-moment", "1,2"], "--tip-moment must have 3"),
    (["--tip-force", "0,-5,0"], "no equilibrium for tensions"),
])
def test_bad_tip_loads_give_one_error_line(capsys, extra, words):
    code, out, err = run(capsys, "solve", "--config", ROBOT, "--tensions", "0.98,0.98,0.98,1.96", *extra)
    assert code == 1 and out == ""
    assert err.startswith("error: ") and words in err and err.count("\n") == 1


def test_batch_csv_takes_tip_forces_and_writes_the_compliance(capsys, tmp_path, experiment_robot):
    src = tmp_path / "in.csv"
    src.write_text("tension_1,tension_2,tension_3,tension_4,tip_force_x,tip_force_y,tip_force_z\n"
                   "0.98,0.98,0.98,1.96,0,0,0\n0.98,0.98,0.98,1.96,0.01,0.02,0\n", encoding="utf-8")
    dst = tmp_path / "out.csv"
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(src), "--output", str(dst), "--compliance")
    assert code == 0, err
    rows = list(csv.DictReader(dst.open()))
    load = make_load(experiment_robot, [0.98, 0.98, 0.98, 1.96], tip_force=[0.01, 0.02, 0.0])
    res = solve(experiment_robot, load)
    assert float(rows[1]["est_tip_y"]) == pytest.approx(chain_frames(experiment_robot, res.theta).tip[1], abs=1e-12)
    C = np.array([float(rows[1][f"est_compliance_{a}{b}"]) for a in "xyz" for b in "xyz"]).reshape(3, 3)
    np.testing.assert_allclose(C, tip_compliance(experiment_robot, load, res.theta), rtol=1e-9)
    assert rows[0]["est_unstable"] == "false"
    assert float(rows[0]["est_tip_y"]) * 1000 == pytest.approx(-106.23, abs=0.006)   # Table 3, G-M Est.1, y [mm]
    # the output exists now: kept without --force, and never the input
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(src), "--output", str(dst))
    assert code == 1 and "exists: pass --force" in err
    code, _, err = run(capsys, "solve", "--config", ROBOT, "--input", str(src), "--output", str(src), "--force")
    assert code == 1 and "is the input" in err and src.read_text().startswith("tension_1")


def test_stiffness_prints_the_table_and_writes_the_figure(capsys, tmp_path):
    fig = tmp_path / "stiffness.png"
    args = ["stiffness", "--config", ROBOT, "--tensions", "2,2,2,4", "--pretension-range", "0,6", "--steps", "4",
            "--figure", str(fig)]
    code, out, err = run(capsys, *args)
    assert code == 0, err
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "compliance" in out and out.count("\n") >= 6 and "infeasible" not in out
    code, _, err = run(capsys, *args)
    assert code == 1 and "exists: pass --force" in err
    code, out, err = run(capsys, *args, "--force", "--json")
    assert code == 0, err
    doc = json.loads(out)
    soft = [level["tip_compliance_principal"]["compliance"][0] for level in doc["levels"]]
    assert len(soft) == 4 and soft == sorted(soft, reverse=True)
    code, _, err = run(capsys, "stiffness", "--config", ROBOT, "--tensions", "2,2,2,4", "--pretension-range", "3,1")
    assert code == 1 and "--pretension-range" in err


def measured_csv(path, params, n, seed, *, tip=True, angles=True, converged_only=False):
    """A measured-data CSV of n random samples under hidden tip forces up to 0.1 N (tips 0.3 mm, angles
    0.3 deg of noise); returns the forces of the rows written. Every sample must have an equilibrium,
    unless ``converged_only`` leaves out those that have none (the benchmark's many rows)."""
    rng = np.random.default_rng(seed)
    T = rng.uniform(0.5, 3.0, (n, 4))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    F = rng.uniform(-0.1, 0.1, (n, 3))
    res = solve_batch(params, T, gravity_in_base(q, params.gravity), tip_force=F)
    ok = res.converged if converged_only else np.ones(n, dtype=bool)
    assert ok.all() or converged_only
    tips = chain_frames(params, res.theta).tip + 3e-4 * rng.normal(size=(n, 3))
    thetas = res.theta + math.radians(0.3) * rng.normal(size=res.theta.shape)
    head = [f"tension_{j + 1}" for j in range(4)] + ["qx", "qy", "qz", "qw"]
    head += ["tip_x", "tip_y", "tip_z"] if tip else []
    head += [f"theta_{k + 1}" for k in range(params.n_joints)] if angles else []
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        for i in np.flatnonzero(ok & res.converged):
            w.writerow([*T[i], *q[i], *(tips[i] if tip else []), *(thetas[i] if angles else [])])
    return F[ok & res.converged]


def test_estimate_force_writes_the_force_and_its_covariance(capsys, tmp_path, experiment_robot):
    src, dst = tmp_path / "measured.csv", tmp_path / "forces.csv"
    F = measured_csv(src, experiment_robot, 8, 3)
    before = src.read_bytes()
    code, out, err = run(capsys, "estimate-force", str(src), "--config", ROBOT, "--output", str(dst),
                         "--tip-sigma", "0.0003", "--theta-sigma", str(math.radians(0.3)))
    assert code == 0, err
    assert src.read_bytes() == before and "8 of 8 rows" in out
    rows = list(csv.DictReader(dst.open()))
    for i, row in enumerate(rows):
        est = np.array([float(row[f"est_force_{a}"]) for a in "xyz"])
        cov = np.array([[float(row["cov_force_" + "".join(sorted(a + b, key="xyz".index))]) for b in "xyz"]
                        for a in "xyz"])
        err_i = est - F[i]
        assert err_i @ np.linalg.solve(cov, err_i) < 25.0          # chi^2_3 beyond 25: p < 2e-5
        assert row["est_force_converged"] == "true" and int(row["est_force_dof"]) == 3 + 11 - 3


@pytest.mark.parametrize("extra, words", [
    ([], "--tip-sigma: the data measure the tip"),
    (["--tip-sigma", "0.0003"], "--theta-sigma: the data measure joint angles"),
    (["--tip-sigma", "inf", "--theta-sigma", "0.01"], "--tip-sigma must be from 1e-09 to 1 m"),
    (["--tip-sigma", "-1", "--theta-sigma", "0.01"], "--tip-sigma must be from 1e-09 to 1 m"),
])
def test_estimate_force_needs_the_noise(capsys, tmp_path, experiment_robot, extra, words):
    src = tmp_path / "measured.csv"
    measured_csv(src, experiment_robot, 2, 1)
    code, out, err = run(capsys, "estimate-force", str(src), "--config", ROBOT, "--output", str(tmp_path / "o.csv"),
                         *extra)
    assert code == 1 and err.startswith("error: ") and words in err and err.count("\n") == 1
    assert not (tmp_path / "o.csv").exists()


def test_estimate_force_refuses_rows_with_too_few_values_and_its_input_as_output(capsys, tmp_path):
    src = tmp_path / "few.csv"
    src.write_text("tension_1,tension_2,tension_3,tension_4,theta_1,theta_2\n1,1,1,2,0.01,0.2\n", encoding="utf-8")
    code, _, err = run(capsys, "estimate-force", str(src), "--config", ROBOT, "--output", str(tmp_path / "o.csv"),
                       "--theta-sigma", "0.01")
    assert code == 1 and f"{src}:2:" in err and "at least 3" in err
    code, _, err = run(capsys, "estimate-force", str(src), "--config", ROBOT, "--output", str(src),
                       "--theta-sigma", "0.01", "--force")
    assert code == 1 and "is the input" in err


def test_angles_by_the_joint_limits_lose_their_own_row_only(capsys, tmp_path, experiment_robot):
    """Measured angles of 1.5 rad (inside +-pi/2): a trial equilibrium of the fit lands on the limit. It
    aborted the whole batch (every row lost, nothing written); now that row has no estimate and the others
    are kept, in estimate-force and in the replay alike (issue 32, item 5)."""
    src, dst = tmp_path / "measured.csv", tmp_path / "forces.csv"
    measured_csv(src, experiment_robot, 4, 5)
    rows = src.read_text().splitlines()
    header = rows[0].split(",")
    cells = rows[2].split(",")
    for k, v in enumerate([0.0, 1.5, 0.0, 1.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]):   # (as ../shared's repro)
        cells[header.index(f"theta_{k + 1}")] = repr(v)
    for j, v in enumerate([1.0, 1.0, 1.0, 2.0]):
        cells[header.index(f"tension_{j + 1}")] = repr(v)
    rows[2] = ",".join(cells)
    src.write_text("\n".join(rows) + "\n")
    code, out, err = run(capsys, "estimate-force", str(src), "--config", ROBOT, "--output", str(dst),
                         "--tip-sigma", "0.0003", "--theta-sigma", str(math.radians(0.3)))
    got = list(csv.DictReader(dst.open()))
    assert len(got) == 4 and [got[i]["est_force_converged"] for i in (0, 2, 3)] == ["true"] * 3, (out, err)
    if got[1]["est_force_converged"] == "false":        # that row's own fit may fail: then it alone is empty
        assert got[1]["est_force_x"] == "" and "line(s) 3" in err and err.count("\n") == 1


def test_the_replay_of_angles_by_the_limits_rejects_that_measurement_alone(tmp_path, experiment_robot):
    """The replay's form of the same: the measurement is wrench_no_fit, its tensions are still estimated."""
    from snake_statics_core.app.replay import replay
    from snake_statics_core.app.estimator import EstimatorSettings
    from snake_statics_core.io import messages as M
    from snake_statics_core.io.bag import jazzy_typestore, write_messages
    types = M.rosbags_types(jazzy_typestore())
    t0 = 1_700_000_000 * 10**9
    items = [("base_orientation", t0 - 10**6, M.orientation(types, t0 - 10**6, np.array([0.0, 0.0, 0.0, 1.0])))]
    for i in range(3):
        t = t0 + i * 10**8
        items.append(("cable_tensions", t, M.tensions(types, t, np.array([0.98, 0.98, 0.98, 1.96 + 0.1 * i]))))
        theta = np.array([0.0, 1.5, 0.0, 1.5, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]) if i == 1 else np.full(11, 0.2)
        items.append(("measured_joint_states", t, M.measured_joints(types, t, theta)))
    write_messages(tmp_path / "rec", items)
    result = replay(tmp_path / "rec", experiment_robot, tmp_path / "out",
                    settings=EstimatorSettings(measured_theta_sigma=0.01))
    assert result.converged.sum() == 3 and result.rejected.get("wrench_no_fit") == 1, result.rejected
    assert result.counts.get("wrenches") == 2, result.counts

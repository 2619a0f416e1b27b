"""The compiled engine's entry points refuse every call they could not serve safely, with a ValueError naming
the argument, and never crash the interpreter.

The calls the commands make are recorded (solve, solve --input with its compliance, stiffness,
estimate-force, replay with its covariance, the paper's solver), and each is repeated with one argument
made wrong at a time: a float32 array, a non-contiguous view, a buffer one row short, one entry too long
in its last dimension, an empty array, a list, a read-only output, an output sharing memory with an input,
another object for the robot, and scalars out of their range. All of that runs in a subprocess, so that a
crash fails this test instead of ending the test run.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from snake_statics_core import native
from snake_statics_core.model import paper_data
from snake_statics_core.solvers import SolverOptions

ROOT = Path(__file__).resolve().parent.parent

SCRIPT = textwrap.dedent(r'''
    import json, sys, tempfile
    from pathlib import Path
    import numpy as np
    from snake_statics_core import native

    ENTRY = ("Robot", "Settings", "evaluate", "solve", "stability", "sensitivity", "tip_sensitivity", "tip_jacobian",
             "tension_jacobian", "quaternions", "rotations", "no_gravity_angles", "potential", "backward_sweep")
    OUTPUTS = {"backward_sweep": {7}, "evaluate": {8}, "solve": {7, 8, 9}, "stability": {1}, "sensitivity": {9, 10},
               "tip_sensitivity": {3, 4, 5, 6}, "tip_jacobian": {2}, "tension_jacobian": {3}, "quaternions": {1},
               "rotations": {1}, "no_gravity_angles": {2}, "potential": {5}}
    calls = {name: [] for name in ENTRY}
    RobotType, SettingsType = native.Robot, native.Settings

    def snapshot(value):
        return np.array(value, copy=True) if isinstance(value, np.ndarray) else value

    for name in ENTRY:
        real = getattr(native, name)
        def recorder(*args, _real=real, _name=name, **kwargs):
            if len(calls[_name]) < 4:
                calls[_name].append(([snapshot(a) for a in args], {k: snapshot(v) for k, v in kwargs.items()}))
            return _real(*args, **kwargs)
        setattr(native, name, recorder)

    from snake_statics_core.cli.parser import main
    root = Path(sys.argv[1])
    config = root / "msg_examples" / "config" / "experiment_12link.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        rows = tmp / "rows.csv"
        rows.write_text("tension_1,tension_2,tension_3,tension_4,qx,qy,qz,qw,tip_x,tip_y,tip_z\n"
                        "1.0,2.0,0.5,3.0,0.1,0.2,0.0,0.97,0.01,-0.02,0.15\n"
                        "2.0,1.0,1.5,1.0,0.0,0.0,0.0,1.0,-0.03,0.01,0.14\n")
        for argv in (["solve", "--config", str(config), "--tensions", "1,2,0.5,3", "--json"],
                     ["solve", "--config", str(config), "--tensions", "1,2,0.5,3", "--solver", "gauss_seidel"],
                     ["solve", "--config", str(config), "--input", str(rows), "--output", str(tmp / "o.csv"),
                      "--compliance"],
                     ["stiffness", "--config", str(config), "--tensions", "2,2,2,4", "--pretension-range", "0,3",
                      "--figure", str(tmp / "s.png")],
                     ["estimate-force", str(rows), "--config", str(config), "--output", str(tmp / "f.csv"),
                      "--tip-sigma", "0.001"],
                     ["replay", str(root / "msg_examples" / "recordings" / "sweep_ground"), "--config", str(config),
                      "--out", str(tmp / "rec")],
                     ["inverse", "--config", str(config), "--tip", "-0.05,0.01,0.14", "--json"]):
            main(argv)
    from snake_statics_core import make_load, potential_energy
    from snake_statics_core.io.config import load_robot_params
    params = load_robot_params(config)
    potential_energy(params, make_load(params, [1.0, 2.0, 0.5, 3.0]), np.zeros((2, params.n_joints)))
    from snake_statics_core.model.geometry import quaternion_to_matrix
    quaternion_to_matrix(np.array([[0.0, 0.0, 0.0, 1.0], [0.6, 0.0, 0.0, 0.8]]))

    def variants(value, output, must_be_positive=True):
        """(what, value made wrong) for one argument."""
        if isinstance(value, np.ndarray) and value.dtype == np.float64:
            with np.errstate(over="ignore", invalid="ignore"):
                narrow = value.astype(np.float32)
            out = [("float32", narrow), ("a list", value.tolist()), ("empty", np.empty((0,))),
                   ("one entry too long", np.zeros(value.shape[:-1] + (value.shape[-1] + 1,)) if value.ndim
                    else np.zeros(2))]
            if value.ndim and value.shape[0] > 0:
                out.append(("one row short", np.array(value[:-1])))
            axis = next((d for d in range(value.ndim - 1, -1, -1) if value.shape[d] > 1), None)
            if axis is not None:                     # every other element of a doubled array: the same shape
                wide = np.repeat(value, 2, axis=axis)
                out.append(("a non-contiguous view", wide[(slice(None),) * axis + (slice(None, None, 2),)]))
            if output:
                ro = value.copy()
                ro.setflags(write=False)
                out.append(("read-only", ro))
            return out
        if isinstance(value, np.ndarray) and value.dtype == native.OUTCOME:   # the outcomes, as records
            same_size = np.zeros(value.shape, dtype=[("a", "<f8", native.OUTCOME.itemsize // 8)])
            out = [("another record of the same size", same_size), ("a record short", np.array(value[:-1])),
                   ("bytes a record short", np.zeros(value.nbytes - native.OUTCOME.itemsize, np.uint8)),
                   ("two-dimensional", value.reshape(1, -1).copy())]
            if len(value) > 1:                       # (a view of one record is contiguous, whatever its stride)
                out.append(("a non-contiguous view", np.repeat(value, 2)[::2]))
            if output:
                ro = value.copy()
                ro.setflags(write=False)
                out.append(("read-only", ro))
            return out
        if isinstance(value, np.ndarray) and value.dtype == np.uint8:      # records seen as bytes (the outcomes)
            out = [("a byte short", np.zeros(value.size - 1, np.uint8)), ("float64", np.zeros(value.size // 8)),
                   ("two-dimensional", value.reshape(1, -1).copy())]
            if output:
                ro = value.copy()
                ro.setflags(write=False)
                out.append(("read-only", ro))
            return out
        if isinstance(value, RobotType):
            return [("not a robot", object()), ("None", None)]
        if isinstance(value, SettingsType):
            return [("not settings", object())]
        if isinstance(value, float):
            return [("NaN", float("nan"))] + ([("negative", -1.0)] if must_be_positive else [])
        return []

    tried, failed = 0, []
    for name, recorded in calls.items():
        for args, kwargs in recorded:
            places = [(i, None) for i in range(len(args))] + [(None, k) for k in kwargs]
            for i, key in places:
                value = args[i] if key is None else kwargs[key]
                output = (i in OUTPUTS.get(name, ())) or (key in OUTPUTS.get(name, ()))
                if name == "evaluate" and i == 1:
                    cases = [("level 4", 4), ("level -1", -1)]
                elif name == "Robot" and key == "crossed":
                    cases = [("crossed 0", [0] * len(value)), ("crossed too many", list(value) + [1])]
                elif name == "Settings" and key in ("max_iterations", "max_backtracks"):
                    cases = [("zero", 0)]
                elif name == "Settings" and key == "limit":
                    cases = [("beyond pi/2", 2.0), ("zero", 0.0)]
                elif name == "Settings" and key == "stable_search" or name == "solve" and i == 10:
                    cases = []
                elif name == "solve" and i == 1:
                    cases = [("not settings", object())]
                elif (name == "evaluate" and i == 7) or (name == "solve" and i == 6) or \
                        (name in ("sensitivity", "tip_sensitivity") and i == 2):          # mu
                    cases = [("NaN", float("nan")), ("negative", -1.0)]
                elif isinstance(value, float) and name != "Robot" and key not in ("xtol", "final_step"):
                    cases = []
                else:
                    cases = variants(value, output, key != "tip_arm")     # (a tip point inside the link: < 0)
                for what, wrong in cases:
                    a = list(args)
                    k = dict(kwargs)
                    if key is None:
                        a[i] = wrong
                    else:
                        k[key] = wrong
                    tried += 1
                    try:
                        getattr(native, name)(*a, **k)
                    except ValueError:
                        continue
                    except Exception as err:
                        failed.append(f"{name} arg {key or i} {what}: {type(err).__name__}: {err}")
                        continue
                    failed.append(f"{name} arg {key or i} {what}: accepted")
    # an output sharing memory with an input
    R = np.tile(np.eye(3), (4, 1, 1))
    try:
        getattr(native, "quaternions")(R, R.reshape(-1)[:16].reshape(4, 4))
        failed.append("quaternions: an output overlapping its input accepted")
    except ValueError:
        pass
    print(json.dumps({"tried": tried, "failed": failed,
                      "recorded": {name: len(v) for name, v in calls.items()}}))
''')


def test_every_entry_point_refuses_every_wrong_argument_without_a_crash():
    res = subprocess.run([sys.executable, "-c", SCRIPT, str(ROOT)], capture_output=True, text=True, check=False,
                         timeout=900)
    assert res.returncode == 0, f"the process ended with {res.returncode}: {res.stderr[-3000:]}"
    report = json.loads(res.stdout.strip().splitlines()[-1])
    assert all(report["recorded"].values()), report["recorded"]
    assert report["tried"] > 300, report["tried"]
    assert not report["failed"], "\n".join(report["failed"][:40])


def test_the_error_names_the_argument_and_what_was_wrong():
    p = paper_data.experiment_robot()
    nj, nc = p.n_joints, p.n_cables
    theta = np.zeros((2, nj))
    blocks = native.new_blocks(2, nj)
    with pytest.raises(ValueError, match=r"tensions must have shape \(2, 4\), got \(2, 5\)"):
        native.evaluate(p.engine, native.LEVEL_RESIDUAL, theta, np.ones((2, nc + 1)), np.zeros((2, 3)), None, None,
                        0.0, blocks)
    with pytest.raises(ValueError, match="theta must be float64"):
        native.evaluate(p.engine, native.LEVEL_CHAIN, theta.astype(np.float32), None, None, None, None, 0.0, blocks)
    with pytest.raises(ValueError, match="blocks must be C-contiguous"):
        native.evaluate(p.engine, native.LEVEL_CHAIN, theta, None, None, None, None, 0.0,
                        native.new_blocks(4, nj)[::2])
    with pytest.raises(ValueError, match="blocks must be a writable array"):
        ro = native.new_blocks(2, nj)
        ro.setflags(write=False)
        native.evaluate(p.engine, native.LEVEL_CHAIN, theta, None, None, None, None, 0.0, ro)
    with pytest.raises(ValueError, match="q must not share memory with R"):
        R = np.tile(np.eye(3), (4, 1, 1))
        native.quaternions(R, R.reshape(-1)[:16].reshape(4, 4))
    with pytest.raises(ValueError, match="robot must be an engine Robot"):
        native.tip_jacobian(None, blocks, np.empty((2, 6, nj)))
    A, S, C, lam = np.empty((2, 3, nc)), np.empty((2, nj, nc)), np.empty((2, 3, 3)), np.empty(2)
    with pytest.raises(ValueError, match=r"A must have shape \(2, 3, 4\), got \(2, 4, 3\)"):
        native.tip_sensitivity(p.engine, blocks, 0.0, np.empty((2, 4, 3)), S, C, lam)
    with pytest.raises(ValueError, match=r"lam must have shape \(2,\), got \(1,\)"):
        native.tip_sensitivity(p.engine, blocks, 0.0, A, S, C, np.empty(1))
    with pytest.raises(ValueError, match="C must not share memory with blocks"):
        native.tip_sensitivity(p.engine, blocks, 0.0, A, S, blocks.reshape(-1)[:18].reshape(2, 3, 3), lam)
    with pytest.raises(ValueError, match="mu must be finite"):
        native.tip_sensitivity(p.engine, blocks, float("nan"), A, S, C, lam)


def test_tip_sensitivity_is_the_implicit_function_theorem_s():
    """The inverse's compiled sensitivities at equilibria: S = -H^-1 D, A = J_p S, C = J_p H^-1 J_p^T and the
    largest eigenvalue of C's symmetric part, as numpy forms them from the same terms (with cable friction too)."""
    from snake_statics_core.model.equations import JointEquations, tip_jacobian
    from snake_statics_core.solvers import solve_batch
    for mu in (0.0, 0.1):
        p = paper_data.experiment_robot()
        p = p if mu == 0.0 else p.replace(mu=mu)
        nj, nc = p.n_joints, p.n_cables
        T = np.random.default_rng(1).uniform(0.5, 3.0, (5, nc))
        g = np.tile([0.0, 0.0, -9.81], (5, 1))
        theta = solve_batch(p, T, g).theta
        eq = JointEquations(p, T, g, p.mu)
        terms = eq.residual(theta)
        eq.jacobian(terms, theta)
        H, D = terms.jacobian(), eq.tension_jacobian(terms)
        J = tip_jacobian(p, theta, terms.frames())[..., :3, :]
        A, S, C, lam = np.empty((5, 3, nc)), np.empty((5, nj, nc)), np.empty((5, 3, 3)), np.empty(5)
        assert native.tip_sensitivity(p.engine, terms.blocks, p.mu, A, S, C, lam)
        S_np = -np.linalg.solve(H, D)
        C_np = J @ np.linalg.solve(H, np.swapaxes(J, -1, -2))
        np.testing.assert_allclose(S, S_np, rtol=1e-10, atol=1e-12 * np.abs(S_np).max())
        np.testing.assert_allclose(A, J @ S_np, rtol=1e-10, atol=1e-12 * np.abs(A).max())
        np.testing.assert_allclose(C, C_np, rtol=1e-10, atol=1e-12 * np.abs(C_np).max())
        np.testing.assert_allclose(lam, np.linalg.eigvalsh(0.5 * (C_np + np.swapaxes(C_np, -1, -2)))[:, -1], rtol=1e-12)


def test_an_empty_batch_is_served_and_the_layout_is_the_header_s():
    """Zero rows are a batch like any other; the block's fields and size are those the compiled module reports."""
    p = paper_data.experiment_robot()
    nj = p.n_joints
    native.evaluate(p.engine, native.LEVEL_CHAIN, np.empty((0, nj)), None, None, None, None, 0.0,
                    native.new_blocks(0, nj))
    assert native.block_dtype(nj).itemsize // 8 == p.engine.block_size
    names = [name for name, _, _ in native._engine.block_fields(nj)]
    assert list(native.block_dtype(nj).names) == names and names[:3] == ["H", "hT", "dT"]


def test_solves_from_several_threads_at_once_give_the_answers_of_solves_in_turn():
    """Calls that overlap (the engine lets the GIL go while it solves, as Dask's threads would) each have their
    own working memory: four threads solving different batches on one robot, many times, give the answers of the
    same batches solved in turn."""
    from concurrent.futures import ThreadPoolExecutor

    from snake_statics_core.solvers import solve_batch

    p = paper_data.experiment_robot()
    rng = np.random.default_rng(3)
    batches = [(rng.uniform(0.5, 5.0, (200, p.n_cables)), np.tile([0.0, 0.0, -9.81], (200, 1))) for _ in range(4)]
    alone = [solve_batch(p, T, g).theta for T, g in batches]
    with ThreadPoolExecutor(4) as pool:
        for _ in range(5):
            together = list(pool.map(lambda b: solve_batch(p, *b).theta, batches))
            for a, b in zip(alone, together):
                np.testing.assert_array_equal(a, b)


def test_a_field_a_solve_does_not_compute_is_zero_not_what_an_earlier_solve_left():
    """The block of a sample without friction, tip force or convergence holds zero in the friction factors, the
    tip force's terms and the backbone, even right after solves of the same robot that computed them."""
    from snake_statics_core.model.equations import field_view
    from snake_statics_core.solvers.newton import solve_newton_batch

    p = paper_data.experiment_robot()
    nj = p.n_joints
    T, g = np.array([[1.5, 0.98, 1.2, 2.5]]), np.array([[0.0, 0.0, -9.81]])
    loaded = solve_newton_batch(p, T, g, friction=0.05, tip_force=np.array([[0.01, 0.0, -0.02]]))
    assert np.any(field_view(loaded.blocks, nj, (1,), "factors")) and np.any(field_view(loaded.blocks, nj, (1,), "fw"))
    plain = solve_newton_batch(p, T, g)
    for name in ("factors", "tip_arm", "fw"):
        assert not np.any(field_view(plain.blocks, nj, (1,), name)), name
    stuck = solve_newton_batch(p, T, g, SolverOptions(max_iterations=1, stable_search=False))
    assert not stuck.converged[0]
    for name in ("backbone", "path"):
        assert not np.any(field_view(stuck.blocks, nj, (1,), name)), name

"""One answer per input: the estimator solves every sample from the cold start, whatever came before."""

from __future__ import annotations

import pickle
from types import SimpleNamespace as NS

import numpy as np

from snake_statics_core import make_load, solve
from snake_statics_core.app.estimator import Estimator, EstimatorSettings


def _msg(i, tensions):
    st = 10**9 + i * 10**6
    return NS(header=NS(stamp=NS(sec=st // 10**9, nanosec=st % 10**9)), name=[f"cable_{j + 1}" for j in range(4)],
              effort=list(tensions), position=[], velocity=[])


def test_a_slow_ramp_equals_cold_solves(experiment_robot):
    est = Estimator(experiment_robot, EstimatorSettings())
    for i in range(60):
        s = i / 2000
        T = [0.98 + 2.0 * s, 0.98, 0.98 + s, 1.96 + 2.0 * (1 - s)]
        out = est.tension_message(_msg(i, T), 0.0)
        cold = solve(experiment_robot, make_load(experiment_robot, T))
        np.testing.assert_array_equal(out.estimate.theta, cold.theta)


def test_inputs_with_two_stable_equilibria_get_one_answer_on_every_path(experiment_robot, tmp_path, capsys):
    """Random tensions in a row: a warm start from the previous row found another stable equilibrium than
    the cold solve for some of them (up to 2.6 rad apart); the node's estimator, a chunk of the replay, the
    single solve and solve --input now agree on every row."""
    from snake_statics_core.cli.parser import main
    from snake_statics_core.solvers import solve_batch
    from snake_statics_core.model.loads import batch_inputs
    rng = np.random.default_rng(7)
    T = rng.uniform(0.3, 3.0, (3000, 4))
    est = Estimator(experiment_robot, EstimatorSettings())
    outs = [est.tension_message(_msg(i, T[i]), 0.0) for i in range(len(T))]
    one = np.array([o.estimate.theta if o.ok else np.full(11, np.nan) for o in outs])
    chunk = Estimator(experiment_robot, EstimatorSettings())
    batch = chunk.estimate([chunk.prepare(_msg(i, T[i]), 0.0) for i in range(len(T))], 0.0, covariance=False)
    Tc, g = batch_inputs(experiment_robot, T, np.tile([0.0, 0.0, 0.0, 1.0], (len(T), 1)))
    cold = solve_batch(experiment_robot, Tc, g)
    assert cold.converged.sum() > 2900
    expected = np.where(cold.converged[:, None], cold.theta, np.nan)
    np.testing.assert_allclose(one, expected, atol=1e-9)
    np.testing.assert_allclose(batch.theta, expected, atol=1e-9)
    csv = tmp_path / "rows.csv"
    csv.write_text("tension_1,tension_2,tension_3,tension_4\n" + "".join(",".join(repr(float(v)) for v in row)
                                                                      + "\n" for row in T))
    from .conftest import config
    assert main(["solve", "--config", str(config("experiment_12link")), "--input", str(csv), "--output",
                 str(tmp_path / "o.csv")]) in (0, 1)
    import csv as csvlib
    rows = list(csvlib.DictReader(open(tmp_path / "o.csv")))
    cli = np.array([[float(r[f"est_theta_{k + 1}"] or "nan") for k in range(11)] for r in rows])
    np.testing.assert_allclose(cli, expected, atol=1e-9)


def test_warm_up_leaves_the_estimator_as_it_was(experiment_robot):
    """warm_up runs the pipeline on a twin: no counts, no history left behind."""
    warmed, fresh = Estimator(experiment_robot), Estimator(experiment_robot)
    outcome = warmed.warm_up()
    assert outcome.estimate is not None                  # equal 1 N tensions have an equilibrium here
    assert warmed.counts.totals == {} and warmed.rejections.totals == {} and warmed.last is None
    T = [0.98, 0.98, 0.98, 1.96]
    a, b = warmed.tension_message(_msg(0, T), 0.0), fresh.tension_message(_msg(0, T), 0.0)
    assert a.result.iterations == b.result.iterations
    np.testing.assert_array_equal(a.estimate.theta, b.estimate.theta)
    np.testing.assert_array_equal(a.estimate.tip_covariance, b.estimate.tip_covariance)


def test_an_imu_mounted_rotated_gives_the_base_orientation_through_imu_rotation(experiment_robot):
    """q_wb = q_wi q_bi^-1: an IMU turned 90 deg about z and 30 deg about x on the base reads q_wb q_bi."""
    from types import SimpleNamespace as NS
    from scipy.spatial.transform import Rotation
    from snake_statics_core import make_load, solve, tip_pose
    q_bi = Rotation.from_euler("zx", [90, 30], degrees=True).as_quat()
    q_wb = Rotation.from_rotvec([2.6, 0.4, -0.3]).as_quat()
    q_wi = (Rotation.from_quat(q_wb) * Rotation.from_quat(q_bi)).as_quat()
    est = Estimator(experiment_robot, EstimatorSettings(imu_rotation=tuple(q_bi)))
    o = NS(x=q_wi[0], y=q_wi[1], z=q_wi[2], w=q_wi[3])
    assert est.orientation_message(NS(header=NS(stamp=NS(sec=1, nanosec=0)), orientation=o,
                                      orientation_covariance=[0.0] * 9), now=0.0) is None
    out = est.tension_message(_msg(1, [1.2, 0.9, 1.5, 2.0]), now=0.0)
    expected = tip_pose(experiment_robot, solve(experiment_robot, make_load(experiment_robot, [1.2, 0.9, 1.5, 2.0],
                                                                            q_wb)).theta)[0]
    np.testing.assert_allclose(out.estimate.tip_position, expected, atol=1e-12)
    unmounted = tip_pose(experiment_robot, solve(experiment_robot, make_load(experiment_robot, [1.2, 0.9, 1.5, 2.0],
                                                                             q_wi)).theta)[0]
    assert np.abs(unmounted - expected).max() > 1e-3                # the mounting matters here


def test_the_single_solve_is_the_batch_and_its_terms_are_the_equations(experiment_robot):
    """One sample's solve is the batched solve's row, bit for bit (one compiled iteration), and the terms, H
    and backbone it returns are the equations' own at its answer and the chain's, over random tensions,
    orientations, a tip force and cable friction."""
    from dataclasses import replace
    from snake_statics_core.model.equations import JointEquations
    from snake_statics_core.model.kinematics import chain_frames
    from snake_statics_core.solvers import solve_batch
    rng = np.random.default_rng(21)
    robots = [experiment_robot, replace(experiment_robot, mu=0.05), replace(experiment_robot, tip_force=(0.0, 0.1, -0.2))]
    for robot in robots:
        loads = []
        for _ in range(60):
            q = rng.normal(size=4)
            loads.append(make_load(robot, rng.uniform(0.3, 5.0, robot.n_cables), q / np.linalg.norm(q)))
        batch = solve_batch(robot, np.array([ld.tensions for ld in loads]), np.array([ld.gravity for ld in loads]))
        for i, load in enumerate(loads):
            res = solve(robot, load)
            assert res.converged and batch.converged[i]
            np.testing.assert_array_equal(res.theta, batch.theta[i])
            eq = JointEquations.from_load(robot, load)
            ref = eq.residual(res.theta)
            for name in ("tau", "s", "c", "w", "Q", "gw", "e", "slope", "factors", "tip_arm", "fw", "rotations",
                         "positions", "contacts", "tip"):
                got, want = getattr(res.terms, name), getattr(ref, name)
                assert (got is None) == (want is None), name
                if got is not None:
                    np.testing.assert_array_equal(got, want, err_msg=name)
            np.testing.assert_array_equal(res.jacobian, eq.jacobian(ref, res.theta))
            frames = chain_frames(robot, res.theta)
            np.testing.assert_array_equal(res.shape[0][1:-1], frames.positions)
            np.testing.assert_array_equal(res.shape[0][-1], frames.tip)


def test_a_single_solve_forms_its_message_and_terms_when_read_and_stays_immutable(experiment_robot):
    """The compiled solve hands SolveResult its message as a function (formed on first read): read, it is what
    a result built with it as a value holds, read twice the same object, and the result cannot be changed."""
    import pickle

    import pytest
    from snake_statics_core.solvers import SolveResult
    load = make_load(experiment_robot, [1.0, 2.5, 0.7, 3.1], [0.2, -0.1, 0.05, 0.97])
    res = solve(experiment_robot, load)
    assert res.converged and res.message.startswith(("next Newton step", "last Newton step"))
    assert res.message is res.message and res.terms is res.terms
    eager = SolveResult(res.theta, True, res.iterations, res.residual, res.message, res.solver, res.unstable,
                        res.jacobian, res.terms, res.shape)
    assert eager.message == res.message and eager.terms is res.terms
    np.testing.assert_array_equal(res.frames.tip, res.terms.tip)
    with pytest.raises(AttributeError, match="immutable"):
        res.theta = np.zeros(experiment_robot.n_joints)
    copy = pickle.loads(pickle.dumps(res))         # (its terms stay behind: views of the engine's blocks)
    assert copy.message == res.message and np.array_equal(copy.jacobian, res.jacobian) and copy.terms is None
    assert "converged=True" in repr(res)


def test_records_made_without_their_constructor_equal_the_constructors(experiment_robot):
    """The per-message records built by make_record (the load, the prepared sample, the batch of one, its
    estimates) hold exactly the fields their dataclass constructor sets, with the same values."""
    from dataclasses import fields
    from snake_statics_core.app.estimates import Estimates
    from snake_statics_core.app.estimator import Prepared
    from snake_statics_core.model.loads import Load, load_of
    from snake_statics_core.solvers import BatchSolveResult

    def same(record, cls, lazy=False):
        """``lazy``: a record of a subclass whose fields not yet in its ``__dict__`` are formed when read (Newton's
        batch: the outcome fields and tips), each then kept."""
        assert type(record) is cls or lazy and isinstance(record, cls)
        names = {f.name for f in fields(cls)}
        own = {key for key in vars(record) if not key.startswith("_")}     # (a lazy record's own keys beside)
        assert own == names or lazy and own < names
        rebuilt = cls(**{name: getattr(record, name) for name in names})
        assert set(vars(record)) >= names                    # (every field read: each kept in the record)
        for name in names:
            a, b = getattr(record, name), getattr(rebuilt, name)
            assert a is b or (isinstance(a, np.ndarray) and np.array_equal(a, b)), name
        with pytest.raises(AttributeError):
            setattr(record, next(iter(names)), None)
        if not lazy:
            return
        twin = pickle.loads(pickle.dumps(record))           # (results travel to and from a cluster's workers)
        for name in names:
            a, b = getattr(record, name), getattr(twin, name)
            if isinstance(a, np.ndarray):
                assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), name
            else:                                           # (a flag, a name, None or the messages)
                assert (list(a) == list(b) if name == "messages" else a == b), name

    import pytest
    est = Estimator(experiment_robot, EstimatorSettings())
    prepared = est.prepare(NS(header=NS(stamp=NS(sec=5, nanosec=0), frame_id=""), name=["cable_1", "cable_2",
                                                                                         "cable_3", "cable_4"],
                              effort=[1.0, 2.0, 0.5, 3.0]), 0.0)
    same(prepared, Prepared)
    same(prepared.load, Load)
    same(load_of(experiment_robot, np.array([1.0, 2.0, 0.5, 3.0]), np.array([0.0, 0.0, 0.0, 1.0])), Load)
    out = est.estimate([prepared], 0.0, covariance=False)
    same(out, Estimates)
    same(out.solve, BatchSolveResult, lazy=True)
    assert out.solve.messages[0] == est.last.result.message

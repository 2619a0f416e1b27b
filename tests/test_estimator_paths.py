"""The node's one row and the replay's chunk go through the same code and give the same bits.

``Estimator.estimate_message`` (the live node's step) prepares one message and
estimates it as a batch of one; the replay prepares a chunk of messages and
estimates them together (``Estimator.estimate``). Two estimators fed the same
random sequences (duplicates, time going back, stale and missing orientations,
zero tensions, solves cut short; loads without a potential; joint friction),
one message by message and one in chunks of random sizes, must agree on every
output, every counter, the history and the last outcome, bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace as NS

import numpy as np
import pytest

from snake_statics_core.app.estimator import Estimator, EstimatorSettings, TensionOutcome
from snake_statics_core.model import paper_data


def _tensions(sec: int, nanosec: int, effort: list[float]) -> NS:
    return NS(header=NS(stamp=NS(sec=sec, nanosec=nanosec), frame_id=""), name=["cable_1", "cable_2", "cable_3",
                                                                                  "cable_4"],
              effort=effort, position=[], velocity=[])


def _orientation(sec: int, nanosec: int, q: np.ndarray) -> NS:
    return NS(header=NS(stamp=NS(sec=sec, nanosec=nanosec)), orientation=NS(x=q[0], y=q[1], z=q[2], w=q[3]),
              orientation_covariance=[1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 4e-4])


def _events(rng: np.random.Generator, n: int) -> list[tuple[str, object, bool, bool]]:
    """(kind, message, covariance, compliance) of a random session: mostly usual tension messages."""
    events: list[tuple[str, object, bool, bool]] = []
    t = 5_000_000_000
    for _ in range(n):
        u = rng.random()
        if u < 0.12:                                   # an orientation, sometimes stamped ahead of the tensions
            q = rng.normal(size=4)
            q[3] = abs(q[3]) + 2.0
            q /= np.linalg.norm(q)
            ahead = int(rng.integers(-3_000_000, 2_000_000))
            s = t + ahead
            events.append(("orientation", _orientation(s // 1_000_000_000, s % 1_000_000_000, q), False, False))
            continue
        if u < 0.17:
            t -= int(rng.integers(1, 400_000_000))     # time goes back
        elif u > 0.22:                                 # (else: a duplicate stamp)
            t += int(rng.integers(1_000_000, 30_000_000))
        effort = (rng.uniform(0.0, 4.0, 4) * (rng.random(4) < 0.9)).tolist()
        if rng.random() < 0.03:
            effort = [0.0, 0.0, 0.0, 0.0]
        events.append(("tensions", _tensions(t // 1_000_000_000, t % 1_000_000_000, effort), bool(rng.random() < 0.4),
                       bool(rng.random() < 0.3)))
    return events


def _same(a: object, b: object) -> None:
    if a is None or b is None:
        assert a is None and b is None
        return
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b), strict=True)


def _same_outcome(a: TensionOutcome | None, b: TensionOutcome | None) -> None:
    assert (a is None) == (b is None)
    if a is None or b is None:
        return
    assert (a.stamp, a.rejection, a.message, a.ok) == (b.stamp, b.rejection, b.message, b.ok)
    if a.result is not None or b.result is not None:
        assert a.result is not None and b.result is not None
        ra, rb = a.result, b.result
        assert (ra.converged, ra.iterations, ra.solver, ra.unstable) == (rb.converged, rb.iterations, rb.solver,
                                                                         rb.unstable)
        np.testing.assert_array_equal(ra.residual, rb.residual)          # (NaN where there is none)
        _same(ra.theta, rb.theta)
        _same(ra.jacobian, rb.jacobian)
        assert (ra.terms is None) == (rb.terms is None)
    if a.estimates is not None or b.estimates is not None:
        assert a.estimates is not None and b.estimates is not None
        ea, eb = a.estimate, b.estimate
        assert ea is not None and eb is not None
        for field in dataclasses.fields(ea):
            x, y = getattr(ea, field.name), getattr(eb, field.name)
            if field.name in ("tip_covariance", "compliance") and x is None:
                continue                               # the live row computed it only where asked for
            _same(x, y)
        _same(a.estimates.converged[-1:], b.estimates.converged[-1:])      # (the batch it is the last row of)
        _same(a.estimates.unstable[-1:], b.estimates.unstable[-1:])
        assert a.estimates.solve.messages[-1] == b.estimates.solve.messages[-1]


ROBOTS = {
    "experiment": paper_data.experiment_robot(),
    "calibrated, tilted, with a tip mass": dataclasses.replace(
        paper_data.experiment_robot(), tension_gain=(1.05, 0.97, 1.0, 1.1), tension_bias=(-0.05, 0.02, 0.0, 0.1),
        base_tilt=(0.02, -0.01, 0.0), tip_mass=0.002, tip_force=(0.01, -0.02, 0.005)),
    "cable friction": dataclasses.replace(paper_data.experiment_robot(), mu=0.05),
    "a tip moment": dataclasses.replace(paper_data.experiment_robot(), tip_moment=(0.0, 0.001, 0.0)),
    "joint friction": dataclasses.replace(paper_data.experiment_robot(), joint_friction=0.002),
}
SETTINGS = {
    "defaults": EstimatorSettings(),
    "hold, aged": EstimatorSettings(max_orientation_age=0.05, orientation_timeout="hold"),
    "reject, aged": EstimatorSettings(max_orientation_age=0.05),
    "solves cut short": EstimatorSettings(max_iterations=4),
    "paper's solver": EstimatorSettings(solver="gauss_seidel"),
}
#: (robot, setting, seed, messages): every robot with every Newton setting; the paper's solver (slow, and
#: always the general way) on one robot
CASES = [(r, s, seed, 120) for r in ROBOTS for s in SETTINGS if s != "paper's solver" for seed in range(2)] \
    + [("experiment", "paper's solver", 0, 40)]


@pytest.mark.parametrize(("robot", "setting", "seed", "n"), CASES)
def test_one_row_at_a_time_and_chunks_agree_on_every_output_counter_and_outcome(robot, setting, seed, n):
    params, settings = ROBOTS[robot], SETTINGS[setting]
    rng = np.random.default_rng(seed)
    live, replay = Estimator(params, settings), Estimator(params, settings)
    events = _events(rng, n)
    rows: list[tuple[int, object]] = []                 # the live estimate of each tension message, in order
    pending: list[tuple[object, float, int]] = []       # the replay's prepared messages not yet estimated
    estimated = 0

    def flush() -> None:
        if not pending:
            return
        batch = replay.estimate([p for p, _, _ in pending], [t for _, t, _ in pending], covariance=True,
                                compliance=True)
        for r, (_, _, k) in enumerate(pending):
            kind, want, cov, comp = rows[k]
            assert kind == "estimate" and batch.converged[r] == (want is not None)
            if want is None:
                continue
            got = batch.row(r)
            assert got.stamp_ns == want.stamp
            for name in ("theta", "backbone", "path_orientations"):
                _same(getattr(got, name if name != "path_orientations" else name), np.asarray(getattr(want, name))[0])
            if cov:
                _same(got.tip_covariance, want.tip_covariance[0])
            if comp:
                _same(got.compliance, want.compliance[0])
        pending.clear()

    for i, (kind, msg, covariance, compliance) in enumerate(events):
        now = 0.001 * i
        if kind == "orientation":
            flush()
            a, b = live.orientation_message(msg, now), replay.orientation_message(msg, now)
            assert (a is None) == (b is None)
            continue
        row = live.estimate_message(msg, now, covariance=covariance, compliance=compliance)
        prepared = replay.prepare(msg, now)
        if isinstance(prepared, TensionOutcome):
            assert isinstance(row, TensionOutcome) and row.rejection is not None
            assert (row.stamp, row.rejection, row.message) == (prepared.stamp, prepared.rejection, prepared.message)
            rows.append(("rejected", None, False, False))
            continue
        estimated += not isinstance(row, TensionOutcome)
        rows.append(("estimate", None if isinstance(row, TensionOutcome) else row, covariance, compliance))
        pending.append((prepared, now, len(rows) - 1))
        if rng.random() < 0.3 or params.joint_friction:   # chunks of random sizes (a history: in order anyway)
            flush()
            _same_outcome(live.last, replay.last)          # (the last message was estimated: both end on it)
            assert live.counts.totals == replay.counts.totals
            assert live.rejections.totals == replay.rejections.totals
            assert list(live._history.stamps()) == list(replay._history.stamps())
            for (_, x, gx), (_, y, gy) in zip(live._history.samples, replay._history.samples):
                _same(x, y)
                _same(gx, gy)
    flush()
    if rows and rows[-1][0] == "estimate":
        _same_outcome(live.last, replay.last)
    assert live.counts.totals == replay.counts.totals and live.rejections.totals == replay.rejections.totals
    assert estimated > 0


def test_a_held_orientation_is_published_less_sure_the_older_it_is():
    """orientation_timeout hold: the held orientation's covariance grows by (rate x age)^2 about every axis,
    the rate given or the fastest turn seen; the tip covariance grows with it (on the code before, a held
    orientation was as sure as a fresh one)."""
    from types import SimpleNamespace as NS
    params = ROBOTS["experiment"]

    def imu(sec, q, cov):
        return NS(header=NS(stamp=NS(sec=sec, nanosec=0)), orientation=NS(x=q[0], y=q[1], z=q[2], w=q[3]),
                  orientation_covariance=list(cov))

    def tensions(sec):
        return NS(header=NS(stamp=NS(sec=sec, nanosec=0)), name=[], effort=[0.98, 0.98, 0.98, 1.96], position=[],
                  velocity=[])

    cov = np.diag([1e-6, 1e-6, 1e-6]).reshape(9)
    turn = 0.01                                                       # [rad] between two IMUs 1 s apart
    q1 = [math.sin(turn / 2), 0.0, 0.0, math.cos(turn / 2)]
    tips = {}
    for rate in (0.0, 0.5):
        est = Estimator(params, EstimatorSettings(max_orientation_age=0.5, orientation_timeout="hold",
                                                  held_orientation_rate=rate))
        est.orientation_message(imu(10, [0.0, 0.0, 0.0, 1.0], cov), 0.0)
        est.orientation_message(imu(11, q1, cov), 0.0)
        fresh = est.prepare(tensions(11), 0.0)
        np.testing.assert_array_equal(fresh.orientation_covariance, cov.reshape(3, 3))
        widths = []
        for age in (2, 4):
            held = est.prepare(tensions(11 + age), 0.0)
            assert held.orientation_held
            r = rate or turn / 1.0                                        # the fastest turn seen: 0.01 rad/s
            np.testing.assert_allclose(held.orientation_covariance, cov.reshape(3, 3) + (r * age) ** 2 * np.eye(3),
                                       rtol=1e-9, atol=0)
            out = est.estimate([held], 0.0, covariance=True)
            widths.append(np.trace(out.row(0).tip_covariance[:3, :3]))
        tips[rate] = widths
        assert widths[1] > widths[0]
    assert tips[0.5][0] > tips[0.0][0]


@pytest.mark.parametrize(("robot", "setting", "seed", "n"), CASES)
def test_messages_queued_together_give_what_each_gives_alone(robot, setting, seed, n):
    """The node estimates the tension messages that queued behind one as one batch (``estimate_messages``):
    every message's outcome (rejection, no equilibrium or its outputs), every counter, the history and the last
    outcome are those of the messages estimated one at a time, bit for bit."""
    params, settings = ROBOTS[robot], SETTINGS[setting]
    rng = np.random.default_rng(100 + seed)
    alone, together = Estimator(params, settings), Estimator(params, settings)
    events = _events(rng, n)
    group: list[object] = []
    flags = (True, False)

    def flush() -> None:
        if not group:
            return
        covariance, compliance = flags
        now = 0.001 * len(group)
        got = together.estimate_messages(group, now, covariance=covariance, compliance=compliance)
        assert len(got) == len(group)
        for msg, b in zip(group, got):
            a = alone.estimate_message(msg, now, covariance=covariance, compliance=compliance)
            assert isinstance(a, TensionOutcome) == isinstance(b, TensionOutcome)
            if isinstance(a, TensionOutcome):
                assert (a.stamp, a.rejection, a.message) == (b.stamp, b.rejection, b.message)
                continue
            assert a.stamp == b.stamp
            for name in ("theta", "backbone", "path_orientations", "tip_covariance", "compliance"):
                _same(getattr(a, name), getattr(b, name))
        _same_outcome(alone.last, together.last)
        assert alone.counts.totals == together.counts.totals
        assert alone.rejections.totals == together.rejections.totals
        assert list(alone._history.stamps()) == list(together._history.stamps())
        group.clear()

    for kind, msg, covariance, compliance in events:
        if kind == "orientation":
            flush()
            now = 0.0
            assert (alone.orientation_message(msg, now) is None) == (together.orientation_message(msg, now) is None)
            continue
        if (covariance, compliance) != flags:
            flush()
            flags = (covariance, compliance)
        group.append(msg)
        if rng.random() < 0.35:                            # groups of random sizes, as they queue
            flush()
    flush()


def test_counters_keep_what_a_list_of_every_event_gives():
    """The counters (totals kept as they go, each key's times in its window) against the plain count of a list
    of every (time, key): the totals, the window's counts and their order (first counted first), on a clock
    that steps by nothing, a little and more than the window, read at and after its last count."""
    import random
    from collections import Counter

    from snake_statics_core.app.estimator import Counters

    rng = random.Random(7)
    counters, events, now = Counters(window=2.0), [], 0.0
    for _ in range(4000):
        now += rng.choice([0.0, 0.0005, 0.05, 0.7, 1.999, 2.5])
        key = rng.choice("abcd")
        counters.add(key, now)
        events.append((now, key))
        assert counters.totals == Counter(k for _, k in events)
        if rng.random() < 0.05:
            now += rng.choice([0.0, 0.5, 2.0, 3.0])         # (a read, at or after the last count)
            recent = counters.recent(now)
            inside = [k for t, k in events if t >= now - 2.0]
            assert recent == Counter(inside)
            first = list(dict.fromkeys(k for _, k in events))   # (the order each key was first counted)
            assert list(recent) == [k for k in first if k in recent]

"""The estimator's two ways through a tension message give the same outcome, bit for bit.

``Estimator.estimate_message`` (the live node's step) takes the usual message,
solved with Newton's method and converged at once to a stable equilibrium, the
short way: the compiled solve alone, the batch of one formed only when ``last``
is read. Every other message goes through ``Estimator.estimate``, as the replay's
rows do. Two estimators fed the same random sequences (duplicates, time going
back, stale and missing orientations, zero tensions, solves cut short, every
combination of covariance and compliance; loads without a potential, which
always take the general way), one by each way, must agree on every
output, every counter, the history and the last outcome.
"""

from __future__ import annotations

import dataclasses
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
        assert (ra.converged, ra.iterations, ra.residual, ra.solver, ra.unstable) == \
            (rb.converged, rb.iterations, rb.residual, rb.solver, rb.unstable)
        _same(ra.theta, rb.theta)
        _same(ra.jacobian, rb.jacobian)
        assert (ra.terms is None) == (rb.terms is None)
    if a.estimates is not None or b.estimates is not None:
        assert a.estimates is not None and b.estimates is not None
        ea, eb = a.estimate, b.estimate
        assert ea is not None and eb is not None
        for field in dataclasses.fields(ea):
            _same(getattr(ea, field.name), getattr(eb, field.name))
        _same(a.estimates.converged, b.estimates.converged)
        _same(a.estimates.unstable, b.estimates.unstable)
        assert list(a.estimates.solve.messages) == list(b.estimates.solve.messages)


def _general(est: Estimator, msg: object, now: float, covariance: bool, compliance: bool) -> object:
    """A tension message through prepare and estimate, as the replay's rows go."""
    prepared = est.prepare(msg, now)
    if isinstance(prepared, TensionOutcome):
        return prepared
    batch = est.estimate([prepared], now, covariance=covariance, compliance=compliance)
    return batch if batch.converged[0] else est.last


ROBOTS = {
    "experiment": paper_data.experiment_robot(),
    "calibrated, tilted, with a tip mass": dataclasses.replace(
        paper_data.experiment_robot(), tension_gain=(1.05, 0.97, 1.0, 1.1), tension_bias=(-0.05, 0.02, 0.0, 0.1),
        base_tilt=(0.02, -0.01, 0.0), tip_mass=0.002, tip_force=(0.01, -0.02, 0.005)),
    "cable friction": dataclasses.replace(paper_data.experiment_robot(), mu=0.05),
    "a tip moment": dataclasses.replace(paper_data.experiment_robot(), tip_moment=(0.0, 0.001, 0.0)),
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
def test_the_short_way_and_the_general_way_agree_on_every_output_counter_and_outcome(robot, setting, seed, n,
                                                                                       monkeypatch):
    params, settings = ROBOTS[robot], SETTINGS[setting]
    rng = np.random.default_rng(seed)
    short, general = Estimator(params, settings), Estimator(params, settings)
    general_ways = []                                  # how often the short estimator took the general way
    estimate = Estimator.estimate

    def counted(self, *args, **kwargs):
        if self is short:
            general_ways.append(1)
        return estimate(self, *args, **kwargs)

    monkeypatch.setattr(Estimator, "estimate", counted)
    usual = 0
    for i, (kind, msg, covariance, compliance) in enumerate(_events(rng, n)):
        now = 0.001 * i
        if kind == "orientation":
            a, b = short.orientation_message(msg, now), general.orientation_message(msg, now)
            assert (a is None) == (b is None)
            continue
        before = len(general_ways)
        row = short.estimate_message(msg, now, covariance=covariance, compliance=compliance)
        ref = _general(general, msg, now, covariance, compliance)
        if isinstance(ref, TensionOutcome):
            assert isinstance(row, TensionOutcome)
            assert (row.stamp, row.rejection, row.message) == (ref.stamp, ref.rejection, ref.message)
        else:
            assert not isinstance(row, TensionOutcome)
            assert row.stamp == int(ref.stamps[0])
            for name in ("theta", "backbone", "path_orientations", "tip_covariance", "compliance"):
                _same(getattr(row, name), getattr(ref, name))
            usual += len(general_ways) == before
        _same_outcome(short.last, general.last)
        assert short.counts.totals == general.counts.totals
        assert short.rejections.totals == general.rejections.totals
        assert list(short._history.stamps) == list(general._history.stamps)
        for x, y in zip(short._history.tensions, general._history.tensions):
            _same(x, y)
        for x, y in zip(short._history.gravity, general._history.gravity):
            _same(x, y)
    estimated = short.counts.totals.get("estimated", 0)
    if settings.solver == "newton" and not params.mu and not any(params.tip_moment):
        assert usual >= estimated // 2 > 0              # the short way is the usual one, not an unused branch
    else:
        assert usual == 0 and estimated > 0


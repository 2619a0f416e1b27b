"""The per-message estimator: one object the node, the replay and the demo all drive.

It takes the input messages (rclpy or rosbags objects alike: only their
fields are read) and returns typed outcomes. For each ``cable_tensions``
message it validates the tensions, applies the time policy, pairs the
message with an orientation, solves (from the cold start), propagates the
input noise and packs the estimate; for each ``measured_*`` message it
estimates the tip force. Nothing here imports ROS.

Policies (docs/CONVENTIONS.md, "Estimator policies"):

- duplicate: a tension message stamped like the previous accepted one is
  rejected (``duplicate_stamp``);
- time going back (a replay restarting, or one stamp glitching): the
  solved-sample history is cleared, the jump is counted and
  the message is processed; orientations are kept (they pair by stamp, so
  one stamped after a tension is never used for it);
- orientation: the latest orientation stamped at or before the tensions,
  at most ``max_orientation_age`` older (else ``orientation_stale``). Before
  any orientation has arrived the ``base_orientation`` setting is used; once
  one has, never again: a tension message with no orientation at or before
  its stamp is rejected (``orientation_missing``), whether the orientation
  arrives late or is stamped in the future;
- one answer per input: every sample is solved from the same cold start (the
  no-gravity angles), never from the previous solution, so the node, the
  replay, ``solve`` and ``solve --input`` give the same equilibrium. Where an
  input has more than one stable equilibrium a warm start picked the one nearest
  the previous sample (91 of 50,000 random rows disagreed with the cold solve by
  up to 2.6 rad);
- measurements pair with the latest solved tension sample of the current
  timeline at or before their stamp, at most ``max_measurement_age`` older.

Counters are kept in total and over a recent window (``window`` seconds of
the caller's clock).
"""

from __future__ import annotations

import bisect
import math
import time
from collections.abc import Sequence
from collections import deque
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
import numpy.typing as npt

from ..analysis.compliance import tip_compliance
from ..analysis.uncertainty import tip_covariance
from ..model.equations import JointEquations, backbone_of
from ..errors import InputError, Rejection, RejectedInput
from ..io.parameters import default
from ..io.conversions import (TensionInput, cable_names, measured_joints_from_message, measured_tip_from_message,
                              orientation_from_message)
from ..model.geometry import quaternion_multiply
from ..model.loads import Load, base_gravity, load_in_base, true_tensions
from ..model.measured import tips_in_base
from ..model.params import RobotParams
from ..records import make_record
from ..solvers import BatchSolveResult, HistoryState, SequenceSolver, SolveStatus
from .estimates import Estimate, Estimates, RowEstimate, pack_estimates
from .settings import ORIENTATION_TIMEOUTS, EstimatorSettings, check_frame_name, output_frame
from .pairing import ForceStatus, classify_measurement, estimate_measured_forces, latest_at_or_before

__all__ = ["EstimatorSettings", "Counters", "Prepared", "TensionOutcome", "WrenchOutcome", "PairedMeasurement",
           "Estimator", "check_frame_name", "output_frame", "FORCE_REJECTIONS", "ORIENTATION_TIMEOUTS",
           "ORIENTATION_BUFFER", "HISTORY"]

FloatArray = npt.NDArray[np.float64]

#: Orientations kept for pairing (the newest), and solved samples kept for measurements.
ORIENTATION_BUFFER = 256
HISTORY = 1024

#: The rejection of a measurement whose force estimate did not happen.
FORCE_REJECTIONS = {ForceStatus.NO_TENSIONS: Rejection.WRENCH_NO_TENSIONS, ForceStatus.NO_NOISE: Rejection.WRENCH_NO_NOISE,
                    ForceStatus.TOO_FEW: Rejection.WRENCH_TOO_FEW, ForceStatus.NO_FIT: Rejection.WRENCH_NO_FIT,
                    ForceStatus.JOINT_FRICTION: Rejection.WRENCH_JOINT_FRICTION}

#: [rad^2] the most a held orientation's covariance is widened about an axis: pi^2, a turn of pi either way
#: (beyond, its small-angle linearisation says nothing more).
HELD_VARIANCE = math.pi ** 2


class Counters:
    """Counts by fixed key, in total (``totals``, kept as they go) and over the last ``window`` seconds of the
    caller's clock (``now`` never going back: the node's steady clock, the replay's log times)."""

    def __init__(self, window: float = 10.0) -> None:
        self.window = window
        self.totals: dict[str, int] = {}
        self._times: dict[str, deque[float]] = {}          # each key's times in the window, oldest first

    def add(self, key: str, now: float) -> None:
        totals = self.totals
        totals[key] = totals.get(key, 0) + 1
        times = self._times.get(key)
        if times is None:
            times = self._times[key] = deque()
        times.append(now)
        if times[0] < now - self.window:                    # (its oldest left the window: prune)
            _prune(times, now - self.window)

    def recent(self, now: float) -> dict[str, int]:
        """Counts of the last ``window`` seconds, by key in the order first counted (kept as they go: no scan of
        the window)."""
        start = now - self.window
        out = {}
        for key, times in self._times.items():
            _prune(times, start)
            if times:
                out[key] = len(times)
        return out


def _prune(times: deque[float], start: float) -> None:
    """Drop the times before ``start`` [s] from the front of ``times`` (oldest first)."""
    while times and times[0] < start:
        times.popleft()


@dataclass(frozen=True)
class Prepared:
    """A tension message that passed validation and pairing: ready to solve.

    ``tensions`` as measured (``load`` holds them calibrated, with the base tilt and mu);
    ``orientation`` (4,) q_wb and its covariance (3, 3) [rad^2] or None; ``orientation_age`` [s]
    or None (the setting was used); ``reset``: time went back before this message; ``orientation_held``:
    the orientation is stale and was held (``orientation_timeout`` hold).
    """

    stamp: int
    tensions: FloatArray
    orientation: FloatArray
    orientation_covariance: FloatArray | None
    orientation_age: float | None
    load: Load
    reset: bool
    orientation_held: bool = False


@dataclass(frozen=True)
class TensionOutcome:
    """What one tension message gave: an estimate, or the rejection and why (``message`` is for people)."""

    stamp: int | None
    rejection: Rejection | None
    message: str
    prepared: Prepared | None = None
    result: SolveResult | None = None
    estimates: Estimates | None = None          #: the batch whose last row this message is (None: rejected)
    solve_time: float = 0.0

    @property
    def estimate(self) -> Estimate | None:
        """The estimate of this message (the batch's last row), or None."""
        return None if self.estimates is None else self.estimates.row(len(self.estimates) - 1)

    @property
    def ok(self) -> bool:
        return self.estimates is not None


@dataclass(frozen=True)
class WrenchOutcome:
    """What one measurement message gave: the tip force [N] and its covariance [N^2], or the rejection."""

    stamp: int | None
    rejection: Rejection | None
    message: str
    force: FloatArray | None = None
    covariance: FloatArray | None = None


@dataclass(frozen=True)
class PairedMeasurement:
    """A measurement paired with its solved tension sample: ready for its force estimate.

    ``tip`` (3,) [m] or None, ``theta`` (n_joints,) [rad] (NaN = not measured) or None; ``tensions``
    (n_cables,) [N] and ``gravity`` (3,) [m/s^2] are the paired sample's, calibrated.
    """

    stamp: int
    tip: FloatArray | None
    theta: FloatArray | None
    tensions: FloatArray
    gravity: FloatArray


def _estimated(prepared: Prepared, results: BatchSolveResult, i: int, estimates: Estimates,
               solve_time: float) -> TensionOutcome:
    """The outcome of row ``i`` of a batch :meth:`Estimator.estimate` solved (formed when read: its message too)."""
    return TensionOutcome(prepared.stamp, None, results.messages[i], prepared, results.sample(i), estimates,
                          solve_time)


def _unsolved(prepared: Prepared, results: BatchSolveResult, i: int, solve_time: float) -> TensionOutcome:
    """The outcome of row ``i`` of a batch that did not converge: no equilibrium, or the solver failed."""
    if results.status[i] == SolveStatus.FAILED:
        return TensionOutcome(prepared.stamp, Rejection.SOLVER_FAILED, f"the solver failed on tensions "
                              f"{prepared.tensions.tolist()} N: {results.messages[i]}", prepared, results.sample(i),
                              solve_time=solve_time)
    return TensionOutcome(prepared.stamp, Rejection.NO_EQUILIBRIUM, f"no equilibrium for tensions "
                          f"{prepared.tensions.tolist()} N: {results.messages[i]}", prepared, results.sample(i),
                          solve_time=solve_time)


#: What :meth:`Estimator._estimate` solved: (stamps [ns], the solver's results, the converged rows' (backbone,
#: orientations) or None, their tip covariance or None, compliance or None, solve time [s])
_Solved = tuple[Sequence[int], BatchSolveResult, "tuple[FloatArray, FloatArray] | None", "FloatArray | None",
                "FloatArray | None", float]


def _stacked_load(rows: Sequence[Prepared], mu: float) -> Load:
    """The loads of prepared samples as one batch (rows)."""
    if len(rows) == 1:
        load = rows[0].load
        return Load(load.tensions[None], load.gravity[None], mu)
    return Load(np.array([p.load.tensions for p in rows]), np.array([p.load.gravity for p in rows]), mu)


#: the converged row of a batch of one that converged (read-only)
_FIRST = np.arange(1)
_FIRST.setflags(write=False)
#: the covariance of an orientation given without one (the setting, before any IMU)
_NO_COVARIANCE = np.zeros((3, 3))
_NO_COVARIANCE.setflags(write=False)


class _History:
    """The last HISTORY solved samples of the timeline, oldest first: (stamp [ns], calibrated tensions, gravity)
    each (one entry a sample: a message adds one tuple)."""

    def __init__(self) -> None:
        self.samples: deque[tuple[int, FloatArray, FloatArray]] = deque(maxlen=HISTORY)

    def stamps(self) -> npt.NDArray[np.int64]:
        """(n,) [ns] the samples' stamps, oldest first."""
        return np.fromiter((s[0] for s in self.samples), dtype=np.int64, count=len(self.samples))

    def clear(self) -> None:
        self.samples.clear()


class Estimator:
    """The estimator of one robot; see the module notes for its policies.

    Parameters
    ----------
    params : RobotParams
    settings : EstimatorSettings
    window : float, default 10, [s] of the recent counters.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> from snake_statics_core.model import paper_data
    >>> est = Estimator(paper_data.experiment_robot())
    >>> msg = NS(header=NS(stamp=NS(sec=1, nanosec=0)), name=[], effort=[0.98, 0.98, 0.98, 1.96],
    ...          position=[], velocity=[])
    >>> out = est.tension_message(msg, now=0.0)
    >>> out.ok, [round(1000 * float(v), 2) + 0.0 for v in out.estimate.tip_position]   # Table 3, G-M Est.1
    (True, [0.0, -106.23, 86.79])
    >>> est.tension_message(msg, now=0.0).rejection
    <Rejection.DUPLICATE_STAMP: 'duplicate_stamp'>
    """

    def __init__(self, params: RobotParams, settings: EstimatorSettings = EstimatorSettings(), *,
                 window: float = 10.0, frame: str = "base_link") -> None:
        self.params = params
        self.frame = check_frame_name(frame, "frame")   #: measured tips must be stamped in it (the outputs' frame)
        self._orient_stamps: list[int] = []
        self._orient_values: list[tuple[FloatArray, FloatArray | None, FloatArray]] = []   # q, covariance, gravity
        self._fastest_turn = 0.0                        # [rad/s] between consecutive orientations, in stamp order
        self._apply(settings)
        self.counts = Counters(window)
        self.rejections = Counters(window)
        self._last_stamp = -1
        self._orientation_seen = False
        self._history = _History()
        self._state: HistoryState | None = None       # where the history stands (used with joint friction)
        self._last: TensionOutcome | None = None
        # the last estimate's outcome, made when read: (prepared, results, row, estimates or None, the pieces they
        # are packed from when read (_Solved), solve time) of _estimated
        self._last_estimated: tuple[Prepared, BatchSolveResult, int, Estimates | None, _Solved, float] | None = None

    # ---- the last outcome ----------------------------------------------------------------
    @property
    def last(self) -> TensionOutcome | None:
        """What the last tension message gave (an estimate, or its rejection); None before the first."""
        if self._last_estimated is not None:           # made when read: the node reads it once a second
            prepared, results, i, estimates, solved, solve_time = self._last_estimated
            if estimates is None:
                estimates = self._pack(solved)
            self._last, self._last_estimated = _estimated(prepared, results, i, estimates, solve_time), None
        return self._last

    @last.setter
    def last(self, outcome: TensionOutcome | None) -> None:
        self._last, self._last_estimated = outcome, None

    # ---- settings ------------------------------------------------------------------------
    @property
    def settings(self) -> EstimatorSettings:
        return self._settings

    @settings.setter
    def settings(self, new: EstimatorSettings) -> None:
        self._apply(new)

    def _apply(self, new: EstimatorSettings) -> None:
        """Take new settings: the cable names' reader, the solver's options, and gravity under every orientation
        kept and under the setting's (which depends on gravity_compensation)."""
        self._cables = self._cable_names(new)
        self._input = TensionInput(self._cables)
        self._settings = new
        self._solver_options = new.solver_options()
        self._solver = SequenceSolver(self.params, self._solver_options)
        self._setting_orientation = np.asarray(new.base_orientation, dtype=float)
        self._setting_orientation.setflags(write=False)
        self._setting_gravity = self._gravity_of(self._setting_orientation)
        self._orient_values = [(q, cov, self._gravity_of(q)) for q, cov, _ in self._orient_values]

    def _cable_names(self, settings: EstimatorSettings) -> tuple[str, ...]:
        """The configured cable names (cable_1..cable_N by default), one per cable, or InputError."""
        n = self.params.n_cables
        if not settings.cable_names:
            return tuple(cable_names(n))
        if len(settings.cable_names) != n:
            raise InputError(f"cable_names must name the robot's {n} cables, got {len(settings.cable_names)}: "
                             f"{list(settings.cable_names)}")
        return settings.cable_names

    # ---- bookkeeping ---------------------------------------------------------------------
    def reset(self) -> None:
        """Start again as at construction, the counters and the settings kept: the orientations received are
        forgotten (the ``base_orientation`` setting is used again until the next one), and the timeline (the
        last stamp, the solved-sample history, the joint-friction state) is cleared."""
        self._orient_stamps.clear()
        self._orient_values.clear()
        self._fastest_turn = 0.0
        self._orientation_seen = False
        self._last_stamp = -1
        self._history.clear()
        self._state = None

    @staticmethod
    def _now(now: float | None) -> float:
        return time.monotonic() if now is None else now

    def reject(self, reason: Rejection, now: float | None = None) -> None:
        """Count a rejection (the node also counts what it rejects before the estimator sees it)."""
        self.rejections.add(reason.value, self._now(now))

    # ---- orientations --------------------------------------------------------------------
    def orientation_message(self, msg: Any, now: float | None = None) -> RejectedInput | None:
        """Take a ``base_orientation`` Imu; the rejection, or None when it was kept."""
        now = self._now(now)
        self.counts.add("orientations", now)
        try:
            stamp, q, cov = orientation_from_message(msg)
        except RejectedInput as err:
            self.reject(err.reason, now)
            return err
        mount = self._settings.imu_rotation
        if mount != (0.0, 0.0, 0.0, 1.0):                # q_wb = q_wi q_bi^-1 (a world-frame covariance stays)
            q = quaternion_multiply(q, np.array([-mount[0], -mount[1], -mount[2], mount[3]]))
        i = bisect.bisect_right(self._orient_stamps, stamp)
        for j in (i - 1, i):                            # the turn rate to its neighbours in stamp order
            if 0 <= j < len(self._orient_stamps) and self._orient_stamps[j] != stamp:
                dt = abs(self._orient_stamps[j] - stamp) * 1e-9
                dot = min(1.0, abs(float(np.dot(q, self._orient_values[j][0]))))
                self._fastest_turn = max(self._fastest_turn, 2.0 * math.acos(dot) / dt)
        self._orient_stamps.insert(i, stamp)
        self._orient_values.insert(i, (q, cov, self._gravity_of(q)))
        if len(self._orient_stamps) > ORIENTATION_BUFFER:
            del self._orient_stamps[:-ORIENTATION_BUFFER], self._orient_values[:-ORIENTATION_BUFFER]
        self._orientation_seen = True
        return None

    def latest_gravity(self) -> FloatArray:
        """Gravity in base_link [m/s^2] (3,) under the newest base orientation received (the ``base_orientation``
        setting before any), as the current settings form it (``gravity_compensation``, ``base_tilt``): what a
        command for the robot as it is now is solved under."""
        return self._orient_values[-1][2] if self._orient_values else self._setting_gravity

    def _gravity_of(self, q: FloatArray) -> FloatArray:
        """Gravity in base_link [m/s^2] (read-only) under q_wb for the current settings: formed once per
        orientation (when it arrives, or when the settings change), not once per tension message."""
        g = base_gravity(self.params, q) if self._settings.gravity_compensation else np.zeros(3)
        g.setflags(write=False)
        return g

    def _pair(self, stamp: int) -> tuple[FloatArray, FloatArray | None, float | None, bool, FloatArray]:
        """(q_wb, its covariance or None, its age [s] or None, held, gravity in base_link) for tensions stamped
        ``stamp``."""
        if not self._orientation_seen:                 # (no IMU yet: the setting's, at once)
            return self._setting_orientation, None, None, False, self._setting_gravity
        max_age = self._settings.max_orientation_age
        latest = latest_at_or_before(self._orient_stamps, stamp, max_age)
        if latest.stale and self._settings.orientation_timeout == "hold":
            held = latest_at_or_before(self._orient_stamps, stamp, 0.0)
            assert held.index is not None
            q, cov, g = self._orient_values[held.index]
            return q, self._held_covariance(cov, held.age), held.age, True, g
        if latest.stale:
            raise RejectedInput(Rejection.ORIENTATION_STALE, f"base_orientation is stale: the latest before the "
                                                             f"tensions is older than max_orientation_age {max_age:g} "
                                                             f"s; got {latest.age:.3g} s")
        if latest.index is None:
            if self._orientation_seen:
                raise RejectedInput(Rejection.ORIENTATION_MISSING,
                                    "base_orientation: orientations have arrived, but none stamped at or before "
                                    "the tensions")
            return self._setting_orientation, None, None, False, self._setting_gravity
        q, cov, g = self._orient_values[latest.index]
        return q, cov, latest.age, False, g

    def _held_covariance(self, cov: FloatArray | None, age: float) -> FloatArray | None:
        """The covariance [rad^2] (3, 3) of an orientation held ``age`` [s]: the IMU's (None: unknown, as zero)
        plus (rate x age)^2 about every axis, the rate ``held_orientation_rate`` or, where that is 0, the fastest
        turn seen; at most HELD_VARIANCE added (the orientation is then unknown to within a turn)."""
        rate = self._settings.held_orientation_rate or self._fastest_turn
        extra = min((rate * age) ** 2, HELD_VARIANCE)
        if extra == 0.0:
            return cov
        out = (np.zeros((3, 3)) if cov is None else np.array(cov, dtype=float)) + extra * np.eye(3)
        out.setflags(write=False)
        return out

    # ---- tensions ------------------------------------------------------------------------
    def prepare(self, msg: Any, now: float | None = None) -> Prepared | TensionOutcome:
        """Validate a ``cable_tensions`` message, apply the time policy and pair it (no solve).

        Returns :class:`Prepared`, or the rejecting :class:`TensionOutcome`.
        """
        now = self._now(now)
        self.counts.add("tensions", now)
        stamp = None
        tensions = np.empty(self.params.n_cables)
        try:
            stamp = self._input.read(msg, tensions)
            if stamp == self._last_stamp:
                raise RejectedInput(Rejection.DUPLICATE_STAMP, "cable_tensions: the same stamp as the previous "
                                                               "tension message")
            reset = stamp < self._last_stamp
            if reset:                                   # time went back: a new timeline (see estimate)
                self.counts.add("time_jumps", now)
            self._last_stamp = stamp
            q, q_cov, age, held, g = self._pair(stamp)
            if held:
                self.counts.add("orientation_held", now)
        except RejectedInput as err:
            self.reject(err.reason, now)
            out = TensionOutcome(stamp, err.reason, str(err))
            self.last = out
            return out
        load = load_in_base(self.params, true_tensions(self.params, tensions), g)   # (read-only)
        if load.tensions is not tensions:                  # (calibrated: the measured ones are read-only too)
            tensions.setflags(write=False)
        return make_record(Prepared, {"stamp": stamp, "tensions": tensions, "orientation": q,
                                      "orientation_covariance": q_cov, "orientation_age": age, "load": load,
                                      "reset": reset, "orientation_held": held})

    def estimate(self, prepared: Sequence[Prepared], now: float | Sequence[float] | None = None, *,
                 covariance: bool = True, compliance: bool = False) -> Estimates:
        """Solve prepared samples, in order, and build their estimates: one row (the node) or a chunk (the replay),
        through the same code.

        Every sample is solved from the cold start (see the policy), batched; with joint friction
        (``joint_friction`` > 0) each is reached from the state before it (the state is kept here, and starts
        at rest again where time went back). The rows' counters and the solved-sample history (cleared where
        time went back) are kept here. ``now`` [s] is one time for every row or one per row; ``covariance`` and
        ``compliance`` False leave those None (the node, when nobody subscribes to them).
        """
        solved = self._estimate(prepared, now, covariance, compliance)
        out = self._pack(solved)
        if self._last_estimated is not None:               # (the last row's outcome: of these estimates)
            self._last_estimated = self._last_estimated[:3] + (out,) + self._last_estimated[4:]
        return out

    def _pack(self, solved: _Solved) -> Estimates:
        """The :class:`Estimates` of solved rows."""
        stamps, results, shape, cov, comp, solve_time = solved
        return pack_estimates(self.params, stamps, results, shape, tip_covariance=cov, compliance=comp,
                              solve_time=solve_time)

    def _estimate(self, prepared: Sequence[Prepared], now: float | Sequence[float] | None, covariance: bool,
                  compliance: bool) -> _Solved:
        """:meth:`estimate` up to its packing: the rows solved, their shape, covariance and compliance, the
        counters and the history kept, and :attr:`last` set (its estimates packed when read)."""
        n = len(prepared)
        if type(now) is float:                             # one time for every row (the node's)
            times = None
        elif now is None or isinstance(now, int) or np.ndim(now) == 0:
            now, times = time.monotonic() if now is None else now, None
        else:
            times = [float(v) for v in now]
        t0 = time.perf_counter()
        results = self._solve(prepared)
        solve_time = time.perf_counter() - t0
        converged = results.converged
        flags = converged.tolist()                         # (bools: read row by row below)
        shape = cov = comp = None
        if flags[0] if n == 1 else any(flags):
            ok = _FIRST if n == 1 else np.flatnonzero(converged)
            if results.blocks is not None and not (covariance or compliance):   # the shape only: the engine's
                shape = backbone_of(results.blocks if n == 1 else results.blocks[ok], self.params.n_joints)
            else:
                rows = prepared if n == 1 else [prepared[i] for i in ok]
                theta = results.theta if n == 1 else results.theta[ok]
                # the solver's own terms and H at its answers; where it keeps none (joint friction, the paper's
                # solver), those of the model without joint friction at the states
                terms = results.terms(None if n == 1 else ok) if results.blocks is not None else None
                load = _stacked_load(rows, self.params.mu)
                if terms is None:
                    eq = JointEquations.from_load(self.params, load)
                    terms = eq.residual(theta)
                    eq.jacobian(terms, theta)
                shape = terms.shape()
                if covariance:
                    q = rows[0].orientation[None] if n == 1 else np.array([p.orientation for p in rows])
                    q_cov = None if all(p.orientation_covariance is None for p in rows) else np.array(
                        [_NO_COVARIANCE if p.orientation_covariance is None else p.orientation_covariance
                         for p in rows])
                    cov = tip_covariance(self.params, load, theta, q, tension_stddev=self._settings.tension_stddev,
                                         orientation_covariance=q_cov, terms=terms)
                if compliance:
                    comp = tip_compliance(self.params, load, theta, terms=terms)
        solved = ((prepared[0].stamp,) if n == 1 else [p.stamp for p in prepared], results, shape, cov, comp,
                  solve_time)
        samples, counts = self._history.samples, self.counts
        for i, p in enumerate(prepared):                   # in order: the history follows the timeline
            if p.reset:
                samples.clear()
            if flags[i]:
                load = p.load
                samples.append((p.stamp, load.tensions, load.gravity))
                counts.add("estimated", now if times is None else times[i])
            else:                                          # none, or the solver failed (not counted as none)
                self.reject(Rejection.SOLVER_FAILED if results.status[i] == SolveStatus.FAILED
                            else Rejection.NO_EQUILIBRIUM, now if times is None else times[i])
        last = n - 1
        if flags[last]:
            self._last_estimated = (prepared[last], results, last, None, solved, solve_time)
        else:
            self.last = _unsolved(prepared[last], results, last, solve_time)
        return solved

    def _solve(self, prepared: Sequence[Prepared]) -> BatchSolveResult:
        """The equilibria of prepared samples, in order: every one from the cold start, in one batch; with joint
        friction each reached from the state before it (:func:`~snake_statics_core.solvers.solve_sequence`)."""
        n = len(prepared)
        if n == 1:
            load = prepared[0].load
            T, G = load.tensions[None], load.gravity[None]
        else:
            T = np.array([p.load.tensions for p in prepared], dtype=float).reshape(n, self.params.n_cables)
            G = np.array([p.load.gravity for p in prepared], dtype=float).reshape(n, 3)
        resets = None if self.params.joint_friction <= 0.0 else [p.reset for p in prepared]
        results, self._state = self._solver.rows(T, G, state=self._state, resets=resets)
        return results

    def estimate_message(self, msg: Any, now: float | None = None, *, covariance: bool = True,
                         compliance: bool = False) -> RowEstimate | TensionOutcome:
        """:meth:`estimate_messages` of one ``cable_tensions`` message: its outputs, or the rejecting
        :class:`TensionOutcome` (``no_equilibrium`` too)."""
        return self.estimate_messages((msg,), now, covariance=covariance, compliance=compliance)[0]

    def estimate_messages(self, msgs: Sequence[Any], now: float | None = None, *, covariance: bool = True,
                          compliance: bool = False) -> list[RowEstimate | TensionOutcome]:
        """:meth:`prepare` ``cable_tensions`` messages, in order, and :meth:`estimate` those that passed as one
        batch (the live node's step: the message handed over, with those that queued behind it): each message's
        outputs, or its rejecting :class:`TensionOutcome` (``no_equilibrium`` too). :attr:`last` is the last
        message's outcome either way (formed when read). The rows' times are the batch's shared among them."""
        now = time.monotonic() if now is None else now
        t0 = time.perf_counter()
        if len(msgs) == 1:                                 # (the node's usual message: no lists to sort)
            one = self.prepare(msgs[0], now)
            if type(one) is TensionOutcome:
                return [one]
            t1 = time.perf_counter()
            _, results, shape, cov, comp, solve_time = self._estimate((one,), now, covariance, compliance)
            if shape is None:                              # (no equilibrium, or the solver failed)
                return [self.last]
            return [RowEstimate(one.stamp, results.theta, shape[0], shape[1], cov, comp, t1 - t0, solve_time,
                                time.perf_counter() - t1 - solve_time)]
        outs = [self.prepare(m, now) for m in msgs]
        prepared = [p for p in outs if not isinstance(p, TensionOutcome)]
        if not prepared:
            return outs
        t1 = time.perf_counter()
        _, results, shape, cov, comp, solve_time = self._estimate(prepared, now, covariance, compliance)
        k = len(prepared)
        prepare_time, share = (t1 - t0) / len(msgs), solve_time / k
        rest = (time.perf_counter() - t1 - solve_time) / k
        at = {id(p): i for i, p in enumerate(outs)}        # where each solved message's outcome goes
        converged, j = results.converged, 0                # j: the row's index among the converged (shape, ...)
        for r, p in enumerate(prepared):
            if not converged[r]:                           # (the last row's outcome: already made, as last)
                outs[at[id(p)]] = self._last if r == k - 1 else _unsolved(p, results, r, solve_time)
                continue
            rows = slice(j, j + 1)
            outs[at[id(p)]] = RowEstimate(p.stamp, results.theta[r:r + 1], shape[0][rows], shape[1][rows],
                                          None if cov is None else cov[rows], None if comp is None else comp[rows],
                                          prepare_time, share, rest)
            j += 1
        if isinstance(outs[-1], TensionOutcome) and outs[-1].prepared is None:
            self.last = outs[-1]                           # (the last message was rejected before the solve)
        return outs

    def warm_up(self) -> TensionOutcome:
        """Run the whole tension pipeline once on a throwaway twin (equal 1 N tensions) and return its outcome.

        The first solve of a process pays for imports (scipy's LAPACK wrappers) and
        first calls: 0.13-0.4 s measured, which a live node would otherwise spend on its
        first message while a 1 kHz input overflows its queue. This estimator's state
        and counters are untouched; the outcome serves only to prepare what depends on
        an estimate's layout (the node's CDR templates).
        """
        twin = Estimator(self.params, self._settings, window=self.counts.window, frame=self.frame)
        stamp = SimpleNamespace(sec=1, nanosec=0)
        msg = SimpleNamespace(header=SimpleNamespace(stamp=stamp, frame_id=""), name=list(self._cables),
                              effort=[1.0] * self.params.n_cables, position=[], velocity=[])
        return twin.tension_message(msg, now=0.0)

    def tension_message(self, msg: Any, now: float | None = None) -> TensionOutcome:
        """:meth:`prepare` and :meth:`estimate` one ``cable_tensions`` message (with its covariance): its
        outcome (:meth:`estimate_message`'s, as a whole)."""
        self.estimate_message(msg, now)
        assert self.last is not None
        return self.last

    # ---- measurements --------------------------------------------------------------------
    def measurement_message(self, msg: Any, kind: str, now: float | None = None) -> WrenchOutcome:
        """The tip force that explains a ``measured_tip_pose`` (kind 'tip') or ``measured_joint_states``
        (kind 'joints') message, from the latest solved sample at or before its stamp."""
        now = self._now(now)
        try:
            stamp, tip, theta = self.convert_measurement(msg, kind, now)
        except RejectedInput as err:
            return WrenchOutcome(None, err.reason, str(err))
        return self.measurement(stamp, tip, theta, now)

    def convert_measurement(self, msg: Any, kind: str, now: float | None = None, *, as_measured: bool = False
                            ) -> tuple[int, FloatArray | None, FloatArray | None]:
        """Count and convert a measurement message (kind 'tip' or 'joints'): (stamp, tip or None, theta or None).

        A measured tip is moved from the robot's calibrated measurement frame into base_link
        (``frame_rotation``, ``frame_translation``; unchanged by default), unless ``as_measured`` (the
        diagnosis fits that frame itself). A bad message is counted as rejected and its
        :class:`RejectedInput` raised.
        """
        now = self._now(now)
        self.counts.add("measurements", now)
        try:
            if kind == "tip":
                stamp, tip = measured_tip_from_message(msg, self.frame)
                return stamp, tip if as_measured else tips_in_base(self.params, tip), None
            stamp, theta = measured_joints_from_message(msg, self.params.n_joints)
            return stamp, None, theta
        except RejectedInput as err:
            self.reject(err.reason, now)
            raise

    def measurement(self, stamp: int, tip: FloatArray | None, theta: FloatArray | None,
                    now: float | None = None) -> WrenchOutcome:
        """The force estimate of one converted measurement (see :meth:`measurement_message`)."""
        paired = self.pair_measurement(stamp, tip, theta, now)
        if isinstance(paired, WrenchOutcome):
            return paired
        return self.estimate_forces([paired], now)[0]

    def pair_measurement(self, stamp: int, tip: FloatArray | None, theta: FloatArray | None,
                         now: float | None = None) -> PairedMeasurement | WrenchOutcome:
        """Pair a converted measurement with the latest solved tension sample at or before its stamp (of
        the current timeline, within ``max_measurement_age``); the rejection where it cannot be estimated."""
        now = self._now(now)
        cfg, h = self._settings, self._history
        if self.params.joint_friction > 0.0:               # a stuck joint carries any force in its band
            return self._wrench_rejected(stamp, ForceStatus.JOINT_FRICTION, now)
        status, i = classify_measurement(stamp, tip, theta, h.stamps(),
                                         n_joints=self.params.n_joints, sigma_tip=cfg.measured_tip_sigma,
                                         sigma_theta=cfg.measured_theta_sigma, max_age=cfg.max_measurement_age)
        if status is not None:
            return self._wrench_rejected(stamp, status, now)
        _, tensions, gravity = h.samples[i]
        return PairedMeasurement(stamp, tip, theta, tensions, gravity)

    def estimate_forces(self, paired: Sequence[PairedMeasurement], now: float | Sequence[float] | None = None
                        ) -> list[WrenchOutcome]:
        """The tip forces of paired measurements, in one batch; ``now`` [s] one time or one per measurement."""
        if not paired:
            return []
        n = len(paired)
        times = np.broadcast_to(np.asarray(self._now(now) if now is None or np.ndim(now) == 0 else now,
                                           dtype=float), (n,))
        cfg = self._settings
        forces = estimate_measured_forces(self.params, np.array([m.tensions for m in paired]),
                                          np.array([m.gravity for m in paired]),
                                          [(m.stamp, m.tip, m.theta) for m in paired], sigma_tip=cfg.measured_tip_sigma,
                                          sigma_theta=cfg.measured_theta_sigma, options=self._solver_options)
        out = []
        for f, t in zip(forces, times):
            if f.status is ForceStatus.ESTIMATED:
                self.counts.add("wrenches", float(t))
                out.append(WrenchOutcome(f.stamp, None, "estimated", f.force, f.covariance))
            else:
                out.append(self._wrench_rejected(f.stamp, f.status, float(t)))
        return out

    def _wrench_rejected(self, stamp: int, status: ForceStatus, now: float) -> WrenchOutcome:
        reason = FORCE_REJECTIONS[status]
        self.reject(reason, now)
        return WrenchOutcome(stamp, reason, f"estimated_tip_wrench: {reason.value}: {status.why}")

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
import functools
import math
import re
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
from ..errors import InputError, Rejection, RejectedInput
from ..io.parameters import default
from ..io.conversions import (cable_names, measured_joints_from_message, measured_tip_from_message,
                              orientation_from_message, tensions_from_message)
from ..model.geometry import normalize_quaternion, quaternion_multiply
from ..model.kinematics import chain_frames
from ..model.limits import NOISE_ANGLE, NOISE_LENGTH, NOISE_TENSION, check_range
from ..model.loads import Load, load_of
from ..model.measured import tips_in_base
from ..model.equations import SampleSolution
from ..model.params import RobotParams
from ..records import make_record
from ..solvers import SOLVERS, BatchSolveResult, SolveResult, solve, solve_batch, solve_newton
from ..solvers.newton import NewtonSampler
from ..solvers.joint_friction import history_step
from .estimates import Estimate, Estimates, RowEstimate, pack_estimates
from .pairing import ForceStatus, classify_measurement, estimate_measured_forces, latest_at_or_before

__all__ = ["EstimatorSettings", "Counters", "Prepared", "TensionOutcome", "WrenchOutcome", "PairedMeasurement",
           "Estimator", "check_frame_name", "FORCE_REJECTIONS", "ORIENTATION_TIMEOUTS",
           "ORIENTATION_BUFFER", "HISTORY"]

FloatArray = npt.NDArray[np.float64]

#: Orientations kept for pairing (the newest), and solved samples kept for measurements.
ORIENTATION_BUFFER = 256
HISTORY = 1024

#: The rejection of a measurement whose force estimate did not happen.
FORCE_REJECTIONS = {ForceStatus.NO_TENSIONS: Rejection.WRENCH_NO_TENSIONS, ForceStatus.NO_NOISE: Rejection.WRENCH_NO_NOISE,
                    ForceStatus.TOO_FEW: Rejection.WRENCH_TOO_FEW, ForceStatus.NO_FIT: Rejection.WRENCH_NO_FIT,
                    ForceStatus.JOINT_FRICTION: Rejection.WRENCH_JOINT_FRICTION}

#: What a tension message whose orientation is stale gets (the setting orientation_timeout).
ORIENTATION_TIMEOUTS = ("reject", "hold")

_FRAME = re.compile(r"[A-Za-z_/][A-Za-z0-9_/]*")


def check_frame_name(name: str, what: str = "base_frame") -> str:
    """A tf frame name (letters, digits, '_' and '/', not starting with a digit), or InputError."""
    if not isinstance(name, str) or not _FRAME.fullmatch(name):
        raise InputError(f"{what} must be a frame name (letters, digits, '_', '/'), got {name!r}")
    return name


def _non_negative(name: str, value: float, unit: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value >= 0.0):
        raise InputError(f"{name} must be finite and >= 0 {unit}, got {value!r}")


@dataclass(frozen=True)
class EstimatorSettings:
    """What the estimator may be told at run time; validated as a whole (SI). The defaults are the
    node's parameters' (:mod:`snake_statics_core.io.parameters`).

    Attributes
    ----------
    solver : one of SOLVERS.
    tolerance : stopping tolerance (Newton step [rad] or tip step [m]); 0 = the solver's default.
    max_iterations : 0 = the solver's default.
    base_orientation : (4,) q_wb used until the first orientation message.
    imu_rotation : (4,) q_bi, the IMU's mounting: an orientation message's q_wi becomes q_wi q_bi^-1.
    max_orientation_age : [s] older orientations are stale (0 = no limit).
    orientation_timeout : "reject" a tension message whose orientation is stale, or "hold" the last one.
    tension_stddev : [N] per-cable tension noise for the tip covariance.
    gravity_compensation : False = the model without gravity.
    measured_tip_sigma, measured_theta_sigma : [m], [rad] measurement noise (0 = not set).
    max_measurement_age : [s] (0 = no limit).
    cable_names : the cables' names in cable_tensions, in cable order; () = cable_1..cable_N.
    """

    solver: str = default("solver")
    tolerance: float = default("tolerance")
    max_iterations: int = default("max_iterations")
    base_orientation: tuple[float, float, float, float] = default("base_orientation")
    imu_rotation: tuple[float, float, float, float] = default("imu_rotation")
    max_orientation_age: float = default("max_orientation_age")
    orientation_timeout: str = default("orientation_timeout")
    tension_stddev: float = default("tension_stddev")
    gravity_compensation: bool = default("gravity_compensation")
    measured_tip_sigma: float = default("measured_tip_sigma")
    measured_theta_sigma: float = default("measured_theta_sigma")
    max_measurement_age: float = default("max_measurement_age")
    cable_names: tuple[str, ...] = default("cable_names")

    def __post_init__(self) -> None:
        if self.orientation_timeout not in ORIENTATION_TIMEOUTS:
            raise InputError(f"orientation_timeout must be one of {', '.join(ORIENTATION_TIMEOUTS)}, "
                             f"got {self.orientation_timeout!r}")
        if self.solver not in SOLVERS:
            raise InputError(f"solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}")
        if not (isinstance(self.tolerance, (int, float)) and math.isfinite(self.tolerance)
                and 0.0 <= self.tolerance < 1e-3):
            raise InputError(f"tolerance must be in [0, 1e-3) (0 = the solver's default), got {self.tolerance!r}")
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, int) or self.max_iterations < 0:
            raise InputError(f"max_iterations must be an integer >= 0 (0 = the solver's default), "
                             f"got {self.max_iterations!r}")
        names = self.cable_names
        if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) and n and n.strip() == n for n in names):
            raise InputError(f"cable_names must be a list of non-empty names, got {names!r}")
        if len(set(names)) != len(names):
            raise InputError(f"cable_names must not repeat a name, got {list(names)}")
        object.__setattr__(self, "cable_names", tuple(names))
        q = normalize_quaternion(self.base_orientation, name="base_orientation", tolerance=1e-3)
        object.__setattr__(self, "base_orientation", tuple(float(v) for v in q))
        q = normalize_quaternion(self.imu_rotation, name="imu_rotation", tolerance=1e-3)
        object.__setattr__(self, "imu_rotation", tuple(float(v) for v in q))
        for name, unit in (("max_orientation_age", "s"), ("tension_stddev", "N"), ("measured_tip_sigma", "m"),
                           ("measured_theta_sigma", "rad"), ("max_measurement_age", "s")):
            _non_negative(name, getattr(self, name), unit)
        check_range("tension_stddev", self.tension_stddev, NOISE_TENSION, "N")
        for name, bounds, unit in (("measured_tip_sigma", NOISE_LENGTH, "m"), ("measured_theta_sigma", NOISE_ANGLE,
                                                                              "rad")):
            if getattr(self, name):                     # 0 = not set
                check_range(name, getattr(self, name), bounds, unit)

    def solver_options(self) -> dict[str, Any]:
        """Keyword arguments of the chosen solver."""
        out: dict[str, Any] = {"max_iterations": self.max_iterations} if self.max_iterations else {}
        if self.tolerance:
            out["xtol" if self.solver == "newton" else "tol"] = self.tolerance
        return out


class Counters:
    """Counts by fixed key, in total and over the last ``window`` seconds of the caller's clock."""

    def __init__(self, window: float = 10.0) -> None:
        self.window = window
        self.totals: dict[str, int] = {}
        self._recent: deque[tuple[float, str]] = deque()
        self._in_window: dict[str, int] = {}

    def add(self, key: str, now: float) -> None:
        self.totals[key] = self.totals.get(key, 0) + 1
        self._recent.append((now, key))
        self._in_window[key] = self._in_window.get(key, 0) + 1
        self._prune(now)

    def _prune(self, now: float) -> None:
        recent, counts, start = self._recent, self._in_window, now - self.window
        while recent and recent[0][0] < start:
            counts[recent.popleft()[1]] -= 1

    def recent(self, now: float) -> dict[str, int]:
        """Counts of the last ``window`` seconds (kept as they go: no scan of the window)."""
        self._prune(now)
        return {k: v for k, v in self._in_window.items() if v}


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


def _estimated(stamp: int, messages: Sequence[str], i: int, prepared: Prepared, result: SolveResult,
               estimates: Estimates, solve_time: float) -> TensionOutcome:
    """The outcome of a row :meth:`Estimator.estimate` solved (formed when read: its message too)."""
    return TensionOutcome(stamp, None, messages[i], prepared, result, estimates, solve_time)


class _History:
    """The last HISTORY solved samples of the timeline (stamp [ns], calibrated tensions, gravity), oldest first."""

    def __init__(self) -> None:
        self.stamps: deque[int] = deque(maxlen=HISTORY)
        self.tensions: deque[FloatArray] = deque(maxlen=HISTORY)
        self.gravity: deque[FloatArray] = deque(maxlen=HISTORY)

    def add(self, stamp: int, tensions: FloatArray, gravity: FloatArray) -> None:
        self.stamps.append(stamp)
        self.tensions.append(tensions)
        self.gravity.append(gravity)

    def clear(self) -> None:
        self.stamps.clear()
        self.tensions.clear()
        self.gravity.clear()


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
        self._cables = self._cable_names(settings)
        self._cable_list = list(self._cables)          # (the form a message's names compare equal to)
        self._settings = settings
        self._solver_options = settings.solver_options()
        self._sampler = self._sampler_of(settings)
        self.counts = Counters(window)
        self.rejections = Counters(window)
        self._last_stamp = -1
        self._orient_stamps: list[int] = []
        self._orient_values: list[tuple[FloatArray, FloatArray | None]] = []
        self._orientation_seen = False
        self._history = _History()
        self._state: FloatArray | None = None         # the last solved state (used with joint friction)
        self._last: TensionOutcome | None = None
        self._last_estimated: functools.partial[TensionOutcome] | None = None  # the last estimate's, made when read

    # ---- the last outcome ----------------------------------------------------------------
    @property
    def last(self) -> TensionOutcome | None:
        """What the last tension message gave (an estimate, or its rejection); None before the first."""
        if self._last_estimated is not None:           # made when read: the node reads it once a second
            self._last, self._last_estimated = self._last_estimated(), None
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
        self._cables = self._cable_names(new)
        self._cable_list = list(self._cables)
        self._settings = new
        self._solver_options = new.solver_options()
        self._sampler = self._sampler_of(new)

    def _sampler_of(self, settings: EstimatorSettings) -> NewtonSampler | None:
        """The single-sample Newton of :meth:`estimate_message`'s usual way, or None where every message takes
        the general one: another solver, joint friction, or loads without a potential (cable friction, a tip
        moment), whose H is not symmetric (the compiled solve's Cholesky test of stability needs it)."""
        p = self.params
        if settings.solver != "newton" or p.joint_friction > 0.0 or p.mu or any(p.tip_moment):
            return None
        return NewtonSampler(self.params, **settings.solver_options())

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
        self._orient_stamps.insert(i, stamp)
        self._orient_values.insert(i, (q, cov))
        if len(self._orient_stamps) > ORIENTATION_BUFFER:
            del self._orient_stamps[:-ORIENTATION_BUFFER], self._orient_values[:-ORIENTATION_BUFFER]
        self._orientation_seen = True
        return None

    def _pair(self, stamp: int) -> tuple[FloatArray, FloatArray | None, float | None, bool]:
        """(q_wb, its covariance or None, its age [s] or None, held) for tensions stamped ``stamp``."""
        max_age = self._settings.max_orientation_age
        latest = latest_at_or_before(self._orient_stamps, stamp, max_age)
        if latest.stale and self._settings.orientation_timeout == "hold":
            held = latest_at_or_before(self._orient_stamps, stamp, 0.0)
            assert held.index is not None
            q, cov = self._orient_values[held.index]
            return q, cov, held.age, True
        if latest.stale:
            raise RejectedInput(Rejection.ORIENTATION_STALE, f"base_orientation is stale: the latest before the "
                                                             f"tensions is older than max_orientation_age {max_age:g} "
                                                             f"s; got {latest.age:.3f} s")
        if latest.index is None:
            if self._orientation_seen:
                raise RejectedInput(Rejection.ORIENTATION_MISSING,
                                    "base_orientation: orientations have arrived, but none stamped at or before "
                                    "the tensions")
            return np.asarray(self._settings.base_orientation), None, None, False
        q, cov = self._orient_values[latest.index]
        return q, cov, latest.age, False

    # ---- tensions ------------------------------------------------------------------------
    def prepare(self, msg: Any, now: float | None = None) -> Prepared | TensionOutcome:
        """Validate a ``cable_tensions`` message, apply the time policy and pair it (no solve).

        Returns :class:`Prepared`, or the rejecting :class:`TensionOutcome`.
        """
        now = self._now(now)
        self.counts.add("tensions", now)
        stamp = None
        try:
            stamp, tensions = tensions_from_message(msg, self._cable_list)
            if stamp == self._last_stamp:
                raise RejectedInput(Rejection.DUPLICATE_STAMP, "cable_tensions: the same stamp as the previous "
                                                               "tension message")
            reset = stamp < self._last_stamp
            if reset:                                   # time went back: a new timeline (see estimate)
                self.counts.add("time_jumps", now)
            self._last_stamp = stamp
            q, q_cov, age, held = self._pair(stamp)
            if held:
                self.counts.add("orientation_held", now)
        except RejectedInput as err:
            self.reject(err.reason, now)
            out = TensionOutcome(stamp, err.reason, str(err))
            self.last = out
            return out
        load = load_of(self.params, tensions, q, gravity=self._settings.gravity_compensation)   # checked
        return make_record(Prepared, {"stamp": stamp, "tensions": tensions, "orientation": q,
                                      "orientation_covariance": q_cov, "orientation_age": age, "load": load,
                                      "reset": reset, "orientation_held": held})

    def estimate(self, prepared: Sequence[Prepared], now: float | Sequence[float] | None = None, *,
                 covariance: bool = True, compliance: bool = False) -> Estimates:
        """Solve prepared samples, in order, and build their estimates: one row (the node) or a chunk (the replay).

        Every sample is solved from the cold start (see the policy), one alone or several batched; with
        joint friction (``joint_friction`` > 0) each is reached from the state before it (the state is
        kept here, and starts at rest again where time went back). The rows' counters and the solved-sample
        history (cleared where time went back) are kept here. ``now`` [s] is one time for every row or one
        per row; ``covariance`` and ``compliance`` False leave those None (the node, when nobody
        subscribes to them).
        """
        n = len(prepared)
        one_time = now is None or isinstance(now, (float, int)) or np.ndim(now) == 0    # (a float first: the node's)
        times = [self._now(now)] * n if one_time else [float(v) for v in now]
        t0 = time.perf_counter()
        single, one, frames, shape = None, None, None, None     # one: the single row's chain, frames: the rows'
        if n == 1:
            single = self._solve_one(prepared[0], terms=covariance)
            results = BatchSolveResult.of(single)
            one = single.frames if single.converged else None   # the solver's own chain at its answer
            if single.converged and single.shape is not None:   # and its backbone, with the orientations
                shape = (single.shape[0][None], single.shape[1][None])
            if one is not None and (compliance or shape is None):   # (the row's frames: only where read)
                frames = one.batch_of_one()
        elif self.params.joint_friction > 0.0:              # a history: each from the state before it, in order
            results = BatchSolveResult.of_many([self._solve_one(p, terms=False) for p in prepared],
                                               self._settings.solver)
        else:
            T = np.array([p.load.tensions for p in prepared]).reshape(n, self.params.n_cables)
            G = np.array([p.load.gravity for p in prepared]).reshape(n, 3)
            cfg = self._settings
            results = solve_batch(self.params, T, G, solver=cfg.solver, **cfg.solver_options())
        solve_time = time.perf_counter() - t0
        ok = (np.arange(1) if single.converged else np.arange(0)) if single is not None \
            else np.flatnonzero(results.converged)
        if frames is None and (shape is None or compliance):
            frames = chain_frames(self.params, results.theta[ok])
        cov = comp = None
        if covariance and ok.size == 1:
            i = int(ok[0])
            cov = self._covariance_one(prepared[i], results.theta[i], single)
        elif covariance and ok.size:                       # every row at once (a chunk of the replay)
            rows = [prepared[i] for i in ok]
            q_cov = np.array([np.zeros((3, 3)) if p.orientation_covariance is None else p.orientation_covariance
                              for p in rows])
            load = Load(np.array([p.load.tensions for p in rows]), np.array([p.load.gravity for p in rows]),
                        self.params.mu)
            cov = tip_covariance(self.params, load, results.theta[ok], np.array([p.orientation for p in rows]),
                                 tension_stddev=self._settings.tension_stddev, orientation_covariance=q_cov,
                                 frames=frames)
        if compliance and ok.size:
            T = np.array([prepared[i].load.tensions for i in ok])
            G = np.array([prepared[i].load.gravity for i in ok])
            comp = tip_compliance(self.params, Load(T, G, self.params.mu), results.theta[ok], frames=frames)
        out = pack_estimates(self.params, [p.stamp for p in prepared], results, frames, tip_covariance=cov,
                             compliance=comp, solve_time=solve_time, shape=shape)
        for i, p in enumerate(prepared):                   # in order: the history follows the timeline
            if p.reset:
                self._history.clear()
            if out.converged[i]:
                self._history.add(p.stamp, p.load.tensions, p.load.gravity)
                self.counts.add("estimated", times[i])
            else:                                          # none, or the solver failed (not counted as none)
                self.reject(Rejection.SOLVER_FAILED if results.failed[i] else Rejection.NO_EQUILIBRIUM, times[i])
        last = n - 1
        result = single if single is not None else results.sample(last)
        if out.converged[last]:
            self._last_estimated = functools.partial(_estimated, prepared[last].stamp, results.messages, last,
                                                     prepared[last], result, out, solve_time)
        else:
            failed = bool(results.failed[last])
            self.last = TensionOutcome(prepared[last].stamp, Rejection.SOLVER_FAILED if failed else
                                       Rejection.NO_EQUILIBRIUM,
                                       f"{'the solver failed' if failed else 'no equilibrium'} for tensions "
                                       f"{prepared[last].tensions.tolist()} N: {results.messages[last]}",
                                       prepared[last], result, solve_time=solve_time)
        return out

    def _covariance_one(self, prepared: Prepared, theta: FloatArray, single: SolveResult | None) -> FloatArray:
        """The tip pose's covariance (1, 6, 6) of one solved sample; ``single``, its own solve's result, gives
        the equations' terms, H and chain at its answer (None: formed here)."""
        t = None if single is None else single.terms
        return tip_covariance(self.params, prepared.load, theta, prepared.orientation,
                              tension_stddev=self._settings.tension_stddev,
                              orientation_covariance=prepared.orientation_covariance,
                              frames=None if single is None else single.frames, terms=t,
                              jacobian=None if t is None else single.jacobian)[None]

    def estimate_message(self, msg: Any, now: float | None = None, *, covariance: bool = True,
                         compliance: bool = False) -> RowEstimate | TensionOutcome:
        """:meth:`prepare` and :meth:`estimate` one ``cable_tensions`` message (the live node's step): its
        outputs, or the rejecting :class:`TensionOutcome` (``no_equilibrium`` too). :attr:`last` is its
        outcome either way.

        The usual message, solved with Newton's method (loads with a potential, no joint friction) and
        converged at once to a stable equilibrium, takes a shorter way to the same result: the compiled solve alone
        (:class:`~snake_statics_core.solvers.newton.NewtonSampler`), without the batch of one
        :meth:`estimate` packs (formed when :attr:`last` is read). Every other message, from the same
        :meth:`prepare`, is :meth:`estimate`'s (the compiled solve then runs again: a sample it did not finish
        is rare). The two ways give the same bits, counters and history (tests/test_estimator_paths.py).
        """
        now = self._now(now)
        t0 = time.perf_counter()
        prepared = self.prepare(msg, now)
        t1 = time.perf_counter()
        if isinstance(prepared, TensionOutcome):
            return prepared
        sampler = self._sampler
        load = prepared.load
        sol = None
        if sampler is not None and not prepared.reset:
            sol = sampler.first(load.tensions, load.gravity)
        t2 = time.perf_counter()
        if sol is None:                                 # the general way (this sample, or this estimator)
            batch = self.estimate([prepared], now, covariance=covariance, compliance=compliance)
            if not batch.converged[0]:
                out = self.last
                assert out is not None
                return out
            t3 = time.perf_counter()
            return RowEstimate(prepared.stamp, batch.theta, batch.backbone, batch.path_orientations,
                               batch.tip_covariance, batch.compliance, t1 - t0, batch.solve_time,
                               t3 - t1 - batch.solve_time)
        solve_time = t2 - t1
        # as estimate: the solver's terms where the covariance reads them, its chain (or the chain) for the compliance
        result = sampler.result(sol, terms=covariance) if covariance or compliance else None
        theta = sol.theta[None]
        cov = None if not covariance else self._covariance_one(prepared, sol.theta, result)
        comp = None
        if compliance:
            assert result is not None
            one = result.frames
            frames = chain_frames(self.params, theta) if one is None else one.batch_of_one()
            comp = tip_compliance(self.params, Load(load.tensions[None], load.gravity[None], self.params.mu), theta,
                                  frames=frames)
        backbone, path_q = sol.shape()
        self._history.add(prepared.stamp, load.tensions, load.gravity)
        self.counts.add("estimated", now)
        self._state = None
        self._last_estimated = functools.partial(self._estimated_one, sampler, prepared, sol, result, cov, comp,
                                                 solve_time)
        return RowEstimate(prepared.stamp, theta, backbone[None], path_q[None], cov, comp, t1 - t0, solve_time,
                           time.perf_counter() - t2)

    @staticmethod
    def _estimated_one(sampler: NewtonSampler, prepared: Prepared, sol: SampleSolution, result: SolveResult | None,
                       cov: FloatArray | None, comp: FloatArray | None, solve_time: float) -> TensionOutcome:
        """The outcome of a message :meth:`estimate_message` solved the usual way: what :meth:`estimate`
        would have left (formed when :attr:`last` is read, by the sampler that solved it, whatever the
        settings are by then; ``result`` None: without the solver's terms)."""
        if result is None:
            result = sampler.result(sol, terms=False)
        backbone, path_q = sol.shape()
        estimates = pack_estimates(sampler.params, [prepared.stamp], BatchSolveResult.of(result), None,
                                   tip_covariance=cov, compliance=comp, solve_time=solve_time,
                                   shape=(backbone[None], path_q[None]))
        return TensionOutcome(prepared.stamp, None, result.message, prepared, result, estimates, solve_time)

    def _solve_one(self, prepared: Prepared, *, terms: bool = True) -> SolveResult:
        """Solve one sample from the cold start (with joint friction: from the state before it); ``terms``
        False: Newton need not return its equations' terms (the covariance reads them; with joint friction
        they are those of the frictionless model at the state)."""
        cfg = self._settings
        tau_c = self.params.joint_friction
        if prepared.reset:                                 # time went back: the robot starts at rest again
            self._state = None
        if tau_c > 0.0:                                    # joint friction: from the state before (hysteresis),
                                                           # or at rest (the first, or after a time jump)
            res = history_step(self.params, prepared.load, self._state, tau_c, solver=cfg.solver,
                               **self._solver_options)
        elif cfg.solver == "newton":
            res = solve_newton(self.params, prepared.load, terms=terms, **self._solver_options)
        else:
            res = solve(self.params, prepared.load, solver=cfg.solver, **self._solver_options)
        self._state = res.theta.copy() if res.converged and tau_c > 0.0 else None   # (read only then)
        return res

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
        status, i = classify_measurement(stamp, tip, theta, np.array(h.stamps, dtype=np.int64),
                                         n_joints=self.params.n_joints, sigma_tip=cfg.measured_tip_sigma,
                                         sigma_theta=cfg.measured_theta_sigma, max_age=cfg.max_measurement_age)
        if status is not None:
            return self._wrench_rejected(stamp, status, now)
        return PairedMeasurement(stamp, tip, theta, h.tensions[i], h.gravity[i])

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
                                          sigma_theta=cfg.measured_theta_sigma, solver=cfg.solver)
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
        return WrenchOutcome(stamp, reason, f"estimated_tip_wrench: {status.value}")

"""The tension command: a ``tip_target`` message in, the tensions that put the tip there out (the node's inverse).

One object per robot, beside the :class:`~snake_statics_core.app.estimator.Estimator` (which it does not touch):
it converts and checks a target message, solves the inverse (:mod:`snake_statics_core.analysis.inverse`) under
the gravity of the latest base orientation the estimator holds, warm from the previous target's answer, and
returns a typed outcome; it keeps the warm start, a workspace sample for cold starts (per gravity) and the
counters. Nothing here imports ROS.

Policies (docs/CONVENTIONS.md, "Inverse statics"): a target not in the outputs' frame is rejected
(``target_frame_id``) like a measured tip; a target no tensions in range reach is answered with the closest
reachable tip (``reachable`` false, counted as ``unreachable``); an ill-conditioned answer (next to a fold, a branch's
edge or a joint limit: the commanded tensions, off by their precision, put the tip elsewhere or nowhere) is commanded and says so in its message; where
no tensions in range are as stiff as
``max_compliance`` asks, nothing is commanded (``target_no_stiffness``); where the inverse is not defined (joint
friction) every target is rejected (``target_undefined``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..analysis.inverse import (COMMAND_PRECISION, InverseOptions, InverseProblem, InverseResult, InverseStatus,
                                WorkspaceSample, inverse_problem, solve_inverse, workspace_sample)
from ..errors import CommandRejection, InputError, RejectedInput
from ..io.conversions import tip_target_from_message
from ..io.parameters import default
from ..model.params import RobotParams
from .estimator import Counters

__all__ = ["CommandSettings", "CommandOutcome", "TensionCommander", "COMMAND_COUNTS"]

FloatArray = npt.NDArray[np.float64]

#: The commander's counters (besides the rejections, by :class:`CommandRejection`): targets solved, commanded,
#: unreachable (the closest tip commanded), not_minimum (commanded, but its KKT conditions do not hold: see
#: :meth:`~snake_statics_core.analysis.inverse.KKT.not_a_minimum`) and skipped (a newer target was waiting: the
#: node's latest-wins).
COMMAND_COUNTS = ("targets", "commanded", "unreachable", "not_minimum", "skipped")


@dataclass(frozen=True)
class CommandSettings:
    """What the tension command may be told at run time (the node's ``command_*`` parameters).

    ``tension_range`` (low, high) [N] of the commanded tensions; ``max_compliance`` [m/N], 0 = no bound.
    """

    tension_range: tuple[float, float] = default("command_tension_range")
    max_compliance: float = default("command_max_compliance")

    def __post_init__(self) -> None:
        try:
            values = tuple(float(v) for v in self.tension_range)
        except (TypeError, ValueError):
            raise InputError(f"command_tension_range must be two numbers [MIN, MAX] N, got {self.tension_range!r}") \
                from None
        if len(values) != 2:
            raise InputError(f"command_tension_range must be two numbers [MIN, MAX] N, got {list(values)}")
        object.__setattr__(self, "tension_range", values)
        c = self.max_compliance
        if isinstance(c, bool) or not isinstance(c, (int, float)) or not (math.isfinite(c) and c >= 0.0):
            raise InputError(f"command_max_compliance must be finite and >= 0 m/N (0 = no bound), got {c!r}")
        try:
            self.options()
        except InputError as err:
            raise InputError(f"command_tension_range: {err}") from None

    def options(self) -> InverseOptions:
        """The inverse's options (gravity as given: the estimator's, which follows gravity_compensation)."""
        return InverseOptions(tension_range=self.tension_range, max_compliance=self.max_compliance or None)


@dataclass(frozen=True)
class CommandOutcome:
    """What one target gave: the answer, or the rejection and why (``message`` is for people)."""

    stamp: int | None
    rejection: CommandRejection | None
    message: str
    result: InverseResult | None = None
    solve_time: float = 0.0

    @property
    def ok(self) -> bool:
        return self.result is not None


class TensionCommander:
    """The tension command of one robot; see the module notes.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> from snake_statics_core.model import paper_data
    >>> cmd = TensionCommander(paper_data.experiment_robot())
    >>> msg = NS(header=NS(stamp=NS(sec=1, nanosec=0), frame_id="base_link"), point=NS(x=-0.082, y=0.0, z=0.1292))
    >>> out = cmd.target_message(msg, np.array([0.0, 0.0, -9.8]), now=0.0)
    >>> out.result.reachable, round(float(out.result.tensions.sum()), 3)
    (True, 11.704)
    """

    def __init__(self, params: RobotParams, settings: CommandSettings = CommandSettings(), *, frame: str = "base_link",
                 window: float = 10.0) -> None:
        self.params = params
        self.frame = frame
        self.counts = Counters(window)
        self.rejections = Counters(window)
        self._settings = settings
        self._options = settings.options()
        self._problems: dict[bytes, InverseProblem] = {}
        self._sample: WorkspaceSample | None = None
        self._start: InverseResult | None = None
        self.last: CommandOutcome | None = None

    @property
    def settings(self) -> CommandSettings:
        return self._settings

    @settings.setter
    def settings(self, new: CommandSettings) -> None:
        """New settings: the warm start, the problems and the sample are formed again."""
        if new != self._settings:
            self._settings, self._options = new, new.options()
            self.reset()

    def reset(self) -> None:
        """Forget the warm start, the problems and the workspace sample (the counters stay)."""
        self._problems.clear()
        self._sample = None
        self._start = None

    def prepare(self, gravity: FloatArray) -> None:
        """Form the problem and the workspace sample of ``gravity`` now (the node at start-up), not on the first
        target; where the inverse is not defined, nothing (each target is then rejected, saying why)."""
        try:
            prob = self._problem(np.asarray(gravity, dtype=float))
        except InputError:
            return
        if self._sample is None or not self._sample.fits(prob):
            self._sample = workspace_sample(prob)

    def _problem(self, gravity: FloatArray) -> InverseProblem:
        key = gravity.tobytes()
        prob = self._problems.get(key)
        if prob is None:
            prob = inverse_problem(self.params, None, self._options, gravity=gravity)
            if len(self._problems) >= 64:                 # an IMU that moves: keep the newest few
                self._problems.clear()
            self._problems[key] = prob
        return prob

    def _rejected(self, stamp: int | None, reason: CommandRejection, message: str, now: float) -> CommandOutcome:
        self.rejections.add(reason.value, now)
        out = CommandOutcome(stamp, reason, message)
        self.last = out
        return out

    def target_message(self, msg: Any, gravity: FloatArray, now: float | None = None) -> CommandOutcome:
        """The answer for a ``tip_target`` PointStamped under ``gravity`` (3,) [m/s^2] in base_link (the
        estimator's :meth:`~snake_statics_core.app.estimator.Estimator.latest_gravity`)."""
        now = time.monotonic() if now is None else now
        self.counts.add("targets", now)
        try:
            stamp, target = tip_target_from_message(msg, self.frame)
        except RejectedInput as err:
            return self._rejected(None, err.reason, str(err), now)          # type: ignore[arg-type]
        return self.target(stamp, target, gravity, now)

    def target(self, stamp: int, target: FloatArray, gravity: FloatArray, now: float | None = None) -> CommandOutcome:
        """The answer for a converted target (3,) [m] stamped ``stamp`` [ns]."""
        now = time.monotonic() if now is None else now
        t0 = time.perf_counter()
        try:
            prob = self._problem(np.asarray(gravity, dtype=float))
        except InputError as err:
            return self._rejected(stamp, CommandRejection.TARGET_UNDEFINED, f"tip_target: {err}", now)
        if self._start is None and (self._sample is None or not self._sample.fits(prob)):
            self._sample = workspace_sample(prob)
        result = solve_inverse(prob, target, start=self._start, sample=self._sample)
        elapsed = time.perf_counter() - t0
        if result.status is InverseStatus.NO_STIFFNESS:
            self._start = None
            return self._rejected(stamp, CommandRejection.TARGET_NO_STIFFNESS,
                                  f"tip_target: no tensions within command_tension_range make the tip as stiff as "
                                  f"command_max_compliance {self._settings.max_compliance:g} m/N (the stiffest "
                                  f"found: {result.largest_compliance:.4g} m/N)", now)
        self._start = result
        self.counts.add("commanded", now)
        if not result.reachable:
            self.counts.add("unreachable", now)
            message = f"tip_target unreachable: the closest tip is {result.distance:.4g} m away"
        else:
            message = "reached"
        if result.ill_conditioned:
            message += (f"; ill-conditioned: tensions off by {COMMAND_PRECISION:g} of their value move the tip "
                        f"{result.precision_displacement:.4g} m (next to a fold of the equilibria, the edge of "
                        f"their branch or a joint limit)")
        not_minimum = None if result.kkt is None else result.kkt.not_a_minimum()
        if not_minimum is not None:
            self.counts.add("not_minimum", now)
            message += f"; {not_minimum}"
        out = CommandOutcome(stamp, None, message, result, elapsed)
        self.last = out
        return out

"""Pairing by stamp, the estimator's policy (docs/CONVENTIONS.md, "Estimator policies").

One rule serves both pairings: the latest sample stamped at or before a
message, no more than a maximum age older (:func:`latest_at_or_before`). A
tension message pairs with the latest base orientation; a measurement with
the latest solved tension sample of the current timeline, whose force
estimate it then asks for (:func:`classify_measurement`,
:func:`estimate_measured_forces`).
"""

from __future__ import annotations

import bisect
import enum
import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np
import numpy.typing as npt

from ..analysis.force_estimation import estimate_tip_forces, measured_counts
from ..model.params import RobotParams
from ..solvers import DEFAULT_OPTIONS, SolverOptions

__all__ = ["Latest", "latest_at_or_before", "ForceStatus", "MeasuredForce", "classify_measurement",
           "estimate_measured_forces"]

FloatArray = npt.NDArray[np.float64]


class Latest(NamedTuple):
    """The latest sample at or before a stamp: its ``index`` (None where there is none, or it is older than
    the maximum age) and its ``age`` [s] (None where there is none)."""

    index: int | None
    age: float | None

    @property
    def stale(self) -> bool:
        """There is one, but it is older than the maximum age."""
        return self.index is None and self.age is not None


def latest_at_or_before(stamps: Sequence[int] | npt.NDArray[np.int64], stamp_ns: int, max_age: float) -> Latest:
    """The latest of the sorted ``stamps`` [ns] at or before ``stamp_ns``, at most ``max_age`` [s] older
    (0 = no limit).

    Examples
    --------
    >>> latest_at_or_before([10, 20, 30], 25, 0.0)
    Latest(index=1, age=5e-09)
    >>> latest_at_or_before([10, 20, 30], 25, 1e-9).stale
    True
    """
    if isinstance(stamps, list):                       # the estimator's buffers (sorted lists of int)
        i = bisect.bisect_right(stamps, stamp_ns)
    else:
        i = int(np.searchsorted(np.asarray(stamps, dtype=np.int64), stamp_ns, side="right"))
    if i == 0:
        return Latest(None, None)
    age = (int(stamp_ns) - int(stamps[i - 1])) * 1e-9
    return Latest(None if max_age > 0.0 and age > max_age else i - 1, age)


class ForceStatus(enum.Enum):
    """Outcome of the force estimate of one measurement message (node and replay alike)."""

    ESTIMATED = "estimated"                    #: force and covariance computed
    NO_TENSIONS = "no_tensions"                #: no solved tension sample at or before it, within the age
    NO_NOISE = "no_noise"                      #: the noise of its channel is not set
    TOO_FEW = "too_few_values"                 #: fewer than 3 measured values
    NO_FIT = "no_fit"                          #: the estimate did not converge (no equilibrium, no fit)
    JOINT_FRICTION = "joint_friction"          #: the robot has joint friction, which the estimate does not model

    @property
    def why(self) -> str:
        """The outcome in words, for people (with what to set, where a setting is missing)."""
        return _WHY[self]


_WHY = {ForceStatus.ESTIMATED: "force and covariance estimated",
        ForceStatus.NO_TENSIONS: "no solved tension sample at or before its stamp within max_measurement_age",
        ForceStatus.NO_NOISE: "the noise of its channel is not set (measured_tip_sigma, measured_theta_sigma)",
        ForceStatus.TOO_FEW: "fewer than 3 measured values",
        ForceStatus.NO_FIT: "the estimate did not converge (no equilibrium, no fit)",
        ForceStatus.JOINT_FRICTION: "the robot has joint friction, which the force estimate does not model"}


@dataclass(frozen=True)
class MeasuredForce:
    """The force estimate of one measurement: its stamp [ns], status, force (3,) [N], covariance (3, 3) [N^2]."""

    stamp: int
    status: ForceStatus
    force: FloatArray | None = None
    covariance: FloatArray | None = None
    chi2: float = math.nan
    dof: int = 0


def classify_measurement(stamp: int, tip: FloatArray | None, theta: FloatArray | None,
                         sample_stamps: npt.NDArray[np.int64], *, n_joints: int, sigma_tip: float | None,
                         sigma_theta: float | None, max_age: float) -> tuple[ForceStatus | None, int]:
    """Whether a measurement can be estimated, and the index of its sample in ``sample_stamps``.

    Returns (None, index) when it can, else (the status, -1): fewer than 3
    values, the noise of its channel not set (None or 0), or no sample at or
    before its stamp within ``max_age`` [s] (0 = no limit).
    """
    tip_v = np.full(3, np.nan) if tip is None else np.asarray(tip, dtype=float)
    th_v = np.full(n_joints, np.nan) if theta is None else np.asarray(theta, dtype=float)
    if measured_counts(tip_v[None], th_v[None])[0] < 3:
        return ForceStatus.TOO_FEW, -1
    if (tip is not None and not sigma_tip) or (np.isfinite(th_v).any() and not sigma_theta):
        return ForceStatus.NO_NOISE, -1
    i = latest_at_or_before(sample_stamps, int(stamp), max_age).index
    if i is None:
        return ForceStatus.NO_TENSIONS, -1
    return None, i


def estimate_measured_forces(params: RobotParams, sample_tensions: npt.ArrayLike, sample_gravity: npt.ArrayLike,
                             measurements: list[tuple[int, FloatArray | None, FloatArray | None]], *,
                             sigma_tip: float | None, sigma_theta: float | None,
                             options: SolverOptions = DEFAULT_OPTIONS) -> list[MeasuredForce]:
    """The tip force of measurements already paired (see :func:`classify_measurement`), in one batch.

    ``sample_tensions`` (k, n_cables) [N] and ``sample_gravity`` (k, 3) [m/s^2] are
    each measurement's paired sample; ``measurements`` (stamp [ns], tip (3,) [m]
    or None, theta (n_joints,) [rad] or None). Each message is estimated on its
    own (a tip and angles stamped alike give two estimates), as the live node
    does when they arrive.
    """
    nj = params.n_joints
    if not measurements:
        return []
    T = np.asarray(sample_tensions, dtype=float).reshape(len(measurements), params.n_cables)
    g = np.asarray(sample_gravity, dtype=float).reshape(len(measurements), 3)
    tips = np.array([np.full(3, np.nan) if tip is None else tip for _, tip, _ in measurements], dtype=float)
    thetas = np.array([np.full(nj, np.nan) if th is None else th for _, _, th in measurements], dtype=float)
    est = estimate_tip_forces(params, T, g, tips, thetas, sigma_tip=sigma_tip or None,
                              sigma_theta=sigma_theta or None, options=options)
    return [MeasuredForce(int(stamp), ForceStatus.ESTIMATED, est.force[k], est.covariance[k], float(est.chi2[k]),
                          int(est.dof[k])) if est.converged[k] else MeasuredForce(int(stamp), ForceStatus.NO_FIT)
            for k, (stamp, _, _) in enumerate(measurements)]

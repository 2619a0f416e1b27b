"""What the estimator publishes: estimates of tension samples, one row per sample (SI, base_link).

:class:`Estimates` is a batch (one row for the live node, chunks for the
replay); :class:`Estimate` is one row of it, what the output messages of one
tension message carry. :mod:`snake_statics_core.io` turns both into bytes or
messages and nothing else.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from ..io.conversions import joint_names
from ..model.params import RobotParams
from ..records import make_record
from ..solvers import BatchSolveResult

__all__ = ["Estimate", "Estimates", "RowEstimate", "pack_estimates"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class _Shape:
    """The shape of the robot an estimate publishes (one row, or rows = samples as leading dimension).

    joint_names : tuple of str; theta : (n_joints,) [rad]; backbone : (n_links + 2, 3) [m] base origin, link
    centres, tip; path_orientations : (n_links + 2, 4) the backbone's poses: the base's (identity), the links',
    the tip's; tip_covariance : (6, 6) or None (not computed); compliance : (3, 3) [m/N] tip compliance, or None.
    Read off them (views, made when read): tip_position (3,) [m], tip_orientation (4,) (x, y, z, w),
    link_positions (n_links, 3) [m], link_orientations (n_links, 4).
    """

    joint_names: tuple[str, ...]
    theta: FloatArray
    backbone: FloatArray
    path_orientations: FloatArray
    tip_covariance: FloatArray | None = None
    compliance: FloatArray | None = None

    @property
    def tip_position(self) -> FloatArray:
        return self.backbone[..., -1, :]

    @property
    def tip_orientation(self) -> FloatArray:
        return self.path_orientations[..., -1, :]

    @property
    def link_positions(self) -> FloatArray:
        return self.backbone[..., 1:-1, :]

    @property
    def link_orientations(self) -> FloatArray:
        return self.path_orientations[..., 1:-1, :]


@dataclass(frozen=True, kw_only=True)
class Estimate(_Shape):
    """Everything the estimator publishes for one tension message, in base_link (the fields of the shape,
    one row), and ``stamp_ns``, the header stamp of the tension message [ns]."""

    stamp_ns: int


@dataclass(frozen=True, kw_only=True)
class Estimates(_Shape):
    """The estimates of a sequence of tension samples: the fields of the shape with rows = samples, NaN
    where ``converged`` is False.

    Attributes (beyond the shape's)
    ----------
    stamps : (n,) [ns]; converged, unstable : (n,) bool;
    solve : the solver's outcome of every row (iterations, residual, messages);
    solve_time : [s] spent solving the batch.
    """

    stamps: npt.NDArray[np.int64]
    converged: npt.NDArray[np.bool_]
    unstable: npt.NDArray[np.bool_]
    solve: BatchSolveResult
    solve_time: float = 0.0

    def __len__(self) -> int:
        return int(len(self.stamps))

    def row(self, i: int) -> Estimate:
        """Row ``i`` as an :class:`Estimate` (a row that converged)."""
        shape = {f.name: getattr(self, f.name) for f in fields(_Shape)}
        return Estimate(stamp_ns=int(self.stamps[i]), **{k: v if k == "joint_names" or v is None else v[i]
                                                          for k, v in shape.items()})


class RowEstimate(NamedTuple):
    """One tension message's estimate as the live node publishes it: the arrays of a batch of one (what
    :class:`~snake_statics_core.io.cdr.OutputEncoder` encodes), and where its time went.

    stamp [ns]; theta (1, n_joints) [rad]; backbone (1, n_links + 2, 3) [m]; path_orientations
    (1, n_links + 2, 4); tip_covariance (1, 6, 6) or None (not computed); compliance (1, 3, 3) [m/N] or None;
    prepare_time, solve_time, rest_time [s]: validation and pairing, the solve, the covariance, compliance and
    bookkeeping. The whole :class:`Estimates` of it is the estimator's ``last`` (formed when read).
    """

    stamp: int
    theta: FloatArray
    backbone: FloatArray
    path_orientations: FloatArray
    tip_covariance: FloatArray | None
    compliance: FloatArray | None
    prepare_time: float
    solve_time: float
    rest_time: float

    def estimate(self) -> Estimate:
        """This row as an :class:`Estimate` (what its output messages carry)."""
        return Estimate(stamp_ns=self.stamp, joint_names=_joint_names(self.theta.shape[1]), theta=self.theta[0],
                        backbone=self.backbone[0], path_orientations=self.path_orientations[0],
                        tip_covariance=None if self.tip_covariance is None else self.tip_covariance[0],
                        compliance=None if self.compliance is None else self.compliance[0])


@functools.lru_cache(maxsize=16)
def _joint_names(n_joints: int) -> tuple[str, ...]:
    return tuple(joint_names(n_joints))


def pack_estimates(params: RobotParams, stamps: npt.ArrayLike, solve: BatchSolveResult,
                   shape: tuple[FloatArray, FloatArray] | None, *, tip_covariance: FloatArray | None = None,
                   compliance: FloatArray | None = None, solve_time: float = 0.0) -> Estimates:
    """The estimates of a solved batch; ``shape`` is the backbone (k, n_links + 2, 3) and its orientations
    (k, n_links + 2, 4) at the converged rows' angles, in order, as the engine formed them (None where none
    converged), and ``tip_covariance`` (k, 6, 6), ``compliance`` (k, 3, 3) are theirs (None = not computed)."""
    converged = np.asarray(solve.converged)
    n, nl = len(converged), params.n_links
    every = bool(converged[0]) if n == 1 else bool(converged.all())      # (one row: no numpy reduction)
    ok = None if every else np.flatnonzero(converged)   # None: every row (the node's one row)
    if shape is None:
        backbone, path_q = np.empty((0, nl + 2, 3)), np.empty((0, nl + 2, 4))
    else:
        backbone, path_q = shape
    theta = solve.theta if ok is None else solve.theta[ok]
    stamps = np.asarray(stamps, dtype=np.int64)
    unstable = solve.unstable if every else np.asarray(solve.unstable) & converged
    if ok is None:                                  # every row: the arrays as they are (the node's one row)
        return make_record(Estimates, {
            "stamps": stamps, "joint_names": _joint_names(params.n_joints), "converged": converged,
            "unstable": unstable, "theta": theta, "backbone": backbone, "path_orientations": path_q, "solve": solve,
            "solve_time": solve_time, "tip_covariance": tip_covariance, "compliance": compliance})

    def spread(values: FloatArray, shape: tuple[int, ...]) -> FloatArray:      # NaN where a row did not converge
        out = np.full((n,) + shape, np.nan)
        out[ok] = values
        return out

    return Estimates(
        stamps=stamps, joint_names=_joint_names(params.n_joints), converged=converged, unstable=unstable,
        theta=spread(theta, (params.n_joints,)), backbone=spread(backbone, (nl + 2, 3)),
        path_orientations=spread(path_q, (nl + 2, 4)), solve=solve, solve_time=solve_time,
        tip_covariance=None if tip_covariance is None else spread(tip_covariance, (6, 6)),
        compliance=None if compliance is None else spread(compliance, (3, 3)))

"""What the estimator publishes: estimates of tension samples, one row per sample (SI, base_link).

:class:`Estimates` is a batch (one row for the live node, chunks for the
replay); :class:`Estimate` is one row of it, what the output messages of one
tension message carry. :mod:`snake_statics_core.io` turns both into bytes or
messages and nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..io.conversions import joint_names
from ..model.geometry import matrix_to_quaternion
from ..model.kinematics import ChainFrames
from ..model.params import RobotParams
from ..solvers import BatchSolveResult

__all__ = ["Estimate", "Estimates", "pack_estimates"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Estimate:
    """Everything the estimator publishes for one tension message, as arrays.

    Attributes
    ----------
    stamp_ns : int  header stamp of the tension message [ns].
    joint_names : tuple of str
    theta : (n_joints,) [rad]
    tip_position : (3,) [m]; tip_orientation : (4,) (x, y, z, w); base_link.
    backbone : (n_links + 2, 3) [m] base origin, link centres, tip.
    link_positions : (n_links, 3) [m]; link_orientations : (n_links, 4).
    path_orientations : (n_links + 2, 4) the backbone's poses: the base's (identity), the links', the tip's.
    tip_covariance : (6, 6) or None.
    compliance : (3, 3) [m/N] tip compliance, or None (not computed).
    """

    stamp_ns: int
    joint_names: tuple[str, ...]
    theta: FloatArray
    tip_position: FloatArray
    tip_orientation: FloatArray
    backbone: FloatArray
    link_positions: FloatArray
    link_orientations: FloatArray
    path_orientations: FloatArray
    tip_covariance: FloatArray | None = None
    compliance: FloatArray | None = None


@dataclass(frozen=True)
class Estimates:
    """The estimates of a sequence of tension samples; rows = samples, NaN where ``converged`` is False.

    Attributes
    ----------
    stamps : (n,) [ns]; converged, unstable : (n,) bool; theta : (n, n_joints) [rad];
    tip_position (n, 3) [m], tip_orientation (n, 4), backbone (n, n_links + 2, 3) [m],
    link_positions (n, n_links, 3) [m], link_orientations (n, n_links, 4),
    path_orientations (n, n_links + 2, 4): as in :class:`Estimate`;
    tip_covariance : (n, 6, 6) or None; compliance : (n, 3, 3) [m/N] or None (not asked for);
    solve : the solver's outcome of every row (iterations, residual, messages);
    solve_time : [s] spent solving the batch.
    """

    stamps: npt.NDArray[np.int64]
    joint_names: tuple[str, ...]
    converged: npt.NDArray[np.bool_]
    unstable: npt.NDArray[np.bool_]
    theta: FloatArray
    tip_position: FloatArray
    tip_orientation: FloatArray
    backbone: FloatArray
    link_positions: FloatArray
    link_orientations: FloatArray
    path_orientations: FloatArray
    solve: BatchSolveResult
    solve_time: float = 0.0
    tip_covariance: FloatArray | None = None
    compliance: FloatArray | None = None

    def __len__(self) -> int:
        return int(len(self.stamps))

    def row(self, i: int) -> Estimate:
        """Row ``i`` as an :class:`Estimate` (a row that converged)."""
        return Estimate(int(self.stamps[i]), self.joint_names, self.theta[i], self.tip_position[i],
                        self.tip_orientation[i], self.backbone[i], self.link_positions[i], self.link_orientations[i],
                        self.path_orientations[i], None if self.tip_covariance is None else self.tip_covariance[i],
                        None if self.compliance is None else self.compliance[i])


def pack_estimates(params: RobotParams, stamps: npt.ArrayLike, solve: BatchSolveResult, frames: ChainFrames, *,
                   tip_covariance: FloatArray | None = None, compliance: FloatArray | None = None,
                   solve_time: float = 0.0) -> Estimates:
    """The estimates of a solved batch; ``frames`` (k, ...) is the chain at the converged rows' angles, in order,
    and ``tip_covariance`` (k, 6, 6), ``compliance`` (k, 3, 3) are theirs (None = not computed)."""
    ok = np.flatnonzero(solve.converged)
    n, nl = len(solve), params.n_links

    def spread(values: FloatArray, shape: tuple[int, ...]) -> FloatArray:
        out = np.full((n,) + shape, np.nan)
        out[ok] = values
        return out

    quats = matrix_to_quaternion(frames.rotations)                          # (k, n_links, 4)
    k = len(ok)
    backbone = np.concatenate([np.zeros((k, 1, 3)), frames.positions, frames.tip[:, None, :]], axis=1)
    path_q = np.concatenate([np.tile([0.0, 0.0, 0.0, 1.0], (k, 1, 1)), quats, quats[:, -1:, :]], axis=1)
    return Estimates(
        np.asarray(stamps, dtype=np.int64), tuple(joint_names(params.n_joints)), np.asarray(solve.converged),
        np.asarray(solve.unstable) & np.asarray(solve.converged), spread(solve.theta[ok], (params.n_joints,)),
        spread(frames.tip, (3,)), spread(quats[:, -1], (4,)), spread(backbone, (nl + 2, 3)),
        spread(frames.positions, (nl, 3)), spread(quats, (nl, 4)), spread(path_q, (nl + 2, 4)), solve, solve_time,
        None if tip_covariance is None else spread(tip_covariance, (6, 6)),
        None if compliance is None else spread(compliance, (3, 3)))

"""Solver results: immutable records, never exceptions, for non-convergence."""

from __future__ import annotations

import enum
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..model.equations import JointTerms
from ..model.kinematics import ChainFrames
from ..records import make_record

__all__ = ["SolveStatus", "SolveResult", "BatchSolveResult"]


class SolveStatus(enum.Enum):
    """How a solve ended (scipy's ``OptimizeResult.status``, named): callers branch on it, not on the message."""

    CONVERGED = "converged"            #: an equilibrium, within the solver's tolerance
    NO_EQUILIBRIUM = "no_equilibrium"  #: the solver's search ended without one (left the joints' range, no convergence)
    FAILED = "failed"                  #: the solver stopped without settling where an equilibrium may exist: a defect


class SolveResult:
    """Outcome of one equilibrium solve (immutable).

    Attributes
    ----------
    theta : (n_joints,) [rad] last iterate (the equilibrium if ``converged``).
    converged : bool
    iterations : int
        Outer iterations (gravity updates for the paper's solver, Newton steps
        for Newton's method).
    residual : float [N m]
        max_k |tau_k(theta)|, the joint moment imbalance at ``theta``.
    message : str
        Why the solver stopped.
    solver : str
        Name of the solver that produced the result.
    unstable : bool
        The equilibrium found is unstable (d tau/d theta has an eigenvalue
        with a negative real part): a real robot would not rest there. With
        joint friction, that of the joints at the friction band's edge
        (:mod:`snake_statics_core.solvers.joint_friction`).
    jacobian : (n_joints, n_joints) or None
        d tau/d theta [N m/rad] at ``theta`` (the compiled single solve
        evaluates it at the answer), for the stability test and the
        uncertainty; None where the solver does not form it.
    terms : JointTerms or None
        The joint equations' terms at ``theta`` (the chain, the distal moments, the
        friction factors), as the solver computed them for the last residual; None
        where the solver does not keep them. :attr:`frames` is the chain of them.
    shape : (backbone (n_links + 2, 3) [m], its orientations (n_links + 2, 4)) or None
        The backbone (base origin, link centres, tip) and its poses' quaternions
        (identity, the links', the tip's) at ``theta``, as the compiled single solve
        formed them; None where the solver does not.
    status : SolveStatus
        CONVERGED exactly where ``converged``; otherwise NO_EQUILIBRIUM unless the
        solver says it FAILED (default: derived from ``converged``).

    A solver may pass ``message`` and ``terms`` as functions of no arguments that
    form them (the compiled single solve does: its terms are views of the block it
    wrote, and most callers read neither); they are called once, when first read.
    """

    __slots__ = ("theta", "converged", "iterations", "residual", "_message", "solver", "unstable", "jacobian",
                 "_terms", "shape", "status")

    theta: npt.NDArray[np.float64]
    converged: bool
    iterations: int
    residual: float
    solver: str
    unstable: bool
    jacobian: npt.NDArray[np.float64] | None
    shape: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None
    status: SolveStatus

    def __init__(self, theta: npt.NDArray[np.float64], converged: bool, iterations: int, residual: float,
                 message: str | Callable[[], str], solver: str, unstable: bool = False,
                 jacobian: npt.NDArray[np.float64] | None = None,
                 terms: JointTerms | Callable[[], JointTerms] | None = None,
                 shape: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None = None,
                 status: SolveStatus | None = None) -> None:
        if status is None:
            status = SolveStatus.CONVERGED if converged else SolveStatus.NO_EQUILIBRIUM
        elif (status is SolveStatus.CONVERGED) != bool(converged):
            raise ValueError(f"status {status.value} contradicts converged={converged!r}")
        _set(self, "theta", theta)
        _set(self, "converged", converged)
        _set(self, "iterations", iterations)
        _set(self, "residual", residual)
        _set(self, "_message", message)
        _set(self, "solver", solver)
        _set(self, "unstable", unstable)
        _set(self, "jacobian", jacobian)
        _set(self, "_terms", terms)
        _set(self, "shape", shape)
        _set(self, "status", status)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"SolveResult is immutable: cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"SolveResult is immutable: cannot delete {name!r}")

    @property
    def message(self) -> str:
        m = self._message
        if not isinstance(m, str):
            m = m()
            _set(self, "_message", m)
        return m

    @property
    def terms(self) -> JointTerms | None:
        t = self._terms
        if t is not None and not isinstance(t, tuple):
            t = t()
            _set(self, "_terms", t)
        return t

    @property
    def frames(self) -> ChainFrames | None:
        """The chain at ``theta`` as the solver computed it (equal to
        :func:`~snake_statics_core.model.kinematics.chain_frames`), or None."""
        t = self.terms
        return None if t is None else ChainFrames(t.positions, t.rotations, t.contacts, t.w, t.tip)

    def __reduce__(self) -> tuple[object, ...]:
        return (SolveResult, (self.theta, self.converged, self.iterations, self.residual, self.message, self.solver,
                              self.unstable, self.jacobian, self.terms, self.shape, self.status))

    def __repr__(self) -> str:
        return (f"SolveResult(theta={self.theta!r}, converged={self.converged!r}, iterations={self.iterations!r}, "
                f"residual={self.residual!r}, message={self.message!r}, solver={self.solver!r}, "
                f"unstable={self.unstable!r}, status={self.status!r})")


_set = object.__setattr__


class LazyMessages(Sequence[str]):
    """Per-sample messages formatted when read, indexed and compared like a tuple of str.

    Subclasses give ``__len__`` and ``_message(i)`` for 0 <= i < len.
    """

    def _message(self, i: int) -> str:
        raise NotImplementedError

    def __getitem__(self, i):                           # type: ignore[override]
        if isinstance(i, slice):
            return [self._message(j) for j in range(*i.indices(len(self)))]
        return self._message(range(len(self))[i])       # bounds and negative indices as a tuple's

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and list(self) == list(other)

    def __repr__(self) -> str:
        return repr(tuple(self))


class _OneMessage(LazyMessages):
    """The messages of a batch of one: the result's (formed when read, as the result's own)."""

    __slots__ = ("_result",)

    def __init__(self, result: SolveResult) -> None:
        self._result = result

    def __len__(self) -> int:
        return 1

    def _message(self, i: int) -> str:
        return self._result.message


#: a batch of one's flags, False and True, read-only
_ONE_FLAG = (np.zeros(1, dtype=bool), np.ones(1, dtype=bool))
for _flag in _ONE_FLAG:
    _flag.setflags(write=False)


@dataclass(frozen=True)
class BatchSolveResult:
    """Outcome of a batch of solves; rows = samples.

    Attributes
    ----------
    theta : (n_samples, n_joints) [rad]
    converged : (n_samples,) bool
    iterations : (n_samples,) int
    residual : (n_samples,) [N m]
    messages : sequence of str, one per sample (formatted when read)
    solver : str
    unstable : (n_samples,) bool, converged to an unstable equilibrium
    tips : (n_samples, 3) [m] or None, the tip point where converged (NaN elsewhere), as the solver
        computed it for the last residual; None where the solver does not keep it
    failed : (n_samples,) bool, the solver FAILED there (:class:`SolveStatus`); a row neither converged nor
        failed has no equilibrium (default: none failed)
    """

    theta: npt.NDArray[np.float64]
    converged: npt.NDArray[np.bool_]
    iterations: npt.NDArray[np.int64]
    residual: npt.NDArray[np.float64]
    messages: Sequence[str]
    solver: str
    unstable: npt.NDArray[np.bool_] | None = None
    tips: npt.NDArray[np.float64] | None = None
    failed: npt.NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        if self.unstable is None:
            object.__setattr__(self, "unstable", np.zeros(len(self.converged), dtype=bool))
        if self.failed is None:
            object.__setattr__(self, "failed", np.zeros(len(self.converged), dtype=bool))

    def status(self, i: int) -> SolveStatus:
        """How sample ``i``'s solve ended."""
        return SolveStatus.CONVERGED if self.converged[i] else \
            SolveStatus.FAILED if self.failed[i] else SolveStatus.NO_EQUILIBRIUM

    def __len__(self) -> int:
        return int(self.theta.shape[0])

    @classmethod
    def of(cls, result: SolveResult) -> "BatchSolveResult":
        """One result as a batch of one (its flags are shared read-only arrays: one sample a message)."""
        return make_record(cls, {"theta": result.theta[None, :], "converged": _ONE_FLAG[bool(result.converged)],
                                 "iterations": np.array([result.iterations], dtype=np.int64),
                                 "residual": np.array([result.residual]), "messages": _OneMessage(result),
                                 "solver": result.solver, "unstable": _ONE_FLAG[bool(result.unstable)],
                                 "tips": None, "failed": _ONE_FLAG[result.status is SolveStatus.FAILED]})

    @classmethod
    def of_many(cls, results: Sequence[SolveResult], solver: str) -> "BatchSolveResult":
        """Results of samples solved one by one (a history) as one batch."""
        return cls(np.array([r.theta for r in results]), np.array([r.converged for r in results], dtype=bool),
                   np.array([r.iterations for r in results], dtype=np.int64),
                   np.array([r.residual for r in results], dtype=float), tuple(r.message for r in results), solver,
                   np.array([r.unstable for r in results], dtype=bool), None,
                   np.array([r.status is SolveStatus.FAILED for r in results], dtype=bool))

    def sample(self, i: int) -> SolveResult:
        """Result of sample ``i`` as a :class:`SolveResult`."""
        return SolveResult(self.theta[i].copy(), bool(self.converged[i]), int(self.iterations[i]),
                           float(self.residual[i]), self.messages[i], self.solver, bool(self.unstable[i]),
                           status=self.status(i))

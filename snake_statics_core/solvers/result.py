"""Solver results: immutable records, never exceptions, for non-convergence."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..model.equations import JointTerms, backbone_of, field_view
from ..model.kinematics import ChainFrames, chain_frames
from ..model.params import RobotParams
from ..native import SolveStatus
from ..records import make_record

__all__ = ["SolveResult", "BatchSolveResult", "LazyMessages"]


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
        with a negative real part): a real robot would not rest there.
    jacobian : (n_joints, n_joints) or None
        d tau/d theta [N m/rad] at ``theta`` (Newton's compiled solve evaluates
        it at the answer), for the stability test and the uncertainty; None
        where the solver does not form it.
    terms : JointTerms or None
        The joint equations' terms at ``theta`` (the chain, the distal moments, the
        friction factors) as the solver computed them, with ``jacobian`` in their
        blocks; None where the solver does not keep them. :attr:`frames` is their chain.
    shape : (backbone (n_links + 2, 3) [m], its orientations (n_links + 2, 4)) or None
        The backbone (base origin, link centres, tip) and its poses' quaternions
        (identity, the links', the tip's) at ``theta``, as the compiled solve
        formed them; None where the solver does not.
    status : SolveStatus
        How the solve ended (``converged`` is ``status is SolveStatus.CONVERGED``); given as None, it is
        CONVERGED or NOT_CONVERGED by ``converged``.

    A solver may pass ``message`` as a function of no arguments that forms it
    (most callers never read it); it is called once, when first read.
    """

    __slots__ = ("theta", "converged", "iterations", "residual", "_message", "solver", "unstable", "jacobian",
                 "terms", "shape", "status")

    theta: npt.NDArray[np.float64]
    converged: bool
    iterations: int
    residual: float
    solver: str
    unstable: bool
    jacobian: npt.NDArray[np.float64] | None
    terms: JointTerms | None
    shape: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None
    status: SolveStatus

    def __init__(self, theta: npt.NDArray[np.float64], converged: bool, iterations: int, residual: float,
                 message: str | Callable[[], str], solver: str, unstable: bool = False,
                 jacobian: npt.NDArray[np.float64] | None = None, terms: JointTerms | None = None,
                 shape: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None = None,
                 status: SolveStatus | None = None) -> None:
        if status is None:
            status = _CONVERGED if converged else _NOT_CONVERGED
        else:
            status = _STATUS[int(status)] if type(status) is not SolveStatus else status
            if (status is _CONVERGED) != bool(converged):
                raise ValueError(f"a result with status {status.name} cannot have converged={converged}")
        _set(self, "theta", theta)
        _set(self, "converged", converged)
        _set(self, "iterations", iterations)
        _set(self, "residual", residual)
        _set(self, "_message", message)
        _set(self, "solver", solver)
        _set(self, "unstable", unstable)
        _set(self, "jacobian", jacobian)
        _set(self, "terms", terms)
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
    def frames(self) -> ChainFrames | None:
        """The chain at ``theta`` as the solver computed it (equal to
        :func:`~snake_statics_core.model.kinematics.chain_frames`), or None."""
        return None if self.terms is None else self.terms.frames()

    def __reduce__(self) -> tuple[object, ...]:
        return (SolveResult, (self.theta, self.converged, self.iterations, self.residual, self.message, self.solver,
                              self.unstable, self.jacobian, None, self.shape, self.status))

    def __repr__(self) -> str:
        return (f"SolveResult(theta={self.theta!r}, converged={self.converged!r}, iterations={self.iterations!r}, "
                f"residual={self.residual!r}, message={self.message!r}, solver={self.solver!r}, "
                f"unstable={self.unstable!r})")


_set = object.__setattr__
#: the statuses by value, and the two a result without one takes (looked up once: an enum's attribute is not free)
_STATUS = {int(s): s for s in SolveStatus}
_CONVERGED, _NOT_CONVERGED = SolveStatus.CONVERGED, SolveStatus.NOT_CONVERGED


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


class _ChainedMessages(LazyMessages):
    """The messages of consecutive batches as one sequence, read lazily like each batch's own."""

    def __init__(self, parts: list[Sequence[str]]) -> None:
        self._parts = parts
        self._starts = np.cumsum([0] + [len(p) for p in parts])

    def __len__(self) -> int:
        return int(self._starts[-1])

    def _message(self, i: int) -> str:
        k = int(np.searchsorted(self._starts, i, side="right")) - 1
        return self._parts[k][i - int(self._starts[k])]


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
    blocks : (n_samples, block size) or None, the engine's blocks of every row as Newton's compiled solve left
        them (the equations' terms and H at each answer, and where converged the backbone's poses:
        ``native/engine.h``); None where the solver keeps none
    friction, force : whether those terms hold cable-friction factors and tip-force terms
    status : (n_samples,) int, each row's :class:`~snake_statics_core.native.SolveStatus` (given as None: by
        ``converged``, CONVERGED or NOT_CONVERGED)
    """

    theta: npt.NDArray[np.float64]
    converged: npt.NDArray[np.bool_]
    iterations: npt.NDArray[np.int64]
    residual: npt.NDArray[np.float64]
    messages: Sequence[str]
    solver: str
    unstable: npt.NDArray[np.bool_] | None = None
    tips: npt.NDArray[np.float64] | None = None
    blocks: npt.NDArray[np.float64] | None = None
    friction: bool = False
    force: bool = False
    status: npt.NDArray[np.int64] | None = None

    def __post_init__(self) -> None:
        if self.unstable is None:
            object.__setattr__(self, "unstable", np.zeros(len(self.converged), dtype=bool))
        if self.status is None:
            object.__setattr__(self, "status", np.where(self.converged, SolveStatus.CONVERGED,
                                                        SolveStatus.NOT_CONVERGED).astype(np.int64))

    def __len__(self) -> int:
        return int(self.theta.shape[0])

    @property
    def failed(self) -> npt.NDArray[np.bool_]:
        """(n_samples,) bool: the solver FAILED there (did not settle where an equilibrium may exist); a row
        neither converged nor failed has no equilibrium."""
        return np.asarray(self.status) == SolveStatus.FAILED

    def tip_points(self, params: RobotParams) -> npt.NDArray[np.float64]:
        """(n_samples, 3) [m] the tip point of every converged sample (NaN elsewhere): the solver's own where it
        keeps them, else the forward kinematics of the answers (``params``: the robot they were solved for)."""
        if self.tips is not None:
            return self.tips
        out = np.full((len(self), 3), np.nan)
        ok = np.flatnonzero(self.converged)
        if ok.size:
            out[ok] = chain_frames(params, self.theta[ok]).tip
        return out

    def terms(self, rows: npt.NDArray[np.intp] | slice | None = None) -> JointTerms | None:
        """The equations' terms (with H) at the answers of ``rows`` (None: every row), as the engine's solve left
        them; None where the solver keeps no blocks."""
        if self.blocks is None:
            return None
        blocks = self.blocks if rows is None else self.blocks[rows]
        return JointTerms(blocks, self.theta.shape[1], (blocks.shape[0],), self.friction, self.force)

    @classmethod
    def of_many(cls, results: Sequence[SolveResult], solver: str) -> "BatchSolveResult":
        """Results of samples solved one by one (a history) as one batch."""
        return cls(np.array([r.theta for r in results]), np.array([r.converged for r in results], dtype=bool),
                   np.array([r.iterations for r in results], dtype=np.int64),
                   np.array([r.residual for r in results], dtype=float), tuple(r.message for r in results), solver,
                   np.array([r.unstable for r in results], dtype=bool),
                   status=np.array([int(r.status) for r in results], dtype=np.int64))

    @classmethod
    def concatenate(cls, parts: Sequence["BatchSolveResult"]) -> "BatchSolveResult":
        """One result of consecutive batches (of one solver)."""
        if len(parts) == 1:
            return parts[0]
        first = parts[0]

        def joined(name: str) -> np.ndarray | None:
            values = [getattr(r, name) for r in parts]
            return None if any(v is None for v in values) else np.concatenate(values)

        return make_record(cls, {
            "theta": np.concatenate([r.theta for r in parts]), "converged": np.concatenate([r.converged for r in parts]),
            "iterations": np.concatenate([r.iterations for r in parts]),
            "residual": np.concatenate([r.residual for r in parts]),
            "messages": _ChainedMessages([r.messages for r in parts]), "solver": first.solver,
            "unstable": np.concatenate([r.unstable for r in parts]), "tips": joined("tips"), "blocks": joined("blocks"),
            "friction": first.friction, "force": first.force, "status": joined("status")})

    def sample(self, i: int) -> SolveResult:
        """Result of sample ``i`` as a :class:`SolveResult` (with its terms, H and backbone where the solver
        keeps blocks and the sample converged: elsewhere the blocks hold no answer)."""
        terms = jacobian = shape = None
        converged = bool(self.converged[i])
        nj = self.theta.shape[1]
        if self.blocks is not None and converged:
            block = self.blocks[i:i + 1]
            terms = JointTerms(block, nj, (), self.friction, self.force)
            jacobian, shape = field_view(block, nj, (), "H"), backbone_of(block, nj, ())
        return SolveResult(self.theta[i].copy(), converged, int(self.iterations[i]), float(self.residual[i]),
                           lambda: self.messages[i], self.solver, bool(self.unstable[i]), jacobian, terms, shape,
                           _STATUS[int(self.status[i])])

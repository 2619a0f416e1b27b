"""The compiled engine: the model, Newton's method and the input sensitivity of every robot, in C.

Files (each with a header that says what it holds):

================  ==========================================================================
``engine.h``      the data layout, described once: the Robot and Loads structs, the fields of
                  one sample's block, the statuses and the columns of a solve's info rows
``model.c``       the chain (Eqs. 18-20), the joint residuals (Eq. 16) and their Jacobian, the
                  potential, the backbone's poses, the tip and tension Jacobians
``linalg.c``      Cholesky, LU, the least eigenvalue, the stability test
``newton.c``      Newton's method on one sample (the one iteration of every solve)
``sensitivity.c`` input noise through the equilibrium (the analysis layer's covariance); the inverse
                  statics' d theta/d T, d p/d T and tip compliance
``module.c``      the Python entry points; each checks every array it is handed (dtype,
                  contiguity, shape, writability, overlap): a wrong call is a ValueError
================  ==========================================================================

This package is the Python mirror of ``engine.h``: :data:`SolveStatus` names what the C enum numbers
(checked against the module's own table on import), :data:`OUTCOME` is the numpy dtype of a solve's outcome
record and :func:`block_dtype` lays out one sample's block, both from the tables the module exports
(``OUTCOME_FIELDS``, ``block_fields``), so the layout is written in C only; numpy's buffer format of
:data:`OUTCOME` (what ``solve`` checks the records by) is held equal to the module's ``OUTCOME_FORMAT`` on import.
The model, the solvers and the analysis call the entry points through their thin, typed wrappers
(:mod:`snake_statics_core.model.equations`, :mod:`snake_statics_core.solvers.newton`,
:mod:`snake_statics_core.analysis.uncertainty`); nothing else calls them.

Building it needs a C99 compiler and Python's headers (``python3-dev``); ``pip install`` and ``colcon
build`` compile it with the package. Without it the package cannot be imported, and says so in one line.
"""

from __future__ import annotations

import enum
import functools

import numpy as np

try:
    from . import _engine
except ImportError as err:                      # a source tree never built: say what is missing, once
    raise ImportError("snake_statics_core's compiled engine (snake_statics_core/native/_engine) is not built: "
                      "install the package with a C compiler and Python's headers (python3-dev), e.g. "
                      "'pip install -e .' or './run.sh setup'") from err

__all__ = ["Robot", "Settings", "SolveStatus", "OUTCOME", "block_dtype", "new_blocks", "new_outcomes", "fields_of", "evaluate",
           "solve", "stability", "sensitivity", "tip_sensitivity", "tip_jacobian", "tension_jacobian", "quaternions",
           "rotations", "no_gravity_angles", "potential", "backward_sweep", "LEVEL_CHAIN", "LEVEL_RESIDUAL",
           "LEVEL_JACOBIAN", "LEVEL_BOTH"]

Robot = _engine.Robot
Settings = _engine.Settings
evaluate = _engine.evaluate
solve = _engine.solve
stability = _engine.stability
sensitivity = _engine.sensitivity
tip_sensitivity = _engine.tip_sensitivity
tip_jacobian = _engine.tip_jacobian
tension_jacobian = _engine.tension_jacobian
quaternions = _engine.quaternions
rotations = _engine.rotations
no_gravity_angles = _engine.no_gravity_angles
potential = _engine.potential
backward_sweep = _engine.backward_sweep
LEVEL_CHAIN, LEVEL_RESIDUAL, LEVEL_JACOBIAN, LEVEL_BOTH = (_engine.LEVEL_CHAIN, _engine.LEVEL_RESIDUAL,
                                                           _engine.LEVEL_JACOBIAN, _engine.LEVEL_BOTH)


class SolveStatus(enum.IntEnum):
    """How a solve of one sample ended (``engine.h``, enum Status)."""

    CONVERGED = 0        #: an equilibrium inside the joint limits
    NOT_CONVERGED = 1    #: the iterations ran out
    STUCK = 2            #: neither the residual nor the potential could be reduced: no equilibrium found
    DEGENERATE = 3       #: no tension, no gravity and no tip load: the shape is undetermined
    BAD_START = 4        #: the start is not finite or not inside the joint limits
    AT_LIMIT = 5         #: the iteration converged onto a joint limit: no equilibrium inside
    FAILED = 6           #: the method stopped without settling where an equilibrium may exist (a defect of the
    #: method, not a statement about the equilibrium: the joint-friction step's)

    @property
    def no_equilibrium(self) -> bool:
        """The solve ended without an equilibrium and says there is none to be found (every status but CONVERGED
        and FAILED)."""
        return self not in (SolveStatus.CONVERGED, SolveStatus.FAILED)


if {s.name.lower(): s.value for s in SolveStatus} != dict(_engine.STATUSES):
    raise ImportError("snake_statics_core.native: the Python mirror of engine.h's statuses differs from the compiled "
                      "module's (rebuild the package)")

#: One sample's outcome of a solve (engine.h, Outcome): status (SolveStatus), iterations, last_step [rad],
#: residual [N m], converged, unstable, positive (H positive definite at the answer), retried (the search for a
#: stable equilibrium replaced the first answer).
OUTCOME = np.dtype({"names": [name for name, _, _ in _engine.OUTCOME_FIELDS],
                    "formats": [kind for _, _, kind in _engine.OUTCOME_FIELDS],
                    "offsets": [offset for _, offset, _ in _engine.OUTCOME_FIELDS], "itemsize": _engine.OUTCOME_SIZE})


if memoryview(np.empty(1, dtype=OUTCOME)).format != _engine.OUTCOME_FORMAT:
    raise ImportError("snake_statics_core.native: numpy describes the OUTCOME records as "
                      f"{memoryview(np.empty(1, dtype=OUTCOME)).format!r}, the compiled module expects "
                      f"{_engine.OUTCOME_FORMAT!r} (rebuild the package)")


def new_outcomes(rows: int) -> np.ndarray:
    """Outcome records (rows,) of dtype :data:`OUTCOME`, as the engine takes them (or seen as bytes,
    ``outcomes.view(np.uint8)``)."""
    return np.empty(rows, dtype=OUTCOME)


@functools.lru_cache(maxsize=64)
def block_dtype(n_joints: int) -> np.dtype:
    """One sample's block as a structured dtype of float64 fields, in ``engine.h``'s order and shapes."""
    return np.dtype([(name, np.float64, shape) for name, shape, _ in _engine.block_fields(n_joints)])


class _BlockWords(dict):
    """The doubles of one block, by the robot's n_joints."""

    def __missing__(self, n_joints: int) -> int:
        self[n_joints] = block_dtype(n_joints).itemsize // 8
        return self[n_joints]


_BLOCK_WORDS = _BlockWords()


def new_blocks(rows: int, n_joints: int) -> np.ndarray:
    """Blocks of ``rows`` samples, (rows, block size) float64, as the entry points take them: zero, so that a
    field an entry point does not compute for a sample (the friction factors without friction, a tip force's
    terms without one) holds zero, never leftover memory."""
    return np.zeros((rows, _BLOCK_WORDS[n_joints]))


def fields_of(blocks: np.ndarray, n_joints: int) -> np.ndarray:
    """The blocks (rows, block size) as a structured array (rows,): ``fields_of(b, nj)["tip"]`` is (rows, 3)."""
    return blocks.view(block_dtype(n_joints)).reshape(blocks.shape[:-1])

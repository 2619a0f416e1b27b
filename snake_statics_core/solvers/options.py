"""How to solve: one options type for every solver and every entry point that solves.

=====================  ============================================================  ===========
field                  meaning                                                       default
=====================  ============================================================  ===========
``solver``             ``newton`` (all joints at once) or ``gauss_seidel`` (the       ``newton``
                       paper's Algorithm 4)
``tolerance``          the solver's stopping tolerance: Newton's next step [rad],    0 (each
                       Gauss-Seidel's tip step epsilon [m]; 0 = the solver's own     solver's:
                       default                                                       1e-10, 1e-12)
``max_iterations``     Newton steps or gravity updates; 0 = the solver's default     0 (100,
                                                                                     10,000)
``max_backtracks``     Newton: step halvings per line search                         30
``omega``              Gauss-Seidel: the initial relaxation, Eq. (23), in (0, 1]     1
``stable_search``      Newton: where the equilibrium found is unstable, search for   True
                       a stable one from the same start (a continuation that must
                       stay on its branch turns it off)
=====================  ============================================================  ===========

A solve's outcome is a :class:`~snake_statics_core.solvers.result.SolveResult` with its
:class:`SolveStatus`, the statuses of the compiled engine (``native/engine.h``), which the paper's solver
reports too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..errors import InputError
from ..native import SolveStatus

__all__ = ["SolverOptions", "SolveStatus", "SOLVERS", "DEFAULT_SOLVER", "DEFAULT_OPTIONS", "NEWTON_XTOL",
           "NEWTON_ITERATIONS", "GAUSS_SEIDEL_TOLERANCE", "GAUSS_SEIDEL_ITERATIONS", "MIN_TOLERANCE", "MAX_ITERATIONS"]

#: Names accepted wherever a solver is chosen.
SOLVERS = ("newton", "gauss_seidel")
DEFAULT_SOLVER = "newton"
#: [rad] Newton's default tolerance on the next step, and its default iterations.
NEWTON_XTOL = 1e-10
NEWTON_ITERATIONS = 100
#: [m] Gauss-Seidel's default epsilon on the tip step. The paper uses 1e-12 mm for tips of ~0.1 m, i.e. ~1e-4
#: of double-precision resolution; 1e-12 m (1e-9 mm) stays four orders above rounding and puts the angles within
#: ~1e-10 rad. And its default gravity updates.
GAUSS_SEIDEL_TOLERANCE = 1e-12
GAUSS_SEIDEL_ITERATIONS = 10_000
#: The smallest tolerance other than 0 [rad or m]: the angles (~1 rad) and the tip (~0.1 m) are rounded to
#: about 1e-16 of their size, so a smaller step may never be seen and the solve would run out of iterations on
#: an equilibrium it has found (measured: 5e-324 made every solve end "not converged").
MIN_TOLERANCE = 1e-15
#: The most iterations a solve may be given: a gravity update of the 12-link robot takes about 50 us, so this
#: bounds one solve to about a minute (2**63 - 1 would hold the node on one message for ever).
MAX_ITERATIONS = 1_000_000


@dataclass(frozen=True)
class SolverOptions:
    """The solver and its settings (see the module's table), validated on construction.

    Examples
    --------
    >>> SolverOptions().xtol, SolverOptions(solver="gauss_seidel", tolerance=1e-11).tol
    (1e-10, 1e-11)
    """

    solver: str = DEFAULT_SOLVER
    tolerance: float = 0.0
    max_iterations: int = 0
    max_backtracks: int = 30
    omega: float = 1.0
    stable_search: bool = True

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise InputError(f"solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}")
        if isinstance(self.tolerance, bool) or not isinstance(self.tolerance, (int, float)) or \
                not (math.isfinite(self.tolerance) and (self.tolerance == 0.0 or MIN_TOLERANCE <= self.tolerance < 1e-3)):
            raise InputError(f"tolerance must be 0 (the solver's default) or in [{MIN_TOLERANCE:g}, 1e-3) (below, "
                             f"rounding keeps a solve from stopping), got {self.tolerance!r}")
        for name, low, note in (("max_iterations", 0, " (0 = the solver's default)"), ("max_backtracks", 1, "")):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= MAX_ITERATIONS:
                raise InputError(f"{name} must be an integer from {low} to {MAX_ITERATIONS}{note}, got {value!r}")
        if isinstance(self.omega, bool) or not isinstance(self.omega, (int, float)) or not 0.0 < self.omega <= 1.0:
            raise InputError(f"omega must be in (0, 1], got {self.omega!r}")
        if not isinstance(self.stable_search, bool):
            raise InputError(f"stable_search must be true or false, got {self.stable_search!r}")

    @property
    def xtol(self) -> float:
        """[rad] Newton's tolerance on the next step (the default where ``tolerance`` is 0)."""
        return self.tolerance or NEWTON_XTOL

    @property
    def tol(self) -> float:
        """[m] Gauss-Seidel's epsilon on the tip step (the default where ``tolerance`` is 0)."""
        return self.tolerance or GAUSS_SEIDEL_TOLERANCE

    @property
    def iterations(self) -> int:
        """The chosen solver's iteration limit (its default where ``max_iterations`` is 0)."""
        if self.max_iterations:
            return self.max_iterations
        return NEWTON_ITERATIONS if self.solver == "newton" else GAUSS_SEIDEL_ITERATIONS

    def replace(self, **changes: object) -> "SolverOptions":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


#: The default options (Newton's method with its defaults).
DEFAULT_OPTIONS = SolverOptions()

"""What the commands' options share: numbers from the command line, checked, with the option named."""

from __future__ import annotations

import argparse
import math

from ..errors import InputError
from ..io.numbers import number
from ..model.limits import NOISE_ANGLE, NOISE_LENGTH, check_range
from ..solvers import DEFAULT_SOLVER, SOLVERS

__all__ = ["floats", "vector", "add_noise_options", "check_noise_options", "add_solver_option", "add_gravity_option"]

def floats(text: str, what: str, count: int | None = None) -> list[float]:
    try:
        values = [number(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{what} must be comma-separated numbers, got {text!r}") from None
    if count is not None and len(values) != count:
        raise InputError(f"{what} must have {count} comma-separated values, got {len(values)} in {text!r}")
    return values


def vector(text: str | None, what: str) -> list[float] | None:
    """Three finite numbers from ``X,Y,Z`` (None stays None)."""
    if text is None:
        return None
    values = floats(text, what, 3)
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{what} must be 3 finite numbers, got {text!r}")
    return values


def add_noise_options(parser: argparse.ArgumentParser, tip: str, theta: str) -> None:
    """``--tip-sigma`` [m] and ``--theta-sigma`` [rad], with their help texts."""
    parser.add_argument("--tip-sigma", type=number, default=None, help=tip)
    parser.add_argument("--theta-sigma", type=number, default=None, help=theta)


def check_noise_options(args: argparse.Namespace) -> None:
    """Both noise options, where given, within their physical range (snake_statics_core.model.limits)."""
    if args.tip_sigma is not None:
        check_range("--tip-sigma", args.tip_sigma, NOISE_LENGTH, "m")
    if args.theta_sigma is not None:
        check_range("--theta-sigma", args.theta_sigma, NOISE_ANGLE, "rad")


def add_solver_option(parser: argparse.ArgumentParser, help: str | None = None) -> None:
    """``--solver``, one of the solvers (default: the parameter file's ``solver``, else the default solver)."""
    parser.add_argument("--solver", default=None, choices=SOLVERS,
                        help=help or f"equilibrium solver (default: the parameter file's solver, else "
                                     f"{DEFAULT_SOLVER})")


def add_gravity_option(parser: argparse.ArgumentParser) -> None:
    """``--gravity`` / ``--no-gravity``: compensate the links' gravity or not (default: the parameter file's
    ``gravity_compensation``, else compensated)."""
    parser.add_argument("--gravity", action=argparse.BooleanOptionalAction, default=None,
                        help="compensate the links' gravity, or not (--no-gravity: the paper's Est.*; default: the "
                             "parameter file's gravity_compensation, else compensated)")


def check_cluster_options(jobs: int | None, scheduler: str | None, tasks: str) -> None:
    """``--jobs`` and ``--scheduler`` of a command that runs ``tasks`` (e.g. "tasks", "fits") on a cluster: each
    checked, and not both (the cluster at an address runs as many at once as its workers have threads)."""
    from ..parallel import check_jobs, check_scheduler          # (dask only where a cluster is asked for)
    if jobs is not None:
        check_jobs(jobs)
        if scheduler is not None:
            raise InputError(f"--jobs is for the local cluster: the cluster at --scheduler runs as many {tasks} at "
                             f"once as its workers have threads")
    if scheduler is not None:
        check_scheduler(scheduler)

"""``snake-statics reproduce``: the paper's Tables 1-3 beside this implementation's figures."""

from __future__ import annotations

import argparse
from typing import Any

from ..app.reproduce import reproduce_lines
from ..solvers import DEFAULT_SOLVER
from .args import add_solver_option

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> None:
    """The ``reproduce`` subcommand."""
    r = sub.add_parser("reproduce", help="print the paper's Tables 1-3 next to ours")
    add_solver_option(r, f"equilibrium solver (default {DEFAULT_SOLVER}; the paper's robots, no parameter file)")


def run(args: argparse.Namespace) -> int:
    print("\n".join(reproduce_lines(args.solver or DEFAULT_SOLVER)))
    return 0

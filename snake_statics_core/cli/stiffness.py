"""``snake-statics stiffness``: the tip compliance against pretension at a fixed bending, as a table and a figure."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

import numpy as np

from ..errors import InputError
from ..io.outputs import check_output
from ..model.limits import MAX_TENSION
from ..model.loads import make_load
from .args import add_gravity_option, add_solver_option, floats
from .settings import MODEL, SOLVER, command_settings
from .solve import principal_json

from ..io.numbers import integer, number

__all__ = ["add_parser", "run", "DEFAULT_STIFFNESS_FIGURE", "MAX_STEPS"]

DEFAULT_STIFFNESS_FIGURE = "out/stiffness.png"
#: The most pretension levels a sweep takes (each is a few solves; a table of more is not read).
MAX_STEPS = 1000


def add_parser(sub: Any) -> None:
    """The ``stiffness`` subcommand."""
    st = sub.add_parser("stiffness", help="tip compliance against pretension at a fixed bending: table and figure")
    st.add_argument("--config", required=True, help="robot parameter file")
    st.add_argument("--tensions", required=True, help="T1,T2,... [N]: the bending to hold")
    st.add_argument("--orientation", default=None, help="base orientation q_wb as qx,qy,qz,qw (default: the "
                                                        "parameter file's base_orientation, else ground)")
    add_gravity_option(st)
    add_solver_option(st)
    st.add_argument("--pretension-range", default=None, metavar="A,B",
                    help="[N] pretension added to both cables of every opposing pair, from A to B "
                         "(default 0 to 3 x the largest tension)")
    st.add_argument("--steps", type=integer, default=9, help="levels in the range (default 9)")
    st.add_argument("--figure", default=None,
                    help=f"figure to write (default {DEFAULT_STIFFNESS_FIGURE}, its directory made if missing)")
    st.add_argument("--force", action="store_true", help="replace an existing figure")
    st.add_argument("--json", action="store_true", help="print one JSON object instead of the table")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path as _Path
    from ..analysis.compliance import LevelStatus, pretension_sweep
    from .plots import figure_format, stiffness_figure
    settings = command_settings(args, "stiffness", SOLVER + MODEL)
    params = settings.robot
    tensions = np.array(floats(args.tensions, "--tensions", params.n_cables))
    q = np.array(settings.base_orientation or (0.0, 0.0, 0.0, 1.0))
    make_load(params, tensions, q)                              # validates the tensions
    if args.pretension_range is None:
        top = 3.0 * float(tensions.max())
        if top <= 0.0:
            raise InputError("--tensions are all zero: give --pretension-range A,B")
        lo, hi = 0.0, top
    else:
        lo, hi = floats(args.pretension_range, "--pretension-range", 2)
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo and abs(lo) <= MAX_TENSION
                and abs(hi) <= MAX_TENSION):
            raise InputError(f"--pretension-range must be A,B with A < B within +-{MAX_TENSION:g} N, got "
                             f"{args.pretension_range!r}")
    if not 2 <= args.steps <= MAX_STEPS:
        raise InputError(f"--steps must be from 2 to {MAX_STEPS}, got {args.steps}")
    figure = _Path(args.figure or DEFAULT_STIFFNESS_FIGURE)
    if args.figure is None:
        figure.parent.mkdir(parents=True, exist_ok=True)
    check_output(figure, what="--figure", inputs=[args.config], force=args.force)
    figure_format(figure, "--figure")
    sweep = pretension_sweep(params, tensions, q, np.linspace(lo, hi, args.steps), gravity=settings.gravity,
                             options=settings.options)
    stiffness_figure(sweep, figure, title=f"tip compliance at the bending of T = {tensions.tolist()} N")
    if args.json:
        levels = []
        for k, level in enumerate(sweep.levels):
            row: dict[str, object] = {"pretension": float(level), "feasible": bool(sweep.feasible[k]),
                                      "status": sweep.status[k].value}
            if sweep.feasible[k]:
                row.update(tensions=sweep.tensions[k].tolist(), theta=sweep.theta[k].tolist(),
                           tip_position=sweep.tip[k].tolist(), tip_compliance=sweep.compliance[k].tolist(),
                           tip_compliance_principal=principal_json(sweep.compliance[k]))
            levels.append(row)
        print(json.dumps({"pairs": [[i + 1, j + 1] for i, j in sweep.pairs], "levels": levels,
                          "figure": str(figure)}))
        return 0
    pairs = ", ".join(f"({i + 1}, {j + 1})" for i, j in sweep.pairs)
    held = "the tip's" if len(params.segment_links) == 1 else "every segment end's"
    print(f"pretension added to both cables of each opposing pair {pairs}; the differentials hold {held} "
          f"lateral position (x, y) of T = {tensions.tolist()} N{', gravity included' if settings.gravity else ''}")
    names = " ".join(f"{'T' + str(j + 1) + ' [N]':>8}" for j in range(params.n_cables))
    print(f"{'added [N]':>9} {names} {'tip x,y,z [mm]':>24}   compliance, softest to stiffest [mm/N]")
    for k, level in enumerate(sweep.levels):
        if not sweep.feasible[k]:
            why = {LevelStatus.NEEDS_PUSH: "holding the bending needs a negative tension (a cable would push)",
                   LevelStatus.NO_EQUILIBRIUM: "no equilibrium for the tensions of this level",
                   LevelStatus.NOT_HELD: "the bending could not be held"}[sweep.status[k]]
            print(f"{level:9.3f}   infeasible: {why}")
            continue
        pc = sweep.principal[k]
        comp = "  ".join("rigid" if r else f"{1000 * v:9.4g}" for v, r in zip(pc.compliance, pc.rigid))
        tens = " ".join(f"{t:8.3f}" for t in sweep.tensions[k])
        tip = ",".join(f"{1000 * v:7.2f}" for v in sweep.tip[k])
        print(f"{level:9.3f} {tens} {tip:>24}   {comp}")
    print(f"figure: {figure}")
    return 0

"""``snake-statics inverse``: the tensions that put the tip on a target (one, or every row of a CSV, warm from row to
row), with the least total tension or a chosen stiffness (docs/CONVENTIONS.md, "Inverse statics")."""

from __future__ import annotations

import argparse
import itertools
import json
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import IncompleteResult, InputError, NoEquilibriumError
from ..io.numbers import number
from ..io.outputs import check_output
from ..io.parameters import default
from ..model.limits import DEFAULT_MIN_TENSION, MAX_TENSION
from ..model.loads import base_gravity
from ..solvers import DEFAULT_SOLVER
from .args import add_gravity_option, add_solver_option, floats, vector
from .progress import data_rows, progress
from .settings import MODEL, SOLVER, CommandSettings, command_settings
from .solve import principal_json

if TYPE_CHECKING:
    from ..analysis.inverse import InverseOptions, InverseResult

__all__ = ["add_parser", "run", "result_json", "not_a_minimum", "tension_range"]


def add_parser(sub: Any) -> None:
    """The ``inverse`` subcommand."""
    p = sub.add_parser("inverse", help="the tensions that put the tip on a target (least total tension, or a "
                                       "chosen stiffness)")
    p.add_argument("--config", required=True, help="robot parameter file (ROS 2 parameter YAML)")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--tip", metavar="X,Y,Z", help="[m] the target of the tip point, in base_link")
    src.add_argument("--input", help="tip-target CSV (tip_x, tip_y, tip_z, optional qx..qw, stamp); every row is "
                                     "solved, warm from the row before (needs --output)")
    p.add_argument("--output", help="CSV to write: the input rows plus tension_1..N, est_tip_*, distance, "
                                    "reachable, largest_compliance, ill_conditioned, precision_displacement")
    p.add_argument("--orientation", default=None,
                   help="base orientation q_wb as qx,qy,qz,qw (default: the parameter file's base_orientation, else "
                        "0,0,0,1: ground-mounted)")
    p.add_argument("--tension-range", default=None, metavar="MIN,MAX",
                   help=f"[N] the commanded tensions' range (default: the parameter file's command_tension_range, "
                        f"else {DEFAULT_MIN_TENSION:g},{MAX_TENSION:g}: a positive minimum, no maximum but the "
                        f"physical range)")
    p.add_argument("--max-compliance", type=number, default=None, metavar="C",
                   help="[m/N] the largest tip compliance allowed: the stiffness comes first, the tip as close to "
                        "the target as that allows (default: the parameter file's command_max_compliance where "
                        "not 0, else none)")
    add_gravity_option(p)
    add_solver_option(p, f"equilibrium solver of the forward solves (default {DEFAULT_SOLVER})")
    p.add_argument("--force", action="store_true", help="replace an existing --output")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def tension_range(text: str | None, what: str = "--tension-range") -> tuple[float, float]:
    """MIN,MAX [N] of the command line (None: the default range)."""
    if text is None:
        return (DEFAULT_MIN_TENSION, MAX_TENSION)
    lo, hi = floats(text, what, 2)
    return (lo, hi)


#: The parameter file's keys the inverse uses: the solver's, the model's and the node's tension command's.
USES = SOLVER + MODEL + ("command_tension_range", "command_max_compliance")


def _settings(args: argparse.Namespace) -> tuple[CommandSettings, InverseOptions]:
    """The command's settings and the inverse's options: the parameter file's (its command_* keys checked as the
    node checks them), ``--tension-range`` and ``--max-compliance`` over them."""
    from ..analysis.inverse import InverseOptions                      # (the analysis when a command runs)
    settings = command_settings(args, "inverse", USES)
    values = settings.file.node_values
    from ..app.command import CommandSettings as TensionCommand
    try:
        command = TensionCommand(tension_range=values.get("command_tension_range", default("command_tension_range")),
                                 max_compliance=values.get("command_max_compliance",
                                                           default("command_max_compliance")))
    except InputError as err:
        raise InputError(f"{settings.file.source}: {err}") from None
    bound = command.max_compliance or None                              # (0 = no bound, as the node's)
    span = command.tension_range if args.tension_range is None else tension_range(args.tension_range)
    try:
        if args.max_compliance is not None:
            bound = args.max_compliance
        options = InverseOptions(tension_range=span, max_compliance=bound, gravity=settings.gravity,
                                 solver=settings.options)
    except InputError as err:
        flag = "--max-compliance" if "compliance" in str(err) else "--tension-range"
        raise InputError(f"{flag}: {err}") from None
    return settings, options


def run(args: argparse.Namespace) -> int:
    return _one(args) if args.tip is not None else _file(args)


def result_json(result: InverseResult, span: tuple[float, float] | None) -> dict[str, object]:
    """The JSON of one answer (docs/CONVENTIONS.md, "Inverse statics")."""
    return {"status": result.status.value, "tensions": result.tensions.tolist(),
            "cable_tensions": result.cable_tensions.tolist(), "tip_position": result.tip.tolist(),
            "tip_orientation": result.tip_orientation.tolist(), "target": result.target.tolist(),
            "distance": result.distance, "reachable": result.reachable, "theta": result.theta.tolist(),
            "tip_compliance": result.compliance.tolist(), "largest_compliance": result.largest_compliance,
            "tip_compliance_principal": principal_json(result.compliance),
            "compliance_range": None if span is None else list(span), "compliance_met": result.compliance_met,
            "kkt_satisfied": None if result.kkt is None else result.kkt.satisfied,
            "descent_end": None if result.kkt is None else result.kkt.end.value, "iterations": result.iterations,
            "ill_conditioned": result.ill_conditioned,
            "precision_displacement": result.precision_displacement if math.isfinite(result.precision_displacement)
            else None}


def not_a_minimum(result: InverseResult) -> str | None:
    """The warning that an answer is not a minimum (its KKT conditions do not hold), saying why the descent ended
    there; None where it is one, or where nothing was optimised (a closest tip)."""
    text = None if result.kkt is None else result.kkt.not_a_minimum()
    return None if text is None else f"warning: {text}"


def _one(args: argparse.Namespace) -> int:
    if args.output is not None:
        raise InputError("--output applies to --input (a single target is printed)")
    if args.force:
        raise InputError("--force applies to --output (with --input)")
    from ..analysis.inverse import (COMMAND_PRECISION, CONDITION_TOLERANCE, InverseStatus, compliance_range,
                                    inverse_problem, solve_inverse)
    settings, options = _settings(args)
    params = settings.robot
    target = vector(args.tip, "--tip")
    prob = inverse_problem(params, settings.base_orientation, options)
    result = solve_inverse(prob, target)
    if result.status is InverseStatus.NO_STIFFNESS:
        raise NoEquilibriumError(f"--max-compliance {options.max_compliance:g} m/N: no tensions within the range "
                                 f"make the tip that stiff (the stiffest found: {result.largest_compliance:.4g} m/N)")
    span = compliance_range(prob, result)
    if args.json:
        print(json.dumps(result_json(result, span)))
        return 0
    what = "reached" if result.reachable else f"NOT reachable: the closest tip is {1000 * result.distance:.4g} mm away"
    print(f"target {', '.join(f'{1000 * v:.4f}' for v in result.target)} mm: {what}")
    print("tensions [N]: " + ", ".join(f"{v:.6g}" for v in result.tensions)
          + f" (total {float(result.tensions.sum()):.6g} N)")
    print("tip [mm]:     " + ", ".join(f"{1000 * v:.4f}" for v in result.tip))
    print("theta [deg]:  " + ", ".join(f"{v:.4f}" for v in np.degrees(result.theta)))
    line = f"largest tip compliance {1000 * result.largest_compliance:.4g} mm/N"
    if span is not None:
        line += f"; over the tensions that hold the target {1000 * span[0]:.4g} to {1000 * span[1]:.4g} mm/N"
    print(line)
    if result.ill_conditioned:
        moved = "to no stable equilibrium" if not math.isfinite(result.precision_displacement) else \
            f"by {1000 * result.precision_displacement:.4g} mm"
        print(f"warning: ill-conditioned: tensions off by {COMMAND_PRECISION:g} of their value (about the sixth digit "
              f"printed) move the tip {moved} (more than {1000 * CONDITION_TOLERANCE:g} mm): the equilibrium is next to a fold, "
              f"at the edge of its branch or next to a joint limit, and commanding these tensions will not reliably put the tip there")
    warning = not_a_minimum(result)
    if warning is not None:
        print(warning)
    return 0


def _file(args: argparse.Namespace) -> int:
    if not args.output:
        raise InputError("--input needs --output (the CSV to write)")
    if args.orientation is not None:
        raise InputError("--orientation does not apply to --input: the CSV's columns qx..qw give it per row")
    if args.json:
        raise InputError("--json applies to --tip (a file's answers go to --output)")
    check_output(args.output, what="--output", inputs=[args.input, args.config], force=args.force)
    from ..analysis.inverse import InverseStatus, inverse_problem, solve_inverse_sequence
    settings, options = _settings(args)
    params = settings.robot
    inverse_problem(params, None, options)                      # the robot and the range checked before any row
    from ..io.measured import iter_targets_csv
    from ..io.writers import TensionsWriter
    chunks = iter_targets_csv(args.input)
    first = next(chunks)
    nc = params.n_cables
    n_rows, unreached, unanswered, not_minima = 0, 0, [], []
    start, sample = None, None
    with TensionsWriter(args.output, first.header, nc) as writer, \
            progress("inverse", "row", data_rows(args.input)) as update:
        for data in itertools.chain([first], chunks):              # in chunks: memory stays flat in the rows
            n = len(data)
            q = data.orientations
            if settings.base_orientation is not None and "qx" not in data.header:   # the file's mounting
                q = np.tile(np.asarray(settings.base_orientation, dtype=float), (n, 1))
            gravity = base_gravity(params, q) if options.gravity else np.zeros((n, 3))
            done = n_rows
            seq = solve_inverse_sequence(params, options, data.targets, gravity, start=start, sample=sample,
                                         progress=lambda i: update(done + i + 1) if (i + 1) % 64 == 0 else None)
            start, sample = seq.start, seq.sample
            ok = np.array([r.status is not InverseStatus.NO_STIFFNESS for r in seq.results])
            pick = lambda f, width: np.array([f(r) if good else np.full(width, math.nan)           # noqa: E731
                                              for r, good in zip(seq.results, ok)]).reshape(n, width)
            writer.write(data.rows, pick(lambda r: r.tensions, nc), pick(lambda r: r.tip, 3),
                         pick(lambda r: r.distance, 1)[:, 0], np.array([r.reachable for r in seq.results]),
                         pick(lambda r: r.largest_compliance, 1)[:, 0], ok,
                         np.array([r.ill_conditioned for r in seq.results]),
                         pick(lambda r: r.precision_displacement, 1)[:, 0])
            unanswered += [int(line) for line, good in zip(data.lines, ok) if not good]
            unreached += sum(1 for r, good in zip(seq.results, ok) if good and not r.reachable)
            not_minima += [int(line) for line, r, good in zip(data.lines, seq.results, ok)
                           if good and r.kkt is not None and not r.kkt.satisfied]
            n_rows += n
            update(n_rows)
    print(f"solved {n_rows - len(unanswered)} of {n_rows} targets -> {args.output}"
          + (f"; {unreached} not reachable (reachable false: the closest tip, its distance)" if unreached else "")
          + (f"; {len(not_minima)} not a minimum (the KKT conditions do not hold: at the edge of a branch of "
             f"equilibria or next to a fold; line(s) {', '.join(str(v) for v in not_minima[:10])}"
             f"{', ...' if len(not_minima) > 10 else ''})" if not_minima else ""))
    if unanswered:
        raise IncompleteResult(f"{len(unanswered)} row(s) of {args.input}: no tensions within the range make the tip "
                               f"as stiff as --max-compliance {options.max_compliance:g} m/N (line(s) "
                               f"{', '.join(str(v) for v in unanswered[:10])}); their cells are empty")
    return 0

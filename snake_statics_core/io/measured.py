"""Measured-data CSV (docs/CONVENTIONS.md, "Measured data"): read, validate, write estimates.

One row per static equilibrium; columns in any order:
``stamp`` [s] (optional), ``tension_1..tension_N`` [N] (required),
``qx, qy, qz, qw`` base orientation q_wb (optional, all four or none),
``tip_x, tip_y, tip_z`` [m] (optional, all three or none), and
``theta_1..theta_{n-1}`` [rad] (optional; an empty cell = not measured), and
``tip_force_x, tip_force_y, tip_force_z`` [N, base_link] (optional, all three
or none): an external tip force known for the row, on top of the robot's.
Unmeasured values are NaN in the arrays, with masks to tell them apart.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..errors import DataFormatError
from .outputs import atomic_output

__all__ = ["MeasuredData", "read_measured_csv", "write_estimates_csv", "write_table_csv", "COMPLIANCE_COLUMNS"]

FloatArray = npt.NDArray[np.float64]
_Q = ("qx", "qy", "qz", "qw")
_TIP = ("tip_x", "tip_y", "tip_z")
_FORCE = ("tip_force_x", "tip_force_y", "tip_force_z")
#: The 3 x 3 tip compliance columns of an estimates CSV, row-major: d p_tip,a / d F_b [m/N].
COMPLIANCE_COLUMNS = tuple(f"est_compliance_{a}{b}" for a in "xyz" for b in "xyz")


@dataclass(frozen=True)
class MeasuredData:
    """Rows of a measured-data file; rows = samples.

    Attributes
    ----------
    stamps : (n,) [s] or None
    tensions : (n, n_cables) [N]
    orientations : (n, 4) q_wb as (x, y, z, w); (0, 0, 0, 1) where not given.
    tips : (n, 3) [m] measured tips, NaN where not measured.
    thetas : (n, n_joints) [rad] measured angles, NaN where not measured.
    lines : (n,) the file line of each row (for messages).
    header : the file's columns, in order.
    rows : the raw cells of every row (to write them back unchanged).
    source : the file name.
    tip_forces : (n, 3) [N] known external tip forces, or None without those columns.
    """

    stamps: FloatArray | None
    tensions: FloatArray
    orientations: FloatArray
    tips: FloatArray
    thetas: FloatArray
    lines: npt.NDArray[np.int64]
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    source: str
    tip_forces: FloatArray | None = None

    def __len__(self) -> int:
        return int(self.tensions.shape[0])

    @property
    def tip_measured(self) -> npt.NDArray[np.bool_]:
        """(n,) rows whose tip was measured."""
        return np.all(np.isfinite(self.tips), axis=1)

    @property
    def theta_measured(self) -> npt.NDArray[np.bool_]:
        """(n, n_joints) which angles were measured."""
        return np.isfinite(self.thetas)


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise DataFormatError(f"{where}: not a number: {text!r}") from None
    if not math.isfinite(value):
        raise DataFormatError(f"{where}: must be finite, got {text!r}")
    return value


def read_measured_csv(path: str | Path, *, n_cables: int, n_joints: int,
                      require_measurement: bool = True) -> MeasuredData:
    """Read and validate a measured-data CSV.

    Parameters
    ----------
    path : file name
    n_cables, n_joints : int
        From the robot parameters: the file must have ``tension_1..tension_<n_cables>``
        and no ``theta_k`` beyond ``n_joints``.
    require_measurement : bool, default True
        Every row must hold a tip or at least one angle (as for a diagnosis);
        False for a file of inputs only (batch solving).

    Raises
    ------
    DataFormatError
        Naming the file, the line and the column of the first problem.
    """
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:       # a BOM (Excel's UTF-8) is not a column
            table = list(csv.reader(fh))
    except OSError as err:
        raise DataFormatError(f"{path}: cannot read: {err.strerror}") from err
    except UnicodeDecodeError as err:
        raise DataFormatError(f"{path}: not UTF-8 text") from err
    if not table:
        raise DataFormatError(f"{path}: empty file (a header line is required)")
    header = tuple(c.strip() for c in table[0])
    seen: set[str] = set()
    for c in header:
        if c in seen:
            raise DataFormatError(f"{path}:1: duplicate column {c!r}")
        seen.add(c)
    tension_cols = [f"tension_{j + 1}" for j in range(n_cables)]
    theta_pat = re.compile(r"theta_(\d+)$")
    tension_pat = re.compile(r"tension_(\d+)$")
    for c in header:
        m_t, m_th = tension_pat.match(c), theta_pat.match(c)
        if c in ("stamp", *_Q, *_TIP, *_FORCE):
            continue
        if m_t and 1 <= int(m_t.group(1)) <= n_cables:
            continue
        if m_th and 1 <= int(m_th.group(1)) <= n_joints:
            continue
        if m_t:
            raise DataFormatError(f"{path}:1: column {c!r}: the robot has {n_cables} cables")
        if m_th:
            raise DataFormatError(f"{path}:1: column {c!r}: the robot has joints 1..{n_joints}")
        raise DataFormatError(
            f"{path}:1: unknown column {c!r} (expected stamp, tension_1..tension_{n_cables}, "
            f"qx, qy, qz, qw, tip_x, tip_y, tip_z, theta_1..theta_{n_joints}, tip_force_x, tip_force_y, "
            f"tip_force_z)")
    missing = [c for c in tension_cols if c not in header]
    if missing:
        raise DataFormatError(f"{path}:1: missing column(s) {', '.join(missing)}")
    for group in (_Q, _TIP, _FORCE):
        present = [c for c in group if c in header]
        if present and len(present) != len(group):
            lack = [c for c in group if c not in header]
            raise DataFormatError(f"{path}:1: column(s) {', '.join(present)} need {', '.join(lack)} too")
    col = {c: i for i, c in enumerate(header)}
    theta_cols = {k: col.get(f"theta_{k + 1}") for k in range(n_joints)}
    body = [(i + 2, row) for i, row in enumerate(table[1:]) if any(cell.strip() for cell in row)]
    if not body:
        raise DataFormatError(f"{path}: no data rows")
    n = len(body)
    stamps = np.empty(n) if "stamp" in col else None
    T = np.empty((n, n_cables))
    Q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    tips = np.full((n, 3), np.nan)
    thetas = np.full((n, n_joints), np.nan)
    forces = np.zeros((n, 3)) if "tip_force_x" in col else None
    lines = np.empty(n, dtype=np.int64)
    rows = []
    for r, (line, row) in enumerate(body):
        if len(row) != len(header):
            raise DataFormatError(f"{path}:{line}: {len(row)} cells, the header has {len(header)}")
        cells = [c.strip() for c in row]
        rows.append(tuple(cells))
        lines[r] = line

        def value(name: str, *, optional: bool = False) -> float:
            text = cells[col[name]]
            if not text:
                if optional:
                    return math.nan
                raise DataFormatError(f"{path}:{line}: column {name!r} is empty")
            return _number(text, f"{path}:{line}: column {name!r}")

        if stamps is not None:
            stamps[r] = value("stamp")
        for j, name in enumerate(tension_cols):
            T[r, j] = value(name)
            if T[r, j] < 0.0:
                raise DataFormatError(f"{path}:{line}: column {name!r}: a tension must be >= 0 N, got {T[r, j]}")
        if "qw" in col:
            q = np.array([value(c) for c in _Q])
            norm = float(np.linalg.norm(q))
            if norm < 1e-9:
                raise DataFormatError(f"{path}:{line}: columns qx..qw: the quaternion cannot be normalised")
            Q[r] = q / norm
        if "tip_x" in col:
            tip = np.array([value(c, optional=True) for c in _TIP])
            if np.any(np.isnan(tip)) and not np.all(np.isnan(tip)):
                empty = [c for c, v in zip(_TIP, tip) if math.isnan(v)]
                raise DataFormatError(f"{path}:{line}: column {empty[0]!r} is empty but the tip's other coordinates are not")
            tips[r] = tip
        if forces is not None:
            forces[r] = [value(c) for c in _FORCE]
        for k, c in theta_cols.items():
            if c is not None:
                thetas[r, k] = value(f"theta_{k + 1}", optional=True)
        if require_measurement and np.all(np.isnan(tips[r])) and np.all(np.isnan(thetas[r])):
            raise DataFormatError(f"{path}:{line}: the row measures neither the tip nor any angle")
    return MeasuredData(stamps, T, Q, tips, thetas, lines, header, tuple(rows), str(path), forces)


def _cells(values: FloatArray) -> list[str]:
    return [repr(float(v)) for v in values]


def write_table_csv(path: str | Path, header: list[str], rows: list[list[str]]) -> None:
    """Write a CSV atomically (a temporary name beside ``path``, renamed when complete)."""
    with atomic_output(path) as tmp:
        with tmp.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)


def write_estimates_csv(path: str | Path, data: MeasuredData, theta: FloatArray, tip: FloatArray,
                        converged: npt.NDArray[np.bool_], *, unstable: npt.NDArray[np.bool_] | None = None,
                        compliance: FloatArray | None = None) -> None:
    """Write ``data``'s rows unchanged plus ``est_theta_*``, ``est_tip_*``, ``est_converged`` and ``est_unstable``.

    ``compliance`` (n, 3, 3) [m/N] adds :data:`COMPLIANCE_COLUMNS`. Rows whose
    solve did not converge get empty estimate cells (nothing made up).
    The file is written atomically.
    """
    n_joints = theta.shape[1]
    extra = [f"est_theta_{k + 1}" for k in range(n_joints)] + ["est_tip_x", "est_tip_y", "est_tip_z",
                                                               "est_converged", "est_unstable"]
    if compliance is not None:
        extra += list(COMPLIANCE_COLUMNS)
    flags = np.zeros(len(data), dtype=bool) if unstable is None else unstable
    out = []
    for i, row in enumerate(data.rows):
        if converged[i]:
            est = _cells(theta[i]) + _cells(tip[i]) + ["true", str(bool(flags[i])).lower()]
            if compliance is not None:
                est += _cells(compliance[i].reshape(9))
        else:
            est = [""] * (n_joints + 3) + ["false", ""] + ([""] * 9 if compliance is not None else [])
        out.append(list(row) + est)
    write_table_csv(path, list(data.header) + extra, out)

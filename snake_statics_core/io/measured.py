"""Measured-data CSV (docs/CONVENTIONS.md, "Measured data"): read and validate (the CSVs the commands write
are :mod:`.writers`').

One row per static equilibrium; columns in any order:
``stamp`` [s] (optional), ``tension_1..tension_N`` [N] (required),
``qx, qy, qz, qw`` base orientation q_wb (optional, all four or none),
``tip_x, tip_y, tip_z`` [m] (optional, all three or none), and
``theta_1..theta_{n-1}`` [rad] (optional; an empty cell = not measured), and
``tip_force_x, tip_force_y, tip_force_z`` [N, base_link] (optional, all three
or none): an external tip force known for the row, on top of the robot's.
Unmeasured values are NaN in the arrays, with masks to tell them apart.

A tip-target file (``inverse --input``) has ``tip_x, tip_y, tip_z`` [m] (required), ``qx..qw`` and ``stamp``
(optional).
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import numpy.typing as npt

from ..errors import DataFormatError
from ..model.geometry import unit_quaternions
from ..model.limits import MAX_POSITION, MAX_TENSION, MAX_TIP_FORCE
from ..model.measured import MeasuredSet
from .numbers import number

__all__ = ["MeasuredData", "read_measured_csv", "iter_measured_csv", "TargetData", "iter_targets_csv"]

FloatArray = npt.NDArray[np.float64]
_Q = ("qx", "qy", "qz", "qw")
_TIP = ("tip_x", "tip_y", "tip_z")
_FORCE = ("tip_force_x", "tip_force_y", "tip_force_z")


@dataclass(frozen=True)
class MeasuredData(MeasuredSet):
    """The samples of a measured-data file (a :class:`~snake_statics_core.model.measured.MeasuredSet`) with
    where they came from.

    Attributes (beyond the measured set's)
    ----------
    lines : (n,) the file line of each row (for messages).
    header : the file's columns, in order.
    rows : every row's line as it was in the file (to write it back unchanged).
    source : the file name.
    """

    lines: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    header: tuple[str, ...] = ()
    rows: tuple[str, ...] = ()
    source: str = ""


def _row_quaternion(cells: list[float], where: str) -> FloatArray:
    """A row's qx..qw, normalised, or DataFormatError at ``where`` (file:line)."""
    unit, norm = unit_quaternions(np.array(cells))
    if norm < 1e-9:
        raise DataFormatError(f"{where}: columns qx..qw: the quaternion cannot be normalised")
    return unit


def _number(text: str, where: str) -> float:
    try:
        value = number(text)
    except ValueError:
        raise DataFormatError(f"{where}: not a number: {text!r}") from None
    if not math.isfinite(value):
        raise DataFormatError(f"{where}: must be finite, got {text!r}")
    return value


def read_measured_csv(path: str | Path, *, n_cables: int, n_joints: int,
                      require_measurement: bool = True) -> MeasuredData:
    """Read and validate a whole measured-data CSV (see :func:`iter_measured_csv`).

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
    chunks = list(iter_measured_csv(path, n_cables=n_cables, n_joints=n_joints,
                                    require_measurement=require_measurement))
    if len(chunks) == 1:
        return chunks[0]
    first = chunks[0]
    cat = lambda name: np.concatenate([getattr(c, name) for c in chunks])      # noqa: E731
    return MeasuredData(cat("tensions"), cat("orientations"), cat("tips"), cat("thetas"),
                        None if first.stamps is None else cat("stamps"),
                        None if first.tip_forces is None else cat("tip_forces"), lines=cat("lines"),
                        header=first.header, rows=tuple(r for c in chunks for r in c.rows), source=first.source)


class _Columns:
    """The validated header of a measured-data CSV and where each quantity sits."""

    def __init__(self, path: Path, header: tuple[str, ...], n_cables: int, n_joints: int) -> None:
        seen: set[str] = set()
        for c in header:
            if c in seen:
                raise DataFormatError(f"{path}:1: duplicate column {c!r}")
            seen.add(c)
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
        self.tension_cols = [f"tension_{j + 1}" for j in range(n_cables)]
        missing = [c for c in self.tension_cols if c not in header]
        if missing:
            raise DataFormatError(f"{path}:1: missing column(s) {', '.join(missing)}")
        for group in (_Q, _TIP, _FORCE):
            present = [c for c in group if c in header]
            if present and len(present) != len(group):
                lack = [c for c in group if c not in header]
                raise DataFormatError(f"{path}:1: column(s) {', '.join(present)} need {', '.join(lack)} too")
        self.header = header
        self.col = {c: i for i, c in enumerate(header)}
        self.theta_cols = {k: self.col.get(f"theta_{k + 1}") for k in range(n_joints)}
        self.n_joints = n_joints


#: [bytes] of lines the reader takes at a time (about 2,000 rows of a typical CSV)
_READ_BYTES = 1 << 18


def iter_measured_csv(path: str | Path, *, n_cables: int, n_joints: int, require_measurement: bool = True,
                      chunk_rows: int = 8192) -> Iterator[MeasuredData]:
    """Read a measured-data CSV in chunks of ``chunk_rows`` rows, each a :class:`MeasuredData`.

    Memory stays flat in the file's length. A chunk of plain numbers is read
    by numpy in one call and checked as arrays; a chunk with anything else
    (empty cells, quoting, a bad value) goes through the row-by-row reader,
    whose errors name the file, the line and the column. ``rows`` of each
    chunk are its lines as they were (to write them back unchanged).
    """
    path = Path(path)
    for cols, numbers, texts in _csv_chunks(path, chunk_rows, lambda header: _Columns(path, header, n_cables, n_joints)):
        yield _parse_block(path, cols, numbers, texts, require_measurement)


def _csv_chunks(path: Path, chunk_rows: int, columns: Callable[[tuple[str, ...]], Any]
                ) -> Iterator[tuple[Any, list[int], list[str]]]:
    """A CSV's validated header (``columns(header cells)``) with chunks of at most ``chunk_rows`` data lines: (the
    columns, their line numbers, their texts); blank lines are no rows, a UTF-8 BOM is no column; an empty
    file, one without a header or one without rows is a DataFormatError naming it."""
    try:
        fh = path.open(newline="", encoding="utf-8-sig")           # a BOM (Excel's UTF-8) is not a column
    except OSError as err:
        raise DataFormatError(f"{path}: cannot read: {err.strerror}") from err
    with fh:
        try:
            first, line_no = fh.readline(), 1
            while first and not first.strip():                       # blank lines before the header
                first, line_no = fh.readline(), line_no + 1
            try:
                header_cells = next(csv.reader([first]), None) if first.strip() else None
            except csv.Error as err:
                raise DataFormatError(f"{path}:{line_no}: the header is not a CSV row: {err}") from None
            if header_cells is None:
                raise DataFormatError(f"{path}: empty file (a header line is required)" if line_no == 1 else
                                      f"{path}: {line_no - 1} blank line(s) and no header line")
            cols = columns(tuple(c.strip() for c in header_cells))
            any_rows = False
            numbers: list[int] = []                                  # the lines waiting for a chunk
            texts: list[str] = []
            while batch := fh.readlines(_READ_BYTES):                # lines a batch at a time (no loop per line)
                got = [t.rstrip("\r\n") for t in batch]
                first_no, line_no = line_no + 1, line_no + len(got)
                blank = [i for i, t in enumerate(got) if not t.strip().strip(",")]  # (only separators: no row)
                if blank:
                    drop = set(blank)
                    numbers += [first_no + i for i in range(len(got)) if i not in drop]
                    texts += [t for i, t in enumerate(got) if i not in drop]
                else:
                    numbers += range(first_no, line_no + 1)
                    texts += got
                while len(texts) >= chunk_rows:
                    yield cols, numbers[:chunk_rows], texts[:chunk_rows]
                    any_rows = True
                    del numbers[:chunk_rows], texts[:chunk_rows]
            if texts:
                yield cols, numbers, texts
                any_rows = True
        except UnicodeDecodeError as err:
            raise DataFormatError(f"{path}: not UTF-8 text") from err
        except OSError as err:
            raise DataFormatError(f"{path}: cannot read: {err.strerror}") from err
    if not any_rows:
        raise DataFormatError(f"{path}: no data rows")


def _parse_block(path: Path, cols: _Columns, numbers: list[int], rows: list[str], require_measurement: bool
                 ) -> MeasuredData:
    """One chunk: its lines' numbers in the file and their texts."""
    lines = np.array(numbers, dtype=np.int64)
    texts = tuple(rows)
    try:
        values = np.loadtxt(io.StringIO("\n".join(texts)), delimiter=",", dtype=float, ndmin=2, comments=None)
    except ValueError:
        values = None
    if values is not None and values.shape == (len(texts), len(cols.header)) and np.all(np.isfinite(values)):
        fast = _from_array(path, cols, values, lines, texts, require_measurement)
        if fast is not None:
            return fast
    return _parse_rows(path, cols, list(zip(numbers, texts)), require_measurement)


def _from_array(path: Path, cols: _Columns, values: FloatArray, lines: npt.NDArray[np.int64],
                texts: tuple[str, ...], require_measurement: bool) -> MeasuredData | None:
    """A chunk of finite numbers as arrays; None when a check fails (the row reader then names it)."""
    c = cols.col
    n = len(values)
    T = values[:, [c[name] for name in cols.tension_cols]]
    if np.any(T < 0.0) or np.any(T > MAX_TENSION):
        return None
    Q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    if "qw" in c:
        Q, norm = unit_quaternions(values[:, [c[name] for name in _Q]])
        if np.any(norm < 1e-9):
            return None
    tips = values[:, [c[name] for name in _TIP]] if "tip_x" in c else np.full((n, 3), np.nan)
    if np.any(np.abs(tips) > MAX_POSITION):
        return None
    thetas = np.full((n, cols.n_joints), np.nan)
    for k, i in cols.theta_cols.items():
        if i is not None:
            thetas[:, k] = values[:, i]
    if require_measurement and "tip_x" not in c and all(i is None for i in cols.theta_cols.values()):
        return None
    stamps = values[:, c["stamp"]] if "stamp" in c else None
    forces = values[:, [c[name] for name in _FORCE]] if "tip_force_x" in c else None
    if forces is not None and np.any(np.abs(forces) > MAX_TIP_FORCE):
        return None
    return MeasuredData(T, Q, tips, thetas, stamps, forces, lines=lines, header=cols.header, rows=texts,
                        source=str(path))


def _parse_rows(path: Path, cols: _Columns, block: list[tuple[int, str]], require_measurement: bool
                ) -> MeasuredData:
    """The row-by-row reader: every cell checked, errors naming the file, the line and the column."""
    header, col, n_joints = cols.header, cols.col, cols.n_joints
    n = len(block)
    stamps = np.empty(n) if "stamp" in col else None
    T = np.empty((n, len(cols.tension_cols)))
    Q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    tips = np.full((n, 3), np.nan)
    thetas = np.full((n, n_joints), np.nan)
    forces = np.zeros((n, 3)) if "tip_force_x" in col else None
    lines = np.empty(n, dtype=np.int64)
    for r, (line, text) in enumerate(block):
        try:
            row = next(csv.reader([text]))
        except csv.Error as err:                       # e.g. a cell beyond the csv module's field size limit
            raise DataFormatError(f"{path}:{line}: not a CSV row: {err}") from None
        if len(row) != len(header):
            raise DataFormatError(f"{path}:{line}: {len(row)} cells, the header has {len(header)}")
        cells = [cell.strip() for cell in row]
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
        for j, name in enumerate(cols.tension_cols):
            T[r, j] = value(name)
            if T[r, j] < 0.0:
                raise DataFormatError(f"{path}:{line}: column {name!r}: a tension must be >= 0 N, got {T[r, j]}")
            if T[r, j] > MAX_TENSION:
                raise DataFormatError(f"{path}:{line}: column {name!r}: a tension must be at most {MAX_TENSION:g} N, "
                                      f"got {T[r, j]}")
        if "qw" in col:
            Q[r] = _row_quaternion([value(c) for c in _Q], f"{path}:{line}")
        if "tip_x" in col:
            tip = np.array([value(c, optional=True) for c in _TIP])
            if np.any(np.isnan(tip)) and not np.all(np.isnan(tip)):
                empty = [c for c, v in zip(_TIP, tip) if math.isnan(v)]
                raise DataFormatError(f"{path}:{line}: column {empty[0]!r} is empty but the tip's other coordinates are not")
            for c, v in zip(_TIP, tip):
                if abs(v) > MAX_POSITION:
                    raise DataFormatError(f"{path}:{line}: column {c!r}: a tip coordinate must be within "
                                          f"+-{MAX_POSITION:g} m, got {v}")
            tips[r] = tip
        if forces is not None:
            forces[r] = [value(c) for c in _FORCE]
            for c, v in zip(_FORCE, forces[r]):
                if abs(v) > MAX_TIP_FORCE:
                    raise DataFormatError(f"{path}:{line}: column {c!r}: a tip force must be within "
                                          f"+-{MAX_TIP_FORCE:g} N, got {v}")
        for k, c in cols.theta_cols.items():
            if c is not None:
                thetas[r, k] = value(f"theta_{k + 1}", optional=True)
        if require_measurement and np.all(np.isnan(tips[r])) and np.all(np.isnan(thetas[r])):
            raise DataFormatError(f"{path}:{line}: the row measures neither the tip nor any angle")
    return MeasuredData(T, Q, tips, thetas, stamps, forces, lines=lines, header=header,
                        rows=tuple(t for _, t in block), source=str(path))


# ---- tip targets (``inverse --input``) and the tensions that hold them (``inverse --output``) -------------------
@dataclass(frozen=True)
class TargetData:
    """The rows of a tip-target CSV (docs/CONVENTIONS.md, "Inverse statics"): ``targets`` (n, 3) [m, base_link],
    ``orientations`` (n, 4) q_wb (ground-mounted where the file has none), ``stamps`` (n,) [s] or None, with
    ``lines``, ``header``, ``rows`` and ``source`` as :class:`MeasuredData` has them."""

    targets: FloatArray
    orientations: FloatArray
    stamps: FloatArray | None
    lines: npt.NDArray[np.int64]
    header: tuple[str, ...]
    rows: tuple[str, ...]
    source: str

    def __len__(self) -> int:
        return len(self.targets)


class _TargetColumns:
    """The validated header of a tip-target CSV: ``tip_x, tip_y, tip_z`` (required), ``qx..qw`` and ``stamp``
    (optional), in any order."""

    def __init__(self, path: Path, header: tuple[str, ...]) -> None:
        seen: set[str] = set()
        for c in header:
            if c in seen:
                raise DataFormatError(f"{path}:1: duplicate column {c!r}")
            seen.add(c)
            if c not in ("stamp", *_Q, *_TIP):
                raise DataFormatError(f"{path}:1: unknown column {c!r} (a target file has tip_x, tip_y, tip_z, "
                                      f"optional qx, qy, qz, qw and optional stamp)")
        missing = [c for c in _TIP if c not in header]
        if missing:
            raise DataFormatError(f"{path}:1: missing column(s) {', '.join(missing)} (the target, m in base_link)")
        present = [c for c in _Q if c in header]
        if present and len(present) != 4:
            raise DataFormatError(f"{path}:1: column(s) {', '.join(present)} need "
                                  f"{', '.join(c for c in _Q if c not in header)} too")
        self.header = header
        self.col = {c: i for i, c in enumerate(header)}


def iter_targets_csv(path: str | Path, *, chunk_rows: int = 8192) -> Iterator[TargetData]:
    """Read a tip-target CSV in chunks of ``chunk_rows`` rows, each a :class:`TargetData`; every cell checked (a
    number, finite; a target within +-MAX_POSITION m; a quaternion that can be normalised), errors naming the
    file, the line and the column."""
    path = Path(path)
    for cols, numbers, texts in _csv_chunks(path, chunk_rows, lambda header: _TargetColumns(path, header)):
        yield _parse_targets(path, cols, numbers, texts)


def _parse_targets(path: Path, cols: _TargetColumns, numbers: list[int], texts: list[str]) -> TargetData:
    col, header = cols.col, cols.header
    n = len(texts)
    P = np.empty((n, 3))
    Q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    stamps = np.empty(n) if "stamp" in col else None
    for r, (line, text) in enumerate(zip(numbers, texts)):
        try:
            row = next(csv.reader([text]))
        except csv.Error as err:
            raise DataFormatError(f"{path}:{line}: not a CSV row: {err}") from None
        if len(row) != len(header):
            raise DataFormatError(f"{path}:{line}: {len(row)} cells, the header has {len(header)}")
        cells = [cell.strip() for cell in row]

        def value(name: str) -> float:
            if not cells[col[name]]:
                raise DataFormatError(f"{path}:{line}: column {name!r} is empty")
            return _number(cells[col[name]], f"{path}:{line}: column {name!r}")

        for k, name in enumerate(_TIP):
            P[r, k] = value(name)
            if abs(P[r, k]) > MAX_POSITION:
                raise DataFormatError(f"{path}:{line}: column {name!r}: a target coordinate must be within "
                                      f"+-{MAX_POSITION:g} m, got {P[r, k]}")
        if "qw" in col:
            Q[r] = _row_quaternion([value(c) for c in _Q], f"{path}:{line}")
        if stamps is not None:
            stamps[r] = value("stamp")
    return TargetData(P, Q, stamps, np.array(numbers, dtype=np.int64), header, tuple(texts), str(path))

"""The CSVs the commands write, chunk by chunk and atomically (docs/CONVENTIONS.md, "Output CSVs"):
``solve --input``'s estimates (:class:`EstimatesWriter`), ``replay --csv``'s (:class:`StampedEstimatesWriter`),
``estimate-force``'s (:class:`ForceEstimatesWriter`), ``inverse --input``'s tensions (:class:`TensionsWriter`),
and a whole table at once (:func:`write_table_csv`). Each input line is written back unchanged, then the
estimates; numbers by the compiled :mod:`.csvtext` (the bytes of ``'%.17g' % x`` or of ``repr``); empty cells
where a row has no answer (nothing made up).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from . import csvtext
from .outputs import atomic_output

if TYPE_CHECKING:
    from .measured import MeasuredData

__all__ = ["write_table_csv", "EstimatesWriter", "StampedEstimatesWriter", "ForceEstimatesWriter", "TensionsWriter",
           "estimate_columns", "tension_columns", "COMPLIANCE_COLUMNS", "FORCE_COLUMNS"]

FloatArray = npt.NDArray[np.float64]
#: The 3 x 3 tip compliance columns of an estimates CSV, row-major: d p_tip,a / d F_b [m/N].
COMPLIANCE_COLUMNS = tuple(f"est_compliance_{a}{b}" for a in "xyz" for b in "xyz")
#: The columns ``estimate-force`` adds to the input's: the force [N], its covariance's upper triangle [N^2],
#: chi^2, its degrees of freedom and whether the fit converged.
FORCE_COLUMNS = ("est_force_x", "est_force_y", "est_force_z", "cov_force_xx", "cov_force_xy", "cov_force_xz",
                 "cov_force_yy", "cov_force_yz", "cov_force_zz", "est_force_chi2", "est_force_dof",
                 "est_force_converged")
_UPPER = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def write_table_csv(path: str | Path, header: list[str], rows: list[list[str]]) -> None:
    """Write a CSV atomically (a temporary name beside ``path``, renamed when complete)."""
    with atomic_output(path) as tmp:
        with tmp.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)


def estimate_columns(n_joints: int, compliance: bool) -> list[str]:
    """The columns ``solve --input`` adds to the input's."""
    extra = [f"est_theta_{k + 1}" for k in range(n_joints)] + ["est_tip_x", "est_tip_y", "est_tip_z",
                                                               "est_converged", "est_unstable"]
    return extra + (list(COMPLIANCE_COLUMNS) if compliance else [])


class _StreamingCsv:
    """A CSV written chunk by chunk as a context manager: it appears (atomically) only when the block ends
    without error. Subclasses give ``_header_cells``, their ``write`` and the line ending."""

    eol = "\n"

    def __init__(self, path: str | Path) -> None:
        self._path = path

    def _header_cells(self) -> list[str]:
        raise NotImplementedError

    def __enter__(self):
        self._atomic = atomic_output(self._path)
        self._fh = self._atomic.__enter__().open("w", newline="", encoding="utf-8")
        buf = io.StringIO()
        csv.writer(buf, lineterminator=self.eol).writerow(self._header_cells())
        self._fh.write(buf.getvalue())
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            self._fh.close()
        finally:
            self._atomic.__exit__(*exc)


class EstimatesWriter(_StreamingCsv):
    """Writes ``solve --input``'s CSV chunk by chunk: each input line unchanged, then the estimates.

    Rows whose solve did not converge get empty estimate cells (nothing made up).
    """

    def __init__(self, path: str | Path, header: tuple[str, ...], n_joints: int, compliance: bool) -> None:
        super().__init__(path)
        self._header, self._nj, self._compliance = header, n_joints, compliance

    def _header_cells(self) -> list[str]:
        return list(self._header) + estimate_columns(self._nj, self._compliance)

    def write(self, data: MeasuredData, theta: FloatArray, tip: FloatArray, converged: npt.NDArray[np.bool_],
              unstable: npt.NDArray[np.bool_], compliance: FloatArray | None = None) -> None:
        # each number as '%.17g' % x (17 significant digits, read back as the same double), formatted by
        # csvtext.rows, a row at a time (the compiled form of that expression, byte for byte)
        n = len(theta)
        empty = "," * (self._nj + 3) + "false," + ("," * 9 if self._compliance else "")
        main = csvtext.rows(n, self._nj + 3, np.ascontiguousarray(np.hstack([theta, tip]), dtype=float))
        flags = [",true,true" if u else ",true,false" for u in unstable.tolist()]   # (lists: no numpy scalars)
        if self._compliance:
            extra = csvtext.rows(n, 9, np.ascontiguousarray(compliance, dtype=float).reshape(n, 9))
            out = [f"{line},{m}{f},{x}\n" if ok else f"{line},{empty}\n"
                   for line, m, f, x, ok in zip(data.rows, main, flags, extra, converged.tolist())]
        else:
            out = [f"{line},{m}{f}\n" if ok else f"{line},{empty}\n"
                   for line, m, f, ok in zip(data.rows, main, flags, converged.tolist())]
        self._fh.write("".join(out))


class StampedEstimatesWriter(_StreamingCsv):
    """Writes ``replay --csv`` chunk by chunk: per tension message its stamp [s], the estimated angles and tip,
    converged and unstable (empty estimate cells where it did not converge)."""

    eol = "\r\n"                                       # as the csv module writes (the file's form so far)

    def __init__(self, path: str | Path, n_joints: int) -> None:
        super().__init__(path)
        self._nj = n_joints

    def _header_cells(self) -> list[str]:
        return ["stamp"] + estimate_columns(self._nj, False)

    def write(self, stamps: npt.NDArray[np.int64], theta: FloatArray, tip: FloatArray,
              converged: npt.NDArray[np.bool_], unstable: npt.NDArray[np.bool_]) -> None:
        # each number as repr(x) writes it (the shortest digits that read back as the same double), formatted
        # by csvtext.rows a row at a time (the compiled form of that expression, byte for byte)
        n, eol = len(stamps), self.eol
        numbers = csvtext.rows(n, self._nj + 3, np.ascontiguousarray(np.hstack([theta, tip]), dtype=float), True)
        empty = ",".join([""] * (self._nj + 3) + ["false", ""])
        out = [f"{stamp // 10**9}.{stamp % 10**9:09d},{m},true,{'true' if u else 'false'}{eol}" if ok
               else f"{stamp // 10**9}.{stamp % 10**9:09d},{empty}{eol}"
               for stamp, m, ok, u in zip(np.asarray(stamps, dtype=np.int64).tolist(), numbers, converged.tolist(),
                                          unstable.tolist())]
        self._fh.write("".join(out))


class ForceEstimatesWriter(_StreamingCsv):
    """Writes ``estimate-force``'s CSV chunk by chunk: each input line unchanged, then :data:`FORCE_COLUMNS`
    (empty cells and ``false`` where the fit did not converge: nothing made up)."""

    def __init__(self, path: str | Path, header: tuple[str, ...]) -> None:
        super().__init__(path)
        self._header = header

    def _header_cells(self) -> list[str]:
        return list(self._header) + list(FORCE_COLUMNS)

    def write(self, lines: tuple[str, ...], force: FloatArray, covariance: FloatArray, chi2: FloatArray,
              dof: npt.NDArray[np.int64], converged: npt.NDArray[np.bool_]) -> None:
        """One chunk: the input ``lines``, force (n, 3) [N], covariance (n, 3, 3) [N^2], chi2 (n,), dof (n,)
        and converged (n,)."""
        # each number as repr(x) writes it (the shortest digits that read back as the same double), formatted by
        # csvtext.rows a row at a time (the compiled form of that expression, byte for byte)
        n = len(lines)
        cov = np.asarray(covariance, dtype=float)
        values = np.hstack([np.asarray(force, dtype=float), np.stack([cov[:, a, b] for a, b in _UPPER], axis=1),
                            np.asarray(chi2, dtype=float)[:, None]])
        numbers = csvtext.rows(n, 10, np.ascontiguousarray(values), True)
        empty = "," * 11 + "false"
        self._fh.write("".join(f"{line},{m},{d},true\n" if ok else f"{line},{empty}\n"
                               for line, m, d, ok in zip(lines, numbers, np.asarray(dof).tolist(),
                                                         np.asarray(converged).tolist())))


def tension_columns(n_cables: int) -> list[str]:
    """The columns ``inverse --input`` adds to the input's: the commanded tensions [N], the achieved tip [m],
    its distance to the target [m], whether the target is reached, the largest tip compliance [m/N], whether the
    answer is ill-conditioned and the tip's move [m] that says it."""
    return [f"tension_{j + 1}" for j in range(n_cables)] + ["est_tip_x", "est_tip_y", "est_tip_z", "distance",
                                                             "reachable", "largest_compliance", "ill_conditioned",
                                                             "precision_displacement"]


class TensionsWriter(_StreamingCsv):
    """Writes ``inverse --input``'s CSV chunk by chunk: each input line unchanged, then :func:`tension_columns`
    (empty cells and ``false`` where a row has no answer: nothing made up)."""

    def __init__(self, path: str | Path, header: tuple[str, ...], n_cables: int) -> None:
        super().__init__(path)
        self._header, self._nc = header, n_cables

    def _header_cells(self) -> list[str]:
        return list(self._header) + tension_columns(self._nc)

    def write(self, lines: tuple[str, ...], tensions: FloatArray, tips: FloatArray, distance: FloatArray,
              reachable: npt.NDArray[np.bool_], compliance: FloatArray, answered: npt.NDArray[np.bool_],
              ill_conditioned: npt.NDArray[np.bool_], moved: FloatArray) -> None:
        """One chunk: the input ``lines``, tensions (n, nc) [N], tips (n, 3) [m], distance (n,) [m], reachable (n,),
        the largest compliance (n,) [m/N], which rows have an answer (n,), whether each is ill-conditioned (n,) and
        the precision displacement (n,) [m] (``inf``: no stable equilibrium there)."""
        # each number as repr(x) writes it (the shortest digits that read back as the same double), by csvtext.rows
        n = len(lines)
        values = np.hstack([np.asarray(tensions, dtype=float), np.asarray(tips, dtype=float),
                            np.asarray(distance, dtype=float)[:, None]])
        numbers = csvtext.rows(n, self._nc + 4, np.ascontiguousarray(values), True)
        extra = csvtext.rows(n, 1, np.ascontiguousarray(np.asarray(compliance, dtype=float)[:, None]), True)
        last = csvtext.rows(n, 1, np.ascontiguousarray(np.asarray(moved, dtype=float)[:, None]), True)
        empty = "," * (self._nc + 4) + "false,,,"
        self._fh.write("".join(f"{line},{m},{'true' if r else 'false'},{c},{'true' if bad else 'false'},{d}\n" if ok
                               else f"{line},{empty}\n"
                               for line, m, r, c, ok, bad, d in zip(lines, numbers, np.asarray(reachable).tolist(),
                                                                     extra, np.asarray(answered).tolist(),
                                                                     np.asarray(ill_conditioned).tolist(), last)))

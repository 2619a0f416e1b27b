"""The summary of a dataset replay (``replay --out-dir DIR --summary FILE.csv``): one row per recording.

Columns, in this order (docs/CONVENTIONS.md, "Output CSVs"): ``recording`` (the path of the input
recording), ``status`` (``replayed``, ``skipped``: its outputs were complete, or ``failed``), ``messages``
(the recording's messages, every topic), ``tensions`` (its tension messages), ``estimates`` (those
estimated), ``written`` (messages in the output recording), ``rejected_<reason>`` for every reason of
:class:`~snake_statics_core.errors.Rejection` (a fixed set, in the enum's order: the messages not used, by
why), ``seconds`` (the replay's wall time in its worker) and ``error`` (the one-line error of a recording
that failed). An empty cell is not known: a skipped recording is not read again, and a failed one may have
failed before its counts were made.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Iterable, Mapping

from ..errors import Rejection
from .outputs import write_text

__all__ = ["SUMMARY_COLUMNS", "write_summary"]

#: The summary's columns, in order.
SUMMARY_COLUMNS = ("recording", "status", "messages", "tensions", "estimates", "written",
                   *(f"rejected_{r.value}" for r in Rejection), "seconds", "error")
_COUNTS = ("messages", "tensions", "estimates", "written")


def write_summary(path: str | Path, rows: Iterable[Mapping[str, object]]) -> None:
    """Write the summary atomically: each row a mapping with ``recording``, ``status``, the counts
    (``messages``, ``tensions``, ``estimates``, ``written``: int or None), ``rejected`` ({reason key: count},
    None when not known), ``seconds`` (float or None) and ``error`` (str)."""
    buf = io.StringIO()
    out = csv.writer(buf, lineterminator="\n")
    out.writerow(SUMMARY_COLUMNS)
    for row in rows:
        rejected = row.get("rejected")
        unknown = sorted(set(rejected or {}) - {r.value for r in Rejection})
        if unknown:
            raise ValueError(f"summary of {row['recording']}: rejection keys {unknown} are not Rejection values")
        seconds = row.get("seconds")
        out.writerow([str(row["recording"]), str(row["status"]),
                      *("" if row.get(k) is None else int(row[k]) for k in _COUNTS),    # type: ignore[call-overload]
                      *("" if rejected is None else int(rejected.get(r.value, 0)) for r in Rejection),
                      "" if seconds is None else f"{float(seconds):.3f}",             # type: ignore[arg-type]
                      " ".join(str(row.get("error") or "").split())])
    write_text(path, buf.getvalue())

"""Offline replay throughput: tension messages per second for the 12-link robot.

    python benchmarks/replay.py [--messages 5000] [--storage mcap] [--json OUT.json]

Writes a recording of a slow tension sweep with a turning base (orientation
at 1/10 the tension rate), replays it with the batched solver and prints the
figures: read + solve + write, and the stages separately.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from snake_statics_core.model import paper_data
from snake_statics_core.io import messages as M
from snake_statics_core.io.bag import jazzy_typestore, recording_messages, write_messages  # noqa: E402
from snake_statics_core.app.replay import replay


def make_recording(path: Path, n: int, storage: str) -> None:
    ts = jazzy_typestore()
    types = M.rosbags_types(ts)
    t0 = 1_700_000_000 * 10**9
    items = []
    for i in range(n):
        t = t0 + i * 1_000_000                                    # 1 kHz
        if i % 10 == 0:
            a = np.pi * i / n
            items.append(("base_orientation", t - 1, M.orientation(types, t - 1, np.array([np.sin(a / 2), 0, 0, np.cos(a / 2)]))))
        s = i / n
        items.append(("cable_tensions", t, M.tensions(types, t, np.array([0.98 + 2 * s, 0.98, 0.98 + s, 1.96 + 2 * (1 - s)]))))
    write_messages(path, items, storage=storage)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--messages", type=int, default=5000, help="tension messages in the recording")
    ap.add_argument("--storage", default="mcap", choices=("mcap", "sqlite3"))
    ap.add_argument("--json", help="write the figures as JSON")
    args = ap.parse_args(argv)
    params = paper_data.experiment_robot()
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "in"
        make_recording(src, args.messages, args.storage)
        t = time.perf_counter()
        info: dict[str, int] = {}
        for _ in recording_messages(src, info=info):
            pass
        t_read = time.perf_counter() - t
        t = time.perf_counter()
        res = replay(src, params, Path(tmp) / "out", storage=args.storage)
        t_all = time.perf_counter() - t
    n = res.counts["tensions"]
    figures = {"robot": "12-link (Tables 3-4)", "storage": args.storage, "tension_messages": n,
               "messages_in": info["n_messages"], "messages_written": res.n_written, "converged": int(res.converged.sum()),
               "replay_seconds": t_all, "tension_messages_per_second": n / t_all,
               "read_only_messages_per_second": info["n_messages"] / t_read}
    print(f"offline replay, {figures['robot']}, {args.storage}: {n} tension messages "
          f"({info['n_messages']} in, {res.n_written} written) in {t_all:.2f} s")
    print(f"  {figures['tension_messages_per_second']:.0f} tension messages/s end to end "
          f"(read + pair + solve + write); reading alone {figures['read_only_messages_per_second']:.0f} messages/s")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

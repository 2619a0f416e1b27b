"""Compare every output of two builds of the command line on the same inputs, byte for byte.

    python benchmarks/compare_outputs.py OTHER_SNAKE_STATICS [--rows 100000] [--seed 1]

Runs this environment's ``snake-statics`` and OTHER_SNAKE_STATICS (the executable of another build, for
instance the commit before in a worktree) on: ``solve --input --compliance`` of random rows (tensions
0.5-6 N, random base orientations, the 12-link robot), ``replay --csv`` of every bundled recording, and
``reproduce`` (Tables 1-3). Prints, per output (a recording: its messages), whether the bytes are equal and, where not, how many
numbers differ and by how much (absolute, and in units in the last place), so that a refactoring that
should not change results is checked, and one that moves them is measured.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def _run(cmd: list[str]) -> None:
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} exited {res.returncode}: {res.stderr[-2000:]}")


def _numbers(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    cells = np.array([[float(c) if c not in ("", "true", "false") else (np.nan if c == "" else float(c == "true"))
                       for c in row] for row in rows[1:]])
    return rows[0], cells


def _messages(bag: Path) -> list[tuple[str, str, int, bytes]]:
    """Every message of a recording, in order: (topic, type, log time [ns], CDR bytes). The files themselves are
    not compared: a recording's file embeds its own name (two equal replays written under two names differ)."""
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        return [(c.topic, c.msgtype, t, bytes(raw)) for c, t, raw in reader.messages()]


def _ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    spacing = np.spacing(np.maximum(np.abs(a), np.abs(b)))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(a == b, 0.0, np.abs(a - b) / spacing)


def compare_csv(name: str, mine: Path, other: Path) -> None:
    if mine.read_bytes() == other.read_bytes():
        print(f"{name}: identical bytes")
        return
    head_a, a = _numbers(mine)
    head_b, b = _numbers(other)
    if head_a != head_b or a.shape != b.shape:
        print(f"{name}: different columns or rows ({a.shape} against {b.shape})")
        return
    both_nan = np.isnan(a) & np.isnan(b)
    differ = ~both_nan & (a != b)
    rows = np.flatnonzero(differ.any(axis=1))
    print(f"{name}: {int(differ.sum())} of {a.size} numbers differ, in {rows.size} of {len(a)} rows")
    groups: dict[str, list[int]] = {}
    for j, h in enumerate(head_a):
        groups.setdefault(h.rstrip("0123456789_xyz").rstrip("_") or h, []).append(j)
    for group, cols in groups.items():
        d = differ[:, cols]
        if not d.any():
            continue
        diff = np.abs(a[:, cols] - b[:, cols])[d]
        ulp = _ulps(a[:, cols], b[:, cols])[d]
        print(f"    {group}: {int(d.sum())} numbers, at most {np.nanmax(diff):.3g} ({np.nanmax(ulp):.0f} ulp), "
              f"median {np.nanmedian(ulp):.0f} ulp")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", help="the other build's snake-statics executable")
    ap.add_argument("--rows", type=int, default=100_000)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    mine = str(Path(sys.executable).parent / "snake-statics")
    config = ROOT / "msg_examples" / "config" / "experiment_12link.yaml"
    rng = np.random.default_rng(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        T = rng.uniform(0.5, 6.0, (args.rows, 4))
        q = rng.normal(size=(args.rows, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        data = tmp / "rows.csv"
        np.savetxt(data, np.hstack([T, q]), delimiter=",", fmt="%.9g", comments="",
                   header="tension_1,tension_2,tension_3,tension_4,qx,qy,qz,qw")
        outs = {}
        for who, exe in (("mine", mine), ("other", args.other)):
            out = tmp / f"solve_{who}.csv"
            _run([exe, "solve", "--config", str(config), "--input", str(data), "--output", str(out), "--compliance"])
            outs[who] = out
        compare_csv(f"solve --input --compliance, {args.rows} random rows", outs["mine"], outs["other"])
        for rec in sorted((ROOT / "msg_examples" / "recordings").iterdir()):
            outs = {}
            for who, exe in (("mine", mine), ("other", args.other)):
                out = tmp / f"{rec.name}_{who}.csv"
                _run([exe, "replay", str(rec), "--config", str(config), "--out", str(tmp / f"{rec.name}_{who}"),
                      "--csv", str(out)])
                outs[who] = out
            compare_csv(f"replay --csv {rec.name}", outs["mine"], outs["other"])
            mine_msgs, other_msgs = (_messages(tmp / f"{rec.name}_{who}") for who in ("mine", "other"))
            print(f"replay {rec.name} (recording, {len(mine_msgs)} messages): " + (
                "identical messages (topic, type, time, CDR bytes)" if mine_msgs == other_msgs else
                f"the messages differ ({sum(a != b for a, b in zip(mine_msgs, other_msgs))} of them, "
                f"{len(mine_msgs)} against {len(other_msgs)})"))
        tables = [subprocess.run([exe, "reproduce"], capture_output=True, text=True, check=False).stdout
                  for exe in (mine, args.other)]
        print("reproduce (Tables 1-3): " + ("identical text" if tables[0] == tables[1] else "the text differs"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``snake-statics replay REC... --out-dir DIR``: many recordings at once, one Dask task each.

The options of the single replay apply to every recording; the work is :mod:`snake_statics_core.parallel`'s
(the task list, the skip rule, the engine). One bar over all recordings, each failure one ``error:`` line as
it comes, a summary at the end; exit 1 if any recording failed.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..errors import FailedRecordings, InputError
from ..io.outputs import check_output, mark_kept, probe_writable
from .args import check_cluster_options
from .progress import progress, say

__all__ = ["run_dataset"]


def run_dataset(args: argparse.Namespace) -> int:
    from ..parallel import Engine, ReplayJob, Status, find_recordings, plan_dataset, replay_dataset
    from .allocator import keep_freed_memory
    from .replay import replay_settings
    if args.csv is not None:
        raise InputError("--csv is for one recording into --out: with --out-dir give --csv-dir DIR (each "
                         "recording's estimates as DIR/NAME.csv)")
    check_cluster_options(args.jobs, args.scheduler, "tasks")
    recordings = find_recordings(args.in_bag)
    inputs = [*args.in_bag, args.config]
    if args.summary is not None:
        check_output(args.summary, what="--summary", inputs=inputs, force=args.force)
    params, settings, topics, frame = replay_settings(args)
    tasks = plan_dataset(recordings, args.out_dir, args.csv_dir, force=args.force, inputs=inputs,
                         others={"--summary": args.summary})      # (settles what a killed run left: last check)
    job = ReplayJob(params, settings, topics, args.storage, frame, args.force)
    todo = [t for t in tasks if args.force or not t.complete]
    for folder, what in ((args.out_dir, "--out-dir"), (args.csv_dir, "--csv-dir")):
        if folder is not None and todo:               # writable before any work (a task makes it if missing)
            probe_writable(folder if Path(folder).is_dir() else Path(folder).parent, what)
    jobs = None if args.scheduler is not None else min(args.jobs or _cores(), max(len(todo), 1))
    engine = Engine(jobs=jobs, scheduler=args.scheduler, setup=keep_freed_memory,
                    quiet=not getattr(args, "debug", False))
    started = time.monotonic()
    with progress("replay", "msg") as update:
        def moved(p) -> None:
            rate = p.recordings / max(time.monotonic() - started, 1e-9)
            update(p.messages, p.messages_total, f"{p.recordings}/{p.recordings_total} recordings, {rate:.2g} rec/s")

        def finished(result) -> None:
            if result.status is Status.FAILED:
                say(f"error: {result.error}")
            elif result.status is Status.REPLAYED:
                mark_kept(result.outputs)               # complete: kept, whatever ends the run

        results = replay_dataset(tasks, job, engine, progress=moved, on_result=finished)
    counts = {s: sum(r.status is s for r in results) for s in Status}
    estimates = sum(r.estimates or 0 for r in results if r.status is Status.REPLAYED)
    tensions = sum(r.tensions or 0 for r in results if r.status is Status.REPLAYED)
    where = "" if not todo else f" on {engine.where}"
    print(f"{len(results)} recordings: {counts[Status.REPLAYED]} replayed{where}, {counts[Status.SKIPPED]} skipped "
          f"(outputs complete), {counts[Status.FAILED]} failed; {estimates} of {tensions} tension messages "
          f"estimated -> {args.out_dir}")
    if args.summary is not None:
        from ..io.summary import write_summary
        write_summary(args.summary, [r.summary_row() for r in results])
        print(f"summary -> {args.summary}")
    failed = [r for r in results if r.status is Status.FAILED]
    if failed:
        names = ", ".join(str(r.recording) for r in failed[:5]) + (", ..." if len(failed) > 5 else "")
        others = "" if len(failed) == len(results) else "; the others' outputs are complete"
        raise FailedRecordings(f"{len(failed)} of {len(results)} recordings failed ({names}){others}")
    return 0


def _cores() -> int:
    from ..parallel import default_jobs
    return default_jobs()

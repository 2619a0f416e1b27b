"""A dataset of recordings replayed at once: one Dask task per recording (the engine: :mod:`.engine`).

- **Recordings.** Each path given is a recording (a directory holding ``metadata.yaml``, or a ``.mcap``
  or ``.db3`` file) or a folder, whose entries that are recordings are taken, sorted by name (its other
  entries are not read). A path that is neither, one given twice, and two recordings of one name are
  refused before any work.
- **Outputs.** Recording ``NAME`` (a directory's name; a file's name without its suffix) is replayed into
  ``OUT_DIR/NAME`` and, with a CSV directory, ``CSV_DIR/NAME.csv``: its task runs what ``replay REC --out
  OUT_DIR/NAME --csv CSV_DIR/NAME.csv`` runs (:func:`~snake_statics_core.app.replay.replay_files`, then
  :func:`~snake_statics_core.app.replay.check_estimated`), in an output group of its own, so its outputs
  are that command's bytes and appear together when complete, or not at all.
- **Skip rule.** Outputs only ever appear whole, so a recording whose outputs all exist is complete and
  is skipped; with ``force`` it is replayed again and its outputs replaced (the old recording is set aside
  as ``.NAME.replaced-PID`` while the new one is written, restored if the replay fails or stops, removed
  once it is in place). A recording with some of its outputs and not others (an earlier run without
  the CSV directory) is refused without ``force``; an output's place held by something else (a file where
  the recording goes) is refused either way.
- **Failures** of one recording (damaged, unreadable, nothing estimated) are its result, with the one-line
  error; the others go on. A worker that dies has its task run again on another (Dask's retries).
- **Stopping.** :func:`replay_dataset` interrupted (Ctrl-C raised at a progress update) sets the run's stop
  event, which every task reads at its start and at each progress report; the tasks under way remove their
  temporary outputs and end, those not started end at once, and the cluster is closed. Then, and after
  every run, the temporary outputs a killed worker left (``.NAME.partial-PID``) are removed and set-aside
  recordings settled: one run at a time may write to an output directory.
"""

from __future__ import annotations

import enum
import os
import queue
import shutil
import time
import uuid
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Sequence

from ..app.estimator import EstimatorSettings
from ..app.replay import check_estimated, replay_files
from ..errors import DataFormatError, InputError, OutputError, SnakeStaticsError
from ..io.bag import TopicNames, open_recording
from ..io.outputs import check_new_directory, check_output, input_root, leftover_partials, output_group
from ..model.params import RobotParams
from .engine import Engine

__all__ = ["Status", "RecordingTask", "ReplayJob", "RecordingResult", "DatasetProgress", "find_recordings",
           "plan_dataset", "replay_dataset", "replay_recording", "settle_outputs", "RECORDING_SUFFIXES"]

#: The suffixes of a recording that is one file (rosbag2's storage files).
RECORDING_SUFFIXES = (".mcap", ".db3")
#: [s] least time between two progress reports of a task (each also reads the stop event)
REPORT_EVERY = 0.2
#: [s] how long an interrupted run waits for its tasks to end before it closes the cluster anyway
STOP_WAIT = 120.0


class Status(enum.Enum):
    """What became of a recording in a dataset run."""

    REPLAYED = "replayed"      #: replayed now: its outputs are complete
    SKIPPED = "skipped"        #: its outputs were complete before the run: not replayed again
    FAILED = "failed"          #: its replay failed (``error``): no output of it is kept
    CANCELLED = "cancelled"    #: stopped by an interruption of the run: no output of it is kept


@dataclass(frozen=True)
class RecordingTask:
    """One recording of a dataset and its outputs: ``out`` (a recording) and ``csv`` (None: not written).
    ``complete``: every output existed when the run was planned."""

    index: int
    source: Path
    out: Path
    csv: Path | None = None
    complete: bool = False

    @property
    def outputs(self) -> tuple[Path, ...]:
        return (self.out,) if self.csv is None else (self.out, self.csv)


@dataclass(frozen=True)
class ReplayJob:
    """What every recording of a dataset is replayed with (a single replay's options); ``force``: replace
    complete outputs."""

    params: RobotParams
    settings: EstimatorSettings = EstimatorSettings()
    topics: TopicNames = TopicNames()
    storage: str = "mcap"
    base_frame: str = "base_link"
    force: bool = False


@dataclass(frozen=True)
class RecordingResult:
    """The outcome of one recording: its counts (None: not known, e.g. skipped), the messages not used by
    reason (``rejected``, Rejection values), the replay's wall time in its worker [s], and the error of a
    failed one."""

    recording: Path
    status: Status
    messages: int | None = None       #: the recording's messages, every topic
    tensions: int | None = None       #: its tension messages
    estimates: int | None = None      #: those estimated
    written: int | None = None        #: messages of the output recording
    rejected: dict[str, int] | None = None
    seconds: float | None = None
    error: str = ""
    outputs: tuple[Path, ...] = ()    #: of a recording replayed: its outputs, complete

    def summary_row(self) -> dict[str, object]:
        """The row of :func:`~snake_statics_core.io.summary.write_summary`."""
        return {"recording": str(self.recording), "status": self.status.value, "messages": self.messages,
                "tensions": self.tensions, "estimates": self.estimates, "written": self.written,
                "rejected": self.rejected, "seconds": self.seconds, "error": self.error}


@dataclass(frozen=True)
class DatasetProgress:
    """Where a dataset run is: input messages copied of all the recordings' (their totals as known so far),
    and recordings finished (replayed or failed) of those to replay."""

    messages: int
    messages_total: int
    recordings: int
    recordings_total: int


def _is_recording(path: Path) -> bool:
    return (path.is_dir() and (path / "metadata.yaml").is_file()) or (
        path.is_file() and path.suffix in RECORDING_SUFFIXES)


def find_recordings(paths: Sequence[str | Path]) -> list[Path]:
    """The recordings of ``paths``: each a recording, or a folder whose entries that are recordings are taken
    (sorted by name). InputError for a path that is neither, or a recording given twice."""
    found: list[Path] = []
    for given in paths:
        path = Path(given)
        if _is_recording(path):
            found.append(path)
        elif path.is_dir():
            inside = sorted(p for p in path.iterdir() if _is_recording(p))
            if not inside:
                raise InputError(f"{path}: neither a recording (no metadata.yaml) nor a folder holding recordings "
                                 f"(directories with metadata.yaml, {' or '.join(RECORDING_SUFFIXES)} files)")
            found.extend(inside)
        elif not path.exists():
            raise InputError(f"{path}: no such recording or folder")
        else:
            raise InputError(f"{path}: not a recording (a directory with metadata.yaml, or a "
                             f"{' or '.join(RECORDING_SUFFIXES)} file)")
    seen: dict[Path, Path] = {}
    for rec in found:
        key = rec.resolve()
        if key in seen:
            raise InputError(f"{rec} is given twice (also as {seen[key]}): each recording once")
        seen[key] = rec
    return found


def _name(recording: Path) -> str:
    return recording.stem if recording.is_file() else recording.name


def plan_dataset(recordings: Sequence[Path], out_dir: str | Path, csv_dir: str | Path | None = None, *,
                 force: bool = False, inputs: Sequence[str | Path] = (),
                 others: dict[str, str | Path | None] | None = None) -> list[RecordingTask]:
    """Every recording's task, its outputs named after it, each marked ``complete`` (skipped unless
    ``force``), after the leftovers of an earlier run that was killed are settled (:func:`settle_outputs`).

    ``inputs`` are the command's other inputs (the parameter file; the recordings and the folders given are
    inputs too); ``others`` the command's other outputs by option (``--summary``), which must not be one of
    these. Refused (OutputError, InputError) before any work: two recordings of one name, an output that is
    or lies inside an input, an output directory whose parent is missing, an output's place held by
    something else, and, without ``force``, a recording whose outputs are partly there.
    """
    out_dir = Path(out_dir)
    csv_path = None if csv_dir is None else Path(csv_dir)
    names: dict[str, Path] = {}
    for rec in recordings:
        name = _name(rec)
        if name in names:
            raise InputError(f"recordings {names[name]} and {rec} would both be written as {out_dir / name}: "
                             f"give each recording its own name, or replay them into different --out-dir")
        names[name] = rec
    roots = {input_root(p).resolve(): Path(p) for p in [*recordings, *inputs]}
    for folder, what in ((out_dir, "--out-dir"), (csv_path, "--csv-dir")):
        if folder is None:
            continue
        if folder.exists() and not folder.is_dir():
            raise OutputError(f"{what} {folder} is a file; give a directory")
        if not folder.exists() and not folder.parent.is_dir():
            raise OutputError(f"{what} {folder}: the directory {folder.parent} does not exist")
        for place in (folder.resolve(), *folder.resolve().parents):
            if place in roots:
                raise OutputError(f"{what} {folder} is, or lies inside, the input {roots[place]}: a command never "
                                  f"writes to its inputs; choose another place")
    tasks = [RecordingTask(i, rec, out_dir / name, None if csv_path is None else csv_path / f"{name}.csv")
             for i, (name, rec) in enumerate(names.items())]
    planned = {out.resolve(): (task, out) for task in tasks for out in task.outputs}
    for resolved, (task, out) in planned.items():
        if resolved in roots:
            raise OutputError(f"the output {out} of {task.source} is the input {roots[resolved]}: a command never "
                              f"writes to its inputs; choose another --out-dir")
    for what, other in (others or {}).items():
        if other is None:
            continue
        resolved = Path(other).resolve()
        for place in (resolved, *resolved.parents):
            if place in planned:
                raise OutputError(f"{what} {other} would overwrite {planned[place][1]}, the output of "
                                  f"{planned[place][0].source}: give it a place of its own")
    if csv_path is not None:
        for place in (csv_path.resolve(), *csv_path.resolve().parents):
            if place in planned:
                raise OutputError(f"--csv-dir {csv_path} lies inside {planned[place][1]}, the output of "
                                  f"{planned[place][0].source}: give it a place of its own")
    settle_outputs(tasks)
    return [_classified(task, force) for task in tasks]


def _classified(task: RecordingTask, force: bool) -> RecordingTask:
    """The task marked complete if all its outputs are there; OutputError for a place held by something else,
    or, without ``force``, outputs partly there."""
    if task.out.exists() or task.out.is_symlink():
        if not (task.out.is_dir() and (task.out / "metadata.yaml").is_file()):
            raise OutputError(f"{task.out} exists and is not a recording: it cannot be {task.source}'s output; "
                              f"move it away")
    if task.csv is not None and (task.csv.exists() or task.csv.is_symlink()) and not task.csv.is_file():
        raise OutputError(f"{task.csv} exists and is not a file: it cannot be {task.source}'s CSV; move it away")
    there = [p for p in task.outputs if p.exists()]
    if there and len(there) < len(task.outputs) and not force:
        missing = [p for p in task.outputs if p not in there]
        raise OutputError(f"{task.source}: its outputs are partly there ({', '.join(map(str, there))} exists, "
                          f"{', '.join(map(str, missing))} does not): pass --force to replay it again")
    return RecordingTask(task.index, task.source, task.out, task.csv, complete=len(there) == len(task.outputs))


# ---- leftovers --------------------------------------------------------------------------------------------

_ASIDE = ".replaced-"


def _aside(out: Path) -> Path:
    return out.with_name(f".{out.name}{_ASIDE}{os.getpid()}")


def _asides(out: Path) -> list[Path]:
    prefix = f".{out.name}{_ASIDE}"
    try:
        return sorted(p for p in out.parent.iterdir() if p.name.startswith(prefix) and p.name[len(prefix):].isdigit())
    except OSError:
        return []


def settle_outputs(tasks: Sequence[RecordingTask]) -> None:
    """Settle what killed processes left beside the tasks' outputs: temporary outputs (``.NAME.partial-PID``)
    are removed; a recording set aside by ``--force`` (``.NAME.replaced-PID``) is removed if the new one is in
    place, else put back. Only while no task of these outputs runs (before a run, after it)."""
    for leftover in leftover_partials(p for task in tasks for p in task.outputs):
        _remove(leftover)
    for task in tasks:
        for aside in _asides(task.out):
            if task.out.exists():
                _remove(aside)
            else:
                try:
                    os.rename(aside, task.out)
                except OSError:
                    _remove(aside)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        try:
            path.unlink()
        except OSError:
            pass


# ---- one recording, in a worker ---------------------------------------------------------------------------

class _Stopped(BaseException):
    """The run was interrupted: raised inside a task at a progress report (its outputs in progress removed)."""


@dataclass(frozen=True)
class _Run:
    """The names of one run on the cluster: its event topic (the tasks' reports) and its stop event."""

    topic: str = field(default_factory=lambda: f"snake-statics-{uuid.uuid4().hex[:16]}")

    @property
    def stop(self) -> str:
        return f"{self.topic}-stop"


def _message_count(path: Path) -> int:
    reader = open_recording(path)
    try:
        return int(reader.message_count)
    finally:
        reader.close()


def replay_recording(task: RecordingTask, job: ReplayJob, run: _Run | None = None) -> RecordingResult:
    """Replay one recording into its outputs, their directories made if missing (in a Dask worker; without
    ``run``, here): the single replay's work (:func:`~snake_statics_core.app.replay.replay_files`,
    :func:`~snake_statics_core.app.replay.check_estimated`)
    in an output group. The project's errors and any other are the recording's FAILED result, with one line;
    an interruption of the run is its CANCELLED result. Nothing of a recording that did not succeed is kept."""
    started = time.perf_counter()
    worker, stop = _worker_side(run)

    def stopped() -> bool:
        return stop is not None and stop.is_set()

    last = [0.0]

    def report(done: int, total: int) -> None:
        now = time.monotonic()
        if now - last[0] < REPORT_EVERY and done < total:
            return
        last[0] = now
        if worker is not None and run is not None:
            worker.log_event(run.topic, ("progress", task.index, done, total))
        if stopped():
            raise _Stopped

    counts: dict[str, Any] = {}
    try:
        if stopped():
            raise _Stopped
        counts["messages"] = _message_count(task.source)
        for output in task.outputs:                  # the output directories (their parents exist: planned so)
            output.parent.mkdir(exist_ok=True)
        aside = None
        if job.force and (task.out.exists() or task.out.is_symlink()):
            aside = _aside(task.out)
            os.rename(task.out, aside)
        try:
            with output_group():
                # the outputs checked here too, where they are written (a worker of a user's cluster sees the files
                # as they are now; in the group, the check is what allows the CSV to be replaced with --force)
                check_new_directory(task.out, what="--out-dir", inputs=[task.source])
                if task.csv is not None:
                    check_output(task.csv, what="--csv-dir", inputs=[task.source], force=job.force)
                result = replay_files(task.source, job.params, task.out, task.csv, topics=job.topics,
                                      storage=job.storage, settings=job.settings, base_frame=job.base_frame,
                                      progress=report)
                counts.update(tensions=result.counts.get("tensions", 0), estimates=result.counts.get("estimated", 0),
                              written=result.n_written, rejected=dict(result.rejected))
                check_estimated(result, task.source)
        except BaseException:
            if aside is not None and not task.out.exists():
                os.rename(aside, task.out)
            raise
        if aside is not None:
            _remove(aside)
    except _Stopped:
        return RecordingResult(task.source, Status.CANCELLED, seconds=time.perf_counter() - started)
    except SnakeStaticsError as err:
        return RecordingResult(task.source, Status.FAILED, seconds=time.perf_counter() - started,
                               error=" ".join(str(err).split()), **counts)
    except Exception as err:                       # noqa: BLE001 - a bug, or the OS: the recording's one line
        message = " ".join(str(err).split())
        return RecordingResult(task.source, Status.FAILED, seconds=time.perf_counter() - started,
                               error=f"{task.source}: internal error ({type(err).__name__}: {message})", **counts)
    return RecordingResult(task.source, Status.REPLAYED, seconds=time.perf_counter() - started,
                           outputs=task.outputs, **counts)


def _worker_side(run: _Run | None) -> tuple[Any, Any]:
    """The Dask worker this task runs on and the run's stop event (None, None outside a worker or run)."""
    if run is None:
        return None, None
    from distributed import Event, get_worker
    try:
        worker = get_worker()
    except ValueError:
        return None, None
    return worker, Event(run.stop)


# ---- the run ----------------------------------------------------------------------------------------------

def replay_dataset(tasks: Sequence[RecordingTask], job: ReplayJob, engine: Engine, *,
                   progress: Callable[[DatasetProgress], None] | None = None,
                   on_result: Callable[[RecordingResult], None] | None = None) -> list[RecordingResult]:
    """Replay every task not complete (every one with ``job.force``) on ``engine`` (entered and closed here),
    one Dask task each; the results in the tasks' order (complete ones SKIPPED, not replayed).

    ``progress`` is called as the tasks report and finish (it may raise to interrupt the run: a signal's
    exception); ``on_result`` with each recording's result as it finishes. Interrupted, the run stops its
    tasks (the stop event), waits for them to end, closes the engine, settles the outputs' leftovers and
    raises again; otherwise too the leftovers of workers that died are settled at the end.
    """
    results: dict[int, RecordingResult] = {t.index: RecordingResult(t.source, Status.SKIPPED)
                                           for t in tasks if t.complete and not job.force}
    todo = [t for t in tasks if t.index not in results]
    if todo:
        sizes = {t.index: _size(t.source) for t in todo}
        # a user's cluster's workers have working directories of their own: they get absolute paths (the results
        # name the recordings as given)
        shipped = todo if engine.scheduler is None else [_absolute(t) for t in todo]
        given = {t.index: t for t in todo}
        try:
            with engine:
                for i, result in _run(shipped, job, engine.client, sizes, progress, on_result, given).items():
                    results[i] = result
        finally:
            settle_outputs(todo)
    return [results[t.index] for t in tasks]


def _absolute(task: RecordingTask) -> RecordingTask:
    return RecordingTask(task.index, task.source.absolute(), task.out.absolute(),
                         None if task.csv is None else task.csv.absolute(), task.complete)


def _size(path: Path) -> int:
    try:
        return _message_count(path)
    except DataFormatError:
        return 0                                   # its task says what is wrong


def _run(todo: Sequence[RecordingTask], job: ReplayJob, client: Any, sizes: dict[int, int],
         progress: Callable[[DatasetProgress], None] | None,
         on_result: Callable[[RecordingResult], None] | None,
         given: dict[int, RecordingTask]) -> dict[int, RecordingResult]:
    from distributed import Event
    run = _Run()
    stop = Event(run.stop, client=client)
    events: queue.SimpleQueue = queue.SimpleQueue()
    client.subscribe_topic(run.topic, lambda event: events.put(event[1]))
    done = {t.index: 0 for t in todo}
    total = dict(sizes)
    out: dict[int, RecordingResult] = {}
    by_index = {t.index: t for t in todo}
    futures = []
    try:
        for t in todo:
            future = client.submit(replay_recording, t, job, run, key=f"replay-{t.index}-{run.topic}", pure=False)
            future.add_done_callback(lambda f, i=t.index: events.put(("finished", i, f)))
            futures.append(future)
        while len(out) < len(todo):
            try:
                item = events.get(timeout=0.5)
            except queue.Empty:
                item = None
            if item is not None and item[0] == "progress" and item[1] not in out:
                _, i, d, n = item
                done[i], total[i] = d, n
            elif item is not None and item[0] == "finished" and item[1] not in out:
                i, future = item[1], item[2]
                result = _result_of(future, by_index[i])
                result = replace(result, recording=given[i].source,
                                 outputs=given[i].outputs if result.status is Status.REPLAYED else ())
                out[i] = result
                total[i] = done[i] = total[i] if result.status is Status.REPLAYED else done[i]
                if on_result is not None:
                    on_result(result)
            if progress is not None:
                progress(DatasetProgress(sum(done.values()), sum(total.values()), len(out), len(todo)))
    except BaseException:
        _stop(client, stop, futures)
        raise
    finally:
        try:
            client.unsubscribe_topic(run.topic)
            stop.clear()                                     # (the scheduler forgets an event cleared)
        except Exception:                                    # noqa: BLE001 - the client may be gone
            pass
    return out


def _result_of(future: Any, task: RecordingTask) -> RecordingResult:
    """The task's result, or a FAILED one for a task Dask gave up on (its workers kept dying) or that raised."""
    try:
        result = future.result()
    except Exception as err:                                 # noqa: BLE001 - Dask's and the task's, as one line
        from distributed import KilledWorker
        if isinstance(err, KilledWorker):
            why = "the workers that ran it died, as many times as the cluster retries a task (KilledWorker)"
        else:
            why = f"internal error ({type(err).__name__}: {' '.join(str(err).split())})"
        return RecordingResult(task.source, Status.FAILED, error=f"{task.source}: {why}")
    return result


def _stop(client: Any, stop: Any, futures: list[Any]) -> None:
    """Stop the run's tasks: set the stop event (those under way remove their temporary outputs and end,
    those not started end at once) and wait for them, then cancel whatever is left. A second interruption
    cuts the wait short."""
    from distributed import wait
    try:
        stop.set()
        wait(futures, timeout=STOP_WAIT)
    except BaseException:                                    # noqa: BLE001 - another Ctrl-C, a timeout, a
        pass                                                 # lost cluster: the engine's close ends it all
    try:
        client.cancel(futures)
    except Exception:                                        # noqa: BLE001
        pass

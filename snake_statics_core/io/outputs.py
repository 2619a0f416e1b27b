"""Output files: never one of the inputs, never replaced without ``--force``, written whole or not at all.

Every file a command writes goes through :func:`check_output` (before any
work starts) and :func:`atomic_output` (a temporary name in the same
directory, renamed over the target only once complete; removed on any
failure or interruption). Inside :func:`output_group` (the command line runs
every command in one) the renames wait for the group's end: a command's
outputs appear together, once all are complete, or none does. A group
belongs to the thread that opened it (a worker process that runs several
tasks in threads keeps each task's outputs apart). A replaced file keeps its
permission bits, and a symbolic link is written through (its target is
replaced, the link stays). The temporary name of an output NAME is
``.NAME.partial-PID``; :func:`leftover_partials` finds those a killed process
left.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import stat
import threading
from pathlib import Path
from typing import Callable, Iterable, Iterator, Sequence

from ..errors import IncompleteResult, OutputError

__all__ = ["check_output", "check_new_directory", "check_apart", "input_root", "refuse_inputs", "atomic_output",
           "atomic_directory", "write_text", "output_group", "committed_outputs", "mark_kept", "leftover_partials",
           "probe_writable"]


class _Group:
    """The outputs of one command, complete under temporary names, renamed together at the end."""

    def __init__(self) -> None:
        self.commits: list[tuple[Callable[[], None], Callable[[], None], Path]] = []   # (rename, discard, target)
        self.committed: list[Path] = []


class _ThreadGroups(threading.local):
    """Each thread's open output group (None: outputs are renamed at once) and what its last group renamed."""

    def __init__(self) -> None:
        self.group: _Group | None = None
        self.last_committed: list[Path] = []


_STATE = _ThreadGroups()


def committed_outputs() -> list[Path]:
    """The outputs the last :func:`output_group` of this thread put in place (an interruption after them left
    them whole), and those :func:`mark_kept` named in it."""
    return list(_STATE.last_committed)


def mark_kept(paths: Sequence[str | Path]) -> None:
    """Outputs this thread's command completed outside its group (a dataset's recordings, each put in place by
    the worker that replayed it): they stay whatever ends the command, and :func:`committed_outputs` names
    them."""
    _STATE.last_committed.extend(Path(p) for p in paths)


@contextlib.contextmanager
def output_group() -> Iterator[None]:
    """Defer every atomic output's rename to the end of the block: all outputs appear then, or, on an error or
    an interruption, none (every temporary file and directory is removed). The renames run with SIGINT,
    SIGTERM, SIGHUP and SIGQUIT held back, so a signal cannot leave some renamed and others not.
    :class:`~snake_statics_core.errors.IncompleteResult` (outputs complete, some rows without a result)
    keeps the outputs, then propagates."""
    state = _STATE
    outer, group = state.group, _Group()
    state.group = group
    state.last_committed.clear()
    incomplete: IncompleteResult | None = None
    try:
        yield
    except IncompleteResult as err:
        incomplete = err
    except BaseException:
        state.group = outer
        for _, discard, _ in reversed(group.commits):
            discard()
        raise
    state.group = outer
    held = [getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT") if hasattr(signal, n)]
    blocking = threading.current_thread() is threading.main_thread() and hasattr(signal, "pthread_sigmask")
    if blocking:
        signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        for i, (rename, discard, target) in enumerate(group.commits):
            try:
                rename()
            except OSError as err:
                for _, later, _ in group.commits[i:]:
                    later()
                raise OutputError(f"{target}: cannot write: {err.strerror or err} (written before it: "
                                  f"{', '.join(map(str, group.committed)) or 'nothing'})") from err
            group.committed.append(target)
            state.last_committed.append(target)
    finally:
        if blocking:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, held)
    if incomplete is not None:
        raise incomplete


def _settle(rename: Callable[[], None], discard: Callable[[], None], target: Path) -> None:
    """Rename now, or at the end of this thread's output group."""
    group = _STATE.group
    if group is None:
        rename()
    else:
        group.commits.append((rename, discard, target))


def _same(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.resolve() == b.resolve()


def input_root(path: str | Path) -> Path:
    """What an input stands for: a file of a rosbag2 recording (a directory that holds ``metadata.yaml``) is the
    whole recording, every file of which is an input; anything else is itself."""
    src = Path(path)
    if src.is_file() and (src.parent / "metadata.yaml").is_file():
        return src.parent
    return src


def refuse_inputs(out: str | Path, what: str, inputs: Sequence[str | Path]) -> None:
    """OutputError if ``out`` is, or lies inside, one of ``inputs`` (a file of a recording stands for the whole
    recording: :func:`input_root`); ``what`` names the option in the message."""
    out = Path(out)
    for item in inputs:
        src = input_root(item)
        inside = src.is_dir() and out.resolve().is_relative_to(src.resolve())
        if _same(out, src) or inside:
            where = "" if _same(out, src) else ", or lies inside it"
            raise OutputError(f"{what} {out} is the input {src}{where}: a command never writes to its inputs (a "
                              f"file of a recording stands for the whole recording); choose another place")


def probe_writable(directory: str | Path, what: str) -> None:
    """OutputError naming ``what`` unless a file can be created (and is removed) in ``directory``."""
    _probe_writable(Path(directory), what, Path(directory))


def _probe_writable(directory: Path, what: str, out: Path) -> None:
    """Create and remove a file in ``directory``: an output there must be writable before any work starts (a
    read-only mount, /proc, a directory without permission; a permission check alone says yes to root)."""
    import tempfile
    try:
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as err:
        raise OutputError(f"{what} {out}: cannot write in {directory}: {err.strerror or err}") from err


def check_output(path: str | Path, *, what: str, inputs: Sequence[str | Path] = (), force: bool = False) -> Path:
    """Refuse an output that is (or is inside) an input, a directory, in a missing directory, or exists without
    ``force``.

    ``what`` names the option in messages (``--output``, ``--figure`` ...); an input that is a file of a
    recording stands for the whole recording (:func:`input_root`).
    """
    out = Path(path)
    refuse_inputs(out, what, inputs)
    if out.is_dir():
        raise OutputError(f"{what} {out} is a directory; give a file name")
    if out.exists() and not out.is_file():
        raise OutputError(f"{what} {out} is not a regular file (a device or a pipe); outputs are files, "
                          f"written whole under a temporary name and renamed")
    if not out.parent.is_dir():
        raise OutputError(f"{what} {out}: the directory {out.parent} does not exist")
    if out.exists() and not force:
        raise OutputError(f"{what} {out} exists: pass --force to replace it")
    _probe_writable(out.parent, what, out)
    return out


def check_new_directory(path: str | Path, *, what: str, inputs: Sequence[str | Path] = ()) -> Path:
    """Refuse an output directory (a recording) that exists, is or is inside an input, or whose parent is missing."""
    out = Path(path)
    if not str(path):
        raise OutputError(f"{what}: give a name")
    refuse_inputs(out, what, inputs)
    if out.exists() or out.is_symlink():
        raise OutputError(f"{what} {out} exists: choose a new output recording")
    if not out.parent.is_dir():
        raise OutputError(f"{what} {out}: the directory {out.parent} does not exist")
    _probe_writable(out.parent, what, out)
    return out


def check_apart(outputs: dict[str, str | Path | None]) -> None:
    """Refuse outputs of one command that are, or lie inside, one another: ``{what: path}`` (None = not given).

    Every output a command will write is named here, a directory's files included, before any work starts.
    """
    given = [(what, Path(p)) for what, p in outputs.items() if p is not None and str(p)]
    for i, (what_a, a) in enumerate(given):
        for what_b, b in given[i + 1:]:
            ra, rb = a.resolve(), b.resolve()
            if ra == rb or ra.is_relative_to(rb) or rb.is_relative_to(ra):
                raise OutputError(f"{what_a} {a} and {what_b} {b} would overwrite one another: give each output "
                                  f"a place of its own")


@contextlib.contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` when the block ends without error (or, in an
    :func:`output_group`, when the group does).

    On any exception (an OS error, Ctrl-C, SIGTERM raised as an exception)
    the temporary file is removed and ``path`` is left as it was. OS errors
    become :class:`~snake_statics_core.errors.OutputError` naming the file.
    A replaced file keeps its permission bits; a symbolic link is written
    through: its target is replaced.
    """
    given = Path(path)
    target = Path(os.path.realpath(given)) if given.is_symlink() else given
    tmp = target.with_name(_partial_name(target.name))

    def rename() -> None:
        try:
            with contextlib.suppress(FileNotFoundError):
                os.chmod(tmp, stat.S_IMODE(os.stat(target).st_mode))    # the replaced file's permissions
            os.replace(tmp, target)
        except BaseException:
            _remove(tmp)
            raise

    try:
        yield tmp
        _settle(rename, lambda: _remove(tmp), given)
    except OSError as err:
        _remove(tmp)
        raise OutputError(f"{given}: cannot write: {err.strerror or err}") from err
    except BaseException:
        _remove(tmp)
        raise


def _partial_name(name: str, pid: int | None = None) -> str:
    """The hidden temporary name beside an output: ``.NAME.partial-PID`` (this process's PID unless ``pid`` is
    given), NAME shortened so that the whole stays within 255 bytes (a valid 249-character output name made an
    impossible temporary one)."""
    suffix = f".partial-{os.getpid() if pid is None else pid}"
    room = 255 - 1 - len(suffix.encode())
    raw = name.encode()
    if len(raw) > room:
        name = raw[:room].decode(errors="ignore")
    return f".{name}{suffix}"


_PARTIAL = re.compile(r"\..+\.partial-(?P<pid>[0-9]+)")


def leftover_partials(paths: Iterable[str | Path]) -> list[Path]:
    """The temporary files and directories of the outputs ``paths`` beside them (``.NAME.partial-PID``, whatever
    the process's PID): what a process killed while it wrote one left. Only a caller that knows no writer of
    these outputs is running (every worker of a run has stopped) may remove them."""
    by_parent: dict[Path, set[str]] = {}
    for path in paths:
        by_parent.setdefault(Path(path).parent, set()).add(Path(path).name)
    found = []
    for parent, names in by_parent.items():
        expected: dict[int, set[str]] = {}                # the partial names of these outputs, per PID seen
        with contextlib.suppress(OSError):
            for entry in parent.iterdir():
                m = _PARTIAL.fullmatch(entry.name)
                if m is None:
                    continue
                pid = int(m["pid"])
                if pid not in expected:
                    expected[pid] = {_partial_name(name, pid) for name in names}
                if entry.name in expected[pid]:
                    found.append(entry)
    return sorted(found)


def _remove(tmp: Path) -> None:
    with contextlib.suppress(OSError):
        tmp.unlink()


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_output(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())


@contextlib.contextmanager
def atomic_directory(path: str | Path) -> Iterator[Path]:
    """Yield a path, inside a temporary directory beside ``path``, for a writer that makes a directory.

    When the block ends without error (or, in an :func:`output_group`, when the group does) the directory is
    renamed to ``path`` (which must not exist); on any exception, or an interruption, the temporary
    directory is removed with everything in it.
    """
    target = Path(path)
    if target.exists():
        raise OutputError(f"{target} exists: choose a new output recording")
    if not target.parent.is_dir():
        raise OutputError(f"{target}: the directory {target.parent} does not exist")
    parent = target.with_name(_partial_name(target.name))

    def rename() -> None:
        try:
            if target.exists():
                raise FileExistsError(17, "it appeared while the command ran")
            os.rename(parent / target.name, target)
        finally:
            shutil.rmtree(parent, ignore_errors=True)

    try:
        parent.mkdir()
        yield parent / target.name
        _settle(rename, lambda: shutil.rmtree(parent, ignore_errors=True), target)
    except OSError as err:
        shutil.rmtree(parent, ignore_errors=True)
        raise OutputError(f"{target}: cannot write: {err.strerror or err}") from err
    except BaseException:
        shutil.rmtree(parent, ignore_errors=True)
        raise

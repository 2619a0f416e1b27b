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

The final rename replaces a file only where :func:`check_output` allowed it
(``force``); otherwise it refuses a target that appeared while the command ran
(``renameat2(RENAME_NOREPLACE)``, or a hard link and an unlink where the file
system lacks it): the user's new file stays, and the complete result is kept
beside it under another name (:func:`kept_name`), said in one error line.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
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
           "probe_writable", "kept_name", "OutputAppeared"]


class OutputAppeared(FileExistsError):
    """The target of a final rename exists although it did not when the command checked it (another program
    made it while the command ran) and replacing it was not allowed: it stays, and the result is ``kept``
    under another name (None: removed, where it could not be kept)."""

    def __init__(self, target: Path, kept: Path | None, what: str) -> None:
        super().__init__(errno.EEXIST, "it appeared while the command ran", str(target))
        self.target, self.kept, self.what = target, kept, what

    def __str__(self) -> str:
        where = f"the result is kept as {self.kept}" if self.kept is not None else "the result is discarded"
        return (f"{self.what + ' ' if self.what else ''}{self.target} appeared while the command ran and is not "
                f"replaced (an existing output needs --force); {where}")


class _Group:
    """The outputs of one command, complete under temporary names, renamed together at the end."""

    def __init__(self) -> None:
        self.commits: list[tuple[Callable[[], None], Callable[[], None], Path]] = []   # (rename, discard, target)
        self.committed: list[Path] = []
        self.checked: dict[str, tuple[str, bool]] = {}   # real path -> (its option, may it be replaced)


class _ThreadGroups(threading.local):
    """Each thread's open output group (None: outputs are renamed at once), what its last group renamed, and
    what :func:`check_output` decided outside any group (real path -> (its option, may it be replaced))."""

    def __init__(self) -> None:
        self.group: _Group | None = None
        self.last_committed: list[Path] = []
        self.checked: dict[str, tuple[str, bool]] = {}


_STATE = _ThreadGroups()


def _checked() -> dict[str, tuple[str, bool]]:
    """The current group's record of the outputs :func:`check_output` checked (or the one outside groups)."""
    group = _STATE.group
    return group.checked if group is not None else _STATE.checked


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
    appeared: list[OutputAppeared] = []
    try:
        for i, (rename, discard, target) in enumerate(group.commits):
            try:
                rename()
            except OutputAppeared as err:              # that one is kept aside; the others are placed
                appeared.append(err)
                continue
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
    if appeared:
        raise OutputError("; ".join(map(str, appeared))) from appeared[0]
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


def _probe_writable(directory: Path, what: str, out: Path) -> None:
    """Create and remove a file in ``directory``: an output there must be writable before any work starts (a
    read-only mount, /proc, a directory without permission; a permission check alone says yes to root)."""
    import tempfile
    try:
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as err:
        raise OutputError(f"{what} {out}: cannot write in {directory}: {err.strerror or err}") from err


def probe_writable(directory: str | Path, what: str) -> None:
    """OutputError naming ``what`` unless a file can be created (and is removed) in ``directory``."""
    _probe_writable(Path(directory), what, Path(directory))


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
    _checked()[os.path.realpath(out)] = (what, force)   # what the final rename may do (atomic_output)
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
    _checked()[os.path.realpath(out)] = (what, False)   # (a directory is never replaced)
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


#: renameat2's flag: fail with EEXIST where the new name exists (Linux 3.15; glibc 2.28 has the call)
_RENAME_NOREPLACE = 1
_AT_FDCWD = -100


def _renameat2() -> Callable[..., int] | None:
    """libc's ``renameat2``, or None where this C library has none."""
    try:
        call = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    call.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    call.restype = ctypes.c_int
    return call


_RENAMEAT2 = _renameat2()


def _rename_new(src: Path, dst: Path) -> None:
    """Rename ``src`` to ``dst``, which must not exist: FileExistsError where it does, never replaced.

    ``renameat2(RENAME_NOREPLACE)`` is one atomic step; where the kernel or the file system lacks it, a file
    is hard-linked to the new name (which fails where that exists) and its old name unlinked. Only a file
    system that has neither (no hard links, e.g. FAT) leaves the check and the rename two steps apart.
    """
    if _RENAMEAT2 is not None:
        if _RENAMEAT2(_AT_FDCWD, os.fsencode(src), _AT_FDCWD, os.fsencode(dst), _RENAME_NOREPLACE) == 0:
            return
        code = ctypes.get_errno()
        if code not in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.ENOTSUP):   # (else: no such flag)
            raise OSError(code, os.strerror(code), str(dst))
    if not src.is_dir():
        try:
            os.link(src, dst, follow_symlinks=False)
        except FileExistsError:
            raise
        except OSError as err:
            if err.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EMLINK, errno.ENOSYS):
                raise
        else:
            os.unlink(src)
            return
    if os.path.lexists(dst):
        raise FileExistsError(errno.EEXIST, os.strerror(errno.EEXIST), str(dst))
    os.rename(src, dst)


def _rename(src: Path, dst: Path, replace: bool) -> None:
    """The final rename of an output: over an existing ``dst`` only where ``replace``."""
    if replace:
        os.replace(src, dst)
    else:
        _rename_new(src, dst)


def kept_name(target: Path) -> Path:
    """Where a complete result whose target appeared meanwhile is kept: ``NAME.new-PID`` before the target's
    extension (``out.new-4242.csv``), within 255 bytes."""
    suffix = target.suffix if target.suffix != target.name else ""
    stem = target.name[:len(target.name) - len(suffix)] if suffix else target.name
    tail = f".new-{os.getpid()}{suffix}"
    room = 255 - len(tail.encode())
    return target.with_name(stem.encode()[:room].decode(errors="ignore") + tail)


def _keep(result: Path, target: Path, what: str) -> OutputAppeared:
    """The error of a target that appeared, with ``result`` moved to :func:`kept_name` (or removed, where that
    name is taken too or the move fails)."""
    kept: Path | None = kept_name(target)
    try:
        _rename_new(result, kept)
    except OSError:
        kept = None
    return OutputAppeared(target, kept, what)


@contextlib.contextmanager
def atomic_output(path: str | Path, *, replace: bool | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` when the block ends without error (or, in an
    :func:`output_group`, when the group does).

    On any exception (an OS error, Ctrl-C, SIGTERM raised as an exception)
    the temporary file is removed and ``path`` is left as it was. OS errors
    become :class:`~snake_statics_core.errors.OutputError` naming the file.
    A replaced file keeps its permission bits; a symbolic link is written
    through: its target is replaced.

    ``replace``: whether the rename may replace an existing file; None (the default) = what
    :func:`check_output` allowed for ``path`` (its ``force``), and no where it was not checked. A file that
    appeared meanwhile and may not be replaced stays: the result is kept beside it (:func:`kept_name`) and
    :class:`OutputAppeared` raised (an :class:`~snake_statics_core.errors.OutputError` where the rename
    runs at once, outside an output group).
    """
    given = Path(path)
    target = Path(os.path.realpath(given)) if given.is_symlink() else given
    tmp = target.with_name(_partial_name(target.name))
    what, forced = _checked().get(os.path.realpath(given), ("", False))
    may_replace = forced if replace is None else replace

    def rename() -> None:
        try:
            if may_replace:
                with contextlib.suppress(FileNotFoundError):
                    os.chmod(tmp, stat.S_IMODE(os.stat(target).st_mode))    # the replaced file's permissions
            try:
                _rename(tmp, target, may_replace)
            except FileExistsError:
                raise _keep(tmp, given, what) from None
        except BaseException:
            _remove(tmp)
            raise

    try:
        yield tmp
        _settle(rename, lambda: _remove(tmp), given)
    except OutputAppeared as err:
        raise OutputError(str(err)) from err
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
    what = _checked().get(os.path.realpath(target), ("", False))[0]

    def rename() -> None:
        try:
            try:
                _rename_new(parent / target.name, target)      # never over what appeared meanwhile
            except FileExistsError:
                raise _keep(parent / target.name, target, what) from None
        finally:
            shutil.rmtree(parent, ignore_errors=True)

    try:
        parent.mkdir()
        yield parent / target.name
        _settle(rename, lambda: shutil.rmtree(parent, ignore_errors=True), target)
    except OutputAppeared as err:
        raise OutputError(str(err)) from err
    except OSError as err:
        shutil.rmtree(parent, ignore_errors=True)
        raise OutputError(f"{target}: cannot write: {err.strerror or err}") from err
    except BaseException:
        shutil.rmtree(parent, ignore_errors=True)
        raise

"""The engine of parallel work: a dask.distributed client, of a local cluster or of the user's.

Without an address, :class:`Engine` starts a ``LocalCluster`` of ``jobs``
worker processes of one thread each on this machine (one task per core, no
thread of ours shares a process with another task), and shuts it down when
it closes; with ``scheduler="tcp://HOST:PORT"`` it connects to that Dask
cluster, whose workers must import this package and see the same paths, and
leaves it running. Dask places the tasks, and retries a task whose worker
died on another (up to ``distributed.scheduler.allowed-failures`` times).

The local workers ignore SIGINT: a Ctrl-C at the terminal goes to every
process of the foreground group, and the command, not its workers, decides
what an interruption stops (it stops the tasks, then the cluster). dask and
distributed are imported only when an engine starts:
every command without ``--jobs`` or ``--scheduler`` runs as before, in one
process.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import signal
import sys
import threading
from typing import Any, Callable, Iterator, Sequence

from ..errors import ClusterError, InputError

__all__ = ["Engine", "default_jobs", "check_jobs", "check_scheduler"]

#: The form of a scheduler's address: a Dask protocol, a host (a name, an IPv4 or a bracketed IPv6 address), a port.
_ADDRESS = re.compile(r"(tcp|tls|ws|wss|ucx|inproc)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):[0-9]{1,5}")

#: [s] how long a user's cluster may take to show its first worker before the run gives up
WORKER_WAIT = 60.0


def default_jobs() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def check_jobs(jobs: int, what: str = "--jobs") -> int:
    """``jobs`` if it is a whole number >= 1, else InputError naming ``what``."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InputError(f"{what} must be a whole number of processes >= 1, got {jobs!r}")
    return jobs


def check_scheduler(address: str, what: str = "--scheduler") -> str:
    """``address`` if it is a Dask scheduler's address (``tcp://HOST:PORT``), else InputError naming ``what``."""
    m = _ADDRESS.fullmatch(address or "")
    if m is None or not 0 < int(address.rsplit(":", 1)[1]) < 65536:
        raise InputError(f"{what}: expected a Dask scheduler's address such as tcp://HOST:PORT, got {address!r}")
    return address


class Engine:
    """A Dask client for one command: ``with Engine(jobs=2) as engine: engine.client.submit(...)``.

    Parameters
    ----------
    jobs : worker processes of the local cluster (one thread each); ignored with ``scheduler``.
    scheduler : address of a running Dask scheduler (``tcp://HOST:PORT``); None = a local cluster.
    setup : run once in every local worker process as it starts (a process-wide setting such as the
        allocator's; a user's cluster is left as it is).
    quiet : keep distributed's log messages off stderr while the engine runs (the command reports its
        outcomes itself).

    Raises
    ------
    ClusterError
        The local cluster cannot start, or the scheduler cannot be reached or shows no worker.
    """

    def __init__(self, jobs: int | None = None, scheduler: str | None = None, *,
                 setup: Callable[[], object] | None = None, quiet: bool = True) -> None:
        self.jobs = check_jobs(default_jobs() if jobs is None else jobs)
        self.scheduler = None if scheduler is None else check_scheduler(scheduler)
        self.setup, self.quiet = setup, quiet
        self.client: Any = None
        self.cluster: Any = None
        self._stack = contextlib.ExitStack()

    @property
    def where(self) -> str:
        """The cluster in words, for messages."""
        return f"the Dask cluster at {self.scheduler}" if self.scheduler else f"{self.jobs} local process{'' if self.jobs == 1 else 'es'}"

    def __enter__(self) -> "Engine":
        try:
            if self.quiet:
                self._stack.enter_context(_quiet_logs())
            if self.scheduler is None:
                self._start_local()
            else:
                self._connect()
        except BaseException:
            self._stack.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the client and, if it was started here, shut the local cluster down (its processes end)."""
        self._stack.close()
        self.client = self.cluster = None

    def _start_local(self) -> None:
        from distributed import Client, LocalCluster
        from .workers import LocalWorkerStart       # (imports distributed: a module of its own)
        # While the cluster starts, a signal that ends the command is recorded and raised once the cluster is
        # whole and in the stack that closes it (raised in the middle, it left a half-started cluster that
        # failed to close at exit, with a traceback); and the workers start with /dev/null as their output, so
        # that one that gets the terminal's Ctrl-C before it ignores SIGINT dies without a traceback there.
        with _signals_deferred(), _output_of_children_discarded(self.quiet):
            try:
                # no dashboard; the scheduler's own HTTP server (health, metrics) on a free port of the loopback,
                # not on 8787, which another program may hold
                cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                       silence_logs=logging.CRITICAL if self.quiet else logging.WARNING)
            except Exception as err:             # noqa: BLE001 - distributed raises several kinds
                raise ClusterError(f"cannot start a local Dask cluster of {self.jobs} processes: "
                                   f"{' '.join(str(err).split()) or type(err).__name__}") from err
            self._stack.callback(_close, cluster)
            self.cluster = cluster
            client = Client(cluster)
            self._stack.callback(_close, client)
            self.client = client
            client.register_plugin(LocalWorkerStart(self.setup), name="snake-statics-local-worker")

    def _connect(self) -> None:
        from distributed import Client
        try:
            client = Client(self.scheduler)
        except (OSError, TimeoutError) as err:
            raise ClusterError(f"--scheduler {self.scheduler}: cannot connect: "
                               f"{' '.join(str(err).split()) or type(err).__name__}") from err
        self._stack.callback(_close, client)
        self.client = client
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except (OSError, TimeoutError) as err:
            raise ClusterError(f"--scheduler {self.scheduler}: no worker joined the cluster within "
                               f"{WORKER_WAIT:g} s") from err

    def map_calls(self, calls: Sequence[Callable[[], Any]]) -> Iterator[Any]:
        """The results of ``calls`` (each a picklable call without arguments), in their order, each as soon as it
        and the ones before it are done; every call runs as its own task. An error of a call is raised here as
        it was raised there; what is still running is cancelled when the iterator closes."""
        futures = [self.client.submit(call, pure=False) for call in calls]
        try:
            for future in futures:
                yield future.result()
        finally:
            self.client.cancel([f for f in futures if not f.done()])


def _close(thing: Any) -> None:
    """Close a client or a cluster, whatever state it is in (the command is ending either way)."""
    with contextlib.suppress(Exception):
        thing.close()


#: The signals that end a command (the command line raises them as exceptions where the process is).
_ENDING = ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT")


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """The ending signals received in the block are recorded, and raised again (to this process, for the handlers
    that were in place) when it ends; only in the main thread, where handlers run."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    numbers = [getattr(signal, n) for n in _ENDING if hasattr(signal, n)]
    previous = {}
    for signum in numbers:
        handler = signal.getsignal(signum)
        if handler is signal.SIG_IGN or handler is None:          # ignored (or not Python's): left as it is
            continue
        previous[signum] = handler
        signal.signal(signum, lambda number, frame: received.append(number))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(received):
            signal.raise_signal(signum)


@contextlib.contextmanager
def _output_of_children_discarded(discard: bool) -> Iterator[None]:
    """This process's stdout and stderr on /dev/null for the block (the processes it starts keep that), then back;
    nothing when ``discard`` is false."""
    if not discard:
        yield
        return
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:                                   # (no such descriptors: an embedding; nothing to discard)
        yield
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


@contextlib.contextmanager
def _quiet_logs() -> Iterator[None]:
    """distributed's loggers (and tornado's, which it runs on) at CRITICAL for the block."""
    loggers = [logging.getLogger(name) for name in ("distributed", "tornado", "asyncio")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)

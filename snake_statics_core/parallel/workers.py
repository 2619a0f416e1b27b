"""What the local cluster's worker processes run as they start (a dask worker plugin: it imports distributed)."""

from __future__ import annotations

import signal
import threading
from typing import Any, Callable

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["LocalWorkerStart"]


class LocalWorkerStart(WorkerPlugin):
    """In each local worker as it starts (a restarted one too; dask calls ``setup`` before the worker runs a
    task): SIGINT ignored (a Ctrl-C at the terminal reaches every process of its group; the command stops the
    tasks itself), then ``function`` (a process-wide setting; None: nothing more)."""

    def __init__(self, function: Callable[[], object] | None = None) -> None:
        self.function = function

    def setup(self, worker: Any) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        if self.function is not None:
            self.function()

"""The command line of the core (the top layer): ``solve``, ``stiffness``, ``estimate-force``, ``inverse``,
``reproduce``, ``replay`` (and its dataset form), ``diagnose`` and ``urdf``, one module each beside ``parser``;
the options they share (``args``), progress bars (``progress``), the signals that end a command (``signals``),
the report and figure writers, the process setting for batched solves (``allocator``).

``snake-statics`` itself (:mod:`snake_statics_ros.cli`) adds ``play`` and ``demo``.
"""

from .parser import main

__all__ = ["main"]

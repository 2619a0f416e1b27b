"""The command line of the core (the top layer): ``solve``, ``stiffness``, ``estimate-force``, ``reproduce``,
``replay`` and ``diagnose``; the report and figure writers; the process setting for batched solves.

``snake-statics`` itself (:mod:`snake_statics_ros.cli`) adds ``play`` and ``demo``.
"""

from .parser import main

__all__ = ["main"]

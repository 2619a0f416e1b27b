"""Applications of the core: the per-message estimator, the offline replay, the paper's tables.

Layer 5 of the core: ``estimator`` (the one pipeline the node, the replay and
the demo drive), ``replay``, ``reproduce``. They call the analysis, the
solvers and the model, and read and write through :mod:`snake_statics_core.io`.
"""

__all__ = []

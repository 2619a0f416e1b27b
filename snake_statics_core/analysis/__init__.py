"""What an equilibrium implies: input noise on the tip, tip compliance, the tip force that explains measurements.

Layer 3 of the core (above the model and the solvers): ``uncertainty``,
``compliance``, ``force_estimation``.
"""

__all__ = []

"""Diagnosis from measured data: what the nominal model gets wrong, its cause, and the gain of the extended model.

Layer 4 of the core: ``effects`` (the candidate causes, one class each, in
one registry) and ``identification`` (fitting, statistics, selection).
"""

__all__ = []

"""Diagnosis from measured data: what the nominal model gets wrong, its cause, and the gain of the extended model.

Layer 4 of the core, one module per step: ``effects`` (the candidate causes,
one class each, in one registry; combinations as objects), ``fit`` (weighted
least squares, held-out predictions), ``statistics`` (verdicts, tests,
identifiability, errors), ``selection`` (which causes: :func:`diagnose`) and
``report`` (the JSON and the summary, from the results alone). The measured
data are :class:`~snake_statics_core.model.measured.MeasuredSet`.
"""

from .selection import Diagnosis, diagnose

__all__ = ["Diagnosis", "diagnose"]

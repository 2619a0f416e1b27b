"""Applications of the core: the per-message estimator and what drives it, the tension command, the paper's tables.

Layer 5 of the core (it calls the analysis, the solvers and the model, and reads and writes through
:mod:`snake_statics_core.io`):

================  ==========================================================================================
``estimator``     the one pipeline the node, the replay and the demo drive: prepared samples in, estimates out
``estimates``     what it publishes: :class:`~.estimates.Estimates` (a batch) and its rows
``pairing``       pairing by stamp (latest at or before), the measurement policy
``replay``        a recording through the estimator into a new recording (and a dataset task's unit)
``measured``      recordings and CSVs to measured sets
``calibration``   the calibrated parameter file a diagnosis writes
``reproduce``     the paper's Tables 1-3 next to ours
``command``       the node's tension command: a tip target in, tensions out (the inverse)
================  ==========================================================================================

Nothing is imported here, so that a command or the node loads only what it runs.
"""

__all__ = ["estimator", "estimates", "pairing", "replay", "measured", "calibration", "reproduce", "command"]

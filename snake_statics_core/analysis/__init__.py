"""What an equilibrium implies, and the inverse question.

Layer 3 of the core (above the model and the solvers):

======================  ====================================================================================
``uncertainty``         input noise (tensions, base orientation) through the equilibrium onto the tip
``compliance``          the tip compliance, its principal directions, the pretension sweep
``force_estimation``    the tip force that best explains measured tips and angles
``inverse``             inverse statics: the tensions that put the tip on a target, least total or stiff
                        enough
``least_squares``       the covariance of a weighted fit
======================  ====================================================================================
"""

__all__ = ["uncertainty", "compliance", "force_estimation", "inverse", "least_squares"]

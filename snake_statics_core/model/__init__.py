"""The model: robot parameters, rotations and cable geometry, the chain's frames, loads and the joint equations.

Layer 1 of the core (numpy only; it imports nothing above it): ``params`` (the
validated robot), ``geometry`` (rotations, skew matrices, cable gap lengths),
``kinematics`` (Eqs. 18-20), ``statics`` (loads and the potential),
``equations`` (the one implementation of the joint residuals and their
Jacobian, Eqs. 1-17), ``paper_data`` (the paper's robots and tables).
"""

__all__ = []

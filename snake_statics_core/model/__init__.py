"""The model: robot parameters, rotations and cable geometry, the chain's frames, loads and the joint equations.

Layer 1 of the core (numpy, and the compiled engine's wrappers; it imports nothing above it):

================  ==========================================================================================
``params``        :class:`RobotParams`, the validated robot (segments, per-cable radii, per-link masses) and
                  its engine handle
``geometry``      rotations and quaternions, skew matrices, cable gap lengths
``kinematics``    the chain's frames (Eqs. 18-20), read off the engine's blocks
``loads``         what acts on the robot: :class:`Load`, gravity in base_link, calibrated tensions, the
                  potential
``equations``     the joint residuals and their Jacobians (Eqs. 1-17), thin typed wrappers of the engine
``limits``        the physical range of every input
``measured``      :class:`MeasuredSet`, the one container of measured data
``paper_data``    the paper's robots and tables
================  ==========================================================================================

The computations themselves are compiled once (:mod:`snake_statics_core.native`); these modules form their
inputs and read their outputs.
"""

__all__ = ["params", "geometry", "kinematics", "loads", "equations", "limits", "measured", "paper_data"]

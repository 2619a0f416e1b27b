"""snake_statics_core: static model of rolling-joint snake robots with gravity compensation.

A pure library (numpy, scipy): robot parameters, link kinematics, cable and
contact geometry, the static equilibrium and its solvers, after Hu et al.,
"Static Modeling of a Class of Stiffness-Adjustable Snake-Like Robots with
Gravity Compensation", Robotics 2023. File formats and the command line live
in :mod:`snake_statics_core.io` and :mod:`snake_statics_core.cli`.

Examples
--------
>>> from snake_statics_core import RobotParams, make_load, solve, tip_pose
>>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006,
...                 cable_radius=0.0035, orientation_angle=0.0)
>>> res = solve(p, make_load(p, [0.0, 2.4, 0.0, 5.1], gravity=False))
>>> [round(1000 * float(c), 2) for c in tip_pose(p, res.theta)[0]]   # Table 1, Est.*
[47.04, 0.0, 14.85]
"""

from .errors import (DataFormatError, InputError, NoEquilibriumError, OutputError, ParameterError,
                     SnakeStaticsError)
from .model.kinematics import ChainFrames, backbone_points, chain_frames, tip_pose
from .model.params import RobotParams, default_cable_angles
from .solvers import (DEFAULT_SOLVER, SOLVERS, BatchSolveResult, SolverOptions, SolveResult, SolveStatus, solve,
                      solve_batch)
from .model.equations import JointEquations, joint_torque_jacobian, joint_torques
from .model.loads import Load, gravity_in_base, make_load, potential_energy

__all__ = [
    "RobotParams",
    "default_cable_angles",
    "Load",
    "make_load",
    "gravity_in_base",
    "joint_torques",
    "joint_torque_jacobian",
    "potential_energy",
    "JointEquations",
    "ChainFrames",
    "chain_frames",
    "tip_pose",
    "backbone_points",
    "SOLVERS",
    "DEFAULT_SOLVER",
    "SolverOptions",
    "SolveStatus",
    "solve",
    "solve_batch",
    "SolveResult",
    "BatchSolveResult",
    # errors (snake_statics_core.errors)
    "SnakeStaticsError", "ParameterError", "InputError", "NoEquilibriumError", "DataFormatError", "OutputError",
]

__version__ = "0.1.0"

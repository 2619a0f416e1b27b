"""The node's parameters, one schema: every name with its default, unit, range, read-only flag and meaning.

The node declares its parameters from it (defaults, ranges, read-only flags,
descriptions), the parameter-file loader (:mod:`.config`) accepts exactly
these keys, the estimator's and the node's settings take their defaults from
it, and docs/CONVENTIONS.md lists it (:func:`markdown_table`; a test holds the
doc to it). The robot's defaults are :class:`~snake_statics_core.model.params.RobotParams`'
own. Units are SI and stated in each description.
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, fields
from typing import Any

from ..model.limits import DEFAULT_MIN_TENSION, MAX_TENSION
from ..model.params import RobotParams

__all__ = ["ParameterSpec", "ROBOT", "ESTIMATOR", "NODE", "URDF", "PARAMETERS", "REQUIRED", "DERIVED", "LIST_PARAMETERS",
           "ROBOT_PARAMETER_NAMES", "NODE_PARAMETER_NAMES", "ROS_PARAMETERS", "LIST_KINDS", "default",
           "empty_list_message", "markdown_table"]


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter of the node (and key of a parameter file).

    Attributes
    ----------
    name : str
    default : the value when not given; None for a required robot parameter, or one derived from others
        (``cable_angles``: the paper's layout; ``tension_gain``/``tension_bias``: one per cable).
    description : what it is, its unit in brackets.
    read_only : fixed once the node runs (every robot parameter, the QoS and the executor).
    low, high : the range a run-time number must lie in (None = none).
    kind : ``"integer"``, ``"double"``, ``"bool"``, ``"string"``, ``"doubles"`` (a list of numbers),
        ``"integers"`` (a list of integers), ``"strings"`` (a list of names).
    """

    name: str
    default: object
    description: str
    read_only: bool = False
    low: float | None = None
    high: float | None = None
    kind: str = "double"


def _robot_default(name: str) -> object:
    """RobotParams' own default of a field (None where the field is required or derived)."""
    field = {f.name: f for f in fields(RobotParams)}[name]
    value = None if field.default is MISSING else field.default
    return list(value) if isinstance(value, tuple) else value


def _robot(name: str, description: str, kind: str = "double", derived: bool = False) -> ParameterSpec:
    """A robot parameter (read-only) with RobotParams' default; ``derived``: its value follows others where not
    given (the node then declares it with the robot's value)."""
    return ParameterSpec(name, None if derived else _robot_default(name), description, True, kind=kind)


#: The robot's geometry, masses, constant tip load and calibrations (read-only).
ROBOT = (
    _robot("n_links", "number of links n (link 1 is the base link)", "integer"),
    _robot("link_length", "L [m]: centre-to-centre distance of two adjacent straight links"),
    _robot("contact_radius", "R [m]: radius of both cylindrical contact surfaces"),
    _robot("cable_radius", "r [m]: distance of every cable from the centre line (or cable_radii)", derived=True),
    _robot("orientation_angle", "alpha [rad]: angle between the two bending planes (or "
                                "segment_orientation_angle)", derived=True),
    _robot("link_mass", "[kg] mass of each of links 2..n (default 0: gravity ignored; or link_masses)", derived=True),
    _robot("base_offset", "[m] base frame origin to the base link's bottom face, along z"),
    _robot("tip_offset", "[m] tip point beyond the distal link's free end"),
    _robot("gravity", "[m/s^2] gravitational acceleration"),
    _robot("cable_angles", "[rad] cable angles psi_j (default: the paper's layout for orientation_angle)", "doubles"),
    _robot("tip_mass", "[kg] point mass at the tip"),
    _robot("tip_force", "[N] constant force on the tip point, base_link (x, y, z)", "doubles"),
    _robot("tip_moment", "[N m] constant moment on the distal link, base_link (x, y, z)", "doubles"),
    _robot("base_tilt", "[rad] rotation vector v of the base after the IMU: R_true = R(q_wb) Rot(v)", "doubles"),
    _robot("tension_gain", "[-] load-cell gain per cable: true = gain x measured + bias (default 1)", "doubles"),
    _robot("tension_bias", "[N] load-cell bias per cable: true = gain x measured + bias (default 0)", "doubles"),
    _robot("mu", "[1/rad] cable friction: T_j exp(-mu sum |theta_m|) at joint k"),
    _robot("joint_friction", "[N m] Coulomb friction torque of every rolling joint: each sample is reached from "
                             "the one before (hysteresis); 0 = none"),
    _robot("frame_rotation", "[rad] rotation vector of the frame measured tips are in (a tracker's): p_measured = "
                             "R(frame_rotation) p + frame_translation", "doubles"),
    _robot("frame_translation", "[m] origin of the frame measured tips are in, in base_link (see frame_rotation)",
           "doubles"),
    _robot("segment_links", "links per segment, base to tip, adding up to n_links (default: one segment)",
           "integers", derived=True),
    _robot("segment_orientation_angle", "[rad] alpha of each segment (default: orientation_angle for each)",
           "doubles", derived=True),
    _robot("cable_radii", "[m] each cable's distance from the centre line (default: cable_radius for each)",
           "doubles", derived=True),
    _robot("cable_segment", "the segment (1-based) on whose last link each cable ends, pulling on that link "
                            "(required with several segments; default: the distal link)", "integers", derived=True),
    _robot("link_masses", "[kg] the masses of links 2..n, n - 1 values (default: link_mass each)", "doubles",
           derived=True),
)

#: The estimator's run-time settings (:class:`~snake_statics_core.app.estimator.EstimatorSettings`).
ESTIMATOR = (
    ParameterSpec("solver", "newton", "equilibrium solver: newton, gauss_seidel", kind="string"),
    ParameterSpec("tolerance", 0.0, "stopping tolerance: Newton step [rad] or, for gauss_seidel, tip step [m]; "
                                    "0 = the solver's default (1e-10 rad, 1e-12 m); else at least 1e-15 (rounding)",
                  low=0.0, high=1e-3),
    ParameterSpec("max_iterations", 0, "iteration limit of the solver; 0 = its default (newton 100, gauss_seidel "
                                       "10000)", kind="integer", low=0, high=1_000_000),
    ParameterSpec("base_orientation", [0.0, 0.0, 0.0, 1.0],
                  "q_wb (x, y, z, w) used until the first base_orientation message (never after)", kind="doubles"),
    ParameterSpec("imu_rotation", [0.0, 0.0, 0.0, 1.0],
                  "q_bi (x, y, z, w): the IMU's orientation in base_link (its mounting); a base_orientation q_wi "
                  "becomes q_wb = q_wi q_bi^-1, before base_tilt", True, kind="doubles"),
    ParameterSpec("max_orientation_age", 1.0, "[s] an orientation older than this (vs the tensions' stamp) is "
                                              "stale; 0 = never", low=0.0, high=3600.0),
    ParameterSpec("orientation_timeout", "reject",
                  "what a tension message whose orientation is stale gets: reject (orientation_stale) or hold "
                  "(the last orientation, counted and reported with its age)", kind="string"),
    ParameterSpec("held_orientation_rate", 0.0, "[rad/s] how fast the base may turn while its orientation is held "
                                                "(orientation_timeout hold): the held orientation's covariance "
                                                "grows by (rate x its age)^2 rad^2 about every axis; 0 = the fastest "
                                                "turn seen between two consecutive orientations", low=0.0,
                  high=100.0),
    ParameterSpec("tension_stddev", 0.01, "[N] per-cable tension noise propagated into tip_pose_with_covariance",
                  low=0.0, high=100.0),
    ParameterSpec("gravity_compensation", True, "compensate the links' gravity (false = the model without "
                                                "gravity)", kind="bool"),
    ParameterSpec("measured_tip_sigma", 0.0, "[m] noise of a measured_tip_pose coordinate, for "
                                             "estimated_tip_wrench (0 = not set)"),
    ParameterSpec("measured_theta_sigma", 0.0, "[rad] noise of a measured_joint_states angle, for "
                                               "estimated_tip_wrench (0 = not set)"),
    ParameterSpec("max_measurement_age", 0.1, "[s] a measurement pairs with the latest solved tensions at most "
                                              "this much older (0 = no limit)", low=0.0, high=3600.0),
    ParameterSpec("cable_names", None, "the names of the cables' efforts in cable_tensions, in cable order (default "
                                       "cable_1..cable_N); a message's other names are not read", True,
                  kind="strings"),
)

#: What only the node has: its outputs' frame and rates, its QoS and its executor.
NODE = (
    ParameterSpec("base_frame", "base_link", "frame_id of every output, after frame_prefix", kind="string"),
    ParameterSpec("frame_prefix", "", "prefix of every output's frame_id (frame_prefix + base_frame), "
                                      "robot_state_publisher's frame_prefix for the same robot (left/ under the "
                                      "namespace left: left/base_link)", kind="string"),
    ParameterSpec("publish_markers", True, "publish visualization markers", kind="bool"),
    ParameterSpec("marker_rate", 10.0, "[Hz] markers at most this often (0 = with every estimate)", low=0.0,
                  high=1000.0),
    ParameterSpec("compliance_rate", 10.0, "[Hz] tip_compliance at most this often (0 = with every estimate)",
                  low=0.0, high=1000.0),
    ParameterSpec("input_qos_depth", 5, "history depth of the input subscriptions", True, 1, 1000, "integer"),
    ParameterSpec("input_qos_reliable", False, "reliable inputs instead of sensor-data (best effort) QoS", True,
                  kind="bool"),
    ParameterSpec("executor", "events", "executor of the node's own process: events, single_threaded (events: "
                                        "rclpy's EventsExecutor, which dispatches in C++)", True, kind="string"),
    ParameterSpec("command_tension_range", [DEFAULT_MIN_TENSION, MAX_TENSION], "[N] MIN, MAX of the tensions tension_command sends "
                                                               "for a tip_target (default: a positive minimum, no "
                                                               "maximum but the physical range)", kind="doubles"),
    ParameterSpec("command_max_compliance", 0.0, "[m/N] the largest tip compliance a tension_command may leave (the "
                                                 "stiffness first, the tip as close to the target as it allows); 0 = "
                                                 "no bound", low=0.0, high=1000.0),
)

#: The URDF's joint limits (read-only; the node declares them so that the launch file's parameter file is its own).
URDF = (
    ParameterSpec("joint_effort_limit", None, f"[N m] effort limit of every rolling joint in the URDF (MoveIt and "
                                              f"ros2_control read it; default: the most the cables can exert, "
                                              f"n_cables x {MAX_TENSION:g} N x the largest cable radius)", True),
    ParameterSpec("joint_velocity_limit", 3.141592653589793, "[rad/s] velocity limit of every rolling joint in the "
                                                             "URDF (the quasi-static model sets none; default: the "
                                                             "joint's whole range, pi rad, in 1 s)", True),
)

#: rclpy's own parameters that a parameter file may set for the node.
ROS_PARAMETERS = ("use_sim_time", "qos_overrides")

PARAMETERS = {p.name: p for p in ROBOT + ESTIMATOR + NODE + URDF}
#: The robot parameters a file must give (cable_radius or cable_radii, and orientation_angle or
#: segment_orientation_angle with cable_angles, are checked by RobotParams).
REQUIRED = ("n_links", "link_length", "contact_radius")
#: The robot parameters derived where not given (the node declares them with the robot's values).
DERIVED = tuple(p.name for p in ROBOT if p.default is None and p.name not in REQUIRED)
LIST_PARAMETERS = tuple(p.name for p in ROBOT if p.kind in ("doubles", "integers"))
ROBOT_PARAMETER_NAMES = tuple(p.name for p in ROBOT)
NODE_PARAMETER_NAMES = tuple(p.name for p in ESTIMATOR + NODE + URDF) + ROS_PARAMETERS


#: The kinds of the parameters whose value is a list.
LIST_KINDS = ("doubles", "integers", "strings")


def empty_list_message(name: str) -> str:
    """The one error of list parameter ``name`` given as an empty list, on the command line as in the node: an
    empty list names nothing, and ROS 2 cannot even type it (the node sees no value at all)."""
    what = "names" if PARAMETERS[name].kind == "strings" else "numbers"
    return f"{name} is an empty list: give its {what}, or leave the key out for its default"


def default(name: str) -> Any:
    """The default of parameter ``name`` (a tuple for a list, so that a frozen record may hold it; an empty
    tuple for a derived list)."""
    value = PARAMETERS[name].default
    if value is None and PARAMETERS[name].kind == "strings":
        return ()
    return tuple(value) if isinstance(value, list) else value


def markdown_table() -> str:
    """The table of every parameter, as docs/CONVENTIONS.md lists them."""
    rows = ["| parameter | default | read-only | meaning |", "|---|---|---|---|"]
    for group, specs in (("robot", ROBOT), ("estimator", ESTIMATOR), ("node", NODE), ("urdf", URDF)):
        for p in specs:
            if p.default is None:
                shown = "required" if p.name in REQUIRED else "derived"
            else:
                shown = f"`{p.default}`".replace("True", "true").replace("False", "false")
            limits = "" if p.low is None else f" (range {p.low:g} to {p.high:g})"
            meaning = f"{group}: {p.description}{limits}".replace("|", "\\|")
            rows.append(f"| `{p.name}` | {shown} | {'yes' if p.read_only else 'no'} | {meaning} |")
    return "\n".join(rows)

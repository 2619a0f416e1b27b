"""The robot as a URDF: what robot_state_publisher turns into TF from the node's ``joint_states``, and RViz shows.

Links: ``base_link``, ``link_1`` .. ``link_n`` (frames at the link centres p_i
with orientations R_i, docs/CONVENTIONS.md "Frames") and ``tip`` (the tip
point, oriented like link n). Each link carries a cylinder of length L and
radius the largest cable radius (visual and collision) and its mass
(``link_masses``) as a solid cylinder's inertia; link 1, the fixed base link,
carries link 2's mass (the model ignores it: it does not move).

A rolling joint turns theta/2 about the axis a_k through the centre of
curvature of link k's top surface, and theta/2 about the parallel axis
through the centre of curvature of link k+1's bottom, 2R further along the
rolled direction. That is, with p_{k+1} = p_k + rho_k R_k n_k (Eq. 19):

- ``joint_k`` (revolute, driven by ``joint_states``): at (0, 0, L/2 - R) in
  link k, about a_k, by theta_k, into the massless ``link_k_top``;
- ``joint_k_unroll`` (mimic of ``joint_k``, multiplier -1/2): about a_k
  again at the same point, into ``link_k_rolled``: theta_k/2 in all so far;
- ``joint_k_roll`` (mimic, multiplier +1/2): at (0, 0, 2R) in that frame,
  about a_k, into ``link_{k+1}_bottom``;
- ``link_{k+1}_centre`` (fixed): (0, 0, L/2 - R) further, into ``link_{k+1}``.

The sum is the model's chain exactly: (L/2 - R)(z + Rot(a, theta) z) +
2R n = rho n, rotation Rot(a, theta). tests/test_urdf.py holds an
independent URDF reader to it at random angles.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..errors import InputError
from ..model.limits import MAX_TENSION
from ..model.params import RobotParams
from .conversions import joint_names
from .parameters import PARAMETERS

__all__ = ["robot_urdf", "link_names", "shipped_urdf_comment", "check_robot_name", "xml_comment", "JointLimits",
           "joint_limits"]

#: The joint range of the model, (-pi/2, pi/2): a rolling joint cannot roll further.
_LIMIT = math.pi / 2

# XML 1.0 (fifth edition): a Name (NameStartChar NameChar*), and the characters a document may hold (Char)
_NAME_START = ("A-Z_a-z:\u00C0-\u00D6\u00D8-\u00F6\u00F8-\u02FF\u0370-\u037D\u037F-\u1FFF\u200C-\u200D"
               "\u2070-\u218F\u2C00-\u2FEF\u3001-\uD7FF\uF900-\uFDCF\uFDF0-\uFFFD\U00010000-\U000EFFFF")
_XML_NAME = re.compile(f"[{_NAME_START}][{_NAME_START}\\-.0-9\u00B7\u0300-\u036F\u203F-\u2040]*")
_NOT_XML_CHAR = re.compile("[^\t\n\r\u0020-\uD7FF\uE000-\uFFFD\U00010000-\U0010FFFF]")


def check_robot_name(name: str, what: str = "the robot's name") -> str:
    """``name`` if it is an XML name, as the URDF's ``<robot name=...>`` (and an SRDF naming the same robot)
    needs: a letter, ``_`` or ``:`` first, then letters, digits, ``-``, ``.``, ``_``, ``:``; else InputError.

    >>> check_robot_name("snake_statics")
    'snake_statics'
    >>> check_robot_name("")
    Traceback (most recent call last):
    ...
    snake_statics_core.errors.InputError: the robot's name must not be empty
    """
    if not isinstance(name, str) or not name:
        raise InputError(f"{what} must not be empty")
    if not _XML_NAME.fullmatch(name):
        raise InputError(f"{what} must be an XML name (a letter, '_' or ':' first, then letters, digits, '-', '.', "
                         f"'_', ':'), got {ascii(name)}")
    return name


def xml_comment(text: str) -> str:
    """``text`` as XML comment lines: characters XML cannot hold (control characters, a file name's undecodable
    bytes) written as ``\\xNN`` escapes, ``--`` (which would end the comment) broken up."""
    def escape(match: re.Match[str]) -> str:
        code = ord(match.group())
        return f"\\x{code - 0xDC00:02x}" if 0xDC80 <= code <= 0xDCFF else ascii(match.group())[1:-1]

    lines = (_NOT_XML_CHAR.sub(escape, line).replace("--", "- -") for line in text.splitlines())
    return "".join(f"<!-- {line} -->\n" for line in lines if line)


@dataclass(frozen=True)
class JointLimits:
    """The effort [N m] and velocity [rad/s] limits of every rolling joint in the URDF (MoveIt and ros2_control
    read them; 0 would forbid any motion)."""

    effort: float
    velocity: float


def joint_limits(params: RobotParams, values: Mapping[str, Any] | None = None) -> JointLimits:
    """The joint limits a parameter file's ``values`` give (``joint_effort_limit``, ``joint_velocity_limit``),
    each finite and > 0, or InputError naming the key. Defaults: the most torque the cables can exert about a
    joint at the largest tension the model accepts (n_cables x MAX_TENSION x the largest cable radius: a cable
    acts at most its radius from a rolling axis), and the schema's velocity.

    >>> from snake_statics_core.model import paper_data
    >>> joint_limits(paper_data.experiment_robot())
    JointLimits(effort=3000.0, velocity=3.141592653589793)
    """
    values = {} if values is None else values
    out = {}
    for name, fallback in (("joint_effort_limit", params.n_cables * MAX_TENSION * max(params.cable_radii)),
                           ("joint_velocity_limit", PARAMETERS["joint_velocity_limit"].default)):
        value = values.get(name, fallback)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise InputError(f"{name} must be a finite number > 0, got {value!r}")
        out[name] = float(value)
    return JointLimits(out["joint_effort_limit"], out["joint_velocity_limit"])


def link_names(n_links: int) -> list[str]:
    """``link_1`` .. ``link_n``: the URDF's link frames, in chain order (the tip is ``tip``)."""
    return [f"link_{i + 1}" for i in range(n_links)]


def _vec(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def _inertial(mass: float, length: float, radius: float) -> str:
    """A solid cylinder's inertia about its centre (z along the cylinder), or nothing for no mass."""
    if mass <= 0.0:
        return ""
    ixx = mass * (3.0 * radius ** 2 + length ** 2) / 12.0
    izz = mass * radius ** 2 / 2.0
    return (f'    <inertial>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n      <mass value="{mass!r}"/>\n'
            f'      <inertia ixx="{ixx!r}" ixy="0.0" ixz="0.0" iyy="{ixx!r}" iyz="0.0" izz="{izz!r}"/>\n'
            f'    </inertial>\n')


def _body(name: str, mass: float, length: float, radius: float) -> str:
    shape = f'<cylinder radius="{radius!r}" length="{length!r}"/>'
    return (f'  <link name="{name}">\n'
            f'    <visual>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n      <geometry>{shape}</geometry>\n'
            f'      <material name="snake_statics_link"/>\n    </visual>\n'
            f'    <collision>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n      <geometry>{shape}</geometry>\n'
            f'    </collision>\n{_inertial(mass, length, radius)}  </link>\n')


def _joint(name: str, kind: str, parent: str, child: str, xyz, axis=None, *, mimic: tuple[str, float] | None = None,
           limits: JointLimits | None = None, share: float = 1.0) -> str:
    """A URDF joint; a revolute one (``axis``) turns ``share`` of a rolling joint's angle (a mimic joint's
    multiplier), within that share of its range and velocity, with its effort limit."""
    out = [f'  <joint name="{name}" type="{kind}">', f'    <parent link="{parent}"/>', f'    <child link="{child}"/>',
           f'    <origin xyz="{_vec(xyz)}" rpy="0 0 0"/>']
    if axis is not None:
        assert limits is not None
        out.append(f'    <axis xyz="{_vec(axis)}"/>')
        out.append(f'    <limit lower="{-_LIMIT * share!r}" upper="{_LIMIT * share!r}" effort="{limits.effort!r}" '
                   f'velocity="{limits.velocity * share!r}"/>')
    if mimic is not None:
        out.append(f'    <mimic joint="{mimic[0]}" multiplier="{mimic[1]!r}" offset="0.0"/>')
    out.append("  </joint>")
    return "\n".join(out) + "\n"


def robot_urdf(params: RobotParams, name: str = "snake_statics", comment: str = "",
               limits: JointLimits | None = None) -> str:
    """The URDF (XML text) of ``params``: see the module notes. ``name`` must be an XML name
    (:func:`check_robot_name`); ``comment`` goes into XML comments (:func:`xml_comment`); ``limits``: the
    joints' (None: :func:`joint_limits`' defaults)."""
    from xml.sax.saxutils import quoteattr        # (here: it imports urllib and http, 35 ms of every command's start)
    check_robot_name(name)
    limits = joint_limits(params) if limits is None else limits
    L, R = params.link_length, params.contact_radius
    radius = max(params.cable_radii)
    masses = params.masses
    links = link_names(params.n_links)
    joints = joint_names(params.n_joints)
    axes = np.asarray(params.joint_axes, dtype=float)
    note = xml_comment(comment)
    parts = ['<?xml version="1.0"?>\n', note, f"<robot name={quoteattr(name)}>\n",
             '  <material name="snake_statics_link">\n    <color rgba="0.55 0.6 0.65 1.0"/>\n  </material>\n',
             '  <link name="base_link"/>\n', _body(links[0], float(masses[1]), L, radius),
             _joint(f"{links[0]}_mount", "fixed", "base_link", links[0], (0.0, 0.0, params.base_offset + L / 2.0))]
    for k, joint in enumerate(joints):
        top, rolled, bottom = f"{links[k]}_top", f"{links[k]}_rolled", f"{links[k + 1]}_bottom"
        a = axes[k]
        parts += [f'  <link name="{top}"/>\n', f'  <link name="{rolled}"/>\n', f'  <link name="{bottom}"/>\n',
                  _body(links[k + 1], float(masses[k + 1]), L, radius),
                  _joint(joint, "revolute", links[k], top, (0.0, 0.0, L / 2.0 - R), a, limits=limits),
                  _joint(f"{joint}_unroll", "revolute", top, rolled, (0.0, 0.0, 0.0), a, mimic=(joint, -0.5),
                         limits=limits, share=0.5),
                  _joint(f"{joint}_roll", "revolute", rolled, bottom, (0.0, 0.0, 2.0 * R), a, mimic=(joint, 0.5),
                         limits=limits, share=0.5),
                  _joint(f"{links[k + 1]}_centre", "fixed", bottom, links[k + 1], (0.0, 0.0, L / 2.0 - R))]
    tip_inertial = _inertial(params.tip_mass, 0.0, 0.0)
    parts += [f'  <link name="tip">\n{tip_inertial}  </link>\n' if tip_inertial else '  <link name="tip"/>\n',
              _joint("tip_point", "fixed", links[-1], "tip", (0.0, 0.0, L / 2.0 + params.tip_offset)),
              "</robot>\n"]
    return "".join(parts)


def shipped_urdf_comment(config_stem: str) -> str:
    """The comment of a shipped URDF (msg_examples/urdf/<stem>.urdf, made from config/<stem>.yaml)."""
    return f"{config_stem}.yaml by snake-statics urdf (scripts/make_configs.py); do not edit"

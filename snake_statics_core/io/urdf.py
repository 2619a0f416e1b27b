"""The robot as a URDF: what robot_state_publisher turns into TF from the node's ``joint_states``, and RViz shows.

Links: ``base_link``, ``link_1`` .. ``link_n`` (frames at the link centres p_i
with orientations R_i, docs/CONVENTIONS.md "Frames") and ``tip`` (the tip
point, oriented like link n). Each link carries a cylinder of length L and
radius ``cable_radius`` (visual and collision) and the link mass as a solid
cylinder's inertia; link 1, the fixed base link, carries the same mass (the
model ignores it: it does not move).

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

import numpy as np

from ..model.params import RobotParams
from .conversions import joint_names

__all__ = ["robot_urdf", "link_names", "shipped_urdf_comment"]

#: The joint range of the model, (-pi/2, pi/2): a rolling joint cannot roll further.
_LIMIT = math.pi / 2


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
           limit: float = _LIMIT) -> str:
    out = [f'  <joint name="{name}" type="{kind}">', f'    <parent link="{parent}"/>', f'    <child link="{child}"/>',
           f'    <origin xyz="{_vec(xyz)}" rpy="0 0 0"/>']
    if axis is not None:
        out.append(f'    <axis xyz="{_vec(axis)}"/>')
        out.append(f'    <limit lower="{-limit!r}" upper="{limit!r}" effort="0.0" velocity="0.0"/>')
    if mimic is not None:
        out.append(f'    <mimic joint="{mimic[0]}" multiplier="{mimic[1]!r}" offset="0.0"/>')
    out.append("  </joint>")
    return "\n".join(out) + "\n"


def robot_urdf(params: RobotParams, name: str = "snake_statics", comment: str = "") -> str:
    """The URDF (XML text) of ``params``: see the module notes. ``comment`` goes into an XML comment."""
    from xml.sax.saxutils import quoteattr        # (here: it imports urllib and http, 35 ms of every command's start)
    L, R = params.link_length, params.contact_radius
    radius = params.cable_radius
    links = link_names(params.n_links)
    joints = joint_names(params.n_joints)
    axes = np.asarray(params.joint_axes, dtype=float)
    note = "".join(f"<!-- {line.replace('--', '- -')} -->\n" for line in comment.splitlines() if line)
    parts = ['<?xml version="1.0"?>\n', note, f"<robot name={quoteattr(name)}>\n",
             '  <material name="snake_statics_link">\n    <color rgba="0.55 0.6 0.65 1.0"/>\n  </material>\n',
             '  <link name="base_link"/>\n', _body(links[0], params.link_mass, L, radius),
             _joint(f"{links[0]}_mount", "fixed", "base_link", links[0], (0.0, 0.0, params.base_offset + L / 2.0))]
    for k, joint in enumerate(joints):
        top, rolled, bottom = f"{links[k]}_top", f"{links[k]}_rolled", f"{links[k + 1]}_bottom"
        a = axes[k]
        parts += [f'  <link name="{top}"/>\n', f'  <link name="{rolled}"/>\n', f'  <link name="{bottom}"/>\n',
                  _body(links[k + 1], params.link_mass, L, radius),
                  _joint(joint, "revolute", links[k], top, (0.0, 0.0, L / 2.0 - R), a),
                  _joint(f"{joint}_unroll", "revolute", top, rolled, (0.0, 0.0, 0.0), a, mimic=(joint, -0.5),
                         limit=_LIMIT / 2.0),
                  _joint(f"{joint}_roll", "revolute", rolled, bottom, (0.0, 0.0, 2.0 * R), a, mimic=(joint, 0.5),
                         limit=_LIMIT / 2.0),
                  _joint(f"{links[k + 1]}_centre", "fixed", bottom, links[k + 1], (0.0, 0.0, L / 2.0 - R))]
    tip_inertial = _inertial(params.tip_mass, 0.0, 0.0)
    parts += [f'  <link name="tip">\n{tip_inertial}  </link>\n' if tip_inertial else '  <link name="tip"/>\n',
              _joint("tip_point", "fixed", links[-1], "tip", (0.0, 0.0, L / 2.0 + params.tip_offset)),
              "</robot>\n"]
    return "".join(parts)


def shipped_urdf_comment(config_stem: str) -> str:
    """The comment of a shipped URDF (msg_examples/urdf/<stem>.urdf, made from config/<stem>.yaml)."""
    return f"{config_stem}.yaml by snake-statics urdf (scripts/make_configs.py); do not edit"

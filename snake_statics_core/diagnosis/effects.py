"""Model extensions a diagnosis can name (docs/CONVENTIONS.md, "Effects a diagnosis can name").

Notation:

=====================  ==============================================  ===========
name                   what is different in reality                    parameters
=====================  ==============================================  ===========
``none``               nothing beyond measurement noise                -
``link_mass``          the links' masses differ from the nominal ones  m [kg] (their mean)
                       by a common factor
``tip_payload``        an unmodelled point mass at the tip             m_tip [kg]
``base_tilt``          R_true = R(q_wb) Rot(v)                         v [rad] (3)
``tension_bias``       true tension = measured + b_j                   b [N] (n_cables)
``cable_friction``     at joint k a cable carries                      mu [1/rad]
                       T_j exp(-mu sum_{m<k} abs(theta_m))
``tension_gain``       true tension = g_j x measured                   g [-] (n_cables)
``orientation_angle``  the angle between the bending planes            alpha [rad] (one per segment)
``contact_radius``     the rolling surfaces' radius                    R [m]
``cable_radius``       the cables' distance from the centre line       r [m] (their mean)
                       (by a common factor)
``link_length``        the links' centre-to-centre distance            L [m]
``base_offset``        base frame to the base link's bottom face       [m]
``tip_offset``         the tip point beyond the distal link            [m]
``measurement_frame``  measured tips are in a frame off base_link:     rotation vector [rad] (3),
                       p_measured = R(rotation) p + translation        translation [m] (3)
``joint_friction``     Coulomb friction in every rolling joint: each   tau_c [N m]
                       sample reached from the one before
=====================  ==============================================  ===========

The last six are the ``geometry`` family (``--effects geometry``). Every
effect is a change of :class:`~snake_statics_core.model.params.RobotParams`
fields, named by their YAML keys: the diagnosis' forward model is the one
every command and the node run with a calibrated parameter file
(``diagnose --write-config``), so the loop closes by construction. A value
the parameters refuse (r >= R, holes that cross) is outside the physical
range: the fit treats it as a misfit and never reports it.

The statics are homogeneous in the forces: every force and torque of the
model (tensions, weights, the tip load, biases, joint friction) times one
factor leaves every equilibrium as it was. Where an effect frees the
tensions' scale (``tension_gain``) and every other force of the model is
free too or zero (the link mass ignored: ``link_mass`` 0 in the file), the
data see force ratios only: :meth:`Effect.force_scale` names that
direction, and the fit fixes it (:mod:`.fit`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..model.params import RobotParams
from ..solvers import DEFAULT_OPTIONS, BatchSolveResult, SolverOptions, solve_sequence
from ..model.kinematics import chain_frames
from ..model.loads import Load, batch_inputs
from ..model.measured import tips_as_measured

__all__ = ["EFFECTS", "REGISTRY", "GEOMETRY", "FORCES", "register", "EffectModel", "Effect", "effect", "combine",
           "expand_effects", "ModelInputs", "apply_effect", "predict"]

#: The robot's forces and torques besides the cables' tensions (its fields; the weights only with gravity): with
#: the tensions, what the statics' scale symmetry multiplies.
FORCES = ("link_mass", "tip_mass", "tension_bias", "tip_force", "tip_moment", "joint_friction")
_WEIGHTS = ("link_mass", "tip_mass")

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Effect:
    """An effect (or several at once, or none: the nominal model) with its parameter vector for one robot.

    Attributes
    ----------
    name : str, ``none``, one effect's name, or several joined by '+' (as reports write it)
    labels : tuple of str, one per element of x (``base_tilt_x``, ``tension_bias_2``, ...)
    key : the parameter name in reports (docs/CONVENTIONS.md)
    unit : SI unit of every element
    lower, upper : (k,) bounds of a fit
    scale : (k,) typical size of a deviation, for finite differences, the optimiser and identifiability
    nominal : (k,) the nominal model's value of x (where a fit starts)
    model : the :class:`EffectModel` that defines it (None for the nominal model)
    causes : the names of the effects it is made of, in order (empty for the nominal model)
    parts : the single effects it is made of (itself for one; empty for none)
    """

    name: str
    labels: tuple[str, ...]
    key: str
    unit: str
    lower: FloatArray
    upper: FloatArray
    scale: FloatArray
    nominal: FloatArray
    model: "EffectModel | None"
    causes: tuple[str, ...] = ()
    parts: tuple["Effect", ...] = ()

    @property
    def size(self) -> int:
        return len(self.labels)

    def bound_kind(self, i: int, upper: bool) -> str:
        """'physical' or 'searched': what bound ``upper`` of parameter i is."""
        part, _ = self.locate(i)
        return "physical" if part.model.physical[int(upper)] else "searched"

    def locate(self, i: int) -> tuple["Effect", int]:
        """The single effect that parameter i belongs to, and its index there."""
        for part in self.parts:
            if i < part.size:
                return part, i
            i -= part.size
        raise IndexError(i)

    def split(self, x: npt.ArrayLike) -> list[FloatArray]:
        """x (k,) cut into the parts' parameter vectors."""
        return np.split(np.asarray(x, dtype=float), np.cumsum([part.size for part in self.parts])[:-1]) \
            if self.parts else []

    def report(self, x: npt.ArrayLike) -> dict[str, float | list[float]]:
        """x by the report keys of the parts (docs/CONVENTIONS.md): a number or a list each; {} for none."""
        return {part.key: float(a[0]) if part.model.scalar and part.size == 1 else [float(v) for v in a]
                for part, a in zip(self.parts, self.split(x))}

    def describe(self, x: npt.ArrayLike, std: npt.ArrayLike) -> str:
        """The fitted parameters with their uncertainty, for people (g, deg, N as fits each effect)."""
        return "; ".join(part.model.describe(a, b) for part, a, b in zip(self.parts, self.split(x), self.split(std)))

    def changes(self, x: npt.ArrayLike, params: RobotParams) -> dict[str, object]:
        """The RobotParams fields x sets (their YAML keys, so also what ``--write-config`` writes)."""
        out: dict[str, object] = {}
        for part, a in zip(self.parts, self.split(x)):
            out.update(part.model.changes(a, params))
        return out

    def apply(self, x: npt.ArrayLike, params: RobotParams) -> RobotParams:
        """The robot parameters with x applied (ParameterError where x is physically invalid)."""
        return params.replace(**self.changes(x, params)) if self.parts else params

    def force_scale(self, params: RobotParams, gravity: bool = True
                    ) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]] | None:
        """The statics' scale symmetry in x, where the data cannot see it: (scaled, anchor) masks of x, the
        parameters multiplied with every force (a common factor on them leaves every equilibrium unchanged)
        and those that set the tensions' scale (the load cells' gains, whose mean fixes the factor). None
        where some force of the model is neither free nor zero (it fixes the scale), or no part frees the
        tensions' scale."""
        if not any(part.model.tension_scale for part in self.parts):
            return None
        free = {part.key for part in self.parts if part.model.force_scaled}
        for key in FORCES:
            if key in free or (key in _WEIGHTS and not gravity):
                continue
            value = params.link_masses if key == "link_mass" else getattr(params, key)   # (one mass or one a link)
            if np.any(np.asarray(value, dtype=float) != 0.0):
                return None
        scaled = np.concatenate([np.full(part.size, part.model.force_scaled) for part in self.parts])
        anchor = np.concatenate([np.full(part.size, part.model.tension_scale) for part in self.parts])
        return scaled, anchor


@dataclass(frozen=True)
class ModelInputs:
    """What the solvers take for a batch under an effect: the changed robot, its calibrated inputs."""

    params: RobotParams
    tensions: FloatArray
    gravity: FloatArray
    friction: float


class EffectModel:
    """One effect a diagnosis can name: its parameters and which robot parameters they change.

    Subclasses set ``name``, ``key`` and ``unit`` and implement
    :meth:`parameters`, :meth:`start` and :meth:`changes`; :func:`register`
    adds them to :data:`REGISTRY`. Nothing else in the project branches on
    an effect's name.
    """

    name = ""
    key = ""
    unit = ""
    scalar = True                         #: reported as a number (else a list)
    #: whether the (lower, upper) bound is a physical limit (a mass >= 0, r < R) or the edge of the search
    physical = (False, False)
    #: whether its parameters are forces, torques or masses (a factor on every force multiplies them too)
    force_scaled = False
    #: whether its parameters set the tensions' scale (then only force ratios may be seen: Effect.force_scale)
    tension_scale = False

    def parameters(self, params: RobotParams) -> tuple[tuple[str, ...], FloatArray, FloatArray, FloatArray]:
        """(labels, lower, upper, scale) of the parameter vector."""
        raise NotImplementedError

    def start(self, params: RobotParams, size: int) -> FloatArray:
        """The nominal model's value of x: the robot parameter as the file gives it."""
        value = getattr(params, self.key)
        return np.array([value] if self.scalar else value, dtype=float)

    def changes(self, x: FloatArray, params: RobotParams) -> dict[str, object]:
        """The RobotParams fields x sets (their YAML keys, so also what ``--write-config`` writes)."""
        return {self.key: float(x[0]) if self.scalar else tuple(float(v) for v in x)}

    def describe(self, x: FloatArray, std: FloatArray) -> str:
        return f"{self.key} = {x[0]:.4g} +- {std[0]:.2g} {self.unit}"


REGISTRY: dict[str, EffectModel] = {}


def register(cls: type[EffectModel]) -> type[EffectModel]:
    """Class decorator: the effect is a candidate of every diagnosis from now on."""
    REGISTRY[cls.name] = cls()
    return cls


def _grams(key: str, x: FloatArray, std: FloatArray) -> str:
    return f"{key} = {1000 * x[0]:.2f} g +- {1000 * std[0]:.2f} g"


@register
class LinkMass(EffectModel):
    """The links' masses are off by a common factor: x is the mean mass of links 2..n (their ratios kept), so
    on a robot of one ``link_mass`` it is that mass."""

    name, key, unit = "link_mass", "link_mass", "kg"
    physical = (True, False)
    force_scaled = True

    def parameters(self, params):
        mean = float(np.mean(params.link_masses))
        return ("link_mass",), np.array([0.0]), np.array([max(0.05, 10.0 * mean)]), np.array([max(mean, 1e-3)])

    def start(self, params, size):
        return np.array([np.mean(params.link_masses)])

    def changes(self, x, params):
        if params.link_mass is not None:                       # one mass: that mass
            return {"link_mass": float(x[0])}
        nominal = np.asarray(params.link_masses)
        return {"link_masses": tuple(float(m) for m in nominal * (float(x[0]) / float(np.mean(nominal))))}

    def describe(self, x, std):
        return _grams(self.key, x, std)


@register
class TipPayload(EffectModel):
    name, key, unit = "tip_payload", "tip_mass", "kg"
    physical = (True, False)
    force_scaled = True

    def parameters(self, params):
        return ("tip_mass",), np.array([0.0]), np.array([max(0.5, 10.0 * params.tip_mass)]), np.array([5e-3])

    def describe(self, x, std):
        return _grams(self.key, x, std)


@register
class BaseTilt(EffectModel):
    name, key, unit, scalar = "base_tilt", "base_tilt", "rad", False

    def parameters(self, params):
        v = np.asarray(params.base_tilt)
        return ("base_tilt_x", "base_tilt_y", "base_tilt_z"), v - 0.6, v + 0.6, np.full(3, 0.05)

    def describe(self, x, std):
        return (f"base_tilt = ({', '.join(f'{math.degrees(v):.2f}' for v in x)}) deg "
                f"+- ({', '.join(f'{math.degrees(v):.2f}' for v in std)}) deg (rotation vector)")


@register
class TensionBias(EffectModel):
    name, key, unit, scalar = "tension_bias", "tension_bias", "N", False
    force_scaled = True

    def parameters(self, params):
        nc, b = params.n_cables, np.asarray(params.tension_bias)
        return tuple(f"tension_bias_{j + 1}" for j in range(nc)), b - 3.0, b + 3.0, np.full(nc, 0.1)

    def describe(self, x, std):
        return (f"tension_bias = ({', '.join(f'{v:+.3f}' for v in x)}) N "
                f"+- ({', '.join(f'{v:.3f}' for v in std)}) N")


@register
class CableFriction(EffectModel):
    name, key, unit = "cable_friction", "mu", "1/rad"
    physical = (True, False)

    def parameters(self, params):
        return ("mu",), np.array([0.0]), np.array([max(2.0, 2.0 * params.mu)]), np.array([0.05])

    def describe(self, x, std):
        return f"mu = {x[0]:.4f} +- {std[0]:.4f} 1/rad"


@register
class TensionGain(EffectModel):
    """A load cell's scale is off: true tension = g_j x measured (g = 1 nominal); with tension_bias, the
    load cells' calibration."""

    name, key, unit, scalar = "tension_gain", "tension_gain", "-", False
    force_scaled = tension_scale = True

    def parameters(self, params):
        nc, g = params.n_cables, np.asarray(params.tension_gain)
        return tuple(f"tension_gain_{j + 1}" for j in range(nc)), 0.5 * g, 2.0 * g, np.full(nc, 0.05)

    def describe(self, x, std):
        return (f"tension_gain = ({', '.join(f'{v:.3f}' for v in x)}) "
                f"+- ({', '.join(f'{v:.3f}' for v in std)})")


class _Geometry(EffectModel):
    """One geometric parameter off its nominal value. Subclasses give ``key`` and :meth:`limits`:
    (lower, upper, typical deviation) around the nominal value ``v``."""

    unit = "m"

    def limits(self, v: float, params: RobotParams) -> tuple[float, float, float]:
        raise NotImplementedError

    def parameters(self, params):
        lo, hi, scale = self.limits(float(getattr(params, self.key)), params)
        return (self.key,), np.array([lo]), np.array([hi]), np.array([scale])

    def describe(self, x, std):
        return f"{self.key} = {1000 * x[0]:.3f} mm +- {1000 * std[0]:.3f} mm"


@register
class OrientationAngle(_Geometry):
    """The angle between the bending planes, one per segment (``segment_orientation_angle``) on a robot of
    several. The paper's default cable layout (no ``cable_angles`` in the file) turns with alpha; an explicit
    layout stays."""

    name = key = "orientation_angle"
    unit = "rad"
    physical = (True, True)

    def parameters(self, params):
        count = len(params.segment_links)
        labels = ("orientation_angle",) if count == 1 else tuple(f"orientation_angle_{s + 1}" for s in range(count))
        return (labels, np.full(count, -math.pi / 2), np.full(count, math.pi / 2),
                np.full(count, math.radians(2.0)))

    def start(self, params, size):
        return np.asarray(params.segment_orientation_angle, dtype=float)

    def changes(self, x, params):
        if len(x) == 1:
            return {"orientation_angle": float(x[0])}
        return {"segment_orientation_angle": tuple(float(v) for v in x)}

    def describe(self, x, std):
        if len(x) == 1:
            return f"orientation_angle = {math.degrees(x[0]):.2f} deg +- {math.degrees(std[0]):.2f} deg"
        return (f"segment_orientation_angle = ({', '.join(f'{math.degrees(v):.2f}' for v in x)}) deg "
                f"+- ({', '.join(f'{math.degrees(v):.2f}' for v in std)}) deg")


@register
class ContactRadius(_Geometry):
    name = key = "contact_radius"
    physical = (True, False)

    def limits(self, v, params):                  # r < R: the holes lie on the contact surfaces
        return max(params.cable_radii) * (1.0 + 1e-6), 3.0 * v, 0.03 * v


@register
class CableRadius(_Geometry):
    """The cables' distance from the centre line is off by a common factor: x is their mean radius (their
    ratios kept), so on a robot of one ``cable_radius`` it is that radius."""

    name = key = "cable_radius"
    physical = (False, True)

    def limits(self, v, params):                  # the largest radius stays below R
        return 1e-3 * v, params.contact_radius * (1.0 - 1e-6) * v / max(params.cable_radii), 0.03 * v

    def parameters(self, params):
        lo, hi, scale = self.limits(float(np.mean(params.cable_radii)), params)
        return (self.key,), np.array([lo]), np.array([hi]), np.array([scale])

    def start(self, params, size):
        return np.array([np.mean(params.cable_radii)])

    def changes(self, x, params):
        if params.cable_radius is not None:
            return {"cable_radius": float(x[0])}
        nominal = np.asarray(params.cable_radii)
        return {"cable_radii": tuple(float(r) for r in nominal * (float(x[0]) / float(np.mean(nominal))))}


@register
class LinkLength(_Geometry):
    name = key = "link_length"

    def limits(self, v, params):                  # too short a link makes its holes cross: refused
        return 0.2 * v, 3.0 * v, 0.02 * v


@register
class BaseOffset(_Geometry):
    name = key = "base_offset"

    def limits(self, v, params):
        return v - 0.05, v + 0.05, 1e-3


@register
class TipOffset(_Geometry):
    name = key = "tip_offset"

    def limits(self, v, params):
        return v - 0.05, v + 0.05, 1e-3


@register
class MeasurementFrame(EffectModel):
    """The tracker's frame is a fixed rigid transform off base_link: p_measured = R(frame_rotation) p +
    frame_translation (its registration to the robot's base is off)."""

    name, key, unit, scalar = "measurement_frame", "measurement_frame", "rad, m", False

    def parameters(self, params):
        v, t = np.asarray(params.frame_rotation), np.asarray(params.frame_translation)
        labels = ("frame_rotation_x", "frame_rotation_y", "frame_rotation_z", "frame_translation_x",
                  "frame_translation_y", "frame_translation_z")
        return (labels, np.concatenate([v - 0.5, t - 0.05]), np.concatenate([v + 0.5, t + 0.05]),
                np.array([0.01] * 3 + [1e-3] * 3))

    def start(self, params, size):
        return np.concatenate([np.asarray(params.frame_rotation, dtype=float),
                               np.asarray(params.frame_translation, dtype=float)])

    def changes(self, x, params):
        return {"frame_rotation": tuple(float(v) for v in x[:3]), "frame_translation": tuple(float(v) for v in x[3:])}

    def describe(self, x, std):
        return (f"measurement_frame: rotation ({', '.join(f'{math.degrees(v):.2f}' for v in x[:3])}) deg "
                f"+- ({', '.join(f'{math.degrees(v):.2f}' for v in std[:3])}) deg (rotation vector), translation "
                f"({', '.join(f'{1000 * v:.2f}' for v in x[3:])}) mm +- "
                f"({', '.join(f'{1000 * v:.2f}' for v in std[3:])}) mm")



@register
class JointFriction(EffectModel):
    """Coulomb friction in every rolling joint: the samples, in time order, are one quasi-static history and
    each state depends on the path (hysteresis; :mod:`snake_statics_core.solvers.joint_friction`)."""

    name, key, unit = "joint_friction", "joint_friction", "N m"
    physical = (True, False)
    force_scaled = True

    def parameters(self, params):
        return ("joint_friction",), np.array([0.0]), np.array([max(0.05, 10.0 * params.joint_friction)]), \
            np.array([1e-3])

    def describe(self, x, std):
        return f"joint_friction = {1000 * x[0]:.3f} mN m +- {1000 * std[0]:.3f} mN m"


#: Every name a diagnosis can give: ``none`` and the registered effects, in registration order.
EFFECTS = ("none", *REGISTRY)
#: The geometry family, by YAML key: ``--effects geometry`` means these.
GEOMETRY = tuple(name for name, model in REGISTRY.items() if isinstance(model, _Geometry))
#: Names ``--effects`` accepts for several effects at once.
FAMILIES = {"geometry": GEOMETRY}


def expand_effects(names: list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """Effect names with families (``geometry``) expanded, in order, without repeats.

    Raises
    ------
    InputError
        An unknown name.
    """
    out: list[str] = []
    for name in names:
        members = FAMILIES.get(name, (name,))
        for m in members:
            if m not in REGISTRY:
                raise InputError(f"--effects: unknown effect {name!r}; effects are {', '.join(REGISTRY)} "
                                 f"(and {', '.join(FAMILIES)} for {', '.join(GEOMETRY)})")
            if m not in out:
                out.append(m)
    return tuple(out)


def _single(name: str, params: RobotParams) -> Effect:
    model = REGISTRY[name]
    labels, lower, upper, scale = model.parameters(params)
    single = Effect(name, labels, model.key, model.unit, lower, upper, scale, model.start(params, len(labels)),
                    model, (name,))
    object.__setattr__(single, "parts", (single,))     # one effect is its own only part
    return single


def combine(effects: Sequence[Effect]) -> Effect:
    """Several effects at once: their parameters side by side, applied together (none for no effect)."""
    parts = tuple(part for e in effects for part in e.parts)
    if len(parts) == 1:
        return parts[0]
    cat = lambda name: np.concatenate([getattr(p, name) for p in parts]) if parts else np.zeros(0)   # noqa: E731
    return Effect("+".join(p.name for p in parts) or "none", tuple(label for p in parts for label in p.labels),
                  "+".join(p.key for p in parts), "+".join(dict.fromkeys(p.unit for p in parts)), cat("lower"),
                  cat("upper"), cat("scale"), cat("nominal"), None, tuple(p.name for p in parts), parts)


def effect(name: str, params: RobotParams) -> Effect:
    """The :class:`Effect` called ``name`` for a robot: ``none``, one effect, or ``a+b`` (both at once)."""
    names = () if name == "none" else tuple(name.split("+"))
    unknown = [n for n in names if n not in REGISTRY]
    if unknown or (not names and name != "none"):
        raise InputError(f"unknown effect {name!r}; effects are {', '.join(REGISTRY)}")
    return combine([_single(n, params) for n in names])


def apply_effect(eff: Effect, x: npt.ArrayLike, params: RobotParams, tensions: FloatArray,
                 orientations: FloatArray, *, gravity: bool = True) -> ModelInputs:
    """The solver inputs of samples (rows) under effect ``eff`` with parameters ``x``.

    Parameters
    ----------
    eff : an :class:`Effect` (the nominal model ignores x).
    x : (k,) the effect's parameters (SI).
    tensions : (n, n_cables) [N] measured tensions; orientations : (n, 4) reported q_wb.

    Raises
    ------
    ParameterError
        x is outside the physical range (r >= R, holes that cross, ...).
    """
    p = eff.apply(x, params)
    T, g = batch_inputs(p, tensions, orientations, gravity=gravity)
    return ModelInputs(p, T, g, p.mu)


def predict(eff: Effect, x: npt.ArrayLike, params: RobotParams, tensions: FloatArray, orientations: FloatArray, *,
            theta0: FloatArray | None = None, options: SolverOptions = DEFAULT_OPTIONS, gravity: bool = True,
            stamps: FloatArray | None = None) -> tuple[BatchSolveResult, FloatArray]:
    """Equilibria and tip positions (n, 3) [m] of samples under an effect, the tips in the frame they are
    measured in (the robot's ``frame_rotation``/``frame_translation``; base_link unless calibrated). With
    joint friction the samples are one history in the order given (each reached from the one before; samples
    of the ``stamps`` [s] of the one before are the same instant, :func:`~snake_statics_core.solvers.solve_sequence`)."""
    inputs = apply_effect(eff, x, params, tensions, orientations, gravity=gravity)
    repeats = None if stamps is None else np.concatenate([[False], np.diff(np.asarray(stamps, dtype=float)) == 0.0])
    res, _ = solve_sequence(inputs.params, inputs.tensions, inputs.gravity, options, theta0=theta0, repeats=repeats)
    tips = tips_as_measured(inputs.params, chain_frames(inputs.params, res.theta).tip)   # as the tracker sees them
    return res, tips

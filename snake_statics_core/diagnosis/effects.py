"""Model extensions a diagnosis can name (docs/CONVENTIONS.md, "Effects a diagnosis can name").

Notation:

=====================  ==============================================  ===========
name                   what is different in reality                    parameters
=====================  ==============================================  ===========
``none``               nothing beyond measurement noise                -
``link_mass``          each link's mass differs from the nominal one   m [kg]
``tip_payload``        an unmodelled point mass at the tip             m_tip [kg]
``base_tilt``          R_true = R(q_wb) Rot(v)                         v [rad] (3)
``tension_bias``       true tension = measured + b_j                   b [N] (n_cables)
``cable_friction``     at joint k a cable carries                      mu [1/rad]
                       T_j exp(-mu sum_{m<k} abs(theta_m))
``tension_gain``       true tension = g_j x measured                   g [-] (n_cables)
``orientation_angle``  the angle between the bending planes            alpha [rad]
``contact_radius``     the rolling surfaces' radius                    R [m]
``cable_radius``       the cables' distance from the centre line       r [m]
``link_length``        the links' centre-to-centre distance            L [m]
``base_offset``        base frame to the base link's bottom face       [m]
``tip_offset``         the tip point beyond the distal link            [m]
=====================  ==============================================  ===========

The last six are the ``geometry`` family (``--effects geometry``). Every
effect is a change of :class:`~snake_statics_core.model.params.RobotParams`
fields, named by their YAML keys: the diagnosis' forward model is the one
every command and the node run with a calibrated parameter file
(``diagnose --write-config``), so the loop closes by construction. A value
the parameters refuse (r >= R, holes that cross) is outside the physical
range: the fit treats it as a misfit and never reports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..model.params import RobotParams
from ..solvers import BatchSolveResult, solve_batch
from ..model.loads import batch_inputs

__all__ = ["EFFECTS", "REGISTRY", "GEOMETRY", "register", "EffectModel", "Effect", "effect", "causes_of",
           "report_parameters", "expand_effects", "ModelInputs", "apply_effect", "predict"]

FloatArray = npt.NDArray[np.float64]

@dataclass(frozen=True)
class Effect:
    """An effect's parameter vector for one robot: names, units, bounds and scale.

    Attributes
    ----------
    name : str
    labels : tuple of str, one per element of x (``base_tilt_x``, ``tension_bias_2``, ...)
    key : the parameter name in reports (docs/CONVENTIONS.md)
    unit : SI unit of every element
    lower, upper : (k,) bounds of a fit
    scale : (k,) typical size of a deviation, for finite differences, the optimiser and identifiability
    nominal : (k,) the nominal model's value of x (where a fit starts)
    model : the :class:`EffectModel` that defines it
    """

    name: str
    labels: tuple[str, ...]
    key: str
    unit: str
    lower: FloatArray
    upper: FloatArray
    scale: FloatArray
    nominal: FloatArray
    model: "EffectModel"

    @property
    def size(self) -> int:
        return len(self.labels)

    def bound_kind(self, i: int, upper: bool) -> str:
        """'physical' or 'searched': what bound ``upper`` of parameter i is."""
        if isinstance(self.model, _Combined):
            m, j = self.model.locate(i)
            return "physical" if m.physical[int(upper)] else "searched"
        return "physical" if self.model.physical[int(upper)] else "searched"

    def report(self, x: FloatArray) -> float | list[float]:
        """x as docs/CONVENTIONS.md writes the parameter: a number or a list."""
        return float(x[0]) if self.model.scalar else [float(v) for v in x]

    def describe(self, x: FloatArray, std: FloatArray) -> str:
        """The fitted parameter with its uncertainty, for people (g, deg, N as fits the effect)."""
        return self.model.describe(x, std)

    def apply(self, x: npt.ArrayLike, params: RobotParams) -> RobotParams:
        """The robot parameters with x applied (ParameterError where x is physically invalid)."""
        return params.replace(**self.model.changes(np.asarray(x, dtype=float), params))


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
    name, key, unit = "link_mass", "link_mass", "kg"
    physical = (True, False)

    def parameters(self, params):
        top = max(0.05, 10.0 * params.link_mass)
        return ("link_mass",), np.array([0.0]), np.array([top]), np.array([max(params.link_mass, 1e-3)])

    def describe(self, x, std):
        return _grams(self.key, x, std)


@register
class TipPayload(EffectModel):
    name, key, unit = "tip_payload", "tip_mass", "kg"
    physical = (True, False)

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
    """The paper's default cable layout (no ``cable_angles`` in the file) turns with alpha; an explicit
    layout stays."""

    name = key = "orientation_angle"
    unit = "rad"
    physical = (True, True)

    def limits(self, v, params):
        return -math.pi / 2, math.pi / 2, math.radians(2.0)

    def describe(self, x, std):
        return f"orientation_angle = {math.degrees(x[0]):.2f} deg +- {math.degrees(std[0]):.2f} deg"


@register
class ContactRadius(_Geometry):
    name = key = "contact_radius"
    physical = (True, False)

    def limits(self, v, params):                  # r < R: the holes lie on the contact surfaces
        return params.cable_radius * (1.0 + 1e-6), 3.0 * v, 0.03 * v


@register
class CableRadius(_Geometry):
    name = key = "cable_radius"
    physical = (False, True)

    def limits(self, v, params):
        return 1e-3 * v, params.contact_radius * (1.0 - 1e-6), 0.03 * v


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


class _Combined(EffectModel):
    """Several effects at once (a name ``a+b``): their parameters side by side, applied together."""

    scalar = False

    def __init__(self, models: list[EffectModel], params: RobotParams) -> None:
        self.models = models
        self.name = "+".join(m.name for m in models)
        self.key = "+".join(m.key for m in models)
        self.sizes = [len(m.parameters(params)[0]) for m in models]

    def locate(self, i: int) -> tuple[EffectModel, int]:
        """The effect that parameter i belongs to, and its index there."""
        for m, n in zip(self.models, self.sizes):
            if i < n:
                return m, i
            i -= n
        raise IndexError(i)

    def _split(self, x: FloatArray) -> list[FloatArray]:
        return np.split(np.asarray(x, dtype=float), np.cumsum(self.sizes)[:-1])

    def parameters(self, params):
        parts = [m.parameters(params) for m in self.models]
        return (tuple(label for p in parts for label in p[0]), *(np.concatenate([p[i] for p in parts])
                                                               for i in (1, 2, 3)))

    def start(self, params, size):
        return np.concatenate([m.start(params, n) for m, n in zip(self.models, self.sizes)])

    def changes(self, x, params):
        out: dict[str, object] = {}
        for m, part in zip(self.models, self._split(x)):
            out.update(m.changes(part, params))
        return out

    def describe(self, x, std):
        return "; ".join(m.describe(a, b) for m, a, b in zip(self.models, self._split(x), self._split(std)))

    def report_each(self, x: FloatArray) -> dict[str, float | list[float]]:
        """Each effect's parameter under its own key."""
        return {m.key: (float(a[0]) if m.scalar else [float(v) for v in a]) for m, a in zip(self.models,
                                                                                           self._split(x))}


def causes_of(name: str) -> tuple[str, ...]:
    """The effects of a name: ``()`` for 'none', one, or several joined by '+'."""
    return () if name == "none" else tuple(name.split("+"))


def effect(name: str, params: RobotParams) -> Effect:
    """The :class:`Effect` called ``name`` for a robot; ``a+b`` is both effects at once."""
    names = causes_of(name)
    unknown = [n for n in names if n not in REGISTRY]
    if not names or unknown:
        raise InputError(f"unknown effect {name!r}; effects are {', '.join(REGISTRY)}")
    model = REGISTRY[names[0]] if len(names) == 1 else _Combined([REGISTRY[n] for n in names], params)
    labels, lower, upper, scale = model.parameters(params)
    nominal = model.start(params, len(labels))
    return Effect(name, labels, model.key, model.unit, lower, upper, scale, nominal, model)


def report_parameters(name: str, x: FloatArray, params: RobotParams) -> dict[str, float | list[float]]:
    """The fitted parameters of an effect (or several) by their report keys (docs/CONVENTIONS.md)."""
    if name == "none":
        return {}
    eff = effect(name, params)
    return eff.model.report_each(x) if isinstance(eff.model, _Combined) else {eff.key: eff.report(x)}


def apply_effect(name: str, x: npt.ArrayLike, params: RobotParams, tensions: FloatArray,
                 orientations: FloatArray, *, gravity: bool = True) -> ModelInputs:
    """The solver inputs of samples (rows) under effect ``name`` with parameters ``x``.

    Parameters
    ----------
    name : one of EFFECTS ('none' ignores x), or several joined by '+'.
    x : (k,) the effect's parameters (SI, see :func:`effect`).
    tensions : (n, n_cables) [N] measured tensions; orientations : (n, 4) reported q_wb.

    Raises
    ------
    ParameterError
        x is outside the physical range (r >= R, holes that cross, ...).
    """
    p = params if name == "none" else effect(name, params).apply(x, params)
    T, g = batch_inputs(p, tensions, orientations, gravity=gravity)
    return ModelInputs(p, T, g, p.mu)


def predict(name: str, x: npt.ArrayLike, params: RobotParams, tensions: FloatArray, orientations: FloatArray, *,
            theta0: FloatArray | None = None, solver: str = "newton", gravity: bool = True
            ) -> tuple[BatchSolveResult, FloatArray]:
    """Equilibria and tip positions (n, 3) [m] of samples under an effect."""
    from ..model.kinematics import chain_frames
    inputs = apply_effect(name, x, params, tensions, orientations, gravity=gravity)
    res = solve_batch(inputs.params, inputs.tensions, inputs.gravity, solver=solver, theta0=theta0,
                      friction=inputs.friction)
    tips = chain_frames(inputs.params, res.theta).tip
    return res, tips

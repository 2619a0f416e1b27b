"""Model extensions a diagnosis can name (docs/CONVENTIONS.md, "Effects a diagnosis can name").

Notation:

================  ==============================================  ===========
name              what is different in reality                    parameters
================  ==============================================  ===========
``none``          nothing beyond measurement noise                -
``link_mass``     each link's mass differs from the nominal one   m [kg]
``tip_payload``   an unmodelled point mass at the tip             m_tip [kg]
``base_tilt``     R_true = R(q_wb) Rot(v)                         v [rad] (3)
``tension_bias``  true tension = measured + b_j                   b [N] (n_cables)
``cable_friction``  at joint k a cable carries                    mu [1/rad]
                  T_j exp(-mu sum_{m<k} |theta_m|)
================  ==============================================  ===========

Each effect maps a parameter vector x to the inputs of the ordinary solvers
(robot parameters, tensions, gravity in base_link, friction), so both solvers
solve every extension; friction is solved as a force balance (it has no
potential).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from .errors import InputError
from .geometry import axis_rotation
from .params import RobotParams
from .solvers import BatchSolveResult, solve_batch
from .statics import gravity_in_base

__all__ = ["EFFECTS", "REGISTRY", "register", "EffectModel", "Effect", "effect", "causes_of", "report_parameters",
           "ModelInputs", "apply_effect", "predict"]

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
    scale : (k,) typical size, for finite differences and the optimiser
    model : the :class:`EffectModel` that defines it
    """

    name: str
    labels: tuple[str, ...]
    key: str
    unit: str
    lower: FloatArray
    upper: FloatArray
    scale: FloatArray
    model: "EffectModel"

    @property
    def size(self) -> int:
        return len(self.labels)

    def start(self, params: RobotParams) -> FloatArray:
        """The nominal model's value of x (where a fit starts)."""
        return self.model.start(params, self.size)

    def report(self, x: FloatArray) -> float | list[float]:
        """x as docs/CONVENTIONS.md writes the parameter: a number or a list."""
        return float(x[0]) if self.model.scalar else [float(v) for v in x]

    def describe(self, x: FloatArray, std: FloatArray) -> str:
        """The fitted parameter with its uncertainty, for people (g, deg, N as fits the effect)."""
        return self.model.describe(x, std)


@dataclass(frozen=True)
class ModelInputs:
    """What the solvers take for a batch under an effect."""

    params: RobotParams
    tensions: FloatArray
    gravity: FloatArray
    friction: float


class EffectModel:
    """One effect a diagnosis can name: its parameters and how it changes the model's inputs.

    Subclasses set ``name``, ``key`` and ``unit`` and implement
    :meth:`parameters` and :meth:`apply`; :func:`register` adds them to
    :data:`REGISTRY`. Nothing else in the project branches on an effect's name.
    """

    name = ""
    key = ""
    unit = ""
    scalar = True                         #: reported as a number (else a list)

    def parameters(self, params: RobotParams) -> tuple[tuple[str, ...], FloatArray, FloatArray, FloatArray]:
        """(labels, lower, upper, scale) of the parameter vector."""
        raise NotImplementedError

    def start(self, params: RobotParams, size: int) -> FloatArray:
        """The nominal model's value of x."""
        return np.zeros(size)

    def apply(self, x: FloatArray, inputs: ModelInputs) -> ModelInputs:
        """The solver inputs with the effect's parameters x applied."""
        raise NotImplementedError

    def describe(self, x: FloatArray, std: FloatArray) -> str:
        return f"{self.key} = {x[0]:.4g} +- {std[0]:.2g} {self.unit}"


REGISTRY: dict[str, EffectModel] = {}


def register(cls: type[EffectModel]) -> type[EffectModel]:
    """Class decorator: the effect is a candidate of every diagnosis from now on."""
    REGISTRY[cls.name] = cls()
    return cls


@register
class LinkMass(EffectModel):
    name, key, unit = "link_mass", "link_mass", "kg"

    def parameters(self, params):
        top = max(0.05, 10.0 * params.link_mass)
        return ("link_mass",), np.array([0.0]), np.array([top]), np.array([max(params.link_mass, 1e-3)])

    def start(self, params, size):
        return np.array([params.link_mass])

    def apply(self, x, inputs):
        return replace(inputs, params=inputs.params.replace(link_mass=float(max(x[0], 0.0))))

    def describe(self, x, std):
        return f"{self.key} = {1000 * x[0]:.2f} g +- {1000 * std[0]:.2f} g"


@register
class TipPayload(EffectModel):
    name, key, unit = "tip_payload", "tip_mass", "kg"

    def parameters(self, params):
        return ("tip_mass",), np.array([0.0]), np.array([0.5]), np.array([5e-3])

    def start(self, params, size):
        return np.array([params.tip_mass])

    def apply(self, x, inputs):
        return replace(inputs, params=inputs.params.replace(tip_mass=float(max(x[0], 0.0))))

    def describe(self, x, std):
        return f"{self.key} = {1000 * x[0]:.2f} g +- {1000 * std[0]:.2f} g"


@register
class BaseTilt(EffectModel):
    name, key, unit, scalar = "base_tilt", "base_tilt", "rad", False

    def parameters(self, params):
        return ("base_tilt_x", "base_tilt_y", "base_tilt_z"), np.full(3, -0.6), np.full(3, 0.6), np.full(3, 0.05)

    def apply(self, x, inputs):
        angle = float(np.linalg.norm(x))
        if angle == 0.0:
            return inputs
        rot = axis_rotation(np.asarray(x) / angle, angle)
        return replace(inputs, gravity=inputs.gravity @ rot)          # Rot(v)^T g for every row

    def describe(self, x, std):
        return (f"base_tilt = ({', '.join(f'{math.degrees(v):.2f}' for v in x)}) deg "
                f"+- ({', '.join(f'{math.degrees(v):.2f}' for v in std)}) deg (rotation vector)")


@register
class TensionBias(EffectModel):
    name, key, unit, scalar = "tension_bias", "tension_bias", "N", False

    def parameters(self, params):
        nc = params.n_cables
        return (tuple(f"tension_bias_{j + 1}" for j in range(nc)), np.full(nc, -3.0), np.full(nc, 3.0),
                np.full(nc, 0.1))

    def apply(self, x, inputs):
        return replace(inputs, tensions=np.maximum(inputs.tensions + np.asarray(x)[None, :], 0.0))   # cannot push

    def describe(self, x, std):
        return (f"tension_bias = ({', '.join(f'{v:+.3f}' for v in x)}) N "
                f"+- ({', '.join(f'{v:.3f}' for v in std)}) N")


@register
class CableFriction(EffectModel):
    name, key, unit = "cable_friction", "mu", "1/rad"

    def parameters(self, params):
        return ("mu",), np.array([0.0]), np.array([2.0]), np.array([0.05])

    def apply(self, x, inputs):
        return replace(inputs, friction=float(max(x[0], 0.0)))

    def describe(self, x, std):
        return f"mu = {x[0]:.4f} +- {std[0]:.4f} 1/rad"


@register
class TensionGain(EffectModel):
    """A load cell's scale is off: true tension = g_j x measured (g = 1 nominal); with tension_bias, the
    load cells' calibration."""

    name, key, unit, scalar = "tension_gain", "tension_gain", "-", False

    def parameters(self, params):
        nc = params.n_cables
        return (tuple(f"tension_gain_{j + 1}" for j in range(nc)), np.full(nc, 0.5), np.full(nc, 2.0),
                np.full(nc, 0.05))

    def start(self, params, size):
        return np.ones(size)

    def apply(self, x, inputs):
        return replace(inputs, tensions=inputs.tensions * np.asarray(x)[None, :])

    def describe(self, x, std):
        return (f"tension_gain = ({', '.join(f'{v:.3f}' for v in x)}) "
                f"+- ({', '.join(f'{v:.3f}' for v in std)})")


#: Every name a diagnosis can give: ``none`` and the registered effects, in registration order.
EFFECTS = ("none", *REGISTRY)


class _Combined(EffectModel):
    """Several effects at once (a name ``a+b``): their parameters side by side, applied in turn."""

    scalar = False

    def __init__(self, models: list[EffectModel], params: RobotParams) -> None:
        self.models = models
        self.name = "+".join(m.name for m in models)
        self.key = "+".join(m.key for m in models)
        self.sizes = [len(m.parameters(params)[0]) for m in models]

    def _split(self, x: FloatArray) -> list[FloatArray]:
        return np.split(np.asarray(x, dtype=float), np.cumsum(self.sizes)[:-1])

    def parameters(self, params):
        parts = [m.parameters(params) for m in self.models]
        return (tuple(label for p in parts for label in p[0]), *(np.concatenate([p[i] for p in parts])
                                                               for i in (1, 2, 3)))

    def start(self, params, size):
        return np.concatenate([m.start(params, n) for m, n in zip(self.models, self.sizes)])

    def apply(self, x, inputs):
        for m, part in zip(self.models, self._split(x)):
            inputs = m.apply(part, inputs)
        return inputs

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
    return Effect(name, labels, model.key, model.unit, lower, upper, scale, model)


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
    name : one of EFFECTS ('none' ignores x).
    x : (k,) the effect's parameters (SI, see :func:`effect`).
    tensions : (n, n_cables) [N] measured tensions; orientations : (n, 4) reported q_wb.
    """
    q = np.asarray(orientations, dtype=float)
    g = gravity_in_base(q, params.gravity) if gravity else np.zeros((len(q), 3))
    inputs = ModelInputs(params, np.asarray(tensions, dtype=float), g, 0.0)
    if name == "none":
        return inputs
    return effect(name, params).model.apply(np.asarray(x, dtype=float), inputs)


def predict(name: str, x: npt.ArrayLike, params: RobotParams, tensions: FloatArray, orientations: FloatArray, *,
            theta0: FloatArray | None = None, solver: str = "newton", gravity: bool = True
            ) -> tuple[BatchSolveResult, FloatArray]:
    """Equilibria and tip positions (n, 3) [m] of samples under an effect."""
    from .kinematics import chain_frames
    inputs = apply_effect(name, x, params, tensions, orientations, gravity=gravity)
    res = solve_batch(inputs.params, inputs.tensions, inputs.gravity, solver=solver, theta0=theta0,
                      friction=inputs.friction)
    tips = chain_frames(inputs.params, res.theta).tip
    return res, tips

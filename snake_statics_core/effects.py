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

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .errors import InputError
from .geometry import axis_rotation
from .params import RobotParams
from .solvers import BatchSolveResult, solve_batch
from .statics import gravity_in_base

__all__ = ["EFFECTS", "Effect", "effect", "ModelInputs", "apply_effect", "predict"]

FloatArray = npt.NDArray[np.float64]

EFFECTS = ("none", "link_mass", "tip_payload", "base_tilt", "tension_bias", "cable_friction")


@dataclass(frozen=True)
class Effect:
    """An effect's parameter vector: names, units, bounds and scale.

    Attributes
    ----------
    name : str
    labels : tuple of str, one per element of x (``base_tilt_x``, ``tension_bias_2``, ...)
    key : the parameter name in reports (docs/CONVENTIONS.md)
    unit : SI unit of every element
    lower, upper : (k,) bounds of a fit
    scale : (k,) typical size, for finite differences and the optimiser
    """

    name: str
    labels: tuple[str, ...]
    key: str
    unit: str
    lower: FloatArray
    upper: FloatArray
    scale: FloatArray

    @property
    def size(self) -> int:
        return len(self.labels)

    def start(self, params: RobotParams) -> FloatArray:
        """The nominal model's value of x (where a fit starts)."""
        if self.name == "link_mass":
            return np.array([params.link_mass])
        if self.name == "tip_payload":
            return np.array([params.tip_mass])
        return np.zeros(self.size)

    def report(self, x: FloatArray) -> float | list[float]:
        """x as docs/CONVENTIONS.md writes the parameter: a number or a list."""
        return float(x[0]) if self.size == 1 and self.name != "tension_bias" else [float(v) for v in x]


def effect(name: str, params: RobotParams) -> Effect:
    """The :class:`Effect` called ``name`` for a robot."""
    nc = params.n_cables
    if name == "link_mass":
        top = max(0.05, 10.0 * params.link_mass)
        return Effect(name, ("link_mass",), "link_mass", "kg", np.array([0.0]), np.array([top]),
                      np.array([max(params.link_mass, 1e-3)]))
    if name == "tip_payload":
        return Effect(name, ("tip_mass",), "tip_mass", "kg", np.array([0.0]), np.array([0.5]), np.array([5e-3]))
    if name == "base_tilt":
        return Effect(name, ("base_tilt_x", "base_tilt_y", "base_tilt_z"), "base_tilt", "rad",
                      np.full(3, -0.6), np.full(3, 0.6), np.full(3, 0.05))
    if name == "tension_bias":
        return Effect(name, tuple(f"tension_bias_{j + 1}" for j in range(nc)), "tension_bias", "N",
                      np.full(nc, -3.0), np.full(nc, 3.0), np.full(nc, 0.1))
    if name == "cable_friction":
        return Effect(name, ("mu",), "mu", "1/rad", np.array([0.0]), np.array([2.0]), np.array([0.05]))
    raise InputError(f"unknown effect {name!r}; effects are {', '.join(EFFECTS[1:])}")


@dataclass(frozen=True)
class ModelInputs:
    """What the solvers take for a batch under an effect."""

    params: RobotParams
    tensions: FloatArray
    gravity: FloatArray
    friction: float


def apply_effect(name: str, x: npt.ArrayLike, params: RobotParams, tensions: FloatArray,
                 orientations: FloatArray, *, gravity: bool = True) -> ModelInputs:
    """The solver inputs of samples (rows) under effect ``name`` with parameters ``x``.

    Parameters
    ----------
    name : one of EFFECTS ('none' ignores x).
    x : (k,) the effect's parameters (SI, see :func:`effect`).
    tensions : (n, n_cables) [N] measured tensions; orientations : (n, 4) reported q_wb.
    """
    x = np.asarray(x, dtype=float)
    T = np.asarray(tensions, dtype=float)
    q = np.asarray(orientations, dtype=float)
    g = gravity_in_base(q, params.gravity) if gravity else np.zeros((len(q), 3))
    mu = 0.0
    if name == "link_mass":
        params = params.replace(link_mass=float(max(x[0], 0.0)))
    elif name == "tip_payload":
        params = params.replace(tip_mass=float(max(x[0], 0.0)))
    elif name == "base_tilt":
        angle = float(np.linalg.norm(x))
        if angle > 0.0:
            rot = axis_rotation(x / angle, angle)
            g = g @ rot                                 # Rot(v)^T g for every row
    elif name == "tension_bias":
        T = np.maximum(T + x[None, :], 0.0)             # a cable cannot push
    elif name == "cable_friction":
        mu = float(max(x[0], 0.0))
    elif name != "none":
        raise InputError(f"unknown effect {name!r}; effects are {', '.join(EFFECTS)}")
    return ModelInputs(params, T, g, mu)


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

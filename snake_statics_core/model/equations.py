"""The joint equilibrium: residuals, their Jacobian, the tension and tip Jacobians, the shape without gravity.

Notation (as in :mod:`snake_statics_core.model.loads`; docs/CONVENTIONS.md frames):

===========  =====================================================  ======
symbol       name                                                   unit
===========  =====================================================  ======
s_k, c_k     sin(theta_k/2), cos(theta_k/2)                         -
R_k          orientation of link k (base_link)                      -
u_k          R_k^T (p_{k+1} - p_k), the step to the next link       m
v_k          R_k^T (c_k - p_k), the contact point from link k       m
e_k          R_k^T dc_k/dtheta_k                                    m/rad
w_k          rolling axis R_k a_k                                   -
Q_k          sum_{i>k} m_i (p_i - c_k), distal first moment         kg m
g            gravity in base_link                                   m/s^2
F, M         tip force and moment in base_link (the robot's         N, N m
             constant plus the sample's)
h_kj, d_kj   height and offset of cable j's hole at joint k          m
===========  =====================================================  ======

The joint equilibrium (Eq. (16) for every joint, the contact forces
eliminated link by link as in Eq. (17)): the residuals tau_k = dV/dtheta_k
and their analytic Jacobian. They are computed by the compiled engine
(``native/model.c``: ``residual_one``, ``jacobian_one``, with the chain of
:mod:`.kinematics`), their one implementation, which Newton's method runs too;
this module is its typed wrapper. Every solver, the uncertainty, the
compliance, the force estimate and the diagnosis call it; the paper's
per-link wrench balance (Eqs. (13)-(14)) is kept apart, in the tests, as an
independent check. The cable term is s (h T) - c (d T) with the sums h T,
d T fixed for the sample (Eqs. (1)-(4)), summed in cable order. Leading
dimensions of the angles are samples (rows).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import numpy.typing as npt

from .. import native
from .kinematics import ChainFrames, chain_blocks, frames_of
from .loads import Load, total_tip_load
from .params import RobotParams

__all__ = ["JointEquations", "JointTerms", "joint_torques", "joint_torque_jacobian", "tip_jacobian",
           "no_gravity_angles", "field_view", "backbone_of", "block_spans", "rows_of"]

FloatArray = npt.NDArray[np.float64]


class _Spans(dict):
    """Each field of a block, by the robot's n_joints: {name: (first double, end, shape)} (``native/engine.h``),
    made once for each n_joints."""

    def __missing__(self, n_joints: int) -> dict[str, tuple[int, int, tuple[int, ...]]]:
        dtype = native.block_dtype(n_joints)
        out = {}
        for name, (sub, offset) in dtype.fields.items():     # type: ignore[union-attr]
            size = int(np.prod(sub.shape, dtype=np.int64)) if sub.shape else 1
            out[name] = (offset // 8, offset // 8 + size, sub.shape)
        self[n_joints] = out
        return out


_SPANS = _Spans()


class _BackboneSpans(dict):
    """The spans of the backbone and its orientations in a block, by the robot's n_joints."""

    def __missing__(self, n_joints: int) -> tuple[tuple[int, int, tuple[int, ...]], ...]:
        self[n_joints] = (_SPANS[n_joints]["backbone"], _SPANS[n_joints]["path"])
        return self[n_joints]


_BACKBONE_SPANS = _BackboneSpans()


def block_spans(n_joints: int) -> dict[str, tuple[int, int, tuple[int, ...]]]:
    """Each field of a block of a robot of ``n_joints``: {name: (first double, end, shape)} (``native/engine.h``)."""
    return _SPANS[n_joints]


def field_view(blocks: FloatArray, n_joints: int, lead: tuple[int, ...], name: str) -> FloatArray:
    """The view of one field of the engine's blocks (rows = prod(lead), block size), of shape ``lead`` + the
    field's shape (``native/engine.h``)."""
    start, stop, shape = _SPANS[n_joints][name]
    return blocks[:, start:stop].reshape(lead + shape)


def backbone_of(blocks: FloatArray, n_joints: int, lead: tuple[int, ...] | None = None
                ) -> tuple[FloatArray, FloatArray]:
    """(backbone (*lead, n_links + 2, 3) [m], its orientations (*lead, n_links + 2, 4)): views of the blocks
    (rows = prod(lead), block size; ``lead`` None: (rows,)) where they hold them (a converged solve's, or the
    chain's)."""
    (b0, b1, b_shape), (p0, p1, p_shape) = _BACKBONE_SPANS[n_joints]
    lead = blocks.shape[:1] if lead is None else lead
    return blocks[:, b0:b1].reshape(lead + b_shape), blocks[:, p0:p1].reshape(lead + p_shape)


def rows_of(value: npt.ArrayLike | None, lead: tuple[int, ...], rows: int, tail: tuple[int, ...]
            ) -> FloatArray | None:
    """A per-sample input (..., *tail) broadcast to the samples of leading shape ``lead``, as the engine takes it:
    C-contiguous float64 (rows, *tail); None stays None."""
    if value is None:
        return None
    v = np.asarray(value, dtype=float)
    if v.shape == (rows,) + tail and v.flags.c_contiguous:
        return v
    return np.ascontiguousarray(np.broadcast_to(v, lead + tail).reshape((rows,) + tail))


class _Field:
    """A field of :class:`JointTerms`: the view of the blocks, made when first read."""

    def __init__(self, name: str, needs: str | None = None) -> None:
        self.name, self.needs = name, needs

    def __set_name__(self, owner: type, attribute: str) -> None:
        self.attribute = attribute

    def __get__(self, obj: "JointTerms | None", owner: type) -> object:
        if obj is None:
            return self
        if self.needs is not None and not getattr(obj, self.needs):
            return None
        value = field_view(obj.blocks, obj.n_joints, obj.lead, self.name)
        obj.__dict__[self.attribute] = value               # (read once: the instance's dict from now on)
        return value


class JointTerms:
    """The joint equations' terms at some angles (leading dims: samples): views of the engine's blocks.

    tau (..., nj) [N m]; s, c (..., nj) half-angle sine and cosine; w (..., nj, 3) rolling axes;
    Q (..., nj, 3) [kg m]; gw (..., nj, 3) [m/s^2] g x w_k; e (..., nj, 3) [m/rad] dc_k/dtheta_k;
    slope (..., nj) [N m] cable term of tau before friction; factors (..., nj) friction factors a_k
    (None without friction); with a tip force: tip_arm (..., nj, 3) [m] p_tip - c_k and fw (..., nj, 3) [N]
    F x w_k (else None); rotations (..., n_links, 3, 3), positions (..., n_links, 3), contacts (..., nj, 3)
    and tip (..., 3) of the chain. ``blocks`` (rows, block size) is what the compiled calls read (H among it,
    once :meth:`JointEquations.jacobian` or a solve wrote it).
    """

    tau = _Field("tau")
    s = _Field("s")
    c = _Field("c")
    w = _Field("w")
    Q = _Field("Q")
    gw = _Field("gw")
    e = _Field("e")
    slope = _Field("slope")
    factors = _Field("factors", "friction")
    tip_arm = _Field("tip_arm", "force")
    fw = _Field("fw", "force")
    rotations = _Field("rotations")
    positions = _Field("positions")
    contacts = _Field("contacts")
    tip = _Field("tip")

    def __init__(self, blocks: FloatArray, n_joints: int, lead: tuple[int, ...], friction: bool, force: bool) -> None:
        self.blocks, self.n_joints, self.lead, self.friction, self.force = blocks, n_joints, lead, friction, force

    def jacobian(self) -> FloatArray:
        """d tau/d theta (..., nj, nj) [N m/rad] as the blocks hold it (where a solve or
        :meth:`JointEquations.jacobian` wrote it)."""
        return field_view(self.blocks, self.n_joints, self.lead, "H")

    def frames(self) -> ChainFrames:
        """The chain of these terms."""
        return frames_of({"positions": self.positions, "rotations": self.rotations, "contacts": self.contacts,
                          "w": self.w, "tip": self.tip}, self.blocks)

    def shape(self) -> tuple[FloatArray, FloatArray]:
        """(backbone (..., n_links + 2, 3) [m], its orientations (..., n_links + 2, 4)), where the blocks hold
        them (a converged solve's, or the chain's)."""
        return backbone_of(self.blocks, self.n_joints, self.lead)


def _tip_total(constant: tuple[float, ...], extra: npt.ArrayLike | None) -> FloatArray | None:
    """The whole tip force (or moment): the robot's plus the samples' own; None where it is zero."""
    if extra is None and not any(constant):                  # the usual case, without numpy
        return None
    total = total_tip_load(constant, extra)
    return total if np.any(total) else None


class JointEquations:
    """The equilibrium equations of one robot under one load or a batch of loads (rows).

    :meth:`residual` returns the residuals with the intermediate terms, and :meth:`jacobian` forms
    d tau/d theta from them (the compiled engine, ``native/model.c``).

    Parameters
    ----------
    params : RobotParams
    tensions : (..., n_cables) [N]
    gravity : (..., 3) [m/s^2] in base_link
    friction : float [1/rad], mu of the cable-friction extension (0 = none)
    tip_force, tip_moment : (..., 3) [N], [N m] in base_link, on top of the
        robot's constant ``tip_force``/``tip_moment`` (None = nothing more)

    Examples
    --------
    >>> from snake_statics_core.model.loads import make_load
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
    ...                 orientation_angle=0.0)
    >>> load = make_load(p, [0.0, 2.4, 0.0, 5.1], gravity=False)
    >>> t = 2 * np.arctan(0.0035 * (5.1 - 2.4) / (np.sqrt(0.006**2 - 0.0035**2) * 7.5))   # Eqs. (1)-(4)
    >>> bool(np.allclose(JointEquations.from_load(p, load).residual(np.full(5, t)).tau, 0.0, atol=1e-15))
    True
    """

    __slots__ = ("params", "_T", "_g", "_mu", "_F", "_M")

    def __init__(self, params: RobotParams, tensions: npt.ArrayLike, gravity: npt.ArrayLike,
                 friction: float = 0.0, tip_force: npt.ArrayLike | None = None,
                 tip_moment: npt.ArrayLike | None = None) -> None:
        self.params = params
        self._T, self._g = tensions, gravity
        self._mu = float(friction)
        self._F = _tip_total(params.tip_force, tip_force)
        self._M = _tip_total(params.tip_moment, tip_moment)

    @classmethod
    def from_load(cls, params: RobotParams, load: Load) -> "JointEquations":
        """The equations of ``params`` under ``load`` (one sample or a batch)."""
        return cls(params, load.tensions, load.gravity, load.friction, load.tip_force, load.tip_moment)

    @property
    def conservative(self) -> bool:
        """No friction and no tip moment: the Jacobian is symmetric (the Hessian of V)."""
        return not self._mu and self._M is None

    def _inputs(self, theta: npt.ArrayLike) -> tuple[FloatArray, tuple[int, ...], tuple[FloatArray | None, ...]]:
        nj, nc = self.params.n_joints, self.params.n_cables
        theta = np.ascontiguousarray(theta, dtype=float)
        lead = theta.shape[:-1]
        rows = math.prod(lead)
        return (theta.reshape(rows, nj), lead, (rows_of(self._T, lead, rows, (nc,)), rows_of(self._g, lead, rows, (3,)),
                                                rows_of(self._F, lead, rows, (3,)), rows_of(self._M, lead, rows, (3,))))

    def residual(self, theta: npt.ArrayLike) -> JointTerms:
        """tau(theta) [N m] and the terms at ``theta`` (..., n_joints) [rad].

        tau_k = sum_j T_j dl_jk/dtheta_k a_k - w_k . (Q_k x g) - w_k . ((p_tip - c_k) x F) - w_k . M
        (Eq. (16); a_k the friction factors), with Q_k = sum_{i>k} m_i (p_i - c_k).
        """
        th, lead, (T, g, F, M) = self._inputs(theta)
        nj = self.params.n_joints
        blocks = native.new_blocks(th.shape[0], nj)
        native.evaluate(self.params.engine, native.LEVEL_RESIDUAL, th, T, g, F, M, self._mu, blocks)
        return JointTerms(blocks, nj, lead, bool(self._mu), F is not None)

    def jacobian(self, terms: JointTerms, theta: npt.ArrayLike) -> FloatArray:
        """d tau/d theta (..., n_joints, n_joints) [N m/rad] at ``theta``, whose ``terms`` these are (written
        into their blocks).

        For l >= k, H_kl = -(w_k . Q_l)(w_l . g) + (w_k . w_l)(Q_l . g) (and the same for the tip force,
        a unit mass at the tip in the field F); the matrix is symmetric without friction and tip moment;
        the diagonal adds the contact point's own motion and the cable curvature; a tip moment adds
        -w_k . (M x w_l) and friction sum_j T_j dl_jk/dtheta_k a_k (-mu sign(theta_l)) below the diagonal.
        """
        th, _, (T, g, F, M) = self._inputs(theta)
        native.evaluate(self.params.engine, native.LEVEL_JACOBIAN, th, T, g, F, M, self._mu, terms.blocks)
        return terms.jacobian()

    def tension_jacobian(self, terms: JointTerms) -> FloatArray:
        """d tau / d T (..., n_joints, n_cables) [m]: dl_jk/dtheta_k per cable, friction factors applied."""
        nj, nc = self.params.n_joints, self.params.n_cables
        D = np.empty((terms.blocks.shape[0], nj, nc))
        native.tension_jacobian(self.params.engine, terms.blocks, self._mu, D)
        return D.reshape(terms.lead + (nj, nc))


def joint_torques(params: RobotParams, load: Load, theta: FloatArray) -> FloatArray:
    """Joint residuals tau_k = dV/dtheta_k [N m], (..., n_joints); zero at equilibrium (Eq. (16)).

    tau_k = sum_j T_j dl_jk/dtheta_k - w_k . sum_{i>k} (p_i - c_k) x m_i g, less the tip load's moment.

    Examples
    --------
    >>> from snake_statics_core.model.loads import make_load
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006,
    ...                 cable_radius=0.0035, orientation_angle=0.0)
    >>> load = make_load(p, [0.0, 2.4, 0.0, 5.1], gravity=False)
    >>> t = 2 * np.arctan(0.0035 * (5.1 - 2.4) / (np.sqrt(0.006**2 - 0.0035**2) * 7.5))
    >>> bool(np.allclose(joint_torques(p, load, np.full(5, t)), 0.0, atol=1e-15))
    True
    """
    return JointEquations.from_load(params, load).residual(theta).tau


def joint_torque_jacobian(params: RobotParams, load: Load, theta: FloatArray) -> FloatArray:
    """Analytic d tau_k / d theta_l [N m/rad], (..., n_joints, n_joints) (the Hessian of V without friction)."""
    eq = JointEquations.from_load(params, load)
    return eq.jacobian(eq.residual(theta), theta)


def tip_jacobian(params: RobotParams, theta: FloatArray, frames: ChainFrames | None = None) -> FloatArray:
    """d(tip position, tip rotation)/d theta [m/rad, -], (..., 6, n_joints), in base_link.

    Joint k turns everything distal about w_k through c_k: the tip moves by w_k x (tip - c_k) and rotates
    by w_k (``native/model.c``, ``tip_jacobian_one``). ``frames``: the chain at ``theta``, if known (made by
    the engine: it reads their blocks).
    """
    nj = params.n_joints
    if frames is not None and frames.blocks is not None:
        blocks, lead = frames.blocks, frames.tip.shape[:-1]
    else:
        blocks, lead = chain_blocks(params, theta)
    J = np.empty((blocks.shape[0], 6, nj))
    native.tip_jacobian(params.engine, blocks, J)
    return J.reshape(lead + (6, nj))


def no_gravity_angles(params: RobotParams, tensions: npt.ArrayLike) -> FloatArray:
    """Shape without gravity, per joint in closed form: tan(theta_k/2) = sum T d / sum T h (Eqs. (1)-(4)).

    ``tensions`` (..., n_cables) [N] -> (..., n_joints) [rad]. The paper's Est.*; the cold start of Newton's
    method (clipped there).
    """
    T = np.asarray(tensions, dtype=float)
    lead = T.shape[:-1]
    rows = math.prod(lead)
    out = np.empty((rows, params.n_joints))
    native.no_gravity_angles(params.engine, rows_of(T, lead, rows, (params.n_cables,)), out)
    return out.reshape(lead + (params.n_joints,))

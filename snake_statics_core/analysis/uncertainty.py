"""Input noise propagated through the equilibrium (implicit-function theorem).

Notation:

==============  ===============================================  ===========
symbol          name                                             unit
==============  ===============================================  ===========
u               inputs: tensions T (n_cables), base tilt delta    N, rad
                (world-frame small rotation of q_wb, 3)
tau(theta, u)   joint residuals, zero at equilibrium             N m
H               d tau / d theta                                   N m/rad
D               d theta / d u = -H^-1 d tau / d u                 rad/N, -
J               d(tip position, tip rotation) / d theta           m/rad, -
Sigma           covariances                                      SI squared
==============  ===============================================  ===========

The tip covariance is J D Sigma_u D^T J^T, 6 x 6 in the order of
geometry_msgs/PoseWithCovariance: (x, y, z, rotation about base_link's x, y,
z). A base-orientation error is a small world-frame rotation delta of the
measured q_wb: R_true = Exp(delta) R(q_wb), so gravity in base_link moves by
R^T (g_w x delta).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .. import native
from ..model.equations import JointEquations, JointTerms, rows_of
from ..model.geometry import quaternion_to_matrix, skew
from ..model.loads import Load
from ..model.params import RobotParams

__all__ = ["input_sensitivity", "tip_covariance"]

FloatArray = npt.NDArray[np.float64]


def _inputs(params: RobotParams, load: Load, theta: FloatArray, orientation: npt.ArrayLike,
            terms: JointTerms | None, rotation: FloatArray | None
            ) -> tuple[tuple[int, ...], JointTerms, FloatArray, FloatArray]:
    """(leading dims, terms with H in their blocks, active tension gains (rows, n_cables), d g_base / d delta
    (rows, 3, 3)) of samples."""
    lead = theta.shape[:-1]
    rows = math.prod(lead)
    if terms is None:
        eq = JointEquations.from_load(params, load)
        terms = eq.residual(theta)
        eq.jacobian(terms, theta)
    nc = params.n_cables
    if params.calibrated_tensions:                  # a cable floored at 0 N does not feel its load cell
        active = np.where(np.asarray(load.tensions) > 0.0, np.asarray(params.tension_gain), 0.0)
    else:
        active = np.ones(nc)
    # a world-frame tilt delta moves gravity in base_link by R^T (g_w x delta), g_w = (0, 0, -|g|)
    R = quaternion_to_matrix(np.asarray(orientation, dtype=float)) if rotation is None else np.asarray(rotation)
    if params.tilt_matrix is not None:
        R = R @ params.tilt_matrix                                                   # R_true = R(q_wb) Rot(v)
    g = np.asarray(load.gravity, dtype=float)
    if g.shape == (3,):                                 # one sample: on floats
        A = R.T @ _DOWN_SKEW * math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
    else:
        A = np.swapaxes(R, -1, -2) @ _DOWN_SKEW * np.linalg.norm(g, axis=-1)[..., None, None]
    return lead, terms, rows_of(active, lead, rows, (nc,)), rows_of(A, lead, rows, (3, 3))


def _compiled(params: RobotParams, lead: tuple[int, ...], terms: JointTerms, active: FloatArray, A: FloatArray,
              mu: float, sigma: FloatArray | None = None) -> tuple[FloatArray, FloatArray | None]:
    """D (..., n_joints, n_cables + 3) and, with sigma, the tip covariance (..., 6, 6): the compiled loop over
    the samples (``native/sensitivity.c``) on the terms' blocks (which hold H)."""
    nj, nc = params.n_joints, params.n_cables
    rows = terms.blocks.shape[0]
    D = np.empty((rows, nj, nc + 3))
    cov = None if sigma is None else np.empty((rows, 6, 6))
    S = None if sigma is None else rows_of(sigma, lead, rows, (nc + 3, nc + 3))
    if not native.sensitivity(params.engine, terms.blocks, mu, active, A, S, D, cov):
        raise np.linalg.LinAlgError("Singular matrix: d tau/d theta at the equilibrium")
    return D.reshape(lead + (nj, nc + 3)), None if cov is None else cov.reshape(lead + (6, 6))


#: [(0, 0, -1)]_x: with R^T and |g|, d g_base / d delta
_DOWN_SKEW = skew(np.array([0.0, 0.0, -1.0]))


def input_sensitivity(params: RobotParams, load: Load, theta: FloatArray,
                      orientation: npt.ArrayLike, terms: JointTerms | None = None,
                      rotation: FloatArray | None = None) -> FloatArray:
    """D = d theta / d u at an equilibrium, (..., n_joints, n_cables + 3); leading dims of ``theta`` (..., n_joints),
    of the load and of ``orientation`` (..., 4) are samples.

    Columns: one per cable tension as measured [rad/N] (times the load
    cell's ``tension_gain``; zero for a cable whose calibrated tension is
    floored at 0), then the world-frame tilt of the base about x, y, z
    [rad/rad] (the IMU's error, before the robot's ``base_tilt``).
    ``terms``: the joint equations' terms at ``theta`` with d tau/d theta in their blocks, if already computed
    (a solve's: ``SolveResult.terms``, ``BatchSolveResult.terms()``); ``rotation``: R(q_wb) of ``orientation``,
    if already computed. d tau/d u is [d tau/d T (the equations' tension Jacobian), d tau/d g d g/d delta] and D
    is -H^-1 d tau/d u, per sample in a compiled loop (``native/sensitivity.c``; tests/test_uncertainty.py holds
    it to finite differences).

    Raises
    ------
    numpy.linalg.LinAlgError
        d tau/d theta is singular.
    """
    theta = np.asarray(theta, dtype=float)
    lead, terms, active, A = _inputs(params, load, theta, orientation, terms, rotation)
    return _compiled(params, lead, terms, active, A, load.friction)[0]


def tip_covariance(params: RobotParams, load: Load, theta: FloatArray, orientation: npt.ArrayLike, *,
                   tension_stddev: float | FloatArray = 0.0,
                   orientation_covariance: FloatArray | None = None,
                   terms: JointTerms | None = None) -> FloatArray:
    """6 x 6 tip-pose covariance [m^2, m rad, rad^2] from the input noise: (..., 6, 6) for samples (..., n_joints).

    J D Sigma_u D^T J^T made symmetric, with J the tip Jacobian
    (:func:`~snake_statics_core.model.equations.tip_jacobian`) and D the input
    sensitivity (:func:`input_sensitivity`), per sample in one compiled loop.

    Parameters
    ----------
    tension_stddev : float or (n_cables,) [N], independent per cable.
    orientation_covariance : (..., 3, 3) [rad^2] of the base orientation (world-frame
        rotation about x, y, z, as sensor_msgs/Imu), or None for none.
    terms : the joint equations' terms at ``theta`` with d tau/d theta in their blocks, if already computed.
    """
    nc = params.n_cables
    theta = np.asarray(theta, dtype=float)
    sigma_u = np.zeros(theta.shape[:-1] + (nc + 3, nc + 3))
    if isinstance(tension_stddev, (int, float)):          # the same for every cable (the node's setting)
        variance = float(tension_stddev) ** 2
        for j in range(nc):
            sigma_u[..., j, j] = variance
    else:
        sd = np.broadcast_to(np.asarray(tension_stddev, dtype=float), (nc,))
        sigma_u[..., :nc, :nc] = np.diag(sd * sd)
    if orientation_covariance is not None:
        sigma_u[..., nc:, nc:] = np.asarray(orientation_covariance, dtype=float)
    lead, terms, active, A = _inputs(params, load, theta, orientation, terms, None)
    _, cov = _compiled(params, lead, terms, active, A, load.friction, sigma_u)
    assert cov is not None
    return cov

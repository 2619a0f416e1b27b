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
from ..model.loads import Load
from ..model.params import RobotParams

__all__ = ["input_sensitivity", "tip_covariance"]

FloatArray = npt.NDArray[np.float64]


def _noise(params: RobotParams, load: Load, theta: FloatArray, orientation: npt.ArrayLike,
           terms: JointTerms | None) -> tuple[tuple[int, ...], JointTerms, FloatArray, FloatArray, FloatArray | None]:
    """(leading dims, terms with H in their blocks, q_wb (rows, 4), gravity (rows, 3), active tension gains
    (rows, n_cables) or None: every gain 1) of samples."""
    lead = theta.shape[:-1]
    rows = math.prod(lead)
    if terms is None:
        eq = JointEquations.from_load(params, load)
        terms = eq.residual(theta)
        eq.jacobian(terms, theta)
    active = None
    if params.calibrated_tensions:                  # a cable floored at 0 N does not feel its load cell
        active = rows_of(np.where(np.asarray(load.tensions) > 0.0, np.asarray(params.tension_gain), 0.0), lead, rows,
                         (params.n_cables,))
    q = rows_of(orientation, lead, rows, (4,))
    g = rows_of(load.gravity, lead, rows, (3,))
    assert q is not None and g is not None
    return lead, terms, q, g, active


def _compiled(params: RobotParams, lead: tuple[int, ...], terms: JointTerms, q: FloatArray, g: FloatArray,
              active: FloatArray | None, mu: float, tension_variance: FloatArray | None = None,
              orientation_covariance: FloatArray | None = None) -> tuple[FloatArray, FloatArray | None]:
    """D (..., n_joints, n_cables + 3) and, with the tensions' variances, the tip covariance (..., 6, 6): the
    compiled loop over the samples (``native/sensitivity.c``) on the terms' blocks (which hold H)."""
    nj, nc = params.n_joints, params.n_cables
    rows = terms.blocks.shape[0]
    D = np.empty((rows, nj, nc + 3))
    cov = None if tension_variance is None else np.empty((rows, 6, 6))
    if not native.sensitivity(params.engine, terms.blocks, mu, q, g, params.tilt_matrix_c, active, tension_variance,
                              orientation_covariance, D, cov):
        raise np.linalg.LinAlgError("Singular matrix: d tau/d theta at the equilibrium")
    return D.reshape(lead + (nj, nc + 3)), None if cov is None else cov.reshape(lead + (6, 6))


def input_sensitivity(params: RobotParams, load: Load, theta: FloatArray,
                      orientation: npt.ArrayLike, terms: JointTerms | None = None) -> FloatArray:
    """D = d theta / d u at an equilibrium, (..., n_joints, n_cables + 3); leading dims of ``theta`` (..., n_joints),
    of the load and of ``orientation`` (..., 4) are samples.

    Columns: one per cable tension as measured [rad/N] (times the load
    cell's ``tension_gain``; zero for a cable whose calibrated tension is
    floored at 0), then the world-frame tilt of the base about x, y, z
    [rad/rad] (the IMU's error, before the robot's ``base_tilt``).
    ``terms``: the joint equations' terms at ``theta`` with d tau/d theta in their blocks, if already computed
    (a solve's: ``SolveResult.terms``, ``BatchSolveResult.terms()``). d tau/d u is [d tau/d T (the equations'
    tension Jacobian), d tau/d g d g/d delta] and D is -H^-1 d tau/d u, per sample in a compiled loop
    (``native/sensitivity.c``, which also forms d g/d delta from q_wb and the base tilt;
    tests/test_uncertainty.py holds it to finite differences).

    Raises
    ------
    numpy.linalg.LinAlgError
        d tau/d theta is singular.
    """
    theta = np.asarray(theta, dtype=float)
    lead, terms, q, g, active = _noise(params, load, theta, orientation, terms)
    return _compiled(params, lead, terms, q, g, active, load.friction)[0]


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
    if isinstance(tension_stddev, (int, float)):          # the same for every cable (the node's setting)
        variance = np.full(nc, float(tension_stddev) ** 2)
    else:
        sd = np.broadcast_to(np.asarray(tension_stddev, dtype=float), (nc,))
        variance = np.ascontiguousarray(sd * sd)
    lead, terms, q, g, active = _noise(params, load, theta, orientation, terms)
    q_cov = None if orientation_covariance is None else rows_of(orientation_covariance, lead, math.prod(lead), (3, 3))
    _, cov = _compiled(params, lead, terms, q, g, active, load.friction, variance, q_cov)
    assert cov is not None
    return cov

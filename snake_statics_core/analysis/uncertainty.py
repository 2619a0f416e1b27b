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

import numpy as np
import numpy.typing as npt

from ..model.equations import JointEquations, JointTerms, tip_jacobian
from ..model.geometry import quaternion_to_matrix, skew, small_solve
from ..model.kinematics import ChainFrames
from ..model.loads import Load
from ..model.params import RobotParams

__all__ = ["input_sensitivity", "tip_covariance"]

FloatArray = npt.NDArray[np.float64]


def input_sensitivity(params: RobotParams, load: Load, theta: FloatArray,
                      orientation: npt.ArrayLike, terms: JointTerms | None = None,
                      jacobian: FloatArray | None = None, rotation: FloatArray | None = None) -> FloatArray:
    """D = d theta / d u at an equilibrium, (..., n_joints, n_cables + 3); leading dims of ``theta`` (..., n_joints),
    of the load and of ``orientation`` (..., 4) are samples.

    Columns: one per cable tension as measured [rad/N] (times the load
    cell's ``tension_gain``; zero for a cable whose calibrated tension is
    floored at 0), then the world-frame tilt of the base about x, y, z
    [rad/rad] (the IMU's error, before the robot's ``base_tilt``).
    ``terms`` and ``jacobian``: the joint equations' terms and d tau/d theta at
    ``theta``, if already computed (e.g. ``SolveResult.terms`` and ``.jacobian``);
    ``rotation``: R(q_wb) of ``orientation``, if already computed.
    """
    theta = np.asarray(theta, dtype=float)
    eq = JointEquations.from_load(params, load)
    terms = eq.residual(theta) if terms is None else terms
    H = eq.jacobian(terms, theta) if jacobian is None else np.asarray(jacobian)
    nc = params.n_cables
    d_tau_du = np.empty(theta.shape + (nc + 3,))
    d_tau_du[..., :nc] = eq.tension_jacobian(terms)                                 # (..., nj, nc)
    if params.calibrated_tensions:
        active = np.where(np.asarray(load.tensions) > 0.0, np.asarray(params.tension_gain), 0.0)
        d_tau_du[..., :nc] *= active[..., None, :]
    # a world-frame tilt delta moves gravity in base_link by R^T (g_w x delta), g_w = (0, 0, -|g|)
    R = quaternion_to_matrix(np.asarray(orientation, dtype=float)) if rotation is None else np.asarray(rotation)
    if params.tilt_matrix is not None:
        R = R @ params.tilt_matrix                                                   # R_true = R(q_wb) Rot(v)
    g_norm = np.linalg.norm(np.asarray(load.gravity, dtype=float), axis=-1)
    d_g_d_delta = np.swapaxes(R, -1, -2) @ skew(np.array([0.0, 0.0, -1.0])) * np.asarray(g_norm)[..., None, None]
    d_tau_du[..., nc:] = eq.gravity_jacobian(terms) @ d_g_d_delta
    return -(small_solve(H, d_tau_du) if H.ndim == 2 else np.linalg.solve(H, d_tau_du))


def tip_covariance(params: RobotParams, load: Load, theta: FloatArray, orientation: npt.ArrayLike, *,
                   tension_stddev: float | FloatArray = 0.0,
                   orientation_covariance: FloatArray | None = None,
                   frames: ChainFrames | None = None, terms: JointTerms | None = None,
                   jacobian: FloatArray | None = None, sensitivity: FloatArray | None = None) -> FloatArray:
    """6 x 6 tip-pose covariance [m^2, m rad, rad^2] from the input noise: (..., 6, 6) for samples (..., n_joints).

    Parameters
    ----------
    tension_stddev : float or (n_cables,) [N], independent per cable.
    orientation_covariance : (..., 3, 3) [rad^2] of the base orientation (world-frame
        rotation about x, y, z, as sensor_msgs/Imu), or None for none.
    frames : the chain's frames at ``theta``, if already computed.
    terms, jacobian : the joint equations' terms and d tau/d theta at ``theta``, if already computed.
    sensitivity : :func:`input_sensitivity` at ``theta``, if already computed.
    """
    nc = params.n_cables
    theta = np.asarray(theta, dtype=float)
    sigma_u = np.zeros(theta.shape[:-1] + (nc + 3, nc + 3))
    sd = np.broadcast_to(np.asarray(tension_stddev, dtype=float), (nc,))
    sigma_u[..., :nc, :nc] = np.diag(sd * sd)
    if orientation_covariance is not None:
        sigma_u[..., nc:, nc:] = np.asarray(orientation_covariance, dtype=float)
    D = input_sensitivity(params, load, theta, orientation, terms, jacobian) if sensitivity is None else sensitivity
    J = tip_jacobian(params, theta, frames) @ D
    cov = J @ sigma_u @ np.swapaxes(J, -1, -2)
    return 0.5 * (cov + np.swapaxes(cov, -1, -2))

"""The paper's per-link wrench balance (Eqs. (13)-(14)) from 3-D vectors: the tests' independent check.

The product computes the equilibrium as one joint residual per joint
(:mod:`snake_statics_core.model.equations`); this module builds the forces on
every link from the hole positions alone (cable chords, point masses, the tip
load) and balances each link with the wrench its contacts transmit, so it
shares nothing with the residual but the chain's frames.
"""

from __future__ import annotations

import numpy as np

from snake_statics_core.model.kinematics import chain_frames
from snake_statics_core.model.loads import Load, tip_loads
from snake_statics_core.model.params import RobotParams


def _factors(mu: float, theta: np.ndarray) -> np.ndarray:
    """The share of the base tension the cables carry at each joint: exp(-mu sum_{m<k} |theta_m|)."""
    wrapped = np.concatenate([[0.0], np.cumsum(np.abs(theta))[:-1]])
    return np.exp(-mu * wrapped)


def _distal_loads(params: RobotParams, load: Load, theta: np.ndarray):
    """The frames, the external (point, force) loads on each link (contacts excluded) and the tip moment."""
    fr = chain_frames(params, theta)
    n, L, R = params.n_links, params.link_length, params.contact_radius
    psi = np.asarray(params.cable_angles)
    xy = params.cable_radius * np.stack([np.cos(psi), np.sin(psi)], 1)
    h = params.hole_heights
    T = np.asarray(load.tensions, dtype=float)
    m, m_tip = params.masses, params.tip_mass
    g = np.asarray(load.gravity, dtype=float)

    def hole(link: int, joint: int, top: bool) -> np.ndarray:   # (n_cables, 3), base frame
        z = (L / 2.0 - R + h[joint]) * (1.0 if top else -1.0)    # Eqs. (2), (4)
        local = np.column_stack([xy, z])
        return fr.positions[link] + local @ fr.rotations[link].T

    loads: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in range(n)]
    factors = _factors(load.friction, theta)
    for k in range(n - 1):       # cable force on link k+1 at its bottom hole, toward link k's top hole
        top_k, bot_k1 = hole(k, k, True), hole(k + 1, k, False)
        u = top_k - bot_k1
        length = np.linalg.norm(u, axis=1, keepdims=True)
        # a closed gap (hole on the contact line) has no chord: use the limit, the
        # normal of the two cylinders' symmetry plane
        half = theta[k] / 2.0
        normal = -fr.rotations[k] @ (np.sin(half) * params.bend_directions[k] + np.array([0.0, 0.0, np.cos(half)]))
        u = np.where(length > 1e-12 * R, u / np.maximum(length, 1e-300), normal)
        f = (T * factors[k])[:, None] * u
        loads[k + 1].extend(zip(bot_k1, f))
        loads[k].extend(zip(top_k, -f))
    for i in range(1, n):
        loads[i].append((fr.positions[i], m[i] * g))
    force, moment = tip_loads(params, load)
    loads[n - 1].append((fr.tip, m_tip * g + force))
    return fr, loads, moment


def joint_axis_moments(params: RobotParams, load: Load, theta: np.ndarray) -> np.ndarray:
    """Minus the moment about each rolling axis w_k, through its contact point, of every load on links
    k+1..n (n_joints,) [N m]: what the joint residual tau_k = dV/dtheta_k must equal at any angles."""
    theta = np.asarray(theta, dtype=float)
    fr, loads, moment = _distal_loads(params, load, theta)
    n = params.n_links
    out = np.empty(n - 1)
    for k in range(n - 1):
        c, w = fr.contacts[k], fr.axes[k]
        mom = sum(np.cross(pt - c, fv) for i in range(k + 1, n) for pt, fv in loads[i]) + moment
        out[k] = -float(w @ mom)
    return out


def link_wrench_residuals(params: RobotParams, load: Load, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Force and moment balance of links 2..n, Eqs. (13)-(14), from 3-D vectors.

    Cable forces act at the holes along the straight segment to the adjacent
    link's hole (computed from the hole positions, not from Eqs. (1)/(3));
    each contact transmits the wrench that balances everything distal of it,
    except the moment about its rolling axis, which a line contact cannot
    carry. At an equilibrium every residual is zero.

    Returns forces (n_links - 1, 3) [N] and moments (n_links - 1, 3) [N m] about each link centre.
    """
    theta = np.asarray(theta, dtype=float)
    assert theta.shape == (params.n_joints,)
    fr, loads, moment = _distal_loads(params, load, theta)
    n = params.n_links
    contact_f, contact_m = [], []
    for k in range(n - 1):           # contact wrench on link k+1 from link k (about c_k), from the distal balance
        c = fr.contacts[k]
        f = -sum(fv for i in range(k + 1, n) for _, fv in loads[i])
        mom = -sum(np.cross(pt - c, fv) for i in range(k + 1, n) for pt, fv in loads[i]) - moment
        w = fr.axes[k]
        contact_f.append(f)
        contact_m.append(mom - w * (w @ mom))                       # M_ty = 0: nothing about w
    forces, moments = np.zeros((n - 1, 3)), np.zeros((n - 1, 3))
    for i in range(1, n):
        c_i = fr.positions[i]
        fsum = sum(fv for _, fv in loads[i]) + contact_f[i - 1]
        msum = sum(np.cross(pt - c_i, fv) for pt, fv in loads[i]) + (moment if i == n - 1 else 0.0)
        msum = msum + contact_m[i - 1] + np.cross(fr.contacts[i - 1] - c_i, contact_f[i - 1])
        if i < n - 1:                                              # reaction from link i+1
            fsum = fsum - contact_f[i]
            msum = msum - contact_m[i] - np.cross(fr.contacts[i] - c_i, contact_f[i])
        forces[i - 1], moments[i - 1] = fsum, msum
    return forces, moments

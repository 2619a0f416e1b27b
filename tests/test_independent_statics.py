"""The independent statics (tests/independent_statics.py) proven on its own.

The oracle is held to the paper's Tables 1-3 (Hu et al., Robotics 2023), to the paper's kinematic
chain Eqs. (18)-(20), to hand computations of cable lengths, to the complex-step derivative of its
own potential, and to physical properties (symmetry, loads that must agree, segments). It imports
nothing of the product.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tests import independent_statics as ind

CONFIG = Path(__file__).resolve().parents[1] / "msg_examples" / "config"
GROUND = (0.0, 0.0, 0.0, 1.0)
CEILING = (1.0, 0.0, 0.0, 0.0)

# The paper prints angles and positions to 0.01 (deg, mm): a value it prints is the model's within
# half of that, plus a margin for its own stopping tolerance (epsilon = 1e-12 on the tip step).
DEG_TOL = 0.005 + 1e-6
MM_TOL = 0.005 + 1e-6

MATERIALS = ("abs", "aluminium", "titanium", "steel")


def _check(eq: ind.Equilibrium, theta_deg: list[float], tip_mm: list[float], joints: slice = slice(None)) -> None:
    assert eq is not None
    np.testing.assert_allclose(np.degrees(eq.theta[joints]), theta_deg, rtol=0, atol=DEG_TOL)
    np.testing.assert_allclose(eq.tip_position * 1e3, tip_mm, rtol=0, atol=MM_TOL)


# ------------------------------------------------------------------------------------------------
# Table 1: planar (alpha = 0), n = 6, L = 12 mm, R = 6 mm, r = 3.5 mm, tensions [0, 2.4, 0, 5.1] N
# ------------------------------------------------------------------------------------------------
TABLE1_TENSIONS = [0.0, 2.4, 0.0, 5.1]  # Table 1 / Section 4.1.1: "[0, 2.4, 0, 5.1] N in all cases"
# (mount, material): ([theta_1..theta_5] deg, [x, y, z] mm), each the "Est." column of that
# platform and material, rows theta_1 .. theta_5, x, y, z.
TABLE1 = {
    ("ground", "abs"): ([31.91, 31.22, 30.28, 29.51, 29.10], [46.23, 0.00, 10.19]),        # G-M, ABS, Est.
    ("ground", "aluminium"): ([36.57, 34.61, 32.08, 30.14, 29.21], [44.16, 0.00, 3.45]),   # G-M, Aluminum, Est.
    ("ground", "titanium"): ([41.46, 37.93, 33.59, 30.54, 29.24], [41.26, 0.00, -2.67]),   # G-M, Titanium, Est.
    ("ground", "steel"): ([50.44, 43.26, 35.35, 30.62, 29.11], [34.98, 0.00, -11.45]),     # G-M, Steel, Est.
    ("ceiling", "abs"): ([26.22, 26.80, 27.65, 28.41, 28.86], [47.39, 0.00, 19.55]),       # C-M, ABS, Est.
    ("ceiling", "aluminium"): ([22.31, 23.62, 25.58, 27.43, 28.62], [47.05, 0.00, 26.54]),  # C-M, Aluminum, Est.
    ("ceiling", "titanium"): ([18.79, 20.65, 23.52, 26.39, 28.34], [45.78, 0.00, 33.12]),  # C-M, Titanium, Est.
    ("ceiling", "steel"): ([13.56, 16.04, 20.10, 24.50, 27.80], [41.94, 0.00, 43.11]),     # C-M, Steel, Est.
}
TABLE1_NO_GRAVITY = ([28.99] * 5, [47.04, 0.00, 14.85])  # Table 1, G-M ABS "Est.*" column, rows theta_1..z


def _mount(name: str) -> tuple[float, ...]:
    return GROUND if name == "ground" else CEILING


@pytest.mark.parametrize(("mount", "material"), sorted(TABLE1))
def test_table1_with_gravity(mount: str, material: str) -> None:
    rob = ind.robot_from_yaml(CONFIG / f"sim_planar_{material}.yaml")
    theta, tip = TABLE1[(mount, material)]
    _check(ind.equilibrium(rob, TABLE1_TENSIONS, _mount(mount)), theta, tip)


def test_table1_without_gravity_is_constant_curvature() -> None:
    rob = ind.robot_from_yaml(CONFIG / "sim_planar_steel.yaml")
    weightless = ind.robot(**{**_keys(rob), "link_masses": np.zeros(5)})
    eq = ind.equilibrium(weightless, TABLE1_TENSIONS)
    _check(eq, *TABLE1_NO_GRAVITY)
    np.testing.assert_allclose(ind.no_gravity_angles(rob, TABLE1_TENSIONS), eq.theta, rtol=0, atol=1e-12)
    assert np.ptp(eq.theta) < 1e-12  # every joint the same: the paper's constant curvature


# ------------------------------------------------------------------------------------------------
# Table 2: spatial (alpha = 90 deg), the same robot, tensions [3.7, 2.4, 1.8, 5.1] N
# ------------------------------------------------------------------------------------------------
TABLE2_TENSIONS = [3.7, 2.4, 1.8, 5.1]  # Section 4.1.2: "[3.7, 2.4, 1.8, 5.1] N for all cases"
TABLE2 = {
    ("ground", "abs"): ([11.08, 15.88, 10.85, 15.63, 10.62], [19.13, -18.82, 64.03]),      # G-M, ABS, Est.
    ("ground", "aluminium"): ([11.92, 16.54, 11.29, 15.87, 10.68], [20.09, -19.37, 63.37]),  # G-M, Aluminum, Est.
    ("ground", "titanium"): ([12.94, 17.28, 11.82, 16.14, 10.75], [21.23, -19.99, 62.58]),  # G-M, Titanium, Est.
    ("ground", "steel"): ([15.40, 18.89, 13.08, 16.71, 10.91], [23.88, -21.30, 60.60]),    # G-M, Steel, Est.
    ("ceiling", "abs"): ([10.12, 15.09, 10.33, 15.33, 10.55], [18.02, -18.14, 64.76]),     # C-M, ABS, Est.
    ("ceiling", "aluminium"): ([9.47, 14.51, 9.98, 15.11, 10.50], [17.24, -17.64, 65.25]),  # C-M, Aluminum, Est.
    ("ceiling", "titanium"): ([8.84, 13.94, 9.63, 14.88, 10.45], [16.48, -17.13, 65.72]),  # C-M, Titanium, Est.
    ("ceiling", "steel"): ([7.77, 12.90, 9.03, 14.47, 10.36], [15.17, -16.20, 66.50]),     # C-M, Steel, Est.
}
TABLE2_NO_GRAVITY = ([10.58, 15.48, 10.58, 15.48, 10.58], [18.56, -18.47, 64.41])  # Table 2, G-M ABS "Est.*"


@pytest.mark.parametrize(("mount", "material"), sorted(TABLE2))
def test_table2_with_gravity(mount: str, material: str) -> None:
    rob = ind.robot_from_yaml(CONFIG / f"sim_spatial_{material}.yaml")
    theta, tip = TABLE2[(mount, material)]
    _check(ind.equilibrium(rob, TABLE2_TENSIONS, _mount(mount)), theta, tip)


def test_table2_without_gravity() -> None:
    rob = ind.robot_from_yaml(CONFIG / "sim_spatial_abs.yaml")
    weightless = ind.robot(**{**_keys(rob), "link_masses": np.zeros(5)})
    _check(ind.equilibrium(weightless, TABLE2_TENSIONS, CEILING), *TABLE2_NO_GRAVITY)


# ------------------------------------------------------------------------------------------------
# Table 3: the 12-link experimental robot (alpha = 90 deg, R = 20 mm, r = 7.5 mm, m = 3.8 g)
# ------------------------------------------------------------------------------------------------
# experiment: (tensions, {column: ([theta_2, theta_4, .., theta_10] deg, [x, y, z] mm)}); rows
# theta_2 .. theta_10, x, y, z; columns Est.* (without gravity), G-M Est., C-M Est. of that experiment.
TABLE3 = {
    1: ([0.98, 0.98, 0.98, 1.96], {                                                  # Experiment 1
        "none": ([8.97, 8.97, 8.97, 8.97, 8.97], [0.00, -56.74, 145.50]),             # Est*.1
        "ground": ([27.17, 23.42, 18.07, 13.23, 10.06], [0.00, -106.23, 86.79]),      # G-M Est.1
        "ceiling": ([4.16, 4.85, 6.02, 7.38, 8.53], [0.00, -35.87, 155.18]),          # C-M Est.1
    }),
    2: ([0.98, 0.98, 0.98, 2.94], {                                                  # Experiment 2
        "none": ([14.97, 14.97, 14.97, 14.97, 14.97], [0.00, -84.84, 118.86]),        # Est*.2
        "ground": ([31.35, 27.82, 22.85, 18.54, 15.86], [0.00, -109.29, 58.21]),      # G-M Est.2
        "ceiling": ([7.87, 8.94, 10.72, 12.72, 14.35], [0.00, -60.93, 140.94]),       # C-M Est.2
    }),
    3: ([0.98, 0.98, 0.98, 3.92], {                                                  # Experiment 3
        "none": ([19.25, 19.25, 19.25, 19.25, 19.25], [0.00, -97.22, 95.18]),         # Est*.3
        "ground": ([33.53, 30.33, 25.90, 22.16, 19.96], [0.00, -106.43, 41.70]),      # G-M Est.3
        "ceiling": ([11.16, 12.44, 14.53, 16.80, 18.58], [0.00, -77.57, 124.64]),     # C-M Est.3
    }),
}
EVEN = slice(1, None, 2)  # theta_2, theta_4, .., theta_10
ODD = slice(0, None, 2)


@pytest.mark.parametrize("experiment", sorted(TABLE3))
@pytest.mark.parametrize("column", ["none", "ground", "ceiling"])
def test_table3(experiment: int, column: str) -> None:
    tensions, columns = TABLE3[experiment]
    name = "experiment_12link_no_gravity.yaml" if column == "none" else "experiment_12link.yaml"
    rob = ind.robot_from_yaml(CONFIG / name)
    eq = ind.equilibrium(rob, tensions, CEILING if column == "ceiling" else GROUND)
    _check(eq, *columns[column], joints=EVEN)
    # "theta_i = 0 for i = 1, 3, .., 11" (Section 4.2.1): cables 1 and 3 are balanced
    np.testing.assert_allclose(eq.theta[ODD], 0.0, rtol=0, atol=1e-12)


def test_table3_equilibrium_is_the_only_one_found_from_both_starts() -> None:
    rob = ind.robot_from_yaml(CONFIG / "experiment_12link.yaml")
    found = ind.equilibria(rob, TABLE3[1][0], GROUND, starts=("no_gravity", "zero"))
    assert len(found) == 1 and found[0].starts == (0, 1)


# ------------------------------------------------------------------------------------------------
# Kinematics
# ------------------------------------------------------------------------------------------------
def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _homogeneous(rot: np.ndarray | None = None, d: np.ndarray | None = None) -> np.ndarray:
    out = np.eye(4)
    if rot is not None:
        out[:3, :3] = rot
    if d is not None:
        out[:3, 3] = d
    return out


def _paper_chain(n: int, L: float, R: float, alpha: float, theta: np.ndarray, d1: np.ndarray) -> list[np.ndarray]:
    """The paper's link frames, Eqs. (18)-(20), alpha_i = alpha for odd i and -alpha for even i (3.2.2)."""
    alphas = [alpha if i % 2 == 1 else -alpha for i in range(1, n + 1)]
    frame = _homogeneous(d=d1) @ _homogeneous(_rz(-math.pi + alphas[0])) @ _homogeneous(_ry(math.pi))  # Eq. (18)
    frames = [frame]
    for i in range(2, n + 1):
        th = theta[i - 2]
        m = math.tan(th / 2)
        ell = L / 2 - R * (1 - math.cos(th / 2)) + m * R * math.sin(th / 2)
        x0, z0 = -2 * m * ell / (m * m + 1), -2 * ell / (m * m + 1)
        step = _homogeneous(_rz(alphas[i - 1])) @ _homogeneous(_ry(-th)) @ _homogeneous(d=np.array([x0, 0.0, z0]))
        frame = frame @ step  # Eqs. (19), (20)
        frames.append(frame)
    return frames


@pytest.mark.parametrize("alpha", [0.0, math.pi / 2, 0.7, -0.4])
@pytest.mark.parametrize("R", [0.006, 0.02])
def test_link_frames_are_the_papers_eqs_18_to_20(alpha: float, R: float) -> None:
    """The URDF composition gives the paper's link centres, in a WCS turned by 2 alpha about z.

    Eq. (18)'s Rz(-pi + alpha_1) Ry(pi) puts the paper's first joint axis along Rz(2 alpha) y, ours
    along y; the paper's LCS has z toward the base. Angles are the same, centres the same up to that
    fixed turn, z axes opposite.
    """
    n, L, base = 8, 0.012, 0.013
    rob = ind.robot(n_links=n, link_length=L, contact_radius=R, cable_radius=0.0035, orientation_angle=alpha,
                    base_offset=base)
    rng = np.random.default_rng(7)
    for _ in range(5):
        theta = rng.uniform(-1.5, 1.5, n - 1)
        positions, rotations = ind.link_frames(rob, theta)
        paper = _paper_chain(n, L, R, alpha, theta, np.array([0.0, 0.0, base + L / 2]))
        turn = _rz(2 * alpha)
        np.testing.assert_allclose(np.array([f[:3, 3] for f in paper]), positions @ turn.T, rtol=0, atol=1e-15)
        np.testing.assert_allclose(np.array([f[:3, 2] for f in paper]), -(rotations[..., :, 2] @ turn.T),
                                   rtol=0, atol=1e-14)


def test_link_frames_batch_matches_single() -> None:
    rob = ind.robot(n_links=5, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
                    orientation_angle=1.0)
    thetas = np.random.default_rng(3).uniform(-1, 1, (3, 2, 4))
    positions, rotations = ind.link_frames(rob, thetas)
    assert positions.shape == (3, 2, 5, 3) and rotations.shape == (3, 2, 5, 3, 3)
    p, r = ind.link_frames(rob, thetas[2, 1])
    np.testing.assert_array_equal(positions[2, 1], p)
    np.testing.assert_array_equal(rotations[2, 1], r)


def test_rolling_without_slip() -> None:
    """The line of contact lies R from both centres of curvature and has rolled theta/2 on each."""
    rob = ind.robot(n_links=2, link_length=0.012, contact_radius=0.02, cable_radius=0.0075,
                    orientation_angle=0.0, base_offset=0.01)
    L, R, h = 0.012, 0.02, 0.006 - 0.02
    for theta in (-1.2, -0.3, 0.0, 0.4, 1.5):
        (p1, p2), (r1, r2) = ind.link_frames(rob, [theta])
        contact = ind.contact_frames(rob, [theta])[0][0]
        top_centre = p1 + h * r1[:, 2]        # link 1's top surface, centre of curvature
        bottom_centre = p2 - h * r2[:, 2]     # link 2's bottom surface
        assert np.linalg.norm(contact - top_centre) == pytest.approx(R, abs=1e-15)
        assert np.linalg.norm(contact - bottom_centre) == pytest.approx(R, abs=1e-15)
        # on link 1 the contact has moved theta/2 from the top (+z), on link 2 -theta/2 from the bottom
        # (-z): equal arcs R theta/2, i.e. no slip
        in1 = r1.T @ (contact - top_centre)
        in2 = r2.T @ (contact - bottom_centre)
        assert math.atan2(in1[0], in1[2]) == pytest.approx(theta / 2, abs=1e-14)
        assert math.atan2(-in2[0], -in2[2]) == pytest.approx(-theta / 2, abs=1e-14)
        np.testing.assert_allclose(r2, r1 @ _ry(theta), rtol=0, atol=1e-15)


def test_straight_robot_and_tip() -> None:
    rob = ind.robot_from_yaml(CONFIG / "experiment_12link.yaml")
    positions, rotations = ind.link_frames(rob, np.zeros(11))
    np.testing.assert_allclose(positions[:, 2], 0.013 + 0.006 + 0.012 * np.arange(12), rtol=0, atol=1e-15)
    np.testing.assert_allclose(rotations, np.broadcast_to(np.eye(3), (12, 3, 3)), rtol=0, atol=0)
    position, quaternion = ind.tip_pose(rob, np.zeros(11))
    np.testing.assert_allclose(position, [0.0, 0.0, 0.162], rtol=0, atol=1e-15)  # Fig. 4b: 162 mm tall
    np.testing.assert_array_equal(quaternion, [0.0, 0.0, 0.0, 1.0])


def test_tip_pose_is_the_distal_frame() -> None:
    rob = ind.robot(n_links=6, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
                    orientation_angle=math.pi / 2, tip_offset=0.005)
    theta = np.array([0.3, -0.5, 0.2, 0.9, -0.1])
    positions, rotations = ind.link_frames(rob, theta)
    position, q = ind.tip_pose(rob, theta)
    np.testing.assert_allclose(position, positions[-1] + (0.006 + 0.005) * rotations[-1][:, 2], rtol=0, atol=1e-16)
    np.testing.assert_allclose(ind.rotation_matrix(q), rotations[-1], rtol=0, atol=1e-15)
    assert q[3] >= 0.0


def test_joint_axes_follow_the_segments() -> None:
    """Odd joints about +y; even joint k about Rz(-alpha_s) y, s the segment of link k+1."""
    a1, a2 = 0.3, 1.1
    rob = ind.robot(n_links=7, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
                    segment_links=[3, 4], segment_orientation_angle=[a1, a2], cable_angles=[0.0, math.pi])
    expected = [
        (0.0, 1.0, 0.0),                    # joint 1
        (math.sin(a1), math.cos(a1), 0.0),  # joint 2: link 3, segment 1
        (0.0, 1.0, 0.0),                    # joint 3
        (math.sin(a2), math.cos(a2), 0.0),  # joint 4: link 5, segment 2
        (0.0, 1.0, 0.0),                    # joint 5
        (math.sin(a2), math.cos(a2), 0.0),  # joint 6: link 7, segment 2
    ]
    np.testing.assert_allclose(rob.joint_axes, expected, rtol=0, atol=1e-16)
    np.testing.assert_allclose(_rz(-a2) @ [0.0, 1.0, 0.0], expected[3], rtol=0, atol=1e-16)


# ------------------------------------------------------------------------------------------------
# Cable lengths
# ------------------------------------------------------------------------------------------------
def test_straight_lengths_by_hand() -> None:
    """Straight, a gap is 2 (R - sqrt(R^2 - d^2)), d the hole's distance from the joint's axis."""
    rob = ind.robot_from_yaml(CONFIG / "sim_spatial_abs.yaml")  # r = 3.5 mm, R = 6 mm, alpha = 90 deg
    gaps = ind.gap_lengths(rob, np.zeros(5)) * 1e3
    # cables at psi = 0, pi/2, pi, 3 pi/2. Odd joints turn about y: d = r for cables 1, 3, 0 for 2, 4;
    # even joints about x: the other way round. 2 (6 - sqrt(36 - 3.5^2)) = 2.2532057 mm.
    full = 2 * (6 - math.sqrt(36 - 3.5 ** 2))
    assert full == pytest.approx(2.2532057, abs=1e-7)
    expected = np.array([
        [full, 0, full, 0, full],
        [0, full, 0, full, 0],
        [full, 0, full, 0, full],
        [0, full, 0, full, 0],
    ])
    np.testing.assert_allclose(gaps, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ind.cable_lengths(rob, np.zeros(5)) * 1e3, [3 * full, 2 * full, 3 * full, 2 * full],
                               rtol=0, atol=1e-12)


def test_straight_lengths_oblique_axis() -> None:
    """With alpha = 0.5 the even axis is Rz(-0.5) y: d = r |cos(psi + alpha)| (the paper's Eq. (2))."""
    alpha, r, R = 0.5, 0.004, 0.009
    psi = np.array([0.0, 0.9, 2.0, 4.0])
    rob = ind.robot(n_links=3, link_length=0.012, contact_radius=R, cable_radius=r, orientation_angle=alpha,
                    cable_angles=psi)
    gaps = ind.gap_lengths(rob, np.zeros(2))
    d_odd = r * np.abs(np.cos(psi))
    d_even = r * np.abs(np.cos(psi + alpha))
    np.testing.assert_allclose(gaps[:, 0], 2 * (R - np.sqrt(R ** 2 - d_odd ** 2)), rtol=0, atol=1e-16)
    np.testing.assert_allclose(gaps[:, 1], 2 * (R - np.sqrt(R ** 2 - d_even ** 2)), rtol=0, atol=1e-16)


def test_bent_gap_by_hand() -> None:
    """A bent gap: the two holes lie on circles of radius R rolled theta/2 each.

    By hand (plane of the joint): with sin(beta) = d/R for a hole on the +x side, the holes are at
    angle beta from the top of link k's circle and from the bottom of link k+1's, which has turned
    theta; the chord between them is 2 R (1 - cos(theta/2 - beta)), zero where the holes meet.
    """
    R, r = 0.006, 0.0035
    rob = ind.robot(n_links=2, link_length=0.012, contact_radius=R, cable_radius=r, orientation_angle=0.0,
                    cable_angles=[0.0, math.pi / 2, math.pi])
    beta = math.asin(r / R)
    for theta in np.linspace(-1.5, 1.5, 13):
        gaps = ind.gap_lengths(rob, [theta])[:, 0]
        assert gaps[0] == pytest.approx(2 * R * (1 - math.cos(theta / 2 - beta)), abs=1e-16)  # +x hole
        assert gaps[1] == pytest.approx(2 * R * (1 - math.cos(theta / 2)), abs=1e-16)         # on the contact line
        assert gaps[2] == pytest.approx(2 * R * (1 - math.cos(theta / 2 + beta)), abs=1e-16)  # -x hole
    assert ind.gap_lengths(rob, [2 * beta])[0, 0] == pytest.approx(0.0, abs=1e-17)


def test_a_cable_crosses_only_the_gaps_before_its_end() -> None:
    rob = ind.robot(n_links=7, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
                    segment_links=[3, 4], segment_orientation_angle=[0.0, 0.0],
                    cable_angles=[0.0, 0.0], cable_segment=[1, 2])
    gaps = ind.gap_lengths(rob, np.full(6, 0.2))
    assert np.all(gaps[0, :2] > 0) and np.all(gaps[0, 2:] == 0)  # ends on link 3: gaps 1, 2
    assert np.all(gaps[1] > 0)                                      # ends on link 7: all six
    np.testing.assert_allclose(gaps[0, :2], gaps[1, :2], rtol=0, atol=0)


# ------------------------------------------------------------------------------------------------
# The potential and its derivatives
# ------------------------------------------------------------------------------------------------
def _random_robot(rng: np.random.Generator) -> ind.Robot:
    segments = [int(rng.integers(2, 6)), int(rng.integers(2, 6))]
    n = sum(segments)
    n_cables = 6
    return ind.robot(
        n_links=n, link_length=float(rng.uniform(0.008, 0.02)), contact_radius=float(rng.uniform(0.006, 0.025)),
        cable_radius=0.004, segment_links=segments, segment_orientation_angle=list(rng.uniform(-1.5, 1.5, 2)),
        cable_angles=list(rng.uniform(0, 2 * math.pi, n_cables)), cable_radii=list(rng.uniform(0.0, 0.0055, n_cables)),
        cable_segment=[1, 1, 1, 2, 2, 2], link_masses=list(rng.uniform(0.0, 0.01, n - 1)),
        tip_mass=float(rng.uniform(0, 0.01)), tip_force=list(rng.normal(0, 0.1, 3)),
        base_offset=float(rng.uniform(0, 0.02)), tip_offset=float(rng.uniform(0, 0.01)))


def _random_quaternion(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _complex_step_gradient(rob: ind.Robot, theta: np.ndarray, tensions, q, tip_force=None) -> np.ndarray:
    h = 1e-30
    steps = theta[None, :] + 1j * h * np.eye(theta.shape[0])
    return np.imag(ind.potential(rob, steps, tensions, q, tip_force)) / h


def test_gradient_is_the_derivative_of_the_potential() -> None:
    """The analytic gradient (rolling about the contact line) against complex steps of V."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        rob = _random_robot(rng)
        theta = rng.uniform(-1.4, 1.4, rob.n_joints)
        tensions = rng.uniform(0, 5, rob.n_cables)
        q = _random_quaternion(rng)
        force = rng.normal(0, 0.5, 3)
        grad = ind.potential_gradient(rob, theta, tensions, q, force)
        reference = _complex_step_gradient(rob, theta, tensions, q, force)
        np.testing.assert_allclose(grad, reference, rtol=0, atol=1e-13 * np.max(np.abs(reference)))


def test_hessian_is_symmetric_and_the_derivative_of_the_gradient() -> None:
    rng = np.random.default_rng(12)
    for _ in range(5):
        rob = _random_robot(rng)
        theta = rng.uniform(-1.2, 1.2, rob.n_joints)
        tensions = rng.uniform(0, 5, rob.n_cables)
        q = _random_quaternion(rng)
        hess = ind.potential_hessian(rob, theta, tensions, q)
        h = 1e-30
        steps = theta[None, :] + 1j * h * np.eye(rob.n_joints)
        reference = np.imag(ind.potential_gradient(rob, steps, tensions, q)) / h
        scale = np.max(np.abs(reference))
        np.testing.assert_allclose(hess, reference, rtol=0, atol=1e-7 * scale)
        np.testing.assert_allclose(reference, reference.T, rtol=0, atol=1e-12 * scale)


def test_potential_terms() -> None:
    """V = sum T_j l_j - sum m_i g . p_i - (m_tip g + F) . p_tip, term by term."""
    rng = np.random.default_rng(13)
    rob = _random_robot(rng)
    theta = rng.uniform(-1, 1, rob.n_joints)
    tensions = rng.uniform(0, 3, rob.n_cables)
    q = _random_quaternion(rng)
    force = np.array([0.1, -0.2, 0.3])
    g = ind.rotation_matrix(q).T @ [0.0, 0.0, -rob.gravity]
    positions, _ = ind.link_frames(rob, theta)
    tip, _ = ind.tip_pose(rob, theta)
    expected = (tensions @ ind.cable_lengths(rob, theta) - rob.link_masses @ (positions[1:] @ g)
                - (rob.tip_mass * g + rob.tip_force + force) @ tip)
    assert ind.potential(rob, theta, tensions, q, force) == pytest.approx(expected, rel=1e-14, abs=1e-18)


def test_gravity_in_base() -> None:
    rob = ind.robot_from_yaml(CONFIG / "experiment_12link.yaml")
    np.testing.assert_allclose(ind.gravity_in_base(rob, GROUND), [0, 0, -9.8], atol=1e-15)
    np.testing.assert_allclose(ind.gravity_in_base(rob, CEILING), [0, 0, 9.8], atol=1e-15)
    tilt = (0.0, math.sin(0.25), 0.0, math.cos(0.25))  # base turned 0.5 rad about the world's y
    np.testing.assert_allclose(ind.gravity_in_base(rob, tilt), 9.8 * np.array([math.sin(0.5), 0, -math.cos(0.5)]),
                               atol=1e-15)


# ------------------------------------------------------------------------------------------------
# Equilibria
# ------------------------------------------------------------------------------------------------
def _two_segments(**extra) -> ind.Robot:
    keys = dict(
        n_links=24, link_length=0.012, contact_radius=0.02, segment_links=[12, 12],
        segment_orientation_angle=[math.pi / 2, math.pi / 3],
        cable_angles=[0, math.pi / 2, math.pi, 1.5 * math.pi,                      # proximal: end on link 12
                      math.pi / 4, 0.75 * math.pi, 1.25 * math.pi, 1.75 * math.pi],  # distal: on link 24
        cable_radii=[0.0075] * 4 + [0.006] * 4, cable_segment=[1, 1, 1, 1, 2, 2, 2, 2], link_mass=0.0038,
        base_offset=0.013, tip_offset=0.005)
    keys.update(extra)
    return ind.robot(**keys)


def _keys(rob: ind.Robot) -> dict:
    return dict(
        n_links=rob.n_links, link_length=rob.link_length, contact_radius=rob.contact_radius,
        segment_links=list(rob.segment_links), segment_orientation_angle=list(rob.segment_orientation_angle),
        cable_angles=rob.cable_angles.tolist(), cable_radii=rob.cable_radii.tolist(),
        cable_segment=list(rob.cable_segment), link_masses=rob.link_masses.tolist(), tip_mass=rob.tip_mass,
        tip_force=rob.tip_force.tolist(), gravity=rob.gravity, base_offset=rob.base_offset, tip_offset=rob.tip_offset)


TWO_SEGMENT_TENSIONS = [0.98, 0.98, 0.98, 2.5, 1.5, 1.0, 0.9, 1.2]


@pytest.mark.parametrize("q", [GROUND, CEILING, (0.3, 0.1, 0.0, math.sqrt(0.9))])
def test_equilibrium_is_a_stationary_strict_minimum(q) -> None:
    rob = _two_segments()
    eq = ind.equilibrium(rob, TWO_SEGMENT_TENSIONS, q)
    assert eq is not None
    # the gradient vanishes, in the oracle's and in complex steps of V
    assert np.max(np.abs(eq.gradient)) < 1e-14
    cs = _complex_step_gradient(rob, eq.theta, TWO_SEGMENT_TENSIONS, q)
    assert np.max(np.abs(cs)) < 1e-14
    # Newton on the complex-step gradient moves it by nothing
    hess = ind.potential_hessian(rob, eq.theta, TWO_SEGMENT_TENSIONS, q)
    assert np.max(np.abs(np.linalg.solve(0.5 * (hess + hess.T), cs))) < 1e-11
    assert eq.hessian_eigenvalues[0] > 0
    # no nearby shape is lower
    rng = np.random.default_rng(5)
    for _ in range(20):
        near = eq.theta + rng.normal(0, 1e-3, rob.n_joints)
        assert ind.potential(rob, near, TWO_SEGMENT_TENSIONS, q) > eq.potential
    assert eq.tip_position == pytest.approx(ind.tip_pose(rob, eq.theta)[0], abs=0)


def test_equilibrium_is_a_moment_balance_about_every_contact_line() -> None:
    """Newton-Euler on the minimum of V: cut the robot at joint k; on the part beyond act the cables'
    pulls at their holes on link k+1 (T_j toward the hole on link k), the weights, the tip force, and
    the contact force, which acts on the line of contact and has no moment about it. Their moment about
    that line vanishes (the paper's Eq. (14) along the joint axis), with the holes placed by hand."""
    q = (0.2, -0.3, 0.1, math.sqrt(1 - 0.14))
    force = np.array([0.03, -0.05, 0.02])
    rob = _two_segments(tip_mass=0.004)
    eq = ind.equilibrium(rob, TWO_SEGMENT_TENSIONS, q, tip_force=force)
    positions, rotations = ind.link_frames(rob, eq.theta)
    contacts, axes = ind.contact_frames(rob, eq.theta)
    g = ind.rotation_matrix(q).T @ [0.0, 0.0, -rob.gravity]
    tip = eq.tip_position
    R, h = rob.contact_radius, rob.link_length / 2 - rob.contact_radius
    for k in range(1, rob.n_links):  # joint k: links k, k+1 (1-based)
        a = rob.joint_axes[k - 1]
        c, w = contacts[k - 1], axes[k - 1]
        moment = np.cross(tip - c, rob.tip_mass * g + force)
        for i in range(k + 1, rob.n_links + 1):
            moment += np.cross(positions[i - 1] - c, rob.link_masses[i - 2] * g)
        for j, (psi, r, segment) in enumerate(zip(rob.cable_angles, rob.cable_radii, rob.cable_segment)):
            if k >= 12 * segment:  # ends on link 12 (segment 1) or 24 (segment 2)
                continue
            xy = r * np.array([math.cos(psi), math.sin(psi)])
            d = abs(xy[0] * a[1] - xy[1] * a[0])  # distance from the axis a_k in the x-y plane
            rise = math.sqrt(R * R - d * d)
            hole_k = positions[k - 1] + rotations[k - 1] @ [xy[0], xy[1], h + rise]
            hole_next = positions[k] + rotations[k] @ [xy[0], xy[1], -h - rise]
            pull = TWO_SEGMENT_TENSIONS[j] * (hole_k - hole_next) / np.linalg.norm(hole_k - hole_next)
            moment += np.cross(hole_next - c, pull)
        assert abs(w @ moment) < 1e-15, k


def test_tip_mass_is_a_tip_force() -> None:
    """A tip mass m is the force m g on the tip (docs: both give the same equilibrium)."""
    q = (0.2, -0.1, 0.05, math.sqrt(1 - 0.0525))
    heavy = _two_segments(tip_mass=0.01)
    plain = _two_segments()
    g = ind.gravity_in_base(plain, q)
    a = ind.equilibrium(heavy, TWO_SEGMENT_TENSIONS, q)
    b = ind.equilibrium(plain, TWO_SEGMENT_TENSIONS, q, tip_force=0.01 * g)
    c = ind.equilibrium(_two_segments(tip_force=list(0.01 * g)), TWO_SEGMENT_TENSIONS, q)
    np.testing.assert_allclose(a.theta, b.theta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.theta, c.theta, rtol=0, atol=1e-12)


def test_mirror_symmetry() -> None:
    """Mirroring x -> -x turns psi into pi - psi, alpha into -alpha and g_x, F_x into -g_x, -F_x:
    the equilibrium is -theta and its tip (-x, y, z)."""
    keys = _keys(_two_segments(tip_mass=0.003))
    mirrored = {**keys, "cable_angles": [math.pi - p for p in keys["cable_angles"]],
                "segment_orientation_angle": [-a for a in keys["segment_orientation_angle"]]}
    phi, (ux, uy) = 0.7, (0.6, 0.8)
    q = (math.sin(phi / 2) * ux, math.sin(phi / 2) * uy, 0.0, math.cos(phi / 2))
    q_mirrored = (math.sin(phi / 2) * ux, -math.sin(phi / 2) * uy, 0.0, math.cos(phi / 2))
    rob, rob_m = ind.robot(**keys), ind.robot(**mirrored)
    flip = np.array([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(ind.gravity_in_base(rob_m, q_mirrored), flip * ind.gravity_in_base(rob, q), atol=1e-15)
    force = np.array([0.05, 0.02, -0.01])
    a = ind.equilibrium(rob, TWO_SEGMENT_TENSIONS, q, tip_force=force)
    b = ind.equilibrium(rob_m, TWO_SEGMENT_TENSIONS, q_mirrored, tip_force=flip * force)
    np.testing.assert_allclose(b.theta, -a.theta, rtol=0, atol=1e-11)
    np.testing.assert_allclose(b.tip_position, flip * a.tip_position, rtol=0, atol=1e-13)


def test_balanced_distal_cables_bend_only_the_proximal_segment() -> None:
    """Without gravity, distal cables at one tension (no steering pull) keep the distal segment straight,
    and the proximal one bends as a one-segment robot of its links with all eight cables through it."""
    rob = _two_segments(link_mass=0.0)
    tensions = [0.98, 0.98, 0.98, 2.5, 1.2, 1.2, 1.2, 1.2]
    eq = ind.equilibrium(rob, tensions, GROUND)
    np.testing.assert_allclose(eq.theta[12:], 0.0, rtol=0, atol=1e-12)   # joints 13..23
    assert eq.theta[11] == pytest.approx(0.0, abs=1e-12)                   # joint 12: link 13 is distal
    assert np.min(np.abs(eq.theta[1:11:2])) > 0.1                          # the proximal even joints bend
    keys = _keys(rob)
    proximal = ind.robot(**{**keys, "n_links": 12, "segment_links": [12], "segment_orientation_angle": [math.pi / 2],
                            "cable_segment": [1] * 8, "link_masses": [0.0] * 11})
    alone = ind.equilibrium(proximal, tensions, GROUND)
    np.testing.assert_allclose(eq.theta[:11], alone.theta, rtol=0, atol=1e-12)


def test_slack_distal_cables_leave_the_distal_joints_neutral() -> None:
    """No taut cable and no weight across the distal joints: they have no stiffness, no stable equilibrium."""
    rob = _two_segments(link_mass=0.0)
    assert ind.equilibria(rob, [0.98, 0.98, 0.98, 2.5, 0.0, 0.0, 0.0, 0.0], GROUND) == ()


def _hanging(contact_radius: float) -> ind.Robot:
    """A planar 12-link robot of two segments of 6; cables 1, 2 end on link 6, cables 3, 4 on link 12."""
    return ind.robot(n_links=12, link_length=0.012, contact_radius=contact_radius, segment_links=[6, 6],
                     segment_orientation_angle=[0.0, 0.0], cable_angles=[0.0, math.pi, 0.0, math.pi],
                     cable_radius=0.0035, cable_segment=[1, 1, 2, 2], link_mass=0.0067)


def test_slack_distal_segment_hangs_with_its_centres_on_the_vertical() -> None:
    """Ceiling-mounted, slack distal cables, L = 2R: the distal links hang from link 6 on one vertical line.

    With L = 2R a joint moves the next centre 2R along its half angle: p_{k+1} - p_k = L Rot(phi_k +
    theta_k / 2) e_z (phi_k: link k's angle in the plane). Gravity alone acts on the distal joints, and
    the links hang lowest when every such step is vertical: theta_6 = -2 phi_6 and then theta_{k+1} =
    -theta_k, a zig-zag of the links about the vertical through p_6 (not straight links).
    """
    rob = _hanging(0.006)
    eq = ind.equilibrium(rob, [1.0, 0.6, 0.0, 0.0], CEILING)
    positions, _ = ind.link_frames(rob, eq.theta)
    np.testing.assert_allclose(positions[6:, 0], positions[5, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(positions[:, 1], 0.0, rtol=0, atol=0)
    phi_6 = np.sum(eq.theta[:5])
    assert phi_6 > 0.1  # the proximal segment bends
    assert eq.theta[5] == pytest.approx(-2 * phi_6, abs=1e-12)
    np.testing.assert_allclose(eq.theta[6:], -eq.theta[5:-1], rtol=0, atol=1e-12)


def test_slack_distal_segment_hangs_in_moment_balance() -> None:
    """Ceiling-mounted, slack distal cables, L != 2R: each distal joint's contact point is straight above
    the centre of mass of the links below it (the weights' moment about it vanishes)."""
    rob = _hanging(0.005)
    eq = ind.equilibrium(rob, [1.0, 0.6, 0.0, 0.0], CEILING)
    positions, _ = ind.link_frames(rob, eq.theta)
    contacts, _ = ind.contact_frames(rob, eq.theta)
    for k in range(6, 12):  # joint k: the links beyond are k+1..12, equal masses
        centre_of_mass = positions[k:].mean(axis=0)
        assert centre_of_mass[0] == pytest.approx(contacts[k - 1, 0], abs=1e-15)
    assert np.ptp(positions[6:, 0]) > 1e-4  # not one vertical line this time


def test_only_stable_equilibria_are_reported() -> None:
    """Heavy links on weak balanced cables: the straight robot is a saddle. From theta = 0 the oracle
    leaves it along its negative curvature and finds the two mirror-image buckled minima."""
    rob = ind.robot(n_links=6, link_length=0.012, contact_radius=0.02, cable_radius=0.0035, orientation_angle=0.0,
                    link_mass=0.0067)
    tensions = [0.2] * 4
    assert np.max(np.abs(ind.potential_gradient(rob, np.zeros(5), tensions))) < 1e-15
    assert np.linalg.eigvalsh(ind.potential_hessian(rob, np.zeros(5), tensions))[0] < 0
    found = ind.equilibria(rob, tensions, GROUND, starts=("zero",))
    assert len(found) == 2
    np.testing.assert_allclose(found[0].theta, -found[1].theta, rtol=0, atol=1e-10)
    assert found[0].potential == pytest.approx(found[1].potential, rel=1e-12)
    assert np.min(np.abs(found[0].theta)) > 0.01
    assert all(e.hessian_eigenvalues[0] > 0 for e in found)


def test_no_equilibrium_inside_the_limits() -> None:
    """A robot that folds over under its own weight has no interior minimum: nothing is reported."""
    rob = ind.robot(n_links=6, link_length=0.012, contact_radius=0.02, cable_radius=0.0035, orientation_angle=0.0,
                    link_mass=0.0067)
    assert ind.equilibria(rob, [0.02] * 4, GROUND, starts=("zero", [0.5] * 5)) == ()


def test_starts_agree_and_are_recorded() -> None:
    rob = _two_segments()
    found = ind.equilibria(rob, TWO_SEGMENT_TENSIONS, GROUND, starts=("no_gravity", "zero", np.full(23, 0.1)))
    assert len(found) == 1 and found[0].starts == (0, 1, 2)


# ------------------------------------------------------------------------------------------------
# Robot descriptions
# ------------------------------------------------------------------------------------------------
def test_robot_from_yaml_reads_the_shipped_files() -> None:
    rob = ind.robot_from_yaml(CONFIG / "experiment_12link.yaml")
    assert (rob.n_links, rob.link_length, rob.contact_radius) == (12, 0.012, 0.02)
    np.testing.assert_array_equal(rob.cable_radii, [0.0075] * 4)
    np.testing.assert_allclose(rob.cable_angles, [0, math.pi / 2, math.pi, 1.5 * math.pi], atol=1e-15)
    np.testing.assert_array_equal(rob.link_masses, [0.0038] * 11)
    assert (rob.base_offset, rob.tip_offset, rob.gravity, rob.segment_links) == (0.013, 0.005, 9.8, (12,))
    planar = ind.robot_from_yaml(CONFIG / "sim_planar_steel.yaml")
    np.testing.assert_allclose(planar.cable_angles, [0, math.pi, math.pi, 2 * math.pi], atol=1e-15)
    assert planar.link_masses[0] == pytest.approx(7.86e-3 * 0.851)  # steel 7.86 g/cm^3 x 0.851 cm^3
    for path in sorted(CONFIG.glob("*.yaml")):
        rob = ind.robot_from_yaml(path)
        assert rob.n_cables == 4 * len(rob.segment_links), path      # four cables per segment, every shipped robot
    two = ind.robot_from_yaml(CONFIG / "two_segment_12link.yaml")
    assert two.segment_links == (6, 6) and two.cable_segment == (1, 1, 1, 1, 2, 2, 2, 2)


def test_robot_from_yaml_passes_over_runtime_parameters(tmp_path: Path) -> None:
    path = tmp_path / "robot.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    n_links: 3\n    link_length: 12e-3\n    contact_radius: 0.006\n"
        "    cable_radius: 0.0035\n    orientation_angle: 0.0\n    solver: newton  # estimator\n"
        "    qos_overrides:\n      /cable_tensions:\n        subscription:\n          depth: 3\n"
        "    tip_force: [0.0, 0.0, -0.1]\n    mu: 0.0\n")
    rob = ind.robot_from_yaml(path)
    assert rob.link_length == 0.012
    np.testing.assert_array_equal(rob.tip_force, [0.0, 0.0, -0.1])


@pytest.mark.parametrize(("keys", "word"), [
    ({"colour": 1}, "colour"),
    ({"mu": 0.1}, "mu"),
    ({"cable_radius": 0.006}, "cable_radii"),
    ({"segment_links": [2, 2]}, "segment_links"),
    ({"segment_links": [3, 3], "segment_orientation_angle": [0.0]}, "segment_orientation_angle"),
    ({"cable_segment": [1, 1, 1, 3]}, "cable_segment"),
    ({"link_masses": [0.1, 0.2]}, "link_masses"),
    ({"n_links": 1.5}, "n_links"),
    ({"link_length": -0.01}, "link_length"),
])
def test_robot_errors_name_the_key(keys: dict, word: str) -> None:
    base = dict(n_links=6, link_length=0.012, contact_radius=0.006, cable_radius=0.0035, orientation_angle=0.0)
    with pytest.raises(ind.OracleError, match=word):
        ind.robot(**{**base, **keys})


def test_argument_errors_name_the_argument() -> None:
    rob = ind.robot_from_yaml(CONFIG / "sim_planar_abs.yaml")
    with pytest.raises(ind.OracleError, match="tensions"):
        ind.equilibria(rob, [1.0, -1.0, 1.0, 1.0])
    with pytest.raises(ind.OracleError, match="tensions"):
        ind.potential(rob, np.zeros(5), [1.0, 1.0, 1.0])
    with pytest.raises(ind.OracleError, match="q_wb"):
        ind.equilibria(rob, [1.0] * 4, (0.0, 0.0, 0.0, 2.0))
    with pytest.raises(ind.OracleError, match="theta"):
        ind.link_frames(rob, np.zeros(4))
    with pytest.raises(ind.OracleError, match="starts"):
        ind.equilibria(rob, [1.0] * 4, starts=("warm",))

"""The paper's robots, inputs and printed results (Hu et al., Robotics 2023).

Values are as printed: angles in degrees, positions in millimetres (the
paper's tables are human-facing); :func:`robot` converts the robot
descriptions to SI :class:`~snake_statics_core.model.params.RobotParams`. Used by
``snake-statics reproduce`` to print the paper next to this implementation,
and by the script that writes ``msg_examples/``.
"""

from __future__ import annotations

import math

from .params import RobotParams

__all__ = ["MATERIAL_DENSITY", "LINK_VOLUME", "SIM_TENSIONS", "TABLE1", "TABLE2", "TABLE3",
           "TABLE3_TENSIONS", "TABLE3_HEADLINE", "TABLE4", "TABLE4_TENSIONS", "HEADLINE_REDUCTION",
           "MOUNTINGS", "robot", "simulation_robot", "experiment_robot"]

#: Densities [g/cm^3] of Section 4.1.
MATERIAL_DENSITY = {"abs": 1.05, "aluminium": 2.68, "titanium": 4.41, "steel": 7.86}
#: Link volume [cm^3] of the simulated robots.
LINK_VOLUME = 0.851
#: q_wb (x, y, z, w) of the two mountings.
MOUNTINGS = {"ground": (0.0, 0.0, 0.0, 1.0), "ceiling": (1.0, 0.0, 0.0, 0.0)}

#: Cable tensions [N] of the simulations (Sections 4.1.1, 4.1.2).
SIM_TENSIONS = {"planar": (0.0, 2.4, 0.0, 5.1), "spatial": (3.7, 2.4, 1.8, 5.1)}


def simulation_robot(kind: str, material: str) -> RobotParams:
    """The 6-link simulated robot: ``kind`` 'planar' (Table 1) or 'spatial' (Table 2)."""
    alpha = {"planar": 0.0, "spatial": math.pi / 2}[kind]
    mass = MATERIAL_DENSITY[material] * LINK_VOLUME * 1e-3          # g -> kg
    return RobotParams(n_links=6, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
                       orientation_angle=alpha, link_mass=mass, gravity=9.8)


def experiment_robot() -> RobotParams:
    """The 12-link experimental robot of Section 4.2 (Tables 3, 4)."""
    return RobotParams(n_links=12, link_length=0.012, contact_radius=0.020, cable_radius=0.0075,
                       orientation_angle=math.pi / 2, link_mass=0.0038, base_offset=0.013,
                       tip_offset=0.005, gravity=9.8)


def robot(name: str) -> RobotParams:
    """A paper robot by file name: 'sim_planar_steel', 'sim_spatial_abs', 'experiment_12link', ..."""
    if name == "experiment_12link":
        return experiment_robot()
    parts = name.split("_")
    if len(parts) == 3 and parts[0] == "sim":
        return simulation_robot(parts[1], parts[2])
    raise KeyError(name)


# Tables 1 and 2: per mounting, 'est_star' (no gravity; the same for every
# material and mounting) and per material 'est' and 'sim':
# (theta_1..theta_5 [deg], x, y, z [mm]).
TABLE1 = {
    "est_star": (28.99, 28.99, 28.99, 28.99, 28.99, 47.04, 0.00, 14.85),
    "ground": {
        "abs": {"est": (31.91, 31.22, 30.28, 29.51, 29.10, 46.23, 0.00, 10.19),
                "sim": (31.06, 30.65, 30.13, 29.74, 29.53, 46.12, -0.04, 11.16)},
        "aluminium": {"est": (36.57, 34.61, 32.08, 30.14, 29.21, 44.16, 0.00, 3.45),
                      "sim": (37.29, 33.63, 31.20, 30.07, 28.20, 44.78, 0.06, 4.02)},
        "titanium": {"est": (41.46, 37.93, 33.59, 30.54, 29.24, 41.26, 0.00, -2.67),
                     "sim": (46.01, 39.80, 32.24, 30.13, 29.50, 39.78, 0.10, -6.31)},
        "steel": {"est": (50.44, 43.26, 35.35, 30.62, 29.11, 34.98, 0.00, -11.45),
                  "sim": (51.86, 46.61, 34.10, 30.19, 29.51, 33.23, -0.02, -13.34)},
    },
    "ceiling": {
        "abs": {"est": (26.22, 26.80, 27.65, 28.41, 28.86, 47.39, 0.00, 19.55),
                "sim": (27.36, 28.12, 28.73, 29.18, 29.41, 46.78, -0.12, 16.78)},
        "aluminium": {"est": (22.31, 23.62, 25.58, 27.43, 28.62, 47.05, 0.00, 26.54),
                      "sim": (24.02, 24.70, 26.58, 28.64, 29.28, 46.92, 0.17, 23.25)},
        "titanium": {"est": (18.79, 20.65, 23.52, 26.39, 28.34, 45.78, 0.00, 33.12),
                     "sim": (21.26, 23.32, 24.58, 27.66, 29.17, 46.51, 0.10, 27.94)},
        "steel": {"est": (13.56, 16.04, 20.10, 24.50, 27.80, 41.94, 0.00, 43.11),
                  "sim": (13.38, 16.93, 23.07, 25.36, 28.80, 42.32, -0.01, 40.43)},
    },
}

TABLE2 = {
    "est_star": (10.58, 15.48, 10.58, 15.48, 10.58, 18.56, -18.47, 64.41),
    "ground": {
        "abs": {"est": (11.08, 15.88, 10.85, 15.63, 10.62, 19.13, -18.82, 64.03),
                "sim": (11.32, 17.34, 11.26, 16.97, 10.99, 19.60, -20.61, 62.70)},
        "aluminium": {"est": (11.92, 16.54, 11.29, 15.87, 10.68, 20.09, -19.37, 63.37),
                      "sim": (12.63, 18.39, 11.87, 17.35, 11.05, 21.04, -21.49, 61.60)},
        "titanium": {"est": (12.94, 17.28, 11.82, 16.14, 10.75, 21.23, -19.99, 62.58),
                     "sim": (13.65, 19.49, 12.52, 17.75, 11.15, 22.14, -22.33, 60.59)},
        "steel": {"est": (15.40, 18.89, 13.08, 16.71, 10.91, 23.88, -21.30, 60.60),
                  "sim": (17.17, 21.26, 13.70, 18.65, 11.34, 25.55, -23.71, 57.91)},
    },
    "ceiling": {
        "abs": {"est": (10.12, 15.09, 10.33, 15.33, 10.55, 18.02, -18.14, 64.76),
                "sim": (10.06, 16.21, 10.66, 16.55, 10.90, 18.23, -19.67, 63.72)},
        "aluminium": {"est": (9.47, 14.51, 9.98, 15.11, 10.50, 17.24, -17.64, 65.25),
                      "sim": (9.28, 15.49, 10.28, 16.27, 10.86, 17.28, -19.02, 64.37)},
        "titanium": {"est": (8.84, 13.94, 9.63, 14.88, 10.45, 16.48, -17.13, 65.72),
                     "sim": (8.61, 14.71, 9.91, 15.97, 10.78, 16.54, -18.36, 64.93)},
        "steel": {"est": (7.77, 12.90, 9.03, 14.47, 10.36, 15.17, -16.20, 66.50),
                  "sim": (7.68, 13.48, 9.32, 15.43, 10.68, 15.36, -17.25, 65.79)},
    },
}

#: Table 3 tensions [N] of experiments 1-3.
TABLE3_TENSIONS = ((0.98, 0.98, 0.98, 1.96), (0.98, 0.98, 0.98, 2.94), (0.98, 0.98, 0.98, 3.92))
# Table 3, per experiment: (theta_2, theta_4, ..., theta_10 [deg], x, y, z [mm]);
# the odd joints are 0 in every column.
TABLE3 = (
    {"est_star": (8.97, 8.97, 8.97, 8.97, 8.97, 0.00, -56.74, 145.50),
     "ground_est": (27.17, 23.42, 18.07, 13.23, 10.06, 0.00, -106.23, 86.79),
     "ground_exp": (26.49, 22.93, 18.49, 13.78, 10.19, 0.00, -107.19, 85.44),
     "ceiling_est": (4.16, 4.85, 6.02, 7.38, 8.53, 0.00, -35.87, 155.18),
     "ceiling_exp": (4.10, 4.83, 6.34, 7.74, 8.80, 0.05, -38.40, 155.12)},
    {"est_star": (14.97, 14.97, 14.97, 14.97, 14.97, 0.00, -84.84, 118.86),
     "ground_est": (31.35, 27.82, 22.85, 18.54, 15.86, 0.00, -109.29, 58.21),
     "ground_exp": (30.35, 27.12, 23.81, 19.24, 15.46, -0.22, -110.68, 57.04),
     "ceiling_est": (7.87, 8.94, 10.72, 12.72, 14.35, 0.00, -60.93, 140.94),
     "ceiling_exp": (6.64, 8.50, 10.82, 13.70, 15.58, -2.15, -62.41, 141.16)},
    {"est_star": (19.25, 19.25, 19.25, 19.25, 19.25, 0.00, -97.22, 95.18),
     "ground_est": (33.53, 30.33, 25.90, 22.16, 19.96, 0.00, -106.43, 41.70),
     "ground_exp": (32.50, 29.34, 25.85, 22.13, 20.39, -0.36, -107.19, 40.42),
     "ceiling_est": (11.16, 12.44, 14.53, 16.80, 18.58, 0.00, -77.57, 124.64),
     "ceiling_exp": (11.23, 11.79, 13.67, 16.31, 18.18, -2.32, -79.27, 125.09)},
)
#: Section 4.2.1's summary of Table 3: mean total-bending error [deg] and mean
#: tip error [mm], per mounting, with and without gravity compensation.
TABLE3_HEADLINE = {
    "ground": {"bending_est": 0.72, "bending_est_star": 40.71, "tip_est": 1.67, "tip_est_star": 67.04},
    "ceiling": {"bending_est": 1.28, "bending_est_star": 19.23, "tip_est": 2.69, "tip_est_star": 29.12},
}

#: Table 4 payloads [N] of tips P1..P9.
TABLE4_TENSIONS = (
    (1.96, 1.96, 1.96, 6.86), (6.86, 1.96, 1.96, 8.82), (8.82, 1.96, 1.96, 6.86),
    (6.86, 1.96, 1.96, 3.92), (6.86, 1.96, 1.96, 1.96), (6.86, 3.92, 1.96, 1.96),
    (8.82, 6.86, 1.96, 1.96), (6.86, 8.82, 1.96, 1.96), (1.96, 6.86, 1.96, 1.96),
)
#: Table 4 tip errors [mm] of P1..P9 against the (unpublished) measured tips.
TABLE4 = {
    "ground": {"est_star": (28.39, 21.87, 23.42, 32.74, 40.86, 32.67, 25.03, 21.74, 28.43),
               "est": (2.21, 3.05, 2.42, 1.22, 2.60, 2.69, 2.66, 3.01, 0.79)},
    "ceiling": {"est_star": (20.34, 15.03, 19.25, 20.79, 30.40, 20.89, 19.76, 20.19, 20.35),
                "est": (2.88, 3.63, 3.25, 3.26, 2.21, 3.87, 2.55, 3.82, 2.81)},
}
#: The abstract's "reduces the tip estimation error by 91.5% on average".
HEADLINE_REDUCTION = 0.915

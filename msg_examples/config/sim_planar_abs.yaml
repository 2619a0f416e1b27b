# Table 1: 6-link simulated robot, planar (alpha = 0 deg), abs
# Written by scripts/make_configs.py from the paper's Section 4.1.1; SI units.
/**:
  ros__parameters:
    n_links: 6
    link_length: 0.012          # L [m]
    contact_radius: 0.006       # R [m]
    cable_radius: 0.0035         # r [m]
    orientation_angle: 0.0    # alpha [rad] = 0 deg
    link_mass: 0.0008935500000000001   # [kg]  = 1.05 g/cm^3 x 0.851 cm^3
    base_offset: 0.0          # [m]
    tip_offset: 0.0           # [m]
    gravity: 9.8                # [m/s^2]

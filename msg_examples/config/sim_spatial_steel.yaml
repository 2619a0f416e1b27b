# Table 2: 6-link simulated robot, spatial (alpha = 90 deg), steel
# Written by scripts/make_configs.py from the paper's Section 4.1.2; SI units.
/**:
  ros__parameters:
    n_links: 6
    link_length: 0.012          # L [m]
    contact_radius: 0.006       # R [m]
    cable_radius: 0.0035         # r [m]
    orientation_angle: 1.5707963267948966    # alpha [rad] = 90 deg
    link_mass: 0.0066888600000000005   # [kg]  = 7.86 g/cm^3 x 0.851 cm^3
    base_offset: 0.0          # [m]
    tip_offset: 0.0           # [m]
    gravity: 9.8                # [m/s^2]

# The 12-link experimental robot as the model without gravity sees it (link_mass 0): the nominal model of the Table 3 diagnosis
# Written by scripts/make_configs.py from the paper's Section 4.2; SI units.
/**:
  ros__parameters:
    n_links: 12
    link_length: 0.012          # L [m]
    contact_radius: 0.02       # R [m]
    cable_radius: 0.0075         # r [m]
    orientation_angle: 1.5707963267948966    # alpha [rad] = 90 deg
    link_mass: 0.0   # [kg]  0: gravity ignored
    base_offset: 0.013          # [m]
    tip_offset: 0.005           # [m]
    gravity: 9.8                # [m/s^2]

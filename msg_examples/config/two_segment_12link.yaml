# A two-segment 12-link robot: links 1-6 the proximal segment, 7-12 the distal one, each with the
# experimental robot's links (Section 4.2) and bending planes at 90 deg. Cables 1-4 end on link 6
# (at 0, 90, 180, 270 deg), cables 5-8 run on through the proximal segment and end on link 12 (at 45,
# 135, 225, 315 deg). The distal links are lighter (2.6 g: thinner walls), a design example, not a
# robot of the paper. Written by scripts/make_configs.py; SI units; docs/CONVENTIONS.md, "Segments".
/**:
  ros__parameters:
    n_links: 12
    link_length: 0.012          # L [m]
    contact_radius: 0.02        # R [m]
    cable_radius: 0.0075        # r [m], every cable
    segment_links: [6, 6]       # links per segment, base to tip
    segment_orientation_angle: [1.5707963267948966, 1.5707963267948966]   # alpha_s [rad] = 90 deg each
    cable_angles: [0.0, 1.5707963267948966, 3.141592653589793, 4.71238898038469, 0.7853981633974483, 2.356194490192345, 3.9269908169872414, 5.497787143782138]   # psi_j [rad]
    cable_segment: [1, 1, 1, 1, 2, 2, 2, 2]   # the segment on whose last link each cable ends
    link_masses: [0.0038, 0.0038, 0.0038, 0.0038, 0.0038, 0.0026, 0.0026, 0.0026, 0.0026, 0.0026, 0.0026]   # links 2..12 [kg]
    base_offset: 0.013          # [m]
    tip_offset: 0.005           # [m]
    gravity: 9.8                # [m/s^2]

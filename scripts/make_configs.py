"""Write msg_examples/config/*.yaml, parameter files of the paper's robots, and msg_examples/urdf/*.urdf, their URDFs.

Run from the repository root: python scripts/make_configs.py
"""

from __future__ import annotations

import math
from pathlib import Path

from snake_statics_core.io.config import load_robot_params
from snake_statics_core.io.urdf import robot_urdf, shipped_urdf_comment
from snake_statics_core.model import paper_data as paper

OUT = Path(__file__).resolve().parent.parent / "msg_examples" / "config"
URDF_OUT = OUT.parent / "urdf"

TEMPLATE = """# {title}
# Written by scripts/make_configs.py from the paper's Section {section}; SI units.
/**:
  ros__parameters:
    n_links: {p.n_links}
    link_length: {p.link_length!r}          # L [m]
    contact_radius: {p.contact_radius!r}       # R [m]
    cable_radius: {p.cable_radius!r}         # r [m]
    orientation_angle: {p.orientation_angle!r}    # alpha [rad]{alpha_deg}
    link_mass: {p.link_mass!r}   # [kg]{mass_note}
    base_offset: {p.base_offset!r}          # [m]
    tip_offset: {p.tip_offset!r}           # [m]
    gravity: {p.gravity!r}                # [m/s^2]
"""


#: A robot of two segments of six links (the experimental robot's links): eight cables, four ending on each
#: segment's last link, the distal four turned 45 deg from the proximal ones; the distal links lighter.
TWO_SEGMENT = """# A two-segment 12-link robot: links 1-6 the proximal segment, 7-12 the distal one, each with the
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
    cable_angles: {angles}   # psi_j [rad]
    cable_segment: [1, 1, 1, 1, 2, 2, 2, 2]   # the segment on whose last link each cable ends
    link_masses: [0.0038, 0.0038, 0.0038, 0.0038, 0.0038, 0.0026, 0.0026, 0.0026, 0.0026, 0.0026, 0.0026]   # links 2..12 [kg]
    base_offset: 0.013          # [m]
    tip_offset: 0.005           # [m]
    gravity: 9.8                # [m/s^2]
"""


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    URDF_OUT.mkdir(parents=True, exist_ok=True)
    files = {}
    for kind, table, section in (("planar", "Table 1", "4.1.1"), ("spatial", "Table 2", "4.1.2")):
        for mat, rho in paper.MATERIAL_DENSITY.items():
            files[f"sim_{kind}_{mat}"] = (
                f"{table}: 6-link simulated robot, {kind} (alpha = "
                f"{0 if kind == 'planar' else 90} deg), {mat}", section,
                f"  = {rho} g/cm^3 x {paper.LINK_VOLUME} cm^3")
    files["experiment_12link"] = ("Tables 3 and 4: the 12-link experimental robot (alpha = 90 deg)",
                                  "4.2", "  weighed: 3.8 g")
    files["experiment_12link_no_gravity"] = (
        "The 12-link experimental robot as the model without gravity sees it (link_mass 0): "
        "the nominal model of the Table 3 diagnosis", "4.2", "  0: gravity ignored")
    for name, (title, section, mass_note) in files.items():
        p = paper.robot(name) if name != "experiment_12link_no_gravity" else paper.experiment_robot().replace(link_mass=0.0)
        alpha_deg = f" = {round(math.degrees(p.orientation_angle))} deg"
        text = TEMPLATE.format(title=title, section=section, p=p, alpha_deg=alpha_deg, mass_note=mass_note)
        (OUT / f"{name}.yaml").write_text(text, encoding="utf-8")
        print(OUT / f"{name}.yaml")
        urdf = robot_urdf(load_robot_params(OUT / f"{name}.yaml"), comment=shipped_urdf_comment(name))
        (URDF_OUT / f"{name}.urdf").write_text(urdf, encoding="utf-8")
        print(URDF_OUT / f"{name}.urdf")
    name = "two_segment_12link"
    angles = [math.radians(45.0 * j) for j in (0, 2, 4, 6, 1, 3, 5, 7)]
    (OUT / f"{name}.yaml").write_text(TWO_SEGMENT.format(angles=[float(a) for a in angles]), encoding="utf-8")
    urdf = robot_urdf(load_robot_params(OUT / f"{name}.yaml"), comment=shipped_urdf_comment(name))
    (URDF_OUT / f"{name}.urdf").write_text(urdf, encoding="utf-8")
    print(OUT / f"{name}.yaml", URDF_OUT / f"{name}.urdf", sep="\n")


if __name__ == "__main__":
    main()

"""Write docs/two_segment.png: the README's figure of the two-segment example robot, bent.

Run from the repository root: python scripts/make_figures.py
The shapes are the model's equilibria (Newton, gravity compensated, ground-mounted) of
msg_examples/config/two_segment_12link.yaml at three sets of tensions (BENDS).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from snake_statics_core.io.config import load_robot_params
from snake_statics_core.model.kinematics import backbone_points
from snake_statics_core.model.loads import make_load
from snake_statics_core.solvers import solve

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "msg_examples" / "config" / "two_segment_12link.yaml"
OUT = ROOT / "docs" / "two_segment.png"
PRETENSION = 0.5
#: (label, {cable (1-based): tension [N]}): the proximal segment bent alone (cable 4, at 270 deg), then with
#: the distal cables at 45 and 135 deg (5, 6) or at 225 and 315 deg (7, 8) pulled too. The distal cables run
#: through the proximal segment: 5 and 6 undo its bend while they bend the distal one back, 7 and 8 add to it.
BENDS = (("cable 4 at 3 N: the proximal segment bends, the distal one hangs", {4: 3.0}),
         ("and cables 5, 6 at 2 N: they straighten the proximal one too", {4: 3.0, 5: 2.0, 6: 2.0}),
         ("and cables 7, 8 at 2 N instead: one bend on through both", {4: 3.0, 7: 2.0, 8: 2.0}))


def main() -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    params = load_robot_params(CONFIG)
    split = params.segment_links[0] + 1               # backbone: base origin, link centres, tip
    fig = plt.figure(figsize=(10, 5))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    straight = backbone_points(params, np.zeros(params.n_joints))
    ax.plot(*(1000 * straight.T), color="0.7", lw=1, ls="--", label="straight")
    colours = ("tab:blue", "tab:green", "tab:purple")
    for (label, pulled), colour in zip(BENDS, colours):
        T = np.full(params.n_cables, PRETENSION)
        for cable, value in pulled.items():
            T[cable - 1] = value
        res = solve(params, make_load(params, T, [0.0, 0.0, 0.0, 1.0]))
        if not res.converged:
            raise RuntimeError(f"{label}: {res.message}")
        bb = 1000 * backbone_points(params, res.theta)
        ax.plot(*bb[:split + 1].T, "-o", color=colour, ms=3, lw=2, label=f"{label}")
        ax.plot(*bb[split:].T, "-o", color=colour, ms=3, lw=2, alpha=0.55)
    ax.set(xlabel="x [mm]", ylabel="y [mm]", zlabel="z [mm]")
    ax.set_box_aspect((1, 1, 1))
    lim = 170
    ax.set(xlim=(-lim / 2, lim / 2), ylim=(-lim / 2, lim / 2), zlim=(0, lim))
    ax.view_init(elev=15, azim=-25)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("two segments of six links (msg_examples/config/two_segment_12link.yaml), ground-mounted, "
                 f"every other cable at {PRETENSION} N;\nproximal segment solid, distal faded; cables 1-4 end on "
                 "link 6, cables 5-8 on link 12", fontsize=9)
    fig.tight_layout()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=90)
    plt.close(fig)
    print(OUT)


if __name__ == "__main__":
    main()

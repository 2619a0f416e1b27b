"""The URDF: an independent reader (yourdfpy) puts every link and the tip where the model does."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest

from snake_statics_core.cli.parser import main
from snake_statics_core.io.config import load_robot_params
from snake_statics_core.io.conversions import joint_names
from snake_statics_core.io.urdf import link_names, robot_urdf, shipped_urdf_comment
from snake_statics_core.model.kinematics import chain_frames
from snake_statics_core.model.params import RobotParams

yourdfpy = pytest.importorskip("yourdfpy")

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = sorted((ROOT / "msg_examples" / "config").glob("*.yaml"))


def _load(text: str):
    return yourdfpy.URDF.load(io.StringIO(text), load_meshes=False, build_scene_graph=True)


def worst_error(params: RobotParams, samples: int = 25, seed: int = 0) -> float:
    """[m] or [-] the largest difference, over random angles, between the URDF's frames (link centres and
    orientations, the tip) read by yourdfpy and the model's chain."""
    urdf = _load(robot_urdf(params))
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(samples):
        theta = rng.uniform(-0.49 * math.pi, 0.49 * math.pi, params.n_joints)
        urdf.update_cfg(dict(zip(joint_names(params.n_joints), theta)))
        frames = chain_frames(params, theta)
        for i, name in enumerate(link_names(params.n_links)):
            T = urdf.get_transform(name, "base_link")
            worst = max(worst, np.abs(T[:3, 3] - frames.positions[i]).max(),
                        np.abs(T[:3, :3] - frames.rotations[i]).max())
        T = urdf.get_transform("tip", "base_link")
        worst = max(worst, np.abs(T[:3, 3] - frames.tip).max(), np.abs(T[:3, :3] - frames.rotations[-1]).max())
    return worst


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_the_urdf_of_every_shipped_robot_puts_every_link_where_the_model_does(config):
    assert worst_error(load_robot_params(config)) < 1e-9


def test_an_unusual_robot_too():
    """Cables off the paper's layout, a tip mass and offsets, a skewed second bending plane, 20 links."""
    params = RobotParams(n_links=20, link_length=0.009, contact_radius=0.011, cable_radius=0.004,
                         orientation_angle=0.7, base_offset=0.021, tip_offset=0.013, tip_mass=0.002,
                         link_mass=0.001, cable_angles=(0.1, 1.9, 3.3, 4.4, 5.6))
    assert worst_error(params, samples=10, seed=3) < 1e-9


def test_the_driven_joints_are_the_nodes_joint_states_and_the_rest_mimic_them():
    params = load_robot_params(CONFIGS[0])
    urdf = _load(robot_urdf(params))
    assert list(urdf.actuated_joint_names) == joint_names(params.n_joints)
    mimics = {name: j.mimic for name, j in urdf.joint_map.items() if j.mimic is not None}
    assert len(mimics) == 2 * params.n_joints
    assert sorted(m.multiplier for m in mimics.values()) == [-0.5] * params.n_joints + [0.5] * params.n_joints
    masses = [urdf.link_map[name].inertial.mass for name in link_names(params.n_links)]
    assert masses == [params.link_mass] * params.n_links


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_the_shipped_urdfs_are_made_from_the_shipped_parameter_files(config):
    shipped = ROOT / "msg_examples" / "urdf" / f"{config.stem}.urdf"
    assert shipped.read_text() == robot_urdf(load_robot_params(config), comment=shipped_urdf_comment(config.stem)), \
        "run python scripts/make_configs.py"


def test_the_urdf_command(tmp_path, capsys):
    config = CONFIGS[0]
    assert main(["urdf", "--config", str(config)]) == 0
    text = capsys.readouterr().out
    assert worst_error(load_robot_params(config), samples=3) < 1e-9 and text.startswith("<?xml")
    assert _load(text).robot.name == "snake_statics"
    out = tmp_path / "robot.urdf"
    assert main(["urdf", "--config", str(config), "--output", str(out), "--name", "left_arm"]) == 0
    assert _load(out.read_text()).robot.name == "left_arm"
    assert main(["urdf", "--config", str(config), "--output", str(out)]) == 1          # exists: --force
    assert "--force" in capsys.readouterr().err
    assert main(["urdf", "--config", str(config), "--output", str(config)]) == 1       # never onto an input

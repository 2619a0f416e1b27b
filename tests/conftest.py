"""Shared fixtures: the paper's robots built from the bundled parameter files."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from snake_statics_core.io import load_robot_params

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "msg_examples" / "config"
GROUND = (0.0, 0.0, 0.0, 1.0)
CEILING = (1.0, 0.0, 0.0, 0.0)
WALL = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))


def config(name: str) -> Path:
    return CONFIG / f"{name}.yaml"


@pytest.fixture(scope="session")
def experiment_robot():
    return load_robot_params(config("experiment_12link"))


def pytest_addoption(parser):
    parser.addoption("--diagnosis-seeds", type=int, default=14,
                     help="hidden-effect diagnosis cases to run (seed k hides effect k mod the number of effects); CI runs 14")


def pytest_generate_tests(metafunc):
    if "hidden_seed" in metafunc.fixturenames:
        metafunc.parametrize("hidden_seed", range(metafunc.config.getoption("--diagnosis-seeds")))

"""Short missions for the environment tests: kinematic, a few seconds, written into tmp_path."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

# A serial column of three behind a turning leader, with noisy sensors (so the seed matters) and
# an obstacle fan (so the ray columns are real).
SERIAL = """\
mission env_serial
world empty
robot diffdrive
team at (0, 0, 0deg), (-1.0, 0.3, 10deg), (-1.7, -0.2, -15deg)
leader v=0.1 omega=0.05
duration 3s
seed 5
dynamics kinematic
neighbour range=3 fov=240deg noise_d=0.01 noise_beta=1deg
obstacle rays=8 range=1.5 noise=0.01
serial d0=0.8 beta0=0deg k=0.5
"""

# Robots parked in a row and one facing a wall: an agent driving ahead collides.
CRASH = """\
mission env_crash
world wall
robot diffdrive
team at (3, 0, 0deg), (2.2, 0, 0deg), (1.4, 0, 0deg), (5, -2, -90deg)
leader v=0 omega=0
duration 4s
dynamics kinematic
collisions log
neighbour range=3 fov=240deg
obstacle rays=8
serial d0=0.8 beta0=0deg k=0.5
"""


@pytest.fixture
def write_mission(tmp_path: Path) -> Callable[[str], Path]:
    """Write mission text into tmp_path; returns its path."""

    def write(text: str, name: str = "env.mission") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


@pytest.fixture
def serial_mission(write_mission: Callable[[str], Path]) -> Path:
    return write_mission(SERIAL, "serial.mission")


@pytest.fixture
def crash_mission(write_mission: Callable[[str], Path]) -> Path:
    return write_mission(CRASH, "crash.mission")


@pytest.fixture
def omni_mission(write_mission: Callable[[str], Path]) -> Path:
    """SERIAL with every robot on the holonomic drive."""
    return write_mission(SERIAL.replace("robot diffdrive\n", "robot omni\n"), "omni.mission")


@pytest.fixture
def mixed_omni_mission(write_mission: Callable[[str], Path]) -> Path:
    """SERIAL with robot 3 on the holonomic drive, the others differential drives."""
    return write_mission(SERIAL.replace("robot diffdrive\n", "robot diffdrive\nrobot 3: profile omni\n"), "mixed.mission")

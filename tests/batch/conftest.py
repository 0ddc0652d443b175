"""A tiny real mission for end-to-end batches: 3 robots, kinematic, 2 s, empty world."""

from __future__ import annotations

from pathlib import Path

import pytest

TINY_MISSION = """\
mission tiny
team 3 column spacing=0.8
dynamics kinematic
duration 2s
leader v=0.2 omega=0.05
neighbour noise_d=0.01 noise_beta=0.01
serial d0=0.8 k=1
"""


@pytest.fixture
def tiny_mission(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.mission"
    path.write_text(TINY_MISSION)
    return path

"""A team's size limits: 100,000 robots check (bench/README.md's "Swarm scaling" runs them), more are refused at the count, and what
allocates (N, N) per sample (a per-pair sensor's reading) has its own, stated limit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fctl.cli import main
from fctl.results.measures import closest_distance, pair_distances

SWARM = """mission swarm
dynamics kinematic
simulator native
team {n} platoons size=10 spacing=0.8
leader v=0.1
obstacle rays=4 fov=90deg range=1m rate=5Hz
rates log=1Hz check=5Hz
trajectory parquet
duration 20s
serial d0=0.8 k=0.5
{extra}expect no collision
"""


def _mission(tmp_path: Path, n: int, extra: str = "") -> Path:
    path = tmp_path / "swarm.mission"
    path.write_text(SWARM.format(n=n, extra=extra))
    return path


def test_a_100000_robot_mission_checks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(_mission(tmp_path, 100_000))]) == 0
    assert "error" not in capsys.readouterr().err


def test_a_team_past_100000_is_refused_at_its_count(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(_mission(tmp_path, 100_001))]) != 0
    err = capsys.readouterr().err
    assert "swarm.mission:4:6: error: the robot count must be a whole number from 1 to 100000" in err


@pytest.mark.parametrize("kind", ["range", "bearing", "relpos"])
def test_a_pair_sensor_past_10000_robots_is_refused_at_its_statement(kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _mission(tmp_path, 10_001, extra=f"sensor mine = {kind} range=2m\n")
    assert main(["check", str(path)]) != 0
    err = capsys.readouterr().err
    assert f"swarm.mission:11:1: error: the {kind} sensor's reading is N x N (1 GB a field for 10001 robots)" in err
    assert "at most 10000 robots" in err


def test_a_pair_sensor_within_its_limit_checks(tmp_path: Path) -> None:
    assert main(["check", str(_mission(tmp_path, 10_000, extra="sensor mine = range range=2m\n"))]) == 0


def test_the_grid_closest_distance_is_the_dense_one() -> None:
    rng = np.random.default_rng(3)
    for n in (300, 2_000):
        x, y = rng.uniform(0, 40, n), rng.uniform(-5, 5, n)
        assert closest_distance(x, y) == float(pair_distances(x, y).min())
    twice = np.array([0.0, 1.0, 1.0] + list(range(3, 300)), dtype=float)
    assert closest_distance(twice, np.zeros(300)) == 0.0

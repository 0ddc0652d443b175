"""``fctl run --log-rays``: the engine logs every cast, and the logged rays end on what they hit."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from fctl.results.sensed_log import read_sensed
from fctl.scenario.world import load_world

ROOT = Path(__file__).resolve().parents[2]

MISSION = """\
world wall
robot ideal
team starts R3, R4
dynamics kinematic
duration 6s
leader v=0.2 omega=0
obstacle rays=9 fov=180deg range=1.5
parallel d0=0.8 beta0=90deg
"""


def test_logged_rays_stop_at_the_wall_and_sight_lines_are_logged(tmp_path: Path) -> None:
    mission = tmp_path / "rays.mission"
    mission.write_text(MISSION)
    out = tmp_path / "run"
    r = subprocess.run(
        [sys.executable, "-m", "fctl", "run", str(mission), "--log-rays", "--no-plots", "--out", str(out)],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode in (0, 1), r.stderr
    sensed = read_sensed(out)
    assert sensed is not None
    world = load_world(ROOT / "worlds" / "wall.yaml")
    hit_any = False
    for k in range(len(sensed.t)):
        starts, ends = sensed.rays(k)
        lo, hi = int(sensed.ray_offset[k]), int(sensed.ray_offset[k + 1])
        hit = sensed.fraction[lo:hi] < 1.0
        # A ray that hit something ends on an obstacle's surface (or a robot); one that hit
        # nothing ends a full range from where it started, never beyond a wall.
        on_wall = np.abs(world.signed_distance(ends[hit])) < 2e-3
        hit_any |= bool(on_wall.any())
        # Every logged ray, sampled along its length up to its end, stays out of every obstacle.
        along = np.linspace(0.0, 1.0, 60)[:, None, None]
        points = (starts[None] + along * (ends - starts)[None]).reshape(-1, 2)
        assert np.all(world.signed_distance(points) > -2e-3)
        assert np.all(np.hypot(*(ends[~hit] - starts[~hit]).T) > 1.2)
        los = sensed.line_of_sight(k)
        assert los.shape[1] == 3 and set(los[:, 0].tolist()) <= {2}
    assert hit_any, "the wall is in sensor range during the run"

"""A new sensor is one user file loaded by a mission's ``use``: no edit to fctl. Its field
reaches a law's inputs, a guard event, ``Simulation.step``'s observation, an env's
observation, ``trajectory.csv`` and ``RunData`` from its registration alone."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from fctl.cli import main

pytestmark = pytest.mark.usefixtures("forget_user_code")

# A compass: each robot's true heading plus a fixed offset. The law steers the follower to
# heading 0 by the compass alone, and the event fires once the compass reads north.
COMPASS = '''\
import numpy as np

from fctl.registry import Param, register_event, register_law
from fctl.registry.sensors import Field, SensorSetting, register_sensor


def read(setup, s, sample):
    return {"heading": np.arctan2(np.sin(sample.poses[:, 2] + s["offset"]), np.cos(sample.poses[:, 2] + s["offset"]))}


register_sensor(
    "compass",
    read=read,
    settings={"offset": SensorSetting(0.0, "angle", doc="constant error")},
    fields={"heading": Field("angle", doc="measured heading")},
    doc="heading in the world frame",
)


@register_law("steer_north", slot="serial", params={"k": Param(1.0, rule="positive")})
def steer_north(x, p):
    heading = x.sensed["compass.heading"]
    return np.full_like(heading, 0.1), -p["k"] * heading


@register_event("north", syntax="compass north", describe="compass north", doc="the compass reads north")
def north(ctx):
    return np.abs(ctx.obs.sensed["compass.heading"]) < 0.02
'''

MISSION = """\
use "compass.py"

world empty
team 2 column spacing=1 heading=40deg
integration kinematic
duration 12s
leader v=0.1 omega=0
obstacle enabled=off
sensor compass

steer_north k=1 until compass north then serial d0=1
"""


@pytest.fixture
def mission(tmp_path: Path) -> Path:
    (tmp_path / "compass.py").write_text(COMPASS)
    path = tmp_path / "compass.mission"
    path.write_text(MISSION)
    return path


def test_a_user_sensor_reaches_the_law_the_event_and_trajectory_csv(mission: Path, tmp_path: Path) -> None:
    assert main(["check", str(mission)]) == 0
    out = tmp_path / "run"
    assert main(["run", str(mission), "--no-plots", "--quiet", "--out", str(out)]) == 0
    with (out / "trajectory.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert "compass.heading" in rows[0]
    for row in rows:  # the column is the sensor's reading: the true heading, wrapped
        assert float(row["compass.heading"]) == pytest.approx(math.remainder(float(row["theta"]), math.tau), abs=1e-12)
    # The law, which reads only the compass, turned the follower from 40 degrees to north.
    follower = [r for r in rows if r["robot"] == "2"]
    assert float(follower[0]["theta"]) == pytest.approx(math.radians(40))
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    switch = [e for e in events if e["kind"] == "transition" and e["robot"] == 2]
    assert len(switch) == 1 and switch[0]["guard"] == "compass north"
    at = switch[0]["t"]
    before = [r for r in follower if float(r["t"]) < at]
    assert all(abs(float(r["compass.heading"])) >= 0.02 for r in before)
    assert abs(float(next(r for r in follower if float(r["t"]) == at)["compass.heading"])) < 0.02

    from fctl.results.rundir import RunData

    run = RunData(out)
    np.testing.assert_array_equal(run.sensed["compass.heading"][:, 1], [float(r["compass.heading"]) for r in follower])


def test_a_user_sensor_reaches_the_step_api_and_the_env(mission: Path) -> None:
    import fctl
    from fctl.engine.simulation import Simulation

    sim = Simulation(fctl.compile(mission).scenario)
    obs = sim.reset()
    for _ in range(5):
        obs = sim.step()
    heading = np.arctan2(np.sin(obs.truth.poses[:, 2]), np.cos(obs.truth.poses[:, 2]))
    np.testing.assert_array_equal(obs.sensed["compass.heading"], heading)
    sim.close()

    gymnasium = pytest.importorskip("gymnasium")
    del gymnasium
    from fctl.envs import FormationEnv

    env = FormationEnv(mission, robot=2)
    names = env.columns
    row, _ = env.reset(seed=0)
    col = names.index("compass.heading")
    assert names[col + 1] == "compass.heading.measured" and row[col + 1] == 1.0
    assert row[col] == pytest.approx(math.radians(40), abs=1e-6)
    row, *_ = env.step(np.array([0.0, 0.0]))
    assert row[col] == np.float32(env.observation.sensed["compass.heading"][1])
    env.close()

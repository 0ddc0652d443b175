"""Sensors look from their mounts (the robot profile's ``obstacle_mount`` / ``neighbour_mount``)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fctl.engine import Simulation
from fctl.scenario.robot import SensorMount
from fctl.scenario.spec import ObstacleSensor
from fctl.scenario.world import Wall, World
from fctl.sensing.neighbour import START_MARGIN
from fctl.sensing.obstacle import ObstacleSensorModel


def test_obstacle_rays_leave_the_mount_and_start_outside_the_footprint() -> None:
    spec = ObstacleSensor(rays=9, fov=math.radians(180.0), range=1.5)
    model = ObstacleSensorModel(spec, 1, 0.128, 0.08, np.random.default_rng(0), mount_x=0.095)
    pose = np.array([[1.0, 2.0, 0.7]])
    starts, ends = model.rays(pose)
    mount = pose[0, :2] + 0.095 * np.array([math.cos(0.7), math.sin(0.7)])
    # Every ray ends one sensor range from the mount, along its own direction...
    assert np.allclose(np.hypot(*(ends[:, :2] - mount).T), 1.5)
    # ...and starts on the footprint circle (plus the margin), never inside the robot.
    assert np.allclose(np.hypot(*(starts[:, :2] - pose[0, :2]).T), 0.128 + START_MARGIN)
    directions = np.arctan2(*(ends[:, :2] - starts[:, :2]).T[::-1]) - 0.7
    assert np.allclose(np.angle(np.exp(1j * directions)), model.angles)


def _facing_wall(make_scenario, mount_x: float):
    world = World(name="wall ahead", walls=(Wall(start=(2.0, -3.0), end=(2.0, 3.0)),))
    sc = make_scenario([(0.0, 0.0, 0.0)], {}, world=world, obstacle={"rays": 17, "range": 3.0}, duration=0.5)
    robot = dataclasses.replace(sc.robot, obstacle_mount=SensorMount(x=mount_x, z=0.08))
    return dataclasses.replace(sc, robot=robot)


@pytest.mark.parametrize("mount_x", [0.0, 0.095])
def test_ranges_and_the_nearest_hit_are_measured_from_the_mount(make_scenario, mount_x: float) -> None:
    sc = _facing_wall(make_scenario, mount_x)
    sim = Simulation(sc)
    obs = sim.reset()
    sim.close()
    surface = float(sc.world.signed_distance(np.array([[0.0, 0.0]]))[0])
    ahead = obs.obstacle.ranges[0, 8]  # the middle ray points straight ahead
    assert ahead == pytest.approx(surface - mount_x, abs=1e-6)
    assert obs.obstacle.nearest[0] == pytest.approx(surface - mount_x, abs=1e-6)


def test_neighbour_range_is_measured_from_its_mount(make_scenario) -> None:
    # The target is 3.05 m ahead of the follower's centre: beyond a 3 m range from the centre,
    # within it from a sensor mounted 0.1 m forward.
    sc = make_scenario([(3.05, 0.0, 0.0), (0.0, 0.0, 0.0)], {"serial": {}}, neighbour={"range": 3.0}, duration=0.5)
    seen = {}
    for x in (0.0, 0.1):
        robot = dataclasses.replace(sc.robot, neighbour_mount=SensorMount(x=x, z=0.09))
        sim = Simulation(dataclasses.replace(sc, robot=robot))
        seen[x] = not bool(sim.reset().target.lost[1])
        sim.close()
    assert seen == {0.0: False, 0.1: True}

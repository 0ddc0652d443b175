"""Registered sensors in physics integration: their rays are cast in PyBullet's multibody scene
and their readings are the geometry of the poses the physics produced, tick by tick."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from sensor_support import scenario
from test_range import BOXED

from fctl.engine.simulation import Simulation
from fctl.registry.sensors import SensorSpec

POSES = ((0.0, 0.0, 0.0), (-0.8, 0.3, 0.2), (-1.6, -0.2, -0.1))
SENSORS = (
    SensorSpec("gps", "position", {"heading": True}),
    SensorSpec("uwb", "range", {"line_of_sight": True}),
)


def _physics_run(poses: tuple[tuple[float, float, float], ...], world: object = None, duration: float = 1.0) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    sc = replace(scenario(poses, SENSORS, **({"world": world} if world is not None else {})), dynamics="physics", duration=duration)
    sim = Simulation(sc, keep_arrays=True)
    sim.run()
    results = sim.close()
    return results.poses, results.sensed


def test_readings_are_the_geometry_of_the_physics_poses_of_each_tick() -> None:
    poses, sensed = _physics_run(POSES)
    assert poses.shape[0] == sensed["gps.x"].shape[0] > 10
    np.testing.assert_array_equal(sensed["gps.x"], poses[:, :, 0])
    np.testing.assert_array_equal(sensed["gps.y"], poses[:, :, 1])
    np.testing.assert_allclose(sensed["gps.theta"], np.arctan2(np.sin(poses[:, :, 2]), np.cos(poses[:, :, 2])), atol=1e-12)
    # The ideal profile's mount is its centre: the range is the distance between centres.
    delta = poses[:, None, :, :2] - poses[:, :, None, :2]
    true = np.hypot(delta[..., 0], delta[..., 1])
    off = ~np.eye(3, dtype=bool)
    np.testing.assert_allclose(sensed["uwb.d"][:, off], true[:, off], rtol=0, atol=1e-12)
    assert np.isnan(sensed["uwb.d"][:, ~off]).all()


def test_a_box_hides_a_pair_from_the_line_of_sight_in_physics_too() -> None:
    # Robots 1 and 2 either side of the box, robot 3 clear of it beside robot 1.
    _, sensed = _physics_run(((2.0, 0.0, 0.0), (0.0, 0.0, 0.0), (2.0, 1.0, 0.0)), world=BOXED, duration=0.2)
    first = sensed["uwb.d"][0]
    assert np.isnan(first[0, 1]) and np.isnan(first[1, 0])
    assert np.isfinite(first[0, 2]) and np.isfinite(first[2, 0]) and np.isfinite(first[1, 2])

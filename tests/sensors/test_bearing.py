"""The ``bearing`` sensor (bearing-only, camera-like): bearings in the robot's frame from the
mount, the field-of-view and range gates, noise statistics, per-pair dropout, and the line of
sight that is on by default."""

from __future__ import annotations

import math

import numpy as np
from sensor_support import assert_fraction, assert_mean_and_spread, read_many, read_once, read_still

from fctl.registry.sensors import SensorSpec, get_sensor
from fctl.scenario.world import Box, World

BOXED = World(name="boxed", boxes=(Box(center=(1.0, 0.0), size=(0.3, 0.6, 0.5)),))
EPS = 1e-6


def _at(angle: float, r: float = 1.0, theta: float = 0.0) -> tuple[float, float, float]:
    return (r * math.cos(angle), r * math.sin(angle), theta)


def test_a_camera_sees_through_nothing_by_default() -> None:
    assert get_sensor("bearing").settings["line_of_sight"].default is True


def test_the_field_of_view_gate_is_exact_on_both_sides() -> None:
    half = math.radians(45)
    poses = [(0, 0, 0), _at(half - EPS), _at(half + EPS), _at(-half + EPS), _at(-half - EPS), _at(math.pi)]
    b = read_once("bearing", poses, {"fov": 2 * half})["bearing"][0]
    assert abs(b[1] - (half - EPS)) < 1e-12 and abs(b[3] - (-half + EPS)) < 1e-12
    assert np.isnan(b[[0, 2, 4, 5]]).all()


def test_the_range_gate_is_exact() -> None:
    b = read_once("bearing", [(0, 0, 0), _at(0.1, 3 - EPS), _at(-0.1, 3 + EPS)], {"range": 3.0})["bearing"][0]
    assert abs(b[1] - 0.1) < 1e-12 and np.isnan(b[2])


def test_the_bearing_is_in_the_robots_frame_from_its_mount_and_wrapped() -> None:
    # Robot 1 heads 0.5 rad, its mount 0.2 m ahead; robot 2 sits 1 m to the left of the mount.
    theta = 0.5
    mount = (0.2 * math.cos(theta), 0.2 * math.sin(theta))
    left = (mount[0] + math.cos(theta + math.pi / 2), mount[1] + math.sin(theta + math.pi / 2), 0.0)
    b = read_once("bearing", [(0, 0, theta), left], {"fov": 2 * math.pi}, mount_x=0.2)["bearing"]
    assert abs(b[0, 1] - math.pi / 2) < 1e-12
    # Robot 3 is just right of straight behind in the world, so just left of it for a robot
    # heading 0.5 rad: wrapped into (-pi, pi], never below -pi.
    wrapped = read_once("bearing", [(0, 0, theta), (-1, -0.01, 0)], {"fov": 2 * math.pi})["bearing"][0, 1]
    assert abs(wrapped - (math.pi + math.atan(0.01) - theta)) < 1e-12


def test_noise_has_zero_mean_and_the_stated_spread() -> None:
    poses = [(0, 0, 0.2), _at(0.5, 1.5), _at(-0.4, 2.0, 1.0)]
    settings = {"fov": math.radians(300)}
    truth = read_once("bearing", poses, settings)["bearing"]
    got = read_many("bearing", poses, {**settings, "noise": 0.03})["bearing"]
    seen = ~np.isnan(truth)
    assert seen.sum() >= 4
    assert_mean_and_spread((got - truth)[:, seen], 0.0, 0.03)


def test_dropout_loses_each_pair_at_its_rate() -> None:
    poses = [(0, 0, 0), (1, 0, math.pi), (2, 0.5, math.pi)]
    truth = read_once("bearing", poses)["bearing"]
    seen = ~np.isnan(truth)
    got = read_many("bearing", poses, {"dropout": 0.2})["bearing"]
    assert_fraction(np.isnan(got[:, seen]), 0.2)
    assert np.isnan(got[:, ~seen]).all()


def test_a_box_hides_a_robot_unless_line_of_sight_is_off() -> None:
    poses = [(0, 0, 0), (2, 0, math.pi), (1.0, 1.0, 0)]
    name = "cam"
    seen = read_still(poses, [SensorSpec(name, "bearing")], BOXED)[f"{name}.bearing"]
    through = read_still(poses, [SensorSpec(name, "bearing", {"line_of_sight": False})], BOXED)[f"{name}.bearing"]
    assert np.isnan(seen[0, 1]) and np.isnan(seen[1, 0])
    assert abs(through[0, 1]) < 1e-12 and abs(through[1, 0]) < 1e-12
    assert abs(seen[0, 2] - math.pi / 4) < 1e-9  # not behind the box


def test_frame_world_measures_from_the_worlds_x_axis_with_the_field_of_view_on_the_heading() -> None:
    # Robot 1 heads 2.5 rad, its mount 0.2 m ahead; a compass gives bearings from the world's x
    # axis, so a body bearing b reads b + heading (wrapped). The field of view (90 degrees)
    # stays centred on the heading: robot 3 behind it is not seen in either frame.
    theta = 2.5
    mount = np.array([0.2 * math.cos(theta), 0.2 * math.sin(theta)])
    poses = [(0, 0, theta), (*(mount + (math.cos(theta - 0.3), math.sin(theta - 0.3))), 0.0), (*(mount - (math.cos(theta), math.sin(theta))), 0.0)]
    settings = {"fov": math.radians(90)}
    body = read_once("bearing", poses, settings, mount_x=0.2)["bearing"][0]
    world = read_once("bearing", poses, {**settings, "frame": "world"}, mount_x=0.2)["bearing"][0]
    assert abs(body[1] - (-0.3)) < 1e-12 and abs(world[1] - (theta - 0.3)) < 1e-12
    assert np.isnan(body[2]) and np.isnan(world[2])


def test_frame_world_wraps_and_keeps_the_body_frames_noise_and_gaps() -> None:
    poses = [(0, 0, 3.0), _at(3.1, 1.0), _at(-3.1, 1.5, 1.0), _at(2.0, 2.0)]
    settings = {"fov": 2 * math.pi, "noise": 0.05, "dropout": 0.3}
    body = read_many("bearing", poses, settings, count=200)["bearing"]
    world = read_many("bearing", poses, {**settings, "frame": "world"}, count=200)["bearing"]
    assert np.array_equal(np.isnan(body), np.isnan(world))  # the same draws, the same gaps
    seen = ~np.isnan(world)
    heading = np.array([p[2] for p in poses])[None, :, None]
    assert np.allclose(np.angle(np.exp(1j * (world - body - heading)))[seen], 0.0, atol=1e-12)
    assert (world[seen] > -math.pi).all() and (world[seen] <= math.pi).all()
    assert get_sensor("bearing").settings["frame"].default == "body"

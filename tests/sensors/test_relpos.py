"""The ``relpos`` sensor (relative position): p_j - p_i in the robot's frame or the world's,
the range gate on the distance between centres, noise per axis and per-pair dropout."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sensor_support import assert_fraction, assert_mean_and_spread, read_many, read_once, read_still

from fctl.registry.sensors import SensorSpec

# Robot 1 at (1, 1) heading north; robot 2 two metres north of it, robot 3 one metre west.
POSES = [(1, 1, math.pi / 2), (1, 3, 0.0), (0, 1, -2.0)]


def test_the_body_frame_has_x_ahead_and_y_to_the_left() -> None:
    got = read_once("relpos", POSES)
    assert np.allclose([got["dx"][0, 1], got["dy"][0, 1]], [2, 0], atol=1e-12)
    assert np.allclose([got["dx"][0, 2], got["dy"][0, 2]], [0, 1], atol=1e-12)


def test_the_world_frame_is_the_plain_difference_of_positions() -> None:
    got = read_once("relpos", POSES, {"frame": "world"})
    p = np.asarray(POSES)[:, :2]
    off = ~np.eye(3, dtype=bool)
    assert np.array_equal(got["dx"][off], (p[None, :, 0] - p[:, None, 0])[off])
    assert np.array_equal(got["dy"][off], (p[None, :, 1] - p[:, None, 1])[off])
    assert np.isnan(np.diag(got["dx"])).all() and np.isnan(np.diag(got["dy"])).all()


def test_each_robot_reads_in_its_own_frame_setting() -> None:
    spec = SensorSpec("mc", "relpos", {"frame": "world"}, ({"frame": "body"}, {}, {}))
    got = read_still(POSES, [spec])
    assert np.allclose([got["mc.dx"][0, 1], got["mc.dy"][0, 1]], [2, 0], atol=1e-9)  # body
    assert np.allclose([got["mc.dx"][2, 0], got["mc.dy"][2, 0]], [1, 0], atol=1e-9)  # world


def test_the_range_gate_is_exact_on_the_distance_between_centres() -> None:
    # A mount 0.3 m ahead changes nothing: relpos measures centres, not a sensor's view.
    eps = 1e-6
    poses = [(0, 0, 0), (2 - eps, 0, 0), (0, 2 + eps, 0), (-2 + eps, 0, 0)]
    dx = read_once("relpos", poses, {"range": 2.0}, mount_x=0.3)["dx"][0]
    assert abs(dx[1] - (2 - eps)) < 1e-12 and np.isnan(dx[2]) and abs(dx[3] - (-2 + eps)) < 1e-12


@pytest.mark.parametrize("frame", ["body", "world"])
def test_noise_is_zero_mean_with_the_stated_spread_on_each_axis(frame: str) -> None:
    truth = read_once("relpos", POSES, {"frame": frame})
    got = read_many("relpos", POSES, {"frame": frame, "noise": 0.04})
    off = ~np.eye(3, dtype=bool)
    for axis in ("dx", "dy"):
        assert_mean_and_spread((got[axis] - truth[axis])[:, off], 0.0, 0.04)
    # The two axes draw independent noise.
    ex, ey = ((got[a] - truth[a])[:, off].ravel() for a in ("dx", "dy"))
    assert abs(np.corrcoef(ex, ey)[0, 1]) < 5 / math.sqrt(len(ex))


def test_dropout_loses_both_axes_of_a_pair_at_its_rate() -> None:
    got = read_many("relpos", POSES, {"dropout": 0.25})
    off = ~np.eye(3, dtype=bool)
    assert_fraction(np.isnan(got["dx"][:, off]), 0.25)
    assert np.array_equal(np.isnan(got["dx"]), np.isnan(got["dy"]))
    assert np.array_equal(got["count"], (~np.isnan(got["dx"])).sum(axis=2))

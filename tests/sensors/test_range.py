"""The ``range`` sensor (range-only, UWB-like): distances from the mount within range, no field
of view, bias and noise statistics, per-pair dropout and the optional line of sight."""

from __future__ import annotations

import math

import numpy as np
from sensor_support import assert_fraction, assert_mean_and_spread, read_many, read_once, read_still

from fctl.registry.sensors import SensorSpec
from fctl.scenario.world import Box, World

# A box between (0, 0) and (2, 0), taller than any sensor: its upper near corner is (0.85, 0.3).
BOXED = World(name="boxed", boxes=(Box(center=(1.0, 0.0), size=(0.3, 0.6, 0.5)),))
UWB = "uwb"


def test_the_range_gate_is_exact_and_measured_from_the_mount() -> None:
    # Robot 1's mount is 0.1 m ahead of its centre, at (0.1, 0); range 2 m. Just inside and just
    # outside ahead and abeam; behind, (-1.95, 0) is 1.95 m from the centre but 2.05 m from the
    # mount, ahead (2.05, 0) the other way round.
    eps = 1e-6
    poses = [(0, 0, 0), (2.1 - eps, 0, 0), (0.1, 2 + eps, 0), (0.1, -2 + eps, 0), (-1.95, 0, 0), (2.05, 0.0, 0)]
    d = read_once("range", poses, {"range": 2.0}, mount_x=0.1)["d"][0]
    assert np.isnan(d[0])  # never itself
    assert abs(d[1] - (2 - eps)) < 1e-12 and np.isnan(d[2])
    assert abs(d[3] - (2 - eps)) < 1e-12  # no field of view: abeam and behind alike
    assert np.isnan(d[4]) and abs(d[5] - 1.95) < 1e-12


def test_noise_and_bias_have_the_stated_mean_and_spread() -> None:
    poses = [(0, 0, 0.3), (1.5, 0.4, 2.0), (-1.0, 1.2, -1.0)]
    truth = read_once("range", poses)["d"]
    got = read_many("range", poses, {"noise": 0.05, "bias": 0.02})["d"]
    off = ~np.eye(3, dtype=bool)
    assert_mean_and_spread((got - truth)[:, off], 0.02, 0.05)


def test_the_count_is_of_robots_measured() -> None:
    got = read_once("range", [(0, 0, 0), (1, 0, 0), (3, 0, 0)], {"range": 2.5})
    assert got["count"].tolist() == [1.0, 2.0, 1.0]


def test_dropout_loses_each_pair_at_its_rate() -> None:
    got = read_many("range", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], {"dropout": 0.3})
    off = ~np.eye(3, dtype=bool)
    assert_fraction(np.isnan(got["d"][:, off]), 0.3)
    assert np.array_equal(got["count"], (~np.isnan(got["d"])).sum(axis=2))


def test_dropout_changes_which_pairs_are_kept_never_their_numbers() -> None:
    poses = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    clean = read_many("range", poses, {"noise": 0.1}, count=50)["d"]
    lossy = read_many("range", poses, {"noise": 0.1, "dropout": 0.5}, count=50)["d"]
    kept = ~np.isnan(lossy)
    assert 0 < kept.sum() < (~np.isnan(clean)).sum()
    assert np.array_equal(lossy[kept], clean[kept])


def test_line_of_sight_off_ranges_through_a_box_on_it_does_not() -> None:
    poses = [(0, 0, 0), (2, 0, 0), (0, 2, 0)]
    through = read_still(poses, [SensorSpec(UWB, "range")], BOXED)[f"{UWB}.d"]
    blocked = read_still(poses, [SensorSpec(UWB, "range", {"line_of_sight": True})], BOXED)[f"{UWB}.d"]
    assert abs(through[0, 1] - 2.0) < 1e-9 and abs(through[1, 0] - 2.0) < 1e-9
    assert np.isnan(blocked[0, 1]) and np.isnan(blocked[1, 0])
    # The pairs the box does not hide are measured alike.
    clear = ~np.isnan(blocked)
    assert clear.sum() == 4 and np.array_equal(blocked[clear], through[clear])


def test_the_line_of_sight_gate_sits_at_the_box_corner() -> None:
    # The sight line from (0, 0) to (2, y) clears the corner (0.85, 0.3) for y > 0.3 / 0.425
    # = 0.706; the backend's collision margin blurs that by about 2 mm.
    spec = [SensorSpec(UWB, "range", {"line_of_sight": True})]
    below = read_still([(0, 0, 0), (2, 0.69, 0)], spec, BOXED)[f"{UWB}.d"]
    above = read_still([(0, 0, 0), (2, 0.73, 0)], spec, BOXED)[f"{UWB}.d"]
    assert np.isnan(below[0, 1])
    assert abs(above[0, 1] - math.hypot(2, 0.73)) < 1e-9


def test_a_robot_in_between_hides_the_one_behind_it() -> None:
    poses = [(0, 0, 0), (1, 0, 0), (2, 0, 0)]
    d = read_still(poses, [SensorSpec(UWB, "range", {"line_of_sight": True})])[f"{UWB}.d"]
    assert np.isnan(d[0, 2]) and np.isnan(d[2, 0])
    assert abs(d[0, 1] - 1.0) < 1e-9 and abs(d[1, 2] - 1.0) < 1e-9

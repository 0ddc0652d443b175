"""The measures of a run, against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fctl.results import closest_pair, min_robot_distance, pair_distances, position_error


def test_position_error_is_the_distance_between_target_and_set_point() -> None:
    # Target 1 m ahead, set-point 1 m to the left: the two points are sqrt(2) apart.
    err = position_error(np.array([1.0]), np.array([0.0]), np.array([1.0]), np.array([math.pi / 2]))
    assert err[0] == pytest.approx(math.sqrt(2.0), abs=1e-15)
    assert position_error(np.array(0.8), np.array(0.3), np.array(0.8), np.array(0.3)) == 0.0


def test_pair_distances_leave_out_a_robot_and_itself() -> None:
    dist = pair_distances(np.array([0.0, 3.0, 0.0]), np.array([0.0, 0.0, 4.0]))
    assert dist.shape == (3, 3) and np.all(np.isinf(np.diag(dist)))
    assert dist[0, 1] == 3.0 and dist[0, 2] == 4.0 and dist[1, 2] == 5.0 and dist[2, 1] == 5.0


def test_min_robot_distance_counts_only_robots_with_a_row_and_the_asked_robot() -> None:
    # Tick 0: robots 1, 2 at 3 m, robot 3 absent (its NaN must not count). Tick 1: 1 and 3 at 1 m.
    x = np.array([[0.0, 3.0, np.nan], [0.0, 9.0, 1.0]])
    y = np.zeros((2, 3))
    present = np.array([[True, True, False], [True, True, True]])
    robots = np.array([1, 2, 3])
    assert min_robot_distance(x, y, present, robots) == 1.0
    assert min_robot_distance(x, y, present, robots, robot=2) == 3.0
    assert min_robot_distance(x[:1], y[:1], present[:1], robots, robot=3) is None
    assert min_robot_distance(x[:, :1], y[:, :1], present[:, :1], robots[:1]) is None


def test_closest_pair_names_the_robots_and_the_time() -> None:
    t = np.array([0.0, 0.5])
    x = np.array([[0.0, 2.0, 5.0], [0.0, 4.0, 4.5]])
    y = np.zeros((2, 3))
    assert closest_pair(t, np.array([1, 2, 7]), x, y) == (0.5, 2, 7, 0.5)

"""The ``position`` sensor (GPS-like): own position with noise on each axis, the optional
heading, and dropout that holds the last reading."""

from __future__ import annotations

import math

import numpy as np
from sensor_support import assert_fraction, assert_mean_and_spread, read_many, read_once

from fctl.geometry import wrap

POSES = [(1.0, -2.0, 0.3), (-0.5, 0.7, 3.1), (4.0, 4.0, -3.1)]


def test_without_noise_it_reads_the_true_position_and_no_heading() -> None:
    got = read_once("position", POSES)
    p = np.asarray(POSES)
    assert np.array_equal(got["x"], p[:, 0]) and np.array_equal(got["y"], p[:, 1])
    assert np.isnan(got["theta"]).all() and got["fresh"].all()


def test_noise_is_zero_mean_with_the_stated_spread_on_each_axis() -> None:
    got = read_many("position", POSES, {"noise": 0.05})
    p = np.asarray(POSES)
    assert_mean_and_spread(got["x"] - p[:, 0], 0.0, 0.05)
    assert_mean_and_spread(got["y"] - p[:, 1], 0.0, 0.05)


def test_the_heading_has_its_own_noise_and_is_wrapped() -> None:
    got = read_many("position", POSES, {"heading": True, "noise_theta": 0.02})
    theta = got["theta"]
    assert (theta > -math.pi).all() and (theta <= math.pi).all()
    # Robots 2 and 3 head near +-pi: their noisy headings wrap across it, the errors do not.
    assert (theta[:, 1] < 0).any() and (theta[:, 2] > 0).any()
    assert_mean_and_spread(wrap(theta - np.asarray(POSES)[:, 2]), 0.0, 0.02)


def test_dropout_holds_the_last_reading_and_clears_fresh() -> None:
    got = read_many("position", POSES, {"dropout": 0.3, "noise": 0.1})
    assert_fraction(~got["fresh"], 0.3)
    # read_many hands each sample a NaN previous reading: a lost sample holds exactly that.
    assert np.isnan(got["x"][~got["fresh"]]).all() and not np.isnan(got["x"][got["fresh"]]).any()
    previous = {"x": np.array([7.0, 8.0, 9.0]), "y": np.zeros(3), "theta": np.zeros(3), "fresh": np.ones(3, bool)}
    held = read_once("position", POSES, {"dropout": 1.0}, previous=previous)
    assert held["x"].tolist() == [7.0, 8.0, 9.0] and not held["fresh"].any()

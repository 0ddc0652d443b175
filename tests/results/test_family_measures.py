"""The families' measures (fctl.results.families) on trajectories with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fctl.graph.theory import desired_positions, laplacian_modes
from fctl.results.families import (
    bearing_error,
    centroid_drift,
    displacement_error,
    distance_error,
    link_rms,
    mode_norms,
    robot_norms,
    scale,
    scale_change,
    team_norm,
)
from fctl.scenario.links import Link, Links

SQUARE = Links(
    (Link(0, 1), Link(1, 2), Link(2, 3), Link(3, 0)),
    ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)),
)
C = np.array(SQUARE.shape)


def test_a_translated_shape_has_no_displacement_error() -> None:
    p = (C + np.array([3.0, -2.0]))[None]
    assert np.max(np.abs(displacement_error(p, C))) < 1e-15


def test_one_robot_off_by_a_shares_the_error_with_the_mean() -> None:
    p = C.copy()
    p[2] += [0.4, 0.0]
    e = displacement_error(p[None], C)
    # Robot 3 is 0.4 off, the mean offset is 0.1: robot 3's error 0.3, the others' 0.1.
    assert robot_norms(e)[0] == pytest.approx([0.1, 0.1, 0.3, 0.1])
    assert team_norm(e)[0] == pytest.approx(math.sqrt(3 * 0.01 + 0.09))


def test_an_error_along_one_eigenvector_shows_in_that_mode_alone() -> None:
    modes = laplacian_modes(SQUARE, 4)
    assert [round(m.eigenvalue, 12) for m in modes] == [0.0, 2.0, 4.0]
    t = np.linspace(0.0, 2.0, 21)
    v = modes[2].basis[:, 0]  # eigenvalue 4: the alternating pattern
    e = 0.3 * np.exp(-1.7 * t)[:, None, None] * np.stack([v, -v], axis=1)[None]
    norms = mode_norms(displacement_error(C + e, C), modes)
    assert norms[:, 2] == pytest.approx(0.3 * math.sqrt(2) * np.exp(-1.7 * t))
    assert np.max(norms[:, :2]) < 1e-15
    assert -np.polyfit(t, np.log(norms[:, 2]), 1)[0] == pytest.approx(1.7, rel=1e-12)


def test_the_distance_error_is_signed_per_link() -> None:
    p = C.copy()
    p[1] = [1.5, 0.0]  # link 1-2 is 0.5 too long, link 2-3 sqrt(1.25) - 1
    err = distance_error(p[None], SQUARE)[0]
    assert err == pytest.approx([0.5, math.sqrt(1.25) - 1.0, 0.0, 0.0])
    assert link_rms(err[None])[0] == pytest.approx(math.sqrt((0.25 + (math.sqrt(1.25) - 1) ** 2) / 4))


def test_the_bearing_error_is_the_chord_between_unit_vectors() -> None:
    p = C.copy()
    p[1] = [math.cos(0.2), math.sin(0.2)]  # link 1-2 turned by 0.2 rad
    assert bearing_error(p[None], SQUARE)[0, 0] == pytest.approx(2 * math.sin(0.1))
    assert bearing_error(C[None], SQUARE)[0] == pytest.approx([0.0] * 4, abs=1e-15)


def test_a_dilation_about_the_centroid_changes_the_scale_and_not_the_centroid() -> None:
    factors = np.array([1.0, 1.5, 2.0])
    centre = C.mean(axis=0)
    p = centre + factors[:, None, None] * (C - centre)[None]
    s0 = math.sqrt(0.5)  # each corner is sqrt(0.5) from the centre
    assert scale(p) == pytest.approx(s0 * factors)
    assert scale_change(p) == pytest.approx(s0 * (factors - 1.0))
    assert centroid_drift(p) == pytest.approx([0.0, 0.0, 0.0], abs=1e-15)
    assert centroid_drift(p + np.array([0.0, 0.0, 0.3])[:, None, None] * [1.0, 0.0])[-1] == pytest.approx(0.3)


def test_the_desired_positions_of_the_square_are_its_shape_less_the_mean() -> None:
    assert desired_positions(SQUARE, 4) == pytest.approx(C - C.mean(axis=0))

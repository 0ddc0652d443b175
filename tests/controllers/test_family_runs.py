"""The formation families' theorems on whole runs (``fctl.simulate``), on leaderless teams of
omni robots: consensus contracts every Laplacian mode by exactly 1 - k lambda dt a tick (the
zero-order-hold rate, told apart from the continuous exp(-k lambda dt)), the distance gradient
reaches a rigid triangle's distances, the bearing law a braced square's bearings with its
centroid fixed and its scale growing by exactly the mean squared step (what the sampled law
does to the continuous invariant); each also converges in physics integration. On
differential-drive robots through the off-axis point, consensus brings the centres near the
formation without an exponential rate and leaves the off-axis points off it (measured below)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from family_support import DT, distances, polygon, positions, ring, scattered, team

import fctl
from fctl.scenario import named_profile
from fctl.scenario.links import Link, Links

K = 0.5
RING = ring(6)
HEXAGON = polygon(6)
TRIANGLE = ((0.0, 0.0), (1.0, 0.0), (0.5, math.sqrt(3) / 2))
TRIANGLE_LINKS = [(0, 1), (1, 2), (2, 0)]
SQUARE = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))
BRACED = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)]


def _consensus_error(p: np.ndarray, shape: tuple[tuple[float, float], ...]) -> np.ndarray:
    """e = p - c - mean(p - c), (T, N, 2)."""
    e = p - np.asarray(shape)
    return e - e.mean(axis=1, keepdims=True)


def _centred_error(p: np.ndarray, shape: tuple[tuple[float, float], ...]) -> np.ndarray:
    """The largest |e_i| of each tick."""
    return np.linalg.norm(_consensus_error(p, shape), axis=-1).max(axis=-1)  # type: ignore[no-any-return]


def _bearing_error(p: np.ndarray) -> np.ndarray:
    a, b = np.array(BRACED).T
    g = p[:, b] - p[:, a]
    g_star = np.asarray(SQUARE)[b] - np.asarray(SQUARE)[a]
    unit = g / np.linalg.norm(g, axis=-1, keepdims=True)
    return np.linalg.norm(unit - g_star / np.linalg.norm(g_star, axis=-1, keepdims=True), axis=-1).max(axis=-1)  # type: ignore[no-any-return]


def test_consensus_contracts_every_laplacian_mode_by_the_sampled_rate_each_tick() -> None:
    p = positions(team("consensus", scattered(HEXAGON, 0.5, 3), RING, HEXAGON, k=K, duration=4.0))
    lam, modes = np.linalg.eigh(Links(tuple(Link(a, b) for a, b in RING), HEXAGON).laplacian(6))
    along = np.einsum("nm,tnd->tmd", modes, _consensus_error(p, HEXAGON))  # (T, mode, axis)
    assert np.abs(along[:, 0]).max() < 1e-12  # the mean is taken out: no error along 1
    for m in range(1, 6):
        sampled, continuous = 1 - K * lam[m] * DT, math.exp(-K * lam[m] * DT)
        ratio = along[1:, m] / along[:-1, m]
        # Every tick, both axes, every mode (lambda = 1, 1, 3, 3, 4): the sampled factor to
        # 1e-9 while the component is above 1e-6 of its start, 3e-4 to 5e-3 from the continuous.
        big = np.abs(along[:-1, m]) > 1e-6 * np.abs(along[0, m])
        assert big[:40].all()
        assert np.abs(ratio[big] - sampled).max() < 1e-9, lam[m]
        assert abs(sampled - continuous) > 2.5e-4


@pytest.mark.parametrize("dynamics,tol", [("kinematic", 1e-7), ("physics", 1e-6)])
def test_distance_gradient_reaches_the_rigid_triangles_distances(dynamics: str, tol: float) -> None:
    p = positions(team("distance", scattered(TRIANGLE, 0.2, 1), TRIANGLE_LINKS, TRIANGLE, k=K, dynamics=dynamics, duration=10.0))
    err = np.abs(distances(p, TRIANGLE_LINKS) - 1.0).max(axis=-1)
    # Measured: 0.20 at the start, 6e-5 at 5 s, 2.4e-8 at 10 s in both integrations.
    assert err[0] > 0.1 and err[-1] < tol
    assert err[len(err) // 2] < 1e-3


def test_bearing_law_reaches_the_braced_squares_bearings_centroid_fixed_scale_growing_by_the_mean_squared_step() -> None:
    p = positions(team("bearing", scattered(SQUARE, 0.2, 2), BRACED, SQUARE, k=K, duration=20.0))
    err = _bearing_error(p)
    assert err[0] > 0.2 and err[-1] < 1e-8  # measured 0.24 -> 4.4e-9
    centroid = p.mean(axis=1)
    assert np.abs(centroid - centroid[0]).max() < 1e-9  # measured 3e-16
    # Zero-order hold: s^2 (mean squared distance to the centroid) grows each tick by exactly
    # the mean |p_i(k+1) - p_i(k)|^2, because sum_i (p_i - centroid) . u_i = 0 (each link's
    # term is orthogonal to its measured bearing); the continuous law keeps s constant.
    s2 = ((p - centroid[:, None]) ** 2).sum(axis=-1).mean(axis=-1)
    step2 = (np.diff(p, axis=0) ** 2).sum(axis=-1).mean(axis=-1)
    assert np.abs(np.diff(s2) - step2).max() < 1e-14
    assert s2[-1] - s2[0] > 1e-4  # measured scale 0.65047 -> 0.65075


def test_bearing_law_converges_in_physics_too() -> None:
    p = positions(team("bearing", scattered(SQUARE, 0.2, 2), BRACED, SQUARE, k=K, dynamics="physics", duration=20.0))
    err = _bearing_error(p)
    assert err[0] > 0.2 and err[-1] < 1e-7  # measured 3.4e-9
    centroid = p.mean(axis=1)
    assert np.abs(centroid - centroid[0]).max() < 1e-3  # measured 4e-5: the bases track with lag


def test_consensus_converges_in_physics_too() -> None:
    p = positions(team("consensus", scattered(HEXAGON, 0.5, 3), RING, HEXAGON, k=K, dynamics="physics", duration=20.0))
    err = _centred_error(p, HEXAGON)
    assert err[0] > 0.3 and err[-1] < 2e-5  # measured 0.52 -> 8.5e-6
    # From 5 s on the slowest mode (k lambda_2 = 0.5) dominates: the error's log slope is the
    # sampled rate ln(1 - k lambda_2 dt) / dt = -0.50636 to 1e-3 (measured -0.50651), not the
    # continuous -0.5.
    slope = (math.log(err[-1]) - math.log(err[int(5 / DT)])) / 15.0
    assert abs(slope - math.log(1 - K * DT) / DT) < 1e-3 and abs(slope + K) > 5e-3


def test_consensus_on_differential_drives_brings_the_centres_near_the_formation_but_not_the_off_axis_points() -> None:
    # relpos measures the centres (axle midpoints); the drive realises the law's velocity at
    # its off-axis point 0.1 m ahead, whose heading the law does not control. At u = 0 the
    # centres are in formation whatever the headings, so the off-axis points end about
    # 0.1 m x the heading differences off it; near it a centre's sideways error only decays
    # through its heading turning, slowly: no exponential rate (measured, kinematic,
    # diffdrive profile: 0.52 at 0 s, 5.0e-3 at 20 s, 4.9e-3 at 40 s; 0.11 m for the points).
    poses = np.asarray(fctl.simulate(team("consensus", scattered(HEXAGON, 0.5, 3), RING, HEXAGON, k=K, robot=named_profile("diffdrive"), duration=40.0)).poses)
    centres, heading = poses[..., :2], poses[..., 2]
    err = _centred_error(centres, HEXAGON)
    at20, at40 = err[int(20 / DT)], err[-1]
    assert err[0] > 0.5 and at20 < 1e-2 and at40 < 1e-2
    assert at40 > 0.1 * at20  # an exponential at k lambda_2 = 0.5 would give e^-10
    points = centres + 0.1 * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
    assert _centred_error(points, HEXAGON)[-1] > 0.05


"""Bounds (5) and (6): serial tracking with a constant measurement bias, chain of 4.

The law drives the *measured* state to the set-point (docs/paper-notes.md). With a bearing bias
delta the true bearing settles at beta0 - delta at distance d0: the follower sits on the circle
of radius d0 about its target, turned by delta, and its position error has norm
2 d0 |sin(delta/2)|, each component within that (bound (5) with d_i = d0). With a distance bias
delta the true distance settles at d0 - delta on the right bearing: error |delta| (bound (6)).

"Position error" is the true body-frame error of each follower with respect to its own target,
(d cos beta - d0 cos beta0, d sin beta - d0 sin beta0), from the true poses. Straight leader
(for a turning one gamma does not vanish and the steady state differs), kinematic, 20 Hz.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from theory_support import chain_poses

import fctl
from fctl.geometry import body_frame_error

D0 = 0.8
K = 0.5
DURATION = 60.0
# After 60 s the biased steady state is reached to within 0.35 mm by follower 4, whose gamma
# (which relaxes at about v/d0 down a chain) is the slowest; 1 mm leaves margin.
TOLERANCE = 1e-3


def _run(make_scenario, beta0, **bias):
    rel = [(1.0, beta0 + 0.3, 0.1), (0.9, beta0 - 0.2, -0.1), (0.7, beta0, 0.1)]
    sc = make_scenario(
        chain_poses(rel),
        {"serial": {"k": K, "d0": D0, "beta0": beta0}},
        reference=(0.1, 0.0),
        duration=DURATION,
        neighbour=bias,
    )
    r = fctl.simulate(sc)
    ex, ey = body_frame_error(r.d[:, 1:], r.beta[:, 1:], D0, beta0)
    return r, ex, ey


def _check_bound(r, ex, ey, bound):
    steady = r.t >= DURATION - 10.0
    norm = np.hypot(ex[steady], ey[steady])
    np.testing.assert_allclose(norm, bound, atol=TOLERANCE)
    assert np.all(np.abs(ex[steady]) <= bound + TOLERANCE)
    assert np.all(np.abs(ey[steady]) <= bound + TOLERANCE)


@pytest.mark.parametrize(
    ("beta0", "delta"),
    [(0.0, 0.1), (0.5, -0.2), (-0.4, 0.3)],
    ids=["behind+0.1", "sloped-0.2", "negative+0.3"],
)
def test_bearing_bias_leaves_the_error_of_bound_5(make_scenario, beta0, delta):
    r, ex, ey = _run(make_scenario, beta0, bias_beta=delta)
    _check_bound(r, ex, ey, 2.0 * D0 * abs(math.sin(delta / 2.0)))
    # Where it settles: measured bearing on the set-point, the true one delta off it.
    np.testing.assert_allclose(r.beta_meas[-1, 1:], beta0, atol=1e-3)
    np.testing.assert_allclose(r.beta[-1, 1:], beta0 - delta, atol=1e-3)
    np.testing.assert_allclose(r.d[-1, 1:], D0, atol=TOLERANCE)


@pytest.mark.parametrize(
    ("beta0", "delta"), [(0.0, 0.1), (0.5, -0.15)], ids=["behind+0.1", "sloped-0.15"]
)
def test_distance_bias_leaves_the_error_of_bound_6(make_scenario, beta0, delta):
    r, ex, ey = _run(make_scenario, beta0, bias_d=delta)
    _check_bound(r, ex, ey, abs(delta))
    np.testing.assert_allclose(r.d_meas[-1, 1:], D0, atol=TOLERANCE)
    np.testing.assert_allclose(r.d[-1, 1:], D0 - delta, atol=TOLERANCE)
    np.testing.assert_allclose(r.beta[-1, 1:], beta0, atol=1e-3)

"""Proposition 3 (obstacle avoidance, eq. (11)): one robot in front of a long straight wall.

The wall runs along the x axis (y = 0, 60 m long); the robot starts 0.6 m from its centre line.
With fctl's alpha (docs/paper-notes.md: the contour's tangent has the obstacle on its left, so
theta0 = pi here), facing the wall is phi = -pi/2 (alpha = pi/2, unstable) and facing away is
phi = +pi/2 (alpha = 3 pi/2, stable).

How a single robot runs only the avoid term: as robot 2 of a 2-robot team whose leader is parked
25 m away (reference v = omega = 0) and in sight, the mode having only the avoid term, so eq. (12)
gives it weight 1 (``follower``); or as a lone leader with ``leader_avoids`` and alpha_s = 1, its
reference being (0, 0) (``leader``). Both paths must behave the same. The obstacle sensor: 72
rays over 355 degrees, 3 m range, at the control rate (20 Hz); beyond 3 m the wall is out of
sight and the robot stops (nothing left to do), so runs last 20-25 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fctl
from fctl.scenario.world import Wall, World

K1 = 0.1
K2 = 0.5
Y0 = 0.6
FACING = -math.pi / 2
AWAY = math.pi / 2
OBSTACLE = {"rays": 72, "fov": math.radians(355.0), "range": 3.0}


def _run(make_scenario, heading, as_="follower", duration=25.0, noise=0.0):
    wall = World(
        name="long-wall", walls=(Wall(start=(-30.0, 0.0), end=(30.0, 0.0), thickness=0.1),)
    )
    common = dict(
        world=wall,
        reference=(0.0, 0.0),
        duration=duration,
        obstacle={**OBSTACLE, "noise": noise},
        seed=3,
    )
    terms = {"avoid": {"k1": K1, "k2": K2}}
    if as_ == "follower":
        sc = make_scenario([(25.0, 5.0, 0.0), (0.0, Y0, heading)], terms, **common)
        i = 1
    else:
        sc = make_scenario([(0.0, Y0, heading)], terms, leader_avoids=True, alpha_s=1.0, **common)
        i = 0
    r = fctl.simulate(sc)
    if as_ == "follower":
        assert not r.lost[:, 1].any()  # the parked leader stays in sight: no lost-target slow-down
    return r, np.unwrap(r.poses[:, i, 2]), r.poses[:, i, 1]


@pytest.mark.parametrize(
    ("offset", "as_"),
    [(0.1, "follower"), (-0.1, "follower"), (0.02, "follower"), (0.1, "leader")],
    ids=["+0.1-follower", "-0.1-follower", "+0.02-follower", "+0.1-leader"],
)
def test_leaves_the_unstable_heading_and_settles_facing_away(make_scenario, offset, as_):
    r, theta, y = _run(make_scenario, FACING + offset, as_)
    # It turns the way it was pushed, by a half turn: counter-clockwise from +offset.
    turned = theta - theta[0]
    assert np.sign(turned[-1]) == np.sign(offset)
    # Linearised, phi' = -k2 cos(alpha) has slope +k2 at the unstable heading and -k2 at the stable
    # one. Fitted where the heading error is below 0.3 rad: leaving at +k2 and settling at -k2,
    # within 5 % (measured 0.491 and 0.506 for k2 = 0.5).
    leave = np.abs(theta - FACING)
    near = np.arange(len(r.t)) < np.argmax(leave >= 0.3)
    assert np.polyfit(r.t[near], np.log(leave[near]), 1)[0] == pytest.approx(K2, rel=0.05)
    final = FACING + math.copysign(math.pi, offset)
    settle = np.abs(theta - final)
    # (while the wall is within 2.5 m: near the sensor's range the few far hits blur theta0)
    in_sight = y < 2.5
    window = (settle < 0.3) & (settle > 1e-3) & in_sight
    assert np.polyfit(r.t[window], np.log(settle[window]), 1)[0] == pytest.approx(-K2, rel=0.05)
    # Settled facing away: within 5 mrad when the wall is 2.5 m behind (measured at most 1.3 mrad).
    assert settle[np.argmin(in_sight)] < 5e-3
    # Repulsive: the distance to the wall never drops below the start (it dips by 1 mm per tick
    # at most while the robot turns past parallel) and grows by more than 1.9 m.
    assert y.min() >= Y0 - 1e-9
    assert y[-1] > Y0 + 1.9
    assert r.summary["collisions"] == 0


def test_started_facing_away_it_stays_and_drives_off(make_scenario):
    r, theta, y = _run(make_scenario, AWAY, duration=20.0)
    assert np.abs(theta - AWAY).max() < 1e-6
    # v = k1 at the stable heading: straight out, 0.1 m/s.
    np.testing.assert_allclose(y, Y0 + K1 * r.t, atol=1e-6)


def test_exactly_on_the_unstable_heading_it_stays_without_noise_and_leaves_with_it(make_scenario):
    # Noiseless and symmetric, alpha = pi/2 exactly: omega = 0 and v = k1 cos(pi) = -k1, the robot
    # backs straight away from the wall still facing it. 5 mm of range noise breaks the symmetry
    # and the instability takes over (the paper's remark after Proposition 3).
    r, theta, y = _run(make_scenario, FACING, duration=20.0)
    assert np.abs(theta - FACING).max() < 1e-6
    np.testing.assert_allclose(y, Y0 + K1 * r.t, atol=1e-6)
    r, theta, y = _run(make_scenario, FACING, duration=25.0, noise=0.005)
    assert np.abs(theta - FACING).max() > math.pi / 2
    assert y[-1] > Y0 + 1.4

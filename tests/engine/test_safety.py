"""Pair finding for collision checks: the grid agrees with brute force."""

import numpy as np
import pytest

from fctl.engine import safety


@pytest.mark.parametrize("n", [300, 1000], ids=lambda n: f"n={n}")
def test_grid_pairs_match_brute_force(n):
    rng = np.random.default_rng(n)
    xy = rng.uniform(0, 25, (n, 2))
    i, j, d = safety.close_pairs(xy, 1.0)
    got = set(zip(i.tolist(), j.tolist(), strict=True))
    diff = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    a, b = np.nonzero(np.triu(diff < 1.0, k=1))
    assert got == set(zip(a.tolist(), b.tolist(), strict=True))
    np.testing.assert_allclose(d, diff[i, j])


def test_culled_clearances_keep_the_exact_minimum_and_every_contact():
    from fctl.scenario.world import Box, Cylinder, Wall, World

    world = World(
        name="w",
        walls=(Wall((0.0, 5.0), (10.0, 6.0), 0.2, 0.5),),
        boxes=(Box((3.0, -2.0), (1.0, 2.0, 0.5), 0.4),),
        cylinders=(Cylinder((-4.0, 1.0), 0.5),),
    )
    rng = np.random.default_rng(0)
    n = 300
    monitor = safety.SafetyMonitor(world, 0.128, n)
    events = []
    start = rng.uniform(-10, 15, (n, 2))
    true_min = np.inf
    touching = np.zeros(n, bool)
    expected_contacts = 0
    for k in range(30):
        xy = start + 0.3 * k * rng.standard_normal((n, 2))
        poses = np.column_stack([xy, np.zeros(n)])
        monitor.check(k * 0.05, poses, events.append)
        exact = world.signed_distance(xy) - 0.128
        true_min = min(true_min, exact.min())
        expected_contacts += int((exact < 0)[~touching].sum())
        touching = exact < 0
    assert monitor.min_obstacle_distance == true_min
    assert sum(e["with"] == "obstacle" for e in events) == expected_contacts > 0

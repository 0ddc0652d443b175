"""Pair finding for collision checks: the grid agrees with brute force."""

import numpy as np
import pytest

from fctl.sim import safety


@pytest.mark.parametrize("n", [300, 1000], ids=lambda n: f"n={n}")
def test_grid_pairs_match_brute_force(n):
    rng = np.random.default_rng(n)
    xy = rng.uniform(0, 25, (n, 2))
    i, j, d = safety.close_pairs(xy, 1.0)
    got = set(zip(i.tolist(), j.tolist()))
    diff = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    a, b = np.nonzero(np.triu(diff < 1.0, k=1))
    assert got == set(zip(a.tolist(), b.tolist()))
    np.testing.assert_allclose(d, diff[i, j])

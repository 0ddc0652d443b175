"""The neighbour sensor's limits: field of view, range, occlusion.

A target outside the field of view, beyond the range or behind an obstacle is reported lost
(``Results.lost``) and not measured: ``d_meas``/``beta_meas`` hold the last estimate (zero before
the first sighting). Once visible again it is measured again, exactly (no noise here).

The observer is robot 2, parked at the origin facing +x: its mode has only an avoid term and no
obstacle sensor, so it has nothing to do and stays put whatever it measures. The leader drives
past it at 0.2 m/s along a straight line, so its visibility can be predicted from geometry.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fctl
from fctl.scenario.world import Box, World

SPEED = 0.2
DURATION = 30.0
RAY_START = 0.128 + 0.005  # the line-of-sight ray starts at the observer's edge (radius + margin)
BOX = Box(center=(1.5, 0.0), size=(0.4, 0.4, 0.5))


def _segment_hits_box(start: np.ndarray, end: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Liang-Barsky: does the segment start -> end cross the axis-aligned rectangle [lo, hi]?"""
    t0, t1 = 0.0, 1.0
    delta = end - start
    for axis in range(2):
        if abs(delta[axis]) < 1e-15:
            if not lo[axis] <= start[axis] <= hi[axis]:
                return False
            continue
        a = (lo[axis] - start[axis]) / delta[axis]
        b = (hi[axis] - start[axis]) / delta[axis]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
        if t0 > t1:
            return False
    return True


def _fov_visible(xy):
    return np.abs(np.arctan2(xy[:, 1], xy[:, 0])) <= math.radians(45.0)


def _range_visible(xy):
    return np.hypot(xy[:, 0], xy[:, 1]) <= 2.0


def _los_visible(xy):
    lo = np.array(BOX.center) - 0.2
    hi = np.array(BOX.center) + 0.2
    out = []
    for p in xy:
        start = p / np.linalg.norm(p) * RAY_START
        out.append(not _segment_hits_box(start, p, lo, hi))
    return np.array(out)


CASES = {
    # leader's start (x, y), sensor settings, world, visibility predicted from the leader's position
    "field-of-view": ((2.0, -3.0), {"fov": math.radians(90.0)}, None, _fov_visible),
    "range": ((1.0, -3.0), {"range": 2.0}, None, _range_visible),
    "occluded-by-box": ((3.0, -3.0), {}, World(name="box", boxes=(BOX,)), _los_visible),
}


@pytest.mark.parametrize("case", list(CASES))
def test_target_out_of_sight_is_lost_held_and_found_again(make_scenario, case):
    (x0, y0), sensor, world, predict = CASES[case]
    sc = make_scenario(
        [(x0, y0, math.pi / 2), (0.0, 0.0, 0.0)],
        {"avoid": {}},
        reference=(SPEED, 0.0),
        duration=DURATION,
        neighbour=sensor,
        world=world,
    )
    r = fctl.simulate(sc)
    assert np.abs(r.poses[:, 1] - r.poses[0, 1]).max() == 0.0  # the observer never moved
    visible = predict(r.poses[:, 0, :2])
    lost = r.lost[:, 1]
    # The sample of tick k is taken at the poses of tick k: lost is exactly "not visible",
    # except at a tick whose prediction sits on the threshold (none here, checked by equality).
    np.testing.assert_array_equal(lost, ~visible)
    # Each case has a visible spell and a lost spell after one: found, lost (or lost, found, lost).
    changes = np.flatnonzero(np.diff(lost.astype(int)))
    assert len(changes) >= 2
    # Measured exactly while visible ...
    np.testing.assert_allclose(r.d_meas[visible, 1], r.d[visible, 1], atol=1e-12)
    np.testing.assert_allclose(r.beta_meas[visible, 1], r.beta[visible, 1], atol=1e-12)
    # ... never while lost: the last estimate is held (zero before the first sighting).
    for k in np.flatnonzero(lost):
        held = r.d_meas[k - 1, 1] if k > 0 else 0.0
        assert r.d_meas[k, 1] == held
        assert r.beta_meas[k, 1] == (r.beta_meas[k - 1, 1] if k > 0 else 0.0)
    # The events tell the same story (the first tick's "lost" of a never-seen target included).
    kinds = [(e["kind"], e["t"]) for e in r.events if e["kind"] in ("target_lost", "target_found")]
    expected = [("target_lost" if lost[k + 1] else "target_found", r.t[k + 1]) for k in changes]
    if lost[0]:
        expected.insert(0, ("target_lost", 0.0))
    assert [k for k, _ in kinds] == [k for k, _ in expected]
    np.testing.assert_allclose([t for _, t in kinds], [t for _, t in expected], atol=1e-9)
    assert r.summary["lost_count"] == sum(1 for k, _ in expected if k == "target_lost")

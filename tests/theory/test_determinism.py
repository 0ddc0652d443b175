"""Same scenario and seed, same run, bit for bit; another seed, another run (noise on).

The scenario exercises everything that consumes randomness or depends on order: noisy neighbour
and obstacle sensors with dropouts, a blended mode (serial + parallel + avoid), obstacles in
sight, both dynamics modes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from theory_support import RESULT_ARRAYS

import fctl
from fctl.scenario.spec import SensorFaults
from fctl.scenario.world import Box, Wall, World

ARRAYS = RESULT_ARRAYS


def _scenario(make_scenario, dynamics, seed):
    world = World(
        name="determinism",
        walls=(Wall(start=(-2.0, -1.2), end=(8.0, -1.2)),),
        boxes=(Box(center=(2.5, 0.9), size=(0.4, 0.4, 0.5), yaw=0.3),),
    )
    return make_scenario(
        [(0.0, 0.0, 0.0), (-0.8, -0.1, 0.05), (-1.6, 0.1, -0.05), (-2.4, 0.0, 0.0)],
        {"serial": {"k": 0.5}, "parallel": {}, "avoid": {}},
        reference=(0.2, 0.02),
        dynamics=dynamics,
        duration=10.0,
        world=world,
        seed=seed,
        # Robots steered by noisy sensors touch here; the leader's motion is compared across
        # seeds, so contacts must not stop it (the kinematic default): only logged, as before.
        collisions="log",
        neighbour={
            "noise_d": 0.01,
            "noise_beta": 0.01,
            "noise_gamma": 0.01,
            "fov": math.radians(240.0),
            "range": 3.0,
            "faults": SensorFaults(dropout=0.05),
        },
        obstacle={
            "rays": 16,
            "fov": math.pi,
            "range": 1.5,
            "noise": 0.01,
            "faults": SensorFaults(dropout=0.05),
        },
        alpha_s=0.5,
        beta_a=0.7,
    )


@pytest.fixture(scope="module")
def seed7(make_scenario):
    return {
        dyn: fctl.simulate(_scenario(make_scenario, dyn, seed=7))
        for dyn in ("kinematic", "physics")
    }


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_same_seed_same_run_bit_for_bit(make_scenario, seed7, dynamics):
    a = seed7[dynamics]
    # The run really draws noise and sees obstacles and dropouts.
    assert a.summary["lost_count"] > 0 and np.isfinite(a.summary["min_obstacle_distance"])
    b = fctl.simulate(_scenario(make_scenario, dynamics, seed=7))
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.events == b.events
    drop = ("wall_time",)
    assert {k: v for k, v in a.summary.items() if k not in drop} == {
        k: v for k, v in b.summary.items() if k not in drop
    }


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_another_seed_another_run(make_scenario, seed7, dynamics):
    a = seed7[dynamics]
    b = fctl.simulate(_scenario(make_scenario, dynamics, seed=8))
    assert not np.array_equal(a.d_meas, b.d_meas)
    assert not np.array_equal(a.poses, b.poses)
    # The leader's own motion does not depend on the noise.
    assert np.array_equal(a.v[:, 0], b.v[:, 0])

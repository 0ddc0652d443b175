"""The grid's pairs (``fctl.sensing.grid``) against all pairs, and every pair sensor of a large
team read through the grid against the same team read densely: the same readings bit for bit
(same pairs, same random numbers per pair, same arithmetic)."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from sensor_support import setup_for, values

import fctl.engine.neighbours as neighbours
import fctl.sensing.pairs as pairs
from fctl.registry.sensors import Sample, get_sensor
from fctl.scenario.spec import NeighbourSensor
from fctl.sensing.grid import GRID_FROM, ordered_pairs

N = 1000
assert N >= GRID_FROM  # the grid's path


def _scene(seed: int = 3) -> np.ndarray:
    """1,000 robots over 30 m x 30 m (about 3 within 1 m of each other) plus a few pairs
    exactly on a cell's edge and on the range."""
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-15, 15, (N, 2)), rng.uniform(-math.pi, math.pi, N)])
    poses[1] = poses[0] + (1.5, 0.0, 0.0)  # exactly the relpos range apart
    poses[3] = (0.0, 0.0, 0.0)
    poses[4] = (0.0, 1.5, 0.2)
    return poses


def test_ordered_pairs_hold_every_pair_in_reach_in_row_major_order() -> None:
    xy = _scene()[:, :2]
    reach = 1.5
    i, j = ordered_pairs(xy, reach)
    d = np.hypot(xy[None, :, 0] - xy[:, None, 0], xy[None, :, 1] - xy[:, None, 1])
    want = d <= reach
    np.fill_diagonal(want, False)
    got = np.zeros_like(want)
    got[i, j] = True
    assert not (want & ~got).any() and not (i == j).any()
    assert np.all(np.diff(i * N + j) > 0)  # sorted, each once
    assert len(i) < 0.1 * N * N  # candidates, not all pairs


def _hits(poses: np.ndarray, bodies: np.ndarray, rays: Any, rng: np.random.Generator) -> np.ndarray | None:
    """A made-up backend: each sight line reaches its robot (the one at its end) or, one in
    three, something else."""
    if rays is None:
        return None
    at = {(float(x), float(y)): int(b) for (x, y), b in zip(poses[:, :2], bodies, strict=True)}
    reached = np.array([at[(float(x), float(y))] for x, y in rays[1][:, :2]])
    return np.where(rng.random(len(reached)) < 1 / 3, -1, reached)


SETTINGS: dict[str, dict[str, Any]] = {
    "range": {"range": 1.5, "noise": 0.02, "bias": 0.01, "dropout": 0.2, "line_of_sight": True},
    "bearing": {"range": 1.2, "fov": math.radians(150), "noise": 0.01, "dropout": 0.1, "frame": "world"},
    "relpos": {"range": 1.5, "noise": 0.03, "dropout": 0.1},
}
PER_ROBOT: dict[str, dict[str, Any]] = {  # some robots of their own: shorter reach, no sensor, other frame
    "range": {"range": 0.8, "line_of_sight": False},
    "bearing": {"frame": "body", "line_of_sight": False},
    "relpos": {"fitted": False, "frame": "world"},
}


def _read(kind: str, poses: np.ndarray, dense: bool, monkeypatch: pytest.MonkeyPatch) -> tuple[Any, dict[str, np.ndarray]]:
    with monkeypatch.context() as m:
        if dense:
            m.setattr(pairs, "GRID_FROM", N + 1)
        else:  # the draws taken in several blocks of rows, as a larger team's are
            m.setattr(pairs, "_BLOCK", 96)
        setup = setup_for(poses, mount_x=0.05)
        own = [PER_ROBOT[kind] if k % 7 == 0 else {} for k in range(N)]
        s = values(kind, SETTINGS[kind], N, own)
        sensor = get_sensor(kind)
        rays = sensor.rays(setup, s, poses) if sensor.rays else None
        hits = _hits(poses, setup.bodies, rays, np.random.default_rng(5))
        sample = Sample(t=0.0, poses=poses, hit_body=hits, hit_fraction=None, rng=np.random.default_rng(11), previous={}, memory={})
        assert sensor.read is not None
        return rays, dict(sensor.read(setup, s, sample))


@pytest.mark.parametrize("kind", ["range", "bearing", "relpos"])
def test_a_large_teams_pair_readings_through_the_grid_are_the_dense_ones(kind: str, monkeypatch: pytest.MonkeyPatch) -> None:
    poses = _scene()
    rays_d, dense = _read(kind, poses, True, monkeypatch)
    rays_g, grid = _read(kind, poses, False, monkeypatch)
    if rays_d is not None or rays_g is not None:
        assert np.array_equal(rays_d[0], rays_g[0]) and np.array_equal(rays_d[1], rays_g[1])
    assert dense.keys() == grid.keys()
    for name in dense:
        assert dense[name].tobytes() == grid[name].tobytes(), name  # NaNs and signs of zero too
    assert dense["count"].sum() > N  # the scene measures something


@pytest.mark.parametrize("mount", [0.0, 0.05])
def test_a_large_teams_neighbour_list_through_the_grid_is_the_dense_one(mount: float, monkeypatch: pytest.MonkeyPatch) -> None:
    poses = _scene()
    spec = replace(NeighbourSensor(), range=1.2, fov=math.radians(200), noise_d=0.01, noise_beta=0.02, noise_gamma=0.03, bias_d=0.005)
    own = tuple(replace(spec, range=0.7) if k % 5 == 0 else spec for k in range(N))
    bodies = 100 + np.arange(N)

    def listed(dense: bool) -> Any:
        with monkeypatch.context() as m:
            if dense:
                m.setattr(neighbours, "GRID_FROM", N + 1)
            model = neighbours.NeighbourListSensor(spec, N, 0.1, 0.1, np.random.default_rng(2), mount, own)
            starts, ends = model.rays(poses)
            uid = _hits(poses, bodies, (starts, ends), np.random.default_rng(4))
            return starts, ends, model.update(poses, uid, bodies)

    *rays_d, dense = listed(True)
    *rays_g, grid = listed(False)
    assert all(np.array_equal(a, b) for a, b in zip(rays_d, rays_g, strict=True))
    k = grid.ids.shape[1]
    assert 0 < k < N - 1 and dense.ids.shape[1] == N - 1  # the grid's list is only as wide as needed
    assert not dense.mask[:, k:].any()
    for name in ("ids", "d", "beta", "gamma", "mask"):
        assert getattr(dense, name)[:, :k].tobytes() == getattr(grid, name).tobytes(), name

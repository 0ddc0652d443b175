"""A small team's clean neighbour sample in Python floats is the array path's, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fctl import fast
from fctl.scenario.spec import NeighbourSensor
from fctl.sensing import neighbour
from fctl.sensing.neighbour import NeighbourSensorModel


def _awkward(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    """Values with the cases rounding and comparisons meet: signed zeros, exact multiples of
    pi, ties, values near the wrap."""
    out = rng.uniform(-scale, scale, n)
    pick = rng.random(n)
    out[pick < 0.1] = 0.0
    out[(pick >= 0.1) & (pick < 0.2)] = -0.0
    out[(pick >= 0.2) & (pick < 0.3)] = math.pi
    out[(pick >= 0.3) & (pick < 0.35)] = -math.pi
    return out


def _readings(model: NeighbourSensorModel, ticks: list[tuple[np.ndarray, np.ndarray | None]], robots: np.ndarray) -> list[tuple[np.ndarray, ...]]:
    out = []
    for k, (poses, los) in enumerate(ticks):
        r = model.update(0.05 * k, poses, los, robots)
        truth = model.truth_of(0.05 * k, poses)
        assert truth is not None
        out.append((r.d, r.beta, r.gamma, r.lost, r.ever_seen, *truth))
    return out


@pytest.mark.parametrize("seed", range(12))
def test_the_small_teams_sample_is_the_array_paths(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 9))
    targets = np.array([-1] + [int(rng.integers(-1, i)) for i in range(1, n)], dtype=np.int64)
    followers = np.flatnonzero(targets >= 0)
    robots = np.arange(10, 10 + n, dtype=np.int64)
    # per-robot ranges, fields of view and biases (a mixed team), some limits met exactly
    specs = [
        NeighbourSensor(range=float(rng.choice([0.5, 1.0, 3.0])), fov=float(rng.choice([math.pi, 2 * math.pi, 1.2])),
                        bias_d=float(rng.choice([0.0, -0.3, 0.02])), bias_beta=float(rng.choice([0.0, 0.1, math.pi])))
        for _ in range(n)
    ]  # fmt: skip
    ticks = []
    for _ in range(8):
        poses = np.column_stack([_awkward(rng, n, 1.0), _awkward(rng, n, 1.0), _awkward(rng, n, 4.0)])
        if n > 1 and rng.random() < 0.3:  # a robot on its target: d = 0, bearing arctan2(0, 0)
            i = int(followers[0]) if len(followers) else 1
            poses[i, :2] = poses[max(targets[i], 0), :2]
        los = np.where(rng.random(len(followers)) < 0.7, robots[targets[followers]], 99) if rng.random() < 0.6 else None
        ticks.append((poses, los))
    paths = []
    for small in (True, False):
        with fast.using("numpy"):
            model = NeighbourSensorModel(specs[0], targets, 0.128, 0.09, np.random.default_rng(0), specs=specs)
            if not small:
                monkeypatch.setattr(model, "_small", False)
            assert model._small is small
            paths.append(_readings(model, ticks, robots))
    for got, want in zip(*paths, strict=True):
        for a, b in zip(got, want, strict=True):
            assert a.dtype == b.dtype and a.shape == b.shape
            np.testing.assert_array_equal(a, b)
            assert np.array_equal(np.signbit(a), np.signbit(b))  # signed zeros too


def test_large_teams_noise_and_mounts_take_the_array_path() -> None:
    targets = np.arange(-1, neighbour.SMALL_TEAM, dtype=np.int64)
    assert not NeighbourSensorModel(NeighbourSensor(), targets, 0.1, 0.1, np.random.default_rng(0))._small
    few = np.array([-1, 0, 1], dtype=np.int64)
    assert NeighbourSensorModel(NeighbourSensor(), few, 0.1, 0.1, np.random.default_rng(0))._small
    assert not NeighbourSensorModel(NeighbourSensor(), few, 0.1, 0.1, np.random.default_rng(0), mount_x=0.05)._small


@pytest.mark.parametrize("seed", range(8))
def test_the_small_teams_sight_lines_are_the_array_paths(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(2, 9))
    targets = np.array([-1] + [int(rng.integers(-1, i)) for i in range(1, n)], dtype=np.int64)
    radius = rng.choice([0.1, 0.128, 0.4], n)  # a mixed team's footprints and sensor heights
    height = rng.choice([0.05, 0.09], n)
    with fast.using("numpy"):
        model = NeighbourSensorModel(NeighbourSensor(), targets, radius, height, np.random.default_rng(0))
        assert model._small
        m = len(model.followers)
        for _ in range(6):
            poses = np.column_stack([_awkward(rng, n, 1.0), _awkward(rng, n, 1.0), _awkward(rng, n, 4.0)])
            if m and rng.random() < 0.4:  # a follower on its target, and one just off it
                i = int(model.followers[0])
                poses[i, :2] = poses[targets[i], :2] + rng.choice([0.0, 1e-10, 0.3]) * np.array([1.0, -1.0])
            out = (np.full((m, 3), np.nan), np.full((m, 3), np.nan))
            got = model.rays(poses, out)
            assert got[0] is out[0] and got[1] is out[1]
            want = model.rays(poses)  # no buffers: the array path
            for a, b in zip(got, want, strict=True):
                np.testing.assert_array_equal(a, b)
                assert np.array_equal(np.signbit(a), np.signbit(b))

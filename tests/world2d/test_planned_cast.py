"""A small cast in one compiled call (``World2D``'s plan of it, ``compiled.cast_scene``): the
robots posed, binned and every ray cast at once give the numpy reference's bits, tick after
tick as the robots move, when the rays' heights change under the same ray count, at heights
that meet no robot or nothing at all; casts it cannot plan (heights that cut the obstacles
differently) go height by height and give the same bits."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from world2d_support import WORLDS, mixed_sample

from fctl.errors import FctlError
from fctl.scenario.world import World, load_world
from fctl.world2d.world import World2D

compiled = pytest.importorskip("fctl.world2d.compiled")


def _counting(monkeypatch: pytest.MonkeyPatch, name: str) -> list[int]:
    """Count the calls of ``compiled.<name>`` (the world looks it up at every cast)."""
    calls: list[int] = []
    original: Callable[..., Any] = getattr(compiled, name)

    def counted(*args: Any) -> Any:
        calls.append(1)
        return original(*args)

    monkeypatch.setattr(compiled, name, counted)
    return calls


def _both(world: World, robots: list[Any], ticks: list[tuple[np.ndarray, np.ndarray, np.ndarray]], first_id: int = 0) -> list[tuple[np.ndarray, ...]]:
    """Each tick's (poses, starts, ends) cast on both kernels: their hits, which must agree."""
    worlds = [World2D(world, robots, kernel=k, first_id=first_id) for k in ("numpy", "numba")]
    out = []
    for poses, starts, ends in ticks:
        hits = []
        for w in worlds:
            w.place(poses)
            hits.append(w.cast(starts, ends))
        (t0, b0), (t1, b1) = hits
        assert np.array_equal(t0, t1) and np.array_equal(b0, b1)
        out.append((t1, b1))
    return out


def _ticks(count: int, heights: list[list[float]]) -> tuple[World, list[Any], list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """A mixed team of 6 moving a little each tick, 400 rays in runs of each tick's heights."""
    sample = mixed_sample(6, 400, np.random.default_rng(11))
    rng = np.random.default_rng(12)
    ticks = []
    for k in range(count):
        poses = sample.poses + rng.normal(0.0, 0.05, sample.poses.shape) * k
        starts, ends = sample.starts.copy(), sample.ends.copy()
        z = np.repeat(heights[k % len(heights)], len(starts) // len(heights[k % len(heights)]) + 1)[: len(starts)]
        starts[:, 2] = ends[:, 2] = z
        ticks.append((poses, starts, ends))
    return sample.world, sample.robots, ticks


def test_a_small_cast_is_one_compiled_call_with_the_references_bits(monkeypatch: pytest.MonkeyPatch) -> None:
    by_height = _counting(monkeypatch, "first_hits")
    planned = _counting(monkeypatch, "cast_scene")
    # A fan's and a sight line's heights, then other heights for as many rays (the plan made
    # again), one above every robot and one above everything.
    world, robots, ticks = _ticks(6, [[0.08, 0.09], [0.09, 0.08, 0.3], [0.08, 0.6]])
    hits = _both(world, robots, ticks)
    assert not by_height and len(planned) >= len(ticks)
    assert all((b >= 0).sum() > 10 for _, b in hits)  # rays hit something every tick
    assert any(((b >= world.obstacle_count) & (b >= 0)).sum() > 5 for _, b in hits)  # robots too


def test_heights_that_cut_the_obstacles_differently_are_cast_height_by_height(monkeypatch: pytest.MonkeyPatch) -> None:
    base = load_world(WORLDS[0])
    assert base.boxes, "the test lowers a box of the first shipped world"
    low = dataclasses.replace(base.boxes[0], size=(*base.boxes[0].size[:2], 0.085))
    world = dataclasses.replace(base, boxes=(low, *base.boxes[1:]))
    _, robots, ticks = _ticks(2, [[0.08, 0.09]])
    by_height = _counting(monkeypatch, "first_hits")
    _both(world, robots, ticks)
    assert by_height  # two obstacle layers: not one compiled call


def test_bodies_are_numbered_from_first_id() -> None:
    world, robots, ticks = _ticks(2, [[0.08, 0.09]])
    (_, own), _ = _both(world, robots, ticks)
    (_, moved), _ = _both(world, robots, ticks, first_id=1)
    assert (own >= 0).any() and np.array_equal(moved, np.where(own >= 0, own + 1, -1))


def test_a_tilted_ray_is_refused_by_the_planned_cast() -> None:
    world, robots, ticks = _ticks(1, [[0.08, 0.09]])
    w = World2D(world, robots, kernel="numba")
    _, starts, ends = ticks[0]
    w.cast(starts, ends)  # the plan for this many rays made
    ends = ends.copy()
    ends[7, 2] = 0.2
    with pytest.raises(FctlError, match="horizontal rays only"):
        w.cast(starts, ends)

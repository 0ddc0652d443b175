"""The broad phase's grid (fctl.world2d.grid): every group is listed in the bucket of every cell
its box covers, and the compiled binning and posing build the numpy reference's arrays."""

from __future__ import annotations

import numpy as np
import pytest
from world2d_support import WORLDS, profiles, scene_poses

from fctl.scenario.world import load_world
from fctl.world2d import grid as grids
from fctl.world2d.urdf import Solid, collision_solids
from fctl.world2d.world import World2D


def _boxes(rng: np.random.Generator, n: int) -> np.ndarray:
    # Spread over a strip far wider than tall, either side of the origin: rows that wrap the table.
    xy = rng.uniform([-400.0, -3.0], [300.0, 5.0], (n, 2))
    half = rng.uniform(0.01, 0.6, (n, 2))
    return np.hstack([xy - half, xy + half])


def test_every_cell_of_a_box_lists_its_group() -> None:
    boxes = _boxes(np.random.default_rng(5), 400)
    g = grids.build(boxes, 0.5)
    lo = np.floor((boxes[:, :2] - grids.PAD) / g.cell).astype(np.int64)
    hi = np.floor((boxes[:, 2:] + grids.PAD) / g.cell).astype(np.int64)
    for k in range(len(boxes)):
        ix, iy = np.meshgrid(np.arange(lo[k, 0], hi[k, 0] + 1), np.arange(lo[k, 1], hi[k, 1] + 1))
        for b in grids.bucket(ix.ravel(), iy.ravel(), g.stride, g.mask):
            assert k in g.items[g.start[b] : g.start[b + 1]]
    assert g.stride % 2 == 1 and g.mask + 1 >= 2 * len(g.items)


def test_the_compiled_binning_builds_the_same_grid() -> None:
    compiled = pytest.importorskip("fctl.world2d.compiled")
    boxes = _boxes(np.random.default_rng(6), 300)
    labels = np.arange(len(boxes), dtype=np.int64) * 3 + 7
    a = grids.build(boxes, 0.4, labels=labels)
    b = grids.build(boxes, 0.4, labels=labels, compiled=compiled)
    assert (a.cell, a.mask, a.stride) == (b.cell, b.mask, b.stride)
    assert np.array_equal(a.start, b.start) and np.array_equal(a.items, b.items)
    assert set(a.items.tolist()) == set(labels.tolist())


def test_both_kernels_pose_and_bin_the_robots_alike() -> None:
    pytest.importorskip("numba")
    world = load_world(WORLDS[0])
    team = profiles()
    solids = [(collision_solids(p.kinematic_urdf), p.wheel_radius) for p in team]
    # A kind with an upright cylinder off its centre too: circles to pose as well as edges.
    mast = Solid("cylinder", (0.03, 0.3), np.array([0.05, 0.02, 0.08]), np.eye(3), "mast")
    solids.append((solids[0][0] + (mast,), solids[0][1]))
    robots = [solids[k % len(solids)] for k in range(40)]
    poses = scene_poses(world, len(robots), np.random.default_rng(8))
    layers = []
    for kernel in ("numpy", "numba"):
        w = World2D(world, robots, kernel=kernel)
        w.place(poses)
        layers.append(w.robot_layer(0.08))
    a, b = layers
    assert a is not None and b is not None and len(a.shapes.edges) > 40 and len(a.shapes.circles) == 5
    for name in ("edges", "edge_body", "two_sided", "circles", "circle_body"):
        assert np.array_equal(getattr(a.shapes, name), getattr(b.shapes, name)), name
    assert np.array_equal(a.grid.start, b.grid.start) and np.array_equal(a.grid.items, b.grid.items)
    assert np.array_equal(a.disc, b.disc)

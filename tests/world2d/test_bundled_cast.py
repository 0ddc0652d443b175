"""The compiled cast's bundles (``fctl.world2d.compiled``): neighbouring rays of a robot layer
take the robots binned in their joint box once and cull them by their discs, instead of each
walking its cells. Every hit, miss and fraction is the bits of the per-ray walk and of the
numpy reference, in a dense swarm's fans, sight lines, rays along cell borders and rays far
apart (which walk), in a run's own world and in a stacked group's."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from world2d_support import WORLDS, profiles

from fctl.scenario.world import load_world
from fctl.world2d import grid as grids
from fctl.world2d import threads
from fctl.world2d import world as world2d
from fctl.world2d.urdf import collision_solids
from fctl.world2d.world import World2D

pytest.importorskip("numba")

Z = 0.08  # every shipped robot's obstacle fan height cuts its chassis


def _swarm(side: int, rng: np.random.Generator) -> tuple[list[tuple[Any, float]], np.ndarray]:
    """A mixed team on a jittered lattice 0.55 m apart: a few robots in every fan's reach."""
    team = profiles()
    robots = [(collision_solids(p.kinematic_urdf), p.wheel_radius) for p in team]
    n = side * side
    ix, iy = np.divmod(np.arange(n), side)
    poses = np.column_stack([ix * 0.55 + rng.normal(0.0, 0.05, n), iy * 0.55 + rng.normal(0.0, 0.05, n), rng.uniform(-np.pi, np.pi, n)])
    return [robots[k % len(robots)] for k in range(n)], poses


def _fans(poses: np.ndarray, rays: int) -> tuple[np.ndarray, np.ndarray]:
    """Each robot's fan of ``rays`` over 180 degrees, 1.5 m from a mount 0.1 m ahead, robot-major."""
    angle = poses[:, 2:3] + np.linspace(-np.pi / 2, np.pi / 2, rays)[None, :]
    c, s = np.cos(angle).ravel(), np.sin(angle).ravel()
    mx = np.repeat(poses[:, 0] + 0.1 * np.cos(poses[:, 2]), rays)
    my = np.repeat(poses[:, 1] + 0.1 * np.sin(poses[:, 2]), rays)
    z = np.full(len(c), Z)
    return np.column_stack([mx + 0.05 * c, my + 0.05 * s, z]), np.column_stack([mx + 1.5 * c, my + 1.5 * s, z])


def _rays(poses: np.ndarray, cell: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Fans; sight lines to the next robot; rays along cell borders, four at a time, both
    ways; a few of no length; and all of them again shuffled (bundles of rays far apart)."""
    starts, ends = [*_fans(poses, 16)]
    parts = [(starts, ends)]
    nxt = np.roll(poses, -1, axis=0)
    parts.append((np.column_stack([poses[:, :2], np.full(len(poses), Z)]), np.column_stack([nxt[:, :2], np.full(len(poses), Z)])))
    k = np.repeat(np.arange(1, 20), 4).astype(float)
    x0 = rng.uniform(0.0, 8.0, len(k))
    border = np.column_stack([x0, k * cell, np.full(len(k), Z)])
    run = border + [1.5, 0.0, 0.0]
    parts += [(border, run), (run, border), (border[:, [1, 0, 2]], run[:, [1, 0, 2]])]
    parts.append((starts[:8], starts[:8]))
    s, e = np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    order = rng.permutation(len(s))
    return np.concatenate([s, s[order]]), np.concatenate([e, e[order]])


def _cast(robots: list[tuple[Any, float]], poses: np.ndarray, starts: np.ndarray, ends: np.ndarray, kernel: str) -> tuple[np.ndarray, np.ndarray]:
    w = World2D(load_world(WORLDS[0]), robots, kernel=kernel)
    w.place(poses)
    return w.cast(starts, ends)


def test_bundles_give_the_bits_of_the_walk_and_of_the_reference(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(21)
    robots, poses = _swarm(16, rng)
    w = World2D(load_world(WORLDS[0]), robots, kernel="numba")
    w.place(poses)
    layer = w.robot_layer(Z)
    assert layer is not None and layer.bundle > 1  # the robots are cast in bundles
    starts, ends = _rays(poses, layer.grid.cell, rng)
    bundled = w.cast(starts, ends)
    reference = _cast(robots, poses, starts, ends, "numpy")
    monkeypatch.setattr(world2d, "ROBOT_BUNDLE", 1)  # every ray walks its cells, as before bundles
    walked = _cast(robots, poses, starts, ends, "numba")
    assert (bundled[1] >= 0).sum() > 3000 and (bundled[1] < 0).sum() > 3000
    for other in (reference, walked):
        assert np.array_equal(bundled[0], other[0]) and np.array_equal(bundled[1], other[1])


def test_a_stacked_groups_bundles_see_their_own_members_robots() -> None:
    # Three members' teams on one lattice, each a little moved, 9-ray fans: bundles of four
    # straddle robots and, at a member's last rays, members (those walk). The members' robots
    # are binned into shared buckets (no member keys in the hash), so that only each group's
    # owner keeps a ray from another member's robots.
    compiled = pytest.importorskip("fctl.world2d.compiled")
    rng = np.random.default_rng(4)
    robots, poses = _swarm(7, rng)
    shifted = [poses + [0.2 * m, 0.1 * m, 0.5 * m] for m in range(3)]
    w = World2D(load_world(WORLDS[0]), robots * 3, kernel="numba", members=3)
    w.place(np.concatenate(shifted))
    layer = w.robot_layer(Z)
    assert layer is not None and layer.bundle > 1
    rows = layer.grid.items
    centres = layer.disc[:, :2]
    shared = grids.build(np.hstack([centres - layer.disc[:, 2:], centres + layer.disc[:, 2:]]), layer.grid.cell)
    assert shared.member_shift == 0 and len(rows)
    starts, ends = _fans(np.concatenate(shifted), 9)
    per = len(starts) // 3
    ray_members = np.repeat(np.arange(3), per)
    out = []
    for bundle in (layer.bundle, 1):
        layers = [b for b in (w.static_layer(Z), dataclasses.replace(layer, grid=shared, bundle=bundle)) if b is not None]
        t, b = np.empty(len(starts)), np.empty(len(starts), dtype=np.int64)
        compiled.first_hits(starts[:, :2], ends[:, :2], t, b, ray_members, *zip(*(la.arrays for la in layers), strict=True))
        out.append((t, b))
    assert (out[0][1] >= 0).sum() > 300
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
    for m in range(3):  # each member's rays hit what they hit in that member's own world
        mine = slice(m * per, (m + 1) * per)
        own = _cast(robots, shifted[m], starts[mine], ends[mine], "numpy")
        assert np.array_equal(out[0][0][mine], own[0]) and np.array_equal(out[0][1][mine], own[1])


def test_the_compiled_disc_binning_builds_the_grid_of_their_boxes() -> None:
    compiled = pytest.importorskip("fctl.world2d.compiled")
    rng = np.random.default_rng(9)
    xy = rng.uniform(-30.0, 30.0, (500, 3))[:, :2]  # a view with a stride, as the poses' x, y
    rows = np.sort(rng.choice(500, 300, replace=False)).astype(np.int64)
    radii = rng.uniform(0.05, 0.4, len(rows))
    for members in (None, rng.integers(0, 4, len(rows)).astype(np.int64)):
        boxes = np.hstack([xy[rows] - radii[:, None], xy[rows] + radii[:, None]])
        a = grids.build(boxes, 0.5, labels=rows, members=members)
        b = grids.build_discs(xy, radii, rows, 0.5, compiled, members)
        assert (a.cell, a.mask, a.stride, a.member_shift) == (b.cell, b.mask, b.stride, b.member_shift)
        assert np.array_equal(a.start, b.start) and np.array_equal(a.items, b.items)
    with pytest.raises(ValueError, match="too fine a grid"):
        grids.build_discs(xy, radii, rows, 1e-4, compiled)


@pytest.mark.parametrize("total, align", [(17000, 4), (16999, 16), (8193, 4)])
def test_threads_share_a_cast_in_whole_bundles(total: int, align: int, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FCTL_CAST_THREADS", "3")
    parts = threads.chunks(total, 4096, align)
    assert len(parts) > 1 and parts[0][0] == 0 and parts[-1][1] == total
    assert all(a[1] == b[0] and a[1] % align == 0 for a, b in zip(parts, parts[1:], strict=False))

"""One world for a stacked group's members (``Native2DBackend.cast_stack``): every member's rays
cast at once over every member's robots, each ray seeing its own member's robots only, against
each member's own world (``cast_each``), hit for hit and bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fctl.engine.backend import cast_each
from fctl.run import RunOptions, prepare_scenario
from fctl.world2d.backend import Native2DBackend

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]


def _members(count: int, rng: np.random.Generator) -> tuple[list[Native2DBackend], float]:
    """fig7's world (boxes and walls), each member's team at poses of its own in the passage,
    so that members' robots overlap in the plane."""
    _, sc = prepare_scenario(ROOT / "missions" / "paper" / "fig7_switching.mission", RunOptions(dynamics="kinematic", simulator="native"))
    out = []
    for _ in range(count):
        backend = Native2DBackend(kernel="numpy")  # each member alone on the reference kernel
        poses = backend.build(sc)
        # The team moved into the passage between fig7's boxes (x 7-11 m), jittered.
        jitter = np.column_stack([rng.normal(7.5, 0.6, len(poses)), rng.normal(0.6, 0.4, len(poses)), rng.uniform(-np.pi, np.pi, len(poses))])
        backend._place(poses + jitter)  # noqa: SLF001 - the test's own placement
        out.append(backend)
    return out, float(sc.robot.obstacle_mount.z)


def _rays(members: list[Native2DBackend], z: float, rng: np.random.Generator, per: int) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """``per`` rays a robot from just outside it, at the fan's height, in random directions,
    laid out member-major as a stacked tick lays out its obstacle rays."""
    starts, ends, rows = [], [], []
    for m, backend in enumerate(members):
        poses = backend._poses  # noqa: SLF001
        origin = np.repeat(poses[:, :2], per, axis=0)
        angle = rng.uniform(-np.pi, np.pi, len(origin))
        unit = np.column_stack([np.cos(angle), np.sin(angle)])
        s = np.column_stack([origin + 0.2 * unit, np.full(len(origin), z)])
        e = np.column_stack([origin + rng.uniform(0.5, 3.0, (len(origin), 1)) * unit, np.full(len(origin), z)])
        rows.append(np.arange(len(origin)) + m * len(origin))
        starts.append(s)
        ends.append(e)
    return np.concatenate(starts), np.concatenate(ends), rows


def _call(m: int, fn, *args) -> None:  # type: ignore[no-untyped-def]
    fn(*args)


@pytest.mark.parametrize("count", [2, 5])
def test_one_world_of_every_member_hits_what_each_members_own_world_hits(count: int) -> None:
    rng = np.random.default_rng(count)
    members, z = _members(count, rng)
    starts, ends, rows = _rays(members, z, rng, per=200)
    alone = cast_each(members, starts, ends, rows, (), _call)
    together = Native2DBackend.cast_stack(members, starts, ends, rows, (), _call)
    np.testing.assert_array_equal(together.uid, alone.uid)
    assert together.fraction.tobytes() == alone.fraction.tobytes()
    # Rays that hit robots, obstacles and nothing: a test of all three.
    robots = members[0].robot_ids
    assert np.isin(alone.uid, robots).sum() > 20 and ((alone.uid >= 0) & ~np.isin(alone.uid, robots)).sum() > 20
    assert (alone.uid == -1).sum() > 20


def test_a_dead_members_rays_hit_nothing_and_its_robots_stay_out_of_the_others_sight() -> None:
    rng = np.random.default_rng(7)
    members, z = _members(3, rng)
    starts, ends, rows = _rays(members, z, rng, per=100)
    alone = cast_each(members, starts, ends, rows, {1}, _call)
    together = Native2DBackend.cast_stack(members, starts, ends, rows, {1}, _call)
    np.testing.assert_array_equal(together.uid, alone.uid)
    assert together.fraction.tobytes() == alone.fraction.tobytes()
    assert (together.uid[rows[1]] == -1).all() and (together.fraction[rows[1]] == 1.0).all()

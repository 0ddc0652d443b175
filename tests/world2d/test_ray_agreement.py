"""fctl.world2d's ray casts against PyBullet's in every shipped world (a CI-sized sample; the
full run is bench/world2d_agreement.py), and its two kernels against each other."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from world2d_support import EPS, PYBULLET_ERROR, WORLDS, compare, mixed_sample, profiles

from fctl.errors import ConfigError
from fctl.world2d import section
from fctl.world2d.urdf import collision_solids
from fctl.world2d.world import World2D


@pytest.mark.parametrize("world", WORLDS, ids=lambda p: p.stem)
def test_hits_match_pybullet_except_where_its_convex_cast_is_inexact(world: Path) -> None:
    o = compare(world, robots=24, count=3000, seed=7)
    assert o.hits > 0
    # Every non-grazing ray that hits a body in one and another (or none) in the other is
    # within PyBullet's convex-cast error of an outline.
    assert o.near.all(), o.disagree[~o.near]
    assert (o.error <= PYBULLET_ERROR).all()
    assert (o.error[o.kind == 2] <= EPS).all()  # meshes: exact in both


def test_both_kernels_give_the_same_bits() -> None:
    pytest.importorskip("numba")
    sample = mixed_sample(60, 5000, np.random.default_rng(3))
    world, robots, poses, starts, ends = sample.world, sample.robots, sample.poses, sample.starts, sample.ends
    out = []
    # The same rays in runs of one height (cast as slices) and interleaved (grouped by height).
    runs = np.argsort(starts[:, 2], kind="stable")
    assert len(np.unique(starts[:, 2])) == 2 and (np.diff(starts[:, 2]) != 0).sum() > 100
    for kernel in ("numpy", "numba"):
        w = World2D(world, robots, kernel=kernel)
        w.place(poses)
        out.append(w.cast(starts, ends))
        t, b = w.cast(starts[runs], ends[runs])
        assert np.array_equal(t, out[-1][0][runs]) and np.array_equal(b, out[-1][1][runs])
    assert (out[0][1] >= 0).sum() > 100
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])


def test_a_robot_section_follows_the_urdf_origins() -> None:
    car = next(p for p in profiles() if p.name == "car")
    cut = section.robot_section(collision_solids(car.kinematic_urdf), car.wheel_radius, 0.08)
    pts = cut.edges[:, :2]
    # The chassis box 0.34 x 0.14 centred 0.12 m ahead of the rear axle.
    assert np.allclose(pts.min(axis=0), [-0.05, -0.07]) and np.allclose(pts.max(axis=0), [0.29, 0.07])
    assert not section.robot_section(collision_solids(car.kinematic_urdf), car.wheel_radius, 0.2).count


def test_a_mesh_collision_shape_is_refused_with_its_link(tmp_path: Path) -> None:
    urdf = tmp_path / "mesh.urdf"
    urdf.write_text(
        '<robot name="m"><link name="shell"><collision><geometry><mesh filename="a.stl"/>'
        "</geometry></collision></link></robot>"
    )
    with pytest.raises(ConfigError, match="link 'shell' has a mesh"):
        collision_solids(urdf)

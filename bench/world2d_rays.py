"""Rays per second: fctl.world2d (numba, and numpy) against PyBullet's rayTestBatch, in the
cluttered world with N kinematic robots in a grid 0.8 m apart, each casting a 16-ray 180-degree
1.5 m fan at its sensor height; one tick is placing the robots and casting every fan.

    PYTHONPATH=$PWD python bench/world2d_rays.py [N ...]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from fctl.scenario.robot import load_profile
from fctl.scenario.world import load_world
from fctl.sim import build, rays
from fctl.world2d.urdf import collision_solids
from fctl.world2d.world import World2D

ROOT = Path(__file__).resolve().parents[1]
RAYS, SPREAD, RANGE = 16, np.pi, 1.5


def team(n: int) -> np.ndarray:
    side = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    return np.column_stack([-3.0 + 0.8 * (k % side), -4.0 + 0.8 * (k // side), np.zeros(n)])


def fans(poses: np.ndarray, z: float, start: float) -> tuple[np.ndarray, np.ndarray]:
    a = poses[:, 2:3] + np.linspace(-SPREAD / 2, SPREAD / 2, RAYS)[None, :]
    s = np.empty((len(poses), RAYS, 3))
    e = np.empty_like(s)
    for arr, r in ((s, start), (e, RANGE)):
        arr[..., 0] = poses[:, 0:1] + r * np.cos(a)
        arr[..., 1] = poses[:, 1:2] + r * np.sin(a)
        arr[..., 2] = z
    return s.reshape(-1, 3), e.reshape(-1, 3)


def best(fn, repeat: int = 5) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    sizes = [int(a) for a in sys.argv[1:]] or [100, 1000]
    world = load_world(ROOT / "worlds" / "cluttered.yaml")
    profile = load_profile(ROOT / "robots" / "diffdrive.yaml")
    solids = collision_solids(profile.kinematic_urdf)
    print("| robots | rays a tick | PyBullet rays/s | world2d numba rays/s | numpy rays/s | numba / PyBullet | numpy / PyBullet |")
    print("|---|---|---|---|---|---|---|")
    for n in sizes:
        poses = team(n)
        starts, ends = fans(poses, profile.obstacle_mount.z, profile.radius + 0.005)
        client = build.connect(1 / 240, 10)
        scene = build.build_scene(client, world, profile, poses, kinematic=True)
        build.p.performCollisionDetection(physicsClientId=client)

        def pybullet_tick() -> None:
            build.write_poses(scene, poses)  # noqa: B023
            rays.cast(client, starts, ends)  # noqa: B023

        t_pb = best(pybullet_tick)
        build.p.disconnect(physicsClientId=client)
        rates = []
        for kernel in ("numba", "numpy"):
            w = World2D(world, [(solids, profile.wheel_radius)] * n, kernel=kernel)

            def ours_tick() -> None:
                w.place(poses)  # noqa: B023
                w.cast(starts, ends)  # noqa: B023

            ours_tick()  # compiles (numba) and cuts the static layer
            rates.append(len(starts) / best(ours_tick))
        pb = len(starts) / t_pb
        print(f"| {n} | {len(starts)} | {pb:,.0f} | {rates[0]:,.0f} | {rates[1]:,.0f} | {rates[0] / pb:.1f} | {rates[1] / pb:.2f} |")


if __name__ == "__main__":
    main()

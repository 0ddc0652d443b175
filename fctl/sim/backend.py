"""``PyBulletBackend``: the engine's ``Backend`` over PyBullet (DIRECT, or the GUI through
``connect``), in either dynamics mode.

``kinematic`` integrates the unicycle exactly and writes the poses into PyBullet (rays,
contacts and images still come from it); ``physics`` drives the wheel motors and steps the
physics at its own rate. It is the engine's default backend (``fctl.engine.backend.DEFAULT_BACKEND``).

Typical use::

    sim = Simulation(scenario, backend=PyBulletBackend(connect=gui.connect))
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fctl.choices import KINEMATIC
from fctl.engine.backend import RayHits, cast_each
from fctl.geometry import FloatArray
from fctl.registry.drives import drive_groups
from fctl.sim.dynamics import KinematicDynamics, PhysicsDynamics, integrate_unicycle

if TYPE_CHECKING:
    from fctl.scenario.spec import Scenario
    from fctl.sim.build import BuiltScene

Connect = Callable[[float, int], int]


def substeps_per_tick(control_rate: float, physics_rate: float) -> int:
    # Physics steps must tile the control period exactly: the physics rate is raised to the
    # nearest whole multiple of the control rate (240 Hz under a 50 Hz controller: 250 Hz).
    return max(1, math.ceil(physics_rate / control_rate - 1e-9))


class PyBulletBackend:
    """A PyBullet client holding one scenario's world and team."""

    def __init__(self, connect: Connect | None = None) -> None:
        self._connect = connect
        self.client = -1
        self._dynamics: object | None = None
        self._ids = np.zeros(0, dtype=np.int64)
        self.scene: BuiltScene | None = None
        self._cast: Callable[[int, FloatArray, FloatArray], RayHits] | None = None

    def build(self, scenario: Scenario) -> FloatArray:
        from fctl.sim import build, rays
        from fctl.sim.quiet import import_pybullet

        p = import_pybullet()
        # Bound once: an import statement in cast() costs a few microseconds every tick.
        self._cast = rays.cast
        sc = scenario
        dt = 1.0 / sc.timing.control_rate
        substeps = substeps_per_tick(sc.timing.control_rate, sc.timing.physics_rate)
        connect = self._connect or build.connect
        self.client = connect(dt / substeps, sc.timing.solver_iterations)
        kinematic = sc.dynamics == KINEMATIC
        poses = np.array(sc.team.poses, dtype=float)
        # A mixed team: each robot's body and wheels are its own profile's.
        own = sc.robot_profiles() if sc.mixed else None
        scene = build.build_scene(self.client, sc.world, sc.robot, poses, kinematic, own)
        self.scene = scene
        self._ids = np.array(scene.robots, dtype=np.int64)
        drives = drive_groups(sc)  # each robot's drive model moves it
        if kinematic:
            self._dynamics = KinematicDynamics(scene, dt, drives)
        else:
            self._dynamics = PhysicsDynamics(scene, sc.robot, substeps, own, drives)
            poses = build.read_poses(scene)
        # Ray tests see a body only once its bounding box is in the broadphase; before the first
        # physics step that needs an explicit pass, or the first sample would miss every robot.
        p.performCollisionDetection(physicsClientId=self.client)
        self._poses = poses
        return poses

    @property
    def robot_ids(self) -> NDArray[np.int64]:
        return self._ids

    def cast(self, starts: FloatArray, ends: FloatArray) -> RayHits:
        assert self._cast is not None, "build() first"
        return self._cast(self.client, starts, ends)

    def advance(self, v: FloatArray, omega: FloatArray, vy: FloatArray | None = None) -> FloatArray:
        assert self._dynamics is not None, "build() first"
        self._poses = self._dynamics.advance(self._poses, v, omega, vy)  # type: ignore[attr-defined]
        return self._poses

    def close(self) -> None:
        from fctl.sim.quiet import import_pybullet

        p = import_pybullet()

        if self.client >= 0 and p.isConnected(physicsClientId=self.client):
            p.disconnect(physicsClientId=self.client)
        self.client = -1

    # Each member casts in its own client (StackableBackend.cast_stack).
    cast_stack = staticmethod(cast_each)

    @property
    def stackable(self) -> bool:
        """Kinematic: ``advance`` is the exact unicycle step and a write of the poses."""
        return isinstance(self._dynamics, KinematicDynamics)

    @staticmethod
    def advance_stack(
        members: Sequence[PyBulletBackend],
        poses: FloatArray,
        v: FloatArray,
        omega: FloatArray,
        dt: float,
        dead: Collection[int],
        call: Callable[..., None],
    ) -> FloatArray:
        """``advance`` of every (kinematic) member at once: the unicycle over all robots, then
        ``fctl.sim.build.write_poses``'s arithmetic once over all of them (row by row the same
        numbers) and each member's own pose writes into its client."""
        from fctl.sim import build

        new = integrate_unicycle(poses, v, omega, dt)
        scenes: list[BuiltScene] = [m.scene for m in members]  # type: ignore[misc]
        n = len(new) // len(scenes)
        plain = all(
            sc.com_offset == (0.0, 0.0, 0.0)
            and sc.com_orientation == (0.0, 0.0, 0.0, 1.0)
            and sc.base_z == scenes[0].base_z
            for sc in scenes
        )
        if not plain or not np.isfinite(new).all():
            for m, scene in enumerate(scenes):
                call(m, build.write_poses, scene, new[m * n : (m + 1) * n])
            return new
        half = 0.5 * new[:, 2]
        frame_q = np.column_stack(
            [np.zeros_like(half), np.zeros_like(half), np.sin(half), np.cos(half)]
        )
        frame_pos = np.column_stack([new[:, 0], new[:, 1], np.full(len(new), scenes[0].base_z)])
        pos, quat = frame_pos.tolist(), frame_q.tolist()
        reset = build.p.resetBasePositionAndOrientation
        for m, scene in enumerate(scenes):
            if m in dead:
                continue
            lo, client = m * n, scene.client
            for i, body in enumerate(scene.robots):
                reset(body, pos[lo + i], quat[lo + i], physicsClientId=client)
        return new

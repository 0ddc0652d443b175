"""The physics backend: everything a tick needs from the world simulator, behind one protocol.

The tick kernel (``fctl.engine.kernel``) is pure numpy; it asks a backend to cast rays, to
apply commands and advance one control period, and to report the robots' poses. ``PyBulletBackend``
is the implementation over PyBullet (DIRECT, or the GUI through ``connect``), in either dynamics
mode: ``kinematic`` integrates the unicycle exactly and writes the poses into PyBullet (rays,
contacts and images still come from it); ``physics`` drives the wheel motors and steps the
physics at its own rate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray

if TYPE_CHECKING:
    from fctl.scenario.spec import Scenario

Connect = Callable[[float, int], int]


@dataclass(frozen=True)
class RayHits:
    """What a batch of rays hit: the first body of each, and how far along the ray."""

    uid: NDArray[np.int64]  # body hit, -1 for none
    fraction: NDArray[np.float64]  # hit distance as a fraction of the ray's length


class Backend(Protocol):
    """What the engine needs from a world simulator, in the order it calls it."""

    def build(self, scenario: Scenario) -> FloatArray:
        """Connect, create the world and the team; return the start poses (N, 3)."""

    @property
    def robot_ids(self) -> NDArray[np.int64]:
        """The body id of each robot, as ray hits report it."""

    def cast(self, starts: FloatArray, ends: FloatArray) -> RayHits:
        """The first body each ray hits (id -1 and fraction 1 for none)."""

    def advance(self, v: FloatArray, omega: FloatArray) -> FloatArray:
        """Apply (v, omega) for one control period; return the poses at its end. (A backend
        for holonomic drives also takes ``vy``, the lateral speeds, as a third argument.)"""

    def close(self) -> None:
        """Release the simulator; safe to call twice."""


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
        self.scene: object | None = None

    def build(self, scenario: Scenario) -> FloatArray:
        from fctl.sim.quiet import import_pybullet

        p = import_pybullet()

        from fctl.registry.drives import drive_groups
        from fctl.sim import build
        from fctl.sim.dynamics import KinematicDynamics, PhysicsDynamics

        sc = scenario
        dt = 1.0 / sc.timing.control_rate
        substeps = substeps_per_tick(sc.timing.control_rate, sc.timing.physics_rate)
        connect = self._connect or build.connect
        self.client = connect(dt / substeps, sc.timing.solver_iterations)
        kinematic = sc.dynamics == "kinematic"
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
        from fctl.sim import rays

        return rays.cast(self.client, starts, ends)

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

"""``Native2DBackend``: the engine's ``Backend`` over ``fctl.world2d``, for kinematic runs.

A kinematic run asks its world simulator for nothing but ray casts and a place to keep the
poses; here both are native: the world's obstacles and each robot's collision footprint cut at
the heights the sensors cast (``World2D``), and every drive's exact kinematic step, the very
function PyBullet's kinematic mode calls (``fctl.sim.dynamics.KinematicStep``), so the poses of
the two backends agree bit for bit for as long as their ray hits do. Physics stays PyBullet's:
a physics scenario is refused. Chosen by ``simulator native`` in a mission or ``fctl run
--simulator native``.

Body ids are PyBullet's, as ``fctl.sim.build`` creates them: the ground (when the world has
one) first, then the obstacles, then the robots; the ground is never hit by the horizontal rays
this backend casts. So the sensors' robot tests (the obstacle sensor's ``ignore_robots``, the
line of sight to a target) and anything that records ids read the same numbers on both.

Typical use::

    sim = Simulation(scenario, backend=Native2DBackend())    # or scenario.simulator = "native"
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fctl.choices import KINEMATIC
from fctl.engine.backend import RayHits
from fctl.errors import FctlError
from fctl.geometry import FloatArray
from fctl.registry.drives import drive_groups
from fctl.sim.dynamics import KinematicStep
from fctl.world2d.urdf import collision_solids
from fctl.world2d.world import World2D

if TYPE_CHECKING:
    from fctl.scenario.spec import Scenario


class Native2DBackend:
    """One kinematic scenario's world and team as planar shapes; ``kernel`` as ``World2D``'s
    (auto: numba where it imports)."""

    def __init__(self, kernel: str = "auto") -> None:
        self._kernel = kernel
        self._world: World2D | None = None
        self._step: KinematicStep | None = None
        self._ids = np.zeros(0, dtype=np.int64)
        self._first = 0  # the body id of obstacle 0
        self._poses = np.zeros((0, 3))

    def build(self, scenario: Scenario) -> FloatArray:
        sc = scenario
        if sc.dynamics != KINEMATIC:
            raise FctlError(
                "the native simulator runs kinematic missions only; physics is PyBullet's "
                "(write `dynamics kinematic`, or run with `simulator pybullet`)"
            )
        profiles = sc.robot_profiles()
        robots = [(collision_solids(p.kinematic_urdf), p.wheel_radius) for p in profiles]
        self._world = World2D(sc.world, robots, kernel=self._kernel)
        self._first = 1 if sc.world.ground else 0
        self._ids = np.arange(len(profiles), dtype=np.int64) + self._first + self._world.first_robot
        self._step = KinematicStep(1.0 / sc.timing.control_rate, drive_groups(sc))
        self._poses = np.array(sc.team.poses, dtype=float)
        self._world.place(self._poses)
        return self._poses

    @property
    def robot_ids(self) -> NDArray[np.int64]:
        return self._ids

    def cast(self, starts: FloatArray, ends: FloatArray) -> RayHits:
        world = self._built()
        if len(starts) and not np.array_equal(starts[:, 2], ends[:, 2]):
            tilted = int(np.flatnonzero(starts[:, 2] != ends[:, 2])[0])
            raise FctlError(
                f"the native simulator casts horizontal rays only, but ray {tilted} runs from "
                f"z = {float(starts[tilted, 2])!r} to z = {float(ends[tilted, 2])!r} m (sensors at different "
                "heights looking at each other?); run it with `simulator pybullet`"
            )
        fraction, body = world.cast(starts, ends)
        uid = np.where(body >= 0, body + self._first, -1)
        return RayHits(uid=uid, fraction=fraction)

    def advance(self, v: FloatArray, omega: FloatArray, vy: FloatArray | None = None) -> FloatArray:
        world = self._built()
        assert self._step is not None  # built with the world
        self._poses = self._step(self._poses, v, omega, vy)
        world.place(self._poses)
        return self._poses

    def close(self) -> None:
        self._world = None

    def _built(self) -> World2D:
        if self._world is None:
            raise FctlError("the native world is not built (call build() first) or is closed")
        return self._world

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

import sys
from collections.abc import Callable, Collection, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fctl.choices import KINEMATIC
from fctl.engine.backend import RayHits, cast_each
from fctl.errors import FctlError
from fctl.geometry import FloatArray
from fctl.registry.drives import DEFAULT_DRIVE, drive_groups
from fctl.sim.dynamics import KinematicStep, integrate_unicycle
from fctl.world2d.urdf import Solid, collision_solids
from fctl.world2d.world import TiltedRays, World2D

if TYPE_CHECKING:
    from fctl.scenario.spec import Scenario


# A run casting at least this many rays in all loads the numba kernel under ``auto``: importing
# numba and loading the cached kernel costs ~0.6-1 s a process, and the kernel saves ~4 us a ray
# against the numpy reference (bench/world2d_rays.py), so a short small run is faster on numpy.
AUTO_MIN_RAYS = 250_000


class Native2DBackend:
    """One kinematic scenario's world and team as planar shapes; ``kernel`` as ``World2D``'s
    (auto: numba where it imports and pays for its start-up, ``kernel_for``)."""

    def __init__(self, kernel: str = "auto") -> None:
        self._kernel = kernel
        self._world: World2D | None = None
        self._step: KinematicStep | None = None
        self._ids = np.zeros(0, dtype=np.int64)
        self._first = 0  # the body id of obstacle 0
        self._poses = np.zeros((0, 3))
        self._unicycle = False
        self._placed = True  # the world's robots stand at ``_poses``
        self._robots: list[tuple[tuple[Solid, ...], float]] = []
        # The world of a stacked group this backend leads (``cast_stack``), by its members.
        self._stack: tuple[tuple[int, ...], World2D, dict[int, NDArray[np.int64]]] | None = None

    def build(self, scenario: Scenario) -> FloatArray:
        sc = scenario
        if sc.dynamics != KINEMATIC:
            raise FctlError(
                "the native simulator runs kinematic missions only; physics is PyBullet's "
                "(write `dynamics kinematic`, or run with `simulator pybullet`)"
            )
        profiles = sc.robot_profiles()
        robots = [(collision_solids(p.kinematic_urdf), p.wheel_radius) for p in profiles]
        self._robots = robots
        self._first = 1 if sc.world.ground else 0
        self._world = World2D(sc.world, robots, kernel=kernel_for(sc, self._kernel), first_id=self._first)
        self._ids = np.arange(len(profiles), dtype=np.int64) + self._first + self._world.first_robot
        groups = drive_groups(sc)
        self._step = KinematicStep(1.0 / sc.timing.control_rate, groups)
        self._unicycle = all(g.drive.name == DEFAULT_DRIVE for g in groups)
        self._poses = np.array(sc.team.poses, dtype=float)
        self._world.place(self._poses)
        self._placed = True
        return self._poses

    @property
    def robot_ids(self) -> NDArray[np.int64]:
        return self._ids

    def cast(self, starts: FloatArray, ends: FloatArray) -> RayHits:
        world = self._placed_world()
        try:
            fraction, body = world.cast(starts, ends)
        except TiltedRays:  # the world checks the heights as it casts; which ray, said here
            tilted = int(np.flatnonzero(starts[:, 2] != ends[:, 2])[0])
            raise FctlError(
                f"the native simulator casts horizontal rays only, but ray {tilted} runs from "
                f"z = {float(starts[tilted, 2])!r} to z = {float(ends[tilted, 2])!r} m (sensors at different "
                "heights looking at each other?); run it with `simulator pybullet`"
            ) from None
        return RayHits(uid=body, fraction=fraction)

    def advance(self, v: FloatArray, omega: FloatArray, vy: FloatArray | None = None) -> FloatArray:
        self._built()  # refuses a closed or unbuilt world
        assert self._step is not None  # built with the world
        self._place(self._step(self._poses, v, omega, vy))
        return self._poses

    def close(self) -> None:
        self._world = None

    @staticmethod
    def cast_stack(
        members: Sequence[Native2DBackend],
        starts: FloatArray,
        ends: FloatArray,
        rows: Sequence[NDArray[np.int64]],
        dead: Collection[int],
        call: Callable[..., None],
    ) -> RayHits:
        """Every member's rays in one compiled cast over one world holding every member's
        robots, each ray seeing its own member's only (``World2D``'s members): bit for bit
        ``cast_each``'s hits, which it falls back to without numba or when the members' worlds
        differ."""
        first = members[0]
        stack = first._stack_world(members)
        if stack is None:
            return cast_each(members, starts, ends, rows, dead, call)
        world, of = stack
        if len(starts) not in of:
            ray_members = np.empty(len(starts), dtype=np.int64)
            for m, r in enumerate(rows):
                ray_members[r] = m
            of[len(starts)] = ray_members
        world.place(np.concatenate([m._poses for m in members]))
        fraction, body = world.cast(starts, ends, of[len(starts)])
        for m in dead:  # a member that ended casts nothing, as cast_each leaves it
            body[rows[m]] = -1
            fraction[rows[m]] = 1.0
        return RayHits(uid=body, fraction=fraction)

    def _stack_world(self, members: Sequence[Native2DBackend]) -> tuple[World2D, dict[int, NDArray[np.int64]]] | None:
        """The world of ``members``' robots together (built once per group), None where it
        cannot be one: no numba, or members of other worlds or robots."""
        key = tuple(id(m) for m in members)
        if self._stack is not None and self._stack[0] == key:
            return self._stack[1], self._stack[2]
        own = self._built()
        if any(m._world is None or m._world.world != own.world or m._robots != self._robots or m._first != self._first for m in members):
            return None
        try:
            world = World2D(own.world, self._robots * len(members), kernel="numba", members=len(members), first_id=self._first)
        except FctlError:  # numba is the ``fast`` extra
            return None
        self._stack = (key, world, {})
        return world, self._stack[2]

    @property
    def stackable(self) -> bool:
        """A built differential-drive team: ``advance`` is then ``integrate_unicycle`` and a
        ``place`` of the poses, which ``advance_stack`` does for many runs at once."""
        return self._world is not None and self._unicycle

    @staticmethod
    def advance_stack(
        members: Sequence[Native2DBackend],
        poses: FloatArray,
        v: FloatArray,
        omega: FloatArray,
        dt: float,
        dead: Collection[int],
        call: Callable[..., None],
    ) -> FloatArray:
        """``advance`` of every member at once: the unicycle over all their robots (elementwise,
        so row by row the numbers each member computes alone), then each member's own rows
        placed in its own world."""
        new = integrate_unicycle(poses, v, omega, dt)
        n = len(new) // len(members)
        for m, member in enumerate(members):
            if m not in dead:
                member._poses, member._placed = new[m * n : (m + 1) * n], False
        return new

    def _place(self, poses: FloatArray) -> None:
        self._built()  # refuses a closed world
        self._poses, self._placed = poses, False

    def _placed_world(self) -> World2D:
        """The world with the robots where they are: placed on the first cast after a move (a
        stacked group casts in its own world, ``cast_stack``, and never places them here)."""
        world = self._built()
        if not self._placed:
            world.place(self._poses)
            self._placed = True
        return world

    def _built(self) -> World2D:
        if self._world is None:
            raise FctlError("the native world is not built (call build() first) or is closed")
        return self._world


def kernel_for(scenario: Scenario, kernel: str) -> str:
    """``kernel``, with ``auto`` settled the way ``fctl.fast`` settles it: numba when the run
    casts enough rays to pay for loading it (``AUTO_MIN_RAYS``: the obstacle fan and one line of
    sight a robot a tick), or when this process has numba loaded already; numpy otherwise. Both
    give the same bits, so the choice changes how long a run takes, never what it computes."""
    if kernel != "auto":
        return kernel
    from fctl import fast

    sc = scenario
    ticks = sc.duration * sc.timing.control_rate
    rays = ticks * len(sc.team.poses) * ((sc.obstacle.rays if sc.obstacle.enabled else 0) + 1)
    loaded = fast.ON or "fctl.world2d.compiled" in sys.modules
    return "auto" if loaded or rays >= AUTO_MIN_RAYS else "numpy"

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
import weakref
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from fctl.choices import KINEMATIC
from fctl.engine.backend import RayHits, cast_each
from fctl.geometry import FloatArray
from fctl.registry.drives import drive_groups
from fctl.sim.dynamics import KinematicDynamics, PhysicsDynamics, integrate_unicycle
from fctl.sim.quiet import import_pybullet  # imports nothing until called

if TYPE_CHECKING:
    from fctl.scenario.spec import Scenario
    from fctl.sim.build import BuiltScene

Connect = Callable[[float, int], int]


def substeps_per_tick(control_rate: float, physics_rate: float) -> int:
    # Physics steps must tile the control period exactly: the physics rate is raised to the
    # nearest whole multiple of the control rate (240 Hz under a 50 Hz controller: 250 Hz).
    return max(1, math.ceil(physics_rate / control_rate - 1e-9))


@dataclass(eq=False)
class SharedScene:
    """One kinematic scene in one client, built once for the members of a group that would
    each build it alike (``PyBulletBackend.share``). Its bodies hold one member's poses at a
    time: ``holder`` is that member's backend (``None``: the start poses they were loaded at,
    ``start``; ``MOVED``: nobody's), and a member writes its own before it casts."""

    client: int
    scene: BuiltScene
    start: bytes
    key: tuple[object, ...]  # what build makes the scene of besides the start poses
    users: int = 1
    holder: object | None = None


MOVED = object()  # SharedScene.holder: the bodies hold no member's current poses
_SHARED = "pybullet kinematic scenes"  # this backend's list in a group's registry (share)
_SPARES = "pybullet spare clients"  # its SpareClients there


class SpareClients:
    """Clients of a registry's ended members, emptied (``resetSimulation``), for the next
    member's build instead of a connect, ~11 ms and 30 MB that the kernel zeroes (an
    environment's every reset, a member reset alone). An emptied client builds the same
    bodies with the same ids, and they cast and step bit for bit as in a new one
    (tests/sim/test_spare_clients.py). At most ``KEEP`` are kept; the others, and all of them
    at ``close`` (``fctl.engine.backend.release_scenes``) or once nothing holds the registry,
    are disconnected."""

    KEEP = 2

    def __init__(self) -> None:
        self._clients: list[int] = []
        self._finalizer = weakref.finalize(self, _disconnect_all, self._clients)

    def park(self, client: int) -> bool:
        """Empty ``client`` and keep it; False (the caller disconnects it) when full or closed."""
        if len(self._clients) >= self.KEEP or not self._finalizer.alive:
            return False
        p = import_pybullet()
        try:
            p.resetSimulation(physicsClientId=client)
        except p.error:  # a client PyBullet cannot empty is not kept (a close must not raise)
            return False
        self._clients.append(client)
        return True

    def take(self) -> int | None:
        """A kept client, empty; its physics settings are to be set again (``build.configure``:
        ``resetSimulation`` puts some back at PyBullet's defaults). None: none kept."""
        p = import_pybullet()
        while self._clients:
            client = self._clients.pop()
            if p.isConnected(physicsClientId=client):  # else a caller disconnected it
                return client
        return None

    def close(self) -> None:
        self._finalizer()


def _disconnect_all(clients: list[int]) -> None:
    p = import_pybullet()
    for client in clients:
        if p.isConnected(physicsClientId=client):
            p.disconnect(physicsClientId=client)
    clients.clear()


class PyBulletBackend:
    """A PyBullet client holding one scenario's world and team."""

    def __init__(self, connect: Connect | None = None) -> None:
        self._connect = connect
        self.client = -1
        self._dynamics: object | None = None
        self._ids = np.zeros(0, dtype=np.int64)
        self.scene: BuiltScene | None = None
        self._cast: Callable[[int, FloatArray, FloatArray], RayHits] | None = None
        self._scenes: dict[str, Any] | None = None  # a group's registry (share)
        self._shared: SharedScene | None = None  # the scene this backend builds into with others
        self._moved = False  # advanced since build (a shared scene's start poses are not its own)
        self._pending: tuple[list[list[float]], list[list[float]]] | None = None  # advance_stack's frames

    def share(self, scenes: dict[str, Any]) -> None:
        """Build a kinematic scene into a client of ``scenes`` that already holds it, as loaded
        at the same start poses, instead of a client of its own (a group's members: 30 MB and
        ~12 ms of connecting and loading each). The bodies and their ids are those it would
        build alone; before every cast it writes its own poses into them, the same numbers and
        calls as its ``advance`` does, so its rays hit what they hit alone, bit for bit. A client
        whose last member closed stays in ``scenes``, emptied, for the next build
        (``SpareClients``)."""
        self._scenes = scenes

    def build(self, scenario: Scenario) -> FloatArray:
        from fctl.sim import build, rays

        p = import_pybullet()
        # Bound once: an import statement in cast() costs a few microseconds every tick.
        self._cast = rays.cast
        sc = scenario
        dt = 1.0 / sc.timing.control_rate
        substeps = substeps_per_tick(sc.timing.control_rate, sc.timing.physics_rate)
        kinematic = sc.dynamics == KINEMATIC
        poses = np.array(sc.team.poses, dtype=float)
        # A mixed team: each robot's body and wheels are its own profile's.
        own = sc.robot_profiles() if sc.mixed else None
        drives = drive_groups(sc)  # each robot's drive model moves it
        self._moved, self._pending = False, None
        shared = self._scenes.setdefault(_SHARED, []) if self._scenes is not None and kinematic and self._connect is None else None
        key = (sc.world, sc.robot, own, len(poses), dt / substeps, sc.timing.solver_iterations)
        start = poses.tobytes()
        found = next((s for s in shared if s.holder is None and s.start == start and s.key == key), None) if shared is not None else None
        if found is not None:
            # The bodies are as this member would load them: nothing to build, nothing to write.
            found.users += 1
            self._shared, self.client, self.scene = found, found.client, found.scene
            self._ids = np.array(found.scene.robots, dtype=np.int64)
            self._dynamics = KinematicDynamics(found.scene, dt, drives)
            self._poses = poses
            return poses
        spares = self._spares()
        spare = spares.take() if spares is not None else None
        if spare is not None:
            build.configure(spare, dt / substeps, sc.timing.solver_iterations)
            self.client = spare
        else:
            connect = self._connect or build.connect
            self.client = connect(dt / substeps, sc.timing.solver_iterations)
        scene = build.build_scene(self.client, sc.world, sc.robot, poses, kinematic, own)
        self.scene = scene
        self._ids = np.array(scene.robots, dtype=np.int64)
        if kinematic:
            self._dynamics = KinematicDynamics(scene, dt, drives)
        else:
            self._dynamics = PhysicsDynamics(scene, sc.robot, substeps, own, drives)
            poses = build.read_poses(scene)
        # Ray tests see a body only once its bounding box is in the broadphase; before the first
        # physics step that needs an explicit pass, or the first sample would miss every robot.
        p.performCollisionDetection(physicsClientId=self.client)
        self._poses = poses
        if shared is not None:
            self._shared = SharedScene(self.client, scene, start, key)
            shared.append(self._shared)
        return poses

    @property
    def robot_ids(self) -> NDArray[np.int64]:
        return self._ids

    def cast(self, starts: FloatArray, ends: FloatArray) -> RayHits:
        assert self._cast is not None, "build() first"
        shared = self._shared
        if shared is not None and shared.holder is not self and (self._moved or shared.holder is not None):
            self._show(shared)
        return self._cast(self.client, starts, ends)

    def _show(self, shared: SharedScene) -> None:
        """This member's current poses into the shared bodies, as its advance writes them."""
        from fctl.sim import build

        if self._pending is not None:
            pos, quat = self._pending
            reset, client = build.p.resetBasePositionAndOrientation, self.client
            for body, position, q in zip(shared.scene.robots, pos, quat, strict=True):
                reset(body, position, q, physicsClientId=client)
            self._pending = None
        else:
            self._dynamics.write(self._poses)  # type: ignore[union-attr]
        shared.holder = self

    def advance(self, v: FloatArray, omega: FloatArray, vy: FloatArray | None = None) -> FloatArray:
        assert self._dynamics is not None, "build() first"
        self._poses = self._dynamics.advance(self._poses, v, omega, vy)  # type: ignore[attr-defined]
        if self._shared is not None:
            self._moved, self._pending, self._shared.holder = True, None, self
        return self._poses

    def close(self) -> None:
        p = import_pybullet()
        shared, self._shared = self._shared, None
        if shared is not None:
            shared.users -= 1
            if shared.users > 0:  # the others still cast in it
                self.client = -1
                return
            if self._scenes is not None and shared in self._scenes.get(_SHARED, ()):
                self._scenes[_SHARED].remove(shared)
        if self.client >= 0 and p.isConnected(physicsClientId=self.client):
            spares = self._spares()
            if spares is None or not spares.park(self.client):
                p.disconnect(physicsClientId=self.client)
        self.client = -1

    def _spares(self) -> SpareClients | None:
        """The registry's spare clients (None: no registry, or a caller's own connect)."""
        if self._scenes is None or self._connect is not None:
            return None
        spares: SpareClients | None = self._scenes.get(_SPARES)
        if spares is None:
            spares = self._scenes[_SPARES] = SpareClients()
        return spares

    # Each member casts in its own client, or its own poses in a shared one (cast).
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
                _wrote(members[m], new[m * n : (m + 1) * n])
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
            member = members[m]
            if member._shared is not None:
                # Written before its next cast (cast), the same frames in the same calls: the
                # bodies it shares hold one member's poses at a time.
                member._poses, member._pending, member._moved = new[lo : lo + n], (pos[lo : lo + n], quat[lo : lo + n]), True
                member._shared.holder = MOVED
                continue
            for i, body in enumerate(scene.robots):
                reset(body, pos[lo + i], quat[lo + i], physicsClientId=client)
        return new


def _wrote(member: PyBulletBackend, poses: FloatArray) -> None:
    """``advance_stack`` wrote ``member``'s poses into its (maybe shared) bodies itself."""
    if member._shared is not None:
        member._poses, member._pending, member._moved = poses, None, True
        member._shared.holder = member

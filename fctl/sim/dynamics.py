"""Moving the robots: exact unicycle integration (``kinematic``) or PyBullet wheels (``physics``).

Both take the saturated commands (v, omega) of one control period and return the poses at its
end. ``kinematic`` is the paper's model, eq. (1), integrated exactly for constant commands over
the period; the poses are written into PyBullet so rays, contacts and images come from it.
``physics`` turns the commands into wheel speeds for PyBullet's velocity motors and steps the
physics at its own rate.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.errors import FctlError
from fctl.geometry import FloatArray, wrap
from fctl.registry.drives import DEFAULT_DRIVE, Actuator, DriveCommand, DriveGroup, step_team

if TYPE_CHECKING:
    from fctl.scenario.robot import RobotProfile
    from fctl.sim.build import BuiltScene


def integrate_unicycle(poses: FloatArray, v: FloatArray, omega: FloatArray, dt: float) -> FloatArray:
    """Poses after ``dt`` of constant (v, omega), exact (no singularity at omega = 0)."""
    if fast.ON and isinstance(v, np.ndarray) and isinstance(omega, np.ndarray):
        return fast.twins.integrate_unicycle(poses, v, omega, float(dt))  # type: ignore[union-attr,no-any-return]
    half = 0.5 * omega * dt
    chord = v * dt * _sinc(half / np.pi)
    mid = poses[:, 2] + half
    out = np.empty_like(poses)
    out[:, 0] = poses[:, 0] + chord * np.cos(mid)
    out[:, 1] = poses[:, 1] + chord * np.sin(mid)
    out[:, 2] = wrap(poses[:, 2] + omega * dt)
    return out


def _sinc(x: FloatArray) -> FloatArray:
    """np.sinc(x), sin(pi x) / (pi x) and 1 at x = 0: its own arithmetic, without the Python
    around it (asanyarray, finfo), so sin(h)/h is finite at h = 0 and bit for bit np.sinc's."""
    y = np.pi * np.asarray(x)
    if y.dtype != np.float64:  # another precision: numpy's own, its stand-in for zero included
        return np.sinc(x)  # type: ignore[no-any-return]
    y = np.where(y, y, _EPS)
    return np.sin(y) / y  # type: ignore[no-any-return]


_EPS = np.finfo(np.float64).eps  # np.sinc's stand-in for a zero argument


class KinematicStep:
    """Each robot's drive's exact kinematic step (``fctl.registry.drives``): the poses after one
    control period, nothing written anywhere. A differential-drive team's is
    ``integrate_unicycle``. Both backends' kinematic runs step through it (PyBullet's
    ``KinematicDynamics`` and ``fctl.world2d.backend``), so their poses agree bit for bit."""

    def __init__(self, dt: float, groups: Sequence[DriveGroup] | None = None) -> None:
        self.dt = dt
        # A team of the built-in differential drive alone (every shipped mission) steps by
        # integrate_unicycle directly: its registered step, without a command per tick.
        self._groups = None if groups is None or _unicycle_team(groups) else groups

    @property
    def unicycle(self) -> bool:
        """Whether this is ``integrate_unicycle`` itself (a team of the built-in differential drive)."""
        return self._groups is None

    def __call__(self, poses: FloatArray, v: FloatArray, omega: FloatArray, vy: FloatArray | None = None) -> FloatArray:
        if self._groups is None:
            return integrate_unicycle(poses, v, omega, self.dt)
        lateral = np.zeros(len(v)) if vy is None else vy
        return step_team(self._groups, poses, DriveCommand(v, omega, lateral), self.dt)


class KinematicDynamics:
    """``KinematicStep``, the poses written into PyBullet."""

    def __init__(self, scene: BuiltScene, dt: float, groups: Sequence[DriveGroup] | None = None) -> None:
        from fctl.sim import build

        self.scene = scene
        self.dt = dt
        self._write = build.PoseWriter(scene)
        self._step = KinematicStep(dt, groups)

    def advance(self, poses: FloatArray, v: FloatArray, omega: FloatArray, vy: FloatArray | None = None) -> FloatArray:
        if self._step.unicycle:  # the step and the pose frames in one compiled call, where it can
            new = self._write.stepped(poses, v, omega, self.dt)
            if new is not None:
                return new
        new = self._step(poses, v, omega, vy)
        self._write(new)
        return new

    def write(self, poses: FloatArray) -> None:
        """The poses into PyBullet, as ``advance`` writes them."""
        self._write(poses)


class PhysicsDynamics:
    """``profiles`` (one per robot, a mixed team) turns each robot's commands into wheel speeds
    and motor torques with its own wheels; without it every robot has ``profile``'s. ``groups``:
    the team's drives (``fctl.registry.drives``), each driving its robots' joints (None: every
    robot a differential drive)."""

    def __init__(
        self,
        scene: BuiltScene,
        profile: RobotProfile,
        substeps: int,
        profiles: Sequence[RobotProfile] | None = None,
        groups: Sequence[DriveGroup] | None = None,
    ) -> None:
        from fctl.sim.quiet import import_pybullet

        p = import_pybullet()

        from fctl.sim import build

        self.scene = scene
        self.profile = profile
        self.substeps = substeps
        self._p = p
        self._drive = build.drive
        self._read = build.read_poses
        self.client = scene.client
        self._wheels = _own_wheels(profiles) if profiles else None
        self._actuators: list[tuple[NDArray[np.int64] | None, Actuator]] | None = None
        if groups is not None:
            self._actuators = []
            for g in groups:
                if g.drive.physics is None:
                    raise FctlError(f"the drive {g.drive.name!r} ({g.drive.origin}) has no physics model: run it with integration kinematic")
                self._actuators.append((g.rows, g.drive.physics(scene, g.rows, g.profiles)))

    def advance(self, poses: FloatArray, v: FloatArray, omega: FloatArray, vy: FloatArray | None = None) -> FloatArray:
        if self._actuators is not None:
            cmd = DriveCommand(v, omega, np.zeros(len(v)) if vy is None else vy)
            for rows, actuator in self._actuators:
                actuator.command(cmd if rows is None else DriveCommand(v[rows], omega[rows], cmd.vy[rows]))
            for _ in range(self.substeps):
                for _, actuator in self._actuators:
                    actuator.substep()
                self._p.stepSimulation(physicsClientId=self.client)
            return self._read(self.scene)
        if self._wheels is not None:
            radius, half_track, torque = self._wheels
            half = half_track * omega  # RobotProfile.wheel_speeds, with each robot's wheels
            self._drive(self.scene, (v - half) / radius, (v + half) / radius, torque)
        else:
            w_left, w_right = self.profile.wheel_speeds(v, omega)
            self._drive(self.scene, w_left, w_right, self.profile.wheel_torque_max)
        for _ in range(self.substeps):
            self._p.stepSimulation(physicsClientId=self.client)
        return self._read(self.scene)


def _unicycle_team(groups: Sequence[DriveGroup]) -> bool:
    """Whether the team is one group of the built-in differential drive, whose step is
    ``integrate_unicycle`` of (v, omega)."""
    return len(groups) == 1 and groups[0].rows is None and groups[0].drive.name == DEFAULT_DRIVE and groups[0].drive.builtin


def _own_wheels(profiles: Sequence[RobotProfile]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Each robot's wheel radius, half track width and motor torque limit (N,)."""
    return (
        np.array([p.wheel_radius for p in profiles], dtype=float),
        0.5 * np.array([p.track_width for p in profiles], dtype=float),
        np.array([p.wheel_torque_max for p in profiles], dtype=float),
    )

"""The differential drive: two driven wheels on one axle, commands (v, omega), the paper's eq. (1).

Saturation keeps the commanded curvature (``fctl.controllers.saturate``, or its numba twin);
kinematic integration is the exact unicycle step (``fctl.sim.dynamics.integrate_unicycle``);
physics drives the two wheel joints' velocity motors (``fctl.sim.build.drive``). These are the
functions the engine called before drives were plug-ins, called in the same order, so every
run of a differential-drive team is bit for bit what it was.

A velocity command (vx, vy) of a law (``command="velocity"``) is realised by the off-axis point
transformation: the point ``offset`` metres ahead of the axle centre is a holonomic point of the
unicycle, and driving it at (vx, vy) (in the robot's frame) takes ``v = vx`` and
``omega = vy / offset``. The robot's pose still refers to the axle centre.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.controllers.saturate import saturate as saturate_unicycle
from fctl.geometry import FloatArray
from fctl.registry.drives import DriveCommand, Setting, register_drive
from fctl.sim.dynamics import integrate_unicycle

# The profile values the saturation reads, in the order the twin takes them (limit_rows).
LIMITS = ("v_max", "omega_max", "wheel_speed_max", "wheel_radius", "track_width", "accel_max", "alpha_max")


def saturate(cmd: DriveCommand, prev: DriveCommand, dt: float, p: Any, state: dict[str, Any]) -> DriveCommand:
    """Speed, turn rate, wheel speed and acceleration limits, keeping the curvature."""
    v, omega = np.asarray(cmd.v, dtype=float), np.asarray(cmd.omega, dtype=float)
    # The profile's limits never change during a run: read once, as each path takes them.
    if fast.ON:
        rows = state.get("fast_limits")
        if rows is None:
            rows = state["fast_limits"] = limit_rows(p, len(prev.v))
        tw: Any = fast.twins
        v_out, w_out = tw.saturate_rows(v, omega, prev.v, prev.omega, dt, rows)
    else:
        limits = state.get("limits") or state.setdefault("limits", tuple(getattr(p, k) for k in LIMITS))
        v_out, w_out = saturate_unicycle(v, omega, prev.v, prev.omega, dt, *limits)
    return DriveCommand(v_out, w_out, prev.vy)


def limit_rows(p: Any, n: int) -> FloatArray:
    """``LIMITS`` as the rows of one (7, N) array, as the twin takes them (one argument, not
    seven: a compiled call's cost on a small team is mostly its arguments)."""
    return np.array([np.broadcast_to(np.asarray(getattr(p, k), dtype=float), (n,)) for k in LIMITS])


def step(poses: FloatArray, cmd: DriveCommand, dt: float, p: Any) -> FloatArray:
    """The exact unicycle step."""
    return integrate_unicycle(poses, cmd.v, cmd.omega, dt)


def velocity(vx: FloatArray, vy: FloatArray, p: Any) -> DriveCommand:
    """(vx, vy) of the point ``offset`` ahead of the axle, in the robot's frame -> (v, omega)."""
    return DriveCommand(np.asarray(vx, dtype=float), np.asarray(vy, dtype=float) / p.offset, np.zeros(len(vx)))


class Wheels:
    """The two wheel motors of each robot: wheel speeds from (v, omega) with each robot's own
    wheels, torque-limited to its ``wheel_torque_max``."""

    def __init__(self, scene: Any, rows: NDArray[np.int64] | None, profiles: Sequence[Any]) -> None:
        from fctl.sim import build

        self._drive = build.drive
        first = profiles[0]
        self.scene = scene
        if rows is not None:  # some robots of a team of several drives: a scene of only them
            joints = scene.wheel_joints_each or ((scene.left_joint, scene.right_joint),) * len(scene.robots)
            self.scene = dataclasses.replace(
                scene, robots=tuple(scene.robots[i] for i in rows), wheel_joints_each=tuple(joints[i] for i in rows)
            )
        self.profile = first if rows is None and all(q == first for q in profiles) else None
        self.radius = np.array([q.wheel_radius for q in profiles], dtype=float)
        self.half_track = 0.5 * np.array([q.track_width for q in profiles], dtype=float)
        self.torque = np.array([q.wheel_torque_max for q in profiles], dtype=float)
        self.torque_max = first.wheel_torque_max  # a drive setting: read once, not every tick

    def command(self, cmd: DriveCommand) -> None:
        v, omega = cmd.v, cmd.omega
        if self.profile is not None:
            w_left, w_right = self.profile.wheel_speeds(v, omega)
            self._drive(self.scene, w_left, w_right, self.torque_max)
        else:
            half = self.half_track * omega  # RobotProfile.wheel_speeds, with each robot's wheels
            self._drive(self.scene, (v - half) / self.radius, (v + half) / self.radius, self.torque)

    def substep(self) -> None:
        return None


register_drive(
    "diffdrive",
    saturate=saturate,
    step=step,
    physics=Wheels,
    settings={
        "wheel_speed_max": Setting(None, "angular_speed", "positive", "top wheel speed"),
        "wheel_torque_max": Setting(None, "torque", "positive", "motor torque limit of each wheel"),
        "offset": Setting(0.1, "length", "positive", "distance ahead of the axle of the point a velocity command drives"),
    },
    joints=("left_wheel_joint", "right_wheel_joint"),
    accepts=("unicycle", "velocity"),
    velocity=velocity,
    doc="two driven wheels on one axle: commands (v, omega), the unicycle of eq. (1)",
)

"""The car-like (Ackermann) drive: speed and steering angle, the bicycle model.

The pose is the rear axle's centre. A unicycle law's (v, omega) asks for the curvature
omega / v, which the car realises with the steering angle ``delta = atan(wheelbase omega / v)``
(at v = 0 the wheels hold their angle: a car cannot turn on the spot). Saturation: ``delta``
within ``steer_max`` and moving at most ``steer_rate_max`` per second; ``v`` within ``v_max``,
within the speed at which the turn rate stays below ``omega_max``, and within ``accel_max`` of
the last speed; the turn rate is then the bicycle's, ``omega = v tan(delta) / wheelbase``
(``alpha_max`` is not used: the steering rate limits how fast the turn rate changes). With v
and delta constant over a period the rear axle drives an arc of radius wheelbase / tan(delta):
the kinematic step is the exact unicycle step with that omega.

A velocity command (vx, vy) is refused: it asks for motion no car can make (sideways), and
no rule maps it without changing what the law means.

Physics: the two rear wheels are driven by velocity motors with an electronic differential
(each at the speed of its own arc, so neither slips), the two front wheels are steered by
position motors to the Ackermann angles of their own arcs (the inner wheel turns further) and
roll freely.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.errors import ConfigError, did_you_mean
from fctl.geometry import FloatArray
from fctl.registry.drives import DriveCommand, Setting, register_drive
from fctl.sim.dynamics import integrate_unicycle

# Below this speed (m/s) a command's curvature is taken as undefined and the steering is held.
STILL = 1e-9
# Torque of the steering servos (N m): stiff enough to hold the angle against the tyres'
# cornering forces of a 2 kg car, small enough not to kick the chassis when they move.
STEER_TORQUE = 1.0


def saturate(cmd: DriveCommand, prev: DriveCommand, dt: float, p: Any, state: dict[str, Any]) -> DriveCommand:
    """Steering angle and rate, then speed (top speed, top turn rate, acceleration)."""
    v = np.where(np.isfinite(cmd.v), cmd.v, 0.0)
    w = np.where(np.isfinite(cmd.omega), cmd.omega, 0.0)
    held = state.get("delta")
    if held is None:
        held = np.zeros(len(v))
    moving = np.abs(v) > STILL
    with np.errstate(divide="ignore", invalid="ignore"):
        asked = np.where(moving, np.arctan(p.wheelbase * w / np.where(moving, v, 1.0)), held)
    asked = np.where(np.isfinite(asked), asked, held)
    delta = np.clip(asked, -p.steer_max, p.steer_max)
    turn = p.steer_rate_max * dt
    delta = np.clip(delta, held - turn, held + turn)
    state["delta"] = delta
    curvature = np.tan(delta) / p.wheelbase
    with np.errstate(divide="ignore"):
        top = np.minimum(p.v_max, np.where(curvature != 0.0, p.omega_max / np.abs(curvature), np.inf))
    v = np.clip(v, -top, top)
    step = p.accel_max * dt
    v = np.clip(v, prev.v - step, prev.v + step)
    return DriveCommand(v, v * curvature, prev.vy)


def step(poses: FloatArray, cmd: DriveCommand, dt: float, p: Any) -> FloatArray:
    """The bicycle model's exact step: the rear axle on an arc of curvature omega / v."""
    return integrate_unicycle(poses, cmd.v, cmd.omega, dt)


class Steering:
    """Rear wheel motors (electronic differential) and front steering servos."""

    def __init__(self, scene: Any, rows: NDArray[np.int64] | None, profiles: Sequence[Any]) -> None:
        from fctl.sim.quiet import import_pybullet

        self._p = p = import_pybullet()
        self.client = scene.client
        self.bodies = list(scene.robots) if rows is None else [scene.robots[i] for i in rows]
        self.joints = [_joints(p, self.client, body, prof) for body, prof in zip(self.bodies, profiles, strict=True)]
        self.wheelbase = np.array([q.wheelbase for q in profiles], dtype=float)
        self.half_track = 0.5 * np.array([q.track_width for q in profiles], dtype=float)
        self.radius = np.array([q.wheel_radius for q in profiles], dtype=float)
        self.torque = [float(q.wheel_torque_max) for q in profiles]
        self.delta = np.zeros(len(self.bodies))
        for body, j in zip(self.bodies, self.joints, strict=True):
            for link in range(-1, p.getNumJoints(body, physicsClientId=self.client)):
                p.changeDynamics(body, link, linearDamping=0.0, angularDamping=0.0, physicsClientId=self.client)
            # Revolute joints come with velocity motors holding them still: the front wheels roll free.
            p.setJointMotorControlArray(body, [j[4], j[5]], p.VELOCITY_CONTROL, targetVelocities=[0.0, 0.0], forces=[0.0, 0.0], physicsClientId=self.client)

    def command(self, cmd: DriveCommand) -> None:
        p, v, w = self._p, cmd.v, cmd.omega
        moving = np.abs(v) > STILL
        self.delta = np.where(moving, np.arctan(self.wheelbase * w / np.where(moving, v, 1.0)), self.delta)
        tan = np.tan(self.delta)
        # Each front wheel on its own arc about the rear axle's centre of turn.
        left = np.arctan2(self.wheelbase * tan, self.wheelbase - self.half_track * tan)
        right = np.arctan2(self.wheelbase * tan, self.wheelbase + self.half_track * tan)
        rear_l = (v - self.half_track * w) / self.radius
        rear_r = (v + self.half_track * w) / self.radius
        for i, (body, j) in enumerate(zip(self.bodies, self.joints, strict=True)):
            force = self.torque[i]
            p.setJointMotorControlArray(body, [j[0], j[1]], p.VELOCITY_CONTROL, targetVelocities=[float(rear_l[i]), float(rear_r[i])], forces=[force, force], physicsClientId=self.client)
            p.setJointMotorControlArray(body, [j[2], j[3]], p.POSITION_CONTROL, targetPositions=[float(left[i]), float(right[i])], forces=[STEER_TORQUE, STEER_TORQUE], physicsClientId=self.client)

    def substep(self) -> None:
        return None


JOINTS = (
    "rear_left_wheel_joint", "rear_right_wheel_joint", "front_left_steer_joint", "front_right_steer_joint",
    "front_left_wheel_joint", "front_right_wheel_joint",
)  # fmt: skip


def _joints(p: Any, client: int, body: int, profile: Any) -> tuple[int, ...]:
    """The indices of the profile's named joints in the body, in ``JOINTS`` order."""
    names = {p.getJointInfo(body, j, physicsClientId=client)[1].decode(): j for j in range(p.getNumJoints(body, physicsClientId=client))}
    found = []
    for key in JOINTS:
        name = getattr(profile, key)
        if name not in names:
            raise ConfigError(f"no joint {name!r} in {profile.urdf.name}", path=str(profile.source or profile.urdf), key=key, hint=did_you_mean(name, names))
        found.append(names[name])
    return tuple(found)


register_drive(
    "ackermann",
    saturate=saturate,
    step=step,
    physics=Steering,
    settings={
        "wheelbase": Setting(None, "length", "positive", "rear axle to front axle"),
        "steer_max": Setting(None, "angle", "positive", "largest steering angle either way"),
        "steer_rate_max": Setting(None, "angular_speed", "positive", "fastest change of the steering angle"),
        "wheel_torque_max": Setting(None, "torque", "positive", "motor torque limit of each rear wheel"),
    },
    joints=JOINTS,
    refusal="a car cannot move sideways: give the law command unicycle, or drive it with a unicycle law",
    doc="car-like: speed and steering angle, the bicycle model about the rear axle",
)

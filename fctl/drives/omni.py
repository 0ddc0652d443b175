"""The omnidirectional (holonomic) drive: commands (vx, vy, omega) in the robot's frame.

Saturation scales the whole command by one factor so that the speed |(vx, vy)| stays within
``v_max`` and the turn rate within ``omega_max`` (the path's direction and curvature are kept),
then scales the change from the last command as one vector so that the acceleration stays
within ``accel_max`` and the angular acceleration within ``alpha_max``. Kinematic integration
is exact for a body twist held constant over the period: the displacement is the body velocity
rotated by half the turn and shortened by sinc, ``dt sinc(w dt / 2) R(theta + w dt / 2) (vx, vy)``
(the unicycle step when vy = 0). A unicycle law's (v, omega) is the twist (v, 0, omega); a
velocity law's (vx, vy) is the twist (vx, vy, 0): the robot keeps its heading.

Physics: a velocity-controlled planar base. The chassis glides on the ground without friction,
and before every physics step its velocity is set (``resetBaseVelocity``) to the commanded
twist, turned into the world frame with the chassis' current heading. PyBullet has no roller
or mecanum wheel, and omni wheels built of many small passive rollers are slow and chatter on
contact; a velocity reset keeps what physics adds to the kinematic model (gravity, contacts:
walls stop the robot, other robots are pushed) while tracking the twist exactly in free space.

A planar base neither rolls nor pitches: before every step the chassis is also set level (its
yaw kept), and its roll and pitch inertia is raised to ``PLANAR_INERTIA`` so that one step's
contact impulses barely tilt it. With neither, the reset discarded the angular and vertical
velocity the contact solver had given the box, which never settled on its four ground
contacts: it rocked by about 2e-3 rad from tick to tick and sank into the ground (3 mm in 2 s,
12 mm in 30 s), and its base frame, 0.02 m below the centre of mass, strayed 5e-5 m a tick
sideways (the consensus ring's fast modes fitted 0.4 % slow). With both, a tick's step is the
commanded one to 2e-9 m (1e-13 m at a constant twist).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.controllers.saturate import HUGE_COMMAND
from fctl.geometry import FloatArray, wrap
from fctl.registry.drives import DriveCommand, register_drive

# kg m^2 about the chassis' x and y axes: 2e5 times the box's own 5.3e-3, so that a step's
# contact impulses tilt it by about 1e-7 rad (its yaw inertia is the URDF's). Levelling alone,
# with the box's own inertia, let it sink 4 cm into the ground in 30 s.
PLANAR_INERTIA = 1.0e3


def saturate(cmd: DriveCommand, prev: DriveCommand, dt: float, p: Any, state: dict[str, Any]) -> DriveCommand:
    """Speed and turn-rate limits by one common factor, then the acceleration limits."""
    vx = np.where(np.isfinite(cmd.v), cmd.v, 0.0)
    vy = np.where(np.isfinite(cmd.vy), cmd.vy, 0.0)
    w = np.where(np.isfinite(cmd.omega), cmd.omega, 0.0)
    peak = np.maximum(np.maximum(np.abs(vx), np.abs(vy)), np.abs(w))
    shrink = np.where(peak > HUGE_COMMAND, HUGE_COMMAND / np.maximum(peak, HUGE_COMMAND), 1.0)
    vx, vy, w = vx * shrink, vy * shrink, w * shrink
    speed, turn = np.hypot(vx, vy), np.abs(w)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.minimum(np.where(speed > p.v_max, p.v_max / speed, 1.0), np.where(turn > p.omega_max, p.omega_max / turn, 1.0))
    vx, vy, w = vx * scale, vy * scale, w * scale
    dx, dy, dw = vx - prev.v, vy - prev.vy, w - prev.omega
    change, lim_v, lim_w = np.hypot(dx, dy), p.accel_max * dt, p.alpha_max * dt
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.minimum(np.where(change > lim_v, lim_v / change, 1.0), np.where(np.abs(dw) > lim_w, lim_w / np.abs(dw), 1.0))
    return DriveCommand(prev.v + dx * s, prev.omega + dw * s, prev.vy + dy * s)


def step(poses: FloatArray, cmd: DriveCommand, dt: float, p: Any) -> FloatArray:
    """The exact pose after ``dt`` of the body twist (v, vy, omega)."""
    half = 0.5 * cmd.omega * dt
    shorten = dt * np.sinc(half / np.pi)  # sin(h) / h, finite at h = 0
    mid = poses[:, 2] + half
    c, s = np.cos(mid), np.sin(mid)
    out = np.empty_like(poses)
    out[:, 0] = poses[:, 0] + shorten * (cmd.v * c - cmd.vy * s)
    out[:, 1] = poses[:, 1] + shorten * (cmd.v * s + cmd.vy * c)
    out[:, 2] = wrap(poses[:, 2] + cmd.omega * dt)
    return out


def velocity(vx: FloatArray, vy: FloatArray, p: Any) -> DriveCommand:
    """A velocity command in the robot's frame: the twist (vx, vy, 0)."""
    vx = np.asarray(vx, dtype=float)
    return DriveCommand(vx, np.zeros(len(vx)), np.asarray(vy, dtype=float))


class PlanarBase:
    """The chassis set level and its velocity to the commanded twist before every physics step."""

    def __init__(self, scene: Any, rows: NDArray[np.int64] | None, profiles: Sequence[Any]) -> None:
        from fctl.sim.quiet import import_pybullet

        self._p = import_pybullet()
        self.client = scene.client
        self.bodies = list(scene.robots) if rows is None else [scene.robots[i] for i in rows]
        p = self._p
        for body in self.bodies:
            for link in range(-1, p.getNumJoints(body, physicsClientId=self.client)):
                p.changeDynamics(
                    body, link, lateralFriction=0.0, rollingFriction=0.0, spinningFriction=0.0,
                    linearDamping=0.0, angularDamping=0.0, physicsClientId=self.client,
                )  # fmt: skip
            yaw_inertia = p.getDynamicsInfo(body, -1, physicsClientId=self.client)[2][2]
            p.changeDynamics(body, -1, localInertiaDiagonal=(PLANAR_INERTIA, PLANAR_INERTIA, yaw_inertia), physicsClientId=self.client)
        self._twist = np.zeros((len(self.bodies), 3))

    def command(self, cmd: DriveCommand) -> None:
        self._twist = np.column_stack([cmd.v, cmd.vy, cmd.omega])

    def substep(self) -> None:
        p, client = self._p, self.client
        for body, (vx, vy, w) in zip(self.bodies, self._twist.tolist(), strict=True):
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
            yaw = p.getEulerFromQuaternion(orn)[2]
            level = (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))
            p.resetBasePositionAndOrientation(body, pos, level, physicsClientId=client)
            c, s = np.cos(yaw), np.sin(yaw)
            vz = p.getBaseVelocity(body, physicsClientId=client)[0][2]  # gravity keeps its share
            p.resetBaseVelocity(body, (vx * c - vy * s, vx * s + vy * c, vz), (0.0, 0.0, w), physicsClientId=client)


register_drive(
    "omni",
    saturate=saturate,
    step=step,
    physics=PlanarBase,
    accepts=("unicycle", "velocity"),
    holonomic=True,
    velocity=velocity,
    doc="holonomic base: commands (vx, vy, omega) in the robot's frame, any direction at any heading",
)

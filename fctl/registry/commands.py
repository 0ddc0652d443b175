"""What a law's command becomes on each robot's drive (``register_law(command=...)``).

A unicycle law's (v, omega) is every drive's own command (an omni base takes it as the twist
(v, 0, omega)). A velocity law's (vx, vy) is the velocity of the robot's reference point; each
drive maps it to its command by its registered ``velocity`` rule, in the robot's frame, so a
world-frame velocity is first turned by the robot's heading:

    (vx_b, vy_b) = (vx cos th + vy sin th, -vx sin th + vy cos th).

The omni drive realises (vx_b, vy_b) directly (the twist (vx_b, vy_b, 0)); the differential
drive drives its off-axis point ``offset`` ahead of the axle, v = vx_b, omega = vy_b / offset;
a drive without a rule (the car) refuses a velocity law: ``fctl check`` names the law, the
robots and the drive (``refusals``), and a scenario built in code is refused when its kernel
is made. Typical use::

    v, omega, vy = to_drive(groups, vx, vy, heading, "world")
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fctl.registry.drives import Drive, DriveGroup, FloatArray
from fctl.registry.laws import Law


def to_body(vx: FloatArray, vy: FloatArray, heading: FloatArray) -> tuple[FloatArray, FloatArray]:
    """A world-frame velocity in each robot's frame (x ahead, y to its left)."""
    c, s = np.cos(heading), np.sin(heading)
    return vx * c + vy * s, -vx * s + vy * c


def to_drive(
    groups: Sequence[DriveGroup], vx: FloatArray, vy: FloatArray, heading: FloatArray | None, frame: str
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A velocity command of every robot as its drive's (v, omega, vy).

    Robots whose drive has no velocity rule get (0, 0, 0): they never run a velocity law
    (``refusals`` keeps such a mission from running).
    """
    if frame == "world":
        if heading is None:
            raise ValueError("a world-frame velocity needs the robots' headings")
        vx, vy = to_body(vx, vy, heading)
    if len(groups) == 1 and groups[0].rows is None:
        g = groups[0]
        if g.drive.velocity is None:
            zero = np.zeros(len(vx))
            return zero, zero, zero
        cmd = g.drive.velocity(vx, vy, g.limits)
        return cmd.v, cmd.omega, cmd.vy
    v, omega, lateral = np.zeros(len(vx)), np.zeros(len(vx)), np.zeros(len(vx))
    for g in groups:
        if g.drive.velocity is None or g.rows is None:
            continue
        cmd = g.drive.velocity(vx[g.rows], vy[g.rows], g.limits)
        v[g.rows], omega[g.rows], lateral[g.rows] = cmd.v, cmd.omega, cmd.vy
    return v, omega, lateral


@dataclass(frozen=True)
class Refusal:
    """A law some robots run whose command their drive cannot realise (0-based ``robots``)."""

    law: Law
    drive: Drive
    robots: tuple[int, ...]

    @property
    def message(self) -> str:
        ids = ", ".join(str(i + 1) for i in self.robots)
        whom = f"robot {ids}" if len(self.robots) == 1 else f"robots {ids}"
        return (
            f"law {self.law.name!r} outputs a velocity (vx, vy), which {whom} cannot follow: "
            f"drive {self.drive.name!r} has no rule for a velocity command"
        )

    @property
    def hint(self) -> str:
        return self.drive.refusal or "give these robots a drive that accepts velocity commands (omni, diffdrive)"


def runs_law(law: Law, n: int, leader_avoids: bool, leaderless: bool = False) -> list[int]:
    """The robots (0-based) of a team of ``n`` whose command a law may decide: the followers,
    and the leader for an avoidance law when it avoids (its reference plays the rest); every
    robot in a leaderless team (``leader none``: robot 1 has no reference)."""
    first = 0 if leaderless or (law.slot == "avoid" and leader_avoids) else 1
    return list(range(first, n))


def refusals(laws: Sequence[Law], drives: Sequence[Drive], leader_avoids: bool, leaderless: bool = False) -> list[Refusal]:
    """Each velocity law with the robots (``drives[i]``: robot i's drive) that cannot realise
    it, one entry per law and drive, in the order the drives first appear."""
    out = []
    for law in laws:
        if law.output != "velocity":
            continue
        robots = runs_law(law, len(drives), leader_avoids, leaderless)
        by_name = {drives[i].name: drives[i] for i in robots}
        for name, drive in by_name.items():
            if drive.velocity is None:
                out.append(Refusal(law, drive, tuple(i for i in robots if drives[i].name == name)))
    return out

"""Open-loop driving: a constant (or ramped) speed and turn rate, for any robot.

``drive v=0.2 omega=0.1`` commands (v, omega) directly, whatever the robot senses: a follower
that cruises ahead of the formation, a robot that wanders while it avoids (``blend of avoid,
drive``), a scripted disturbance. Written as ramps (``omega = 0 -> 0.3 over 10s``) the command
varies in time from the robot's entry into the mode.

The law reads no measurement (``needs`` is empty), so the lost-target policy of the neighbour
sensor, which is about tracking a target, leaves it alone (``fctl.engine.kernel``). It plays
the serial slot of eq. (12): blended with avoidance it is the navigation term f_ST that
``alpha_s`` weighs against f_OA.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fctl.geometry import FloatArray
from fctl.registry.laws import LawCommand, LawInputs, Param, register_law


@register_law(
    "drive",
    own_rows=True,
    slot="serial",
    needs=(),
    params={
        "v": Param(0.1, "speed", "any", "forward speed"),
        "omega": Param(0.0, "angular_speed", "any", "turn rate, counter-clockwise positive"),
    },
    doc="drive at speed v and turn rate omega, sensing nothing (any robot, leader or follower)",
)
def drive_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    n = len(x.d)
    # Copies, not views: the blend writes into per-slot arrays it builds from these.
    return np.broadcast_to(p["v"], (n,)).astype(float), np.broadcast_to(p["omega"], (n,)).astype(float)

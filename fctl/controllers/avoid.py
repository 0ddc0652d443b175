"""Reactive obstacle avoidance, eq. (11), with alpha measured over a full turn.

alpha is the robot's heading minus the orientation theta0 of the obstacle contour, where the
contour's tangent is oriented with the obstacle on its left (so theta0 + pi/2 points into the
obstacle) and alpha is wrapped to [0, 2 pi). In [0, pi] the heading ray meets the (extended)
contour, which is the range the paper's text gives; (pi, 2 pi) are headings pointing away from
it. With this alpha, omega = -k2 cos(alpha) has the equilibria of Proposition 3: alpha = pi/2
(facing the obstacle, unstable) and alpha = 3 pi/2 (facing away, stable).

Speed: v = k1 cos(2 alpha) where the heading ray meets the contour (the robot backs off when it
faces the contour within 45 degrees of head-on) and v = k1 where it does not, so that the
behaviour pushes the robot away from the contour instead of reversing it back into it. Both
pieces agree at alpha = 0 and alpha = pi, so v is continuous. Derivation: docs/paper-notes.md.

``band`` (a hysteresis): Proposition 3 reads the contour from the robot's centre, but the sensor looks
from its mount (0.095 m ahead on the shipped profiles), and turning away swings the mount out of
range: avoidance then goes in and out along the range's edge. With a band h > 0 a contour
engages avoidance only once it is nearer than range - h, and avoidance stays on while anything
is in sight (``ObstacleSensorModel.engaged``). The default 0 engages on any contour in sight.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fctl import fast
from fctl.geometry import FloatArray
from fctl.registry.laws import LawCommand, LawInputs, Param, register_law


def avoid(
    alpha: FloatArray, k1: FloatArray, k2: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Commands (v, omega) of eq. (11) for alpha in [0, 2 pi)."""
    a = np.mod(alpha, 2.0 * np.pi)
    facing = a <= np.pi
    v = np.where(facing, k1 * np.cos(2.0 * a), k1)
    omega = -k2 * np.cos(a)
    return v, omega


def _check_band(term: Any) -> None:
    """A band as wide as the sensor's range: no contour is ever near enough to engage."""
    reach = term.ctx.obstacle_range
    if any(h >= reach for h in term.values("band")):
        term.warning(
            "never-fires",
            f"avoid band reaches the obstacle sensor's range ({reach:g} m): avoidance never engages",
            hint="keep the band a few centimetres, well below the range",
        )


@register_law(
    "avoid",
    own_rows=True,
    compilable=True,
    slot="avoid",
    needs=("obstacle",),
    params={
        "k1": Param(0.1, "none", "positive", "speed gain of eq. (11)"),
        "k2": Param(0.5, "none", "positive", "turn gain of eq. (11)"),
        "band": Param(
            0.0,
            "length",
            "nonnegative",
            "hysteresis of avoidance: it engages at a contour nearer than range - band, and stays on while one is in sight",
            ramp=False,
            recorded_at_default=False,  # 0 is avoidance as it was before the band existed
        ),
    },
    doc="obstacle avoidance, eq. (11): turn away from the nearest contour (Proposition 3)",
    check=_check_band,
)
def avoid_law(x: LawInputs, p: Mapping[str, FloatArray]) -> LawCommand:
    if fast.ON:
        tw: Any = fast.twins
        return tw.avoid(x.alpha, p["k1"], p["k2"])  # type: ignore[no-any-return]
    return avoid(x.alpha, p["k1"], p["k2"])

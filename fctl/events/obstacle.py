"""``obstacle [within R] [hysteresis H]``: the nearest obstacle hit is closer than R.

Without R, any hit (R is the obstacle sensor's range). With hysteresis the event, once true,
stays true until the distance reaches R + H.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fctl.registry.events import (
    Arg,
    EventContext,
    logged_obstacle,
    obstacle_sensor_range,
    register_event,
)
from fctl.registry.laws import BoolArray


def _check(c: Any) -> None:
    if c.needs_obstacle_sensor() and c.value is not None and c.value > c.ctx.obstacle_range:
        c.warning(
            "guard-range",
            f"'obstacle within {c.value:g}' reaches beyond the obstacle sensor's range "
            f"({c.ctx.obstacle_range:g} m): it fires on any hit, as 'obstacle' would",
            c.node.value or c.node,
            hint="lower the threshold or raise 'obstacle range=...'",
        )


@register_event(
    "obstacle",
    own_rows=True,
    compilable=True,
    syntax="obstacle [within {value}] [hysteresis {hysteresis}]",
    value=Arg("length", "positive", default=obstacle_sensor_range, label="obstacle within"),
    hysteresis=Arg("length", "nonnegative", default=0.0, label="hysteresis"),
    describe="obstacle within {value:g}",
    logged=logged_obstacle,
    check=_check,
    threshold=("obstacle", True),
    doc="the nearest obstacle hit is closer than R (default: the sensor's range, i.e. any hit)",
)
def obstacle(ctx: EventContext) -> BoolArray:
    ev = ctx.event
    limit = np.where(ctx.latch, ev.value + ev.hysteresis, ev.value)
    return ctx.obs.obstacle < limit

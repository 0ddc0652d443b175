"""``clear [of R] [for T] [hysteresis H]``: no obstacle hit closer than R for T seconds.

Without R, no hit within the sensor's range; without T, at once. Hysteresis widens R while the
event is false (an obstacle must retreat beyond R + H before the clock starts).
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
            f"'clear of {c.value:g}' reaches beyond the obstacle sensor's range "
            f"({c.ctx.obstacle_range:g} m): no sensor reading can tell it is clear that far",
            c.node.value or c.node,
            hint="lower the threshold or raise 'obstacle range=...'",
        )
    if c.duration is not None and c.duration >= c.ctx.duration:
        c.warning(
            "never-fires",
            f"clear for {c.duration:g} s never passes: the mission lasts {c.ctx.duration:g} s",
        )


@register_event(
    "clear",
    own_rows=True,
    compilable=True,
    syntax="clear [of {value}] [for {duration}] [hysteresis {hysteresis}]",
    value=Arg("length", "positive", default=obstacle_sensor_range, label="clear of"),
    duration=Arg("time", "nonnegative", default=0.0, label="clear ... for"),
    hysteresis=Arg("length", "nonnegative", default=0.0, label="hysteresis"),
    describe="clear of {value:g} for {duration:g}s",
    logged=logged_obstacle,
    check=_check,
    threshold=("obstacle", False),
    doc="no hit closer than R (default: the range) for T (default 0)",
)
def clear(ctx: EventContext) -> BoolArray:
    ev = ctx.event
    limit = np.where(ctx.latch, ev.value, ev.value + ev.hysteresis)
    near = ctx.obs.obstacle < limit
    last_near = ctx.memory.get("last_near", np.full(ctx.n, -np.inf))
    last_near = np.where(near, ctx.t, last_near)
    ctx.memory["last_near"] = last_near
    return (ctx.t - last_near) >= ev.duration - 1e-9

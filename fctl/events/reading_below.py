"""``reading F < X``: a registered sensor's field is below a threshold.

``F`` is a field of one of the mission's sensor instances (``gps.x``, ``uwb.d``), ``X`` a number
in the field's own unit (``reading gps.x < 4m``, ``reading cam.bearing < 10deg``). A field with
one value per other robot (``uwb.d``, (N, N)) is judged by its least value over the robots
measured: ``reading uwb.d < 0.5m`` holds when some robot is measured nearer than 0.5 m. A value
not measured (NaN: no sample yet, out of range, dropped, a robot without the sensor) never
makes the event true. With ``hysteresis H`` the event, once true, stays true until the reading
reaches X + H. ``reading F > X`` (``reading_above``) is its mirror.
"""

from __future__ import annotations

import numpy as np

from fctl.registry.events import (
    EventContext,
    reading_declaration,
    reading_per_robot,
    register_event,
)
from fctl.registry.laws import BoolArray


@register_event(
    "reading_below",
    own_rows=True,
    **reading_declaration("<"),
    doc="a sensor field (its least measured value, for one per other robot) is below X",
)
def reading_below(ctx: EventContext) -> BoolArray:
    threshold = np.where(ctx.latch, ctx.event.value + ctx.event.hysteresis, ctx.event.value)
    return reading_per_robot(ctx, "min") < threshold  # NaN compares false: not measured

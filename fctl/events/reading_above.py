"""``reading F > X``: a registered sensor's field is above a threshold.

``F`` is a field of one of the mission's sensor instances (``gps.x``, ``uwb.d``), ``X`` a number
in the field's own unit (``reading gps.x > 4m``). A field with one value per other robot
(``uwb.d``, (N, N)) is judged by its greatest value over the robots measured: ``reading uwb.d >
2m`` holds when some robot is measured farther than 2 m. A value not measured (NaN) never makes
the event true. With ``hysteresis H`` the event, once true, stays true until the reading falls
to X - H. ``reading F < X`` (``reading_below``) is its mirror.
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
    "reading_above",
    own_rows=True,
    **reading_declaration(">"),
    doc="a sensor field (its greatest measured value, for one per other robot) is above X",
)
def reading_above(ctx: EventContext) -> BoolArray:
    threshold = np.where(ctx.latch, ctx.event.value - ctx.event.hysteresis, ctx.event.value)
    return reading_per_robot(ctx, "max") > threshold  # NaN compares false: not measured

"""``converged [within E] [hysteresis H]``: the formation position error is below E (0.05 m)."""

from __future__ import annotations

from typing import Any

import numpy as np

from fctl.registry.events import Arg, EventContext, register_event
from fctl.registry.laws import BoolArray

# The error (m) below which "converged" holds when no tolerance is written; the language's
# ``expect converged`` uses the same (fctl.dsl.schema.DEFAULT_CONVERGED_TOLERANCE).
DEFAULT_TOLERANCE = 0.05


def _logged(ctx: EventContext, i: int) -> dict[str, Any]:
    return {"position_error": float(ctx.obs.position_error[i])}


@register_event(
    "converged",
    own_rows=True,
    compilable=True,
    syntax="converged [within {value}] [hysteresis {hysteresis}]",
    value=Arg("length", "positive", default=DEFAULT_TOLERANCE, label="converged"),
    hysteresis=Arg("length", "nonnegative", default=0.0, label="hysteresis"),
    describe="converged within {value:g}",
    logged=_logged,
    threshold=("error", True),
    doc="the robot's formation position error is below E (default 0.05 m)",
)
def converged(ctx: EventContext) -> BoolArray:
    ev = ctx.event
    limit = np.where(ctx.latch, ev.value + ev.hysteresis, ev.value)
    return ctx.obs.position_error < limit

"""``target found``: the neighbour sensor measures the robot's target."""

from __future__ import annotations

from typing import Any

from fctl.registry.events import EventContext, register_event
from fctl.registry.laws import BoolArray


def _logged(ctx: EventContext, i: int) -> dict[str, Any]:
    return {"lost": bool(ctx.obs.lost[i])}


@register_event(
    "found",
    own_rows=True,
    compilable=True,
    stateless=True,
    syntax="target found",
    describe="target found",
    logged=_logged,
    threshold=("lost", False),
    doc="the neighbour sensor measures the target",
)
def found(ctx: EventContext) -> BoolArray:
    return ~ctx.obs.lost

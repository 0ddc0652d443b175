"""``target lost``: the neighbour sensor does not measure the robot's target."""

from __future__ import annotations

from typing import Any

from fctl.registry.events import EventContext, register_event
from fctl.registry.laws import BoolArray


def _logged(ctx: EventContext, i: int) -> dict[str, Any]:
    return {"lost": bool(ctx.obs.lost[i])}


@register_event(
    "lost",
    own_rows=True,
    compilable=True,
    stateless=True,
    syntax="target lost",
    describe="target lost",
    logged=_logged,
    threshold=("lost", True),
    doc="the neighbour sensor does not measure the target",
)
def lost(ctx: EventContext) -> BoolArray:
    return ctx.obs.lost.copy()

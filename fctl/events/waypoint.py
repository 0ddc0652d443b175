"""``waypoint N reached`` / ``waypoint last reached``: the leader has reached a waypoint.

Waypoints are numbered from 1 in the language and stored from 0 in the model (-1: the last).
Only the leader knows them; the others learn it through the formation (``source="leader"``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fctl.automaton.model import Event
from fctl.registry.events import Arg, CompileContext, EventContext, register_event
from fctl.registry.laws import BoolArray


def _compile(numbers: Mapping[str, Any], ctx: CompileContext) -> tuple[float, float]:
    index = numbers.get("value")
    return (float(index - 1) if index is not None else -1.0), 0.0


def _describe(ev: Event) -> str:
    return "waypoint last reached" if ev.value < 0 else f"waypoint {int(ev.value) + 1} reached"


def _logged(ctx: EventContext, i: int) -> dict[str, Any]:
    return {"waypoints_reached": ctx.obs.waypoints_reached}


def _check(c: Any) -> None:
    if c.ctx.waypoints is None:
        c.error(
            "leader",
            "a waypoint event needs a leader with waypoints",
            hint="add 'leader waypoints (x, y), ...'",
        )
    elif c.value is not None and c.value > c.ctx.waypoints:
        c.error(
            "leader",
            f"waypoint {c.value} does not exist: the leader has {c.ctx.waypoints}",
            c.node.value or c.node,
        )


@register_event(
    "waypoint",
    syntax="waypoint ({value} | last) reached",
    value=Arg("none", "index", integer=True, label="waypoint"),
    describe=_describe,
    compile=_compile,
    logged=_logged,
    check=_check,
    scopes=(),
    scope_hint="waypoints are always the leader's",
    source="leader",
    doc="the leader has reached its N-th (counting from 1) / last waypoint",
)
def waypoint(ctx: EventContext) -> BoolArray:
    index = int(ctx.event.value)
    obs = ctx.obs
    reached = obs.waypoint_total > 0 and (
        obs.waypoints_reached >= obs.waypoint_total if index < 0 else obs.waypoints_reached > index
    )
    return np.full(ctx.n, bool(reached))

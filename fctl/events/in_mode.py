"""``in mode for T``: the robot has been in its current mode for T seconds (``for T`` of a phase)."""

from __future__ import annotations

from typing import Any

from fctl.registry.events import Arg, EventContext, register_event
from fctl.registry.laws import BoolArray


def _logged(ctx: EventContext, i: int) -> dict[str, Any]:
    return {"in_mode": float(ctx.in_mode[i])}


def _check(c: Any) -> None:
    if c.value is not None and c.value >= c.ctx.duration:
        c.warning(
            "never-fires",
            f"{c.value:g} s in a mode never passes: the mission lasts {c.ctx.duration:g} s",
        )


@register_event(
    "in_mode",
    own_rows=True,
    compilable=True,
    stateless=True,
    syntax="in mode for {value}",
    value=Arg("time", "positive", label="in mode for"),
    describe="in mode for {value:g}s",
    logged=_logged,
    check=_check,
    scopes=(),
    scope_hint="every robot shares the mission clock",
    noun="time in mode",
    doc="the robot has been in its mode for T",
)
def in_mode(ctx: EventContext) -> BoolArray:
    return ctx.in_mode >= ctx.event.value - 1e-9

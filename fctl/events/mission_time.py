"""``time >= T`` (or ``time > T``, or ``at T``): the mission time has reached T."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fctl.registry.events import Arg, EventContext, register_event
from fctl.registry.laws import BoolArray


def _validate(fields: Mapping[str, Any]) -> tuple[str, str | None] | None:
    op = fields.get("cmp", ">=")
    if op in (">=", ">"):
        return None
    return (
        f"'time {op} T' is not an event: a guard fires when something becomes true",
        "write 'time >= T', or 'not time >= T' for before T",
    )


def _check(c: Any) -> None:
    if c.value is not None and c.value > c.ctx.duration:
        c.warning(
            "never-fires",
            f"time >= {c.value:g} s never comes: the mission ends at {c.ctx.duration:g} s",
        )


@register_event(
    "time",
    own_rows=True,
    compilable=True,
    stateless=True,
    syntax=("time {cmp} {value}", "at {value}"),
    written="time >= {value}",
    value=Arg("time", "nonnegative", label="time"),
    describe="time >= {value:g}s",
    validate=_validate,
    check=_check,
    scopes=(),
    scope_hint="every robot shares the mission clock",
    noun="time",
    doc="the mission time has reached T",
)
def time(ctx: EventContext) -> BoolArray:
    return np.full(ctx.n, ctx.t >= ctx.event.value - 1e-9)

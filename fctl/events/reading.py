"""``reading F < X`` and ``reading F > X``: a registered sensor's field crosses a threshold.

``F`` is a field of one of the mission's sensor instances (``gps.x``, ``uwb.d``), ``X`` a number
in the field's own unit (``reading gps.x > 4m``, ``reading cam.bearing < 10deg``). A field with
one value per other robot (``uwb.d``, (N, N)) is judged by its extreme over the robots measured:
``reading uwb.d < 0.5m`` holds when some robot is measured nearer than 0.5 m. A value not
measured (NaN: no sample yet, out of range, dropped, a robot without the sensor) never makes
the event true. With ``hysteresis H`` the event, once true, stays true until the reading passes
X by H the other way (``< X``: until it reaches X + H).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fctl.automaton.model import Event
from fctl.registry.events import FIELD_DIM, Arg, EventContext, register_event
from fctl.registry.laws import BoolArray, FloatArray


def _per_robot(ctx: EventContext, extreme: str) -> FloatArray:
    """The field as (N,): itself, or each row's least (``min``) or greatest (``max``) measured
    value for a field per other robot; NaN where nothing was measured."""
    values = np.asarray(ctx.obs.sensed[ctx.event.field], dtype=float)
    if values.ndim == 1:
        return values
    measured = ~np.isnan(values)
    fill = np.inf if extreme == "min" else -np.inf
    out = (np.min if extreme == "min" else np.max)(np.where(measured, values, fill), axis=1)
    return np.where(measured.any(axis=1), out, np.nan)


def _logged(extreme: str) -> Any:
    def logged(ctx: EventContext, i: int) -> dict[str, Any]:
        value = float(_per_robot(ctx, extreme)[i])
        return {ctx.event.field: value if np.isfinite(value) else None}

    return logged


def _describe(op: str) -> Any:
    def describe(ev: Event) -> str:
        return f"reading {ev.field} {op} {ev.value:g}"

    return describe


_VALUE = Arg(FIELD_DIM, "any", label="reading", doc="threshold, in the field's unit")
_HYSTERESIS = Arg(FIELD_DIM, "nonnegative", label="reading hysteresis", doc="widening once true")
_HINT = "a registered sensor's reading: fit one with 'sensor NAME = KIND ...'"


@register_event(
    "reading_below",
    syntax=("reading {field} < {value} [hysteresis {hysteresis}]", "reading {field} below {value} [hysteresis {hysteresis}]"),
    value=_VALUE,
    hysteresis=_HYSTERESIS,
    describe=_describe("<"),
    logged=_logged("min"),
    scope_hint=_HINT,
    noun="reading",
    doc="a sensor field (its least measured value, for one per other robot) is below X",
)
def reading_below(ctx: EventContext) -> BoolArray:
    threshold = np.where(ctx.latch, ctx.event.value + ctx.event.hysteresis, ctx.event.value)
    return _per_robot(ctx, "min") < threshold  # NaN compares false: not measured


@register_event(
    "reading_above",
    syntax=("reading {field} > {value} [hysteresis {hysteresis}]", "reading {field} above {value} [hysteresis {hysteresis}]"),
    value=_VALUE,
    hysteresis=_HYSTERESIS,
    describe=_describe(">"),
    logged=_logged("max"),
    scope_hint=_HINT,
    noun="reading",
    doc="a sensor field (its greatest measured value, for one per other robot) is above X",
)
def reading_above(ctx: EventContext) -> BoolArray:
    threshold = np.where(ctx.latch, ctx.event.value - ctx.event.hysteresis, ctx.event.value)
    return _per_robot(ctx, "max") > threshold

"""The leader's reference motion: constant, piecewise-constant schedule, waypoints, or functions of t."""

from __future__ import annotations

import math
from dataclasses import dataclass

from fctl.geometry import wrap
from fctl.scenario.spec import (
    ConstantReference,
    LeaderReference,
    ScheduleReference,
    TimeReference,
    WaypointReference,
)
from fctl.scenario.timefn import evaluate

# A schedule's segment starts this much early: a clock summed tick by tick lands a hair short of it.
SCHEDULE_EPS = 1e-9


@dataclass
class LeaderState:
    """Progress along a waypoint list (unused by the other references)."""

    reached: int = 0


def reference_command(
    ref: LeaderReference, t: float, pose: tuple[float, float, float], state: LeaderState
) -> tuple[float, float, bool]:
    """(v, omega) for the leader at time t, and whether a waypoint was reached this tick."""
    if isinstance(ref, ConstantReference):
        return ref.v, ref.omega, False
    if isinstance(ref, ScheduleReference):
        v, omega = 0.0, 0.0
        for start, seg_v, seg_omega in ref.segments:
            if t + SCHEDULE_EPS >= start:
                v, omega = seg_v, seg_omega
            else:
                break
        return v, omega, False
    if isinstance(ref, WaypointReference):
        return _waypoint_command(ref, pose, state)
    if isinstance(ref, TimeReference):
        return float(evaluate(ref.v, t)), float(evaluate(ref.omega, t)), False
    raise TypeError(f"unknown leader reference {ref!r}")


def _waypoint_command(
    ref: WaypointReference, pose: tuple[float, float, float], state: LeaderState
) -> tuple[float, float, bool]:
    n = len(ref.points)
    if n == 0 or (state.reached >= n and not ref.loop):
        return 0.0, 0.0, False
    x, y, theta = pose
    gx, gy = ref.points[state.reached % n]
    reached_now = False
    if math.hypot(gx - x, gy - y) <= ref.tolerance:
        state.reached += 1
        reached_now = True
        if state.reached >= n and not ref.loop:
            return 0.0, 0.0, True
        gx, gy = ref.points[state.reached % n]
    error = float(wrap(math.atan2(gy - y, gx - x) - theta))
    omega = ref.heading_gain * error
    # Slow down for sharp turns so the leader does not orbit a waypoint it cannot reach.
    v = ref.speed * max(0.0, math.cos(error))
    return v, omega, reached_now

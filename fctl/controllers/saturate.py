"""Actuator limits: speed, turn rate, wheel speed and acceleration, keeping curvature.

Scaling v and omega by one common factor keeps the commanded curvature omega / v, so a robot
that cannot go as fast as asked still drives the arc it was asked to drive.
"""

from __future__ import annotations

import numpy as np

from fctl.geometry import FloatArray

Limit = float | FloatArray

# Commands beyond this are brought down to it first, keeping omega / v: far past every limit a
# profile may have, and small enough that the wheel speed (|v| + |omega| w / 2) / r cannot
# overflow to inf (which would scale the command to 0: a robot asked for 1e308 m/s would stop).
# Every command below it is saturated exactly as before.
HUGE_COMMAND = 1e150


def saturate(
    v: FloatArray,
    omega: FloatArray,
    v_prev: FloatArray,
    omega_prev: FloatArray,
    dt: float,
    v_max: Limit,
    omega_max: Limit,
    wheel_max: Limit,
    wheel_radius: Limit,
    track_width: Limit,
    accel_max: Limit,
    alpha_max: Limit,
) -> tuple[FloatArray, FloatArray]:
    """Commands within the limits; non-finite inputs become zero commands, huge finite ones
    saturate like any other command beyond the limits.

    Each limit is one number for every robot or an (N,) array, one per robot (a mixed team).
    """
    v, omega = np.asarray(v, dtype=float), np.asarray(omega, dtype=float)
    abs_v, abs_w = np.abs(v), np.abs(omega)
    # One test finds every command to tame: NaN (np.maximum keeps it, and it fails <=), inf and
    # huge. Most ticks have none, and then the commands go on as they are, bit for bit.
    if not (np.maximum(abs_v, abs_w) <= HUGE_COMMAND).all():
        v, omega = _tame(v, omega)
        abs_v, abs_w = np.abs(v), np.abs(omega)
    half = 0.5 * track_width
    wheel = (abs_v + abs_w * half) / np.maximum(wheel_radius, 1e-9)
    # Most ticks ask for nothing beyond the limits: the scale factors would all be 1, and
    # multiplying by 1 changes no bit, so the common case skips them. (count_nonzero is numpy's
    # cheapest "any" on a few robots; a factor where a limit is exceeded is below 1, so the
    # smallest of the three is the smallest of them and 1.)
    over_v, over_w, over_wheel = abs_v > v_max, abs_w > omega_max, wheel > wheel_max
    if np.count_nonzero(over_v) or np.count_nonzero(over_w) or np.count_nonzero(over_wheel):
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.minimum(np.where(over_v, v_max / abs_v, 1.0), np.where(over_w, omega_max / abs_w, 1.0))
            scale = np.minimum(scale, np.where(over_wheel, wheel_max / wheel, 1.0))
        v = v * scale
        omega = omega * scale
    # Acceleration: the change is scaled as one vector, so the direction of the change is kept.
    dv = v - v_prev
    dw = omega - omega_prev
    lim_v = accel_max * dt
    lim_w = alpha_max * dt
    abs_dv, abs_dw = np.abs(dv), np.abs(dw)
    over_dv, over_dw = abs_dv > lim_v, abs_dw > lim_w
    if np.count_nonzero(over_dv) or np.count_nonzero(over_dw):
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.minimum(np.where(over_dv, lim_v / abs_dv, 1.0), np.where(over_dw, lim_w / abs_dw, 1.0))
        dv = dv * s
        dw = dw * s
    return v_prev + dv, omega_prev + dw


def _tame(v: FloatArray, omega: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Non-finite commands as zero, commands beyond HUGE_COMMAND brought down to it (omega / v kept)."""
    v = np.where(np.isfinite(v), v, 0.0)
    omega = np.where(np.isfinite(omega), omega, 0.0)
    peak = np.maximum(np.abs(v), np.abs(omega))
    shrink = np.where(peak > HUGE_COMMAND, HUGE_COMMAND / np.maximum(peak, HUGE_COMMAND), 1.0)
    return v * shrink, omega * shrink

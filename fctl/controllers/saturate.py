"""Actuator limits: speed, turn rate, wheel speed and acceleration, keeping curvature.

Scaling v and omega by one common factor keeps the commanded curvature omega / v, so a robot
that cannot go as fast as asked still drives the arc it was asked to drive.
"""

from __future__ import annotations

import numpy as np

from fctl.geometry import FloatArray


def saturate(
    v: FloatArray,
    omega: FloatArray,
    v_prev: FloatArray,
    omega_prev: FloatArray,
    dt: float,
    v_max: float,
    omega_max: float,
    wheel_max: float,
    wheel_radius: float,
    track_width: float,
    accel_max: float,
    alpha_max: float,
) -> tuple[FloatArray, FloatArray]:
    """Commands within the limits; non-finite inputs become zero commands."""
    v = np.where(np.isfinite(v), v, 0.0)
    omega = np.where(np.isfinite(omega), omega, 0.0)
    half = 0.5 * track_width
    wheel = (np.abs(v) + np.abs(omega) * half) / max(wheel_radius, 1e-9)
    scale = np.ones_like(v)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.minimum(scale, np.where(np.abs(v) > v_max, v_max / np.abs(v), 1.0))
        scale = np.minimum(
            scale, np.where(np.abs(omega) > omega_max, omega_max / np.abs(omega), 1.0)
        )
        scale = np.minimum(scale, np.where(wheel > wheel_max, wheel_max / wheel, 1.0))
    v = v * scale
    omega = omega * scale
    # Acceleration: the change is scaled as one vector, so the direction of the change is kept.
    dv = v - v_prev
    dw = omega - omega_prev
    lim_v = accel_max * dt
    lim_w = alpha_max * dt
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.ones_like(v)
        s = np.minimum(s, np.where(np.abs(dv) > lim_v, lim_v / np.abs(dv), 1.0))
        s = np.minimum(s, np.where(np.abs(dw) > lim_w, lim_w / np.abs(dw), 1.0))
    return v_prev + dv * s, omega_prev + dw * s

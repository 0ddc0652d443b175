"""Sensor faults injected by configuration: dropout, stuck-at, outage, spikes, delay.

Applied to arrays of samples (robots first: row i is robot i's) together with a validity mask:
a dropped sample becomes invalid, a stuck sensor repeats the sample taken when it stuck, a
sensor in an outage loses every sample, a spike adds an outlier of the configured size, a delay
returns the sample of ``delay`` seconds ago.

Each robot may have faults of its own (``specs``, one per robot): the probabilities and windows
become per-row arrays. The random draws are the same whatever the values (one draw per value
per sample, for the whole team), so a team whose robots share one fault spec draws exactly what
one spec for the team draws. The delay is the team's (one delay line).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from fctl.registry.sensors import SensorSetting, Settings
from fctl.scenario.spec import SensorFaults

_NONE = SensorFaults()
# The fault settings of the neighbour and obstacle sections (and of an obstacle instance),
# each named as its field of SensorFaults, whose defaults they are.
FAULT_SETTINGS: Mapping[str, SensorSetting] = {
    "dropout": SensorSetting(_NONE.dropout, rule="fraction", doc="probability that a sample is lost", field="faults.dropout"),
    "stuck": SensorSetting(
        _NONE.stuck, "time", "nonnegative", interval=True, field="faults.stuck",
        doc="time window in which the sensor repeats one sample",
    ),
    "outage": SensorSetting(
        _NONE.outage, "time", "nonnegative", interval=True, field="faults.outage",
        doc="time window in which every sample is lost (the sensor fails)",
    ),
    "spike_prob": SensorSetting(_NONE.spike_prob, rule="fraction", doc="probability of an outlier sample", field="faults.spike_prob"),
    "spike_size": SensorSetting(
        _NONE.spike_size, rule="nonnegative", doc="outlier size (m for distances, rad for bearings)", field="faults.spike_size",
    ),
    "delay": SensorSetting(_NONE.delay, "time", "nonnegative", doc="age of each measurement", field="faults.delay"),
}  # fmt: skip


def faults_of(s: Settings, robot: int) -> SensorFaults:
    """Robot ``robot``'s faults from a sensor's settings arrays (a window NaN: none)."""

    def window(w: NDArray[np.float64]) -> tuple[float, float] | None:
        return None if math.isnan(w[0]) else (float(w[0]), float(w[1]))

    return SensorFaults(
        dropout=float(s["dropout"][robot]), stuck=window(s["stuck"][robot]), spike_prob=float(s["spike_prob"][robot]),
        spike_size=float(s["spike_size"][robot]), delay=float(s["delay"][robot]), outage=window(s["outage"][robot]),
    )  # fmt: skip


def _windows(windows: Sequence[tuple[float, float] | None]) -> NDArray[np.float64] | None:
    """(N, 2) start and end of each robot's window, NaN for none; None when no robot has one."""
    if all(w is None for w in windows):
        return None
    return np.array([w if w is not None else (np.nan, np.nan) for w in windows], dtype=float)


class FaultState:
    """The memory a fault model needs between samples (stuck value, delay line)."""

    def __init__(
        self,
        spec: SensorFaults | Sequence[SensorFaults],
        shape: tuple[int, ...],
        rng: np.random.Generator,
        row_is_sample: bool = False,
    ) -> None:
        # row_is_sample: each row is one sample (the neighbour sensor's (d, beta, gamma)), which
        # is dropped whole; otherwise every value (every ray of a fan) is dropped on its own.
        self.row_is_sample = row_is_sample
        specs = [spec] * shape[0] if isinstance(spec, SensorFaults) else list(spec)
        self.spec = specs[0] if specs else SensorFaults()
        self.shape = shape
        self.rng = rng
        column = (-1,) + (1,) * (len(shape) - 1)  # a per-robot value against a row of samples
        self.dropout = np.array([s.dropout for s in specs], dtype=float).reshape(column)
        self.spike_prob = np.array([s.spike_prob for s in specs], dtype=float).reshape(column)
        self.spike_size = np.array([s.spike_size for s in specs], dtype=float).reshape(column)
        self.stuck = _windows([s.stuck for s in specs])
        self.outage = _windows([s.outage for s in specs])
        self.delay = self.spec.delay
        self.column = column
        self.stuck_value: tuple[NDArray[np.float64], NDArray[np.bool_]] | None = None
        self.holding = np.zeros(shape[0], dtype=bool)  # robots whose sensor is stuck now
        self.line: deque[tuple[float, NDArray[np.float64], NDArray[np.bool_]]] = deque()
        self._active = bool(
            (self.dropout > 0).any()
            or self.stuck is not None
            or self.outage is not None
            or (self.spike_prob > 0).any()
            or self.delay > 0
        )

    @property
    def active(self) -> bool:
        return self._active

    def _in(self, window: NDArray[np.float64], t: float) -> NDArray[np.bool_]:
        with np.errstate(invalid="ignore"):
            return (window[:, 0] <= t) & (t < window[:, 1])

    def apply(
        self, t: float, value: NDArray[np.float64], valid: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        if not self._active:
            return value, valid
        if self.delay > 0:
            self.line.append((t, value.copy(), valid.copy()))
            while len(self.line) > 1 and self.line[1][0] <= t - self.delay + 1e-9:
                self.line.popleft()
            _, value, valid = self.line[0]
            value, valid = value.copy(), valid.copy()
        if self.stuck is not None:
            stuck = self._in(self.stuck, t)
            if stuck.any():
                if self.stuck_value is None:
                    self.stuck_value = (value.copy(), valid.copy())
                held_v, held_ok = self.stuck_value
                fresh = stuck & ~self.holding  # robots that stick now keep this sample
                held_v[fresh] = value[fresh]
                held_ok[fresh] = valid[fresh]
                rows = stuck.reshape(self.column)
                value = np.where(rows, held_v, value)
                valid = np.where(rows, held_ok, valid)
            self.holding = stuck
        if (self.spike_prob > 0).any():
            spike = self.rng.random(value.shape) < self.spike_prob
            sign = np.where(self.rng.random(value.shape) < 0.5, -1.0, 1.0)
            value = value + np.where(spike, sign * self.spike_size, 0.0)
        if (self.dropout > 0).any():
            if self.row_is_sample:
                kept = self.rng.random(valid.shape[:1]) >= self.dropout.reshape(-1)
                valid = valid & kept.reshape((-1,) + (1,) * (valid.ndim - 1))
            else:
                valid = valid & (self.rng.random(valid.shape) >= self.dropout)
        if self.outage is not None:
            out = self._in(self.outage, t)
            if out.any():
                valid = valid & ~out.reshape(self.column)
        return value, valid

"""Sensor faults injected by configuration: dropout, stuck-at, spikes, delay.

Applied to arrays of samples (any shape with robots first) together with a validity mask:
a dropped sample becomes invalid, a stuck sensor repeats the sample taken when it stuck, a spike
adds an outlier of the configured size, a delay returns the sample of ``delay`` seconds ago.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from fctl.scenario.spec import SensorFaults


class FaultState:
    """The memory a fault model needs between samples (stuck value, delay line)."""

    def __init__(
        self,
        spec: SensorFaults,
        shape: tuple[int, ...],
        rng: np.random.Generator,
        row_is_sample: bool = False,
    ) -> None:
        # row_is_sample: each row is one sample (the neighbour sensor's (d, beta, gamma)), which
        # is dropped whole; otherwise every value (every ray of a fan) is dropped on its own.
        self.row_is_sample = row_is_sample
        self.spec = spec
        self.shape = shape
        self.rng = rng
        self.stuck_value: tuple[NDArray[np.float64], NDArray[np.bool_]] | None = None
        self.line: deque[tuple[float, NDArray[np.float64], NDArray[np.bool_]]] = deque()

    @property
    def active(self) -> bool:
        s = self.spec
        return bool(s.dropout > 0 or s.stuck or s.spike_prob > 0 or s.delay > 0)

    def apply(
        self, t: float, value: NDArray[np.float64], valid: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        if not self.active:
            return value, valid
        s = self.spec
        if s.delay > 0:
            self.line.append((t, value.copy(), valid.copy()))
            while len(self.line) > 1 and self.line[1][0] <= t - s.delay + 1e-9:
                self.line.popleft()
            _, value, valid = self.line[0]
            value, valid = value.copy(), valid.copy()
        if s.stuck and s.stuck[0] <= t < s.stuck[1]:
            if self.stuck_value is None:
                self.stuck_value = (value.copy(), valid.copy())
            value, valid = self.stuck_value[0].copy(), self.stuck_value[1].copy()
        else:
            self.stuck_value = None
        if s.spike_prob > 0:
            spike = self.rng.random(value.shape) < s.spike_prob
            sign = np.where(self.rng.random(value.shape) < 0.5, -1.0, 1.0)
            value = value + np.where(spike, sign * s.spike_size, 0.0)
        if s.dropout > 0:
            if self.row_is_sample:
                kept = self.rng.random(valid.shape[:1]) >= s.dropout
                valid = valid & kept.reshape((-1,) + (1,) * (valid.ndim - 1))
            else:
                valid = valid & (self.rng.random(valid.shape) >= s.dropout)
        return value, valid

"""A finished run in memory: arrays per control tick and the summary."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.errors import FctlError
from fctl.geometry import FloatArray


class Interrupted(FctlError):
    """The run was stopped (SIGINT/SIGTERM); partial outputs were written and marked."""


@dataclass
class Results:
    """Arrays per control tick (T ticks, N robots) and the run's summary."""

    t: FloatArray
    poses: FloatArray  # (T, N, 3)
    v: FloatArray  # (T, N) applied commands
    omega: FloatArray
    d: FloatArray  # true relative state (T, N)
    beta: FloatArray
    gamma: FloatArray
    d_meas: FloatArray
    beta_meas: FloatArray
    gamma_meas: FloatArray
    lost: NDArray[np.bool_]
    mode: NDArray[np.int64]
    d0: FloatArray
    beta0: FloatArray
    mode_names: list[str]
    targets: tuple[int, ...]
    summary: dict[str, Any]
    events: list[dict[str, Any]] = field(default_factory=list)
    # (T, N) applied lateral speeds (m/s, to the left): a holonomic drive's; zero for the others.
    vy: FloatArray | None = None
    # Each registered sensor field (``gps.x``) per tick: (T, N) or (T, N, N).
    sensed: dict[str, np.ndarray] = field(default_factory=dict)

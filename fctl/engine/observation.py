"""What ``Simulation.reset`` and ``Simulation.step`` hand back: each robot's sensor readings.

Everything outside ``truth`` is what the robot's own sensors (and its target's communicated
motion) gave this tick: a controller written against those fields sees exactly what the
paper's laws see. ``truth`` is ground truth, for rewards, metrics and debugging only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray
from fctl.registry.laws import NeighbourList

BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class TargetMeasurement:
    """Each robot's measurement of its target (zeros for the leader, which has none)."""

    d: FloatArray
    beta: FloatArray
    gamma: FloatArray
    lost: BoolArray  # not measured this tick: d, beta, gamma hold the last estimate
    v: FloatArray  # the target's (v, omega), communicated
    omega: FloatArray


@dataclass(frozen=True)
class ObstacleScan:
    ranges: FloatArray  # (N, R); the sensor's range where a ray hit nothing
    hit: BoolArray  # (N, R)
    angles: FloatArray  # (R,) ray directions in the robot's frame
    nearest: FloatArray  # (N,) nearest hit, inf for none
    alpha: FloatArray  # (N,) eq. (11)'s angle to the nearest contour
    seen: BoolArray  # (N,) a contour is in sight


@dataclass(frozen=True)
class GroundTruth:
    """Not sensed: the true state, for rewards and analysis only."""

    poses: FloatArray  # (N, 3) x, y, theta
    d: FloatArray  # true (d, beta, gamma) to each robot's target
    beta: FloatArray
    gamma: FloatArray


@dataclass(frozen=True)
class Observation:
    t: float
    tick: int
    target: TargetMeasurement
    neighbours: NeighbourList | None  # every robot in sensor range; None unless asked for
    obstacle: ObstacleScan
    mode: NDArray[np.int64]  # each robot's active mode (index into ``mode_names``)
    mode_names: tuple[str, ...]
    proposed: FloatArray  # (N, 2) the automaton's (v, omega) for this tick, before saturation
    setpoint: FloatArray  # (N, 2) the active mode's (d0, beta0)
    truth: GroundTruth
    # The registered sensors' readings by qualified field name (``gps.x``; fctl.registry.sensors):
    # (N,) or (N, N), NaN where a robot measured nothing. Empty without registered sensors.
    sensed: dict[str, np.ndarray] = field(default_factory=dict)

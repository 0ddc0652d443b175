"""What ``Simulation.reset`` and ``Simulation.step`` hand back: each robot's sensor readings.

Everything outside ``truth`` is what the robot's own sensors (and its target's communicated
motion) gave this tick: a controller written against those fields sees exactly what the
paper's laws see. ``truth`` is ground truth, for rewards, metrics and debugging only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from fctl.engine.state import TickState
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


def observation_of(
    state: TickState, *, angles: FloatArray, mode_names: tuple[str, ...], lateral: bool, neighbours: NeighbourList | None
) -> Observation:
    """The ``Observation`` of a tick's state, every array the caller's own copy. ``lateral``:
    the team has a holonomic drive (``proposed`` gets its vy column); ``neighbours``: the list
    of every robot in range, already copied, or None."""
    c = np.array  # copies (np.array copies by default)
    s = state
    d, beta, gamma = s.truth()
    proposed = [s["proposed_v"], s["proposed_omega"]]
    if lateral:
        proposed.append(s.values.get("proposed_vy", np.zeros(len(s.poses))))
    return Observation(
        t=s.t,
        tick=s.k,
        target=TargetMeasurement(d=c(s["d_meas"]), beta=c(s["beta_meas"]), gamma=c(s["gamma_meas"]), lost=c(s["lost"]), v=c(s["v_target"]), omega=c(s["omega_target"])),
        neighbours=neighbours,
        obstacle=ObstacleScan(ranges=c(s["obstacle_ranges"]), hit=c(s["obstacle_hit"]), angles=c(angles), nearest=c(s["obstacle_nearest"]), alpha=c(s["obstacle_alpha"]), seen=c(s["obstacle_seen"])),
        mode=c(s["mode"]),
        mode_names=mode_names,
        proposed=np.stack(proposed, axis=1),
        setpoint=np.stack([s["d0"], s["beta0"]], axis=1),
        truth=GroundTruth(poses=c(s.poses), d=c(d), beta=c(beta), gamma=c(gamma)),
        sensed={name: c(value) for name, value in s.sensed.items()},
    )

"""The neighbour sensor: distance, bearing and relative heading of each robot's target.

A target is measured only when it is within range, inside the field of view and, if line of
sight is on, the ray from the follower to the target's centre reaches the target first.
Otherwise it is *lost*: the sensor reports the last estimate (held) and the flag ``lost``; the
simulation loop then applies the configured fallback (``hold``: slow down, ``stop``: halt).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray, relative_state, wrap
from fctl.sensing.faults import FaultState
from fctl.sim.spec import NeighbourSensor

START_MARGIN = 0.005


@dataclass
class NeighbourReading:
    d: FloatArray
    beta: FloatArray
    gamma: FloatArray
    lost: NDArray[np.bool_]
    ever_seen: NDArray[np.bool_]


class NeighbourSensorModel:
    """Per-robot state of the neighbour sensor (held estimate, faults)."""

    def __init__(
        self,
        spec: NeighbourSensor,
        targets: NDArray[np.int64],
        body_radius: float,
        height: float,
        rng: np.random.Generator,
    ) -> None:
        self.spec = spec
        self.targets = targets
        self.n = len(targets)
        self.followers = np.flatnonzero(targets >= 0)
        self.start_offset = body_radius + START_MARGIN
        self.height = height
        self.rng = rng
        self.faults = FaultState(spec.faults, (self.n, 3), rng, row_is_sample=True)
        zeros = np.zeros(self.n)
        self.reading = NeighbourReading(
            d=zeros.copy(),
            beta=zeros.copy(),
            gamma=zeros.copy(),
            lost=np.zeros(self.n, dtype=bool),
            ever_seen=np.zeros(self.n, dtype=bool),
        )

    @property
    def ray_count(self) -> int:
        return len(self.followers) if self.spec.line_of_sight else 0

    def rays(self, poses: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Line-of-sight rays from each follower's edge to its target's centre."""
        f = self.followers
        j = self.targets[f]
        delta = poses[j, :2] - poses[f, :2]
        dist = np.maximum(np.hypot(delta[:, 0], delta[:, 1]), 1e-9)
        unit = delta / dist[:, None]
        offset = np.minimum(self.start_offset, 0.5 * dist)
        starts = np.empty((len(f), 3))
        starts[:, :2] = poses[f, :2] + unit * offset[:, None]
        ends = np.empty((len(f), 3))
        ends[:, :2] = poses[j, :2]
        starts[:, 2] = self.height
        ends[:, 2] = self.height
        return starts, ends

    def update(
        self,
        t: float,
        poses: FloatArray,
        los_uid: NDArray[np.int64] | None,
        robot_uids: NDArray[np.int64],
    ) -> NeighbourReading:
        """Take one sample for every follower."""
        d, beta, gamma = relative_state(poses, self.targets)
        visible = (self.targets >= 0) & (d <= self.spec.range) & (np.abs(beta) <= self.spec.fov / 2)
        if self.spec.line_of_sight and los_uid is not None and len(self.followers):
            reaches = np.zeros(self.n, dtype=bool)
            reaches[self.followers] = los_uid == robot_uids[self.targets[self.followers]]
            visible &= reaches
        s = self.spec
        noisy = np.stack([d + s.bias_d, beta + s.bias_beta, gamma], axis=1)
        if s.noise_d > 0 or s.noise_beta > 0 or s.noise_gamma > 0:
            sigma = np.array([s.noise_d, s.noise_beta, s.noise_gamma])
            noisy = noisy + self.rng.normal(0.0, 1.0, (self.n, 3)) * sigma
        valid = np.repeat(visible[:, None], 3, axis=1)
        noisy, valid = self.faults.apply(t, noisy, valid)
        ok = valid.all(axis=1) & (self.targets >= 0)
        prev = self.reading
        meas_d = np.where(ok, np.maximum(noisy[:, 0], 0.0), prev.d)
        meas_b = np.where(ok, wrap(noisy[:, 1]), prev.beta)
        meas_g = np.where(ok, wrap(noisy[:, 2]), prev.gamma)
        self.reading = NeighbourReading(
            d=meas_d,
            beta=meas_b,
            gamma=meas_g,
            lost=(self.targets >= 0) & ~ok,
            ever_seen=prev.ever_seen | ok,
        )
        return self.reading

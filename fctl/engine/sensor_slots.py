"""Every sensor of a run as the kernel runs it: when it samples, the rays it casts, what it takes.

The kernel loops over one list of ``SensorSlot``: the obstacle fan, the neighbour sensor's
target measurement, the list of every robot in its range (only when asked for) and the
mission's registered sensors (``fctl.sensing.registered``), in that order. Each tick it asks
every slot due at that tick for its rays, casts them all in one batch and hands each slot the
hits of its own rays. The slots of the paper's two sensors wrap their models
(``fctl.sensing.neighbour``, ``fctl.sensing.obstacle``, ``fctl.engine.neighbours``) without
changing their arithmetic, so a run samples, draws and reads exactly as before.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from fctl.engine.neighbours import NeighbourListSensor
from fctl.geometry import FloatArray
from fctl.registry.laws import NeighbourList
from fctl.sensing.neighbour import NeighbourSensorModel
from fctl.sensing.obstacle import ObstacleSensorModel
from fctl.sensing.registered import FittedSensor

IntArray = NDArray[np.int64]
Rays = tuple[FloatArray, FloatArray]


class SensorSlot(Protocol):
    def due(self, k: int) -> bool:
        """Whether the sensor samples at control tick ``k``."""

    def rays(self, poses: FloatArray) -> Rays | None:
        """This sample's rays, (M, 3) starts and ends, or None."""

    def take(self, t: float, poses: FloatArray, uid: IntArray | None, fraction: FloatArray | None) -> None:
        """Sample from this tick's poses and the hits of its own rays (None: no ray was cast
        this tick by any sensor)."""


class ObstacleSlot:
    def __init__(self, model: ObstacleSensorModel, every: int, enabled: bool, bodies: IntArray) -> None:
        self.model, self.every, self.enabled, self.bodies = model, every, enabled, bodies
        # The fan's rays, written again each tick: the kernel copies them into its request, so
        # a big team's fresh arrays need not be faulted in page by page every tick.
        self._out = np.empty((model.ray_count, 3)), np.empty((model.ray_count, 3))

    def due(self, k: int) -> bool:
        return self.enabled and k % self.every == 0

    def rays(self, poses: FloatArray) -> Rays | None:
        return self.model.rays(poses, self._out if len(poses) * len(self.model.angles) == len(self._out[0]) else None)

    @property
    def count(self) -> int:
        """The rays of every sample (the fan of each robot)."""
        return self.model.ray_count

    def rays_into(self, poses: FloatArray, out: Rays) -> Rays:
        """This sample's rays, written into ``out`` where the model can (the twins' path)."""
        return self.model.rays(poses, out)

    def take(self, t: float, poses: FloatArray, uid: IntArray | None, fraction: FloatArray | None) -> None:
        if uid is not None and fraction is not None:  # the fan always casts when due
            self.model.update(t, uid, fraction, self.bodies)


class TargetSlot:
    """The neighbour sensor's measurement of each follower's target: its line-of-sight rays
    when ``line_of_sight`` is on, a sample on every due tick whether or not it casts any."""

    def __init__(self, model: NeighbourSensorModel, every: int, bodies: IntArray) -> None:
        self.model, self.every, self.bodies = model, every, bodies

    def due(self, k: int) -> bool:
        return k % self.every == 0

    def rays(self, poses: FloatArray) -> Rays | None:
        return self.model.rays(poses) if self.model.ray_count else None

    @property
    def count(self) -> int:
        """The rays of every sample (a sight line a follower, or none)."""
        return self.model.ray_count

    def rays_into(self, poses: FloatArray, out: Rays) -> Rays:
        """This sample's rays, written into ``out`` where the model can (the twins' path)."""
        return self.model.rays(poses, out)

    def take(self, t: float, poses: FloatArray, uid: IntArray | None, fraction: FloatArray | None) -> None:
        self.model.update(t, poses, uid if uid is not None and len(uid) else None, self.bodies)


class NeighbourListSlot:
    """Every robot in the neighbour sensor's range, on the neighbour sensor's ticks; the list
    keeps its last value on a tick where no sensor cast a ray."""

    def __init__(self, model: NeighbourListSensor, every: int, bodies: IntArray) -> None:
        self.model, self.every, self.bodies = model, every, bodies
        self.reading: NeighbourList | None = None

    def due(self, k: int) -> bool:
        return k % self.every == 0

    def rays(self, poses: FloatArray) -> Rays | None:
        return self.model.rays(poses)

    def take(self, t: float, poses: FloatArray, uid: IntArray | None, fraction: FloatArray | None) -> None:
        if uid is not None:
            self.reading = self.model.update(poses, uid, self.bodies)


class RegisteredSlot:
    """A mission's registered sensor (``sensor gps = position``)."""

    def __init__(self, sensor: FittedSensor) -> None:
        self.sensor = sensor

    def due(self, k: int) -> bool:
        return self.sensor.due(k)

    def rays(self, poses: FloatArray) -> Rays | None:
        return self.sensor.rays(poses)

    def take(self, t: float, poses: FloatArray, uid: IntArray | None, fraction: FloatArray | None) -> None:
        has = uid is not None and len(uid) > 0
        self.sensor.sample(t, poses, uid if has else None, fraction if has else None)

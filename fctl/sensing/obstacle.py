"""The obstacle sensor: a fan of range rays per robot, turned into ranges and alpha.

Ray geometry and hit post-processing are separated from casting (``fctl.sim.rays``, behind the engine's backend) so the
simulation loop can cast the obstacle fans and the neighbour sensor's line-of-sight rays in one
``rayTestBatch``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.geometry import FloatArray
from fctl.scenario.spec import ObstacleSensor
from fctl.sensing.contour import CORNER, GAP, WINDOW, contour_alpha, fan_angles
from fctl.sensing.faults import FaultState

# Rays start just outside the robot's own footprint so they cannot hit the robot itself.
START_MARGIN = 0.005
NO_ROBOTS = np.zeros(0, dtype=bool)  # fctl.fast's empty robot table: robots are obstacles like any other body


@dataclass
class ObstacleReading:
    ranges: FloatArray  # (N, R) distance from the sensor's mount, the range where nothing hit
    hit: NDArray[np.bool_]  # (N, R)
    nearest: FloatArray  # (N,) nearest hit from the sensor, inf for none
    alpha: FloatArray  # (N,) eq. (11) angle in [0, 2 pi)
    seen: NDArray[np.bool_]  # (N,) any contour in sight


def exit_distance(mount_x: float, angles: FloatArray, radius: float) -> float | FloatArray:
    """Distance along each ray from a mount ``mount_x`` ahead of the centre to the circle
    ``radius`` around the centre (the footprint); ``radius`` itself for a centred mount."""
    if mount_x == 0.0:
        return radius
    along = mount_x * np.cos(angles)
    return np.maximum(-along + np.sqrt(np.maximum(along * along - mount_x * mount_x + radius * radius, 0.0)), 0.0)


class ObstacleSensorModel:
    """Fan geometry, noise and faults of every robot's obstacle sensor.

    ``specs``, one per robot, gives each robot its own range, noise and faults (the fan, rays
    and field of view, is the team's: every law sees one geometry); ``body_radius``,
    ``height`` and ``mount_x`` may be per-robot arrays (a mixed team).
    """

    def __init__(
        self,
        spec: ObstacleSensor,
        n: int,
        body_radius: float | FloatArray,
        height: float | FloatArray,
        rng: np.random.Generator,
        mount_x: float | FloatArray = 0.0,
        specs: Sequence[ObstacleSensor] | None = None,
    ) -> None:
        self.spec = spec
        self.n = n
        self.angles = fan_angles(spec.rays, spec.fov)
        # Rays leave from the sensor's mount and start where they leave the robot's own
        # footprint (plus a margin), so they cannot hit the robot itself.
        self.start_offset: float | FloatArray
        if isinstance(mount_x, np.ndarray) or isinstance(body_radius, np.ndarray):
            mounts = np.broadcast_to(np.asarray(mount_x, dtype=float), (n,))
            radii = np.broadcast_to(np.asarray(body_radius, dtype=float), (n,))
            self.mount_x: float | FloatArray = mounts
            self.start_offset = np.array(
                [np.broadcast_to(exit_distance(float(m), self.angles, float(b) + START_MARGIN), (spec.rays,)) for m, b in zip(mounts, radii, strict=True)]
            ).reshape(n, spec.rays)
        else:
            self.mount_x = float(mount_x)
            self.start_offset = exit_distance(self.mount_x, self.angles, body_radius + START_MARGIN)
        self.height = height
        self.rng = rng
        self._mounted = bool(np.any(self.mount_x))  # rays() shifts origins only for a mount off centre
        own = list(specs) if specs is not None else [spec] * n
        uniform = all(s.range == spec.range and s.noise == spec.noise for s in own)
        # One range and noise for the team stay scalars: the arithmetic of every shipped mission.
        self.range: float | FloatArray = spec.range if uniform else np.array([[s.range] for s in own])
        self.noise: float | FloatArray = spec.noise if uniform else np.array([[s.noise] for s in own])
        self._span = self.range - self.start_offset  # update(): the hit fraction's scale
        self.faults = FaultState([s.faults for s in own], (n, spec.rays), rng)
        self._noisy = bool(np.any(self.noise > 0.0))
        self._is_robot: NDArray[np.bool_] | None = None  # uid -> is a robot body
        self._fast: dict[str, FloatArray] | None = None  # fctl.fast: the geometry as arrays
        self.reading = ObstacleReading(
            ranges=np.broadcast_to(self.range, (n, spec.rays)).astype(float),
            hit=np.zeros((n, spec.rays), dtype=bool),
            nearest=np.full(n, np.inf),
            alpha=np.zeros(n),
            seen=np.zeros(n, dtype=bool),
        )
        self._engaged = np.zeros(n, dtype=bool)  # avoidance engaged on the last tick (engaged())

    def restack(self, parts: Sequence[ObstacleSensorModel]) -> None:
        """Take the state kept between ticks from ``parts``, the sensors of the runs this one
        stacks (``fctl.engine.stacked``): their robots in order, one world's bodies."""
        self._engaged = np.concatenate([p._engaged for p in parts])
        self._is_robot = parts[0]._is_robot

    @property
    def engaged_before(self) -> NDArray[np.bool_]:
        """``engaged``'s answer of the last tick, which a band holds while the contour is in sight."""
        return self._engaged

    def hold_engaged(self, engaged: NDArray[np.bool_]) -> None:
        """This tick's engaged robots, worked out by the compiled decision (fctl.engine.decision)."""
        self._engaged = engaged

    def engaged(self, band: FloatArray) -> NDArray[np.bool_]:
        """Which robots' avoidance the contour in sight engages this tick (eq. (12)'s switch).

        With no band, every robot that sees a contour (``reading.seen``, the same array).
        A robot with band h > 0 engages once its nearest hit is nearer than range - h and
        stays engaged while it sees anything: turning away swings a mount ahead of the centre
        back out of range, and without the band avoidance chatters along the range's edge.
        """
        seen = self.reading.seen
        # count_nonzero first: every tick of a mission without a band asks this, and it is the
        # cheapest test that all bands are zero.
        if not np.count_nonzero(band) or not (band > 0.0).any():
            self._engaged = seen
            return seen
        reach = np.reshape(self.range, -1) if isinstance(self.range, np.ndarray) else self.range
        start = self.reading.nearest < reach - band
        self._engaged = seen & (self._engaged | start)
        return self._engaged

    @property
    def ray_count(self) -> int:
        return self.n * self.spec.rays

    def ray_geometry(self) -> tuple[Any, ...]:
        """What the twins' ``obstacle_rays`` takes after the poses (angles, mounts, starts,
        reach, heights, whether any mount is off centre): ``rays``' own on the twins' path."""
        g = self._fast_geometry()
        return self.angles, g["mount"], g["start"], g["reach"], g["height"], self._mounted

    def rays(self, poses: FloatArray, out: tuple[FloatArray, FloatArray] | None = None) -> tuple[FloatArray, FloatArray]:
        """World start and end points (N * R, 3) of every ray, robot-major; on the twins' path
        written into ``out`` where the caller lends two such arrays."""
        if fast.ON:
            tw: Any = fast.twins
            return tw.obstacle_rays(poses, *self.ray_geometry(), out)  # type: ignore[no-any-return]
        world = poses[:, 2:3] + self.angles[None, :]
        c, s = np.cos(world), np.sin(world)
        ox, oy = poses[:, 0:1], poses[:, 1:2]
        if self._mounted:
            mount = self.mount_x[:, None] if isinstance(self.mount_x, np.ndarray) else self.mount_x
            ox = ox + mount * np.cos(poses[:, 2:3])
            oy = oy + mount * np.sin(poses[:, 2:3])
        starts = np.empty((self.n, self.spec.rays, 3))
        ends = np.empty_like(starts)
        starts[..., 0] = ox + self.start_offset * c
        starts[..., 1] = oy + self.start_offset * s
        ends[..., 0] = ox + self.range * c
        ends[..., 1] = oy + self.range * s
        height = self.height[:, None] if isinstance(self.height, np.ndarray) else self.height
        starts[..., 2] = height
        ends[..., 2] = height
        return starts.reshape(-1, 3), ends.reshape(-1, 3)

    def update(
        self, t: float, uid: NDArray[np.int64], fraction: FloatArray, robot_uids: NDArray[np.int64]
    ) -> ObstacleReading:
        """Turn one cast's hits into a reading (noise and faults applied)."""
        if fast.ON:
            return self._update_fast(t, uid, fraction, robot_uids)
        shape = (self.n, self.spec.rays)
        uid = uid.reshape(shape)
        frac = fraction.reshape(shape)
        hit = uid >= 0
        if self.spec.ignore_robots and len(robot_uids):
            # The table's last slot is no robot: "clip" sends every id past its end there (and a
            # miss, -1, to slot 0, under hit = False), so it need not grow to uid.max().
            hit &= ~self._robot_bodies(robot_uids).take(uid, mode="clip")
        ranges = self.start_offset + frac * self._span
        if self._noisy:
            ranges = ranges + self.rng.normal(0.0, self.noise, shape)
        ranges, hit = self.faults.apply(t, ranges, hit)
        # np.clip's own definition, without its Python wrapper (start_offset > 0: no signed zeros)
        ranges = np.where(hit, np.minimum(np.maximum(ranges, self.start_offset), self.range), self.range)
        alpha, seen = contour_alpha(self.angles, ranges, hit)
        nearest = (
            np.minimum.reduce(np.where(hit, ranges, np.inf), axis=1)
            if self.spec.rays
            else np.full(self.n, np.inf)
        )
        self.reading = ObstacleReading(ranges=ranges, hit=hit, nearest=nearest, alpha=alpha, seen=seen)
        return self.reading

    def _robot_bodies(self, robot_uids: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Which body ids are robots, indexed by id up to the largest robot's, with one spare
        slot at the end that is no robot (where ``take(..., mode="clip")`` sends every larger
        id, and index -1: "no hit"); built once."""
        if self._is_robot is None:
            self._is_robot = np.zeros(int(robot_uids.max()) + 2, dtype=bool)
            self._is_robot[robot_uids] = True
        return self._is_robot

    # -- fctl.fast: update() and rays() through the compiled twins, the same numbers -----------
    def _fast_geometry(self) -> dict[str, FloatArray]:
        if self._fast is None:
            n, r = self.n, self.spec.rays
            full = lambda x, shape: np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), shape))  # noqa: E731
            start = full(self.start_offset, (n, r))
            reach = np.asarray(self.range, dtype=float)
            self._fast = {
                "mount": full(self.mount_x, (n,)),
                "start": start,
                "reach": full(reach.reshape(-1) if reach.ndim else reach, (n,)),
                "height": full(self.height, (n,)),
                # update(): span = range - start_offset and the clip's upper end, per ray
                "span": full(self.range - self.start_offset, (n, r)),
                "reach_rays": full(self.range, (n, r)),
            }
        return self._fast

    def clean_sample_args(self, robot_uids: NDArray[np.int64]) -> tuple[Any, ...] | None:
        """What the twins' ``obstacle_sample`` takes after the hits (``update``'s own on the
        twins' path: the robot table, the fan's geometry, the contour's constants); None where
        ``update`` would not take that one call (noise, faults, a contour window it cannot trace)."""
        tw: Any = fast.twins
        if self._noisy or self.faults.active or WINDOW > tw.CONTOUR_MAX_WINDOW:
            return None
        g = self._fast_geometry()
        return self._robot_table(robot_uids), g["start"], g["span"], g["reach_rays"], self.angles, GAP, CORNER, WINDOW

    def take(self, hit: NDArray[np.bool_], ranges: FloatArray, nearest: FloatArray, alpha: FloatArray, seen: NDArray[np.bool_]) -> ObstacleReading:
        """A reading sampled by the twins (``clean_sample_args``), as ``update`` keeps it."""
        self.reading = ObstacleReading(ranges=ranges, hit=hit, nearest=nearest, alpha=alpha, seen=seen)
        return self.reading

    def _robot_table(self, robot_uids: NDArray[np.int64]) -> NDArray[np.bool_]:
        if self.spec.ignore_robots and len(robot_uids):
            # the twins read an id past the table's end as no robot: no need to grow it to uid.max()
            return self._robot_bodies(robot_uids)
        return NO_ROBOTS

    def _update_fast(
        self, t: float, uid: NDArray[np.int64], fraction: FloatArray, robot_uids: NDArray[np.int64]
    ) -> ObstacleReading:
        tw: Any = fast.twins
        args = self.clean_sample_args(robot_uids)
        if args is not None:  # one compiled call for hits, clip and contour
            return self.take(*tw.obstacle_sample(uid, fraction, *args))
        g = self._fast_geometry()
        table = self._robot_table(robot_uids)
        if not self._noisy and not self.faults.active:
            hit, ranges, nearest = tw.obstacle_clean(uid, fraction, table, g["start"], g["span"], g["reach_rays"])
        else:
            hit, ranges = tw.obstacle_hits(uid, fraction, table, g["start"], g["span"])
            if self._noisy:
                ranges = ranges + self.rng.normal(0.0, self.noise, (self.n, self.spec.rays))
            ranges, hit = self.faults.apply(t, ranges, hit)
            ranges, nearest = tw.obstacle_clip(ranges, hit, g["start"], g["reach_rays"])
        alpha, seen = contour_alpha(self.angles, ranges, hit)
        self.reading = ObstacleReading(ranges=ranges, hit=hit, nearest=nearest, alpha=alpha, seen=seen)
        return self.reading

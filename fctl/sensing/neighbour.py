"""The neighbour sensor: distance, bearing and relative heading of each robot's target.

A target is measured only when it is within range, inside the field of view and, if line of
sight is on, the ray from the follower to the target's centre reaches the target first.
Otherwise it is *lost*: the sensor reports the last estimate (held) and the flag ``lost``; the
simulation loop then applies the configured fallback (``hold``: slow down, ``stop``: halt).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.geometry import FloatArray, relative_state, wrap, wrap_float
from fctl.scenario.spec import NeighbourSensor
from fctl.sensing.faults import FaultState

START_MARGIN = 0.005
# Teams up to this size take the numpy path's clean sample in Python floats (an ad hoc timeit
# of a sample with sight lines: 4 robots 22 -> 8 us, 16 robots 23 -> 18 us, even near 24).
SMALL_TEAM = 16
NO_ROWS = np.zeros(0, dtype=np.int64)  # no followers' sight lines


# A mount offset or footprint radius: one for every robot, or one per robot (a mixed team).
PerRobot = float | FloatArray


def _column(x: PerRobot) -> PerRobot:
    return x[:, None] if isinstance(x, np.ndarray) else x


def _off_centre(mount_x: PerRobot) -> bool:
    """np.any(mount_x); a plain number without numpy's wrapping of it (a tick asks this twice)."""
    return bool(np.any(mount_x)) if isinstance(mount_x, np.ndarray) else bool(mount_x)


def mount_points(poses: FloatArray, mount_x: PerRobot) -> FloatArray:
    """Where each robot's sensor sits in the plane: ``mount_x`` ahead of its centre."""
    if not _off_centre(mount_x):
        return poses[:, :2]
    return poses[:, :2] + _column(mount_x) * np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], axis=1)


def seen_from_mount(poses: FloatArray, points: FloatArray, mount_x: PerRobot) -> tuple[FloatArray, FloatArray]:
    """Distance and bearing of ``points[i]`` from robot i's sensor mount."""
    delta = points - mount_points(poses, mount_x)
    return np.hypot(delta[:, 0], delta[:, 1]), wrap(np.arctan2(delta[:, 1], delta[:, 0]) - poses[:, 2])


def sight_lines(
    poses: FloatArray, points: FloatArray, mount_x: PerRobot, exit_radius: PerRobot, height: PerRobot
) -> tuple[FloatArray, FloatArray]:
    """Rays from robot i's sensor mount to ``points[i]``, each starting where it leaves the
    robot's own footprint (a circle of ``exit_radius``), at the sensor's height."""
    origin = mount_points(poses, mount_x)
    delta = points - origin
    dist = np.maximum(np.hypot(delta[:, 0], delta[:, 1]), 1e-9)
    unit = delta / dist[:, None]
    exit_at: PerRobot = exit_radius
    if _off_centre(mount_x):
        along = mount_x * (np.cos(poses[:, 2]) * unit[:, 0] + np.sin(poses[:, 2]) * unit[:, 1])
        reach = along * along - mount_x**2 + exit_radius**2
        exit_at = np.maximum(-along + np.sqrt(np.maximum(reach, 0.0)), 0.0)
    offset = np.minimum(exit_at, 0.5 * dist)
    starts = np.empty((len(poses), 3))
    ends = np.empty((len(poses), 3))
    starts[:, :2] = origin + unit * offset[:, None]
    ends[:, :2] = points
    starts[:, 2] = height
    ends[:, 2] = height
    return starts, ends


@dataclass
class NeighbourReading:
    d: FloatArray
    beta: FloatArray
    gamma: FloatArray
    lost: NDArray[np.bool_]
    ever_seen: NDArray[np.bool_]


class NeighbourSensorModel:
    """Per-robot state of the neighbour sensor (held estimate, faults).

    ``specs``, one per robot, gives each robot its own range, field of view, noise, bias and
    faults (``spec`` is the team's: its rate and line of sight hold for all); ``body_radius``,
    ``height`` and ``mount_x`` may be per-robot arrays (a mixed team).
    """

    def __init__(
        self,
        spec: NeighbourSensor,
        targets: NDArray[np.int64],
        body_radius: PerRobot,
        height: PerRobot,
        rng: np.random.Generator,
        mount_x: PerRobot = 0.0,
        specs: Sequence[NeighbourSensor] | None = None,
    ) -> None:
        self.spec = spec
        self.mount_x = mount_x if isinstance(mount_x, np.ndarray) else float(mount_x)
        self.exit_radius = body_radius + START_MARGIN
        self._mounted = bool(np.any(self.mount_x))  # range and bearing seen from a mount off centre
        self.targets = targets
        self.n = len(targets)
        self.followers = np.flatnonzero(targets >= 0)
        self._has_target = targets >= 0  # built once: update() asks it twice a sample
        # fctl.fast's one-pass clean sample: centred sensors, relative_state's twins' index type
        self._fused = targets.dtype == np.int64 and not self._mounted
        # The numpy path's clean sample of a small team, in Python floats (_update_clean_small)
        self._small = self._fused and self.n <= SMALL_TEAM
        self._target_list: list[int] = targets.tolist()
        self.height = height
        self.rng = rng
        own = list(specs) if specs is not None else [spec] * self.n
        self.range = np.array([s.range for s in own])
        self.half_fov = np.array([s.fov for s in own]) / 2
        self.bias_d = np.array([s.bias_d for s in own])
        self.bias_beta = np.array([s.bias_beta for s in own])
        self.sigma = np.array([[s.noise_d, s.noise_beta, s.noise_gamma] for s in own]).reshape(self.n, 3)
        self.noisy = bool((self.sigma > 0).any())
        self.faults = FaultState([s.faults for s in own], (self.n, 3), rng, row_is_sample=True)
        self._followers_small: list[int] = self.followers.tolist()
        self._small_limits = (self.range.tolist(), self.half_fov.tolist())
        self._small_bias = (self.bias_d.tolist(), self.bias_beta.tolist())
        m = len(self.followers)
        self._small_exit = tuple(np.broadcast_to(np.asarray(x, dtype=float), (m,)).tolist() for x in self._of_followers()[1:])
        self._fast_rays: tuple[Any, ...] | None = None  # fctl.fast: rays()'s arrays
        self._sensor_rows: FloatArray | None = None  # fctl.fast: _update_clean_fast's constants
        # (t, poses, d, beta, gamma): the true relative state of the last sample, which the
        # tick's state takes as its ground truth when it is of the same poses (``truth_of``).
        self._truth: tuple[float, FloatArray, FloatArray, FloatArray, FloatArray] | None = None
        zeros = np.zeros(self.n)
        self.reading = NeighbourReading(
            d=zeros.copy(),
            beta=zeros.copy(),
            gamma=zeros.copy(),
            lost=np.zeros(self.n, dtype=bool),
            ever_seen=np.zeros(self.n, dtype=bool),
        )

    def truth_of(self, t: float, poses: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        """relative_state(poses, targets) if this tick's sample computed it from ``poses``
        (None otherwise: not due this tick); the arrays are the sample's own, which nothing
        changes after it."""
        truth = self._truth
        if truth is None or truth[0] != t or truth[1] is not poses:
            return None
        return truth[2], truth[3], truth[4]

    @property
    def ray_count(self) -> int:
        return len(self.followers) if self.spec.line_of_sight else 0

    def rays(self, poses: FloatArray, out: tuple[FloatArray, FloatArray] | None = None) -> tuple[FloatArray, FloatArray]:
        """Line-of-sight rays from each follower's sensor to its target's centre; on the twins'
        path written into ``out`` where the caller lends two (followers, 3) arrays."""
        f = self.followers
        if fast.ON:
            tw: Any = fast.twins
            return tw.follower_sight_lines(poses, *self.sight_line_geometry(), out)  # type: ignore[no-any-return]
        if self._small and out is not None:
            return self._sight_lines_small(poses, out)
        mount, exit_radius, height = self._of_followers()
        return sight_lines(poses[f], poses[self.targets[f], :2], mount, exit_radius, height)

    def _sight_lines_small(self, poses: FloatArray, out: tuple[FloatArray, FloatArray]) -> tuple[FloatArray, FloatArray]:
        """sight_lines for a small team's followers at their centres, in Python floats, written
        into ``out``: the same operations in the same order (numpy's maximum and minimum as
        their comparisons), hypot by numpy on all the followers at once."""
        rows = poses.tolist()
        pairs = [(rows[i], rows[self._target_list[i]]) for i in self._followers_small]
        dx = [target[0] - own[0] for own, target in pairs]
        dy = [target[1] - own[1] for own, target in pairs]
        exit_at, height = self._small_exit
        starts, ends = [], []
        for q, (((x, y, _), (tx, ty, _)), h) in enumerate(zip(pairs, np.hypot(dx, dy).tolist(), strict=True)):
            dist = h if h >= 1e-9 or h != h else 1e-9  # np.maximum(h, 1e-9)
            ux, uy = dx[q] / dist, dy[q] / dist
            half, e = 0.5 * dist, exit_at[q]
            offset = e if e <= half or e != e else half  # np.minimum(exit_at, 0.5 * dist)
            starts.append((x + ux * offset, y + uy * offset, height[q]))
            ends.append((tx, ty, height[q]))
        out[0][...] = starts
        out[1][...] = ends
        return out

    def _of_followers(self) -> tuple[PerRobot, PerRobot, PerRobot]:
        """The followers' mount offsets, footprint radii and sensor heights."""
        f = self.followers
        return tuple(x[f] if isinstance(x, np.ndarray) else x for x in (self.mount_x, self.exit_radius, self.height))  # type: ignore[return-value]

    def sight_line_geometry(self) -> tuple[Any, ...]:
        """What the twins' ``follower_sight_lines`` takes after the poses (the followers, the
        targets, the followers' geometry): ``rays``' own on the twins' path."""
        return (self.followers, self.targets, *self._follower_geometry())

    def _follower_geometry(self) -> tuple[Any, ...]:
        """fctl.fast: the followers' geometry as arrays, and whether any mount is off centre; built once."""
        if self._fast_rays is None:
            m = len(self.followers)
            mount, exit_radius, height = self._of_followers()
            self._fast_rays = (
                *(np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), (m,))) for x in (mount, exit_radius, height)),
                bool(np.any(mount)),
            )
        return self._fast_rays

    def update(
        self,
        t: float,
        poses: FloatArray,
        los_uid: NDArray[np.int64] | None,
        robot_uids: NDArray[np.int64],
    ) -> NeighbourReading:
        """Take one sample for every follower."""
        los = self.spec.line_of_sight and los_uid is not None and len(self.followers)
        if fast.ON and self._fused and not self.faults.active and not self.noisy:
            return self._update_clean_fast(t, poses, los_uid if los else None, robot_uids)
        if self._small and not fast.ON and not self.faults.active and not self.noisy:
            return self._update_clean_small(t, poses, los_uid if los else None, robot_uids)
        d, beta, gamma = relative_state(poses, self.targets)
        self._truth = (t, poses, d, beta, gamma)
        d_s, beta_s = d, beta
        if self._mounted:  # range and field of view are the sensor's, at its mount
            d_s, beta_s = seen_from_mount(poses, poses[np.maximum(self.targets, 0), :2], self.mount_x)
        if fast.ON:
            tw: Any = fast.twins
            if los:
                visible = tw.neighbour_visible_los(
                    self._has_target, d_s, beta_s, self.range, self.half_fov, self.followers, los_uid, robot_uids, self.targets
                )
            else:
                visible = tw.neighbour_visible(self._has_target, d_s, beta_s, self.range, self.half_fov)
        else:
            visible = self._has_target & (d_s <= self.range) & (np.abs(beta_s) <= self.half_fov)
            if los:
                reaches = np.zeros(self.n, dtype=bool)
                reaches[self.followers] = los_uid == robot_uids[self.targets[self.followers]]
                visible &= reaches
        prev = self.reading
        if not self.faults.active and not self.noisy:
            # A clean sensor: the same values as below, without stacking them into samples.
            ok = visible
            if fast.ON:
                tw = fast.twins
                self.reading = NeighbourReading(*tw.neighbour_clean(
                    ok, self._has_target, d, beta, gamma, self.bias_d, self.bias_beta,
                    prev.d, prev.beta, prev.gamma, prev.ever_seen,
                ))  # fmt: skip
                return self.reading
            self.reading = NeighbourReading(
                d=np.where(ok, np.maximum(d + self.bias_d, 0.0), prev.d),
                beta=np.where(ok, wrap(beta + self.bias_beta), prev.beta),
                gamma=np.where(ok, wrap(gamma), prev.gamma),
                lost=self._has_target & ~ok,
                ever_seen=prev.ever_seen | ok,
            )
            return self.reading
        if fast.ON and self.noisy and not self.faults.active:
            tw = fast.twins
            z = self.rng.normal(0.0, 1.0, (self.n, 3))
            self.reading = NeighbourReading(*tw.neighbour_noisy(
                visible, self._has_target, d, beta, gamma, self.bias_d, self.bias_beta, z, self.sigma,
                prev.d, prev.beta, prev.gamma, prev.ever_seen,
            ))  # fmt: skip
            return self.reading
        noisy = np.stack([d + self.bias_d, beta + self.bias_beta, gamma], axis=1)
        if self.noisy:
            noisy = noisy + self.rng.normal(0.0, 1.0, (self.n, 3)) * self.sigma
        valid = np.repeat(visible[:, None], 3, axis=1)
        noisy, valid = self.faults.apply(t, noisy, valid)
        ok = valid.all(axis=1) & (self.targets >= 0)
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

    def _update_clean_small(
        self, t: float, poses: FloatArray, los_uid: NDArray[np.int64] | None, robot_uids: NDArray[np.int64]
    ) -> NeighbourReading:
        """update()'s clean sample at the robots' centres, one Python float at a time: a small
        team's sample is some thirty array operations of a few elements, each costing more
        than its arithmetic. The values are the array path's bit for bit: the same IEEE
        operations in the same order (as fctl.fast's twin spells them: numpy's maximum and
        where as comparisons), hypot and arctan2 by numpy itself on the whole team
        (tests/sensing/test_neighbour_small.py)."""
        rows = poses.tolist()
        n = self.n
        dx, dy, gamma = [0.0] * n, [0.0] * n, [0.0] * n
        for i, j in enumerate(self._target_list):
            if j >= 0:
                xi, yi, ti = rows[i]
                xj, yj, tj = rows[j]
                dx[i], dy[i], gamma[i] = xj - xi, yj - yi, wrap_float(ti - tj)
        d: list[float] = np.hypot(dx, dy).tolist()  # 0.0 without a target (hypot(0, 0)), as relative_state's
        heading: list[float] = np.arctan2(dy, dx).tolist()
        beta = [0.0] * n
        ok = [False] * n
        reach, half_fov = self._small_limits
        uids = robot_uids.tolist() if los_uid is not None else None
        seen = los_uid.tolist() if los_uid is not None else None
        for q, i in enumerate(self._followers_small):
            beta[i] = b = wrap_float(heading[i] - rows[i][2])
            ok[i] = d[i] <= reach[i] and abs(b) <= half_fov[i] and (seen is None or seen[q] == uids[self._target_list[i]])  # type: ignore[index]
        prev = self.reading
        md, mb, mg = prev.d.tolist(), prev.beta.tolist(), prev.gamma.tolist()
        ever = prev.ever_seen.tolist()
        bias_d, bias_beta = self._small_bias
        for i in self._followers_small:
            if ok[i]:
                x = d[i] + bias_d[i]
                md[i] = x if x >= 0.0 or x != x else 0.0  # np.maximum(x, 0.0)
                mb[i] = wrap_float(beta[i] + bias_beta[i])
                mg[i] = wrap_float(gamma[i])
                ever[i] = True
        lost = [j >= 0 and not seen_now for j, seen_now in zip(self._target_list, ok, strict=True)]
        self._truth = (t, poses, np.array(d), np.array(beta), np.array(gamma))
        self.reading = NeighbourReading(
            d=np.array(md), beta=np.array(mb), gamma=np.array(mg), lost=np.array(lost), ever_seen=np.array(ever)
        )
        return self.reading

    def clean_sample_args(self, robot_uids: NDArray[np.int64]) -> tuple[Any, ...] | None:
        """What the twins' clean sample of a sensor with sight lines takes after the poses and
        the sight lines' hits (``update``'s own on the twins' path): the targets, the sensor's
        constants, the followers, the robots' bodies, the last reading's d, beta, gamma and
        ever_seen; None where ``update`` would not take that path (noise, faults, a mount off
        centre, no sight lines)."""
        if not (self._fused and not self.faults.active and not self.noisy and self.spec.line_of_sight and len(self.followers)):
            return None
        if self._sensor_rows is None:
            self._sensor_rows = np.array([self.range, self.half_fov, self.bias_d, self.bias_beta], dtype=float)
        prev = self.reading
        return self.targets, self._has_target, self._sensor_rows, self.followers, robot_uids, prev.d, prev.beta, prev.gamma, prev.ever_seen

    def take(self, d: FloatArray, beta: FloatArray, gamma: FloatArray, lost: NDArray[np.bool_], ever_seen: NDArray[np.bool_]) -> NeighbourReading:
        """A reading sampled by the twins (``clean_sample_args``), as ``update`` keeps it."""
        self.reading = NeighbourReading(d, beta, gamma, lost, ever_seen)
        return self.reading

    def hold_truth(self, t: float, poses: FloatArray, d: FloatArray, beta: FloatArray, gamma: FloatArray) -> None:
        """relative_state(poses, targets) at ``t``, computed by the twins' sample (``take``'s),
        as ``update`` keeps it for ``truth_of``."""
        self._truth = (t, poses, d, beta, gamma)

    def _update_clean_fast(self, t: float, poses: FloatArray, los_uid: NDArray[np.int64] | None, robot_uids: NDArray[np.int64]) -> NeighbourReading:
        """fctl.fast, a clean sensor at the robots' centres: update()'s numbers in two compiled
        calls around numpy's arctan2 (relative_state, the visibility and the reading)."""
        tw: Any = fast.twins
        if self._sensor_rows is None:  # the sensor's constants as the one array the twin reads (clean_sample_args too)
            self._sensor_rows = np.array([self.range, self.half_fov, self.bias_d, self.bias_beta], dtype=float)
        followers, uid = (self.followers, los_uid) if los_uid is not None else (NO_ROWS, NO_ROWS)
        prev = self.reading
        sample = tw.neighbour_sample_clean(
            poses, self.targets, self._has_target, self._sensor_rows, followers, uid, robot_uids,
            prev.d, prev.beta, prev.gamma, prev.ever_seen,
        )  # fmt: skip
        self.reading = NeighbourReading(*sample[:5])
        self.hold_truth(t, poses, *sample[5:])
        return self.reading

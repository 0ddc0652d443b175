"""Every robot that each robot's neighbour sensor sees, not only its target.

The paper's laws read one target; a user's law (or a learning agent) may want the whole
neighbourhood. The same sensor limits apply: range, field of view, line of sight (one ray per
candidate pair, cast in the tick's batch), bias and noise. Sensor faults are modelled on the
target measurement only. A small team's cost is O(N^2) per sample; from ``GRID_FROM`` robots
the pairs in range are found through a grid (``fctl.sensing.grid``), O(N * neighbours), with the
same entries. The list is computed only when a law needs it or a caller of ``Simulation`` asks
for it.

In a team with per-robot settings (``robot 3: neighbour range=2``, a mixed team's mounts and
footprints), each observer's list uses its own range, field of view, bias, noise, mount and
footprint; line of sight and the rate stay the team's, as for the target measurement.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray, wrap
from fctl.registry.laws import NeighbourList
from fctl.scenario.spec import NeighbourSensor
from fctl.sensing.grid import GRID_FROM, IntArray, ordered_pairs
from fctl.sensing.neighbour import START_MARGIN, seen_from_mount, sight_lines

# The settings an observer may have of its own (``robot N: neighbour ...``).
_OWN_FIELDS = ("range", "fov", "bias_d", "bias_beta", "noise_d", "noise_beta", "noise_gamma")


class _Own:
    """Each entry's observer's own bias and noise, read like a NeighbourSensor's fields."""

    def __init__(self, own: dict[str, FloatArray], observer: NDArray[np.int64]) -> None:
        self.bias_d, self.bias_beta = own["bias_d"][observer], own["bias_beta"][observer]
        self.noise_d, self.noise_beta = own["noise_d"][observer], own["noise_beta"][observer]
        self.noise_gamma = own["noise_gamma"][observer]


class NeighbourListSensor:
    def __init__(
        self,
        spec: NeighbourSensor,
        n: int,
        body_radius: float | FloatArray,
        height: float | FloatArray,
        rng: np.random.Generator,
        mount_x: float | FloatArray = 0.0,
        specs: tuple[NeighbourSensor, ...] | None = None,
    ) -> None:
        self.spec = spec
        self.n = n
        self.mount_x: float | FloatArray = mount_x if isinstance(mount_x, np.ndarray) else float(mount_x)
        self.exit_radius = body_radius + START_MARGIN
        self.height = height
        self.rng = rng
        # Each observer's own settings (N,), or None: the team's spec for all.
        self.own: dict[str, FloatArray] | None = None
        if specs:
            self.own = {k: np.array([float(getattr(q, k)) for q in specs]) for k in _OWN_FIELDS}
        self._pairs: tuple[NDArray[np.int64], NDArray[np.int64]] = (
            np.zeros(0, dtype=np.int64),
            np.zeros(0, dtype=np.int64),
        )
        self._state: tuple[FloatArray, FloatArray, FloatArray] | None = None

    def _relative(self, poses: FloatArray) -> tuple[IntArray, IntArray, FloatArray, FloatArray, FloatArray]:
        """(i, j, d, beta, gamma) of every pair that may be in range: robot j seen from robot i.

        A small team computes all (N, N) pairs; a large one only the grid's candidates, with the
        very same arithmetic per pair (each on contiguous arrays, as the (N, N) ones are)."""
        if self.n < GRID_FROM:
            dx = poses[None, :, 0] - poses[:, None, 0]
            dy = poses[None, :, 1] - poses[:, None, 1]
            ii, jj = np.indices((self.n, self.n)).reshape(2, -1)
            heading: FloatArray = poses[:, None, 2]
            other: FloatArray = poses[None, :, 2]
        else:
            ii, jj = ordered_pairs(poses[:, :2], self._reach())
            dx = poses[jj, 0] - poses[ii, 0]
            dy = poses[jj, 1] - poses[ii, 1]
            heading, other = poses[ii, 2], poses[jj, 2]
        d = np.hypot(dx, dy)
        beta = wrap(np.arctan2(dy, dx) - heading)
        gamma = wrap(other - heading)
        return ii, jj, d.reshape(-1), beta.reshape(-1), gamma.reshape(-1)

    def _reach(self) -> float:
        """The farthest a robot's centre can be from an observer's and still be in range."""
        reach = float(np.max(self.own["range"])) if self.own else float(self.spec.range)
        return reach + float(np.max(np.abs(self.mount_x)))

    def rays(self, poses: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Sight lines of every pair within range and field of view (none if line of sight is off)."""
        ii, jj, d, beta, gamma = self._relative(poses)
        d_s, beta_s = d, beta
        if np.any(self.mount_x):  # range and field of view are the sensor's, at its mount
            mount = self.mount_x[ii] if isinstance(self.mount_x, np.ndarray) else self.mount_x
            d_s, beta_s = seen_from_mount(poses[ii], poses[jj, :2], mount)
        own = self.own
        reach = own["range"][ii] if own else self.spec.range
        half_fov = own["fov"][ii] / 2 if own else self.spec.fov / 2
        inside = (d_s <= reach) & (np.abs(beta_s) <= half_fov) & (ii != jj)
        self._state = (d[inside], beta[inside], gamma[inside])
        i, j = ii[inside], jj[inside]
        self._pairs = (i, j)
        if not self.spec.line_of_sight or len(i) == 0:
            return np.zeros((0, 3)), np.zeros((0, 3))
        mount, exit_radius, height = (
            x[i] if isinstance(x, np.ndarray) else x for x in (self.mount_x, self.exit_radius, self.height)
        )
        return sight_lines(poses[i], poses[j, :2], mount, exit_radius, height)

    def update(self, poses: FloatArray, los_uid: NDArray[np.int64], robot_ids: NDArray[np.int64]) -> NeighbourList:
        if self._state is None:
            self.rays(poses)
        assert self._state is not None
        d, beta, gamma = self._state
        i, j = self._pairs
        seen = np.ones(len(i), dtype=bool)
        if self.spec.line_of_sight and len(i):
            seen = los_uid[: len(i)] == robot_ids[j]
        i, j = i[seen], j[seen]
        s: NeighbourSensor | _Own = self.spec if self.own is None else _Own(self.own, i)
        md = d[seen] + s.bias_d
        mb = beta[seen] + s.bias_beta
        mg = gamma[seen]
        if np.any(s.noise_d > 0) or np.any(s.noise_beta > 0) or np.any(s.noise_gamma > 0):
            noise = self.rng.normal(0.0, 1.0, (len(i), 3))
            md = md + noise[:, 0] * s.noise_d
            mb = mb + noise[:, 1] * s.noise_beta
            mg = mg + noise[:, 2] * s.noise_gamma
        counts = np.bincount(i, minlength=self.n)
        # A small team pads to N - 1 columns; a large one to the most robots any robot saw, so
        # that the list stays O(N * neighbours) (its entries are the same either way).
        k = max(self.n - 1, 1) if self.n < GRID_FROM else max(int(counts.max(initial=0)), 1)
        # Column of each entry within its row: entries are sorted by row (np.nonzero order).
        col = np.arange(len(i)) - np.repeat(np.cumsum(counts) - counts, counts)
        ids = np.full((self.n, k), -1, dtype=np.int64)
        out_d = np.zeros((self.n, k))
        out_b = np.zeros((self.n, k))
        out_g = np.zeros((self.n, k))
        mask = np.zeros((self.n, k), dtype=bool)
        ids[i, col] = j
        out_d[i, col] = np.maximum(md, 0.0)
        out_b[i, col] = wrap(mb)
        out_g[i, col] = wrap(mg)
        mask[i, col] = True
        self._state = None
        return NeighbourList(ids=ids, d=out_d, beta=out_b, gamma=out_g, mask=mask)

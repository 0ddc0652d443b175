"""What one robot's sensor knows of every other robot: the pairwise geometry, gates and line of
sight that the registered pair sensors (``range``, ``bearing``, ``relpos``) share.

A reading is (N, N): entry [i, j] is robot i's view of robot j, the diagonal never measured.
One sample computes ``Pairs``: every pair of a small team as (N, N) arrays, or, from
``GRID_FROM`` robots, only the pairs the grid finds within the sensor's reach as (P,) arrays,
with the same arithmetic per pair and the same random numbers (every pair's draw is still
taken, row by row, and kept only where needed), so both give the same reading. A sensor's
``rays`` and ``read`` get the same poses for one sample, so both find the same pairs and
candidate mask, and the mask's pairs in row-major order are both the order its sight lines are
cast in and the order their hits are read back in. Typical use::

    pairs = near(setup, s, poses)
    d, bearing = from_mount(setup, poses, pairs)
    inside = d <= pairs.obs(s["range"])
    rays = los_rays(setup, s, poses, inside, pairs)                 # in rays()
    measured = visible(setup, s, inside, sample.hit_body, pairs)   # in read(), the same inside
    reading = pairs.fill(measured, d)                               # (N, N), NaN elsewhere
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray, wrap
from fctl.registry.sensors import SensorSetup, Settings
from fctl.sensing.grid import GRID_FROM, IntArray, ordered_pairs
from fctl.sensing.neighbour import START_MARGIN, mount_points, sight_lines

BoolArray = NDArray[np.bool_]

# Rows of one (N, N) draw taken at a time on the grid's path: bounds its memory to
# _BLOCK * N numbers (8 MB at 1,000 robots), however large the team.
_BLOCK = 1024


@dataclass(frozen=True)
class Pairs:
    """The pairs of one sample: all of them (``i`` None, (N, N) arrays) or the candidates
    (i[k], j[k]) in row-major order ((P,) arrays)."""

    n: int
    i: IntArray | None = None
    j: IntArray | None = None

    def obs(self, x: np.ndarray) -> np.ndarray:
        """A per-robot array (N,) read as the observer's, pair by pair."""
        return x[:, None] if self.i is None else x[self.i]

    def tgt(self, x: np.ndarray) -> np.ndarray:
        """A per-robot array (N,) read as the measured robot's, pair by pair."""
        return x[None, :] if self.j is None else x[self.j]

    def nonzero(self, wanted: BoolArray) -> tuple[IntArray, IntArray]:
        """The (i, j) of the wanted pairs, in row-major order."""
        if self.i is None or self.j is None:
            i, j = np.nonzero(wanted)
            return i, j
        return self.i[wanted], self.j[wanted]

    def normal(self, rng: np.random.Generator, lead: tuple[int, ...] = ()) -> FloatArray:
        """Standard normal draws of shape (*lead, N, N), kept at the pairs."""
        if self.i is None:
            return rng.normal(0.0, 1.0, (*lead, self.n, self.n))
        picked = [self._drawn(lambda shape: rng.normal(0.0, 1.0, shape)) for _ in range(int(np.prod(lead)))]
        return np.stack(picked).reshape(*lead, -1)

    def uniform(self, rng: np.random.Generator) -> FloatArray:
        """Uniform [0, 1) draws of shape (N, N), kept at the pairs."""
        return rng.random((self.n, self.n)) if self.i is None else self._drawn(rng.random)

    def _drawn(self, draw: Callable[[tuple[int, int]], FloatArray]) -> FloatArray:
        # One (N, N) draw taken a block of rows at a time: a generator's stream does not depend
        # on how a draw is split, so these are the dense draw's numbers, in its order.
        assert self.i is not None and self.j is not None
        out = np.empty(len(self.i))
        edges = np.searchsorted(self.i, np.arange(0, self.n + _BLOCK, _BLOCK))
        for b, r0 in enumerate(range(0, self.n, _BLOCK)):
            block = draw((min(_BLOCK, self.n - r0), self.n))
            lo, hi = edges[b], edges[b + 1]
            out[lo:hi] = block[self.i[lo:hi] - r0, self.j[lo:hi]]
        return out

    def fill(self, measured: BoolArray, value: FloatArray) -> FloatArray:
        """The (N, N) reading: ``value`` where measured, NaN elsewhere."""
        if self.i is None or self.j is None:
            return np.where(measured, value, np.nan)
        out = np.full((self.n, self.n), np.nan)
        out[self.i[measured], self.j[measured]] = value[measured]
        return out

    def count(self, measured: BoolArray) -> FloatArray:
        """How many robots each robot measured this sample, (N,)."""
        if self.i is None:
            return measured.sum(axis=1).astype(float)  # type: ignore[no-any-return]
        return np.bincount(self.i[measured], minlength=self.n).astype(float)


def near(setup: SensorSetup, s: Settings, poses: FloatArray, mounted: bool = True) -> Pairs:
    """The pairs a sample of ``s["range"]`` computes: all of a small team's, the grid's
    candidates of a large one (from the mount, ``mounted``, or between the centres)."""
    if setup.n < GRID_FROM:
        return Pairs(setup.n)
    reach = float(np.max(s["range"])) + (float(np.max(np.abs(setup.mount_x))) if mounted else 0.0)
    i, j = ordered_pairs(poses[:, :2], reach)
    return Pairs(setup.n, i, j)


def from_mount(setup: SensorSetup, poses: FloatArray, pairs: Pairs) -> tuple[FloatArray, FloatArray]:
    """Distance and bearing (in robot i's frame, wrapped) of robot j's centre from robot i's
    sensor mount, pair by pair."""
    mounts = mount_points(poses, setup.mount_x)
    if pairs.i is None:
        delta = poses[None, :, :2] - mounts[:, None, :]
    else:
        delta = poses[pairs.j, :2] - mounts[pairs.i]
    d = np.hypot(delta[..., 0], delta[..., 1])
    return d, wrap(np.arctan2(delta[..., 1], delta[..., 0]) - pairs.obs(poses[:, 2]))


def gate(s: Settings, inside: BoolArray, pairs: Pairs) -> BoolArray:
    """``inside`` less the diagonal (a robot never measures itself) and the rows of robots
    without the sensor (they cast no ray; their reading is NaN anyway). ``fitted`` is about
    the observer only: a robot without the sensor is still measured by those with it."""
    out = inside & pairs.obs(s["fitted"])
    if pairs.i is None:  # the grid's candidates never pair a robot with itself
        np.fill_diagonal(out, False)
    return out  # type: ignore[no-any-return]


def sight_rays(setup: SensorSetup, poses: FloatArray, wanted: BoolArray, pairs: Pairs) -> tuple[FloatArray, FloatArray] | None:
    """One ray per wanted pair, from robot i's mount (where it leaves i's footprint) to robot
    j's centre, at i's sensor height; None when no pair is wanted."""
    i, j = pairs.nonzero(wanted)
    if not len(i):
        return None
    return sight_lines(poses[i], poses[j, :2], setup.mount_x[i], setup.radius[i] + START_MARGIN, setup.height[i])


def in_sight(setup: SensorSetup, wanted: BoolArray, hit_body: NDArray[np.int64] | None, pairs: Pairs) -> BoolArray:
    """The wanted pairs whose sight line first hit robot j's body: the hits of the rays that
    ``sight_rays(setup, poses, wanted, pairs)`` cast, in their order."""
    i, j = pairs.nonzero(wanted)
    seen = np.zeros_like(wanted)
    if len(i):
        if hit_body is None or len(hit_body) != len(i):
            raise ValueError(f"{len(i)} sight lines were wanted but {0 if hit_body is None else len(hit_body)} hits came back")
        if pairs.i is None:
            seen[i, j] = hit_body == setup.bodies[j]
        else:
            seen[wanted] = hit_body == setup.bodies[j]
    return seen


def visible(setup: SensorSetup, s: Settings, inside: BoolArray, hit_body: NDArray[np.int64] | None, pairs: Pairs) -> BoolArray:
    """The gated pairs ``inside`` that are measured: all of them for robots without line of
    sight, those in sight for robots with it (``s["line_of_sight"]``)."""
    cand = gate(s, inside, pairs)
    los = pairs.obs(s["line_of_sight"])
    return (cand & ~los) | in_sight(setup, cand & los, hit_body, pairs)  # type: ignore[no-any-return]


def los_rays(
    setup: SensorSetup, s: Settings, poses: FloatArray, inside: BoolArray, pairs: Pairs
) -> tuple[FloatArray, FloatArray] | None:
    """The sight lines ``visible`` reads back: one per gated pair of a robot with line of sight."""
    return sight_rays(setup, poses, gate(s, inside, pairs) & pairs.obs(s["line_of_sight"]), pairs)


def dropped(rng: np.random.Generator, s: Settings, pairs: Pairs) -> BoolArray:
    """Which pairs lose this sample, each with its observer's ``dropout`` probability. One draw
    per pair every sample, so the dropout rate changes which pairs are kept, never the random
    numbers drawn after it."""
    return pairs.uniform(rng) < pairs.obs(s["dropout"])  # type: ignore[no-any-return]

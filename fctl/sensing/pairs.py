"""What one robot's sensor knows of every other robot: the pairwise geometry, gates and line of
sight that the registered pair sensors (``range``, ``bearing``, ``relpos``) share.

Every array is (N, N): entry [i, j] is robot i's view of robot j, the diagonal never measured.
A sensor's ``rays`` and ``read`` get the same poses for one sample, so both compute the same
candidate mask and the pairs of ``np.nonzero(mask)`` (row-major, deterministic) are both the
order its sight lines are cast in and the order their hits are read back in. Typical use::

    d, bearing = from_mount(setup, poses)
    inside = d <= s["range"][:, None]
    rays = los_rays(setup, s, poses, inside)                 # in rays()
    measured = visible(setup, s, inside, sample.hit_body)   # in read(), the same inside
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray, wrap
from fctl.registry.sensors import SensorSetup, Settings
from fctl.sensing.neighbour import START_MARGIN, mount_points, sight_lines

BoolArray = NDArray[np.bool_]


def from_mount(setup: SensorSetup, poses: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Distance and bearing (in robot i's frame, wrapped) of robot j's centre from robot i's
    sensor mount, (N, N) each."""
    delta = poses[None, :, :2] - mount_points(poses, setup.mount_x)[:, None, :]
    d = np.hypot(delta[..., 0], delta[..., 1])
    return d, wrap(np.arctan2(delta[..., 1], delta[..., 0]) - poses[:, 2, None])


def gate(s: Settings, inside: BoolArray) -> BoolArray:
    """``inside`` less the diagonal (a robot never measures itself) and the rows of robots
    without the sensor (they cast no ray; their reading is NaN anyway). ``fitted`` is about
    the observer only: a robot without the sensor is still measured by those with it."""
    out = inside & s["fitted"][:, None]
    np.fill_diagonal(out, False)
    return out


def sight_rays(setup: SensorSetup, poses: FloatArray, wanted: BoolArray) -> tuple[FloatArray, FloatArray] | None:
    """One ray per wanted pair, from robot i's mount (where it leaves i's footprint) to robot
    j's centre, at i's sensor height; None when no pair is wanted."""
    i, j = np.nonzero(wanted)
    if not len(i):
        return None
    return sight_lines(poses[i], poses[j, :2], setup.mount_x[i], setup.radius[i] + START_MARGIN, setup.height[i])


def in_sight(setup: SensorSetup, wanted: BoolArray, hit_body: NDArray[np.int64] | None) -> BoolArray:
    """The wanted pairs whose sight line first hit robot j's body: the hits of the rays that
    ``sight_rays(setup, poses, wanted)`` cast, in their order."""
    i, j = np.nonzero(wanted)
    seen = np.zeros_like(wanted)
    if len(i):
        if hit_body is None or len(hit_body) != len(i):
            raise ValueError(f"{len(i)} sight lines were wanted but {0 if hit_body is None else len(hit_body)} hits came back")
        seen[i, j] = hit_body == setup.bodies[j]
    return seen


def visible(setup: SensorSetup, s: Settings, inside: BoolArray, hit_body: NDArray[np.int64] | None) -> BoolArray:
    """The gated pairs ``inside`` that are measured: all of them for robots without line of
    sight, those in sight for robots with it (``s["line_of_sight"]``)."""
    cand = gate(s, inside)
    los = s["line_of_sight"][:, None]
    return (cand & ~los) | in_sight(setup, cand & los, hit_body)


def los_rays(setup: SensorSetup, s: Settings, poses: FloatArray, inside: BoolArray) -> tuple[FloatArray, FloatArray] | None:
    """The sight lines ``visible`` reads back: one per gated pair of a robot with line of sight."""
    return sight_rays(setup, poses, gate(s, inside) & s["line_of_sight"][:, None])


def dropped(rng: np.random.Generator, n: int, s: Settings) -> BoolArray:
    """Which pairs lose this sample, each with its observer's ``dropout`` probability. One draw
    per pair every sample, so the dropout rate changes which pairs are kept, never the random
    numbers drawn after it."""
    return rng.random((n, n)) < s["dropout"][:, None]


def count(measured: BoolArray) -> FloatArray:
    """How many robots each robot measured this sample, (N,)."""
    return measured.sum(axis=1).astype(float)

"""The one place that casts rays: PyBullet ``rayTestBatch`` for many rays at once.

Typical use::

    hits = cast(client, starts, ends)        # starts, ends: (R, 3) world points
    hits.uid[k], hits.fraction[k]            # -1 and 1.0 where ray k hit nothing
"""

from __future__ import annotations

import operator

import numpy as np
from numpy.typing import NDArray

from fctl.engine.backend import RayHits
from fctl.sim.quiet import import_pybullet

# The first import prints a build-time banner from C; imported through fctl it does not.
p = import_pybullet()

# PyBullet refuses batches above 16384 rays (and returned one ray short at exactly that size
# in 3.2.7), so larger casts are split.
MAX_BATCH = 16000

# Fields of one rayTestBatch result tuple: (objectUniqueId, linkIndex, hitFraction, ...).
_UID = operator.itemgetter(0)
_FRACTION = operator.itemgetter(2)


def cast(client: int, starts: NDArray[np.float64], ends: NDArray[np.float64]) -> RayHits:
    """Cast rays from ``starts`` to ``ends`` and return the first body each one hits."""
    n = len(starts)
    if n <= MAX_BATCH:  # one batch (every team below a thousand robots): no copies into place
        return RayHits(*_batch(client, starts, ends))
    uid = np.empty(n, dtype=np.int64)
    frac = np.empty(n, dtype=np.float64)
    for lo in range(0, n, MAX_BATCH):
        hi = min(n, lo + MAX_BATCH)
        uid[lo:hi], frac[lo:hi] = _batch(client, starts[lo:hi], ends[lo:hi])
    return RayHits(uid=uid, fraction=frac)


def _batch(client: int, starts: NDArray[np.float64], ends: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """One rayTestBatch call: the body ids and hit fractions of at most MAX_BATCH rays."""
    # PyBullet reads float64 arrays as they are (built with numpy), the same doubles as
    # .tolist() gives it, without building lists of Python floats first.
    result = p.rayTestBatch(
        np.ascontiguousarray(starts, dtype=np.float64),
        np.ascontiguousarray(ends, dtype=np.float64),
        physicsClientId=client,
    )
    n = len(starts)
    return np.fromiter(map(_UID, result), np.int64, n), np.fromiter(map(_FRACTION, result), np.float64, n)

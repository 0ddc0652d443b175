"""Which logged ticks a figure or a page keeps of a big run; no matplotlib.

A 10,000-robot minute logged at 20 Hz is 12 million poses: more than a figure has pixels or a
page should carry. Both keep every ``stride``-th tick, the stride chosen so that ticks x robots
stays within a budget, and always the last tick (where a run ends is what one looks for).

Typical use::

    stride = stride_for(ticks=1201, robots=10_000, budget=500_000)    # 25
    keep = kept_ticks(1201, stride)                                   # 0, 25, ..., 1200
"""

from __future__ import annotations

import math

import numpy as np

from fctl.results.files import IntArray


def stride_for(ticks: int, robots: int, budget: int, at_least: int = 1) -> int:
    """The smallest stride (>= ``at_least``) keeping ticks x robots within ``budget`` values
    (each robot needs two ticks, so a stride never drops more than all but the first and last)."""
    if ticks <= 2 or robots <= 0:
        return max(at_least, 1)
    per_robot = max(budget // robots, 2)
    return max(at_least, 1, math.ceil((ticks - 1) / (per_robot - 1)))


def kept_ticks(ticks: int, stride: int) -> IntArray:
    """Tick indices 0, stride, 2 stride, ... and the last one."""
    keep = np.arange(0, ticks, max(stride, 1))
    if keep.size and keep[-1] != ticks - 1:
        keep = np.r_[keep, ticks - 1]
    return keep

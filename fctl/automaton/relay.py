"""Delayed team events in memory that does not grow with the team squared or the run's length.

A team event reaches robot i from robot j after hops(i, j) hop delays. Two relays compute
what each robot sees, tick by tick:

- ``LeaderRelay`` (scope ``leader``): robot i sees the leader's value of ``lag[i]`` ticks ago.
  Only the leader's changes are stored (tick, value), and only those still inside the largest
  lag: a hop delay longer than the run no longer keeps (and re-stacks) every tick.
- ``TreeRelay`` (scope ``any``): robot i sees any robot j's value of hops(i, j) * k ticks ago.
  Messages travel along the 2(N - 1) directed edges of the formation tree, each delayed k ticks
  and forwarded to every neighbour but the sender, so the cost is O(N * k) memory and O(N)
  time per tick instead of the (N, N) hop table (6000 robots: 0.6 GB) of all pairs.

Before the first tick every robot's value is taken to have been its first one (a relay starts
full), as the history-based version did.

Typical use::

    relay = TreeRelay(targets=(-1, 0, 1), k=4)
    seen = relay.push(own)   # (N,) bools, once per control tick
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

BoolArray = NDArray[np.bool_]


class LeaderRelay:
    """Robot i sees the leader's own value of ``lags[i]`` ticks ago (tick 0's before the run)."""

    def __init__(self, lags: NDArray[np.int64]) -> None:
        self.lags = lags
        self.max_lag = int(lags.max(initial=0))
        self.tick = -1
        self.ticks: list[int] = []  # ticks at which the leader's value changed (the first: 0)
        self.values: list[bool] = []

    def push(self, own: BoolArray) -> BoolArray:
        self.tick += 1
        value = bool(own[0])
        if not self.values or self.values[-1] != value:
            self.ticks.append(self.tick)
            self.values.append(value)
        # Changes older than the largest lag are only needed for their value: keep the last one.
        oldest = self.tick - self.max_lag
        while len(self.ticks) > 1 and self.ticks[1] <= oldest:
            del self.ticks[0]
            del self.values[0]
        wanted = np.maximum(self.tick - self.lags, self.ticks[0])
        index = np.searchsorted(np.asarray(self.ticks), wanted, side="right") - 1
        return np.asarray(self.values, dtype=bool)[index]


class TreeRelay:
    """Robot i sees whether any robot j's own value was true hops(i, j) * k ticks ago."""

    def __init__(self, targets: tuple[int, ...], k: int) -> None:
        self.n = len(targets)
        self.k = k
        child = np.array([i for i, t in enumerate(targets) if t >= 0], dtype=np.int64)
        parent = np.array([targets[i] for i in child], dtype=np.int64)
        # Directed edges: child -> parent, then parent -> child; edge e's reverse is e +- m.
        m = len(child)
        self.src = np.concatenate([child, parent])
        self.dst = np.concatenate([parent, child])
        self.rev = np.concatenate([np.arange(m, 2 * m), np.arange(m)])
        self.ring: NDArray[np.bool_] | None = None  # (k, E): what each edge delivers, by tick
        self.tick = -1

    def _sends(self, own: BoolArray, arrive: BoolArray) -> BoolArray:
        # u forwards to v what it has (its own value or anything that arrived) except what came
        # from v itself: that would echo v's value back to it, hops later.
        count = np.bincount(self.dst, weights=arrive, minlength=self.n)
        return own[self.src] | (count[self.src] - arrive[self.rev] > 0.5)

    def _start(self, own: BoolArray) -> NDArray[np.bool_]:
        # The steady state of a constant first value: what every edge carries once it has
        # been propagating for longer than the tree is deep.
        sends = np.zeros(len(self.src), dtype=bool)
        for _ in range(self.n):
            new = self._sends(own, sends)
            if np.array_equal(new, sends):
                break
            sends = new
        return np.repeat(sends[None, :], self.k, axis=0)

    def push(self, own: BoolArray) -> BoolArray:
        if self.k == 0 or len(self.src) == 0:
            return np.full(self.n, bool(own.any()))
        self.tick += 1
        if self.ring is None:
            self.ring = self._start(own)
        slot = self.tick % self.k
        arrive = self.ring[slot]
        seen = own.copy()
        np.logical_or.at(seen, self.dst, arrive)
        self.ring[slot] = self._sends(own, arrive)
        return seen

"""What the environments record of an episode: the commands it applied and its ``Results``.

An environment's ``Simulation`` keeps no arrays of its own (``keep_arrays=False``): its one
observer, ``EpisodeRecorder``, is the run's ``ArrayRecorder`` (the same rows, so ``results``
are ``fctl run``'s) and also keeps the commands the last commanded tick applied, which the
observation (``own_motion``) and the reward's effort read. While a batch steps its members as
one stacked tick, the batch records every member's rows at once (``GroupRecorder``: one copy
per field and tick over all the members' robots, instead of one per member) and hands each
member its slice when it leaves the group; the member's own recorder is ``held`` meanwhile.

    recorder = EpisodeRecorder(n, keep=True)
    sim = Simulation(scenario, observers=[recorder], keep_arrays=False)
    ...
    results = recorder.results(sim.close())    # the run's summary with the recorded arrays
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from fctl.engine.observers import ArrayRecorder, Frame
from fctl.engine.results import Results
from fctl.engine.state import TickState

if TYPE_CHECKING:
    from fctl.engine.simulation import Simulation

Arrays = dict[str, np.ndarray]  # a Results field -> its (T, ...) array


class EpisodeRecorder(ArrayRecorder):
    """One episode's observer: its applied commands and, when ``keep``, its events and rows."""

    def __init__(self, n: int, keep: bool) -> None:
        super().__init__()
        self.keep = keep
        self._clear(n)

    def _clear(self, n: int) -> None:
        self.data = {k: [] for k in self.KEYS}
        self.sensed = {}
        self.events = []
        self.v = np.zeros(n)
        self.omega = np.zeros(n)
        self.vy = np.zeros(n)  # lateral speeds: a holonomic drive's, zero for the others
        # While True a stacked group records this episode's ticks (``GroupRecorder``), and
        # ``given`` holds its rows once the group hands them over.
        self.held = False
        self.given: Arrays | None = None

    def start(self, sim: Simulation) -> None:
        self._clear(sim.n)

    @property
    def reads_ticks(self) -> bool:
        return not self.held

    def event(self, record: dict[str, Any]) -> None:
        if self.keep:
            self.events.append(record)

    def tick(self, frame: Frame) -> None:
        if self.held:
            return
        # The final tick is recorded with the automaton's command but never applied.
        if not frame.last:
            self.v = frame.v.copy()
            self.omega = frame.omega.copy()
            if frame.vy is not None:
                self.vy = frame.vy.copy()
        if self.keep:
            super().tick(frame)

    def results(self, results: Results) -> Results:
        """``results`` (the simulation's, without arrays) with this episode's recorded ones."""
        if not self.keep:
            return results
        arrays: dict[str, Any] = self.given if self.given is not None else {k: np.stack(rows) for k, rows in self.data.items() if rows}
        ticks = len(arrays["t"]) if "t" in arrays else 0
        if "vy" not in arrays:  # as Simulation's own recorder: zero where no drive moves sideways
            arrays["vy"] = np.zeros((ticks, results.poses.shape[1]))
        sensed = {name: np.stack(rows) for name, rows in self.sensed.items()}
        return dataclasses.replace(results, **arrays, events=list(self.events), sensed=sensed)


class GroupRecorder:
    """The rows of M members stepped as one stacked tick, recorded once over all their robots
    (member m: rows m*N..(m+1)*N); ``member(m)`` gives one member's arrays."""

    def __init__(self, m: int, n: int) -> None:
        self.m, self.n = m, n
        self._rows = ArrayRecorder()
        self._stacked: Arrays | None = None

    def tick(self, k: int, dt: float, state: TickState) -> None:
        """Record tick ``k`` (its time as the engine computes it, ``k * dt``) from its state."""
        self._rows.tick(Frame(k=k, t=k * dt, last=False, state=state))

    def member(self, m: int) -> Arrays:
        """Member m's (T, ...) arrays, its own copies."""
        if self._stacked is None:
            self._stacked = {k: np.stack(rows) for k, rows in self._rows.data.items() if rows}
        rows = slice(m * self.n, (m + 1) * self.n)
        # t is one value per tick for every member; every other field has a robot axis.
        return {k: a.copy() if k == "t" else a[:, rows].copy() for k, a in self._stacked.items()}

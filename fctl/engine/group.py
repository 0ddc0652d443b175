"""Several runs of one mission stepped in lockstep in one process, each exactly as it is alone.

    group = SimulationGroup([Simulation(sc_a, out_dir=a), Simulation(sc_b, out_dir=b)])
    outcomes = group.run()          # one Results or the exception that ended each run

Every member keeps everything a run owns: its own world (its body ids and ray results are those
of its run alone), its own sensor random streams (spawned from its own seed), its own automaton,
observers and run directory. Members whose kinematic PyBullet scenes are built alike share one
client (``Simulation.share_scenes``, ``fctl.sim.backend.PyBulletBackend.share``): the bodies
hold one member's poses at a time, and each writes its own before it casts. What the group shares is the process and the tick: one tick of
the group is one tick of every member that has not finished. Where the members can be stacked
(``fctl.engine.stacked``: the usual sweep of gains and seeds) that tick is ONE kernel call over
the robots of every member; otherwise each member's own tick, one after the other. Either way a
test compares every file of a grouped run with the same run made alone.

Failure isolation: a member whose user code raises ends like a run alone (``complete: false``,
the error in its summary, its outputs kept) and leaves the group; the others go on. An interrupt
ends every member that has not finished (``complete: false``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from fctl.engine.backend import release_scenes
from fctl.engine.kernel import UserCodeError
from fctl.engine.results import Interrupted, Results
from fctl.results.record import OutputWriteError

if TYPE_CHECKING:
    from fctl.engine.simulation import Simulation

Outcome = Results | BaseException


class SimulationGroup:
    """Steps its members in lockstep; see the module docstring."""

    def __init__(self, members: Sequence[Simulation]) -> None:
        self.members = list(members)
        self.tick = ""  # which tick function ran the group (fctl.engine.stacked.stepper)

    def run(self) -> list[Outcome]:
        """Run every member to its end; an exception a member raised is its outcome."""
        from fctl.engine.simulation import heap_frozen

        scenes: dict[object, object] = {}  # the members' shared worlds (Simulation.share_scenes)
        for sim in self.members:
            sim.share_scenes(scenes)
        try:
            with heap_frozen():  # as Simulation.run: the heap before the runs is not scanned
                return self._run()
        finally:
            release_scenes(scenes)  # every member has built: no client is kept for another

    def _run(self) -> list[Outcome]:
        outcomes: dict[int, Outcome] = {}
        live: list[int] = []
        for i, sim in enumerate(self.members):
            try:
                sim.reset()
            except BaseException as err:  # noqa: BLE001 - one member's failure is its own
                if isinstance(err, KeyboardInterrupt):
                    self._interrupt(live, outcomes)
                    raise
                outcomes[i] = err
                continue
            live.append(i)
        try:
            from fctl.engine.stacked import stepper

            step, self.tick = stepper([self.members[i] for i in live])
            while live:
                failed = step([self.members[i] for i in live])
                for j in sorted(failed, reverse=True):
                    i = live.pop(j)
                    outcomes[i] = self._fail(self.members[i], failed[j])
                done = [i for i in live if self.members[i].done]
                for i in done:
                    outcomes[i] = self.members[i].close()
                    live.remove(i)
        except KeyboardInterrupt:
            self._interrupt(live, outcomes)
        return [outcomes[i] for i in range(len(self.members))]

    @classmethod
    def _fail(cls, sim: Simulation, err: BaseException) -> Outcome:
        # As ``Simulation.run`` does for a run alone: a user's code that raised ends the run
        # with complete: false and the error in summary.json, outputs kept; a write the disk
        # refused ends it as an interrupt does (whole ticks kept, the summary says why).
        if isinstance(err, OutputWriteError):
            return cls._closed_early(sim)
        if isinstance(err, UserCodeError):
            sim.finish(complete=False, error=str(err))
            sim.release(abort=False)
        else:
            sim.release(abort=True)
        return err

    def _interrupt(self, live: list[int], outcomes: dict[int, Outcome]) -> None:
        for i in live:
            outcomes[i] = self._closed_early(self.members[i])
        live.clear()

    @staticmethod
    def _closed_early(sim: Simulation) -> Outcome:
        try:
            sim.close()
        except Exception as err:  # noqa: BLE001 - a summary that cannot be written (a full disk) is this run's failure
            return err
        return Interrupted("the run was interrupted; partial outputs are marked complete: false")

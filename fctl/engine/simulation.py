"""``Simulation``: the one way a run happens, whole or a tick at a time.

    sim = fctl.Simulation.from_mission("missions/paper/fig7_switching.mission", seed=3)
    obs = sim.reset()
    while not sim.done:
        obs = sim.step()                       # the automaton decides every robot's command
        # obs = sim.step({2: (0.1, 0.0)})      # or robot 2 (numbered from 1) is driven by you
    results = sim.close()

A tick k senses at the poses of time t = k dt, steps the automaton, evaluates the laws, applies
the (saturated) commands for one control period and records the tick. ``reset`` and ``step``
return the observation of the tick about to be commanded (also ``sim.observation``, a property
like ``t``, ``tick`` and ``done``; its arrays are the caller's copies); ``step(commands)`` commands
it and moves on. The last tick is recorded with the automaton's command (it is never applied: the
run ends there), also when ``close()`` ends a run early. ``simulate()``, ``fctl run``, the GUI and batches all run this loop, so a run made
step by step is bit-identical to the same run made by ``fctl run``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from fctl import fast
from fctl.engine.backend import Backend, default_backend
from fctl.engine.commands import command_pair, command_triple, real_array, robot_id
from fctl.engine.kernel import Proposal, TickKernel, UserCodeError
from fctl.engine.observation import Observation
from fctl.engine.observers import ArrayRecorder, Observer, RunDirectoryWriter
from fctl.engine.results import Interrupted, Results
from fctl.engine.state import TickState
from fctl.engine.summary import build_summary, scene_description
from fctl.engine.tick import Tick
from fctl.errors import FctlError, ParameterError
from fctl.geometry import FloatArray
from fctl.scenario.spec import Scenario
from fctl.schema import TICK_FIELDS, TickField
from fctl.seeds import check_seed
from fctl.sensing.registered import sensor_fields

Commands = np.ndarray | Mapping[int, Sequence[float]] | None


@contextmanager
def heap_frozen() -> Iterator[None]:
    """Leave the objects that exist before a run out of the cyclic garbage collector's scans
    while it runs (``gc.freeze``), then give them back (``gc.unfreeze``).

    A tick allocates many small containers (the ray lists PyBullet takes, the readings), so
    collections run often, and each full one walks the whole heap: numba's alone is ~75 000
    objects. Measured on a 128-robot 30 s run (bench/README.md, "Compiled twins"): 22 % of the
    run on numpy, 47 % with numba loaded. Nothing is freed later than it would be otherwise but
    cyclic garbage made before the run. A process that froze its heap itself (a batch worker's
    fork server) keeps it frozen.
    """
    already = gc.get_freeze_count() > 0
    gc.freeze()
    try:
        yield
    finally:
        if not already:
            gc.unfreeze()


class Simulation:
    """One scenario's run: reset, step, close (or ``run`` it to the end)."""

    def __init__(
        self,
        scenario: Scenario,
        *,
        out_dir: Path | str | None = None,
        observers: Iterable[Observer] = (),
        keep_arrays: bool = True,
        backend: Backend | None = None,
        observe_neighbours: bool | None = None,
        extra_summary: Mapping[str, Any] | None = None,
    ) -> None:
        scenario.validate()
        # numba twins or numpy (fctl.fast, FCTL_KERNEL): the same numbers either way
        fast.activate(int(round(scenario.duration * scenario.timing.control_rate)), scenario.team.size)
        self.scenario = scenario
        self._out_dir = Path(out_dir) if out_dir is not None else None
        self._user_observers = list(observers)
        self._keep = keep_arrays
        self._backend_given = backend
        self._scenes: dict[Any, Any] | None = None  # a group's shared worlds (share_scenes)
        self._observe_neighbours = observe_neighbours
        self._extra = dict(extra_summary or {})
        self._started = False
        self._finished = False
        self._backend: Backend | None = None
        self._tick: Tick  # the run's state between ticks and its tick, from reset()
        self.results: Results | None = None

    @classmethod
    def from_mission(
        cls,
        path: Path | str,
        overrides: Mapping[str, str] | None = None,
        seed: int | None = None,
        **kwargs: Any,
    ) -> Simulation:
        """A simulation of a mission file (``overrides`` as ``--set NAME=VALUE``)."""
        from fctl.dsl import compile_mission

        values = dict(overrides or {})
        if seed is not None:
            values["seed"] = str(seed)
        compiled = compile_mission(Path(path), values)
        return cls(compiled.scenario, **kwargs)

    # -- state ------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Time of the tick about to be commanded (the last one once ``done``)."""
        return self._tick.k * self._tick.dt if self._started else 0.0

    @property
    def tick(self) -> int:
        return self._tick.k if self._started else 0

    @property
    def done(self) -> bool:
        return self._finished

    @property
    def mode_names(self) -> list[str]:
        return list(self._kernel.runner.names)

    @property
    def schema(self) -> tuple[TickField, ...]:
        """Every field of this run's tick state (``fctl.schema``): the built-in ones, then its
        registered sensors' (since ``reset``), each with its unit, shape and trajectory.csv column."""
        return (*TICK_FIELDS, *sensor_fields(self._kernel.fitted))

    @property
    def state(self) -> TickState:
        """The tick about to be commanded, as the schema's named arrays (read-only by contract:
        ``observation()`` gives copies). ``state["d_meas"]``, ``state.grid("d_meas")``: (1, N)."""
        state = self._tick.proposal.state
        assert state is not None  # every decided tick has one
        return state

    @property
    def robot_ids(self) -> list[int]:
        """The robots' ids, 1 to N: the keys ``step()`` takes, as events and outputs name them."""
        return list(range(1, self.n + 1))

    @property
    def body_ids(self) -> np.ndarray:
        """Each robot's body id in the backend (PyBullet's), as ray hits report it; robot order."""
        return self._backend_call().robot_ids

    @property
    def n(self) -> int:
        return self.scenario.team.size

    # -- what a group stepping this run reads and hands back (fctl.engine.group, .stacked) ----
    @property
    def kernel(self) -> TickKernel:
        """The run's tick kernel (sensors, automaton, laws) since ``reset``."""
        return self._kernel

    @property
    def backend(self) -> Backend | None:
        """The world simulator while the run is started (None once closed)."""
        return self._backend

    def share_scenes(self, scenes: dict[Any, Any]) -> None:
        """Build the default backend (at the next ``reset``) with the other members of a group
        that pass the same ``scenes``, a registry the backend keeps (``default_backend``): on
        PyBullet the members of one kinematic scene build it once, in one client, and each
        writes its own poses before it casts, so its rays hit what they hit alone."""
        self._scenes = scenes

    @property
    def has_own_backend(self) -> bool:
        """Whether the caller gave the backend (a group cannot assume how it steps)."""
        return self._backend_given is not None

    @property
    def observers(self) -> tuple[Observer, ...]:
        """Every observer of the run, the run directory's and the recorder's included."""
        return tuple(self._observers)

    @property
    def ticks(self) -> int:
        """The number of ticks the run is planned to command (its duration times the rate)."""
        return self._tick.ticks if self._started else 0

    @property
    def poses(self) -> FloatArray:
        """The poses (N, 3) of the tick about to be commanded."""
        return self._tick.poses

    @property
    def own_tick(self) -> Tick:
        """The run's own ``Tick`` (its state between ticks): a stacked group of many members
        sets their counters there (``k``, ``recorded``, ``sensed``) as ``adopt`` does, without
        a call a member."""
        return self._tick

    @property
    def proposal(self) -> Proposal:
        """The automaton's proposal for the tick about to be commanded."""
        return self._tick.proposal

    def advance(self, override: FloatArray | None = None) -> None:
        """``step`` without building the observation: ``override`` is (N, 2) or (N, 3) with
        NaN where the automaton decides (``step``'s commands, already as an array)."""
        self._advance(override)

    def command_override(self, commands: Commands) -> FloatArray | None:
        """``step``'s ``commands``, checked, as the array ``advance`` takes: (N, 2), or (N, 3)
        for a team with a holonomic drive, NaN where the automaton decides; None for none."""
        return self._overrides(commands)

    def adopt(
        self,
        *,
        tick: int | None = None,
        recorded: int | None = None,
        poses: FloatArray | None = None,
        proposal: Proposal | None = None,
    ) -> None:
        """The state a group computed for this run, each part when given: the tick about to be
        commanded, the last tick recorded, the poses and the proposal. From the first call the
        group records for the run, so an early close ends it at the last tick recorded."""
        state = self._tick
        if tick is not None:
            state.k = tick
        if recorded is not None:
            state.recorded = recorded
        if poses is not None:
            state.poses = poses
        if proposal is not None:
            state.proposal = proposal
        state.sensed = False

    def finish(self, complete: bool, error: str | None = None) -> None:
        """Write the summary and end the run (``complete: false`` with ``error`` for a failure)."""
        self._finish(complete, error)

    def release(self, abort: bool) -> None:
        """Close the backend; ``abort`` also discards what the observers have written."""
        self._teardown(abort)

    # -- the loop ---------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> Observation:
        """Build the world and the team (again) and sense the first tick."""
        if self._started:
            self._teardown(abort=True)
        if seed is not None:
            self.scenario = dataclasses.replace(self.scenario, seed=check_seed(seed))
        self._wall_start = time.perf_counter()
        self._finished = False
        self.results = None
        self._backend = self._backend_given or default_backend(self.scenario.simulator, self._scenes)
        self._started = True
        observing = False  # whether the observers (the run directory) have started
        try:
            poses = self._backend.build(self.scenario)
            self._recorder = ArrayRecorder() if self._keep else None
            self._observers: list[Observer] = []
            if self._out_dir is not None:
                self._observers.append(RunDirectoryWriter(self._out_dir))
            if self._recorder is not None:
                self._observers.append(self._recorder)
            self._observers += self._user_observers
            self._kernel = TickKernel(self.scenario, self._backend.robot_ids, self._emit, self._wants_neighbours())
            self._tick = Tick([self], self._kernel, poses)
            for o in self._observers:
                o.start(self)
            self._tick.observe(self._observers)
            observing = True
            self._tick.sense_and_decide()
            if self._tick.ticks == 0:
                self._tick.record(last=True)
                self._finish(complete=True)
        except BaseException as err:
            self._fail_setup(err, observing)
            raise
        return self.observation

    def step(self, commands: Commands = None) -> Observation:
        """Command the current tick (``commands`` override the automaton), advance, sense."""
        self._advance(self._overrides(commands))
        return self.observation

    def run(self) -> Results:
        """Run to the end; an interrupt (SIGINT) ends the run early with ``complete: false``."""
        interrupted = False
        try:
            with heap_frozen():
                if not self._started or self._finished:
                    self.reset()
                while not self._finished:
                    self._advance(None)
        except KeyboardInterrupt:
            interrupted = True
        except UserCodeError as err:
            if not self._finished:  # a failure in reset() has finished the run already
                self._finish(complete=False, error=str(err))
            self._teardown(abort=False)
            raise
        if interrupted and not self._started:
            raise Interrupted("the run was interrupted while it was being set up: nothing was recorded")
        results = self.close()
        if interrupted:
            raise Interrupted("the run was interrupted; partial outputs are marked complete: false")
        return results

    def close(self) -> Results:
        """End the run (``complete: false`` if it did not reach its duration) and release it.

        A run closed early ends at the tick it stopped at: that tick (sensed, never commanded)
        is recorded as a finished run's last tick is, so the results end at the current pose.
        """
        if not self._started:
            raise FctlError("the simulation was never started: call reset() or run() first")
        self._end_early()
        assert self.results is not None
        self._teardown(abort=False)
        return self.results

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._started:
            self._end_early()
            self._teardown(abort=False)

    def _end_early(self) -> None:
        if self._finished:
            return
        # Only a tick sensed to the end is recorded: an interrupt inside a tick leaves the
        # kernel between two ticks, and the run then ends at the last tick recorded.
        if self._tick.sensed:
            from fctl.results.record import OutputWriteError

            # A disk that fills up on this last row stops nothing more: the summary says why.
            with contextlib.suppress(OutputWriteError):
                self._tick.record(last=True)
        self._finish(complete=False)

    # -- one tick ---------------------------------------------------------------------------
    def _advance(self, override: FloatArray | None) -> None:
        if not self._started:
            raise FctlError("call reset() before step()")
        if self._finished:
            raise FctlError("the run is over (done is True): call reset() to start again")
        self._tick.step(override)

    def _emit(self, record: dict[str, Any]) -> None:
        for o in self._observers:
            o.event(record)

    def _fail_setup(self, err: BaseException, observing: bool) -> None:
        """A reset that raised. Once the run directory is open, a user's law failing on the
        first tick (or an interrupt there) ends the run as it would at any later tick:
        summary.json with complete: false (and the error), outputs kept. Before, nothing was
        recorded: the outputs are discarded and the simulation is not started."""
        if observing and isinstance(err, (UserCodeError, KeyboardInterrupt)):
            # No tick was decided, so no set-point: the final errors are NaN (null).
            unknown = np.full(self.n, np.nan)
            self._finish(complete=False, error=str(err) if isinstance(err, UserCodeError) else None, setpoint=(unknown, unknown))
            self._teardown(abort=False)
            return
        self._teardown(abort=True)
        self._started = False

    def _finish(
        self, complete: bool, error: str | None = None, setpoint: tuple[FloatArray, FloatArray] | None = None
    ) -> None:
        state = self._tick
        d0, beta0 = setpoint if setpoint is not None else (state.proposal.d0, state.proposal.beta0)
        summary = build_summary(
            self._kernel, state.poses, d0, beta0, complete, state.recorded, time.perf_counter() - self._wall_start
        )
        if error is not None:
            summary["error"] = error
        summary.update(self._extra)
        scene = scene_description(self.scenario, self.mode_names)
        for o in self._observers:
            o.finish(summary, scene)
        self._finished = True
        self.results = self._results(summary)

    def _teardown(self, abort: bool) -> None:
        if abort:
            for o in getattr(self, "_observers", []):
                o.abort()
        if self._backend is not None:
            self._backend.close()
        self._backend = None

    def _backend_call(self) -> Backend:
        if self._backend is None:
            raise FctlError("the simulation is closed: call reset() to start again")
        return self._backend

    # -- inputs and outputs -----------------------------------------------------------------
    def _wants_neighbours(self) -> bool:
        if self._observe_neighbours is not None:
            return self._observe_neighbours
        from fctl.registry.laws import get_law

        return any("neighbours" in get_law(name).needs for name in self._kernel_laws())

    def _kernel_laws(self) -> list[str]:
        return sorted({term.behaviour for mode in self.scenario.automaton.modes for term in mode.terms})

    def _overrides(self, commands: Commands) -> FloatArray | None:
        """(N, 2) with NaN where the automaton decides, from an array or {robot id: (v, omega)};
        (N, 3), with each robot's lateral speed vy, for a team with a holonomic drive."""
        if commands is None:
            return None
        n, lateral = self.n, self._kernel.holonomic
        shape = "(N, 2) or (N, 3)" if lateral else "(N, 2)"
        if isinstance(commands, Mapping):
            out = np.full((n, 3 if lateral else 2), np.nan)
            for rid, vw in commands.items():
                i = robot_id(rid, n, "commands")
                out[i - 1] = (command_triple if lateral else command_pair)(vw, "commands", f"robot {i}")
        else:
            out = real_array(commands, "commands", f"an {shape} array of commands")
            if out.shape != (n, 2) and not (lateral and out.shape == (n, 3)):
                raise ParameterError("commands", f"must have shape ({n}, 2){f' or ({n}, 3)' if lateral else ''}, got {out.shape}")
        if np.isinf(out).any():
            raise ParameterError("commands", "must be finite (NaN lets the automaton decide)")
        if out.shape[1] > 2:
            self._refuse_sideways(out[:, 2])
        return out

    def _refuse_sideways(self, vy: FloatArray) -> None:
        """A lateral speed for a robot whose drive cannot move sideways is a mistake, not a 0."""
        from fctl.registry.drives import get_drive

        drives = [get_drive(p.drive) for p in self.scenario.robot_profiles()]
        for i, d in enumerate(drives):
            if not d.holonomic and not (np.isnan(vy[i]) or vy[i] == 0.0):
                raise ParameterError(
                    "commands", f"robot {i + 1}: its drive {d.name!r} cannot move sideways, got vy = {vy[i]!r}",
                    hint="give vy = 0 (or NaN) to robots of a non-holonomic drive",
                )

    @property
    def observation(self) -> Observation:
        """The readings of the tick about to be commanded (the last tick once ``done``).

        Every array is the caller's own copy: writing into one changes neither the run nor an
        observation handed out before or after.
        """
        if not self._started:
            raise FctlError("the simulation was never started: call reset() first")
        return self._tick.observation()

    def _results(self, summary: dict[str, Any]) -> Results:
        n, rec = self.n, self._recorder
        empty = ArrayRecorder()
        r = rec if rec is not None else empty
        return Results(
            t=r.stacked("t", ()),
            poses=r.stacked("poses", (n, 3)),
            v=r.stacked("v", (n,)),
            omega=r.stacked("omega", (n,)),
            d=r.stacked("d", (n,)),
            beta=r.stacked("beta", (n,)),
            gamma=r.stacked("gamma", (n,)),
            d_meas=r.stacked("d_meas", (n,)),
            beta_meas=r.stacked("beta_meas", (n,)),
            gamma_meas=r.stacked("gamma_meas", (n,)),
            lost=r.stacked("lost", (n,), bool),
            mode=r.stacked("mode", (n,), np.int64),
            d0=r.stacked("d0", (n,)),
            beta0=r.stacked("beta0", (n,)),
            mode_names=self.mode_names,
            targets=self.scenario.team.targets,
            summary=summary,
            events=r.events,
            vy=r.stacked("vy", (n,)) if self.scenario.holonomic else np.zeros((len(r.data["v"]), n)),
            sensed={name: np.stack(rows) for name, rows in r.sensed.items()},
        )

"""Observers of a run: everything that watches the tick loop without steering it.

The run-directory writer, the in-memory recorder behind ``Results``, the progress bar and the
GUI are all ``Observer`` subclasses; ``Simulation`` calls them in the order they were given:
``start`` once, ``event`` for each event, ``tick`` after every recorded tick, then ``finish``
(the run ended, completely or not: write final files) or ``abort`` (it failed before a summary).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from fctl.engine.state import TickState, log_columns
from fctl.geometry import FloatArray
from fctl.sensing.neighbour import NeighbourReading
from fctl.sensing.obstacle import ObstacleReading
from fctl.sensing.registered import logged_fields

if TYPE_CHECKING:
    from fctl.engine.kernel import Cast
    from fctl.engine.simulation import Simulation


@dataclass
class Frame:
    """One recorded tick: the poses it started from and the commands applied during it.

    Every per-robot quantity is ``state``'s (``fctl.engine.state.TickState``, the fields of
    ``fctl.schema``): read any field as ``frame.state["obstacle_alpha"]``; the attributes below
    are the ones most observers read."""

    k: int
    t: float
    last: bool
    state: TickState
    cast: Cast | None = None  # the rays cast this tick and their hits (None: no rays this tick)

    @property
    def poses(self) -> FloatArray:
        """(N, 3) ground truth."""
        return self.state.poses

    @property
    def v(self) -> FloatArray:
        return self.state["v"]

    @property
    def omega(self) -> FloatArray:
        return self.state["omega"]

    @property
    def vy(self) -> FloatArray | None:
        """Applied lateral speeds; None: no robot's drive moves sideways."""
        return self.state.values.get("vy")

    @property
    def mode(self) -> NDArray[np.int64]:
        return self.state["mode"]

    @property
    def d0(self) -> FloatArray:
        return self.state["d0"]

    @property
    def beta0(self) -> FloatArray:
        return self.state["beta0"]

    @property
    def targets(self) -> NDArray[np.int64]:
        return self.state.targets

    @property
    def sensed(self) -> Mapping[str, np.ndarray]:
        """The registered sensors' readings by qualified field name (``gps.x``), as the laws saw them."""
        return self.state.sensed

    @property
    def target(self) -> NeighbourReading:
        s = self.state
        return NeighbourReading(s["d_meas"], s["beta_meas"], s["gamma_meas"], s["lost"], s["ever_seen"])

    @property
    def obstacle(self) -> ObstacleReading:
        s = self.state
        return ObstacleReading(s["obstacle_ranges"], s["obstacle_hit"], s["obstacle_nearest"], s["obstacle_alpha"], s["obstacle_seen"])

    @property
    def true_relative(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """True (d, beta, gamma) to each robot's target, computed once, only if asked for."""
        return self.state.truth()


class Observer:
    """Base class: every hook does nothing."""

    # Whether ``tick`` reads ``Frame.cast`` (this tick's rays and hits). A stacked group of runs
    # (fctl.engine.stacked) casts for all its members at once and hands them Frames without
    # one, so a group with an observer that reads it steps each run in turn. True unless a
    # subclass says otherwise: an observer fctl does not know may read anything.
    reads_cast: ClassVar[bool] = True

    @property
    def reads_ticks(self) -> bool:
        """Whether ``tick`` reads the frames at all, now: an observer that something else
        records for meanwhile (an environment's episode while a stacked group records all its
        members at once, fctl.envs.recording) says False, and a stacked group builds it no Frame."""
        return True

    def start(self, sim: Simulation) -> None:
        pass

    def event(self, record: dict[str, Any]) -> None:
        pass

    def tick(self, frame: Frame) -> None:
        pass

    def finish(self, summary: dict[str, Any], scene: dict[str, Any]) -> None:
        pass

    def abort(self) -> None:
        pass


class RunDirectoryWriter(Observer):
    """Streams trajectory.csv (or trajectory.parquet) and events.jsonl, then writes scene.json
    and summary.json."""

    reads_cast = False

    def __init__(self, out_dir: Path) -> None:
        self.out_dir = out_dir
        self.run_writer: Any = None  # the RunWriter, from start to finish
        self.every_log = 1
        self.obstacle_range = 0.0

    @property
    def csv_writer(self) -> Any:
        """The RunWriter while it writes trajectory.csv, whose rows a stacked group may format
        for this run in one pass over its members (``fctl.engine.tick.Tick.share_writers``);
        None before ``start``, after ``finish``, and for a Parquet trajectory, whose rows only
        ``tick`` below writes."""
        w = self.run_writer
        return w if w is not None and w.format == "csv" else None

    def start(self, sim: Simulation) -> None:
        from fctl.engine.kernel import every
        from fctl.results.record import RunWriter

        sc = sim.scenario
        self.every_log = every(sc.timing.control_rate, sc.timing.log_rate)
        self.obstacle_range = sc.obstacle.range
        self.followers = np.array(sc.team.targets) >= 0
        self.sensed = logged_fields(sim.kernel.fitted)
        self.run_writer = RunWriter(
            self.out_dir, sim.mode_names, sc.team.targets, self.sensed, lateral=sc.holonomic, trajectory=sc.trajectory
        )

    def event(self, record: dict[str, Any]) -> None:
        if self.run_writer is not None:
            self.run_writer.event(record)

    def tick(self, f: Frame) -> None:
        if self.run_writer is None or not (f.k % self.every_log == 0 or f.last):
            return
        cols = log_columns(f.state, self.followers, self.obstacle_range, tuple(self.sensed))
        self.run_writer.rows(f.t, cols, f.mode)

    def finish(self, summary: dict[str, Any], scene: dict[str, Any]) -> None:
        if self.run_writer is not None:
            writer, self.run_writer = self.run_writer, None
            writer.finish(summary, scene)

    def abort(self) -> None:
        if self.run_writer is not None:
            writer, self.run_writer = self.run_writer, None
            writer.close()


class ArrayRecorder(Observer):
    """Keeps every tick's arrays in memory for ``Results`` (off for long CLI runs)."""

    reads_cast = False

    KEYS = ("t", "poses", "v", "omega", "d", "beta", "gamma", "d_meas", "beta_meas", "gamma_meas", "lost", "mode", "d0", "beta0")

    def __init__(self) -> None:
        self.data: dict[str, list[np.ndarray]] = {k: [] for k in self.KEYS}
        self.sensed: dict[str, list[np.ndarray]] = {}  # registered sensors' fields, per tick
        self.events: list[dict[str, Any]] = []

    def event(self, record: dict[str, Any]) -> None:
        self.events.append(record)

    def tick(self, f: Frame) -> None:
        state = f.state
        for name, value in state.sensed.items():
            self.sensed.setdefault(name, []).append(np.array(value, copy=True))
        row = {key: state[key] for key in self.KEYS if key not in ("t", "poses")}
        row["t"], row["poses"] = np.array(f.t), state.poses
        if "vy" in state.values:
            row["vy"] = state["vy"]
        # A frozen state's arrays are already copies of the tick's (a stacked group's, once
        # for all its members): kept as they are.
        copy = not state.frozen
        for key, value in row.items():
            self.data.setdefault(key, []).append(np.array(value, copy=True) if copy else value)

    def stacked(self, key: str, shape: tuple[int, ...], dtype: Any = float) -> np.ndarray:
        rows = self.data.get(key)
        if not rows:
            return np.zeros((0, *shape), dtype=dtype)
        return np.stack(rows)


class ProgressObserver(Observer):
    """Calls ``progress(t, duration)`` after every tick (the CLI's progress bar)."""

    reads_cast = False

    def __init__(self, progress: Any) -> None:
        self.progress = progress
        self.duration = 0.0

    def start(self, sim: Simulation) -> None:
        self.duration = sim.scenario.duration

    def tick(self, frame: Frame) -> None:
        self.progress(frame.t, self.duration)


class SensedRaysWriter(Observer):
    """Logs every cast's obstacle rays and line-of-sight results to ``sensed.npz`` (opt-in:
    ``fctl run --log-rays``), so figures and renders draw what was sensed."""

    def __init__(self, out_dir: Path) -> None:
        self.out_dir = out_dir
        self.log: Any = None

    def start(self, sim: Simulation) -> None:
        from fctl.results.sensed_log import SensedLog

        n = sim.scenario.team.size
        self.targets = np.array(sim.scenario.team.targets)
        self.followers = np.flatnonzero(self.targets >= 0)
        self.target_ids = sim.body_ids[self.targets[self.followers]]
        self.rays = sim.scenario.obstacle.rays
        self.log = SensedLog(self.out_dir, robot_ids=range(1, n + 1))

    def tick(self, f: Frame) -> None:
        if self.log is None or f.cast is None:
            return
        req, hits = f.cast.request, f.cast.hits
        m = req.obstacle
        fraction = np.where(hits.uid[:m] >= 0, hits.fraction[:m], 1.0)
        pairs = np.zeros((0, 3), dtype=np.int64)
        if f.cast.target_uid is not None and len(f.cast.target_uid):
            fo = self.followers
            visible = (f.cast.target_uid == self.target_ids).astype(np.int64)
            pairs = np.stack([fo + 1, self.targets[fo] + 1, visible], axis=1)
        ray_robot = np.repeat(np.arange(1, len(self.targets) + 1), self.rays) if m else np.zeros(0, dtype=np.int64)
        self.log.add(f.t, req.starts[:m], req.ends[:m], fraction, pairs, ray_robot=ray_robot)

    def finish(self, summary: dict[str, Any], scene: dict[str, Any]) -> None:
        self.abort()

    def abort(self) -> None:
        if self.log is not None:
            log, self.log = self.log, None
            log.close()

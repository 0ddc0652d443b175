"""One run directory (docs/architecture.md, "The run directory") as arrays, events, summary
and scene: the one reader of a run that expectations, plots, renders, batches, metrics and the
reproduction report share.

``trajectory.csv`` (or ``trajectory.parquet``, the same columns: a run logged to Parquet) holds
one row per robot per logged tick; ``RunData`` turns it into (T, N)
arrays indexed by tick and robot, so a figure slices ``run.x[:, i]`` instead of filtering rows.
The array names are those of the in-memory ``fctl.engine.results.Results``. Each file is read
on first use: ``open_run`` reads nothing yet (an expectation about the summary does not need a
readable trajectory), ``load_run`` reads and checks every file at once (a figure needs them all).
Either raises ``ConfigError`` naming the file, and the line, column or key, of what is wrong.

Typical use::

    run = load_run("runs/fig7")
    run.x.shape                      # (ticks, robots)
    run.mode_names[run.mode[k, i]]   # robot i's mode at tick k
    run.transitions()                # the events.jsonl "transition" records
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from fctl.errors import ConfigError
from fctl.results import scene as scene_info
from fctl.results.files import (
    SENSED_COLUMN,
    FloatArray,
    IntArray,
    Trajectory,
    own_file,
    read_events,
    read_json,
    read_trajectory,
    trajectory_file,
)
from fctl.results.links import RunLinks, read_links


class RunData:
    """One run directory. Per-robot arrays are (T, N): tick k, robot column i.

    ``robots[i]`` is the id of column i (R1 = 1, the leader). ``mode[k, i]`` indexes
    ``mode_names`` (automaton order from scene.json, then any other name seen), -1 where the
    robot has no row at tick k. Float arrays hold NaN where a row or a column is missing.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    # ---- the files, each read once, on first use --------------------------------------

    @cached_property
    def summary(self) -> Mapping[str, Any]:
        """summary.json ({} when absent)."""
        return read_json(self.path / "summary.json")

    @cached_property
    def scene(self) -> Mapping[str, Any]:
        """scene.json ({} when absent)."""
        return read_json(self.path / "scene.json")

    @cached_property
    def links(self) -> RunLinks | None:
        """scene.json's interaction graph (``fctl.results.links``), None for a run without
        one; robot indices are checked against the trajectory's team."""
        return read_links(self.scene, self.n_robots, str(self.path / "scene.json"))

    @cached_property
    def events(self) -> tuple[Mapping[str, Any], ...]:
        """events.jsonl's records in file order (none when absent)."""
        return tuple(read_events(self.path / "events.jsonl"))

    @cached_property
    def trajectory_path(self) -> Path:
        """The file the rows are read from: trajectory.csv, or trajectory.parquet for a run
        logged to Parquet (``fctl.results.files.trajectory_file``)."""
        return trajectory_file(self.path)

    @cached_property
    def _trajectory(self) -> Trajectory:
        traj = self.trajectory_path
        if not traj.is_file() and not traj.is_symlink():
            raise ConfigError(
                "not a run directory: trajectory.csv is missing",
                path=str(self.path),
                hint="run `fctl run` first",
            )
        return read_trajectory(traj, self._declared_modes())

    def _declared_modes(self) -> list[str]:
        try:
            declared = self.scene.get("modes", [])
        except ConfigError:
            # Only the order of the mode codes comes from scene.json; a lazily read run whose
            # scene is damaged still has its modes, by name (load_run reports the scene first).
            return []
        return [str(m) for m in declared] if isinstance(declared, list) else []

    # ---- trajectory.csv's arrays ------------------------------------------------------

    @property
    def t(self) -> FloatArray:
        """(T,) logged times."""
        return self._trajectory[0]

    @property
    def robots(self) -> IntArray:
        """(N,) robot ids, in column order."""
        return self._trajectory[1]

    @property
    def target(self) -> IntArray:
        """(T, N) the id each robot follows (0: none, or no row)."""
        return self._trajectory[2]

    @property
    def mode(self) -> IntArray:
        """(T, N) mode codes into ``mode_names`` (-1: no row)."""
        return self._trajectory[3]

    @property
    def mode_names(self) -> tuple[str, ...]:
        return self._trajectory[4]

    def _column(self, name: str) -> FloatArray:
        return self._trajectory[5][name]

    @property
    def sensed(self) -> dict[str, FloatArray]:
        """(T, N) each registered sensor's logged field, by its column name (``gps.x``); flags
        are 0/1 and NaN is what a robot did not measure. Empty without registered sensors."""
        return {k: v for k, v in self._trajectory[5].items() if SENSED_COLUMN.fullmatch(k)}

    @property
    def x(self) -> FloatArray:
        """(T, N) metres."""
        return self._column("x")

    @property
    def y(self) -> FloatArray:
        """(T, N) metres."""
        return self._column("y")

    @property
    def theta(self) -> FloatArray:
        """(T, N) heading, rad."""
        return self._column("theta")

    @property
    def v(self) -> FloatArray:
        """(T, N) applied speed, m/s."""
        return self._column("v")

    @property
    def omega(self) -> FloatArray:
        """(T, N) applied turn rate, rad/s."""
        return self._column("omega")

    @property
    def vy(self) -> FloatArray:
        """(T, N) applied lateral speed (m/s, to the left): a holonomic drive's, from the file's
        ``vy`` column; a run without the column (no robot moves sideways) reads 0.0."""
        columns = self._trajectory[5]
        if "vy" in columns:
            return columns["vy"]
        return np.where(self.present, 0.0, np.nan)

    @property
    def lateral(self) -> bool:
        """Whether the run logged lateral speeds (its team has a holonomic drive)."""
        return "vy" in self._trajectory[5]

    @property
    def d(self) -> FloatArray:
        """(T, N) true distance to the target."""
        return self._column("d")

    @property
    def beta(self) -> FloatArray:
        """(T, N) true bearing of the target."""
        return self._column("beta")

    @property
    def gamma(self) -> FloatArray:
        """(T, N) true relative heading."""
        return self._column("gamma")

    @property
    def d_meas(self) -> FloatArray:
        """(T, N) sensed distance."""
        return self._column("d_meas")

    @property
    def beta_meas(self) -> FloatArray:
        """(T, N) sensed bearing."""
        return self._column("beta_meas")

    @property
    def lost(self) -> FloatArray:
        """(T, N) 1.0 while the target is lost."""
        return self._column("lost")

    @property
    def d0(self) -> FloatArray:
        """(T, N) active distance set-point."""
        return self._column("d0")

    @property
    def beta0(self) -> FloatArray:
        """(T, N) active bearing set-point."""
        return self._column("beta0")

    @property
    def obstacle(self) -> FloatArray:
        """(T, N) nearest ray hit, m."""
        return self._column("obstacle")

    @property
    def present(self) -> np.ndarray:
        """(T, N) bool: whether robot column i has a row at tick k."""
        return self.mode >= 0

    # ---- derived views ------------------------------------------------------------------

    @property
    def n_robots(self) -> int:
        return int(self.robots.shape[0])

    def column_of(self, robot_id: int) -> int:
        """The column index of robot ``robot_id``."""
        hits = np.flatnonzero(self.robots == robot_id)
        if hits.size == 0:
            raise ConfigError(
                f"robot {robot_id} is not in this run (robots {', '.join(map(str, self.robots))})",
                path=str(self.trajectory_path),
                key="robot",
            )
        return int(hits[0])

    def followers(self) -> list[int]:
        """Column indices of robots that follow a target at some tick (not the leader)."""
        return [i for i in range(self.n_robots) if np.any(self.target[:, i] > 0)]

    def transitions(self, robot_id: int | None = None) -> list[Mapping[str, Any]]:
        """``transition`` events in time order, of one robot or of all."""
        out = [
            e
            for e in self.events
            if e.get("kind") == "transition" and (robot_id is None or e.get("robot") == robot_id)
        ]
        return sorted(out, key=lambda e: float(e.get("t", 0.0)))

    def count_events(self, kind: str, robot: int | None = None, after: float = 0.0) -> int:
        """How many events of ``kind`` (of robot ``robot``) at or after ``after``."""
        return sum(
            1
            for ev in self.events
            if ev.get("kind") == kind
            and float(ev.get("t", 0.0)) >= after
            and (robot is None or ev.get("robot") == robot)
        )

    def tick_at(self, time: float) -> int:
        """The last logged tick at or before ``time`` (the first tick for earlier times)."""
        return max(int(np.searchsorted(self.t, time, side="right")) - 1, 0)

    def poses(self, tick: int) -> FloatArray:
        """(N, 3) poses (x, y, theta) at a tick."""
        return np.stack([self.x[tick], self.y[tick], self.theta[tick]], axis=1)

    @property
    def robot_radius(self) -> float:
        """The robot profile's radius (m) from scene.json; a mixed team's largest (margins)."""
        if self.mixed_team:
            return float(np.max(self.robot_radii)) if len(self.robots) else 0.0
        return scene_info.robot_radius(self.scene)

    @property
    def robot_radii(self) -> FloatArray:
        """Each robot's footprint radius (m), in column order (a mixed team's are its own)."""
        return scene_info.robot_radii(self.scene, [int(r) for r in self.robots])

    @property
    def mixed_team(self) -> bool:
        """Whether scene.json records a profile per robot (a mixed team)."""
        return scene_info.own_profiles(self.scene) is not None

    def mount_offset(self, sensor: str) -> float:
        """How far forward of the robot's centre a sensor sits (m): ``neighbour`` or ``obstacle``."""
        return scene_info.mount_offset(self.scene, sensor)

    def mount_offsets(self, sensor: str) -> FloatArray:
        """Each robot's ``mount_offset`` (m), in column order."""
        return scene_info.mount_offsets(self.scene, sensor, [int(r) for r in self.robots])

    def neighbour_fov(self) -> scene_info.NeighbourFov:
        """The neighbour sensor's range and field of view from scene.json."""
        return scene_info.neighbour_fov(self.scene)

    def obstacle_fan(self) -> scene_info.ObstacleFan:
        """The obstacle ray fan's settings from scene.json."""
        return scene_info.obstacle_fan(self.scene)


# The name ``fctl.plot`` has always exported for a run read from disk.
Run = RunData


def open_run(run_dir: str | Path) -> RunData:
    """A run directory whose files are read when first used."""
    return RunData(run_dir)


def load_run(run_dir: str | Path) -> RunData:
    """Read ``trajectory.csv`` or ``trajectory.parquet`` (one is required), ``events.jsonl``,
    ``summary.json``, ``scene.json``.

    Raises ConfigError naming the file (and line or column) when the directory is not a run.
    """
    path = Path(run_dir)
    if not path.is_dir():
        raise ConfigError("no such run directory", path=str(path))
    run = RunData(path)
    traj = run.trajectory_path
    if not traj.is_file() and not traj.is_symlink():
        raise ConfigError(
            "not a run directory: trajectory.csv is missing",
            path=str(path),
            hint="run `fctl run` first",
        )
    own_file(traj)
    # Today's order of the checks: the first problem found is the one reported.
    _ = run.scene, run.summary, run.events, run.t
    scene_info.check_scene_numbers(run.scene, str(path / "scene.json"))
    return run

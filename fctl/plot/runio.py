"""Read a run directory (docs/architecture.md, "The run directory") into arrays for figures.

No matplotlib and no PyBullet here: ``fctl.render`` reads runs through this module too.
``trajectory.csv`` holds one row per robot per logged tick; ``load_run`` turns it into (T, N)
arrays indexed by tick and robot, so a figure slices ``run.x[:, i]`` instead of filtering rows.

Typical use::

    run = load_run("runs/fig7")
    run.x.shape              # (ticks, robots)
    run.mode_names[run.mode[k, i]]   # robot i's mode at tick k
    run.transitions()        # the events.jsonl "transition" records
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.errors import ConfigError
from fctl.record import TRAJECTORY_COLUMNS

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

# The column contract of trajectory.csv, owned by the writer.
COLUMNS: tuple[str, ...] = TRAJECTORY_COLUMNS
REQUIRED: tuple[str, ...] = ("t", "robot", "x", "y", "theta", "mode")
# Numeric columns stored as (T, N) float arrays on Run; NaN where a file lacks the column.
FLOAT_COLUMNS: tuple[str, ...] = tuple(
    c for c in COLUMNS if c not in ("t", "robot", "target", "mode")
)

# Defaults of fctl.scenario.spec.NeighbourSensor / ObstacleSensor, used when scene.json predates a
# setting; duplicated as plain numbers so reading a run never imports the simulator.
DEFAULT_NEIGHBOUR = {"range": 3.0, "fov": math.radians(240.0)}
DEFAULT_OBSTACLE = {"rays": 16, "fov": math.radians(180.0), "range": 1.5, "enabled": True}
DEFAULT_ROBOT_RADIUS = 0.1


@dataclass(frozen=True)
class NeighbourFov:
    """The neighbour sensor's footprint: a wedge of ``fov`` rad around the heading, ``range`` m."""

    range: float
    fov: float


@dataclass(frozen=True)
class ObstacleFan:
    """The obstacle ray fan: ``rays`` rays spread over ``fov`` rad around the heading."""

    rays: int
    fov: float
    range: float
    enabled: bool


@dataclass(frozen=True)
class WorldGeometry:
    """Obstacle outlines in metres: closed (K, 2) polygons, (x, y, r) circles, optional bounds."""

    polygons: tuple[FloatArray, ...]
    circles: tuple[tuple[float, float, float], ...]
    bounds: tuple[float, float, float, float] | None  # (xmin, ymin, xmax, ymax)


@dataclass(frozen=True, eq=False)
class Run:
    """One run directory as arrays. Per-robot arrays are (T, N): tick k, robot column i.

    ``robots[i]`` is the id of column i (R1 = 1, the leader). ``mode[k, i]`` indexes
    ``mode_names`` (automaton order from scene.json, then any other name seen), -1 where the
    robot has no row at tick k. Float arrays hold NaN where a row or a column is missing.
    """

    path: Path
    t: FloatArray
    robots: IntArray
    target: IntArray
    mode: IntArray
    mode_names: tuple[str, ...]
    x: FloatArray
    y: FloatArray
    theta: FloatArray
    v: FloatArray
    omega: FloatArray
    d: FloatArray
    beta: FloatArray
    gamma: FloatArray
    d_meas: FloatArray
    beta_meas: FloatArray
    lost: FloatArray
    d0: FloatArray
    beta0: FloatArray
    obstacle: FloatArray
    events: tuple[Mapping[str, Any], ...]
    summary: Mapping[str, Any]
    scene: Mapping[str, Any]

    @property
    def n_robots(self) -> int:
        return int(self.robots.shape[0])

    def column_of(self, robot_id: int) -> int:
        """The column index of robot ``robot_id``."""
        hits = np.flatnonzero(self.robots == robot_id)
        if hits.size == 0:
            raise ConfigError(
                f"robot {robot_id} is not in this run (robots {', '.join(map(str, self.robots))})",
                path=str(self.path / "trajectory.csv"),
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

    def tick_at(self, time: float) -> int:
        """The last logged tick at or before ``time`` (the first tick for earlier times)."""
        return max(int(np.searchsorted(self.t, time, side="right")) - 1, 0)

    def poses(self, tick: int) -> FloatArray:
        """(N, 3) poses (x, y, theta) at a tick."""
        return np.stack([self.x[tick], self.y[tick], self.theta[tick]], axis=1)

    @property
    def robot_radius(self) -> float:
        """The robot profile's radius (m) from scene.json."""
        robot = self.scene.get("robot")
        if isinstance(robot, dict) and "radius" in robot:
            return float(robot["radius"])
        return DEFAULT_ROBOT_RADIUS

    def mount_offset(self, sensor: str) -> float:
        """How far forward of the robot's centre a sensor sits (m): ``neighbour`` or ``obstacle``."""
        robot = self.scene.get("robot")
        mount = robot.get(f"{sensor}_mount") if isinstance(robot, dict) else None
        return float(mount.get("x", 0.0)) if isinstance(mount, dict) else 0.0

    def neighbour_fov(self) -> NeighbourFov:
        """The neighbour sensor's range and field of view from scene.json."""
        s = {**DEFAULT_NEIGHBOUR, **_sensor_settings(self.scene, "neighbour")}
        return NeighbourFov(range=float(s["range"]), fov=float(s["fov"]))

    def obstacle_fan(self) -> ObstacleFan:
        """The obstacle ray fan's settings from scene.json."""
        s = {**DEFAULT_OBSTACLE, **_sensor_settings(self.scene, "obstacle")}
        return ObstacleFan(
            rays=int(s["rays"]),
            fov=float(s["fov"]),
            range=float(s["range"]),
            enabled=bool(s["enabled"]),
        )


def _sensor_settings(scene: Mapping[str, Any], name: str) -> dict[str, Any]:
    # scene.json keeps sensors under "sensors": {"neighbour": ..., "obstacle": ...}; accept the
    # settings at the top level too, as a hand-written scene.json may have them.
    sensors = scene.get("sensors", {})
    found = sensors.get(name) if isinstance(sensors, dict) else None
    if found is None:
        found = scene.get(name)
    return dict(found) if isinstance(found, dict) else {}


def load_run(run_dir: str | Path) -> Run:
    """Read ``trajectory.csv`` (required), ``events.jsonl``, ``summary.json``, ``scene.json``.

    Raises ConfigError naming the file (and line or column) when the directory is not a run.
    """
    path = Path(run_dir)
    if not path.is_dir():
        raise ConfigError("no such run directory", path=str(path))
    traj = path / "trajectory.csv"
    if not traj.is_file() and not traj.is_symlink():
        raise ConfigError(
            "not a run directory: trajectory.csv is missing",
            path=str(path),
            hint="run `fctl run` first",
        )
    _own_file(traj)
    scene = _read_json(path / "scene.json")
    summary = _read_json(path / "summary.json")
    events = read_events(path / "events.jsonl")
    declared = scene.get("modes", [])
    declared_modes = [str(m) for m in declared] if isinstance(declared, list) else []
    t, robots, target, mode, names, columns = read_trajectory(traj, declared_modes)
    _check_scene_numbers(scene, str(path / "scene.json"))
    return Run(
        path=path,
        t=t,
        robots=robots,
        target=target,
        mode=mode,
        mode_names=names,
        **columns,
        events=tuple(events),
        summary=summary,
        scene=scene,
    )


def read_trajectory(
    path: Path, mode_order: Sequence[str] = ()
) -> tuple[FloatArray, IntArray, IntArray, IntArray, tuple[str, ...], dict[str, FloatArray]]:
    """Parse trajectory.csv into (t, robots, target, mode codes, mode names, float columns).

    Two C-speed ``np.loadtxt`` passes (numbers, then the mode strings) instead of a Python
    loop per row: half a million rows read in well under a second.
    """
    _own_file(path)
    try:
        with path.open(encoding="utf-8") as f:
            header_line = f.readline(MAX_HEADER).strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(_unreadable(exc), path=str(path)) from None
    header = [h.strip() for h in header_line.split(",")]
    if header[:1] != ["t"]:
        # No header row: the architecture's column order.
        header, skip = list(COLUMNS), 0
    else:
        skip = 1
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise ConfigError(f"missing column(s) {', '.join(missing)}", path=str(path), key="header")
    index = {name: header.index(name) for name in COLUMNS if name in header}
    numeric = [name for name in COLUMNS if name in index and name != "mode"]
    try:
        values = np.loadtxt(
            path,
            delimiter=",",
            skiprows=skip,
            usecols=[index[c] for c in numeric],
            ndmin=2,
            encoding="utf-8",
        )
        mode_text = np.loadtxt(
            path,
            delimiter=",",
            skiprows=skip,
            usecols=[index["mode"]],
            dtype=str,
            ndmin=1,
            encoding="utf-8",
        )
    except (ValueError, OSError) as exc:
        raise ConfigError(_unreadable(exc), path=str(path)) from None
    if values.shape[0] == 0:
        raise ConfigError("no rows", path=str(path))
    col = {name: values[:, k] for k, name in enumerate(numeric)}
    for name, values_of in col.items():
        # NaN is how a run writes "no value"; beyond MAX_MAGNITUDE the figures overflow.
        if np.any(np.abs(values_of[~np.isnan(values_of)]) > MAX_MAGNITUDE):
            raise ConfigError(
                f"holds a value beyond ±{MAX_MAGNITUDE:g} (or infinite)", path=str(path), key=name
            )

    times, tick = np.unique(col["t"], return_inverse=True)
    robots, slot = np.unique(col["robot"].astype(np.int64), return_inverse=True)
    shape = (times.shape[0], robots.shape[0])

    seen, code = np.unique(mode_text, return_inverse=True)
    names = list(dict.fromkeys([*mode_order, *(str(s) for s in seen)]))
    remap = np.array([names.index(str(s)) for s in seen], dtype=np.int64)
    mode = np.full(shape, -1, dtype=np.int64)
    mode[tick, slot] = remap[code]

    target = np.zeros(shape, dtype=np.int64)
    if "target" in col:
        target[tick, slot] = col["target"].astype(np.int64)

    columns: dict[str, FloatArray] = {}
    for name in FLOAT_COLUMNS:
        grid = np.full(shape, np.nan)
        if name in col:
            grid[tick, slot] = col[name]
        columns[name] = grid
    return times, robots, target, mode, tuple(names), columns


def read_events(path: Path) -> list[dict[str, Any]]:
    """events.jsonl as a list of dicts; an absent file is no events."""
    if not path.is_file() and not path.is_symlink():
        return []
    _own_file(path)
    out: list[dict[str, Any]] = []
    with path.open(encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as exc:
                raise ConfigError(
                    f"not JSON: {exc.msg}", path=str(path), key=f"line {number}"
                ) from None
            if not isinstance(record, dict) or "t" not in record or "kind" not in record:
                raise ConfigError(
                    "an event needs 't' and 'kind'", path=str(path), key=f"line {number}"
                )
            out.append(record)
    return out


def bounds_warnings(run_dir: str | Path, limit: int = 5) -> list[str]:
    """One warning line per ``out_of_bounds`` event of a run (at most ``limit``, then a count).

    Lines are filtered as text before JSON parsing: a large run's events.jsonl is mostly
    other kinds, and this runs after every ``fctl run``.
    """
    path = Path(run_dir) / "events.jsonl"
    if not path.is_file():
        return []
    found = []
    with path.open() as f:
        for line in f:
            if '"out_of_bounds"' not in line:
                continue
            try:
                e = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(e, dict) and e.get("kind") == "out_of_bounds":
                found.append(e)
    out = [
        f"warning: R{e.get('robot')} left the world's bounds at t={float(e['t']):.2f} s "
        f"(x={float(e.get('x', math.nan)):.2f}, y={float(e.get('y', math.nan)):.2f})"
        for e in found[:limit]
    ]
    if len(found) > limit:
        out.append(f"warning: {len(found) - limit} more out_of_bounds events in {path}")
    return out


def _read_json(path: Path) -> dict[str, Any]:
    if not path.is_file() and not path.is_symlink():
        return {}
    _own_file(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(_unreadable(exc), path=str(path)) from None
    except json.JSONDecodeError as exc:
        raise ConfigError(
            f"not JSON: {exc.msg}", path=str(path), key=f"line {exc.lineno}"
        ) from None
    if not isinstance(data, dict):
        raise ConfigError("expected a JSON object", path=str(path))
    return data


# Header lines longer than this are not a trajectory header (and are not read whole).
MAX_HEADER = 4096
# Numbers a run can hold (fctl.paths.MAX_MAGNITUDE: worlds and missions are bounded alike).
MAX_MAGNITUDE = 1e9
MAX_RAYS = 1024


def _own_file(path: Path) -> None:
    """Refuse a run file that is a symlink or not a regular file.

    A run folder is data that may come from anywhere: a trajectory.csv linked to another file
    would have fctl read (and quote, in an error) a file the folder does not hold.
    """
    if path.is_symlink():
        raise ConfigError("is a symbolic link; run files must be regular files", path=str(path))
    if path.exists() and not path.is_file():
        raise ConfigError("is not a regular file", path=str(path))


def _unreadable(exc: BaseException) -> str:
    # The exception's text may quote the file's content; only its kind is reported.
    if isinstance(exc, UnicodeDecodeError):
        return f"not UTF-8 text (byte {exc.start} of a line)"
    if isinstance(exc, OSError):
        return f"cannot read: {exc.strerror or type(exc).__name__}"
    return "unreadable rows: not numbers in the run directory format"


def _check_scene_numbers(scene: Mapping[str, Any], where: str) -> None:
    """The numbers of scene.json that figures use directly, bounded like a world's."""
    robot = scene.get("robot")
    if isinstance(robot, dict) and "radius" in robot:
        _bounded(robot["radius"], where, "robot.radius", positive=True)
    for name in ("neighbour", "obstacle"):
        settings = _sensor_settings(scene, name)
        for key in ("range", "fov"):
            if key in settings:
                _bounded(settings[key], where, f"sensors.{name}.{key}", positive=True)
        if "rays" in settings:
            rays = _bounded(settings["rays"], where, f"sensors.{name}.rays", positive=True)
            if rays > MAX_RAYS or rays != int(rays):
                raise ConfigError(
                    f"must be a whole number from 1 to {MAX_RAYS}", path=where, key=f"sensors.{name}.rays"
                )


def _bounded(value: Any, where: str, key: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"must be a number, got {type(value).__name__}", path=where, key=key)
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not (abs(number) <= MAX_MAGNITUDE) or (positive and number <= 0):
        raise ConfigError(
            f"must be a {'positive ' if positive else ''}number within ±{MAX_MAGNITUDE:g}",
            path=where,
            key=key,
        )
    return number


def world_geometry(scene: Mapping[str, Any], source: str = "scene.json") -> WorldGeometry:
    """Obstacle outlines of the run's world through ``fctl.scenario.world.World`` (no PyBullet use).

    A scene without a world (or a missing ``fctl.scenario.world``) is an empty world: a run's paths
    can still be drawn.
    """
    world_dict = scene.get("world")
    if not isinstance(world_dict, dict):
        return WorldGeometry((), (), None)
    from fctl.scenario.world import World  # the one definition of a world's shapes

    world = World.from_dict(world_dict)
    polygons, circles = world.outlines()
    b = world.bounds
    return WorldGeometry(
        polygons=tuple(np.asarray(p, dtype=float).reshape(-1, 2) for p in polygons),
        circles=tuple((float(x), float(y), float(r)) for x, y, r in circles),
        bounds=None if b is None else (float(b.xmin), float(b.ymin), float(b.xmax), float(b.ymax)),
    )


def run_limits(
    run: Run, geometry: WorldGeometry, margin: float
) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) covering every pose and every obstacle, plus ``margin``.

    The world's bounds are not used as limits: a figure cut to them would silently drop a
    robot that left them (figures draw the bounds instead, and the run records an
    ``out_of_bounds`` event).
    """
    xs = [run.x[np.isfinite(run.x)]]
    ys = [run.y[np.isfinite(run.y)]]
    for p in geometry.polygons:
        xs.append(p[:, 0])
        ys.append(p[:, 1])
    for x, y, r in geometry.circles:
        xs.append(np.array([x - r, x + r]))
        ys.append(np.array([y - r, y + r]))
    all_x = np.concatenate(xs)
    all_y = np.concatenate(ys)
    if all_x.size == 0:
        return -1.0, 1.0, -1.0, 1.0
    lo_x, hi_x = all_x.min() - margin, all_x.max() + margin
    lo_y, hi_y = all_y.min() - margin, all_y.max() + margin
    return float(lo_x), float(hi_x), float(lo_y), float(hi_y)

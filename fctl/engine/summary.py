"""The run's summary.json and scene.json, from the kernel's counters and the final state."""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import TYPE_CHECKING, Any

import numpy as np

from fctl.choices import CSV, PYBULLET
from fctl.geometry import FloatArray, relative_state
from fctl.registry.sensors import SensorSpec, get_sensor
from fctl.results.links import links_record
from fctl.results.measures import position_error
from fctl.scenario.spec import Scenario

if TYPE_CHECKING:
    from fctl.engine.kernel import TickKernel


def final_errors(
    poses: FloatArray, targets: np.ndarray, d0: FloatArray, beta0: FloatArray
) -> dict[str, dict[str, float]]:
    """Each follower's formation error at the end, from the true relative state."""
    d, b, g = relative_state(poses, targets)
    err = position_error(d, b, d0, beta0)  # as expectations and metrics compute it
    return {
        str(i + 1): {
            "d": float(d[i] - d0[i]),
            "beta": float(b[i] - beta0[i]),
            "gamma": float(g[i]),
            "position": float(err[i]),
        }
        for i in np.flatnonzero(targets >= 0)
    }


def build_summary(
    kernel: TickKernel,
    poses: FloatArray,
    d0: FloatArray,
    beta0: FloatArray,
    complete: bool,
    ticks_done: int,
    wall_time: float,
) -> dict[str, Any]:
    sc, names, n = kernel.sc, kernel.runner.names, kernel.n
    mode_time, safety = kernel.mode_time, kernel.safety
    return {
        "complete": complete,
        "name": sc.name,
        "robots": n,
        "seed": sc.seed,
        "dynamics": sc.dynamics,
        **simulator_record(sc),
        **trajectory_record(sc),
        "duration": sc.duration,
        "simulated_time": ticks_done * kernel.dt,
        "ticks": ticks_done + 1,
        "control_rate": sc.timing.control_rate,
        "collisions": safety.collisions,
        # What a robot in contact did (collisions log|stop), and which robots stopped.
        "on_collision": sc.collision_policy,
        "stopped": [int(i) + 1 for i in np.flatnonzero(kernel.stopped)],
        "min_robot_distance": safety.min_robot_distance,
        "min_obstacle_distance": safety.min_obstacle_distance,
        "out_of_bounds": safety.out_of_bounds,
        "lost_count": kernel.lost_count,
        "final_errors": final_errors(poses, kernel.targets, d0, beta0),
        "mode_time": {
            str(i + 1): {names[m]: float(mode_time[i, m]) for m in range(len(names)) if mode_time[i, m] > 0}
            for i in range(n)
        },
        "switches": {str(i + 1): int(kernel.switch_count[i]) for i in range(n)},
        "wall_time": wall_time,
        # Only a team with per-robot or per-link settings has it (older runs have none).
        **({"per_robot": per_robot} if (per_robot := per_robot_settings(sc)) else {}),
    }


# What summary.json lists of each robot's own profile.
_PROFILE_FIELDS = ("radius", "v_max", "omega_max", "accel_max", "alpha_max", "wheel_speed_max")


def per_robot_settings(sc: Scenario) -> dict[str, dict[str, Any]]:
    """Per robot id, the settings it has of its own: its profile (name, footprint, limits),
    its sensors' settings that differ from the team's (a registered sensor's under ``sensors``,
    by instance), its law parameters (``serial.d0`` of a link, ``serial.k``); empty for a team
    whose robots share every setting."""
    out: dict[str, dict[str, Any]] = {}

    def own(i: int) -> dict[str, Any]:
        return out.setdefault(str(i + 1), {})

    if sc.mixed:
        for i, p in enumerate(sc.robot_profiles()):
            # A drive without wheel speeds (omni, a car) has no wheel_speed_max: left out.
            own(i)["profile"] = {"name": p.name, **{k: float(getattr(p, k)) for k in _PROFILE_FIELDS if math.isfinite(getattr(p, k))}}
    sensors: tuple[tuple[str, Any, tuple[Any, ...]], ...] = (
        ("neighbour", sc.neighbour, sc.neighbours),
        ("obstacle", sc.obstacle, sc.obstacles),
    )
    for key, team, specs in sensors:
        shared = asdict(team)
        for i, spec in enumerate(specs):
            differ = _differing(asdict(spec), shared)
            if differ:
                own(i)[key] = differ
    for sensor in sc.sensors:
        declared = get_sensor(sensor.kind).all_settings()
        for i, mine in enumerate(sensor.per_robot):
            differ = {k: v for k, v in mine.items() if v != sensor.settings.get(k, declared[k].default)}
            if differ:
                own(i).setdefault("sensors", {})[sensor.name] = differ
    for robot, name, value in sc.team.setpoints:
        own(robot).setdefault("params", {})[name] = float(value)
    return dict(sorted(out.items(), key=lambda kv: int(kv[0])))


def _differing(mine: dict[str, Any], team: dict[str, Any]) -> dict[str, Any]:
    """The entries of ``mine`` that differ from ``team``'s, nested settings (faults) by key."""
    out: dict[str, Any] = {}
    for k, v in mine.items():
        if isinstance(v, dict) and isinstance(team.get(k), dict):
            inner = _differing(v, team[k])
            if inner:
                out[k] = inner
        elif v != team.get(k):
            out[k] = v
    return out


def scene_description(sc: Scenario, mode_names: list[str]) -> dict[str, Any]:
    """What plots and renders need to redraw a run (scene.json)."""
    return {
        "name": sc.name,
        "world": sc.world.to_dict(),  # type: ignore[attr-defined]
        "robot": sc.robot.to_dict(),  # type: ignore[attr-defined]
        "targets": [t + 1 if t >= 0 else 0 for t in sc.team.targets],
        "modes": mode_names,
        "dynamics": sc.dynamics,
        **simulator_record(sc),
        # The rates the sensors ran at (an unwritten one is the control rate).
        "sensors": {
            "neighbour": {**asdict(sc.neighbour), "rate": sc.neighbour_rate},
            "obstacle": {**asdict(sc.obstacle), "rate": sc.obstacle_rate},
            **{spec.name: _registered(spec) for spec in sc.sensors},
        },
        "duration": sc.duration,
        # A mixed team: each robot's own profile (robot i + 1 at index i); plots and renders
        # draw each robot with its own. Absent for one-profile teams (and in older runs).
        **({"robot_profiles": [p.to_dict() for p in sc.robot_profiles()]} if sc.mixed else {}),  # type: ignore[attr-defined]
        # The interaction graph of the formation families (fctl.results.links); absent
        # without links, so every other run's scene is unchanged.
        **({"links": links_record(sc.links, sc.leaderless)} if sc.links is not None else {}),
    }


def simulator_record(sc: Scenario) -> dict[str, str]:
    """``{"simulator": ...}`` where the run's is not PyBullet (the default), else nothing: the
    runs of PyBullet keep the files they always had."""
    return {"simulator": sc.simulator} if sc.simulator != PYBULLET else {}


def trajectory_record(sc: Scenario) -> dict[str, str]:
    """``{"trajectory": "parquet"}`` for a run logged to trajectory.parquet, else nothing: a
    run logged to trajectory.csv (the default) keeps the summary it always had."""
    return {"trajectory": sc.trajectory} if sc.trajectory != CSV else {}


def _registered(spec: SensorSpec) -> dict[str, Any]:
    """A registered sensor in scene.json: its kind, the team's settings (defaults filled in) and
    its fields' dimensions and shapes, so that figures label a run's columns without its code."""
    kind = get_sensor(spec.kind)
    team = {k: spec.settings.get(k, s.default) for k, s in kind.all_settings().items()}
    fields = {name: {"dim": f.dim, "per": f.per, "flag": f.flag, "csv": f.logged} for name, f in kind.fields.items()}
    return {"kind": spec.kind, "settings": team, "fields": fields}

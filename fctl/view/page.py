"""The data of a run as the page's JSON, and the page written around it."""

from __future__ import annotations

import base64
import math
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from fctl.errors import ConfigError, ParameterError
from fctl.plot.decimate import kept_ticks, stride_for
from fctl.plot.style import mode_colours, robot_colour
from fctl.results import RunData, load_run, world_geometry
from fctl.view.bounds import view_limits
from fctl.view.escape import fill, html_text, json_for_script

# Columns the page reads per tick and robot; float32 keeps ~7 significant digits, far finer
# than a pixel and than the simulation's sensor noise.
FLOAT_FIELDS = ("x", "y", "theta", "d", "beta", "gamma")
# What the page embeds at most: MAX_ROBOT_FRAMES robot-frames (ticks x robots; 30 bytes each,
# 40 once base64-encoded, so about 20 MB of data: a page that opens from disk in about a
# second) and MAX_FRAMES frames (a long run of a small team; 200 s logged at 20 Hz is 4,000).
# A bigger run keeps every stride-th logged tick, and the page says so; between frames it
# interpolates.
MAX_ROBOT_FRAMES = 500_000
MAX_FRAMES = 10_000


def _b64(array: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode("ascii")


def _f32(a: np.ndarray) -> str:
    return _b64(a.astype("<f4"))


def page_stride(ticks: int, robots: int, stride: int = 1) -> int:
    """The stride (at least ``stride``) that keeps a page of ``ticks`` x ``robots`` within
    MAX_ROBOT_FRAMES robot-frames and MAX_FRAMES frames."""
    by_frames = stride_for(ticks, 1, MAX_FRAMES, at_least=stride)
    return stride_for(ticks, robots, MAX_ROBOT_FRAMES, at_least=by_frames)


def view_data(run: RunData, stride: int = 1) -> dict[str, Any]:
    """What the page needs, JSON-ready: times, robots, modes, world, sensors, encoded arrays.

    ``stride`` keeps every stride-th logged tick (and the last), for very long runs; a run
    beyond MAX_ROBOT_FRAMES or MAX_FRAMES gets the larger stride that fits (``page_stride``).
    """
    if stride < 1:
        raise ParameterError("stride", f"must be at least 1 tick, got {stride}")
    kept = page_stride(run.t.size, run.n_robots, stride)
    ticks = kept_ticks(run.t.size, kept)
    geometry = world_geometry(run.scene)
    colours = mode_colours(run.mode_names)
    nb = run.neighbour_fov()
    ob = run.obstacle_fan()
    target = run.target[ticks]
    mode = run.mode[ticks]
    mode_dtype = "<u1" if len(run.mode_names) < 255 else "<u2"
    none = len(run.mode_names)  # the code for "no row at this tick"
    data: dict[str, Any] = {
        "name": run.path.name,
        "about": _about(run.scene),
        "transitions": _transitions(run),
        "t": run.t[ticks].tolist(),
        # Every stride-th of the logged ticks is embedded; the page names the stride.
        "stride": kept,
        "logged_ticks": int(run.t.size),
        "robots": [int(r) for r in run.robots],
        "robot_colours": [robot_colour(int(r)) for r in run.robots],
        "modes": list(run.mode_names),
        "mode_colours": [colours[m] for m in run.mode_names],
        "radius": run.robot_radius,
        # A mixed team: each robot's own radius and mounts (view.js falls back to the team's).
        **({"radii": run.robot_radii.tolist()} if run.mixed_team else {}),
        "limits": list(view_limits(run)),
        "world": {
            "polygons": [p[:, :2].round(6).tolist() for p in geometry.polygons],
            "circles": [list(c) for c in geometry.circles],
            "bounds": list(geometry.bounds) if geometry.bounds is not None else None,
        },
        "sensors": {
            "neighbour": {
                "range": nb.range,
                "fov": nb.fov,
                "mount": run.mount_offset("neighbour"),
                **({"mounts": run.mount_offsets("neighbour").tolist()} if run.mixed_team else {}),
            },
            "obstacle": {
                "rays": ob.rays,
                "fov": ob.fov,
                "range": ob.range,
                "enabled": ob.enabled,
                "mount": run.mount_offset("obstacle"),
                **({"mounts": run.mount_offsets("obstacle").tolist()} if run.mixed_team else {}),
            },
        },
        "mode_dtype": mode_dtype,
        "arrays": {name: _f32(getattr(run, name)[ticks]) for name in FLOAT_FIELDS},
    }
    data["arrays"]["mode"] = _b64(np.where(mode >= 0, mode, none).astype(mode_dtype))
    data["arrays"]["target"] = _b64(np.clip(target, 0, None).astype("<u4"))
    data["arrays"]["lost"] = _b64(np.nan_to_num(run.lost[ticks]).astype("<u1"))
    return data


def _name(record: Mapping[str, Any], key: str) -> str:
    value = record.get(key) if isinstance(record, Mapping) else None
    return value if isinstance(value, str) else ""


def _about(scene: Mapping[str, Any]) -> dict[str, str]:
    """The mission's, world's and robot profile's names from scene.json ("" where absent)."""
    return {
        "mission": _name(scene, "name"),
        "world": _name(scene.get("world", {}), "name"),
        "robot": _name(scene.get("robot", {}), "name"),
    }


def _finite(value: Any) -> float | None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    return float(value) if ok else None


def _transitions(run: RunData) -> list[list[Any]]:
    """events.jsonl's mode switches as [t, robot, from, to, guard], in time order."""
    out: list[list[Any]] = []
    for number, event in enumerate(run.events, start=1):
        if event.get("kind") != "transition":
            continue
        t, robot = _finite(event.get("t")), event.get("robot")
        problem = None
        if t is None:
            problem = "a transition's 't' is not a finite number"
        elif isinstance(robot, bool) or not isinstance(robot, int):
            problem = "a transition's 'robot' is not a robot id"
        if problem:
            raise ConfigError(problem, path=str(run.path / "events.jsonl"), key=f"event {number}")
        out.append([t, robot, *(str(event.get(k, "")) for k in ("from", "to", "guard"))])
    out.sort(key=lambda row: row[0])
    return out


def _asset(name: str) -> str:
    return resources.files("fctl.view").joinpath(name).read_text(encoding="utf-8")


def render_page(data: dict[str, Any]) -> str:
    """The complete HTML page around ``data`` (from ``view_data``).

    Run values reach the page only through ``html_text`` (the title) and ``json_for_script``
    (the data block); the script puts names on the page with ``textContent``.
    """
    return fill(
        _asset("view.html"),
        title=html_text(str(data["name"])),
        style=_asset("view.css"),
        data=json_for_script(data),
        script=_asset("view.js"),
    )


def write_view(run_dir: str | Path, out: str | Path | None = None, stride: int = 1) -> Path:
    """Write ``view.html`` for a run directory (default: inside it); returns its path."""
    from fctl.results.record import write_atomic

    run = load_run(run_dir)
    target = Path(out) if out is not None else run.path / "view.html"
    if target.suffix.lower() not in (".html", ".htm"):
        raise ParameterError("out", f"the page is HTML: give a .html path, got {target.name!r}")
    target.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(target, render_page(view_data(run, stride)))
    return target

"""The data of a run as the page's JSON, and the page written around it."""

from __future__ import annotations

import base64
import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from fctl.errors import ParameterError
from fctl.plot.style import mode_colours, robot_colour
from fctl.results import RunData, load_run, run_limits, world_geometry

# Columns the page reads per tick and robot; float32 keeps ~7 significant digits, far finer
# than a pixel and than the simulation's sensor noise.
FLOAT_FIELDS = ("x", "y", "theta", "d", "beta", "gamma")


def _b64(array: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode("ascii")


def _f32(a: np.ndarray) -> str:
    return _b64(a.astype("<f4"))


def view_data(run: RunData, stride: int = 1) -> dict[str, Any]:
    """What the page needs, JSON-ready: times, robots, modes, world, sensors, encoded arrays.

    ``stride`` keeps every stride-th logged tick (and the last), for very long runs.
    """
    if stride < 1:
        raise ParameterError("stride", f"must be at least 1 tick, got {stride}")
    ticks = np.arange(0, run.t.size, stride)
    if ticks[-1] != run.t.size - 1:
        ticks = np.r_[ticks, run.t.size - 1]
    geometry = world_geometry(run.scene)
    x0, x1, y0, y1 = run_limits(run, geometry, margin=3.0 * run.robot_radius + 0.2)
    colours = mode_colours(run.mode_names)
    nb = run.neighbour_fov()
    ob = run.obstacle_fan()
    target = run.target[ticks]
    mode = run.mode[ticks]
    mode_dtype = "<u1" if len(run.mode_names) < 255 else "<u2"
    none = len(run.mode_names)  # the code for "no row at this tick"
    data: dict[str, Any] = {
        "name": run.path.name,
        "t": run.t[ticks].tolist(),
        "robots": [int(r) for r in run.robots],
        "robot_colours": [robot_colour(int(r)) for r in run.robots],
        "modes": list(run.mode_names),
        "mode_colours": [colours[m] for m in run.mode_names],
        "radius": run.robot_radius,
        # A mixed team: each robot's own radius and mounts (view.js falls back to the team's).
        **({"radii": run.robot_radii.tolist()} if run.mixed_team else {}),
        "limits": [x0, x1, y0, y1],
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


def _asset(name: str) -> str:
    return resources.files("fctl.view").joinpath(name).read_text(encoding="utf-8")


def _json_for_script(data: dict[str, Any]) -> str:
    # Inside <script>, "</" would end the element early; "\u003c/" is the same JSON string.
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "\\u003c/")


def render_page(data: dict[str, Any]) -> str:
    """The complete HTML page around ``data`` (from ``view_data``)."""
    html = _asset("view.html")
    title = data["name"].replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return (
        html.replace("{{title}}", title)
        .replace("{{style}}", _asset("view.css"))
        .replace("{{data}}", _json_for_script(data))
        .replace("{{script}}", _asset("view.js"))
    )


def write_view(run_dir: str | Path, out: str | Path | None = None, stride: int = 1) -> Path:
    """Write ``view.html`` for a run directory (default: inside it); returns its path."""
    from fctl.record import write_atomic

    run = load_run(run_dir)
    target = Path(out) if out is not None else run.path / "view.html"
    if target.suffix.lower() not in (".html", ".htm"):
        raise ParameterError("out", f"the page is HTML: give a .html path, got {target.name!r}")
    target.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(target, render_page(view_data(run, stride)))
    return target

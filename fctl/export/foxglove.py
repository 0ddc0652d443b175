"""A run as an MCAP file of Foxglove's well-known message types, JSON-encoded.

Foxglove recognises a channel by its schema's name (``foxglove.PosesInFrame``, ...) whatever
the encoding; JSON with a JSON Schema needs only the pure-Python ``mcap`` package (no
protobuf toolchain) and stays readable with any JSON tool. The schemas below are written
from Foxglove's published message definitions (field names and types), fctl's own text.

Frames: ``world`` (the run's plane, z up) and ``R<id>`` per robot (``/tf``), so a laser scan
in a robot's frame lands where that robot was.

``/scan`` holds what the obstacle sensor sensed, so it needs the run's sensed.npz (``fctl run
--log-rays``); without one the file has no ``/scan`` channel (nothing is reconstructed: a
scan drawn from the world's outlines would hide the sensor's noise and dropouts). A ray that
hit nothing has range +inf, the ROS convention for "no return" (sensor_msgs/LaserScan: a
range beyond ``range_max`` is not a detection; REP 117: +inf). foxglove.LaserScan has no
``range_max``, so no finite range could say "nothing there": the sensor's range would draw
a false arc at the fan's edge. JSON has no infinity literal; +inf is written as the number
``1e999``, which JSON readers that parse numbers as doubles (JavaScript's ``JSON.parse``, so
Foxglove; Python's ``json``) read as +inf.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fctl.plot.style import hex_to_rgb, robot_colour
from fctl.results import RunData, world_geometry
from fctl.results.sensed_log import Sensed

# Trails: the last TRAIL_SECONDS of each robot's path, one update per TRAIL_EVERY seconds
# (an update per tick would repeat each point ~100 times in the file).
TRAIL_SECONDS = 10.0
TRAIL_EVERY = 1.0
ROBOT_Z = 0.0

_TIME = {
    "type": "object",
    "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
}
_VEC3 = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_QUAT = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}
_POSE = {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT}}
_COLOR = {"type": "object", "properties": {k: {"type": "number"} for k in "rgba"}}
_LINE = {
    "type": "object",
    "properties": {
        "type": {"type": "integer", "description": "0 line strip, 1 line loop, 2 line list"},
        "pose": _POSE,
        "thickness": {"type": "number"},
        "scale_invariant": {"type": "boolean"},
        "points": {"type": "array", "items": _VEC3},
        "color": _COLOR,
        "colors": {"type": "array", "items": _COLOR},
        "indices": {"type": "array", "items": {"type": "integer"}},
    },
}
_CYLINDER = {
    "type": "object",
    "properties": {
        "pose": _POSE,
        "size": _VEC3,
        "bottom_scale": {"type": "number"},
        "top_scale": {"type": "number"},
        "color": _COLOR,
    },
}
_ENTITY = {
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "id": {"type": "string"},
        "lifetime": _TIME,
        "frame_locked": {"type": "boolean"},
        "metadata": {"type": "array"},
        "arrows": {"type": "array"},
        "cubes": {"type": "array"},
        "spheres": {"type": "array"},
        "cylinders": {"type": "array", "items": _CYLINDER},
        "lines": {"type": "array", "items": _LINE},
        "triangles": {"type": "array"},
        "texts": {"type": "array"},
        "models": {"type": "array"},
    },
}
SCHEMAS: Mapping[str, dict[str, Any]] = {
    "foxglove.PosesInFrame": {
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "frame_id": {"type": "string"},
            "poses": {"type": "array", "items": _POSE},
        },
    },
    "foxglove.FrameTransforms": {
        "type": "object",
        "properties": {
            "transforms": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "timestamp": _TIME,
                        "parent_frame_id": {"type": "string"},
                        "child_frame_id": {"type": "string"},
                        "translation": _VEC3,
                        "rotation": _QUAT,
                    },
                },
            }
        },
    },
    "foxglove.SceneUpdate": {
        "type": "object",
        "properties": {
            "deletions": {"type": "array"},
            "entities": {"type": "array", "items": _ENTITY},
        },
    },
    "foxglove.LaserScan": {
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "frame_id": {"type": "string"},
            "pose": _POSE,
            "start_angle": {"type": "number"},
            "end_angle": {"type": "number"},
            "ranges": {"type": "array", "items": {"type": "number"}},
            "intensities": {"type": "array", "items": {"type": "number"}},
        },
    },
    "foxglove.Log": {
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "level": {"type": "integer", "description": "1 debug, 2 info, 3 warning, 4 error"},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer"},
        },
    },
}
TOPICS = {
    "/robots": "foxglove.PosesInFrame",
    "/tf": "foxglove.FrameTransforms",
    "/trails": "foxglove.SceneUpdate",
    "/world": "foxglove.SceneUpdate",
    "/scan": "foxglove.LaserScan",
    "/events": "foxglove.Log",
}
INFO, WARNING, ERROR = 2, 3, 4
_LEVELS = {"collision": ERROR, "out_of_bounds": WARNING, "zeno": WARNING, "numeric": WARNING,
           "target_lost": WARNING}  # fmt: skip


def stamp(t: float) -> dict[str, int]:
    """Mission time as a foxglove Time (the run starts at the epoch: t = 0 is 0 s)."""
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def yaw_quaternion(theta: float) -> dict[str, float]:
    return {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2.0), "w": math.cos(theta / 2.0)}


def _pose(x: float, y: float, theta: float) -> dict[str, Any]:
    return {"position": {"x": x, "y": y, "z": ROBOT_Z}, "orientation": yaw_quaternion(theta)}


def _rgba(hex_colour: str, alpha: float = 1.0) -> dict[str, float]:
    r, g, b = hex_to_rgb(hex_colour)
    return {"r": r / 255.0, "g": g / 255.0, "b": b / 255.0, "a": alpha}


def _entity(t: float, entity_id: str, **parts: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "timestamp": stamp(t),
        "frame_id": "world",
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [],
        "arrows": [],
        "cubes": [],
        "spheres": [],
        "cylinders": [],
        "lines": [],
        "triangles": [],
        "texts": [],
        "models": [],
    }
    base.update(parts)
    return base


def _messages(run: RunData) -> Iterator[tuple[str, float, dict[str, Any]]]:
    """(topic, time, message) in time order."""
    yield "/world", float(run.t[0]), _world(run)
    next_trail = float(run.t[0])
    ids = [int(r) for r in run.robots]
    for k, t in enumerate(run.t.tolist()):
        # A pose needs all three numbers (NaN marks a robot without a row, or a lost value).
        ok = np.isfinite(run.x[k]) & np.isfinite(run.y[k]) & np.isfinite(run.theta[k])
        poses = [
            _pose(float(run.x[k, i]), float(run.y[k, i]), float(run.theta[k, i]))
            for i in range(run.n_robots)
            if ok[i]
        ]
        yield "/robots", t, {"timestamp": stamp(t), "frame_id": "world", "poses": poses}
        yield "/tf", t, {
            "transforms": [
                {
                    "timestamp": stamp(t),
                    "parent_frame_id": "world",
                    "child_frame_id": f"R{ids[i]}",
                    "translation": {"x": float(run.x[k, i]), "y": float(run.y[k, i]), "z": 0.0},
                    "rotation": yaw_quaternion(float(run.theta[k, i])),
                }
                for i in range(run.n_robots)
                if ok[i]
            ]
        }
        if t >= next_trail - 1e-9 or k == run.t.size - 1:
            yield "/trails", t, _trails(run, k)
            next_trail = t + TRAIL_EVERY


def _trails(run: RunData, k: int) -> dict[str, Any]:
    t = float(run.t[k])
    first = int(np.searchsorted(run.t, t - TRAIL_SECONDS, side="left"))
    entities = []
    for i, rid in enumerate(run.robots):
        x, y = run.x[first : k + 1, i], run.y[first : k + 1, i]
        keep = np.isfinite(x) & np.isfinite(y)
        points = [{"x": float(a), "y": float(b), "z": 0.0} for a, b in zip(x[keep], y[keep], strict=True)]
        line = {
            "type": 0,
            "pose": _pose(0.0, 0.0, 0.0),
            "thickness": 2.0,
            "scale_invariant": True,
            "points": points,
            "color": _rgba(robot_colour(int(rid)), 0.8),
            "colors": [],
            "indices": [],
        }
        entities.append(_entity(t, f"trail R{int(rid)}", lines=[line]))
    return {"deletions": [], "entities": entities}


def _world(run: RunData) -> dict[str, Any]:
    geometry = world_geometry(run.scene)
    t = float(run.t[0])
    lines = [
        {
            "type": 1,
            "pose": _pose(0.0, 0.0, 0.0),
            "thickness": 2.0,
            "scale_invariant": True,
            "points": [{"x": float(a), "y": float(b), "z": 0.0} for a, b in p[:-1, :2]],
            "color": _rgba("#424242"),
            "colors": [],
            "indices": [],
        }
        for p in geometry.polygons
    ]
    cylinders = [
        {
            "pose": _pose(x, y, 0.0),
            "size": {"x": 2 * r, "y": 2 * r, "z": 0.3},
            "bottom_scale": 1.0,
            "top_scale": 1.0,
            "color": _rgba("#9e9e9e"),
        }
        for x, y, r in geometry.circles
    ]
    return {"deletions": [], "entities": [_entity(t, "world", lines=lines, cylinders=cylinders)]}


def _event_text(e: Mapping[str, Any]) -> str:
    kind = str(e.get("kind"))
    if kind == "transition":
        guard = f" ({e['guard']})" if e.get("guard") else ""
        return f"R{e.get('robot')}: {e.get('from')} -> {e.get('to')}{guard}"
    rest = {k: v for k, v in e.items() if k not in ("t", "robot", "kind")}
    return f"R{e.get('robot')}: {kind} {json.dumps(rest, sort_keys=True)}"


def fan_centre(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """The point every ray line of a fan passes through (least squares): the robot's centre
    for radial rays that start on its rim; the first start for a single ray."""
    u = ends - starts
    u = u / np.maximum(np.hypot(u[:, 0], u[:, 1]), 1e-12)[:, None]
    if len(starts) < 2:
        return starts[0]
    proj = np.eye(2)[None, :, :] - u[:, :, None] * u[:, None, :]
    a = proj.sum(axis=0)
    if abs(np.linalg.det(a)) < 1e-12:  # parallel rays: no common point
        return starts[0]
    return np.linalg.solve(a, np.einsum("nij,nj->i", proj, starts))


def _scans(sensed: Sensed | None) -> Iterator[tuple[str, float, dict[str, Any]]]:
    """foxglove.LaserScan per robot per cast, from sensed.npz (none without one).

    Each scan sits in the world frame at its fan's centre, turned to its first ray, so
    it needs no robot pose at the cast's time (casts can be more frequent than logged poses).
    A ray that hit nothing has range +inf (no return; see the module docstring).
    """
    if sensed is None:
        return
    for k, t in enumerate(sensed.t.tolist()):
        lo, hi = int(sensed.ray_offset[k]), int(sensed.ray_offset[k + 1])
        robots = sensed.ray_robot[lo:hi]
        for rid in dict.fromkeys(robots.tolist()):
            starts, hits = sensed.rays(k, rid)
            ends = sensed.end[lo:hi][robots == rid].astype(np.float64)
            if len(starts) == 0:
                continue
            centre = fan_centre(starts, ends)
            d = ends - centre
            angles = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
            first = float(angles[0])
            ranges = np.hypot(*(hits - centre).T)
            ranges[sensed.fraction[lo:hi][robots == rid] >= 1.0] = math.inf
            yield "/scan", t, {
                "timestamp": stamp(t),
                "frame_id": "world",
                "pose": _pose(float(centre[0]), float(centre[1]), first),
                "start_angle": 0.0,
                "end_angle": float(angles[-1] - first),
                "ranges": ranges.tolist(),
                "intensities": [],
            }


def encode(topic: str, message: Mapping[str, Any]) -> bytes:
    """A message as JSON; a scan's no-return ranges (+inf) as ``1e999`` (module docstring)."""
    if topic != "/scan":
        return json.dumps(message, allow_nan=False).encode()
    rest = json.dumps({k: v for k, v in message.items() if k != "ranges"}, allow_nan=False)
    ranges = ",".join("1e999" if r == math.inf else repr(float(r)) for r in message["ranges"])
    return f'{rest[:-1]}, "ranges": [{ranges}]}}'.encode()


def write_mcap(run: RunData, path: Path) -> Path:
    """Write the run's MCAP to ``path``; returns ``path`` (``fctl.export.export_run`` makes it
    atomic). sensed.npz is read (and checked) before the first byte is written."""
    import heapq

    from fctl.export import require
    from fctl.results.sensed_log import read_sensed

    writer_mod = require("mcap.writer", "mcap")
    sensed = read_sensed(run.path)
    topics = {t: n for t, n in TOPICS.items() if t != "/scan" or sensed is not None}
    with path.open("wb") as fh:
        writer = writer_mod.Writer(fh)
        writer.start(profile="", library="fctl")
        schema_ids = {
            name: writer.register_schema(
                name=name, encoding="jsonschema", data=json.dumps(SCHEMAS[name]).encode()
            )
            for name in dict.fromkeys(topics.values())
        }
        channels = {
            topic: writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_ids[name]
            )
            for topic, name in topics.items()
        }
        stream = heapq.merge(_messages(run), _scans(sensed), _logs(run), key=lambda m: m[1])
        for sequence, (topic, t, message) in enumerate(stream):
            ns = int(round(t * 1e9))
            data = encode(topic, message)
            writer.add_message(channels[topic], log_time=ns, data=data, publish_time=ns, sequence=sequence)
        writer.finish()
    return path


def _logs(run: RunData) -> Iterator[tuple[str, float, dict[str, Any]]]:
    """events.jsonl as foxglove.Log messages in time order (times checked by read_events)."""
    for e in sorted(run.events, key=lambda e: float(e["t"])):
        t = float(e["t"])
        yield "/events", t, {
            "timestamp": stamp(t),
            "level": _LEVELS.get(str(e.get("kind")), INFO),
            "message": _event_text(e),
            "name": str(e.get("kind")),
            "file": "events.jsonl",
            "line": 0,
        }

"""A tiny run directory written by hand: 3 robots, 2 modes (shared by tests/plot)."""

from __future__ import annotations

import json
import math
from pathlib import Path

COLUMNS = (
    "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"
)
MODES = ["parallel", "serial"]
SWITCH = {2: 4.0, 3: 5.0}  # robot id -> time it switches parallel -> serial


def write_run(
    directory: Path, ticks: int = 101, dt: float = 0.1, world: dict | None = None
) -> Path:
    """R1 drives along +x at 0.1 m/s; R2 and R3 hold 0.8 m behind-right in a chain, with a
    small decaying error, and switch to ``serial`` at SWITCH times. R3 is lost for 1 s."""
    directory.mkdir(parents=True, exist_ok=True)
    lines = [COLUMNS]
    for k in range(ticks):
        t = k * dt
        xs = [0.1 * t, 0.1 * t - 0.6, 0.1 * t - 1.2]
        ys = [0.0, -0.5, -1.0]
        for rid in (1, 2, 3):
            i = rid - 1
            err = {1: 0.0, 2: 0.2 * math.exp(-t), 3: 0.35 * math.exp(-t / 2.0)}[rid]
            x, y, th = xs[i] - err, ys[i], 0.05 * math.sin(t) * (rid > 1)
            mode = "serial" if rid in SWITCH and t >= SWITCH[rid] else "parallel"
            if rid == 1:
                rel = "0,0,0,0,0,0,0,0"
                target = 0
            else:
                dx, dy = xs[i - 1] - x, ys[i - 1] - y
                d = math.hypot(dx, dy)
                beta = math.atan2(dy, dx) - th
                lost = int(rid == 3 and 2.0 <= t < 3.0)
                rel = f"{d!r},{beta!r},{th!r},{d!r},{beta!r},{lost},0.781,0.876"
                target = rid - 1
            obstacle = 0.9 if rid == 2 else 1.5
            lines.append(f"{t!r},{rid},{target},{x!r},{y!r},{th!r},0.1,0.0,{mode},{rel},{obstacle}")
    (directory / "trajectory.csv").write_text("\n".join(lines) + "\n")
    events = [
        {
            "t": t,
            "robot": rid,
            "kind": "transition",
            "from": "parallel",
            "to": "serial",
            "guard": "time >= 4s",
            "values": {},
        }
        for rid, t in SWITCH.items()
    ] + [{"t": 2.0, "robot": 3, "kind": "target_lost", "target": 2}]
    (directory / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    (directory / "summary.json").write_text(
        json.dumps({"complete": True, "duration": (ticks - 1) * dt})
    )
    scene = {
        "name": "tiny",
        "robot": {"radius": 0.13},
        "targets": [0, 1, 2],
        "modes": MODES,
        "sensors": {
            "neighbour": {"range": 2.0, "fov": math.radians(120.0)},
            "obstacle": {"rays": 9, "fov": math.pi, "range": 1.5, "enabled": True},
        },
    }
    if world is not None:
        scene["world"] = world
    (directory / "scene.json").write_text(json.dumps(scene))
    return directory


WORLD = {
    "name": "tiny",
    "walls": [{"start": [-1.5, 0.6], "end": [1.5, 0.6], "thickness": 0.1}],
    "boxes": [{"center": [-1.6, -0.4], "size": [0.3, 0.3, 0.4], "yaw": 0.3}],
    "cylinders": [{"center": [0.3, -1.8], "radius": 0.2}],
    "bounds": {"xmin": -3.0, "xmax": 3.0, "ymin": -3.0, "ymax": 2.0},
}


def pixel_size(size: tuple[float, float], dpi: float) -> tuple[int, int]:
    return int(round(size[0] * dpi)), int(round(size[1] * dpi))


def write_swarm_run(directory: Path, robots: int, ticks: int, dt: float = 0.5) -> Path:
    """A platoon swarm by hand: R1 leads along +x, every other robot follows the one before it
    in rows of 10, 0.8 m apart; a robot switches ``parallel`` -> ``serial`` at a time that grows
    with its id, and its distance error decays. The folder is named like a batch run's (not
    after the mission, ``swarm``), as the figures' titles must not be."""
    directory.mkdir(parents=True, exist_ok=True)
    lines = [COLUMNS]
    switch = {rid: 1.0 + 0.01 * rid for rid in range(2, robots + 1)}
    for k in range(ticks):
        t = k * dt
        for rid in range(1, robots + 1):
            row, place = divmod(rid - 1, 10)
            x, y = 0.1 * t - 0.8 * place, -0.8 * row
            mode = "serial" if rid in switch and t >= switch[rid] else "parallel"
            if rid == 1:
                lines.append(f"{t!r},1,0,{x!r},{y!r},0.0,0.1,0.0,{mode},0,0,0,0,0,0,0,0,1.5")
                continue
            err = 0.1 * math.exp(-t) * (1 + rid % 7)
            lines.append(
                f"{t!r},{rid},{rid - 1},{x - err!r},{y!r},0.0,0.1,0.0,{mode},"
                f"{0.8 + err!r},{0.01 * (rid % 5)!r},0.0,{0.8 + err!r},0.0,0,0.8,0.0,1.5"
            )
    (directory / "trajectory.csv").write_text("\n".join(lines) + "\n")
    events = [
        {"t": t, "robot": rid, "kind": "transition", "from": "parallel", "to": "serial",
         "guard": "time >= 1s", "values": {}}  # fmt: skip
        for rid, t in switch.items()
        if t <= (ticks - 1) * dt
    ]
    (directory / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    (directory / "summary.json").write_text(
        json.dumps({"name": "swarm", "complete": True, "duration": (ticks - 1) * dt})
    )
    scene = {"name": "swarm", "robot": {"radius": 0.1}, "modes": MODES}
    (directory / "scene.json").write_text(json.dumps(scene))
    return directory

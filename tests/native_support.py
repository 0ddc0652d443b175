"""A shipped mission run on PyBullet and on the native 2-D backend in lockstep, tick by tick,
and what agrees (tests/world2d/test_native_backend.py, bench/native_agreement.py).

Both runs start from the same poses and step the same kinematic function, so their poses stay
equal bit for bit for as long as every ray they cast hits the same body at the same distance.
``cause_tick`` is the first tick where some ray does not (another body, or a hit distance
apart by more than ``EPS``): there the sensors read differently, and from there the
trajectories may split (``split_tick``: the first tick whose poses differ by more than ``EPS``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from swarm_support import runnable

from fctl.engine.kernel import Cast
from fctl.engine.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = runnable(sorted((ROOT / "missions").rglob("*.mission")))
EPS = 1e-6


@dataclass
class Agreement:
    """One mission's two runs compared."""

    mission: str
    ticks: int = 0
    max_pose_diff: float = 0.0  # m, over every tick and robot
    split_tick: int | None = None
    cause_tick: int | None = None
    # Up to the split (the two casting the same rays): the largest hit-distance differences (m)
    # on obstacles and on robots, and the rays that hit another body (or none) in one of them.
    obstacle_error: float = 0.0
    robot_error: float = 0.0
    other_body: int = 0
    # The obstacle ray of obstacle_error: start, end (3,), PyBullet's and the native fraction, body.
    worst_ray: tuple[np.ndarray, np.ndarray, float, float, int] | None = None
    events: tuple[list[Any], list[Any]] = field(default_factory=lambda: ([], []))
    error: str = ""

    @property
    def same_events(self) -> bool:
        """The same transitions, kinds and robots at the same ticks."""
        return self.events[0] == self.events[1]


def transitions(events: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
    """What an event log says happened when: kind, time, robot and modes, no measured values."""
    return [(e.get("kind"), e.get("t"), e.get("robot"), e.get("from"), e.get("to")) for e in events]


def lockstep(path: Path, duration: float, ticks: int | None = None) -> Agreement:
    """``path`` forced kinematic, run ``duration`` s on both backends (``ticks``: stop sooner)."""
    out = Agreement(str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path))
    common = {"dynamics": "kinematic", "duration": repr(float(duration))}
    sims = [Simulation.from_mission(path, {**common, "simulator": s}) for s in ("pybullet", "native")]
    pb, nat = sims
    try:
        for sim in sims:
            sim.reset()
        while not pb.done and (ticks is None or out.ticks < ticks):
            if out.split_tick is None:
                _compare_casts(out, pb.kernel.last_cast, nat.kernel.last_cast, pb.body_ids)
            pb.step()
            nat.step()
            out.ticks += 1
            gap = float(np.abs(pb.poses[:, :2] - nat.poses[:, :2]).max())
            out.max_pose_diff = max(out.max_pose_diff, gap)
            if out.split_tick is None and gap > EPS:
                out.split_tick = out.ticks
        results = [sim.close() for sim in sims]
        out.events = (transitions(results[0].events), transitions(results[1].events))
    finally:
        for sim in sims:
            if sim.backend is not None:
                sim.release(abort=True)
    return out


def _compare_casts(out: Agreement, a: Cast | None, b: Cast | None, robots: np.ndarray) -> None:
    if a is None or b is None:
        return
    length = np.hypot(*(a.request.ends[:, :2] - a.request.starts[:, :2]).T)
    ha, hb = a.hits, b.hits
    same = ha.uid == hb.uid
    error = np.where(same & (ha.uid >= 0), np.abs(ha.fraction - hb.fraction) * length, 0.0)
    robot = np.isin(ha.uid, robots)
    out.other_body += int((~same).sum())
    on_obstacle = np.where(robot, 0.0, error)
    worst = int(np.argmax(on_obstacle))
    if on_obstacle[worst] > out.obstacle_error:
        out.obstacle_error = float(on_obstacle[worst])
        # copies: a kernel without an observer of its casts writes the next tick's rays over these
        out.worst_ray = (a.request.starts[worst].copy(), a.request.ends[worst].copy(), float(ha.fraction[worst]), float(hb.fraction[worst]), int(ha.uid[worst]))
    out.robot_error = max(out.robot_error, float(error[robot].max(initial=0.0)))
    if out.cause_tick is None and (not same.all() or (error > EPS).any()):
        out.cause_tick = out.ticks

"""Figures never drop data: every pose inside the axes, bounds drawn; leaving them is an event."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from run_dirs import WORLD, write_run

from fctl.engine.safety import SafetyMonitor, out_of_bounds_events, outside_bounds
from fctl.plot import load_run, plot_trajectory
from fctl.scenario.world import Bounds, World

# The leader drives up and out of the empty world's bounds (ymax = 3): a 2 m circle's top
# reaches y = 4 after ~6.3 s, so the run leaves the bounds once and comes back.
ESCAPE = """\
mission escape
world empty
robot ideal
dynamics kinematic
team 2 at (0, 2, 0), (-0.8, 2, 0)
leader v=0.5 omega=0.25
duration 14s
serial d0=0.8 beta0=0 k=0.5
"""


def _axes_cover(ax, xs, ys) -> bool:
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    return bool(xs.min() >= x0 and xs.max() <= x1 and ys.min() >= y0 and ys.max() <= y1)


def test_poses_outside_the_bounds_stay_on_the_figure(tmp_path: Path) -> None:
    # Bounds far smaller than the run: the old figure was cut to them.
    world = {**WORLD, "bounds": {"xmin": -0.5, "xmax": 0.5, "ymin": -0.4, "ymax": 0.3}}
    run_dir = write_run(tmp_path / "small", world=World.from_dict(world).to_dict())
    run = load_run(run_dir)
    fig = plot_trajectory(run)
    ax = fig.axes[0]
    fig.canvas.draw()
    assert _axes_cover(ax, run.x[np.isfinite(run.x)], run.y[np.isfinite(run.y)])
    # Obstacles too (the wall spans x in [-1.5, 1.5], the cylinder reaches y = -2).
    assert _axes_cover(ax, np.array([-1.5, 1.5]), np.array([-2.0, 0.65]))
    # The bounds are drawn as a closed dashed outline.
    outline = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(outline) == 1
    assert sorted(set(outline[0].get_xdata())) == [-0.5, 0.5]
    assert sorted(set(outline[0].get_ydata())) == [-0.4, 0.3]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "world bounds" in labels


def test_outside_bounds_is_strict_and_none_means_never() -> None:
    xy = np.array([[0.0, 0.0], [1.0, 0.5], [1.01, 0.0], [0.0, -2.5]])
    b = Bounds(xmin=-1.0, xmax=1.0, ymin=-2.0, ymax=0.5)
    assert outside_bounds(xy, b).tolist() == [False, False, True, True]
    assert not outside_bounds(xy, None).any()


def test_only_the_crossing_is_an_event() -> None:
    xy = np.array([[0.0, 0.0], [5.0, 0.0]])
    before = np.array([False, False])
    now = np.array([False, True])
    (e,) = out_of_bounds_events(1.5, xy, now, before)
    assert e == {"t": 1.5, "robot": 2, "kind": "out_of_bounds", "x": 5.0, "y": 0.0}
    assert out_of_bounds_events(1.6, xy, now, now) == []


def test_safety_monitor_emits_once_per_exit() -> None:
    world = World(name="box", bounds=Bounds(-1.0, 1.0, -1.0, 1.0))
    monitor = SafetyMonitor(world, 0.1, 1)
    events: list[dict] = []
    for t, x in [(0.0, 0.0), (1.0, 2.0), (2.0, 3.0), (3.0, 0.0), (4.0, 2.5)]:
        monitor.check(t, np.array([[x, 0.0, 0.0]]), events.append)
    assert [(e["t"], e["kind"]) for e in events] == [(1.0, "out_of_bounds"), (4.0, "out_of_bounds")]
    assert monitor.out_of_bounds == 2


def test_fctl_run_warns_and_logs_a_robot_leaving_the_bounds(tmp_path: Path) -> None:
    mission = tmp_path / "escape.mission"
    mission.write_text(ESCAPE)
    out = tmp_path / "out"
    r = subprocess.run(
        [sys.executable, "-m", "fctl", "run", str(mission), "--out", str(out), "--no-plots"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    oob = [e for e in events if e["kind"] == "out_of_bounds"]
    assert oob, "no out_of_bounds event"
    assert all(e["y"] > 3.0 for e in oob)
    assert "warning: R1 left the world's bounds" in r.stderr
    # The figure of that run still shows the top of the leader's circle.
    run = load_run(out)
    fig = plot_trajectory(run)
    fig.canvas.draw()
    assert run.y.max() > 3.0
    assert _axes_cover(fig.axes[0], run.x[np.isfinite(run.x)], run.y[np.isfinite(run.y)])

"""The leader's row of a tick's commands is its reference's command (``reference_command``) at
that tick's time, for a schedule too: the kernel keeps a schedule's (v, omega) for the segment
it is in and must change it on the very tick ``reference_command`` does, at starts that fall on
a tick, a hair after one and between two."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import fctl
from fctl.engine import Simulation
from fctl.engine.leader import LeaderState, reference_command

MISSION = """mission schedule_rows
world empty
robot diffdrive
team column spacing=0.8
leader v=0.1 omega=0
leader at 0.35s omega=0.03
leader at 0.5000000005s v=0.12 omega=-0.02
leader at 1.07s v=0.05 omega=0
duration 2s
mode track: serial d0=0.8 k=0.5
"""


def test_the_leaders_rows_change_on_the_tick_its_schedule_does(tmp_path: Path) -> None:
    path = tmp_path / "schedule.mission"
    path.write_text(MISSION)
    sc = fctl.compile(path, {"dynamics": "kinematic"}).scenario
    sim = Simulation(sc, keep_arrays=False)
    sim.reset()
    tick = sim.own_tick
    ref = sc.reference
    rows = np.flatnonzero(np.asarray(sc.team.targets) < 0)
    first: dict[tuple[float, float], int] = {}
    while tick.k < tick.ticks - 1:
        t = tick.k * tick.dt
        v, omega, _ = reference_command(ref, t, (0.0, 0.0, 0.0), LeaderState())
        p = tick.proposal
        assert p.v[rows].tolist() == [v] * len(rows) and p.omega[rows].tolist() == [omega] * len(rows), t
        first.setdefault((v, omega), tick.k)
        sim.advance()
    # On a tick (0.35 s), a hair after one (taken at 0.5 s, within the schedule's 1e-9 s) and
    # between two (1.07 s: taken at 1.1 s).
    assert sorted(first.values()) == [0, 7, 10, 22]

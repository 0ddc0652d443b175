"""The stacked tick (one kernel over every member's robots) against each member run alone.

In-process, on the shipped paper missions in kinematic mode (each exercises other parts of the
kernel: ramps and time guards, parallel tracking, avoidance blending, obstacle guards with
hysteresis and dwell), with sensor noise added so that every random stream is drawn, two seeds
and two values of a gain per group: every byte of trajectory.csv and events.jsonl, and the
summary except its wall time.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from stack_support import assert_stacked_like_alone

from fctl.engine.group import SimulationGroup
from fctl.engine.simulation import Simulation
from fctl.run import RunOptions, prepare_scenario

ROOT = Path(__file__).resolve().parents[2]

CASES = {
    "fig5_serial": ("serial.k", ("0.4", "0.8"), 30.0),
    "fig6b": ("alpha_s", ("0.3", "0.6"), 40.0),
    "fig7_switching": ("alpha_s", ("0.2", "0.3"), 75.0),
    # Written below: robots that start touching and a leader that drives into a box.
    "crash": ("serial.k", ("0.3", "0.6"), 6.0),
    # Stacked because their registrations say own_rows (a law missing from a list of names
    # before, the converged guard, a user's law loaded with `use`).
    "theory/prop2_parallel10": ("parallel10.c2", ("0.5", "0.8"), 20.0),
    "converged": ("serial.k", ("0.5", "1.0"), 20.0),
    "examples/pursuit": ("pursuit.k_d", ("0.4", "0.6"), 20.0),
}
CONVERGED = """\
mission converged
team 3 column spacing=1.0
leader v=0.2 omega=0.05
neighbour noise_d=0.01
serial d0=0.8 until converged within 0.05 hysteresis 0.01 then parallel d0=0.8 beta0=90deg
"""

CRASH_WORLD = """\
name: crashbox
ground: true
bounds: {xmin: -3.0, xmax: 1.2, ymin: -2.0, ymax: 2.0}
boxes:
  - {center: [0.9, 0.0], size: [0.3, 1.0, 0.5], yaw: 0}
starts:
  R1: [0.0, 0.0, 0.0]
  R2: [-0.4, 0.05, 0.0]
  R3: [-1.0, -0.3, 0.2]
"""
CRASH = """\
mission crash
world crashbox
team starts R1, R2, R3
collisions stop
leader v=0.3 omega=0
neighbour noise_d=0.01
obstacle rays=16 fov=180deg range=1.5 noise=0.01
serial d0=0.1 k=0.5
"""
WRITTEN = {"crash": CRASH, "converged": CONVERGED}
NOISE = (("neighbour.noise_d", "0.01"), ("neighbour.noise_beta", "0.01"), ("obstacle.noise", "0.01"))


def members(mission: str, out: Path) -> list[Simulation]:
    name, values, duration = CASES[mission]
    sims = []
    for value in values:
        for seed in (0, 1):
            noise = NOISE if mission.startswith(("fig", "theory/")) else ()
            options = RunOptions(seed=seed, dynamics="kinematic", duration=duration, overrides=((name, value), *noise))
            _, sc = prepare_scenario(mission_file(mission, out), options)
            sims.append(Simulation(sc, out_dir=out / f"{value}_{seed}", keep_arrays=False))
    return sims


def mission_file(mission: str, out: Path) -> Path:
    if mission not in WRITTEN:
        folder, _, name = mission.rpartition("/")
        return ROOT / "missions" / (folder or "paper") / f"{name}.mission"
    here = out.parent / mission  # one file for both: scene.json names the world's path
    here.mkdir(parents=True, exist_ok=True)
    (here / "crashbox.yaml").write_text(CRASH_WORLD)
    (here / f"{mission}.mission").write_text(WRITTEN[mission])
    return here / f"{mission}.mission"


@pytest.mark.parametrize("mission", sorted(CASES))
def test_the_stacked_tick_is_bit_identical_to_each_run_alone(mission: str, tmp_path: Path) -> None:
    assert_stacked_like_alone(lambda out: members(mission, out), tmp_path, mission)
    if mission == "crash":
        events = (tmp_path / "group" / "0.3_0" / "events.jsonl").read_text()
        for kind in ("collision", "stopped"):
            assert f'"kind": "{kind}"' in events
        assert '"with": "obstacle"' in events and '"with": 2' in events
    if mission == "converged":  # the guard fired, so the stack switched modes
        assert '"kind": "transition"' in (tmp_path / "group" / "0.5_0" / "events.jsonl").read_text()


ROW_LAW = """\
import numpy as np
from fctl.registry import register_law

@register_law("{name}", needs=(), own_rows={own})
def law(x, p):
    return np.full(len(x.d), 0.1), np.zeros(len(x.d))
"""


@pytest.mark.parametrize("own", [True, False])
def test_a_users_law_is_stacked_exactly_when_its_registration_says_own_rows(own: bool, tmp_path: Path) -> None:
    name = f"rowlaw_{str(own).lower()}"
    (tmp_path / "law.py").write_text(ROW_LAW.format(name=name, own=own))
    mission = tmp_path / "m.mission"
    mission.write_text(f'use "law.py"\nmission m\nteam 2 column spacing=1\nduration 1s\n{name}\n')
    sims = [Simulation(prepare_scenario(mission, RunOptions(seed=seed, dynamics="kinematic"))[1], keep_arrays=False) for seed in (0, 1)]
    group = SimulationGroup(sims)
    group.run()
    assert group.tick == ("stacked" if own else f"each (the law {name!r} reads other robots' rows (own_rows=False))")


def test_the_formation_families_laws_do_not_promise_own_rows() -> None:
    from fctl.registry.laws import get_law

    assert [get_law(n).own_rows for n in ("consensus", "distance", "bearing")] == [False] * 3
    assert all(get_law(n).own_rows for n in ("serial", "parallel", "parallel10", "avoid", "drive"))


def test_members_that_differ_beyond_gains_and_seeds_are_stepped_each(tmp_path: Path) -> None:
    sims = []
    for dyn in ("kinematic", "physics"):
        _, sc = prepare_scenario(ROOT / "missions/paper/fig5_serial.mission", RunOptions(dynamics=dyn, duration=1.0))
        sims.append(Simulation(sc, keep_arrays=False))
    group = SimulationGroup(sims)
    group.run()
    assert group.tick == "each (physics dynamics)"

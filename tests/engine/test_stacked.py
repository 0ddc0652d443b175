"""The stacked tick (one kernel over every member's robots) against each member run alone.

In-process, on the shipped paper missions in kinematic mode (each exercises other parts of the
kernel: ramps and time guards, parallel tracking, avoidance blending, obstacle guards with
hysteresis and dwell), with sensor noise added so that every random stream is drawn, two seeds
and two values of a gain per group: every byte of trajectory.csv and events.jsonl, and the
summary except its wall time.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fctl.engine.group import SimulationGroup
from fctl.engine.simulation import Simulation
from fctl.run import RunOptions, prepare_scenario

ROOT = Path(__file__).resolve().parents[2]

CASES = {
    "fig5_serial": ("serial.k", ("0.4", "0.8"), 30.0),
    "fig6b": ("alpha_s", ("0.3", "0.6"), 40.0),
    "fig7_switching": ("alpha_s", ("0.2", "0.3"), 75.0),
}
NOISE = (("neighbour.noise_d", "0.01"), ("neighbour.noise_beta", "0.01"), ("obstacle.noise", "0.01"))


def members(mission: str, out: Path) -> list[Simulation]:
    name, values, duration = CASES[mission]
    sims = []
    for value in values:
        for seed in (0, 1):
            options = RunOptions(seed=seed, dynamics="kinematic", duration=duration, overrides=((name, value), *NOISE))
            _, sc = prepare_scenario(ROOT / "missions" / "paper" / f"{mission}.mission", options)
            sims.append(Simulation(sc, out_dir=out / f"{value}_{seed}", keep_arrays=False))
    return sims


def summary(path: Path) -> dict[str, object]:
    data = json.loads(path.read_text())
    data.pop("wall_time")
    return data


@pytest.mark.parametrize("mission", sorted(CASES))
def test_the_stacked_tick_is_bit_identical_to_each_run_alone(mission: str, tmp_path: Path) -> None:
    alone = members(mission, tmp_path / "alone")
    for sim in alone:
        sim.run()
    group = SimulationGroup(members(mission, tmp_path / "group"))
    outcomes = group.run()
    assert group.tick == "stacked"
    assert not any(isinstance(o, BaseException) for o in outcomes)
    for sim in alone:
        a = sim._out_dir
        assert a is not None
        b = tmp_path / "group" / a.name
        for name in ("trajectory.csv", "events.jsonl", "scene.json"):
            assert (a / name).read_bytes() == (b / name).read_bytes(), f"{mission} {a.name}/{name}"
        assert summary(a / "summary.json") == summary(b / "summary.json")


def test_members_that_differ_beyond_gains_and_seeds_are_stepped_each(tmp_path: Path) -> None:
    sims = []
    for dyn in ("kinematic", "physics"):
        _, sc = prepare_scenario(ROOT / "missions/paper/fig5_serial.mission", RunOptions(dynamics=dyn, duration=1.0))
        sims.append(Simulation(sc, keep_arrays=False))
    group = SimulationGroup(sims)
    group.run()
    assert group.tick == "each (physics dynamics)"

"""Runs on the native 2-D backend stacked into one group tick (``Native2DBackend.advance_stack``)
against each run alone: every byte of trajectory.csv, events.jsonl and scene.json, and the
summary less its wall time, as tests/engine/test_stacked.py checks PyBullet's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from stack_support import assert_stacked_like_alone, summary

from fctl.engine.simulation import Simulation
from fctl.run import RunOptions, prepare_scenario
from fctl.world2d.backend import Native2DBackend

ROOT = Path(__file__).resolve().parents[2]
# Noise on every sensor, so that each member's random streams are drawn; fig7 switches on its
# first guard at 25 s and casts its fan into boxes and robots.
CASES = {"fig5_serial": ("serial.k", 12.0), "fig7_switching": ("alpha_s", 27.0)}
NOISE = (("neighbour.noise_d", "0.01"), ("neighbour.noise_beta", "0.01"), ("obstacle.noise", "0.01"))


def members(mission: str, out: Path) -> list[Simulation]:
    name, duration = CASES[mission]
    sims = []
    for value in ("0.3", "0.6"):
        for seed in (0, 1):
            options = RunOptions(
                seed=seed, dynamics="kinematic", duration=duration, simulator="native", overrides=((name, value), *NOISE)
            )
            _, sc = prepare_scenario(ROOT / "missions" / "paper" / f"{mission}.mission", options)
            sims.append(Simulation(sc, out_dir=out / f"{value}_{seed}", keep_arrays=False))
    return sims


@pytest.mark.parametrize("mission", sorted(CASES))
def test_native_runs_stacked_are_bit_identical_to_each_run_alone(mission: str, tmp_path: Path) -> None:
    assert_stacked_like_alone(lambda out: members(mission, out), tmp_path, mission)
    assert summary(tmp_path / "group" / "0.3_0" / "summary.json")["simulator"] == "native"
    if mission == "fig7_switching":  # the guards fired, so the stack switched modes
        assert '"kind": "transition"' in (tmp_path / "group" / "0.3_0" / "events.jsonl").read_text()


def test_a_native_backend_is_stackable_once_built_for_a_differential_drive_team() -> None:
    _, sc = prepare_scenario(ROOT / "missions" / "paper" / "fig5_serial.mission", RunOptions(dynamics="kinematic"))
    backend = Native2DBackend(kernel="numpy")
    assert not backend.stackable  # nothing built yet
    backend.build(sc)
    assert backend.stackable
    backend.close()
    assert not backend.stackable


def test_a_vector_env_of_native_runs_steps_them_stacked_as_each_alone() -> None:
    from fctl.envs.vector import FormationVectorEnv

    mission = ROOT / "missions" / "paper" / "fig7_switching.mission"
    overrides = {"simulator": "native", "dynamics": "kinematic", "obstacle.noise": "0.01"}
    actions = np.random.default_rng(0).uniform(-0.2, 0.2, (30, 3, 2))
    env = FormationVectorEnv(mission, num_envs=3, overrides=overrides, seeds=[4, 5, 6])
    stacked = [env.reset()[0]] + [env.step(a)[0] for a in actions]
    assert env.tick == "stacked"
    env.close()
    for k in range(3):
        one = FormationVectorEnv(mission, num_envs=1, overrides=overrides, seeds=[4 + k])
        alone = [one.reset()[0]] + [one.step(a[k : k + 1])[0] for a in actions]
        one.close()
        assert np.array_equal(np.asarray(stacked)[:, k], np.asarray(alone)[:, 0])

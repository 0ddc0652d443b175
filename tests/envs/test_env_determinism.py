"""Same seed, same episode, bit for bit; another seed, another episode (the sensors are noisy)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from fctl.envs import EnvConfig, FormationEnv, FormationParallelEnv  # noqa: E402

CONFIG = EnvConfig(neighbours=2, own_motion=True, proposed=True, effort_weight=0.1)


def _parallel_episode(env: FormationParallelEnv, seed: int | None) -> list[Any]:
    """Everything an episode hands out, with actions sampled from spaces seeded by ``seed``."""
    obs, infos = env.reset(seed=seed)
    for i, a in enumerate(env.possible_agents):
        env.action_space(a).seed(1000 + i)
    trace: list[Any] = [obs, infos]
    while env.agents:
        trace.append(env.step({a: env.action_space(a).sample() for a in env.agents}))
    assert env.results is not None
    trace.append(env.results.poses)
    return trace


def _same(a: Any, b: Any) -> bool:
    """Exact equality through dicts, tuples and arrays (arrays: same dtype, same bits)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return isinstance(b, type(a)) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b


def test_parallel_same_seed_same_episode_bit_for_bit(serial_mission: Path) -> None:
    first = _parallel_episode(FormationParallelEnv(serial_mission, config=CONFIG), seed=11)
    # A fresh env, and the same env after another episode in between.
    again = FormationParallelEnv(serial_mission, config=CONFIG)
    _parallel_episode(again, seed=12)
    second = _parallel_episode(again, seed=11)
    assert len(first) == 3 + 60  # reset, 3 s at 20 Hz, results
    assert _same(first, second)
    other = _parallel_episode(FormationParallelEnv(serial_mission, config=CONFIG), seed=12)
    assert not _same(first[0], other[0])  # the noise differs from the first tick on


def test_single_same_seed_same_episode_bit_for_bit(serial_mission: Path) -> None:
    def episode(env: FormationEnv, seed: int) -> list[Any]:
        obs, info = env.reset(seed=seed)
        env.action_space.seed(3)
        trace: list[Any] = [obs, info]
        done = False
        while not done:
            out = env.step(env.action_space.sample())
            trace.append(out)
            done = out[2] or out[3]
        return trace

    env = FormationEnv(serial_mission, robot=3, config=CONFIG)
    a = episode(env, 4)
    b = episode(FormationEnv(serial_mission, robot=3, config=CONFIG), 4)
    assert _same(a, b)
    assert not _same(a, episode(env, 5))


def test_unseeded_resets_start_at_the_missions_seed_and_replay(serial_mission: Path) -> None:
    # The mission says seed 5: the first unseeded episode is the mission's own run, and the
    # episodes after it follow from that seed, so a fresh env replays them.
    def firsts(env: FormationParallelEnv) -> list[Any]:
        return [env.reset()[0] for _ in range(3)]

    one = firsts(FormationParallelEnv(serial_mission))
    two = firsts(FormationParallelEnv(serial_mission))
    assert _same(one, two)
    assert _same(one[0], FormationParallelEnv(serial_mission).reset(seed=5)[0])
    assert not _same(one[0], one[1]) and not _same(one[1], one[2])

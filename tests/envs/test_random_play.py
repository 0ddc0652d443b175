"""Every environment class of ``fctl.envs`` plays to truncation without crashing: seeded random
actions, and every learning follower backing out of the world at full speed (v = -v_max)."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

import fctl.envs  # noqa: E402
from fctl.engine import Results  # noqa: E402
from fctl.envs import (  # noqa: E402
    FormationEnv,
    FormationParallelEnv,
    FormationVectorEnv,
    FormationVectorParallelEnv,
)

# A narrow strip (y within +-0.4 m), the followers 0.1 m from its edges and robot 3 0.05 m from
# its back: the leader's 1 m circle leaves it at t = 4.6 s, followers backing out at once.
FIELD = """\
name: strip
ground: true
bounds: {xmin: -1.55, xmax: 10, ymin: -0.4, ymax: 0.4}
"""
MISSION = """\
mission strip
world "strip.yaml"
robot diffdrive
team at (0, 0, 0deg), (-0.8, 0.3, 0deg), (-1.5, -0.3, 0deg)
leader v=0.2 omega=0.2
duration 6s
dynamics kinematic
neighbour range=3 fov=240deg noise_d=0.01
obstacle rays=4 range=1.0
serial d0=0.8 beta0=0deg k=0.5
"""
TICKS = 120
M = 2

ENVS: dict[type, Callable[[Path], Any]] = {
    FormationEnv: lambda path: FormationEnv(path, robot=3),
    FormationParallelEnv: lambda path: FormationParallelEnv(path),
    FormationVectorEnv: lambda path: FormationVectorEnv(path, num_envs=M, robot=3),
    FormationVectorParallelEnv: lambda path: FormationVectorParallelEnv(path, num_envs=M),
}
Policy = Callable[[Any], Any]  # an action space -> an action in its shape


def _random(space: Any) -> Any:
    return space.sample()


def _backing(space: Any) -> Any:
    action = np.zeros(space.shape)
    action[..., 0] = space.low[..., 0]
    return action


def _spaces(env: Any) -> dict[str | None, Any]:
    """The action spaces by agent (None: the env's one), seeded."""
    found = {a: env.action_space(a) for a in env.possible_agents} if hasattr(env, "possible_agents") else {None: env.action_space}
    for k, space in enumerate(found.values()):
        space.seed(100 + k)
    return found


def _play(env: Any, policy: Policy) -> list[Results]:
    """Play until every member has ended once; each member's results. Asserts every step's
    observations are in their spaces, rewards finite, and the ending a truncation at TICKS."""
    spaces = _spaces(env)
    obs, _ = env.reset(seed=1)
    m = getattr(env, "num_envs", 1)
    for step in range(1, TICKS + 1):
        if None in spaces:
            obs, reward, term, trunc, _ = env.step(policy(spaces[None]))
            observations, rewards = {None: obs}, {None: reward}
        else:
            obs, rewards, terms, truncs, _ = env.step({a: policy(s) for a, s in spaces.items()})
            observations, term, trunc = obs, terms[env.possible_agents[0]], truncs[env.possible_agents[0]]
            assert all(np.array_equal(t, term) and np.array_equal(u, trunc) for t, u in zip(terms.values(), truncs.values(), strict=True))
        for key, o in observations.items():
            space = env.observation_space if key is None else env.observation_space(key)
            assert space.contains(o), (step, key)
        assert all(np.isfinite(r).all() for r in rewards.values())
        assert not np.any(term) and np.all(trunc) == (step == TICKS) and np.any(trunc) == (step == TICKS)
    results = env.results if isinstance(env.results, list) else [env.results]
    assert len(results) == m and all(r is not None for r in results)
    env.close()
    return results


def test_every_environment_class_is_played_here() -> None:
    classes = {obj for name in fctl.envs.__all__ if inspect.isclass(obj := getattr(fctl.envs, name)) and hasattr(obj, "step")}
    assert classes == set(ENVS)


@pytest.mark.parametrize("cls", list(ENVS), ids=lambda c: c.__name__)
def test_random_play_runs_to_truncation(write_mission, cls: type) -> None:
    write_mission(FIELD, "strip.yaml")
    for res in _play(ENVS[cls](write_mission(MISSION, "strip.mission")), _random):
        assert res.summary["complete"] is True and res.summary["out_of_bounds"] >= 1


@pytest.mark.parametrize("cls", list(ENVS), ids=lambda c: c.__name__)
def test_followers_backing_out_of_the_world_at_full_speed(write_mission, cls: type) -> None:
    write_mission(FIELD, "strip.yaml")
    backers = {3} if cls in (FormationEnv, FormationVectorEnv) else {2, 3}
    for res in _play(ENVS[cls](write_mission(MISSION, "strip.mission")), _backing):
        gone = {e["robot"] for e in res.events if e["kind"] == "out_of_bounds"}
        assert backers <= gone
        # Leaving the world is not a collision.
        assert not [e for e in res.events if e["kind"] == "collision"]
        # Backing at full speed: robot 3 is at v = -v_max once the acceleration limit allows.
        assert res.v[-2, 2] == -0.5

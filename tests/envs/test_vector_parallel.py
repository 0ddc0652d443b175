"""``FormationVectorParallelEnv``: member k is ``FormationParallelEnv`` seeded s + k, value for
value, with the batched layout and the autoreset of ``FormationVectorEnv``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from gymnasium.vector import AutoresetMode  # noqa: E402
from vector_support import SHORT, same  # noqa: E402

from fctl.envs import FormationParallelEnv, FormationVectorParallelEnv  # noqa: E402
from fctl.errors import ParameterError  # noqa: E402

M = 3


def _member(values: dict[str, Any], k: int) -> dict[str, Any]:
    """Member k's slice of a per-agent dict of batched values (info dicts: each key's value)."""
    out: dict[str, Any] = {}
    for agent, v in values.items():
        if isinstance(v, dict):
            out[agent] = {key: (a[k].item() if a.dtype != object and a.ndim == 1 else a[k]) for key, a in v.items() if not key.startswith("_")}
        else:
            out[agent] = v[k].item() if v.ndim == 1 else v[k]
    return out


def test_each_member_is_a_parallel_env_value_for_value(serial_mission: Path) -> None:
    batched = FormationVectorParallelEnv(serial_mission, num_envs=M, config=SHORT)
    singles = [FormationParallelEnv(serial_mission, config=SHORT) for _ in range(M)]
    obs, infos = batched.reset(seed=30)
    assert batched.possible_agents == batched.agents == singles[0].possible_agents == ["robot_2", "robot_3"]
    for k, env in enumerate(singles):
        o, i = env.reset(seed=30 + k)
        assert same(_member(obs, k), o) and same(_member(infos, k), i)
    rng = np.random.default_rng(1)
    for step in range(7):  # one whole episode of every member
        actions = {a: rng.uniform(-0.6, 0.6, (M, 2)) for a in batched.agents}
        got = batched.step(actions)
        for k, env in enumerate(singles):
            want = env.step({a: act[k] for a, act in actions.items()})
            for g, w in zip(got, want, strict=True):
                assert same(_member(g, k), w), (step, k)
    assert not any(env.agents for env in singles) and batched.agents == batched.possible_agents
    for k, env in enumerate(singles):
        assert batched.results[k] is not None and batched.results[k].poses.tobytes() == env.results.poses.tobytes()
    # NEXT_STEP: the next step resets every member, as each parallel env's next reset() would.
    obs, rewards, term, trunc, infos = batched.step({})
    for k, env in enumerate(singles):
        assert same(_member(obs, k), env.reset()[0])
    assert all(r.tolist() == [0.0] * M for r in rewards.values())
    assert not any(t.any() for t in (*term.values(), *trunc.values()))
    batched.close()


def test_spaces_shapes_and_dtypes(serial_mission: Path) -> None:
    env = FormationVectorParallelEnv(serial_mission, num_envs=4, config=SHORT, autoreset_mode="SameStep")
    single = FormationParallelEnv(serial_mission, config=SHORT)
    assert env.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    for a in env.possible_agents:
        assert env.single_observation_space(a) == single.observation_space(a)
        assert env.single_action_space(a) == single.action_space(a)
        assert env.observation_space(a).shape == (4, len(single.columns))
        assert env.action_space(a).shape == (4, 2) and env.action_space(a) is env.action_space(a)
    obs, infos = env.reset(seed=0)
    for step in range(8):
        obs, rewards, term, trunc, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
        for a in env.agents:
            assert obs[a] in env.observation_space(a) and rewards[a].dtype == np.float64
            assert term[a].shape == trunc[a].shape == (4,) and trunc[a].dtype == np.bool_
        # SAME_STEP: the ending step flags truncation and hands the final observation in infos.
        assert bool(trunc["robot_2"].all()) is (step == 6)
        assert ("final_obs" in infos["robot_2"]) is (step == 6)
    env.close()


def test_bad_actions_are_parameter_errors(serial_mission: Path) -> None:
    env = FormationVectorParallelEnv(serial_mission, num_envs=2)
    env.reset(seed=0)
    with pytest.raises(ParameterError, match="robot_9"):
        env.step({"robot_9": np.zeros((2, 2))})
    with pytest.raises(ParameterError, match=r"actions\['robot_2'\].*shape \(2, 2\)"):
        env.step({"robot_2": np.zeros((3, 2))})
    env.close()

"""``FormationVectorParallelEnv``: M copies of ``FormationParallelEnv``, every follower an agent.

    from fctl.envs import FormationVectorParallelEnv
    envs = FormationVectorParallelEnv("missions/paper/fig7_switching.mission", num_envs=64)
    observations, infos = envs.reset(seed=0)      # {"robot_2": (64, columns), ...}
    for _ in range(1000):
        actions = {agent: policy(observations[agent]) for agent in envs.agents}   # (64, 2) each
        observations, rewards, terminations, truncations, infos = envs.step(actions)

PettingZoo has no vector API, so this one is a PettingZoo parallel env whose every value carries
the members first, stepped as Gymnasium's ``VectorEnv`` is (hence the name; not a
``pettingzoo.ParallelEnv`` subclass, whose values are one member's):

- ``possible_agents`` and ``agents`` are the followers, ``"robot_2"`` ... ``"robot_N"``, and
  ``agents`` never shrinks: members end and restart on their own, as a VectorEnv's do.
- ``observations[agent]`` is (M, columns) float32, ``actions[agent]`` (M, act_dim); an agent
  left out of ``actions`` runs the automaton in every member. ``rewards[agent]`` is (M,)
  float64, ``terminations[agent]`` and ``truncations[agent]`` (M,) bool (a member ends for all
  its agents at once, as in ``FormationParallelEnv``); ``infos[agent]`` is a Gymnasium vector
  info dict (one array per key, with its ``_key`` mask).
- ``observation_space(agent)`` / ``action_space(agent)`` are the batched boxes,
  ``single_observation_space(agent)`` / ``single_action_space(agent)`` one member's.
- Autoreset as ``FormationVectorEnv``'s (``metadata["autoreset_mode"]``, NEXT_STEP by default).

Member k of it is ``FormationParallelEnv`` with member k's overrides and seed, bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from fctl.envs.batch import BatchViews, EpisodeBatch, batched_actions, reset_mask
from fctl.envs.config import EnvConfig
from fctl.envs.episode import Source, check_render_mode
from fctl.envs.parallel import AgentID, agent_name
from fctl.errors import ParameterError

Batched = dict[AgentID, np.ndarray]


class FormationVectorParallelEnv(BatchViews):
    """M members, every follower of each an agent acting on its own sensor readings."""

    metadata: dict[str, Any] = {"render_modes": [], "name": "fctl_formation_vector_v0", "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        mission: Source,
        num_envs: int | None = None,
        overrides: Mapping[str, str] | Sequence[Mapping[str, str]] | None = None,
        config: EnvConfig | None = None,
        *,
        seeds: Sequence[int] | None = None,
        keep_results: bool = True,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
    ) -> None:
        """Arguments as ``FormationVectorEnv``'s (no ``robot``: every follower learns)."""
        check_render_mode(render_mode)
        self.render_mode = None
        self._batch = EpisodeBatch(mission, num_envs, None, overrides, seeds, config, keep_results, autoreset_mode)
        self.num_envs = self._batch.m
        self.metadata = {**type(self).metadata, "autoreset_mode": self._batch.autoreset_mode}
        self._robots = {agent_name(int(i) + 1): int(i) for i in self._batch.learners}
        self.possible_agents: list[AgentID] = list(self._robots)
        self.agents: list[AgentID] = []
        low, high = self._batch.observation_bounds()
        self._single_obs = {a: spaces.Box(low, high, dtype=np.float32) for a in self.possible_agents}
        self._single_act = {a: spaces.Box(*self._batch.action_bounds(i), dtype=np.float64) for a, i in self._robots.items()}
        # Built once: a seeded space must stay the same object (as PettingZoo requires).
        self._obs = {a: batch_space(s, self.num_envs) for a, s in self._single_obs.items()}
        self._act = {a: batch_space(s, self.num_envs) for a, s in self._single_act.items()}

    def observation_space(self, agent: AgentID) -> spaces.Box:
        return self._obs[agent]  # type: ignore[return-value]

    def action_space(self, agent: AgentID) -> spaces.Box:
        return self._act[agent]  # type: ignore[return-value]

    def single_observation_space(self, agent: AgentID) -> spaces.Box:
        return self._single_obs[agent]

    def single_action_space(self, agent: AgentID) -> spaces.Box:
        return self._single_act[agent]

    def reset(
        self, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Batched, dict[AgentID, dict[str, Any]]]:
        """Reset the members, seeded as ``FormationVectorEnv.reset`` seeds them."""
        mask = reset_mask(options, self.num_envs)
        rows = self._batch.reset(seed, mask)
        self.agents = list(self.possible_agents)
        return (
            {a: rows[:, i] for a, i in self._robots.items()},
            {a: self._batch.infos(i, members=mask) for a, i in self._robots.items()},
        )

    def step(self, actions: Mapping[AgentID, Any]) -> tuple[Batched, Batched, Batched, Batched, dict[AgentID, dict[str, Any]]]:
        unknown = sorted(set(actions) - set(self.agents))
        if unknown:
            raise ParameterError("actions", f"no live agent {unknown[0]!r}: the agents are {self.agents}")
        columns = {
            self._robots[a]: batched_actions(act, self.num_envs, self._single_act[a].shape[0], f"actions[{a!r}]")
            for a, act in actions.items()
        }
        out = self._batch.step(columns)
        return (
            {a: out.rows[:, i] for a, i in self._robots.items()},
            {a: out.reward[:, i].copy() for a, i in self._robots.items()},
            {a: out.terminated.copy() for a in self.agents},
            {a: out.truncated.copy() for a in self.agents},
            {a: self._batch.infos(i, out) for a, i in self._robots.items()},
        )

    def render(self) -> None:
        return None

    def close(self) -> None:
        self._batch.close()

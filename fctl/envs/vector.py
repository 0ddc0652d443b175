"""``FormationVectorEnv``: M copies of ``FormationEnv`` as one Gymnasium ``VectorEnv``.

    from fctl.envs import FormationVectorEnv
    envs = FormationVectorEnv("missions/paper/fig5_serial.mission", num_envs=16, robot=2)
    obs, infos = envs.reset(seed=0)             # (16, columns); member k runs seed 0 + k
    for _ in range(1000):
        obs, rewards, terminated, truncated, infos = envs.step(policy(obs))   # actions (16, 2)

Member k is ``FormationEnv(mission, robot)`` with member k's overrides and seed: the same
observation, action, reward and seeding, bit for bit. Members that end are reset by Gymnasium's
autoreset rule (``metadata["autoreset_mode"]``, NEXT_STEP unless asked otherwise): the step after
a member's ending resets it, ignores its action, and hands out its first observation with reward
0 and both flags False. ``infos`` is Gymnasium's vector dict: one array per key, M first, each
with its ``_key`` mask.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from fctl.envs.batch import BatchViews, EpisodeBatch, batched_actions, reset_mask
from fctl.envs.config import EnvConfig
from fctl.envs.episode import Source, check_render_mode, check_robot


class FormationVectorEnv(BatchViews, VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """M members, each one follower learning while the rest of its team flies the automaton."""

    metadata: dict[str, Any] = {"render_modes": [], "name": "fctl_formation_v0", "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        mission: Source,
        num_envs: int | None = None,
        robot: int = 2,
        overrides: Mapping[str, str] | Sequence[Mapping[str, str]] | None = None,
        config: EnvConfig | None = None,
        *,
        seeds: Sequence[int] | None = None,
        keep_results: bool = True,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
    ) -> None:
        """``overrides``: one mapping for every member, or a list of M; ``seeds``: each
        member's seed (default: the mission's seed + k for member k). ``num_envs`` may be left
        out when a list gives M."""
        check_render_mode(render_mode)
        self.render_mode = None
        self.robot = check_robot(robot)
        self._batch = EpisodeBatch(mission, num_envs, [self.robot - 1], overrides, seeds, config, keep_results, autoreset_mode)
        self.num_envs = self._batch.m
        self.metadata = {**type(self).metadata, "autoreset_mode": self._batch.autoreset_mode}
        self.single_observation_space = spaces.Box(*self._batch.observation_bounds(), dtype=np.float32)
        # float64, as FormationEnv's: a proposal passed as the action is the command bit for bit.
        self.single_action_space = spaces.Box(*self._batch.action_bounds(self.robot - 1), dtype=np.float64)
        self._width = int(self.single_action_space.shape[0])
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the members: ``seed`` s seeds member k with s + k (a list: one each; None: the
        members' own seeds first, then their generators' draws); ``options={"reset_mask":
        mask}`` resets only the members in the (M,) bool mask."""
        mask = reset_mask(options, self.num_envs)
        super().reset(seed=seed if isinstance(seed, int) else None)
        rows = self._batch.reset(seed, mask)
        i = self.robot - 1
        return rows[:, i], self._batch.infos(i, members=mask)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        i = self.robot - 1
        array = batched_actions(actions, self.num_envs, self._width, "actions")
        out = self._batch.step({i: array})
        return out.rows[:, i], out.reward[:, i].copy(), out.terminated, out.truncated, self._batch.infos(i, out)

    def render(self) -> None:
        return None

    def close_extras(self, **kwargs: Any) -> None:
        self._batch.close()


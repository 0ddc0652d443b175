"""``EpisodeBatch``: M episodes stepped together, with Gymnasium's autoreset rules.

Both batched environments (``FormationVectorEnv``, ``FormationVectorParallelEnv``) are thin
adapters over it, as the single environments are over ``Episode``; it knows nothing of their
APIs. A member is exactly one ``Episode`` with the seeding of ``FormationEnv``: a member given
seed s runs ``fctl run --seed s`` of its mission, and a sequence of unseeded resets replays from
its own generator, seeded from the member's seed.

The M episodes advance through one method, ``EpisodeBatch._step_all``: the seam where a batched
kernel tick replaces today's loop over the members (see its docstring for the contract).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from fctl.engine.backend import release_scenes
from fctl.engine.results import Results
from fctl.envs.config import EnvConfig
from fctl.envs.episode import Episode, Source, action_box
from fctl.envs.layout import Column, bounds
from fctl.envs.lockstep import Lockstep
from fctl.errors import FctlError, ParameterError
from fctl.scenario.spec import Scenario
from fctl.seeds import check_seed

Actions = Mapping[int, np.ndarray]  # a driven robot (0-based) -> its (M, width) actions


@dataclass
class BatchStep:
    """What one batched step hands out, member by member (M first on every array)."""

    rows: np.ndarray  # (M, N, columns) float32: every robot's observation row
    reward: np.ndarray  # (M, N) float64
    terminated: np.ndarray  # (M,) bool
    truncated: np.ndarray  # (M,) bool
    # SAME_STEP only, for the members that ended and were reset in this step (else None):
    # the rows they ended on, and each learning robot's info there.
    final_rows: list[np.ndarray | None]
    final_infos: list[dict[int, dict[str, Any]] | None]


def member_count(num_envs: int | None, *lists: Sequence[Any] | None) -> int:
    """M: ``num_envs``, or the length of the per-member lists, which must agree."""
    lengths = {len(x) for x in lists if x is not None}
    if num_envs is not None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ParameterError("num_envs", f"must be a whole number >= 1, got {num_envs!r}")
        lengths.add(int(num_envs))
    if len(lengths) > 1:
        raise ParameterError("num_envs", f"num_envs and the per-member lists disagree on the number of members: {sorted(lengths)}")
    return lengths.pop() if lengths else 1


class EpisodeBatch:
    """M episodes of a mission (or of M variants of it), robots in ``learners`` driven."""

    def __init__(
        self,
        mission: Source,
        num_envs: int | None,
        learners: Sequence[int] | None,
        overrides: Mapping[str, str] | Sequence[Mapping[str, str]] | None,
        seeds: Sequence[int] | None,
        config: EnvConfig | None,
        keep_results: bool,
        autoreset_mode: AutoresetMode | str,
    ) -> None:
        per_member: list[Mapping[str, str] | None] | None = (
            None if overrides is None or isinstance(overrides, Mapping) else list(overrides)
        )
        if seeds is not None and (isinstance(seeds, (str, bytes, Mapping)) or not isinstance(seeds, Sequence)):
            raise ParameterError("seeds", f"give one seed per member (a list), got {seeds!r}")
        m = self.m = member_count(num_envs, per_member, seeds)
        variants = per_member if per_member is not None else [overrides if isinstance(overrides, Mapping) else None] * m
        self.episodes = [Episode(mission, learners, o, config, keep_results) for o in variants]
        # The members that build the same kinematic PyBullet scene at the same start poses build
        # it once, in one client (a connect is ~11 ms and 30 MB each, at every autoreset): each
        # writes its own poses into the bodies before it casts (fctl.sim.backend.SharedScene).
        self._scenes: dict[object, object] = {}
        for ep in self.episodes:
            ep.share_scenes(self._scenes)
        first = self.episodes[0]
        for k, ep in enumerate(self.episodes[1:], start=1):
            if [c.name for c in ep.columns] != [c.name for c in first.columns] or ep.learners.tolist() != first.learners.tolist():
                raise ParameterError(
                    "overrides",
                    f"member {k} observes other columns or has other learning robots than member 0: "
                    "every member needs the same team and observation layout",
                )
        self.columns: list[Column] = first.columns
        self.learners = first.learners
        # Member k's own seed: the one given, else its mission's seed + k, the rule reset(seed=s)
        # follows (s + k), so member 0 is the mission's run and copies draw different noise.
        own = [check_seed(s, f"seeds[{k}]") for k, s in enumerate(seeds)] if seeds is not None else None
        self.seeds = own if own is not None else [check_seed(ep.mission_seed + k, "seed") for k, ep in enumerate(self.episodes)]
        self._rngs = [np.random.default_rng(s) for s in self.seeds]
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            modes = [a.value for a in AutoresetMode]
            raise ParameterError("autoreset_mode", f"must be one of {modes}, got {autoreset_mode!r}") from None
        # Members that ended on the last step: NEXT_STEP resets them on the next one.
        self.pending = np.zeros(m, dtype=bool)
        self.started = False
        self.finished: list[Results | None] = [None] * m
        # The members' episodes stepped as one stacked tick (fctl.envs.lockstep) while they run
        # in lockstep; ``tick`` says which tick stepped them last ("stacked" or "each (why)").
        self._lockstep: Lockstep | None = None
        self.tick = "each (not stepped yet)"

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """One member's observation box: the envelope of the members' (an override such as an
        obstacle sensor's range changes a column's bound, not the layout)."""
        boxes = [bounds(ep.columns) for ep in self.episodes]
        return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)

    def action_bounds(self, robot: int) -> tuple[np.ndarray, np.ndarray]:
        """Robot ``robot``'s (0-based) action box, the envelope of its limits in the members
        (each member saturates by its own robot's limits, as the automaton's commands are)."""
        boxes = [action_box(ep.scenario.robot_profiles()[robot]) for ep in self.episodes]
        if len({b[0].shape for b in boxes}) > 1:
            raise ParameterError("overrides", f"robot {robot + 1} has a holonomic drive in some members only: its actions differ in size")
        return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)

    # -- resets -----------------------------------------------------------------------------
    def member_seeds(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        """Per-member seeds of ``reset(seed=...)``: None, s (member k gets s + k) or a list."""
        if seed is None:
            return [None] * self.m
        if isinstance(seed, Sequence) and not isinstance(seed, (str, bytes)):
            if len(seed) != self.m:
                raise ParameterError("seed", f"give {self.m} seeds (one per member), got {len(seed)}")
            return [None if s is None else check_seed(s, f"seed[{k}]") for k, s in enumerate(seed)]
        base = check_seed(seed)
        return [check_seed(base + k, f"seed + {k}") for k in range(self.m)]

    def reset(self, seed: int | Sequence[int | None] | None, mask: np.ndarray | None) -> np.ndarray:
        """Reset the members in ``mask`` (all when None); every member's rows, (M, N, columns)."""
        seeds = self.member_seeds(seed)
        if mask is None:
            mask = np.ones(self.m, dtype=bool)
        elif not self.started:
            raise FctlError("reset every member first: reset_mask applies once the members have started")
        for k in np.flatnonzero(mask):
            self.reset_member(int(k), seeds[k])
        self.pending[mask] = False
        self.started = True
        lockstep = self._lockstep
        held = lockstep.holding() if lockstep is not None else np.zeros(self.m, dtype=bool)
        # A member still in the stacked group is where the group's last step left it.
        return np.stack([lockstep.rows[k] if lockstep is not None and held[k] else ep.observation_rows() for k, ep in enumerate(self.episodes)])

    def reset_member(self, k: int, seed: int | None) -> np.ndarray:
        """Start member k's next episode, seeded as ``FormationEnv.reset`` seeds."""
        ep = self.episodes[k]
        if self._lockstep is not None and self._lockstep.held[k]:
            self._lockstep.leave(k)
        if seed is not None:
            self._rngs[k] = np.random.default_rng(seed)
        elif ep.episodes == 0:
            seed = self.seeds[k]
        return ep.reset(ep.seed_for(seed, self._rngs[k]))

    # -- steps ------------------------------------------------------------------------------
    def step(self, actions: Actions) -> BatchStep:
        """One step of every member, under the autoreset mode; ``actions`` maps a driven robot
        (0-based) to its (M, width) actions, one row per member (robots left out run the
        automaton)."""
        if not self.started:
            raise FctlError("no episode is running: call reset() first")
        m, n, c = self.m, self.episodes[0].n, len(self.columns)
        mode = self.autoreset_mode
        if mode is AutoresetMode.DISABLED and self.pending.any():
            raise FctlError(
                f"members {np.flatnonzero(self.pending).tolist()} have ended: reset them first "
                "(reset(options={'reset_mask': ...}))"
            )
        stepping = ~self.pending if mode is AutoresetMode.NEXT_STEP else np.ones(m, dtype=bool)
        out = BatchStep(
            rows=np.empty((m, n, c), dtype=np.float32),
            reward=np.zeros((m, n)),
            terminated=np.zeros(m, dtype=bool),
            truncated=np.zeros(m, dtype=bool),
            final_rows=[None] * m,
            final_infos=[None] * m,
        )
        self._step_all(actions, stepping, out)
        done = out.terminated | out.truncated
        for k in np.flatnonzero(done):
            self.finished[k] = self.episodes[k].results
        # NEXT_STEP: the step after an ending is a reset, reward 0, not ended.
        for k in np.flatnonzero(~stepping):
            out.rows[k] = self.reset_member(int(k), None)
        if mode is AutoresetMode.SAME_STEP:
            for k in np.flatnonzero(done):
                out.final_rows[k] = out.rows[k].copy()
                out.final_infos[k] = {int(i): self.episodes[k].info(int(i)) for i in self.learners}
                out.rows[k] = self.reset_member(int(k), None)
            done[:] = False
        self.pending = done
        return out

    def _step_all(self, actions: Actions, stepping: np.ndarray, out: BatchStep) -> None:
        """Advance the members in ``stepping`` ((M,) bool) one control tick each, into ``out``.

        Members that started an episode together step as ONE stacked tick of the engine while
        the group can be stacked (``fctl.envs.lockstep``; ``stackable``: what the members'
        missions allow); the others, or all when it cannot, one after another, each through
        its ``Episode.step``. Either way each member's numbers are those of its episode
        stepped alone; an ending member's ``Episode`` holds its ``results``.
        """
        lockstep = self._stack(stepping)
        held = lockstep.holding() if lockstep is not None else np.zeros(self.m, dtype=bool)
        if lockstep is not None:
            if (held & ~stepping).any():  # cannot happen: a member leaves when it ends
                raise FctlError(f"members {np.flatnonzero(held & ~stepping).tolist()} of the stacked group did not step")
            live = np.flatnonzero(held)
            scored = lockstep.step(actions, live)
            out.rows[live], out.reward[live], out.terminated[live], out.truncated[live] = scored
        for k in np.flatnonzero(stepping & ~held):
            ep = self.episodes[int(k)]
            out.rows[k], out.reward[k], out.terminated[k], out.truncated[k] = ep.step({i: a[k] for i, a in actions.items()})

    def _stack(self, stepping: np.ndarray) -> Lockstep | None:
        """The stacked group of the members in lockstep, formed when all start an episode."""
        lockstep = self._lockstep
        if lockstep is not None and not lockstep.holding().any():
            self._lockstep = lockstep = None
        if lockstep is None and stepping.all() and self.m > 1 and all(ep.steps == 0 for ep in self.episodes):
            lockstep = self._form()
        return lockstep

    def _form(self) -> Lockstep | None:
        from fctl.engine.stacked import stackable

        if self.episodes[0].config.terminate_on_collision:
            self.tick = "each (terminate_on_collision: members may end apart)"
            return None
        why = stackable([ep.sim for ep in self.episodes])
        if why is not None:
            self.tick = f"each ({why})"
            return None
        self.tick = "stacked"
        self._lockstep = Lockstep(self.episodes)
        return self._lockstep

    def infos(self, robot: int, step: BatchStep | None = None, members: np.ndarray | None = None) -> dict[str, Any]:
        """Robot ``robot``'s (0-based) info in every member (or those in the ``members`` mask),
        as a Gymnasium vector info dict; with ``step`` (SAME_STEP), ``final_obs`` and
        ``final_info`` of the members that ended in it."""
        want = np.ones(self.m, dtype=bool) if members is None else members
        lockstep = self._lockstep
        held = want & lockstep.holding() if lockstep is not None else np.zeros(self.m, dtype=bool)
        rest = want & ~held  # the members stepped one by one: their infos are their episodes'
        out = vector_info([ep.info(robot) if rest[k] else None for k, ep in enumerate(self.episodes)]) if rest.any() else {}
        if lockstep is not None and held.any():
            fill_info(out, lockstep.infos(robot, np.flatnonzero(held)), held)
        if step is None or not any(f is not None for f in step.final_infos):
            return out
        ended = np.array([f is not None for f in step.final_infos])
        final_obs = np.full(self.m, None, dtype=object)
        for k in np.flatnonzero(ended):
            final_obs[k] = step.final_rows[k][robot]  # type: ignore[index]
        out["final_obs"], out["_final_obs"] = final_obs, ended
        out["final_info"] = vector_info([f[robot] if f is not None else None for f in step.final_infos])
        out["_final_info"] = ended.copy()
        return out

    def close(self) -> None:
        """End the running episodes; their results (complete: false) become each member's last."""
        if self._lockstep is not None:
            for k in self._lockstep.close():  # the tick records each member's last tick, as alone
                self.finished[k] = self.episodes[k].results
            self._lockstep = None
        for k, ep in enumerate(self.episodes):
            if not ep.over:
                ep.close()
                self.finished[k] = ep.results
        release_scenes(self._scenes)  # the clients kept for the members' next episodes


class BatchViews:
    """What both batched environments show of their members: the observation's column names,
    each member's scenario and its last finished episode's results."""

    _batch: EpisodeBatch

    @property
    def columns(self) -> list[str]:
        """Names of the observation's columns, in order."""
        return [c.name for c in self._batch.columns]

    @property
    def scenarios(self) -> list[Scenario]:
        """Each member's scenario (its ``seed`` is the current episode's)."""
        return [ep.sim.scenario for ep in self._batch.episodes]

    @property
    def results(self) -> list[Results | None]:
        """Each member's last finished episode as fctl ``Results`` (None before its first end)."""
        return list(self._batch.finished)

    @property
    def tick(self) -> str:
        """How the last step advanced the members: ``"stacked"`` (one engine tick over every
        member's robots) or ``"each (why not)"`` (one member after another)."""
        return self._batch.tick


def batched_actions(actions: Any, m: int, width: int, what: str) -> np.ndarray:
    """Actions as an (M, width) array; a wrong shape is a ``ParameterError`` naming ``what``."""
    array = np.asarray(actions)
    if array.shape != (m, width):
        raise ParameterError(what, f"give an array of shape ({m}, {width}) (one row per member), got shape {array.shape}")
    return array


def reset_mask(options: dict[str, Any] | None, m: int) -> np.ndarray | None:
    """``options["reset_mask"]``: an (M,) bool array with at least one True, as Gymnasium's."""
    if not options or "reset_mask" not in options:
        return None
    mask = options["reset_mask"]
    if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (m,) or not mask.any():
        raise ParameterError("reset_mask", f"give a numpy bool array of shape ({m},) with at least one True, got {mask!r}")
    return mask


def vector_info(members: Sequence[Mapping[str, Any] | None]) -> dict[str, Any]:
    """Per-member dicts as one dict of arrays, each key with its ``_key`` mask of the members
    that have it (None: a member without an info), in Gymnasium's vector layout."""
    m = len(members)
    out: dict[str, Any] = {}
    for k, info in enumerate(members):
        for key, value in (info or {}).items():
            if key not in out:
                out[key], out[f"_{key}"] = _slots(value, m), np.zeros(m, dtype=np.bool_)
            out[key][k] = value
            out[f"_{key}"][k] = True
    return out


def fill_info(out: dict[str, Any], columns: Mapping[str, np.ndarray], members: np.ndarray) -> None:
    """Add each key's values of the members in the ``members`` mask (``columns``: one array
    per key, those members first) to a vector info dict, as ``vector_info`` lays them out."""
    m = len(members)
    for key, column in columns.items():
        if key not in out:
            blank = np.full(m, None, dtype=object) if column.dtype == object else np.zeros((m, *column.shape[1:]), dtype=column.dtype)
            out[key], out[f"_{key}"] = blank, np.zeros(m, dtype=np.bool_)
        out[key][members] = column
        out[f"_{key}"][members] = True


def _slots(value: Any, m: int) -> np.ndarray:
    """An array for M members' values of one key: numbers and arrays keep their dtype, the
    rest (text) goes into an object array."""
    if type(value) in (int, float, bool) or isinstance(value, np.number):
        return np.zeros(m, dtype=type(value))
    if isinstance(value, np.ndarray):
        return np.zeros((m, *value.shape), dtype=value.dtype)
    return np.full(m, None, dtype=object)

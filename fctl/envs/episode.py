"""One episode of a mission for learning robots: the ``Simulation``, observations and rewards.

Both environments are thin adapters over ``Episode``; it knows nothing of Gymnasium or
PettingZoo. A step commands the learning robots (the others stay on the automaton), advances one
control tick and scores the tick it arrives at:

    reward_i = -(error_weight * error_i + collision_penalty * collisions_i + effort_weight * effort_i)

``error_i`` is robot i's position error to its active set-point at the new tick, ``collisions_i``
the contacts that started there (fctl's own footprint geometry, ``fctl.engine.safety``), ``effort_i``
the normalised size of the command it applied during the step.

Collisions are checked here at every tick, on the poses the step arrived at, so the penalty lands
on the step that caused it: the engine's own check runs when a tick is commanded, one tick later.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fctl.engine.backend import release_scenes
from fctl.engine.commands import command_pair, real_array
from fctl.engine.observation import GroundTruth, Observation, ObstacleScan, TargetMeasurement
from fctl.engine.results import Results
from fctl.engine.safety import SafetyMonitor, check_members, held_contacts
from fctl.engine.simulation import Simulation
from fctl.envs.config import EnvConfig
from fctl.envs.layout import Column, encode, observation_columns
from fctl.envs.recording import EpisodeRecorder
from fctl.errors import FctlError, ParameterError
from fctl.geometry import FloatArray
from fctl.registry.drives import get_drive
from fctl.results.measures import position_error
from fctl.scenario.spec import Scenario
from fctl.seeds import check_seed

Source = Scenario | str | os.PathLike[str]
SEED_BOUND = 2**31 - 1  # episode seeds drawn by the environment's generator lie in [0, SEED_BOUND)


def load_scenario(source: Source, overrides: Mapping[str, str] | None) -> Scenario:
    """A scenario as given, or compiled from a mission file with ``--set``-style overrides."""
    if isinstance(source, Scenario):
        if overrides:
            raise ParameterError("overrides", "apply to a mission file; change a Scenario with dataclasses.replace")
        return source
    if isinstance(source, (str, os.PathLike)):
        from fctl.dsl import compile_mission

        return compile_mission(Path(source), dict(overrides or {})).scenario
    raise ParameterError("mission", f"give a mission file path or a fctl Scenario, got {type(source).__name__}")


class Episode:
    """A mission run one control tick at a time, for the robots in ``learners`` (0-based;
    None: every follower)."""

    def __init__(
        self,
        source: Source,
        learners: Sequence[int] | None,
        overrides: Mapping[str, str] | None = None,
        config: EnvConfig | None = None,
        keep_results: bool = True,
    ) -> None:
        self.scenario = load_scenario(source, overrides)
        self.config = config if config is not None else EnvConfig()
        n = self.n = self.scenario.team.size
        followers = [i for i, t in enumerate(self.scenario.team.targets) if t >= 0]
        if not followers:
            raise ParameterError("mission", "has no follower robots to learn: a team needs at least two robots")
        if learners is None:
            learners = followers
        for i in learners:
            if i not in followers:
                raise ParameterError("robot", f"robot {i + 1} is not a follower: choose from {[f + 1 for f in followers]}")
        self.learners = np.array(sorted(learners), dtype=np.int64)
        if self.config.neighbours > n - 1:
            raise ParameterError(
                "neighbours",
                f"{self.config.neighbours} slots for a team of {n}: a robot sees at most the N - 1 = {n - 1} others",
            )
        self.mission_seed = int(self.scenario.seed)
        self.columns: list[Column] = observation_columns(self.scenario, self.config)
        self.recorder = EpisodeRecorder(n, keep_results)
        # Which robots' drives move sideways: their actions are (v, omega, vy).
        self.lateral = np.array([get_drive(p.drive).holonomic for p in self.scenario.robot_profiles()])
        self.sim = Simulation(
            self.scenario,
            # The recorder keeps the arrays (its rows are the run's own recorder's), so that a
            # stacked batch can record its members' ticks for them (fctl.envs.recording).
            observers=[self.recorder],
            keep_arrays=False,
            # Only ask for the neighbour list when observed: it costs O(N^2) per sample.
            observe_neighbours=True if self.config.neighbours else None,
        )
        # Each reset builds the world again: into the client the last episode emptied, not a
        # new one (fctl.sim.backend.SpareClients; a batch hands its members one registry).
        self.scenes: dict[object, object] = {}
        self.sim.share_scenes(self.scenes)
        ticks = int(round(self.scenario.duration * self.scenario.timing.control_rate))
        self.max_ticks = min(ticks, self.config.max_ticks) if self.config.max_ticks is not None else ticks
        self.episodes = 0
        self.steps = 0
        self.over = True
        self.results: Results | None = None
        self.obs: Observation | None = None

    # -- the episode ------------------------------------------------------------------------
    def seed_for(self, seed: int | None, rng: np.random.Generator) -> int:
        """The episode's seed: the one given; else the mission's own for the first episode (so
        it is the mission's run); else the next draw from the environment's generator."""
        if seed is not None:
            return check_seed(seed)
        if self.episodes == 0:
            return self.mission_seed
        return int(rng.integers(0, SEED_BOUND))

    def reset(self, seed: int) -> np.ndarray:
        """Start an episode with this seed; the observation rows of every robot."""
        self.results = None
        self.obs = self.sim.reset(seed=seed)
        self.episodes += 1
        self.steps = 0
        self.over = False
        sc = self.scenario
        # A mixed team's robots collide with their own footprints.
        radius = np.array([float(p.radius) for p in sc.robot_profiles()]) if sc.mixed else float(sc.robot.radius)
        self.safety = SafetyMonitor(sc.world, radius, self.n)
        # Contacts at the start are nobody's doing: register them without a penalty.
        self.safety.check(self.obs.t, self.obs.truth.poses, lambda record: None)
        self.contacts = Contacts([self])
        self.error = tracking_error(self.obs, self.config)
        self.collisions = np.zeros(self.n, dtype=np.int64)
        return self.observation_rows()

    def step(self, actions: Mapping[int, Any]) -> tuple[np.ndarray, FloatArray, bool, bool]:
        """Command robots (0-based index -> (v, omega), or (v, omega, vy) for a robot of a
        holonomic drive); rows, rewards (N,), terminated, truncated."""
        return self.score(self.sim.step(self.commands(actions)))

    def commands(self, actions: Mapping[int, Any]) -> dict[int, tuple[float, ...]]:
        """The actions (0-based robot -> action) as ``Simulation.step``'s commands (robot ids)."""
        if self.over:
            raise FctlError("no episode is running (not started, or over): call reset()")
        return {int(i) + 1: _command(i, a, bool(self.lateral[int(i)])) for i, a in actions.items()}

    def score(self, obs: Observation) -> tuple[np.ndarray, FloatArray, bool, bool]:
        """The step this episode's simulation made alone, arriving at ``obs``: rows, rewards,
        terminated, truncated, as ``step`` returns."""
        hits = self._collisions(obs)
        self.adopt(obs, self.steps + 1, tracking_error(obs, self.config), hits)
        rec = self.recorder
        reward = step_reward(self.config, self.error, hits, effort(self.scenario, self.lateral, rec.v, rec.omega, rec.vy))
        terminated = bool(self.config.terminate_on_collision and hits[self.learners].any())
        truncated = not terminated and self.ends
        if terminated or truncated:
            self.close()
        return self.observation_rows(), reward, terminated, truncated

    def adopt(self, obs: Observation, steps: int, error: FloatArray, collisions: np.ndarray) -> None:
        """The state a step left this episode in (its own, or a stacked batch's share)."""
        self.obs, self.steps, self.error, self.collisions = obs, steps, error, collisions

    @property
    def ends(self) -> bool:
        """Whether the episode is at its time limit (the mission's end or ``max_ticks``)."""
        return self.sim.done or self.steps >= self.max_ticks

    def close(self) -> None:
        """End the running episode (``complete: false`` before its end)."""
        if not self.over:
            self.over = True
            self.results = self.recorder.results(self.sim.close())

    def share_scenes(self, scenes: dict[object, object]) -> None:
        """Build into ``scenes``, a batch's registry, instead of the episode's own."""
        self.scenes = scenes
        self.sim.share_scenes(scenes)

    def shutdown(self) -> None:
        """End the episode and let go of the client kept for the next one (the env's close)."""
        self.close()
        release_scenes(self.scenes)

    # -- what a robot sees and scores -------------------------------------------------------
    def observation_rows(self) -> np.ndarray:
        assert self.obs is not None
        rec = self.recorder
        return encode(self.obs, self.scenario, self.config, rec.v, rec.omega, rec.vy)

    def info(self, i: int) -> dict[str, Any]:
        """Diagnostics of robot i (0-based) at the current tick; fresh objects on every call."""
        obs = self.obs
        assert obs is not None
        return {
            "t": float(obs.t),
            "tick": int(obs.tick),
            "mode": obs.mode_names[int(obs.mode[i])],
            "proposed": obs.proposed[i].copy(),
            "error": float(self.error[i]),
            "collisions": int(self.collisions[i]),
        }

    def _collisions(self, obs: Observation) -> np.ndarray:
        """Per robot: contacts started at this tick (or held, with ``penalise_contact``)."""
        return self.contacts.count(obs.truth.poses[:, :2], obs.t, [0])[0]


def tracking_error(obs: Observation, config: EnvConfig) -> FloatArray:
    """Each robot's position error to its active set-point (the summary's
    ``final_errors.position``), from the truth or the robot's own measurement."""
    src = obs.truth if config.error_source == "truth" else obs.target
    return position_error(src.d, src.beta, obs.setpoint[:, 0], obs.setpoint[:, 1])


def effort(scenario: Scenario, lateral: np.ndarray, v: FloatArray, omega: FloatArray, vy: FloatArray) -> FloatArray:
    """The normalised size of the applied commands, per robot: (v / v_max)^2 + (omega /
    omega_max)^2 (+ (vy / v_max)^2 for a holonomic robot). The arrays' last axis is the team's
    robots (N, or (M, N) for M members of one team), each against its own limits."""
    if scenario.mixed:  # each robot's effort against its own limits
        own = scenario.robot_profiles()
        v_max: Any = np.array([float(q.v_max) for q in own])
        w_max: Any = np.array([float(q.omega_max) for q in own])
    else:
        v_max, w_max = float(scenario.robot.v_max), float(scenario.robot.omega_max)
    out = (v / v_max) ** 2 + (omega / w_max) ** 2
    if lateral.any():  # a holonomic robot's speed is |(v, vy)|
        out = out + (vy / v_max) ** 2
    return out


def step_reward(config: EnvConfig, error: FloatArray, collisions: np.ndarray, effort: FloatArray) -> FloatArray:
    """The module docstring's reward, elementwise over robots (and members)."""
    return -(config.error_weight * error + config.collision_penalty * collisions + config.effort_weight * effort)


class _ContactCount:
    """One episode's view for ``check_members``: its monitor, counting the contacts that start
    into ``hits`` (its row of a ``Contacts``' array)."""

    stop_on_contact = False

    def __init__(self, episode: Episode, hits: np.ndarray) -> None:
        self.safety = episode.safety
        self.hits = hits
        self.stopped = np.zeros(episode.n, dtype=bool)

    def emit(self, record: dict[str, Any]) -> None:
        # The monitor reports more than contacts (a robot leaving the world's bounds).
        if record["kind"] != "collision":
            return
        self.hits[record["robot"] - 1] += 1
        if record["with"] != "obstacle":
            self.hits[record["with"] - 1] += 1


class Contacts:
    """The contacts of episodes of one team (each just reset, with its own monitor), checked
    together: one ``fctl.engine.safety.check_members`` over all their robots a tick."""

    def __init__(self, episodes: Sequence[Episode]) -> None:
        self.episodes = list(episodes)
        self.hits = np.zeros((len(episodes), episodes[0].n), dtype=np.int64)
        self._counts = [_ContactCount(ep, self.hits[k]) for k, ep in enumerate(episodes)]
        self._penalise = np.array([ep.config.penalise_contact for ep in episodes], dtype=bool)

    def count(self, xy: FloatArray, t: float, members: Sequence[int]) -> np.ndarray:
        """(K, N): each of the episodes ``members``' per-robot contacts at ``xy`` (their robots
        stacked in that order): those that started at this tick, or all held with
        ``penalise_contact``."""
        every = len(members) == len(self._counts)  # members are in order: every episode
        if every:
            self.hits[:] = 0
        else:
            self.hits[members] = 0
        runs = self._counts if every else list(map(self._counts.__getitem__, members))
        check_members(runs, t, xy)
        penalise = self._penalise if every else self._penalise[members]
        if penalise.any():  # those members count every contact held, not only the new ones
            self.hits[np.asarray(members)[penalise]] = held_contacts(runs)[penalise]
        return self.hits.copy() if every else self.hits[members]


def member_view(obs: Observation, rows: slice) -> Observation:
    """The robots ``rows`` of an observation over several members' robots (a stacked group's)
    as one member's observation. Views into ``obs``, not copies: for an episode's own use."""
    tm, ob, tr = obs.target, obs.obstacle, obs.truth
    return Observation(
        t=obs.t,
        tick=obs.tick,
        target=TargetMeasurement(d=tm.d[rows], beta=tm.beta[rows], gamma=tm.gamma[rows], lost=tm.lost[rows], v=tm.v[rows], omega=tm.omega[rows]),
        neighbours=None,
        obstacle=ObstacleScan(ranges=ob.ranges[rows], hit=ob.hit[rows], angles=ob.angles, nearest=ob.nearest[rows], alpha=ob.alpha[rows], seen=ob.seen[rows]),
        mode=obs.mode[rows],
        mode_names=obs.mode_names,
        proposed=obs.proposed[rows],
        setpoint=obs.setpoint[rows],
        truth=GroundTruth(poses=tr.poses[rows], d=tr.d[rows], beta=tr.beta[rows], gamma=tr.gamma[rows]),
        sensed={},
    )


def _command(i: int, action: Any, lateral: bool) -> tuple[float, ...]:
    """An action as (v, omega), or (v, omega, vy) for a robot of a holonomic drive; out-of-box
    values are saturated by the engine, like any command."""
    if lateral:
        values = real_array(action, "action", f"robot {i + 1}'s (v, omega, vy)").reshape(-1)
        if values.shape != (3,) or not np.isfinite(values).all():
            raise ParameterError("action", f"robot {i + 1}: give a finite (v, omega, vy), got {action!r}")
        return tuple(float(x) for x in values)
    pair = command_pair(action, "action", f"robot {i + 1}")
    if not np.isfinite(pair).all():
        raise ParameterError("action", f"robot {i + 1}: give a finite (v, omega), got {action!r}")
    return float(pair[0]), float(pair[1])


def check_render_mode(render_mode: str | None) -> None:
    """Every environment renders nothing: ``render_mode`` is None only."""
    if render_mode is not None:
        raise ParameterError("render_mode", f"only None is supported, got {render_mode!r}")


def check_robot(robot: object) -> int:
    """A robot id as given to an environment (numbered from 1)."""
    if isinstance(robot, bool) or not isinstance(robot, (int, np.integer)):
        raise ParameterError("robot", f"give a robot id (numbered from 1), got {robot!r}")
    return int(robot)


def action_box(profile: Any) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of one robot's action: (v, omega) within its limits, and vy within v_max for
    a holonomic drive's robot."""
    v_max, w_max = float(profile.v_max), float(profile.omega_max)
    high = np.array([v_max, w_max, v_max] if get_drive(profile.drive).holonomic else [v_max, w_max])
    return -high, high


class EpisodeViews:
    """What both environments show of their episode: the scenario, the observation's column
    names, the engine's full observation and the last finished episode's results."""

    _episode: Episode

    @property
    def scenario(self) -> Scenario:
        """The scenario the episodes run (its ``seed`` is the current episode's)."""
        return self._episode.sim.scenario

    @property
    def columns(self) -> list[str]:
        """Names of the observation's columns, in order."""
        return [c.name for c in self._episode.columns]

    @property
    def observation(self) -> Observation | None:
        """The engine's full observation of the current tick (ground truth included)."""
        return self._episode.obs

    @property
    def results(self) -> Results | None:
        """The last finished episode, as fctl ``Results`` (None while one is running)."""
        return self._episode.results

"""``Lockstep``: a batch's members that started an episode together, stepped as ONE stacked tick
of the engine (``fctl.engine.stacked.StackedGroup``) and scored as arrays over all their robots.

While the group runs, nothing happens member by member in this package: the actions go in as
one (M*N, 2) override built from their (M, 2) arrays, and the observation rows, rewards, flags,
infos and recorded arrays come out of one computation over the M*N robots (the contacts go
through each member's own monitor, in one ``check_members``). Every quantity is elementwise
over robots, and the members share their team, sensors and limits (``stackable``), so each
member's numbers are those of its episode stepped alone (tests/envs/test_vector.py compares
them with Gymnasium's ``SyncVectorEnv`` and with ``fctl run``). The members' ``Episode``
objects are brought up to date once, when they leave the group (``release``).

The members started together, so they end together: at the mission's end (the tick finishes
them) or at the episodes' time limit (the tick closes them, each as its episode alone would
be); a member reset on its own (a reset mask) leaves the group at once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from fctl.engine.commands import REAL_KINDS
from fctl.engine.observation import Observation
from fctl.engine.stacked import StackedGroup
from fctl.envs.episode import Contacts, Episode, effort, member_view, step_reward, tracking_error
from fctl.envs.layout import encode
from fctl.envs.recording import GroupRecorder

Scored = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # rows, rewards, terminated, truncated


class Lockstep:
    """The stacked group of ``episodes`` (all just reset, all of one team); see the module
    docstring."""

    def __init__(self, episodes: Sequence[Episode]) -> None:
        self.episodes = list(episodes)
        self.m, self.n = len(episodes), episodes[0].n
        self.group = StackedGroup([ep.sim for ep in episodes])
        self.tick = self.group.tick
        self.held = np.ones(self.m, dtype=bool)  # the members still in the group
        first = episodes[0]
        self.keep = first.recorder.keep
        self.record = GroupRecorder(self.m, self.n) if self.keep else None
        for ep in episodes:
            ep.recorder.held = True
        self.steps = 0
        # The tick about to be commanded, over every member's robots, and what was scored there.
        self.obs: Observation = self.tick.observation(None)
        self.error = np.stack([ep.error for ep in episodes])
        self.collisions = np.zeros((self.m, self.n), dtype=np.int64)
        self.contacts = Contacts(episodes)
        self.rows = np.stack([ep.observation_rows() for ep in episodes])  # (M, N, columns)

    def holding(self) -> np.ndarray:
        """(M,) bool: the members still in the group (not ended, not reset on their own)."""
        return self.held.copy()

    def leave(self, k: int) -> None:
        """Member k is reset on its own (a reset mask): it leaves the group, which goes on."""
        self.held[k] = False
        self.tick.dead.add(k)

    # -- a step -----------------------------------------------------------------------------
    def step(self, actions: Mapping[int, np.ndarray], live: np.ndarray) -> Scored:
        """One stacked tick of the members ``live`` (indices of the held ones, ascending),
        robots in ``actions`` (0-based -> (M, 2) actions) driven; their rows (K, N, columns),
        rewards (K, N), terminated and truncated (K,)."""
        tick = self.tick
        k, dt = tick.k, tick.dt
        recorded = tick.proposal.state  # the state the tick records: applied commands filled in
        assert recorded is not None
        failed = tick.step(self._override(actions, live))
        if failed:  # as the member's own step would have raised
            raise next(iter(failed.values()))
        self.steps += 1
        first = self.episodes[int(live[0])]
        ends = first.sim.done or self.steps >= first.max_ticks
        if not first.sim.done and ends:
            tick.close()  # each member ends at its time limit as alone: this tick recorded last
        if self.record is not None:
            self.record.tick(k, dt, recorded)
            if ends:
                final = tick.proposal.state
                assert final is not None
                self.record.tick(tick.k, dt, final)
        obs = self.obs = tick.observation(None)
        xy = obs.truth.poses.reshape(self.m, self.n, 3)[live, :, :2].reshape(-1, 2)
        hits = self.contacts.count(xy, obs.t, live.tolist())
        self.collisions[live] = hits
        self.error = tracking_error(obs, first.config).reshape(self.m, self.n)
        v, omega = recorded["v"], recorded["omega"]  # holonomic teams are never stacked
        grid = (self.m, self.n)
        v, omega = v.reshape(grid)[live], omega.reshape(grid)[live]
        cost = effort(first.scenario, first.lateral, v, omega, np.zeros_like(v))
        reward = step_reward(first.config, self.error[live], hits, cost)
        self.rows = encode(obs, first.scenario, first.config, recorded["v"], recorded["omega"]).reshape(self.m, self.n, -1)
        rows = self.rows[live]
        # A collision never ends a stacked episode (terminate_on_collision is never stacked).
        terminated = np.zeros(len(live), dtype=bool)
        truncated = np.full(len(live), ends)
        if ends:
            self.release(live)
        return rows, reward, terminated, truncated

    def _override(self, actions: Mapping[int, np.ndarray], live: np.ndarray) -> np.ndarray:
        """The tick's (M*N, 2) override: each driven robot's action, NaN where the automaton
        decides. Actions that are not all finite real numbers go through each member's own
        check, which refuses them as a member stepped alone does."""
        override = np.full((self.m, self.n, 2), np.nan)
        arrays = {i: np.asarray(a) for i, a in actions.items()}
        if all(a.dtype.kind in REAL_KINDS and np.isfinite(a[live]).all() for a in arrays.values()):
            for i, a in arrays.items():
                override[live, i] = a[live]
        else:
            for k in live:
                for rid, command in self.episodes[int(k)].commands({i: a[k] for i, a in arrays.items()}).items():
                    override[k, rid - 1] = command
        return override.reshape(-1, 2)

    # -- leaving ----------------------------------------------------------------------------
    def release(self, live: np.ndarray) -> None:
        """End the members ``live`` at the tick the group stands at (the tick has finished or
        closed them): each ``Episode`` takes its share of the group's state and its results."""
        for m in live:
            ep = self.episodes[int(m)]
            rows = slice(int(m) * self.n, (int(m) + 1) * self.n)
            ep.adopt(member_view(self.obs, rows), self.steps, self.error[m], self.collisions[m])
            if self.record is not None:
                ep.recorder.given = self.record.member(int(m))
            ep.close()
            self.held[m] = False

    def close(self) -> list[int]:
        """End every member still in the group, ``complete: false``, at the current tick;
        which members it ended."""
        live = np.flatnonzero(self.holding())
        if not len(live):
            return []
        sensed = self.tick.sensed  # a tick sensed and not yet recorded: the close records it
        self.tick.close()  # the tick records each member's last tick, as alone
        final = self.tick.proposal.state
        if self.record is not None and sensed and final is not None:
            self.record.tick(self.tick.k, self.tick.dt, final)
        self.release(live)
        return live.tolist()

    def infos(self, robot: int, members: np.ndarray) -> dict[str, np.ndarray]:
        """Robot ``robot``'s (0-based) ``Episode.info`` in the members ``members`` (indices),
        one array per key, members first."""
        obs, n = self.obs, self.n
        rows = members * n + robot
        names = np.array(obs.mode_names, dtype=object)
        count = len(members)
        return {
            "t": np.full(count, float(obs.t)),
            "tick": np.full(count, int(obs.tick), dtype=np.int64),
            "mode": names[obs.mode[rows]],
            "proposed": obs.proposed[rows].copy(),
            "error": self.error[members, robot].copy(),
            "collisions": self.collisions[members, robot].copy(),
        }

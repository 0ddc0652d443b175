"""One tick's per-robot state: the arrays of ``fctl.schema``'s fields, filled once a tick.

The kernel fills a ``TickState`` phase by phase: the poses and what the sensors measured when
it decides (``sensed``), what the automaton and the laws asked for (``decide``), the commands
after saturation (``apply``); ground truth is computed when first asked for. The arrays' first
axis runs over S scenarios x N robots, scenario-major (a run alone: S = 1; a stacked group of
M runs: S = M, run m's robots rows m*N..(m+1)*N), so ``grid`` gives any field as (S, N, ...)
and ``member`` gives one scenario's state as views. Everything the engine hands out about a
tick reads these arrays under the schema's names: the laws' and guards' inputs, the step API's
``Observation``, the observers' ``Frame`` and trajectory.csv's columns (``log_columns``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fctl.geometry import FloatArray, relative_state
from fctl.registry.laws import NOTHING_SENSED
from fctl.schema import FIELDS, TICK_FIELDS

TRUTH = tuple(f.name for f in TICK_FIELDS if f.phase == "truth")


class TickState:
    """The named (S * N, ...) arrays of one tick; read a field as ``state["d_meas"]``."""

    __slots__ = ("scenarios", "robots", "t", "k", "poses", "targets", "values", "sensed", "frozen")

    def __init__(
        self,
        t: float,
        k: int,
        poses: FloatArray,
        targets: np.ndarray,
        values: dict[str, np.ndarray],
        sensed: Mapping[str, np.ndarray] = NOTHING_SENSED,
        scenarios: int = 1,
    ) -> None:
        self.t, self.k = t, k
        self.scenarios, self.robots = scenarios, len(poses) // scenarios
        self.poses = poses  # (S * N, 3): x, y, theta are its columns
        self.targets = targets  # each row's target row (-1: none), in this state's rows
        self.values = values
        self.sensed = sensed  # the registered sensors' fields by qualified name (fctl.registry.sensors)
        # Its arrays are copies no one writes into (``freeze``): a recorder may keep them as they are.
        self.frozen = False

    def __getitem__(self, name: str) -> np.ndarray:
        values = self.values
        if name in values:
            return values[name]
        if name in TRUTH:
            self.truth()
            return values[name]
        if name in ("x", "y", "theta"):
            return self.poses[:, ("x", "y", "theta").index(name)]
        if name in self.sensed:
            return self.sensed[name]
        if name in FIELDS and FIELDS[name].optional:
            raise KeyError(f"{name!r} is not a quantity of this run (no robot of its team has a drive that holds it)")
        if name in FIELDS:
            raise KeyError(f"{name!r} is not filled at this phase of the tick")
        raise KeyError(f"{name!r} is not a field of the tick's state (fctl.schema)")

    def fill(self, **values: np.ndarray | None) -> None:
        """Set fields of a later phase (None: the run has no such quantity, e.g. ``vy``)."""
        for name, value in values.items():
            if value is not None:
                self.values[name] = value

    def truth(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """True (d, beta, gamma) to each robot's target: computed once, on first use."""
        values = self.values
        if "d" not in values:
            values["d"], values["beta"], values["gamma"] = relative_state(self.poses, self.targets)
        return values["d"], values["beta"], values["gamma"]

    def grid(self, name: str) -> np.ndarray:
        """A field as (S, N, ...): scenario s, robot i."""
        a = self[name]
        return a.reshape(self.scenarios, self.robots, *a.shape[1:])

    def freeze(self) -> TickState:
        """A copy of this state whose arrays no one else holds, marked ``frozen``: what a
        stacked group hands its members' recorders, so that M runs' records cost one copy of
        each array, not M (their member views are frozen too)."""
        self.truth()
        values = {name: np.array(a) for name, a in self.values.items()}
        out = TickState(self.t, self.k, np.array(self.poses), self.targets, values, self.sensed, self.scenarios)
        out.frozen = True
        return out

    def member(self, m: int, targets: np.ndarray) -> TickState:
        """Scenario ``m``'s state, as views of these arrays; ``targets``: its own team's.

        Ground truth already computed here is sliced, not computed again (it is elementwise
        over robots, so the slice is the member's own)."""
        n = self.robots
        rows = slice(m * n, (m + 1) * n)
        # Per-ray and per-pair arrays are sliced by their robot rows too.
        values = {name: a[rows] for name, a in self.values.items()}
        out = TickState(self.t, self.k, self.poses[rows], targets, values, NOTHING_SENSED)
        out.frozen = self.frozen
        return out


def log_columns(state: TickState, followers: np.ndarray, obstacle_range: float, sensed: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """trajectory.csv's float columns of a tick by column name (``fctl.schema``): the set-points
    and the target's measurement logged 0 for robots without a target, the nearest obstacle as
    the fan's range where nothing is in sight, flags as 0/1."""
    d, beta, gamma = state.truth()
    poses = state.poses
    nearest = state["obstacle_nearest"]
    cols = {
        "x": poses[:, 0], "y": poses[:, 1], "theta": poses[:, 2], "v": state["v"], "omega": state["omega"],
        "vy": state.values.get("vy"), "d": d, "beta": beta, "gamma": gamma,
        "d_meas": np.where(followers, state["d_meas"], 0.0), "beta_meas": np.where(followers, state["beta_meas"], 0.0),
        "lost": state["lost"].astype(np.int64),
        "d0": np.where(followers, state["d0"], 0.0), "beta0": np.where(followers, state["beta0"], 0.0),
        "obstacle": np.where(np.isfinite(nearest), nearest, obstacle_range),
    }  # fmt: skip
    for name in sensed:
        cols[name] = np.asarray(state.sensed[name], dtype=float)
    return cols  # type: ignore[return-value]  # vy: None where the team has no holonomic drive

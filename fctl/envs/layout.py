"""The observation vector: which columns, in which order, with which bounds, and how to fill it.

Every robot's observation is one float32 row built from the engine's ``Observation``; the layout
depends only on the scenario (ray count, limits) and the ``EnvConfig``. Bounds are the ones the
sensor models guarantee, infinite where nothing is guaranteed:

- distances are clamped at 0 by the sensors; bearings and headings are wrapped to (-pi, pi];
- obstacle ranges lie in [0, range] (a ray that hits nothing reports the range);
- every command a robot applies (so every communicated one) is saturated to the profile's limits;
- set-points and the automaton's unsaturated proposal have no bound.

A team with a holonomic drive (``omni``) has a lateral speed ``vy`` after each (v, omega) pair
of its own commands (``own.vy``, ``proposed.vy``); every other team's layout is as it was.

Rounding to float32 is monotonic, so a float64 value within a bound stays within the float32 of
that bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fctl.engine.observation import Observation
from fctl.envs.config import EnvConfig
from fctl.geometry import FloatArray
from fctl.registry.sensors import Field, get_sensor
from fctl.scenario.spec import Scenario

INF = math.inf
PI = math.pi


@dataclass(frozen=True)
class Column:
    name: str
    low: float
    high: float


def observation_columns(scenario: Scenario, config: EnvConfig) -> list[Column]:
    """The observation's columns, in order (docs/envs.md prints this table)."""
    v_max, w_max = team_limits(scenario)
    cols: list[Column] = []
    if config.target:
        cols += [Column("target.d", 0.0, INF), Column("target.beta", -PI, PI), Column("target.gamma", -PI, PI)]
    if config.lost:
        cols.append(Column("target.lost", 0.0, 1.0))
    if config.target_motion:
        cols += [Column("target.v", -v_max, v_max), Column("target.omega", -w_max, w_max)]
    if config.obstacle_ranges:
        rng = float(scenario.obstacle.range)
        cols += [Column(f"obstacle.range[{r}]", 0.0, rng) for r in range(scenario.obstacle.rays)]
    if config.setpoint:
        cols += [Column("setpoint.d0", -INF, INF), Column("setpoint.beta0", -INF, INF)]
    lateral = scenario.holonomic
    if config.own_motion:
        cols += [Column("own.v", -v_max, v_max), Column("own.omega", -w_max, w_max)]
        cols += [Column("own.vy", -v_max, v_max)] if lateral else []
    if config.proposed:
        cols += [Column("proposed.v", -INF, INF), Column("proposed.omega", -INF, INF)]
        cols += [Column("proposed.vy", -INF, INF)] if lateral else []
    for s in range(config.neighbours):
        cols += [
            Column(f"neighbour[{s}].d", 0.0, INF),
            Column(f"neighbour[{s}].beta", -PI, PI),
            Column(f"neighbour[{s}].gamma", -PI, PI),
            Column(f"neighbour[{s}].seen", 0.0, 1.0),
        ]
    if config.sensed:
        cols += _sensed_columns(scenario)
    return cols


def _sensed_fields(scenario: Scenario) -> list[tuple[str, Field]]:
    """Every field of the mission's registered sensors, qualified (``gps.x``), in order."""
    return [(f"{s.name}.{k}", f) for s in scenario.sensors for k, f in get_sensor(s.kind).fields.items()]


def _sensed_columns(scenario: Scenario) -> list[Column]:
    """A field per robot is one column, one per other robot N columns (``range.d[3]``: of
    robot 3); a float field's values come with as many 0/1 columns saying each was measured.
    Nothing bounds what a user's sensor reads, so floats are unbounded."""
    n = scenario.team.size
    cols: list[Column] = []
    for name, f in _sensed_fields(scenario):
        slots = [name] if f.per == "robot" else [f"{name}[{j}]" for j in range(1, n + 1)]
        if f.flag:
            cols += [Column(c, 0.0, 1.0) for c in slots]
            continue
        cols += [Column(c, -INF, INF) for c in slots]
        cols += [Column(c.replace(name, f"{name}.measured", 1), 0.0, 1.0) for c in slots]
    return cols


def team_limits(scenario: Scenario) -> tuple[float, float]:
    """The largest v_max and omega_max of the team: the bounds of the speed columns, which
    every robot's row shares (a mixed team's robots have their own limits)."""
    profiles = scenario.robot_profiles()
    return max(float(p.v_max) for p in profiles), max(float(p.omega_max) for p in profiles)


def bounds(columns: list[Column]) -> tuple[np.ndarray, np.ndarray]:
    low = np.array([c.low for c in columns], dtype=np.float32)
    high = np.array([c.high for c in columns], dtype=np.float32)
    return low, high


def encode(
    obs: Observation,
    scenario: Scenario,
    config: EnvConfig,
    own_v: FloatArray,
    own_omega: FloatArray,
    own_vy: FloatArray | None = None,
) -> np.ndarray:
    """Every robot's observation row, (N, columns) float32 (``own_vy``: a holonomic team's
    applied lateral speeds)."""
    v_max, w_max = team_limits(scenario)
    parts: list[FloatArray] = []
    tm = obs.target
    if config.target:
        parts += [tm.d, tm.beta, tm.gamma]
    if config.lost:
        parts.append(tm.lost.astype(float))
    if config.target_motion:
        # Saturation scales by v_max / |v|, which can land one float64 ulp beyond the limit:
        # clip that rounding away so the value is always inside the declared box.
        parts += [np.clip(tm.v, -v_max, v_max), np.clip(tm.omega, -w_max, w_max)]
    columns = [np.asarray(x, dtype=float).reshape(len(tm.d), 1) for x in parts]
    if config.obstacle_ranges:
        columns.append(np.asarray(obs.obstacle.ranges, dtype=float).reshape(len(tm.d), -1))
    tail: list[FloatArray] = []
    if config.setpoint:
        tail += [obs.setpoint[:, 0], obs.setpoint[:, 1]]
    lateral = scenario.holonomic
    if config.own_motion:
        tail += [np.clip(own_v, -v_max, v_max), np.clip(own_omega, -w_max, w_max)]
        if lateral:
            tail.append(np.clip(np.zeros(len(tm.d)) if own_vy is None else own_vy, -v_max, v_max))
    if config.proposed:
        tail += [obs.proposed[:, 0], obs.proposed[:, 1], *([obs.proposed[:, 2]] if lateral else [])]
    columns += [np.asarray(x, dtype=float).reshape(-1, 1) for x in tail]
    if config.neighbours:
        columns.append(_neighbour_slots(obs, config.neighbours, len(tm.d)))
    if config.sensed:
        columns += _sensed_values(obs, scenario)
    return np.concatenate(columns, axis=1).astype(np.float32)


def _sensed_values(obs: Observation, scenario: Scenario) -> list[FloatArray]:
    """The blocks of ``_sensed_columns``, (N, 1) or (N, N) each."""
    n = scenario.team.size
    blocks: list[FloatArray] = []
    for name, f in _sensed_fields(scenario):
        value = np.asarray(obs.sensed[name], dtype=float).reshape(n, -1)
        if f.flag:
            blocks.append(value)
            continue
        measured = ~np.isnan(value)
        blocks += [np.where(measured, value, 0.0), measured.astype(float)]
    return blocks


def _neighbour_slots(obs: Observation, slots: int, n: int) -> FloatArray:
    """(N, 4 * slots): the nearest robots in sight first, zeros (seen = 0) in the padding."""
    out = np.zeros((n, slots, 4))
    nb = obs.neighbours
    if nb is not None and nb.d.shape[1]:
        key = np.where(nb.mask, nb.d, np.inf)
        order = np.argsort(key, axis=1, kind="stable")[:, :slots]
        take = order.shape[1]
        rows = np.arange(n)[:, None]
        seen = nb.mask[rows, order]
        for c, values in enumerate((nb.d, nb.beta, nb.gamma)):
            out[:, :take, c] = np.where(seen, values[rows, order], 0.0)
        out[:, :take, 3] = seen
    return out.reshape(n, 4 * slots)

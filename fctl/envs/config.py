"""``EnvConfig``: what an agent observes, how it is rewarded and when its episode ends.

One frozen dataclass shared by the PettingZoo and the Gymnasium environment, so a policy trained
in one runs in the other on the same observation and reward. The defaults are a formation-keeping
task: reward = -(true position error to the set-point) - ``collision_penalty`` per new contact;
the observation is what the robot's own sensors give, plus the set-point it is asked to hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from fctl.errors import ParameterError

# A robot sees at most the N - 1 others, and teams have at most 10 000 robots (a mission's
# ``count`` rule): the slots are allocated per robot and tick, so more is refused before anything
# is built. The environment checks N - 1 against its own team.
MAX_NEIGHBOUR_SLOTS = 10_000 - 1
_SWITCHES = ("penalise_contact", "target", "lost", "target_motion", "obstacle_ranges", "setpoint", "own_motion", "proposed", "sensed", "terminate_on_collision")


@dataclass(frozen=True)
class EnvConfig:
    """Reward weights, observation contents and episode length (see docs/envs.md)."""

    # -- reward: -(error_weight * error + collision_penalty * collisions + effort_weight * effort)
    error_weight: float = 1.0
    # "truth": the true position error to the active set-point (what fctl's summary reports);
    # "measured": the same error computed from the robot's own (noisy, held) measurement.
    error_source: Literal["truth", "measured"] = "truth"
    collision_penalty: float = 10.0
    # False: a collision costs the penalty once, when the contact starts (as fctl counts
    # collisions); True: every tick in contact costs it.
    penalise_contact: bool = False
    # Effort of the applied (saturated) command, normalised by the limits:
    # (v / v_max)^2 + (omega / omega_max)^2.
    effort_weight: float = 0.0

    # -- observation: each part adds its columns in this order when switched on
    target: bool = True  # measured (d, beta, gamma) of the robot's target
    lost: bool = True  # 1.0 while the target is not measured (d, beta, gamma are held)
    target_motion: bool = True  # the target's communicated (v, omega)
    obstacle_ranges: bool = True  # the obstacle sensor's R ray ranges
    setpoint: bool = True  # the active mode's (d0, beta0): the formation to hold
    own_motion: bool = False  # the robot's own last applied (v, omega), as its odometry knows it
    proposed: bool = False  # the automaton's (v, omega) for this tick (for residual policies)
    neighbours: int = 0  # slots of (d, beta, gamma, seen) for other robots in sight, nearest first
    # The registered sensors' fields (``sensor gps = position``), each float with a 0/1 column
    # saying it was measured (NaN reads 0); nothing when the mission fits no such sensor.
    sensed: bool = True

    # -- episode
    # Steps per episode (truncation); None: the mission's duration. Longer than the mission is
    # cut at the mission's end.
    max_ticks: int | None = None
    # A collision involving a learning robot ends the episode (terminated) instead of costing
    # only the penalty.
    terminate_on_collision: bool = False

    def __post_init__(self) -> None:
        for name in ("error_weight", "collision_penalty", "effort_weight"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(name, f"must be a finite number, got {value!r}")
        if self.error_source not in ("truth", "measured"):
            raise ParameterError("error_source", f"must be 'truth' or 'measured', got {self.error_source!r}")
        if isinstance(self.neighbours, bool) or not isinstance(self.neighbours, int) or not 0 <= self.neighbours <= MAX_NEIGHBOUR_SLOTS:
            raise ParameterError(
                "neighbours",
                f"must be a whole number of slots from 0 to {MAX_NEIGHBOUR_SLOTS} (at most N - 1 for a team of N), got {self.neighbours!r}",
            )
        if self.max_ticks is not None and (
            isinstance(self.max_ticks, bool) or not isinstance(self.max_ticks, int) or self.max_ticks < 1
        ):
            raise ParameterError("max_ticks", f"must be a whole number of ticks >= 1 or None, got {self.max_ticks!r}")
        for name in _SWITCHES:
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, f"must be True or False, got {getattr(self, name)!r}")
        parts = (self.target, self.lost, self.target_motion, self.obstacle_ranges, self.setpoint, self.own_motion, self.proposed)
        if not any(parts) and self.neighbours == 0:
            raise ParameterError("EnvConfig", "the observation would be empty: switch at least one part on")

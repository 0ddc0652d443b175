"""A worked policy search: a follower learns a tracking law from scratch (docs/envs.md).

    python missions/examples/learning/policy_search.py --out docs/images/policy_search.png
    python missions/examples/learning/policy_search.py --short --iterations 4 --out /tmp/ps.png

Robot 2 of track.mission (this folder) learns to follow a weaving leader in ``FormationEnv``;
the leader runs the mission's reference. The policy is linear in the robot's observation,
``(v, omega) = W [d, beta, gamma, v_T, omega_T, 1]`` (12 numbers, all zero at the start), and a
cross-entropy method searches W: each iteration samples a population of W around the current
mean in antithetic pairs, runs every one for an episode on the same sensor-noise seed (common
random numbers: candidates differ by their weights only), and refits the mean and spread to the
best quarter. After every iteration the mean W is scored on fixed evaluation seeds, against the
built-in eq. (3) law (the follower driven by the automaton's own command, ``info["proposed"]``)
on the same seeds.

Returns are negative (the reward is minus the position error, summed over the episode's ticks),
so "within 10 %" means the learned return R reaches R >= R_eq3 - 0.10 |R_eq3|: a summed error
at most 1.1 times eq. (3)'s. The search stops there, or after ``--iterations``. The env steps
counted are every step taken for the search, evaluations of the mean included; the built-in's
reference episodes are not counted.

It prints one line per iteration and writes the figure at ``--out`` and the curve beside it
(the same name with ``.json``). Everything is seeded (``--seed``): the same command gives the
same numbers, the wall time aside.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl.envs import EnvConfig, FormationEnv
from fctl.plot.figure import house_style, new_figure
from fctl.plot.style import ROBOT_PALETTE

FloatArray = NDArray[np.float64]
MISSION = Path(__file__).with_name("track.mission")
LEARNER = 2
# The robot's own measurement of its target and the target's communicated command: what eq. (3)
# reads, nothing of the set-point (the learner has to find it in the reward).
CONFIG = EnvConfig(lost=False, obstacle_ranges=False, setpoint=False, sensed=False)
TOLERANCE = 0.10
# Evaluation seeds lie apart from the training draws' range [0, 2**31), so the mean is never
# scored on the noise it was fitted on.
EVAL_SEED_BASE = 2**31
Act = Callable[[np.ndarray, dict[str, Any]], Any]


@dataclass(frozen=True)
class Settings:
    """One search: its budget, its sampling, its episodes."""

    iterations: int = 40
    population: int = 24  # even: antithetic pairs
    elite: int = 6
    init_std: float = 0.5
    # Added to the refitted spread, decaying: keeps the search from collapsing onto one
    # population's elite before the mean has settled (the usual noisy CEM).
    extra_std: float = 0.1
    extra_decay: float = 0.8
    eval_seeds: int = 2
    max_ticks: int | None = None  # None: the mission's 20 s
    seed: int = 0


SHORT = Settings(iterations=4, population=8, elite=2, eval_seeds=1, max_ticks=100)


@dataclass(frozen=True)
class Iteration:
    iteration: int
    env_steps: int  # cumulative, at the end of the iteration
    mean_return: float  # the population's mean episode return
    best_return: float  # its best
    policy_return: float  # the refitted mean W, averaged over the evaluation seeds
    wall_s: float


def linear_policy(w: FloatArray) -> Act:
    """(v, omega) = W [obs, 1]; the engine saturates what lies outside the robot's limits."""
    weights, bias = w[:, :-1], w[:, -1]

    def act(obs: np.ndarray, info: dict[str, Any]) -> FloatArray:
        out: FloatArray = weights @ obs.astype(np.float64) + bias
        return out

    return act


def builtin_policy(obs: np.ndarray, info: dict[str, Any]) -> Any:
    """The automaton's own command: eq. (3), exactly as ``fctl run`` flies it."""
    return info["proposed"]


class Rollouts:
    """Episodes of the learner, counting env steps. The one seam to the simulator: a vectorised
    environment would replace ``returns`` with one batched episode of every policy."""

    def __init__(self, max_ticks: int | None) -> None:
        config = CONFIG if max_ticks is None else EnvConfig(**{**asdict(CONFIG), "max_ticks": max_ticks})
        self.env = FormationEnv(MISSION, robot=LEARNER, config=config, keep_results=False)
        self.features = len(self.env.columns) + 1
        self.steps = 0

    def episode(self, act: Act, seed: int, errors: list[float] | None = None) -> float:
        obs, info = self.env.reset(seed=seed)
        total = 0.0
        while True:
            obs, reward, terminated, truncated, info = self.env.step(act(obs, info))
            total += float(reward)
            self.steps += 1
            if errors is not None:
                errors.append(info["error"])
            if terminated or truncated:
                return total

    def returns(self, weights: FloatArray, seed: int) -> FloatArray:
        """(P,) episode returns of P linear policies (P, 2, F), all on one noise seed."""
        return np.array([self.episode(linear_policy(w), seed) for w in weights])

    def untimed(self, act: Act, seed: int, errors: list[float] | None = None) -> float:
        """An episode left out of the step count (the built-in's reference)."""
        steps = self.steps
        try:
            return self.episode(act, seed, errors)
        finally:
            self.steps = steps


def within(value: float, reference: float) -> bool:
    """``value`` is within TOLERANCE of ``reference`` on the side of worse returns."""
    return value >= reference - TOLERANCE * abs(reference)


def search(s: Settings, rollouts: Rollouts, reference: float, eval_seeds: Sequence[int]) -> tuple[list[Iteration], FloatArray]:
    """The cross-entropy method on W; stops once the mean W is within TOLERANCE of ``reference``."""
    rng = np.random.default_rng(s.seed)
    shape = (2, rollouts.features)
    mean, std = np.zeros(shape), np.full(shape, s.init_std)
    curve: list[Iteration] = []
    start = time.perf_counter()
    for k in range(s.iterations):
        half = rng.standard_normal((s.population // 2, *shape))
        samples = mean + std * np.concatenate([half, -half])
        returns = rollouts.returns(samples, int(rng.integers(0, EVAL_SEED_BASE)))
        elite = samples[np.argsort(returns)[-s.elite :]]
        mean = elite.mean(axis=0)
        std = elite.std(axis=0) + s.extra_std * s.extra_decay**k
        score = float(np.mean([rollouts.episode(linear_policy(mean), e) for e in eval_seeds]))
        row = Iteration(k, rollouts.steps, float(returns.mean()), float(returns.max()), score, time.perf_counter() - start)
        curve.append(row)
        print(
            f"iter {k:3d}  steps {row.env_steps:8d}  population mean {row.mean_return:10.2f}  "
            f"best {row.best_return:9.2f}  mean W {score:9.2f}  ({row.wall_s:.0f} s)",
            flush=True,
        )
        if within(score, reference):
            break
    return curve, mean


def _figure(curve: Sequence[Iteration], reference: float, traces: dict[str, list[float]], dt: float, out: Path) -> None:
    with house_style():
        fig = new_figure((10.0, 3.8), 150)
        cost, errors = fig.subplots(1, 2)
        steps = [r.env_steps for r in curve]
        # -return, the summed position error, on a log axis: it spans three decades.
        cost.semilogy(steps, [-r.mean_return for r in curve], "o-", color=ROBOT_PALETTE[7], label="population mean")
        cost.semilogy(steps, [-r.best_return for r in curve], "^-", color=ROBOT_PALETTE[2], label="population best")
        cost.semilogy(steps, [-r.policy_return for r in curve], "s-", color=ROBOT_PALETTE[1], label="mean W, evaluation seeds")
        cost.axhline(-reference, color="k", lw=1, label="eq. (3), k = 0.5")
        cost.axhline(-reference * (1 + TOLERANCE), color="k", lw=1, ls="--", label="within 10 % of eq. (3)")
        cost.set_xlabel("env steps")
        cost.set_ylabel("-return (summed position error, m)")
        cost.set_title("(a) cross-entropy search on a linear policy")
        cost.legend(fontsize=7)
        for (name, trace), colour in zip(traces.items(), ("k", ROBOT_PALETTE[1]), strict=True):
            errors.semilogy(dt * (1 + np.arange(len(trace))), trace, color=colour, label=name)
        errors.set_xlabel("t (s)")
        errors.set_ylabel("position error to (d0, beta0) (m)")
        errors.set_title("(b) one evaluation episode")
        errors.legend(fontsize=7)
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=fig.dpi)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n", 1)[0])
    parser.add_argument("--out", type=Path, required=True, help="the figure (PNG); the curve goes beside it as .json")
    parser.add_argument("--short", action="store_true", help="a CI-sized search: 5 s episodes, a population of 8")
    parser.add_argument("--iterations", type=int, help="at most this many iterations")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    s = SHORT if args.short else Settings()
    s = Settings(**{**asdict(s), "seed": args.seed, **({"iterations": args.iterations} if args.iterations else {})})
    if s.iterations < 1:
        parser.error("--iterations must be at least 1")
    rollouts = Rollouts(s.max_ticks)
    eval_seeds = [EVAL_SEED_BASE + i for i in range(s.eval_seeds)]
    reference = float(np.mean([rollouts.untimed(builtin_policy, e) for e in eval_seeds]))
    print(f"eq. (3)'s return {reference:.2f} (mean of {len(eval_seeds)} seeds); target >= {reference - TOLERANCE * abs(reference):.2f}")
    curve, mean = search(s, rollouts, reference, eval_seeds)
    reached = within(curve[-1].policy_return, reference)
    traces: dict[str, list[float]] = {"eq. (3)": [], "learned": []}
    rollouts.untimed(builtin_policy, eval_seeds[0], traces["eq. (3)"])
    rollouts.untimed(linear_policy(mean), eval_seeds[0], traces["learned"])
    dt = 1.0 / float(rollouts.env.scenario.timing.control_rate)
    _figure(curve, reference, traces, dt, args.out)
    for name, trace in traces.items():
        half = np.array(trace[len(trace) // 2 :])
        print(f"{name}: position error over the episode's second half {half.min():.4f} to {half.max():.4f} m, mean {half.mean():.4f} m, final {trace[-1]:.4f} m")
    record = {
        "settings": asdict(s),
        "builtin_return": reference,
        "target_return": reference - TOLERANCE * abs(reference),
        "reached": reached,
        "env_steps": curve[-1].env_steps,
        "wall_s": curve[-1].wall_s,
        "weights": mean.tolist(),
        "columns": [*rollouts.env.columns, "1"],
        "curve": [asdict(r) for r in curve],
        # Panel (b): the position error after each step of one evaluation episode.
        "episode": {"seed": eval_seeds[0], "dt": dt, **traces},
    }
    args.out.with_suffix(".json").write_text(json.dumps(record, indent=1) + "\n")
    verdict = "within" if reached else "NOT within"
    print(f"{verdict} 10 % of eq. (3) after {curve[-1].env_steps} env steps ({len(curve)} iterations, {curve[-1].wall_s:.0f} s)")
    print(args.out)
    rollouts.env.close()
    return 0 if math.isfinite(curve[-1].policy_return) else 1


if __name__ == "__main__":
    sys.exit(main())

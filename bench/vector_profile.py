"""Env-steps/s of ``FormationVectorEnv`` on fig5 (4 robots, kinematic, 16-ray obstacle fan on),
optionally under cProfile: where the vector env's per-step time goes.

    python bench/vector_profile.py M [SIMULATOR] [--profile] [--steps 200]

SIMULATOR is the mission's ``simulator`` setting (default ``pybullet``). The clock covers
``--steps`` steps of random actions drawn before it starts, after 20 warm-up steps; the line
printed is M, the simulator, env-steps/s and the tick that stepped the members (``env.tick``).
With ``--profile`` the timed loop runs under cProfile and the 25 costliest functions (by
cumulative time) follow; the rate is then the profiler's, not a benchmark.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from fctl.envs.vector import FormationVectorEnv

MISSION = "missions/paper/fig5_serial.mission"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("m", type=int, help="members (num_envs)")
    parser.add_argument("simulator", nargs="?", default="pybullet")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    overrides = {"dynamics": "kinematic", "obstacle.enabled": "on", "simulator": args.simulator}
    env = FormationVectorEnv(MISSION, num_envs=args.m, overrides=overrides)
    env.reset(seed=0)
    for _ in range(20):
        env.step(env.action_space.sample())
    actions = [env.action_space.sample() for _ in range(args.steps)]
    profiler = cProfile.Profile() if args.profile else None
    start = time.perf_counter()
    if profiler is not None:
        profiler.enable()
    for a in actions:
        env.step(a)
    if profiler is not None:
        profiler.disable()
    rate = args.steps * args.m / (time.perf_counter() - start)
    print(args.m, args.simulator, f"{rate:.0f}", "env-steps/s", env.tick)
    if profiler is not None:
        pstats.Stats(profiler).sort_stats("cumulative").print_stats(25)
    env.close()


if __name__ == "__main__":
    main()

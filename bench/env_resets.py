"""A PyBullet vector env's episodes: resets, memory and steps with autoresets, before and after.

    python bench/env_resets.py [--envs 16,64,256] [--episode 100] [--episodes 3]
                               [--repeats 3] [--before DIR] [--mission missions/paper/fig5_serial.mission]

bench/env_throughput.py builds its environments before the clock starts and times a few dozen
steps of each: no episode ends there. A learner's loop ends episodes all the time. Here
``FormationVectorEnv(mission, num_envs=M)`` runs the mission in kinematic integration with the
16-ray obstacle fan on (as env_throughput.py), episodes of ``--episode`` steps
(``EnvConfig(max_ticks=...)``), under Gymnasium's default autoreset (NEXT_STEP), random actions.
Each case runs in a fresh process (PYTHONPATH: this checkout, or ``--before DIR``, a checkout of
an earlier commit), which prints:

- the first ``reset(seed=0)``: CPU seconds, and the resident set after it (VmRSS) less the one
  before the env was made;
- ``--episodes`` whole episodes after it, autoresets included: env-steps per CPU second;
- then one ``reset(seed=1)`` of every member mid-episode: CPU milliseconds (at M = 1, what a
  single environment's reset costs: ``FormationEnv`` resets through the same ``Episode``);
- the PyBullet clients connected in all (``fctl.sim.build.connect`` counted).

Before and after alternate, once per repeat; the table has medians [min, max].
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CASE = """
import json, sys, time
import numpy as np
from fctl.envs import EnvConfig, FormationVectorEnv
from fctl.sim import build
mission, m, episode, episodes = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
connects, real = [], build.connect
build.connect = lambda *a, **k: connects.append(real(*a, **k)) or connects[-1]
def rss_mb():
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
base = rss_mb()
env = FormationVectorEnv(mission, num_envs=m, config=EnvConfig(max_ticks=episode),
                         overrides={"dynamics": "kinematic", "obstacle.enabled": "on"})
t = time.process_time()
env.reset(seed=0)
reset_s = time.process_time() - t
grown = rss_mb() - base
low, high = np.asarray(env.action_space.low), np.asarray(env.action_space.high)
rng = np.random.default_rng(0)
steps = episodes * (episode + 1)  # NEXT_STEP: the step after an ending is the reset
t = time.process_time()
for _ in range(steps):
    env.step(rng.uniform(low, high))
step_s = time.process_time() - t
t = time.process_time()
env.reset(seed=1)  # every member's running episode ends and the next starts
later_s = time.process_time() - t
env.close()
print(json.dumps({"reset_s": reset_s, "rss_mb": grown, "steps_per_s": m * steps / step_s, "later_s": later_s, "connects": len(connects)}))
"""


def case(tree: Path, mission: Path, m: int, episode: int, episodes: int) -> dict[str, float]:
    done = subprocess.run(
        [sys.executable, "-c", CASE, str(mission), str(m), str(episode), str(episodes)],
        capture_output=True, text=True, check=True, cwd=tree, env={**os.environ, "PYTHONPATH": str(tree)},
    )  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def spread(values: list[float], fmt: str) -> str:
    return f"{statistics.median(values):{fmt}} [{min(values):{fmt}}, {max(values):{fmt}}]"


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--envs", default="16,64,256")
    ap.add_argument(
        "--episode", type=int, default=100, help="steps an episode (EnvConfig.max_ticks)"
    )
    ap.add_argument(
        "--episodes", type=int, default=3, help="whole episodes timed after the first reset"
    )
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--before", type=Path, help="a checkout of an earlier commit")
    ap.add_argument(
        "--mission", type=Path, default=ROOT / "missions" / "paper" / "fig5_serial.mission"
    )
    a = ap.parse_args()
    trees = ([("before", a.before.resolve())] if a.before else []) + [("after", ROOT)]
    mission = a.mission.resolve()
    print(
        f"{mission.name}, kinematic, 16-ray fan on, episodes of {a.episode} steps, {a.episodes} timed; load {os.getloadavg()[0]:.2f}"
    )
    rows = []
    for m in (int(x) for x in a.envs.split(",")):
        got: dict[str, list[dict[str, float]]] = {name: [] for name, _ in trees}
        for _ in range(a.repeats):
            for name, tree in trees:
                got[name].append(case(tree, mission, m, a.episode, a.episodes))
        for name, _ in trees:
            runs = got[name]
            rows.append(
                f"| {m} | {name} | {spread([r['reset_s'] for r in runs], '.2f')} | {spread([r['rss_mb'] for r in runs], ',.0f')} "
                f"| {spread([r['steps_per_s'] for r in runs], ',.0f')} | {spread([1e3 * r['later_s'] for r in runs], ',.1f')} "
                f"| {int(statistics.median(r['connects'] for r in runs))} |"
            )
            print(rows[-1], flush=True)
    print(
        "\n| M | checkout | first reset, CPU s | RSS grown at reset, MB | env-steps / CPU s, autoresets included "
        "| a later reset of all M, CPU ms | PyBullet connects |"
    )
    print("|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()

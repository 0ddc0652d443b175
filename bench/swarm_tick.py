"""A big team's tick on the native world, in the loop: CPU ms per control tick of a warmed run,
this checkout against an earlier one (issue 21: 1,000 robots at 20x real time is 2.5 ms).

    PYTHONPATH=$PWD python bench/swarm_tick.py --sizes 1000 10000 --rounds 2 [--before DIR]

bench/swarm_scaling.py's steady figure is the difference of two whole ``fctl run``s, which at
1,000 robots is about 0.3 s of ticks against this machine's spread. Here each point is one
process: the swarm bench's mission (``swarm_scaling.py --write N``, the default sensors at 20 Hz,
this checkout's file for both sides) compiled for the native world, a ``Simulation`` without a
run directory, ``--warm`` ticks stepped, then the process's CPU time over the remaining ticks of
``--seconds``. The twins are on (``FCTL_KERNEL=numba``) and the cast has one thread
(``FCTL_CAST_THREADS=1``). Sides alternate within a round.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from swarm_scaling import written_missions  # the swarm bench's missions (bench/swarm_scaling.py)

ROOT = Path(__file__).resolve().parents[1]
SECONDS = {1_000: 8.0, 10_000: 3.0}
CHILD = """
import sys, time
import fctl
from fctl.engine import Simulation
sc = fctl.compile(sys.argv[1], {"simulator": "native", "duration": sys.argv[2]}).scenario
sim = Simulation(sc, keep_arrays=False)
sim.reset()
tick = sim.own_tick
for _ in range(int(sys.argv[3])):
    tick.step()
start, steps = time.process_time(), 0
while tick.k < tick.ticks - 1:
    tick.step()
    steps += 1
print(1e3 * (time.process_time() - start) / steps)
"""


def tick_ms(checkout: Path, mission: Path, seconds: float, warm: int) -> float:
    env = {**os.environ, "PYTHONPATH": str(checkout), "FCTL_KERNEL": "numba", "FCTL_CAST_THREADS": "1"}
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(mission), str(seconds), str(warm)],
        cwd=checkout, env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--warm", type=int, default=20, help="ticks stepped before timing")
    ap.add_argument("--before", type=Path, help="an earlier checkout, timed alternately")
    args = ap.parse_args()
    sides = {"after": ROOT} | ({"before": args.before.resolve()} if args.before else {})
    print(f"load {os.getloadavg()[0]:.2f}")
    print("| robots | side | CPU ms a tick (each round) | median | real-time factor at 20 Hz |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for n, mission in written_missions(Path(tmp), args.sizes):
            seconds = SECONDS.get(n, 3.0)
            times: dict[str, list[float]] = {side: [] for side in sides}
            for _ in range(args.rounds):
                for side, checkout in sides.items():
                    times[side].append(tick_ms(checkout, mission, seconds, args.warm))
            for side, got in times.items():
                med = statistics.median(got)
                each = ", ".join(f"{t:.2f}" for t in got)
                print(f"| {n:,} | {side} | {each} | {med:.2f} | {50.0 / med:.2f}x |")
    print(f"load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

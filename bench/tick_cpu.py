"""fctl's CPU per tick alone (the raw PyBullet work included), for comparing commits quickly.

    PYTHONPATH=<checkout> FCTL_KERNEL=numba python bench/tick_cpu.py [--robots 4] [--ticks 400] [--repeats 12]

bench/overhead.py's scene (kinematic integration, no run directory), run ``--repeats`` times in
one process; prints the minimum and the median process CPU per tick in microseconds. Run it
with PYTHONPATH pointing at each checkout in turn, alternating, to attribute a change in
overhead.py's ratios to the commits that made it (bench/README.md, issue 18).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import overhead  # noqa: E402

from fctl.engine.simulation import Simulation  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", type=int, default=4)
    parser.add_argument("--ticks", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=12)
    args = parser.parse_args()
    per_tick = []
    for _ in range(args.repeats):
        sim = Simulation(overhead.scenario(args.robots, "kinematic", args.ticks), keep_arrays=False)
        sim.reset()
        start = time.process_time()
        while not sim.done:
            sim.step()
        per_tick.append((time.process_time() - start) / args.ticks * 1e6)
        sim.close()
    print(f"{args.robots} robots: min {min(per_tick):.0f} us, median {statistics.median(per_tick):.0f} us per tick")


if __name__ == "__main__":
    main()

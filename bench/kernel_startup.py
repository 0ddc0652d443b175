"""What the numba twins (``fctl.fast``) cost to start and save per tick, one run per fresh process.

    python bench/kernel_startup.py [--robots 4,128] [--seconds 30] [--rounds 3]

The side-by-side scene (``bench/physics.py``'s mission: N robots 0.8 m apart, 16-ray obstacle
sensors, 20 Hz), kinematic, one run per fresh Python process with ``FCTL_KERNEL=numpy`` and
``=numba`` alternating. Each process reports its own CPU time (``time.process_time``) for three
phases: importing fctl and compiling the mission; building the ``Simulation`` (where
``fctl.fast.activate`` imports numba, initialises it, checks it against numpy and so loads the
twins; nothing under numpy); and the run (reset, every tick). Medians over ``--rounds``. The
start-up is the construct column's difference, what a tick saves is the run column's
difference over the run's ticks; ``fctl.fast.AUTO_MIN_TICKS`` is set from the two.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from physics import mission_text  # the side-by-side scene (bench/physics.py)

ROOT = Path(__file__).resolve().parent.parent

CHILD = """
import sys, time, dataclasses
t0 = time.process_time()
import fctl
from fctl.engine import Simulation
scenario = dataclasses.replace(fctl.compile(sys.argv[1]).scenario, dynamics="kinematic")
t1 = time.process_time()
sim = Simulation(scenario, keep_arrays=False)
t2 = time.process_time()
sim.run()
print(t1 - t0, t2 - t1, time.process_time() - t2)
"""


def one(mission: Path, kernel: str) -> list[float]:
    env = {**os.environ, "FCTL_KERNEL": kernel, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", CHILD, str(mission)], env=env, capture_output=True, text=True, check=True)
    return [float(x) for x in done.stdout.split()[-3:]]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", default="4,128")
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    ticks = int(round(a.seconds * 20))
    print(f"load average before: {' '.join(open('/proc/loadavg').read().split()[:3])}")
    print(f"CPU s per phase, medians of {a.rounds} fresh processes; {a.seconds:g} s kinematic = {ticks} ticks")
    print("| N | kernel | import + compile | construct | run | run ms per tick |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(x) for x in a.robots.split(",")):
            mission = Path(tmp) / f"m{n}.mission"
            mission.write_text(mission_text(n, a.seconds, None))
            got: dict[str, list[list[float]]] = {"numpy": [], "numba": []}
            for _ in range(a.rounds):
                for kernel in got:
                    got[kernel].append(one(mission, kernel))
            med = {k: [statistics.median(r[i] for r in rows) for i in range(3)] for k, rows in got.items()}
            for kernel, (imp, build, run) in med.items():
                print(f"| {n} | {kernel} | {imp:.3f} | {build:.3f} | {run:.3f} | {1e3 * run / ticks:.3f} |")
            start = med["numba"][1] - med["numpy"][1]
            saved = (med["numpy"][2] - med["numba"][2]) / ticks
            even = f"{start / saved:.0f} ticks" if saved > 0 else "never (no saving per tick)"
            print(f"|   | start-up {start:.3f} s, saved {1e3 * saved:.3f} ms a tick: even after {even} | | | | |")
    print(f"load average after: {' '.join(open('/proc/loadavg').read().split()[:3])}")


if __name__ == "__main__":
    main()

"""Issue 21's fig7 target: the fig7 mission on the native world at >= 500x real time.

    PYTHONPATH=$PWD FCTL_KERNEL=numba python bench/fig7_native.py [--repeats 5] [--before CHECKOUT]

Each run is ``fctl run missions/paper/fig7_switching.mission --simulator native --dynamics
kinematic --no-plots --quiet`` in a fresh process, logged as the issue's targets say (1 Hz to
trajectory.parquet: ``--trajectory parquet --set rates.log=1Hz``) and, for reference, as the
mission logs by itself (every tick, trajectory.csv). The real-time factor is the simulated 200 s
over ``summary.json``'s ``wall_time``: from the scene's building to the run files' end, the first
sense and the twins' loading included, the process's start and imports not. One run of each
kind first, not counted, fills numba's cache. With ``--before`` a second checkout's runs (its
own ``PYTHONPATH``) alternate with this one's. Medians and the range over ``--repeats``; the
machine is shared: compare the numbers of one run of this script.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "paper" / "fig7_switching.mission"
BASE = ["--simulator", "native", "--dynamics", "kinematic", "--no-plots", "--quiet"]
LOGGING = {
    "1 Hz parquet": ["--trajectory", "parquet", "--set", "rates.log=1Hz"],
    "every tick, csv": [],
}
TARGET = 500.0


def wall_time(checkout: Path, extra: list[str]) -> tuple[float, float]:
    """(simulated, wall) seconds of one ``fctl run`` of fig7 with ``checkout``'s fctl."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "fctl", "run", str(MISSION), *BASE, *extra, "--out", tmp]
        done = subprocess.run(cmd, env=env, cwd=checkout, capture_output=True, text=True)
        if done.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
        summary = json.loads((Path(tmp) / "summary.json").read_text())
    return float(summary["simulated_time"]), float(summary["wall_time"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--before", type=Path, help="another checkout to time alternately (its own PYTHONPATH)")
    a = ap.parse_args()
    sides = {"this": ROOT, **({"before": a.before.resolve()} if a.before else {})}
    factors: dict[tuple[str, str], list[float]] = {(s, k): [] for s in sides for k in LOGGING}
    walls: dict[tuple[str, str], list[float]] = {key: [] for key in factors}
    for checkout in sides.values():
        for extra in LOGGING.values():
            wall_time(checkout, extra)  # the twins compiled into the cache, not counted
    for _ in range(a.repeats):
        for side, checkout in sides.items():
            for kind, extra in LOGGING.items():
                simulated, wall = wall_time(checkout, extra)
                factors[(side, kind)].append(simulated / wall)
                walls[(side, kind)].append(wall)
    print(f"fig7 on the native world, FCTL_KERNEL={os.environ.get('FCTL_KERNEL', '(default)')}, {a.repeats} runs each")
    print("| checkout | logging | wall s (median) | real-time factor (median) | range | target |")
    print("|---|---|---|---|---|---|")
    for (side, kind), f in factors.items():
        met = "met" if kind == "1 Hz parquet" and statistics.median(f) >= TARGET else "-" if kind != "1 Hz parquet" else "not met"
        print(
            f"| {side} | {kind} | {statistics.median(walls[(side, kind)]):.3f} | {statistics.median(f):.0f}x "
            f"| {min(f):.0f}-{max(f):.0f}x | {met if side == 'this' else '-'} |"
        )


if __name__ == "__main__":
    main()

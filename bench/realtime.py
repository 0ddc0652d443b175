"""Real-time factors of shipped missions: simulated seconds per wall-clock second.

    python bench/realtime.py                      # fig. 7 in both modes, the 1000-robot mission
    python bench/realtime.py --repeats 3 --missions missions/paper/fig7_switching.mission

Each mission runs through ``fctl.run.run_mission`` (no plots) into a temporary folder, the way
``fctl run`` does; the real-time factor is the mission duration over the tick loop's wall time
(``summary.json``'s ``wall_time``, scene building included). Medians over ``--repeats``. The
machine is shared: compare numbers from one run only.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

from fctl.run import RunOptions, run_mission

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = [
    ("missions/paper/fig7_switching.mission", "physics"),
    ("missions/paper/fig7_switching.mission", "kinematic"),
    ("missions/examples/thousand_platoons.mission", "kinematic"),
]


def measure(mission: Path, dynamics: str, repeats: int) -> tuple[float, float, int]:
    factors, walls = [], []
    robots = 0
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            out = run_mission(mission, RunOptions(out_dir=Path(tmp), dynamics=dynamics, plots=False))
            summary = json.loads((Path(tmp) / "summary.json").read_text())
        if out.status not in (0, 1):
            raise SystemExit(f"{mission}: {out.message}")
        walls.append(summary["wall_time"])
        factors.append(summary["simulated_time"] / summary["wall_time"])
        robots = summary["robots"]
    return statistics.median(factors), statistics.median(walls), robots


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--missions", nargs="*", help="mission files (run in both modes)")
    a = ap.parse_args()
    cases = [(m, d) for m in a.missions for d in ("physics", "kinematic")] if a.missions else DEFAULT
    print("| mission | robots | dynamics | wall s (median) | real-time factor |")
    print("|---|---|---|---|---|")
    for mission, dynamics in cases:
        rtf, wall, robots = measure(ROOT / mission, dynamics, a.repeats)
        print(f"| {mission} | {robots} | {dynamics} | {wall:.2f} | {rtf:.1f}x |")


if __name__ == "__main__":
    main()

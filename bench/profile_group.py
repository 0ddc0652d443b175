"""cProfile of one group of runs as a batch worker makes it (``fctl.batch.grouped.execute_group``).

    python bench/profile_group.py [--seeds 4] [--duration 60] [--out /tmp/group.prof]

``bench/lockstep.py``'s target-A mission, 4 gains x ``--seeds`` runs in one group. The process
first imports ``fctl.batch.preload`` as the forkserver does, so the one-time grammar build is
not counted against the runs. Prints the group's wall time, then the calls by cumulative time.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from lockstep import MISSION  # noqa: E402

import fctl.batch.preload  # noqa: E402, F401  (what a batch worker has before its group)
from fctl.batch.grouped import execute_group  # noqa: E402
from fctl.batch.plan import plan_batch  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--out", default=None, help="also dump the profile here")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        mission = Path(tmp) / "m.mission"
        mission.write_text(MISSION.format(duration=args.duration))
        gains = {"serial.k": ["0.4", "0.5", "0.6", "0.7"]}
        specs = plan_batch([mission], gains, list(range(1, args.seeds + 1)), plots=False)
        out = Path(tmp) / "out"
        out.mkdir()
        prof = cProfile.Profile()
        start = time.perf_counter()
        prof.enable()
        records = execute_group(specs, out, group=0)
        prof.disable()
        wall = time.perf_counter() - start
    print(f"{len(specs)} runs in one group: {wall:.2f} s, {sum(r.status == 'ok' for r in records)} ok")
    if args.out:
        prof.dump_stats(args.out)
    pstats.Stats(prof).sort_stats("cumulative").print_stats(40)


if __name__ == "__main__":
    main()

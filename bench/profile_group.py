"""cProfile of one group of runs as a batch worker makes it (``fctl.batch.grouped.execute_group``).

    python bench/profile_group.py [--seeds 4] [--duration 60] [--out /tmp/group.prof]
    python bench/profile_group.py --seeds 8 --time-kernels numpy,numba [--rounds 3]

``bench/lockstep.py``'s target-A mission, 4 gains x ``--seeds`` runs in one group. The process
first imports ``fctl.batch.preload`` as the forkserver does, so the one-time grammar build is
not counted against the runs. Prints the group's wall time, then the calls by cumulative time;
with ``--time-kernels``, no profile: the group's CPU time on each FCTL_KERNEL path (the twins'
start-up is the preload's, as in a batch worker, so it is not counted).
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
    ap.add_argument(
        "--time-kernels",
        default="",
        help="instead of profiling: CPU time of the group on each FCTL_KERNEL path, e.g. numpy,numba, "
        "alternating --rounds times",
    )
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    if args.time_kernels:
        time_kernels(args)
        return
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


def time_kernels(args: argparse.Namespace) -> None:
    """CPU seconds of ``execute_group`` per path, medians over rounds (the same runs each time)."""
    import statistics

    from fctl import fast

    kernels = args.time_kernels.split(",")
    cpu: dict[str, list[float]] = {k: [] for k in kernels}
    with tempfile.TemporaryDirectory() as tmp:
        mission = Path(tmp) / "m.mission"
        mission.write_text(MISSION.format(duration=args.duration))
        specs = plan_batch([mission], {"serial.k": ["0.4", "0.5", "0.6", "0.7"]}, list(range(1, args.seeds + 1)), plots=False)
        for r in range(args.rounds):
            for kernel in kernels:
                out = Path(tmp) / f"out-{kernel}-{r}"
                out.mkdir()
                with fast.using(kernel):
                    start = time.process_time()
                    records = execute_group(specs, out, group=0)
                    cpu[kernel].append(time.process_time() - start)
                assert all(rec.status == "ok" for rec in records)
                print(f"  {kernel}: {cpu[kernel][-1]:.2f} s CPU", flush=True)
    runs = len(specs)
    for kernel, values in cpu.items():
        med = statistics.median(values)
        print(f"{kernel}: {runs} runs in one group, {med:.2f} s CPU (median of {args.rounds}), {1e3 * med / runs:.1f} ms a run")


if __name__ == "__main__":
    main()

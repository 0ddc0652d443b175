"""A big team's native ray cast on one thread against two, in wall time: where sharing a cast out
to threads (fctl.world2d.threads, ``SHARED_FROM`` in fctl.world2d.world) pays on this machine.

    PYTHONPATH=$PWD python bench/cast_threads.py --sizes 1000 10000 [--repeats 400] [--shared-from 4096]

For each size, the swarm bench's mission (``swarm_scaling.py --write N``) is compiled for the
native world and stepped 10 ticks; then that tick's rays are cast again and again, the thread
count (``FCTL_CAST_THREADS``, read at every cast) alternating 1, 2, 1, 2, ... in one process, the
robots re-binned before each cast so that both counts do the same work. ``SHARED_FROM`` is set to
``--shared-from`` for it (a cast below twice that is one compiled call on one thread, whatever
the count asks): the question is whether two threads beat one at that chunk. A whole run's figures
(``swarm_tick.py``) move with the machine's load far more than the difference looked for here.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from swarm_scaling import written_missions  # the swarm bench's missions (bench/swarm_scaling.py)

ROOT = Path(__file__).resolve().parents[1]


def cast_times(mission: Path, repeats: int) -> tuple[int, dict[str, list[float]]]:
    """The rays of one warmed tick and each thread count's cast wall times (s)."""
    import fctl
    from fctl import fast
    from fctl.engine import Simulation

    fast.use("numba")
    sc = fctl.compile(str(mission), {"simulator": "native", "duration": "3"}).scenario
    sim = Simulation(sc, keep_arrays=False)
    sim.reset()
    tick = sim.own_tick
    for _ in range(10):
        tick.step()
    request = tick.kernel.ray_request(tick.k, tick.poses)
    assert request is not None
    starts, ends = request.starts.copy(), request.ends.copy()
    world = sim.backend._world  # type: ignore[attr-defined]
    times: dict[str, list[float]] = {"1": [], "2": []}
    for _ in range(repeats):
        for threads, got in times.items():
            os.environ["FCTL_CAST_THREADS"] = threads
            world.place(tick.poses)
            start = time.perf_counter()
            world.cast(starts, ends)
            got.append(time.perf_counter() - start)
    return len(starts), times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000])
    ap.add_argument("--repeats", type=int, default=400, help="casts per thread count (a tenth of it past 5,000 robots)")
    ap.add_argument("--shared-from", type=int, default=4096, help="the chunk SHARED_FROM is set to for the measurement")
    args = ap.parse_args()
    from fctl.world2d import world as world2d

    # Set low so that both counts share the cast out (a cast below 2 * SHARED_FROM is one call).
    world2d.SHARED_FROM = args.shared_from
    print(f"load {os.getloadavg()[0]:.2f}")
    print("| robots | rays | threads | cast wall ms: median | quartiles |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for n, mission in written_missions(Path(tmp), args.sizes):
            rays, times = cast_times(mission, args.repeats if n <= 5_000 else max(args.repeats // 10, 5))
            for threads, got in times.items():
                q1, q3 = np.percentile(got, [25, 75]) * 1e3
                print(f"| {n:,} | {rays:,} | {threads} | {1e3 * statistics.median(got):.3f} | {q1:.3f} - {q3:.3f} |")
    print(f"load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

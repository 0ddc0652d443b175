"""Size and write time of a 1000-robot run's trajectory: CSV (what a run writes) vs Parquet.

    python bench/export_size.py                         # 1000 robots, 60 s, logged at 10 Hz
    python bench/export_size.py --log-rate 20 --repeats 3

Runs ``missions/examples/thousand_platoons.mission`` (kinematic) for ``--duration`` seconds
with ``rates.log`` set to ``--log-rate`` through ``fctl.run.run_mission`` (no plots) into a
temporary folder, then, on the same loaded run:

- CSV: writes trajectory.csv again with ``fctl.results.record.RunWriter.rows``, the writer the tick
  loop uses, one call per logged tick (the simulation itself is not timed);
- Parquet: ``fctl export --format parquet``'s ``write_parquet`` (zstd), from the same arrays.

It prints the run directory's size with trajectory.csv and with trajectory.parquet in its
place, and each write's median time over ``--repeats``. The machine is shared and noisy:
compare the two columns of one run, not numbers from different runs.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from fctl.export.parquet import write_parquet
from fctl.results import load_run
from fctl.results.record import RunWriter
from fctl.run import RunOptions, run_mission

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "examples" / "thousand_platoons.mission"


def write_csv(run, out_dir: Path) -> Path:
    """trajectory.csv of ``run`` through the tick loop's own writer."""
    writer = RunWriter(out_dir, list(run.mode_names), [int(t) - 1 for t in run.target[0]])
    names = ("x", "y", "theta", "v", "omega", "d", "beta", "gamma", "d_meas", "beta_meas", "lost", "d0", "beta0", "obstacle")
    for k, t in enumerate(run.t.tolist()):
        cols = {c: getattr(run, c)[k] for c in names}
        cols["lost"] = cols["lost"].astype(np.int64)
        writer.rows(t, cols, run.mode[k])
    writer.close()
    return out_dir / "trajectory.csv"


def folder_size(path: Path, skip: str) -> int:
    return sum(p.stat().st_size for p in path.iterdir() if p.is_file() and p.name != skip)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--log-rate", type=float, default=10.0, help="logged ticks per second")
    parser.add_argument("--repeats", type=int, default=3)
    a = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "run"
        options = RunOptions(
            out_dir=run_dir,
            duration=a.duration,
            dynamics="kinematic",
            plots=False,
            overrides=(("rates.log", f"{a.log_rate:g}Hz"),),
        )
        outcome = run_mission(MISSION, options)
        if outcome.out_dir is None:
            raise SystemExit(f"the run failed: {outcome.message}")
        run = load_run(run_dir)
        rows = int((run.mode >= 0).sum())
        csv_times, pq_times = [], []
        for r in range(a.repeats):
            start = time.perf_counter()
            csv_path = write_csv(run, Path(tmp) / f"csv{r}")
            csv_times.append(time.perf_counter() - start)
            start = time.perf_counter()
            pq_path = write_parquet(run, Path(tmp) / f"t{r}.parquet")
            pq_times.append(time.perf_counter() - start)
        other = folder_size(run_dir, "trajectory.csv")
        csv_size, pq_size = csv_path.stat().st_size, pq_path.stat().st_size
        print(f"{run.n_robots} robots, {a.duration:g} s logged at {a.log_rate:g} Hz: {run.t.size} ticks, {rows} rows")
        print(f"{'':22}{'CSV':>14}{'Parquet':>14}")
        print(f"{'trajectory file':22}{csv_size / 1e6:>11.1f} MB{pq_size / 1e6:>11.1f} MB")
        print(f"{'run directory':22}{(csv_size + other) / 1e6:>11.1f} MB{(pq_size + other) / 1e6:>11.1f} MB")
        print(f"{'write (median)':22}{statistics.median(csv_times):>12.2f} s{statistics.median(pq_times):>12.2f} s")
        print(f"size ratio CSV/Parquet: {csv_size / pq_size:.1f}x")


if __name__ == "__main__":
    main()

"""Logging to trajectory.csv against trajectory.parquet: file size and write time.

    python bench/parquet_log.py [MISSION] [--log RATE]

Runs the mission (kinematic, no plots) once per format, then replays the CSV run's rows through
``RunWriter`` in each format, so the write time is the writer's alone (the run's wall time
includes the simulation). Prints one Markdown row per format (bench/README.md, "Logging to
Parquet").
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from fctl.cli import main
from fctl.results import load_run
from fctl.results.record import RunWriter


def replay(run_dir: Path, out: Path, fmt: str) -> float:
    """Seconds RunWriter takes to write ``run_dir``'s rows in ``fmt``."""
    run = load_run(run_dir)
    targets = [int(t) - 1 for t in run.target[0]]
    measured = ("x", "y", "theta", "v", "omega", "d", "beta", "gamma", "d_meas", "beta_meas", "d0", "beta0", "obstacle")
    ticks = [({c: getattr(run, c)[k] for c in measured} | {"lost": run.lost[k].astype(np.int64)}, run.mode[k]) for k in range(len(run.t))]
    start = time.perf_counter()
    writer = RunWriter(out, list(run.mode_names), targets, trajectory=fmt)
    for t, (cols, mode) in zip(run.t.tolist(), ticks, strict=True):
        writer.rows(t, cols, mode)
    writer.close()
    return time.perf_counter() - start


def main_() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("mission", nargs="?", default="missions/examples/thousand_platoons.mission")
    p.add_argument("--log", default="20Hz", help="rates.log of the runs (default 20Hz: every control tick)")
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for fmt in ("csv", "parquet"):
            out = root / fmt
            args = ["run", a.mission, "--out", str(out), "--no-plots", "--quiet", "--dynamics", "kinematic"]
            assert main([*args, "--trajectory", fmt, "--set", f"rates.log={a.log}", "--warn-output", "off"]) == 0
            wall = json.loads((out / "summary.json").read_text())["wall_time"]
            path = out / f"trajectory.{fmt}"
            rows = int(load_run(out).present.sum())
            write = replay(root / "csv", root / f"replay_{fmt}", fmt)
            size = path.stat().st_size
            print(f"| {fmt} | {rows:,} | {size / 1e6:.1f} MB | {size / rows:.0f} B | {write:.2f} s | {wall:.1f} s |")


if __name__ == "__main__":
    main_()

"""Batch throughput: ``--jobs 1`` against ``--jobs 2`` (target >= 1.8x), and Ray against local
on one machine (target: within 10 %), on one sweep of small kinematic runs.

    python bench/batch_scaling.py [--runs 16] [--duration 20] [--robots 4]

Each configuration runs the same sweep into a fresh folder (nothing reused), after one warm-up
run that starts the fork server (and, for Ray, after Ray has started and run a warm-up: its
start-up is printed apart). Machines here are shared and drift, so every configuration runs in
each of ``--rounds`` rounds and the best is shown; compare the ratios.
"""

from __future__ import annotations

import argparse
import logging
import tempfile
import time
from pathlib import Path

from fctl.batch import plan_batch, run_batch

MISSION = """\
mission bench
team {robots} column
dynamics kinematic
duration {duration}s
leader v=0.2 omega=0.05
neighbour noise_d=0.01 noise_beta=0.01
serial d0=0.8
"""


def sweep(mission: Path, runs: int) -> list:
    values = [f"{0.6 + 0.1 * i:.1f}" for i in range(4)]
    seeds = max(1, runs // len(values))
    return plan_batch([mission], {"serial.d0": values}, range(seeds), plots=False)


def timed(specs: list, out: Path, **kw: object) -> float:
    start = time.perf_counter()
    result = run_batch(specs, out, aggregate_plots=False, **kw)  # type: ignore[arg-type]
    wall = time.perf_counter() - start
    bad = [r for r in result.records if r.status != "ok"]
    if bad:
        raise SystemExit(f"{len(bad)} runs failed, e.g. {bad[0].run_id}: {bad[0].reason}")
    return wall


def ray_round(specs: list, root: Path, tag: str) -> tuple[float, float] | None:
    """(Ray start-up + warm-up, the sweep on Ray) with a Ray of 2 CPUs, shut down after."""
    try:
        import ray
    except ImportError:
        print("ray is not installed (pip install 'fctl[ray]'): Ray rows skipped")
        return None
    t = time.perf_counter()
    ray.init(
        num_cpus=2, include_dashboard=False, logging_level=logging.WARNING, log_to_driver=False
    )
    try:
        timed(specs[:2], root / f"raywarm{tag}", backend="ray", jobs=2)
        start_up = time.perf_counter() - t
        return start_up, timed(specs, root / f"ray{tag}", backend="ray", jobs=2)
    finally:
        # Ray's idle daemons would otherwise compete with the local runs that follow.
        ray.shutdown()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--rounds", type=int, default=2, help="best of this many rounds is shown")
    ap.add_argument("--no-ray", action="store_true")
    a = ap.parse_args()
    root = Path(tempfile.mkdtemp(prefix="fctl-bench-"))
    mission = root / "bench.mission"
    mission.write_text(MISSION.format(robots=a.robots, duration=a.duration))
    specs = sweep(mission, a.runs)
    timed(specs[:1], root / "warmup", jobs=1)

    walls: dict[str, list[float]] = {"local, jobs 1": [], "local, jobs 2": [], "ray, jobs 2": []}
    start_up: list[float] = []
    for i in range(a.rounds):
        walls["local, jobs 1"].append(timed(specs, root / f"local1-{i}", jobs=1))
        walls["local, jobs 2"].append(timed(specs, root / f"local2-{i}", jobs=2))
        on_ray = None if a.no_ray else ray_round(specs, root, f"-{i}")
        if on_ray is not None:
            start_up.append(on_ray[0])
            walls["ray, jobs 2"].append(on_ray[1])

    best = {k: min(v) for k, v in walls.items() if v}
    base = best["local, jobs 1"]
    print(
        f"{len(specs)} runs of {a.robots} robots, {a.duration:g} s kinematic, no plots; best of {a.rounds}"
    )
    print(f"{'configuration':16} {'wall s':>8} {'runs/s':>8} {'vs jobs 1':>10}")
    for name, wall in best.items():
        print(f"{name:16} {wall:8.2f} {len(specs) / wall:8.2f} {base / wall:9.2f}x")
    print(f"scaling, jobs 2 over jobs 1: {base / best['local, jobs 2']:.2f}x (target >= 1.8x)")
    if "ray, jobs 2" in best:
        ratio = best["ray, jobs 2"] / best["local, jobs 2"]
        print(
            f"ray / local wall time, jobs 2: {ratio:.2f} (target 0.90-1.10); "
            f"Ray start-up and warm-up {min(start_up):.1f} s, not counted"
        )


if __name__ == "__main__":
    main()

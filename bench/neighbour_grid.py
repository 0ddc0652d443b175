"""Sensing time per sample of the pairwise sensors, all pairs (dense) against the grid.

    PYTHONPATH=<checkout> python bench/neighbour_grid.py [--robots 1000 5000 10000] [--repeats 3]

Robots on a square lattice 0.8 m apart (thousand_platoons' spacing, so the neighbours in range
stay the same whatever N), random headings. Per sample: the neighbour list (range 3 m,
240 deg: the neighbour sensor's defaults, line of sight on) and the registered ``range``,
``bearing`` and ``relpos`` sensors (range 3 m), each timed as its ``rays`` plus its read with
every sight line reaching its robot: the search and the per-pair arithmetic, not the backend's
ray casts. Each case runs in its own process, so its peak memory (max RSS) is its own; dense
cases whose (N, N) arrays would not fit are skipped (``--dense-up-to``).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
from typing import Any

import numpy as np

KINDS = ("neighbours", "range", "bearing", "relpos")


def _poses(n: int) -> np.ndarray:
    side = math.ceil(math.sqrt(n))
    k = np.arange(n)
    rng = np.random.default_rng(0)
    return np.column_stack([0.8 * (k % side), 0.8 * (k // side), rng.uniform(-math.pi, math.pi, n)])


def _neighbours(poses: np.ndarray) -> Any:
    from fctl.engine.neighbours import NeighbourListSensor
    from fctl.scenario.spec import NeighbourSensor

    n = len(poses)
    model = NeighbourListSensor(NeighbourSensor(noise_d=0.01), n, 0.1, 0.1, np.random.default_rng(1))
    bodies = np.arange(n)

    def once() -> int:
        model.rays(poses)
        uid = bodies[model._pairs[1]]  # every sight line reaches its robot
        return int(model.update(poses, uid, bodies).mask.sum())

    return once


def _registered(kind: str, poses: np.ndarray) -> Any:
    from fctl.registry.sensors import Sample, SensorSetup, SensorSpec, get_sensor

    n = len(poses)
    one = np.ones(n)
    setup = SensorSetup(n=n, targets=np.arange(n) - 1, radius=0.1 * one, mount_x=0.0 * one, height=0.1 * one,
                        obstacle_x=0.0 * one, obstacle_height=0.1 * one, bodies=np.arange(n), period=0.05)  # fmt: skip
    s = SensorSpec("s", kind, {"range": 3.0, "noise": 0.01}).values(n)
    sensor = get_sensor(kind)
    rng = np.random.default_rng(2)
    assert sensor.read is not None
    read = sensor.read

    rays = sensor.rays(setup, s, poses) if sensor.rays else None
    hits = None
    if rays is not None:  # every sight line reaches the robot at its end (found once: untimed)
        at = {(float(x), float(y)): b for b, (x, y) in enumerate(poses[:, :2])}
        hits = np.array([at[(float(x), float(y))] for x, y in rays[1][:, :2]])

    def once() -> int:
        if sensor.rays:
            sensor.rays(setup, s, poses)
        got = read(setup, s, Sample(t=0.0, poses=poses, hit_body=hits, hit_fraction=None, rng=rng, previous={}, memory={}))
        return int(got["count"].sum())

    return once


def one_case(kind: str, n: int, dense: bool, repeats: int) -> dict[str, Any]:
    import fctl.engine.neighbours
    import fctl.sensing.pairs

    if dense:  # the all-pairs path at any size
        fctl.engine.neighbours.GRID_FROM = n + 1  # type: ignore[attr-defined]
        fctl.sensing.pairs.GRID_FROM = n + 1  # type: ignore[attr-defined]
    poses = _poses(n)
    once = _neighbours(poses) if kind == "neighbours" else _registered(kind, poses)
    times, measured = [], 0
    for _ in range(repeats):
        start = time.perf_counter()
        measured = once()
        times.append(time.perf_counter() - start)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
    return {"kind": kind, "n": n, "dense": dense, "ms": 1e3 * min(times), "per_robot": measured / n, "peak_mb": peak}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", type=int, nargs="+", default=[1000, 5000, 10000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dense-up-to", type=int, default=5000, help="largest team timed densely")
    parser.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    parser.add_argument("--one", nargs=3, metavar=("KIND", "N", "DENSE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        kind, n, dense = args.one
        print(json.dumps(one_case(kind, int(n), dense == "1", args.repeats)))
        return
    print("| sensor | N | neighbours per robot | dense ms/sample | grid ms/sample | dense peak MB | grid peak MB |")
    print("|---|---|---|---|---|---|---|")
    for kind in args.kinds:
        for n in args.robots:
            row: dict[bool, dict[str, Any]] = {}
            for dense in (True, False):
                if dense and n > args.dense_up_to:
                    continue
                cmd = [sys.executable, __file__, "--one", kind, str(n), "1" if dense else "0", "--repeats", str(args.repeats)]
                row[dense] = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
            d, g = row.get(True), row[False]
            if d is not None and d["per_robot"] != g["per_robot"]:
                raise SystemExit(f"{kind} at {n}: dense measured {d['per_robot']} per robot, grid {g['per_robot']}")
            dense_ms = f"{d['ms']:.1f}" if d else "-"
            dense_mb = f"{d['peak_mb']:.0f}" if d else "-"
            print(f"| {kind} | {n} | {g['per_robot']:.1f} | {dense_ms} | {g['ms']:.1f} | {dense_mb} | {g['peak_mb']:.0f} |", flush=True)


if __name__ == "__main__":
    main()

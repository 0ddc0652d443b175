"""Where a physics tick's time goes, against a baseline configuration, in one run.

    python bench/physics.py [--robots 4,32,128] [--seconds 10] [--repeats 3] [--baseline 240,10]

The scene is ../shared/perf/side_by_side.sh's: N robots in a square grid 0.8 m apart (``team N
grid spacing=0.8``), a serial chain behind a leader driving at 0.1 m/s, a 16-ray 180-degree 1.5 m
obstacle sensor and the neighbour sensor at 20 Hz, 20 Hz control, an empty world with a ground
plane. Two configurations of that mission run alternately, ``--repeats`` times each, and the
table gives the medians: ``default``, the engine's physics defaults (no ``rates physics=`` in the
mission), and ``baseline``, the same mission with ``rates physics=R solver_iterations=I`` from
``--baseline R,I`` (240 Hz and 10 iterations, the defaults before issue 12).

Each run is a ``fctl.Simulation`` with no run directory and ``keep_arrays=False``, so a tick is
the tick loop alone. The PyBullet-facing functions are wrapped with timers (this process's CPU
time, ``time.process_time``; the machines are shared, so wall time would count the other jobs):

- ``step``: ``pybullet.stepSimulation``, every substep of the tick (timed as the physics
  dynamics' ``advance`` less its reads and writes, so that it takes two clock readings a tick,
  not two per substep);
- ``reads``: ``fctl.sim.build.read_poses`` (``getBasePositionAndOrientation`` per robot and the
  inertial-frame maths);
- ``writes``: ``fctl.sim.build.drive`` (``setJointMotorControlArray`` per robot);
- ``rays``: ``fctl.sim.rays.cast`` (one ``rayTestBatch`` and unpacking its results);
- ``fctl``: the rest of the tick, fctl's own Python and numpy (sensing, automaton, laws,
  saturation, safety check, records), the tick's total less the four above.

A clock reading costs 1-2.5 us here (more under load); there are eight a tick, in the parts. ``build`` is the scene's construction (``reset``: connect, world, URDFs, first sensing),
once per run, in seconds; ``RTF`` is simulated seconds per CPU second of build plus loop, as the
side-by-side script's ``wall_time`` (which is wall time, so lower on a loaded machine).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
# Run as a script, this folder comes first on sys.path: it is dropped (no bench script may shadow
# a library module), and fctl comes from this checkout, whatever PYTHONPATH says.
sys.path[:] = [str(ROOT)] + [e for e in sys.path if Path(e or ".").resolve() != ROOT / "bench"]

PARTS = ("step", "reads", "writes", "rays")


def mission_text(n: int, seconds: float, rates: tuple[float, int] | None) -> str:
    """The side-by-side scene (../shared/perf/side_by_side.sh), optionally with physics rates."""
    physics = "" if rates is None else f" physics={rates[0]:g}Hz solver_iterations={rates[1]}"
    return f"""mission peer{n}
world empty
team {n} grid spacing=0.8
leader v=0.1 omega=0
duration {seconds:g}s
neighbour range=3 fov=240deg
obstacle rays=16 fov=180deg range=1.5 rate=20Hz
rates control=20Hz log=20Hz{physics}
serial d0=0.8 beta0=0deg k=0.5
"""


def run_once(n: int, seconds: float, rates: tuple[float, int] | None, tmp: Path) -> dict[str, Any]:
    """One run of the scene: CPU seconds per part, the loop's total and the build's."""
    import fctl
    from fctl.engine import Simulation
    from fctl.sim import build, rays
    from fctl.sim.dynamics import PhysicsDynamics

    path = tmp / f"peer{n}.mission"
    path.write_text(mission_text(n, seconds, rates))
    scenario = fctl.compile(path).scenario
    spent = dict.fromkeys(PARTS, 0.0)
    clock = time.process_time

    def timed(key: str, f: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t0 = clock()
            try:
                return f(*args, **kwargs)
            finally:
                spent[key] += clock() - t0

        return wrapper

    originals = (PhysicsDynamics.advance, build.read_poses, build.drive, rays.cast)
    PhysicsDynamics.advance = timed("step", originals[0])  # type: ignore[method-assign]
    build.read_poses = timed("reads", originals[1])
    build.drive = timed("writes", originals[2])
    rays.cast = timed("rays", originals[3])
    try:
        sim = Simulation(scenario, keep_arrays=False)
        t0 = clock()
        sim.reset()
        t1 = clock()
        for key in spent:  # what the build's first sensing and pose read cost belongs to it
            spent[key] = 0.0
        while not sim.done:
            sim.step()
        t2 = clock()
        sim.close()
    finally:
        PhysicsDynamics.advance, build.read_poses, build.drive, rays.cast = originals  # type: ignore[method-assign]
    ticks = round(seconds * scenario.timing.control_rate)
    spent["step"] -= spent["reads"] + spent["writes"]  # advance = writes, substeps, reads
    out = {key: spent[key] / ticks for key in PARTS}
    out["total"] = (t2 - t1) / ticks
    out["fctl"] = out["total"] - sum(out[key] for key in PARTS)
    out["build"] = t1 - t0
    out["rtf"] = seconds / (t2 - t0)
    return out


def table(robots: list[int], seconds: float, repeats: int, baseline: tuple[float, int]) -> None:
    import tempfile

    from fctl.scenario.spec import Timing

    default = (Timing.physics_rate, Timing.solver_iterations)
    configs: dict[str, tuple[float, int] | None] = {"baseline": baseline, "default": None}
    names = {
        key: f"{r[0]:g} Hz, {r[1]} it" for key, r in (("baseline", baseline), ("default", default))
    }
    cols = ("total", *PARTS, "fctl")
    print(
        f"physics tick, CPU ms per control tick (medians of {repeats}); {seconds:g} s of the "
        "side-by-side scene per run"
    )
    print(
        "| N | configuration | total | step | reads | writes | rays | fctl | build s | RTF (CPU) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in robots:
            runs: dict[str, list[dict[str, Any]]] = {key: [] for key in configs}
            for _ in range(repeats):  # alternating, so both see the same load
                for key, rates in configs.items():
                    runs[key].append(run_once(n, seconds, rates, Path(tmp)))
            med = {
                key: {c: statistics.median(r[c] for r in rs) for c in (*cols, "build", "rtf")}
                for key, rs in runs.items()
            }
            for key in configs:
                m = med[key]
                cells = " | ".join(f"{1e3 * m[c]:.3f}" for c in cols)
                print(
                    f"| {n} | {key} ({names[key]}) | {cells} | {m['build']:.3f} | {m['rtf']:.1f}x |"
                )
            b, d = med["baseline"], med["default"]
            ratios = " | ".join(f"{d[c] / b[c]:.2f}" if b[c] > 0 else "-" for c in cols)
            print(
                f"| {n} | default / baseline | {ratios} | {d['build'] / b['build']:.2f} | "
                f"{d['rtf'] / b['rtf']:.2f} |"
            )
            sys.stdout.flush()


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--robots", default="4,32,128", help="team sizes, comma-separated")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--baseline",
        default="240,10",
        help="RATE,ITERATIONS of the baseline configuration (default: before issue 12)",
    )
    a = ap.parse_args()
    rate, iterations = a.baseline.split(",")
    table(
        [int(x) for x in a.robots.split(",")],
        a.seconds,
        a.repeats,
        (float(rate), int(iterations)),
    )


if __name__ == "__main__":
    main()

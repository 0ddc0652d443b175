"""Every shipped mission run in an emptied PyBullet client against the same run in a new one.

    python bench/spare_agreement.py [--dynamics kinematic|physics] [--duration 20]

``fctl.sim.backend.SpareClients`` builds a registry's next run into the client of one that
ended, emptied with ``resetSimulation``, instead of connecting a new one (an environment's
resets). This checks that every shipped mission on PyBullet, in the dynamics given and cut to
``--duration`` seconds, gives the same arrays (poses, commands, measurements, modes, lost flags,
bit for bit) and the same events either way: first each alone, then all of them one after
another through one registry, in reverse order, so that each builds into the client the mission
before it emptied. Prints the missions that differ, a count and the connects the registry's
runs made (one: the others built into the spare); exits 1 if any differs.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from fctl.dsl import compile_mission
from fctl.engine.backend import release_scenes
from fctl.engine.results import Results
from fctl.engine.simulation import Simulation
from fctl.errors import FctlError
from fctl.scenario.spec import Scenario
from fctl.sim import build

ROOT = Path(__file__).resolve().parent.parent
ARRAYS = ("poses", "v", "omega", "d_meas", "beta_meas", "gamma_meas", "mode", "lost")


def shipped(dynamics: str, duration: float) -> list[tuple[str, Scenario]]:
    out = []
    for path in sorted((ROOT / "missions").rglob("*.mission")):
        try:
            sc = compile_mission(path, {"dynamics": dynamics}).scenario
        except FctlError:  # a mission that refuses this dynamics mode (a drive without physics)
            continue
        if sc.simulator == "pybullet":
            out.append((str(path.relative_to(ROOT)), dataclasses.replace(sc, duration=min(duration, sc.duration))))
    return out


def same(a: Results, b: Results) -> bool:
    return all(np.asarray(getattr(a, k)).tobytes() == np.asarray(getattr(b, k)).tobytes() for k in ARRAYS) and a.events == b.events


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dynamics", default="kinematic")
    ap.add_argument("--duration", type=float, default=20.0)
    a = ap.parse_args()
    missions = shipped(a.dynamics, a.duration)
    alone = {name: Simulation(sc, keep_arrays=True).run() for name, sc in missions}
    scenes: dict[object, object] = {}
    differ = []
    connects, connect = [0], build.connect

    def counted(*args: object) -> int:
        connects[0] += 1
        return connect(*args)  # type: ignore[arg-type]

    build.connect = counted  # type: ignore[assignment]
    for name, sc in reversed(missions):
        sim = Simulation(sc, keep_arrays=True)
        sim.share_scenes(scenes)
        if not same(sim.run(), alone[name]):
            differ.append(name)
            print(f"differs: {name}")
    release_scenes(scenes)
    print(f"{len(missions) - len(differ)} of {len(missions)} missions the same ({a.dynamics}, {a.duration:g} s); "
          f"{connects[0]} connect(s) for the runs through the registry")  # fmt: skip
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()

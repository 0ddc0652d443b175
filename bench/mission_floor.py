"""A mission's tick against the raw floor of its own PyBullet work (issue 20: fig7 <= 2.0x).

    python bench/mission_floor.py [--mission missions/paper/fig7_switching.mission]
                                  [--dynamics kinematic] [--repeats 5] [--kernels numpy,numba]

bench/overhead.py's raw loop rebuilds a synthetic scene's PyBullet calls by hand; a shipped
mission has worlds, sensors and modes that loop does not know. Here the floor is taken from fctl
itself: one run of the mission with every ``pybullet`` function wrapped records each call it
makes during the ticks (arguments as fctl passed them, e.g. the ray lists of ``rayTestBatch``);
then a fresh ``Simulation`` of the same scenario builds the same scene (same body ids) and only
those recorded calls are replayed into its client, in order, with nothing else around them. That
is the least any simulator doing this PyBullet work pays: fctl's tick (no run directory,
``keep_arrays=False``; the loop of ``Simulation.run``, which ``fctl run`` steps, and ``step``,
which also copies each tick's observation out for a caller stepping by hand) over the replay,
CPU time of this process, first to last tick, scene building excluded from both. fctl runs and
replays alternate; medians of ``--repeats`` and the spread of the ratios of each pair.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from fctl.dsl import compile_mission
from fctl.engine.simulation import Simulation, heap_frozen
from fctl.scenario.spec import Scenario
from fctl.sim.quiet import import_pybullet

ROOT = Path(__file__).resolve().parent.parent
p = import_pybullet()
Call = tuple[Callable[..., Any], tuple[Any, ...], dict[str, Any]]


class Patched:
    """Every public function of the pybullet module wrapped by ``wrap`` while in the block."""

    def __init__(self, wrap: Callable[[str, Callable[..., Any]], Callable[..., Any]]) -> None:
        self.wrap = wrap
        self.saved = {n: f for n, f in vars(p).items() if callable(f) and not n.startswith("_") and not isinstance(f, type)}

    def __enter__(self) -> None:
        for name, fn in self.saved.items():
            setattr(p, name, self.wrap(name, fn))

    def __exit__(self, *exc: object) -> None:
        for name, fn in self.saved.items():
            setattr(p, name, fn)


def connected(sc: Scenario) -> tuple[Simulation, int]:
    """A reset simulation and the PyBullet client its reset connected."""
    clients: list[int] = []

    def wrap(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        if name != "connect":
            return fn
        return lambda *a, **k: clients.append(fn(*a, **k)) or clients[-1]

    sim = Simulation(sc, keep_arrays=False)
    with Patched(wrap):
        sim.reset()
    if len(clients) != 1:
        raise SystemExit(f"expected one PyBullet client per run, saw {len(clients)}")
    return sim, clients[0]


def record(sc: Scenario) -> tuple[list[list[Call]], int]:
    """The PyBullet calls of each tick of one run, and the client they went to."""
    sim, client = connected(sc)
    ticks: list[list[Call]] = []

    def wrap(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def recorded(*a: Any, **k: Any) -> Any:
            # Arrays copied: fctl may pass views of buffers it writes again next tick (its rays).
            ticks[-1].append((fn, tuple(_kept(x) for x in a), {n: _kept(x) for n, x in k.items()}))
            return fn(*a, **k)

        return recorded

    with Patched(wrap):
        while not sim.done:
            ticks.append([])
            sim.step()
    sim.close()
    return ticks, client


def _kept(value: Any) -> Any:
    return value.copy() if isinstance(value, np.ndarray) else value


def replay_cpu(sc: Scenario, ticks: list[list[Call]], client: int) -> float:
    """CPU ms per tick of the recorded calls alone, on a fresh copy of the scene."""
    sim, fresh = connected(sc)
    calls = [[(fn, a, {**k, "physicsClientId": fresh} if k.get("physicsClientId") == client else k) for fn, a, k in t] for t in ticks]
    start = time.process_time()
    for tick in calls:
        for fn, a, k in tick:
            fn(*a, **k)
    used = time.process_time() - start
    sim.close()
    return 1e3 * used / len(ticks)


def fctl_cpu(sc: Scenario, observed: bool = False) -> float:
    """CPU ms per tick of fctl's loop alone: ``Simulation.run``'s (``advance`` in
    ``heap_frozen``, what ``fctl run`` steps), or with ``observed`` ``step``'s, which also
    copies out each tick's ``Observation`` (what a caller stepping the run by hand gets)."""
    sim = Simulation(sc, keep_arrays=False)
    sim.reset()
    tick = sim.step if observed else sim.advance
    # Simulation.run steps inside heap_frozen (the heap made before the run left out of the
    # collector's scans); a caller stepping by hand has no such block.
    with contextlib.nullcontext() if observed else heap_frozen():
        ticks, start = 0, time.process_time()
        while not sim.done:
            tick()
            ticks += 1
        used = time.process_time() - start
    sim.close()
    return 1e3 * used / ticks


def main() -> None:
    from fctl import fast

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mission", type=Path, default=ROOT / "missions" / "paper" / "fig7_switching.mission")
    ap.add_argument("--dynamics", default="kinematic")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--kernels", default="numpy,numba", help="fctl tick paths (FCTL_KERNEL) to time")
    a = ap.parse_args()
    sc = compile_mission(a.mission, {"dynamics": a.dynamics}).scenario
    ticks, client = record(sc)
    per_tick = sum(map(len, ticks)) / len(ticks)
    names = sorted({fn.__name__ for t in ticks for fn, _, _ in t})
    print(f"{a.mission.name}, {a.dynamics}: {len(ticks)} ticks, {per_tick:.1f} PyBullet calls a tick ({', '.join(names)})")
    kernels = [k for k in a.kernels.split(",") if k and (k == "numpy" or fast._load())]
    # Each kernel's tick as `fctl run` steps it (advance) and as a caller stepping by hand gets
    # it (step: the observation copied out as well).
    loops = [(kernel, observed) for kernel in kernels for observed in (False, True)]
    floor: list[float] = []
    own: dict[tuple[str, bool], list[float]] = {key: [] for key in loops}
    for _ in range(a.repeats):
        for kernel, observed in loops:
            floor.append(replay_cpu(sc, ticks, client))
            with fast.using(kernel):
                own[(kernel, observed)].append(fctl_cpu(sc, observed))
    print(f"floor (recorded calls replayed): {statistics.median(floor):.3f} ms CPU a tick [{min(floor):.3f}, {max(floor):.3f}]")
    for (kernel, observed), ms in own.items():
        # Each fctl run against the replay just before it.
        pairs = [f / r for f, r in zip(ms, floor[loops.index((kernel, observed)) :: len(loops)], strict=True)]
        loop = "step (observed)" if observed else "run (advance)  "
        print(
            f"fctl {kernel:6} {loop}: {statistics.median(ms):.3f} ms CPU a tick, ratio {statistics.median(pairs):.2f} "
            f"[{min(pairs):.2f}, {max(pairs):.2f}] (target 2.0)"
        )

if __name__ == "__main__":
    main()

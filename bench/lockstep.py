"""Groups of runs in one process (``fctl batch --group``): issue 12's targets A, B and C.

    python bench/lockstep.py [--runs 64] [--duration 60] [--rounds 2] [--group 32] [--kernels numpy,numba]
                             [--today /work/main] [--before DIR] [--ticks 400] [--repeats 3] [--skip-batch]

A (batch throughput): one sweep of ``--runs`` runs of a 4-robot kinematic mission (4 gains x
seeds, ``--duration`` s, no plots, ``--jobs 1``), made by ``fctl batch`` in a fresh folder with
``--group 1`` (a process per run: the path every batch took before groups) and ``--group N``,
alternating, ``--rounds`` times; with ``--before DIR`` the same ``--group N`` batches of that
checkout too (what a change did to the group itself); with ``--today DIR`` also by that checkout's ``fctl batch``
(``PYTHONPATH=DIR``, e.g. the main branch before groups). Wall time of the whole command
(process start, imports, runs, results.csv); the ratio to read is grouped over alone. Where
a cgroup v1 cpuacct hierarchy is writable (``/sys/fs/cgroup/cpuacct``), also the CPU time of the
whole batch (the command, its fork server and every worker, which inherit the cgroup): other
sessions' load on the shared cores moves the wall time by 20 % between rounds, the CPU time
much less.

B and C (tick cost): ``bench/overhead.py``'s 4-robot kinematic scene (its raw PyBullet loop is
the floor) run alone (C: one run, as ``overhead.py`` measures it) and as a group of ``--group``
copies with different seeds stepped together (B: the group's CPU time per tick over its size,
i.e. per scenario), each against the raw loop replaying the same trajectory, back to back,
medians of ``--repeats``. CPU time of this process (``time.process_time``), first to last tick.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import overhead  # noqa: E402  (bench/overhead.py: the scene and the raw loop)

ROOT = Path(__file__).resolve().parent.parent

MISSION = """\
mission lockstep_bench
team 4 column spacing=0.8
dynamics kinematic
duration {duration}s
leader v=0.2 omega=0.05
neighbour noise_d=0.01 noise_beta=0.01
serial d0=0.8
"""


CPUACCT = Path("/sys/fs/cgroup/cpuacct")  # cgroup v1's CPU accounting, where writable
CPU: list[float | None] = []  # CPU seconds of each batch_wall command and every process it started


def _cpu_group() -> Path | None:
    """A fresh cpuacct cgroup for one command: the batch, its fork server and every worker are
    in it (children inherit it), so its usage is the whole batch's CPU time. None where there
    is no writable cgroup v1 cpuacct hierarchy (then only wall times are reported)."""
    here = CPUACCT / f"fctl-bench-{os.getpid()}-{len(CPU)}"
    try:
        here.mkdir()
    except OSError:
        return None
    return here


def batch_wall(mission: Path, runs: int, group: int | None, pythonpath: Path, kernel: str | None = None) -> float:
    gains = ["0.4", "0.5", "0.6", "0.7"]
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [
            sys.executable, "-m", "fctl", "batch", str(mission), "--set", "serial.k=" + ",".join(gains),
            "--seeds", str(max(1, runs // len(gains))), "--jobs", "1", "--no-plots", "--quiet",
            "--out", str(Path(tmp) / "out"),
        ]  # fmt: skip
        if group is not None:
            cmd += ["--group", str(group)]
        env = dict(os.environ, PYTHONPATH=str(pythonpath))
        if kernel is not None:
            env["FCTL_KERNEL"] = kernel
        cg = _cpu_group()
        join = (lambda: (cg / "tasks").write_text(str(os.getpid()))) if cg is not None else None
        start = time.perf_counter()
        subprocess.run(cmd, check=True, env=env, cwd=tmp, stdout=subprocess.DEVNULL, preexec_fn=join)
        wall = time.perf_counter() - start
        CPU.append(int((cg / "cpuacct.usage").read_text()) / 1e9 if cg is not None else None)
        if cg is not None:
            for _ in range(50):  # empty once the fork server has gone too
                try:
                    cg.rmdir()
                    break
                except OSError:
                    time.sleep(0.1)
        return wall


def target_a(args: argparse.Namespace) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        mission = Path(tmp) / "lockstep_bench.mission"
        mission.write_text(MISSION.format(duration=args.duration))
        configs: list[tuple[str, int | None, Path, str | None]] = []
        for kernel in args.kernels.split(","):
            if not args.skip_group1:
                configs.append((f"group 1 {kernel}", 1, ROOT, kernel))
            configs.append((f"group {args.group} {kernel}", args.group, ROOT, kernel))
            if args.before:  # the same group on an earlier checkout: what the group itself gained
                configs.append((f"group {args.group} {kernel} before", args.group, Path(args.before), kernel))
        if args.today:
            configs.insert(0, ("today", None, Path(args.today), None))
        times: dict[str, list[float]] = {c[0]: [] for c in configs}
        cpu: dict[str, list[float | None]] = {c[0]: [] for c in configs}
        for _ in range(args.rounds):
            for name, group, path, kernel in configs:
                times[name].append(batch_wall(mission, args.runs, group, path, kernel))
                cpu[name].append(CPU[-1])
                used = f", {CPU[-1]:.2f} s CPU" if CPU[-1] is not None else ""
                print(f"  {name}: {times[name][-1]:.2f} s{used}", flush=True)
    print(f"\nA: {args.runs} runs x {args.duration:g} s, 4 robots, kinematic, --jobs 1, no plots; wall s, median of {args.rounds}")
    base = statistics.median(times[configs[0][0]])
    measured = all(x is not None for xs in cpu.values() for x in xs)
    base_cpu = statistics.median(cpu[configs[0][0]]) if measured else 0.0  # type: ignore[type-var]
    for name, *_ in configs:
        med = statistics.median(times[name])
        line = f"  {name:>15}: {med:7.2f} s  {args.runs / med:6.2f} runs/s  throughput x{base / med:.2f} of {configs[0][0]}"
        if measured:
            med_cpu = statistics.median(cpu[name])  # type: ignore[type-var]
            line += f"  | CPU {med_cpu:6.2f} s  x{base_cpu / med_cpu:.2f}"
        print(line)


def group_tick_cpu(sc: Any, k: int) -> float:
    """CPU ms per tick of a group of k copies of ``sc`` (seeds 0..k-1), per scenario."""
    from fctl.engine.group import SimulationGroup
    from fctl.engine.observers import ProgressObserver
    from fctl.engine.simulation import Simulation

    stamps: list[float] = []
    sims = [
        Simulation(
            dataclasses.replace(sc, seed=i), keep_arrays=False,
            observers=[ProgressObserver(lambda t, d: stamps.append(time.process_time()))] if i == 0 else [],
        )
        for i in range(k)
    ]  # fmt: skip
    outcomes = SimulationGroup(sims).run()
    assert all(not isinstance(o, BaseException) for o in outcomes), outcomes
    return 1e3 * (stamps[-1] - stamps[0]) / (len(stamps) - 1) / k


def targets_bc(args: argparse.Namespace) -> None:
    from fctl import fast

    sc = overhead.scenario(4, "kinematic", args.ticks)
    _, results = overhead.time_fctl(sc, keep=True)
    trajectory = results.poses
    kernels = args.kernels.split(",")
    rows: dict[str, list[float]] = {"raw": []}
    for _ in range(args.repeats):
        for kernel in kernels:
            with fast.using(kernel):
                rows["raw"].append(overhead.time_raw_kinematic(sc, trajectory)[1])
                rows.setdefault(f"alone {kernel}", []).append(overhead.time_fctl(sc)[0][1])
                rows["raw"].append(overhead.time_raw_kinematic(sc, trajectory)[1])
                rows.setdefault(f"group {kernel}", []).append(group_tick_cpu(sc, args.group))
    raw = statistics.median(rows["raw"])
    print(f"\nB, C: overhead.py's scene, 4 robots, kinematic, {args.ticks} ticks; CPU ms per tick per scenario, medians of {args.repeats}")
    print(f"  raw PyBullet loop            : {raw:.3f}")
    for kernel in kernels:
        alone = statistics.median(rows[f"alone {kernel}"])
        group = statistics.median(rows[f"group {kernel}"])
        print(f"  C: one run alone, {kernel:6}     : {alone:.3f}  ratio {alone / raw:.2f} (target 2.0)")
        print(f"  B: a group of {args.group:<3}, {kernel:6} : {group:.3f}  ratio {group / raw:.2f} (target 1.3)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--group", type=int, default=32)
    ap.add_argument("--today", help="a checkout whose fctl batch is the baseline (PYTHONPATH)")
    ap.add_argument("--before", help="a checkout whose --group batches run too, alternating (PYTHONPATH)")
    ap.add_argument("--ticks", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-batch", action="store_true", help="only targets B and C")
    ap.add_argument("--skip-group1", action="store_true", help="A without the --group 1 batches")
    ap.add_argument(
        "--kernels", default="numpy,numba", help="fctl tick paths (FCTL_KERNEL) to measure, e.g. numpy,numba"
    )
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} at the start")
    if not args.skip_batch:
        target_a(args)
    targets_bc(args)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} at the end")


if __name__ == "__main__":
    main()

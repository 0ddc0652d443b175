"""The swarm scaling table (issue 21): real-time factor, cost per robot-tick and peak memory
against the team size, on the native 2-D backend and on PyBullet, kinematic, with the default
sensors (16-ray 180-degree 1.5 m obstacle fan and the neighbour sensor with its line of sight,
both at the 20 Hz control rate).

    PYTHONPATH=$PWD python bench/swarm_scaling.py                       # the table of bench/README.md
    PYTHONPATH=$PWD python bench/swarm_scaling.py --sizes 4 100 --pybullet-max 100
    PYTHONPATH=$PWD python bench/swarm_scaling.py --write 1000 /tmp/m.mission  # the mission alone
    PYTHONPATH=$PWD python bench/swarm_scaling.py --sizes 1000 --seconds 1000=30  # 30 and 60 s at 1,000

The mission is missions/examples/thousand_platoons.mission with ``team N platoons``, an open world
whose bounds hold the team (``open_world``: open_field's bounds hold 1,000 robots), and its own
9-ray 10 Hz fan removed (so the defaults above), logged at 1 Hz to trajectory.parquet (``--trajectory csv``
for trajectory.csv) and checked for collisions at
5 Hz, as the mission says. Each point is ``fctl run`` in a fresh process
(``--no-plots --quiet``), twice: for D and for 2D simulated seconds. The whole-run real-time
factor is 2D over the longer run's summary ``wall_time`` (the tick loop with scene building and
the run files' start and end); the steady figures come from the difference of the two runs,
which cancels those fixed costs: cost per robot-tick = (wall(2D) - wall(D)) / (ticks of D x
robots), steady real-time factor = D / (wall(2D) - wall(D)). Peak memory is the longer run's
process maximum resident set (``getrusage``), start-up and all. The machine is shared:
compare the numbers of one run. ``--cpu`` adds the steady figures from the two processes' CPU
time (user + system, ``getrusage``) instead of their wall time: on a machine other jobs load,
a difference of wall times swings by a factor of two from one try to the next, CPU time far less.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "missions" / "examples" / "thousand_platoons.mission"
# Simulated seconds per team size: long enough for a steady tick, short enough to finish.
DURATION = {4: 20.0, 100: 10.0, 1_000: 5.0, 10_000: 3.0, 100_000: 1.0}


def mission_text(n: int, world: str | None = None) -> str:
    lines = MISSION.read_text().splitlines()
    out = [f"team {n} platoons size=10 spacing=0.8" if line.startswith("team ") else line for line in lines]
    if world is not None:
        out = [f'world "{world}"' if line.startswith("world ") else line for line in out]
    return "\n".join(line for line in out if not line.startswith("obstacle ")) + "\n"


def written_missions(folder: Path, sizes: list[int]) -> Iterator[tuple[int, Path]]:
    """Each size and the swarm mission for it, written into ``folder`` (swarm_tick.py,
    cast_threads.py)."""
    for n in sizes:
        path = folder / f"swarm{n}.mission"
        path.write_text(mission_text(n))
        yield n, path


def open_world(folder: Path, n: int) -> Path:
    """An open world whose bounds hold the team and the ground it covers, so that no robot of
    a large team (beyond worlds/open_field.yaml's) is an out-of-bounds event at every check."""
    from fctl.dsl import compile_mission

    probe = folder / "probe.mission"
    probe.write_text(mission_text(n))
    poses = compile_mission(probe).scenario.team.poses
    xs, ys = [p[0] for p in poses], [p[1] for p in poses]
    margin = 30.0  # m: more than the leader drives in the longest run of the table
    path = folder / "swarm_open.yaml"
    path.write_text(
        "name: swarm_scaling_open\nground: true\n"
        f"bounds: {{xmin: {min(xs) - margin:.1f}, xmax: {max(xs) + margin:.1f}, ymin: {min(ys) - margin:.1f}, ymax: {max(ys) + margin:.1f}}}\n"
    )
    return path


def point(n: int, simulator: str, duration: float, trajectory: str = "parquet") -> dict[str, float | int | str]:
    """One run in this process (the child of ``measure``), its figures as a dict."""
    from fctl.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "swarm.mission"
        path.write_text(mission_text(n, open_world(Path(tmp), n).name))
        start = time.perf_counter()
        argv = ["run", str(path), "--simulator", simulator, "--duration", f"{duration:g}s", "--out", f"{tmp}/run", "--no-plots", "--quiet", "--trajectory", trajectory]
        status = main(argv)
        process_wall = time.perf_counter() - start
        if status not in (0, 1):  # 1: an expectation failed, the run itself is whole
            raise SystemExit(f"fctl run exited {status}")
        summary = json.loads((Path(tmp) / "run" / "summary.json").read_text())
    return {
        "robots": n, "simulator": simulator, "status": status, "simulated_s": summary["simulated_time"],
        "wall_s": summary["wall_time"], "process_wall_s": process_wall,
        "rtf": summary["simulated_time"] / summary["wall_time"],
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "cpu_s": _cpu_seconds(),
    }  # fmt: skip


def _cpu_seconds() -> float:
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime


def measure(n: int, simulator: str, duration: float, timeout: float, trajectory: str) -> dict[str, float | int | str] | str:
    """One point in a fresh process: its figures, or why there are none."""
    cmd = [sys.executable, __file__, "--point", str(n), simulator, str(duration), trajectory]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return f"stopped after {timeout:g} s"
    if done.returncode != 0:
        errors = [line for line in done.stderr.splitlines() if "error:" in line]
        return errors[0].split("error: ", 1)[1] if errors else done.stderr.strip()[-300:]
    result: dict[str, float | int | str] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="*", default=sorted(DURATION))
    ap.add_argument("--pybullet-max", type=int, default=1_000, help="largest team run on PyBullet too")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds a point may take")
    ap.add_argument("--trajectory", choices=("parquet", "csv"), default="parquet", help="the trajectory file the runs log")
    ap.add_argument("--point", nargs=4, help=argparse.SUPPRESS)
    ap.add_argument("--cpu", action="store_true", help="add the steady figures from CPU time")
    ap.add_argument("--write", nargs=2, metavar=("N", "PATH"), help="write the mission for N robots to PATH and stop")
    ap.add_argument("--seconds", nargs="*", default=[], metavar="N=D", help="simulate D (and 2D) seconds at N robots instead of the table's")
    a = ap.parse_args()
    durations = dict(DURATION)
    for item in a.seconds:
        n, _, d = item.partition("=")
        durations[int(n)] = float(d)
    if a.write:
        Path(a.write[1]).write_text(mission_text(int(a.write[0])))
        return
    if a.point:
        print(json.dumps(point(int(a.point[0]), a.point[1], float(a.point[2]), a.point[3])))
        return
    cpu_head, cpu_rule = (" steady real-time factor (CPU) | steady CPU us per robot-tick |", "---|---|") if a.cpu else ("", "")
    print("| robots | simulator | simulated s (D, 2D) | wall s (2D run) | real-time factor (2D run) "
          f"| steady real-time factor | steady us per robot-tick | peak RSS MB | process wall s (2D) |{cpu_head}")
    print(f"|---|---|---|---|---|---|---|---|---|{cpu_rule}")
    for n in a.sizes:
        duration = durations.get(n, 2.0)
        for simulator in ("native", "pybullet"):
            if simulator == "pybullet" and n > a.pybullet_max:
                continue
            short = measure(n, simulator, duration, a.timeout, a.trajectory)
            long = short if isinstance(short, str) else measure(n, simulator, 2 * duration, a.timeout, a.trajectory)
            if isinstance(long, str) or isinstance(short, str):
                print(f"| {n:,} | {simulator} | {duration:g}, {2 * duration:g} | not run: {long} | | | | | |", flush=True)
                continue
            extra = float(long["wall_s"]) - float(short["wall_s"])
            ticks = round(duration * 20)
            cpu = float(long["cpu_s"]) - float(short["cpu_s"])
            cpu_cells = f" {duration / cpu:.2f}x | {cpu / (ticks * n) * 1e6:.1f} |" if a.cpu else ""
            print(
                f"| {n:,} | {simulator} | {duration:g}, {2 * duration:g} | {long['wall_s']:.2f} | {long['rtf']:.2f}x "
                f"| {duration / extra:.2f}x | {extra / (ticks * n) * 1e6:.1f} | {long['peak_mb']:.0f} "
                f"| {long['process_wall_s']:.1f} |{cpu_cells}",
                flush=True,
            )

if __name__ == "__main__":
    main()

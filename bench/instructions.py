"""Instructions a run's ticks execute, before and after, counted by valgrind (no timer noise).

    python bench/instructions.py --before DIR [--robots 4] [--seconds 30] [--dynamics physics]
                                 [--mission FILE] [--kernel numpy] [--no-run-dir]

This machine's CPU time for the same run swings by 2x within minutes (other tenants of the
host), so a change worth 5 % needs many alternating rounds to show in seconds. Instructions do
not swing: valgrind's callgrind counts every instruction the process executes, the same count
each run. Each tree (``--before DIR``, a checkout of an earlier commit, and this checkout) runs
the mission twice under callgrind, ``--seconds`` long and one tick (0.05 s) long, each in a fresh
process; the difference is what the ticks between cost (the imports, the parse, the scene build
and the files' closing cancel). The
PyBullet calls' share (``stepSimulation``, ``rayTestBatch``, inclusive) is read from the same
profile, so the rest is fctl's own (Python and numpy) work.

Instructions are not time: PyBullet's C++ runs more instructions per cycle than the
interpreter does, so the split here is not the split of seconds (bench/README.md). The mission
is the side-by-side scene of ``../shared/perf`` (``bench/physics.py``) unless ``--mission``
names another. Needs valgrind (``apt install valgrind``); ~1 min per run of 30 s.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from physics import mission_text  # the side-by-side scene (bench/physics.py)

ROOT = Path(__file__).resolve().parent.parent
RUN = """
import sys, dataclasses
import fctl
from fctl.engine import Simulation
path, dynamics, seconds, out = sys.argv[1:5]
scenario = fctl.compile(path, {"duration": seconds + "s"}).scenario
Simulation(dataclasses.replace(scenario, dynamics=dynamics), out_dir=None if out == "-" else out, keep_arrays=False).run()
"""
PYBULLET = ("pybullet_stepSimulation", "pybullet_rayTestBatch")
SHORT = 0.05  # s: one tick of the scene's 20 Hz (a mission's duration must be positive)


def counted(tree: Path, mission: Path, dynamics: str, seconds: float, kernel: str, work: Path, logged: bool) -> dict[str, int]:
    """Total instructions of one run, and the inclusive count of each PyBullet entry point."""
    profile = work / "callgrind.out"
    # a fixed hash seed: the same dict and set layouts in every run, so the same count
    env = {**os.environ, "PYTHONPATH": str(tree), "FCTL_KERNEL": kernel, "PYTHONHASHSEED": "0"}
    done = subprocess.run(
        ["valgrind", "--tool=callgrind", f"--callgrind-out-file={profile}", sys.executable, "-c", RUN,
         str(mission), dynamics, f"{seconds:g}", str(work / "run") if logged else "-"],
        capture_output=True, text=True, env=env, cwd=tree,
    )  # fmt: skip
    if done.returncode:
        sys.exit(f"the run in {tree} failed:\n{done.stderr[-2000:]}")
    text = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", str(profile)], check=True, capture_output=True, text=True
    ).stdout
    out = {"total": _count(re.search(r"^\s*([\d,]+) .*PROGRAM TOTALS", text, re.M))}
    for name in PYBULLET:
        out[name] = _count(re.search(rf"^\s*([\d,]+) .*:{name} ", text, re.M))
    profile.unlink()
    return out


def _count(found: re.Match[str] | None) -> int:
    return int(found.group(1).replace(",", "")) if found else 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", type=Path, required=True, help="a checkout of the earlier commit")
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--dynamics", default="physics", choices=("kinematic", "physics"))
    ap.add_argument("--mission", type=Path, help="another mission instead of the side-by-side scene")
    ap.add_argument("--kernel", default="numpy", help="FCTL_KERNEL of both runs")
    ap.add_argument("--no-run-dir", action="store_true", help="run without a run directory (no logs, as bench/overhead.py)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        mission = a.mission.resolve() if a.mission else work / "scene.mission"
        if not a.mission:
            mission.write_text(mission_text(a.robots, a.seconds, None))
        rows = []
        for name, tree in (("before", a.before.resolve()), ("after", ROOT)):
            full = counted(tree, mission, a.dynamics, a.seconds, a.kernel, work, not a.no_run_dir)
            empty = counted(tree, mission, a.dynamics, SHORT, a.kernel, work, not a.no_run_dir)
            ticks = {k: full[k] - empty[k] for k in full}
            engine = sum(ticks[k] for k in PYBULLET)
            rows.append((name, ticks["total"], engine, ticks["total"] - engine, full["total"]))
        logs = "no run directory" if a.no_run_dir else "a run directory"
        print(f"{mission.name}, {a.robots} robots, {a.dynamics}, {a.seconds:g} s, {logs}, FCTL_KERNEL={a.kernel}: instructions (millions)")
        print("| tree | the ticks | PyBullet's calls | the rest (fctl) | the whole process |")
        print("|---|---|---|---|---|")
        for name, ticks, engine, rest, whole in rows:
            print(f"| {name} | {ticks / 1e6:,.0f} | {engine / 1e6:,.0f} | {rest / 1e6:,.0f} | {whole / 1e6:,.0f} |")
        (_, t0, _, r0, w0), (_, t1, _, r1, w1) = rows
        print(f"after / before: the ticks {t1 / t0:.3f}, the rest {r1 / r0:.3f}, the whole process {w1 / w0:.3f}")


if __name__ == "__main__":
    main()

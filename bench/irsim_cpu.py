"""IR-SIM against fctl on the side-by-side scene, by CPU time: before and after, alternating.

    python bench/irsim_cpu.py [--irsim /work/irsim-venv/bin/python] [--before DIR]
                              [--robots 4,32,128] [--seconds 30] [--rounds 3]
                              [--kernels numpy,numba,numba:jit,numba:ahead] [--ahead]

../shared/perf/side_by_side.sh compares wall-clock times, which on a shared 2-core machine
swing by 2x from one run to the next (other jobs take the cores). This script runs the same
comparison by each process's own CPU time, which load changes much less:

- IR-SIM: ../shared/perf/irsim_bench.py, unmodified, run with ``time.perf_counter`` replaced
  by ``time.process_time``, so the seconds it prints for its ``env.step()`` loop are CPU seconds
  (IR-SIM in a virtual environment of its own, ``--irsim``; it is never a dependency of fctl);
- fctl: the mission side_by_side.sh writes, run by ``fctl.Simulation`` into a run directory as
  ``fctl run --no-plots`` does, in both dynamics, CPU seconds from ``reset`` (scene build
  included, like the summary's ``wall_time``) to the end of the run; once with the checkout
  this script is in (``after``) and once with ``--before DIR`` (a checkout of an earlier commit,
  ``before``), each in a fresh process; with ``--kernels``, this checkout once per FCTL_KERNEL
  path (``fctl.fast``: the numpy reference or the numba twins, the same run; ``numba:jit`` and
  ``numba:ahead`` pick the twins' form, FCTL_TWINS);
- ``--ahead``: this checkout's twins built ahead of time (``fctl twins build``, into a temporary
  FCTL_CACHE_DIR, before any timing), so its ``auto`` runs take them; without it that folder is
  empty, whatever the user's own cache holds.

Both checkouts' ``fctl`` packages are byte-compiled first (``python -m compileall``, written to
their ``__pycache__`` folders, which git ignores), as pip compiles IR-SIM's installed packages:
this environment sets PYTHONDONTWRITEBYTECODE=1, under which an editable checkout would compile
each module it imports from source again in every run, ~25 ms of a 0.3 s run for the modules a
run imports after its clock starts.

Every round runs IR-SIM, before and after, kinematic and physics, once each, one after the
other; the table has the medians over rounds of the real-time factors (simulated seconds per
CPU second) and of each round's ratios to IR-SIM of the same round, and the ratio of each
side's fastest round (other tenants only ever add CPU time, so a side's fastest round is the
one they disturbed least).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from physics import mission_text  # the side-by-side scene, written once (bench/physics.py)

ROOT = Path(__file__).resolve().parent.parent
PERF = ROOT.parent / "shared" / "perf"

# irsim_bench.py times its loop with time.perf_counter: made CPU time before it runs.
IRSIM = (
    "import runpy, sys, time; time.perf_counter = time.process_time; "
    "sys.argv = sys.argv[1:]; runpy.run_path(sys.argv[0], run_name='__main__')"
)

FCTL = """
import sys, time, dataclasses
import fctl
from fctl.engine import Simulation
path, dynamics, out = sys.argv[1:4]
scenario = dataclasses.replace(fctl.compile(path).scenario, dynamics=dynamics)
t0 = time.process_time()
Simulation(scenario, out_dir=out, keep_arrays=False).run()
print(time.process_time() - t0)
"""


def irsim_cpu(python: str, n: int, seconds: float) -> float:
    done = subprocess.run(
        [python, "-c", IRSIM, str(PERF / "irsim_bench.py"), str(n), f"{seconds:g}"],
        capture_output=True,
        text=True,
        check=True,
    )
    return float(done.stdout.split()[-2])


def fctl_cpu(tree: Path, mission: Path, dynamics: str, out: Path, kernel: str | None, cache: Path) -> float:
    env = {**os.environ, "PYTHONPATH": str(tree), "FCTL_CACHE_DIR": str(cache)}
    env.pop("FCTL_TWINS", None)
    if kernel:
        kind, _, form = kernel.partition(":")
        env["FCTL_KERNEL"] = kind
        if form:
            env["FCTL_TWINS"] = form
    done = subprocess.run(
        [sys.executable, "-c", FCTL, str(mission), dynamics, str(out)],
        capture_output=True,
        text=True,
        check=True,
        env=env,
        cwd=tree,
    )
    return float(done.stdout.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--irsim", default="/work/irsim-venv/bin/python", help="IR-SIM's python")
    ap.add_argument("--before", type=Path, help="a checkout of the earlier commit")
    ap.add_argument("--robots", default="4,32,128")
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument(
        "--kernels", default="", help="FCTL_KERNEL paths to run this checkout with, e.g. numpy,numba"
    )
    ap.add_argument("--ahead", action="store_true", help="build this checkout's twins ahead of time before timing")
    a = ap.parse_args()
    trees = {"after": (ROOT, None)} if a.before is None else {"before": (a.before.resolve(), None), "after": (ROOT, None)}
    if a.kernels:
        del trees["after"]
        trees.update({f"after {k}": (ROOT, k) for k in a.kernels.split(",")})
    print(f"load average before: {' '.join(open('/proc/loadavg').read().split()[:3])}")
    print(
        "| N | tree | IR-SIM | fctl kinematic | fctl physics | kinematic / IR-SIM | "
        "physics / IR-SIM (each round) | physics / IR-SIM, fastest rounds |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for path, _ in set(trees.values()):
        subprocess.run([sys.executable, "-m", "compileall", "-q", str(path / "fctl")], check=True)
    with tempfile.TemporaryDirectory() as tmp:
        caches = {tree: Path(tmp) / f"cache-{i}" for i, tree in enumerate(trees)}
        for tree, cache in caches.items():
            cache.mkdir()
            path, kernel = trees[tree]
            if path == ROOT and (a.ahead or (kernel or "").endswith(":ahead")):
                env = {**os.environ, "PYTHONPATH": str(ROOT), "FCTL_CACHE_DIR": str(cache)}
                done = subprocess.run([sys.executable, "-m", "fctl", "twins", "build"], env=env, cwd=ROOT, capture_output=True, text=True, check=True)
                print(f"{tree}: twins built ahead of time, {done.stdout.strip().rsplit('(', 1)[-1].rstrip(')')}")
        for n in (int(x) for x in a.robots.split(",")):
            mission = Path(tmp) / f"m{n}.mission"
            mission.write_text(mission_text(n, a.seconds, None))
            rtf: dict[tuple[str, str], list[float]] = {}
            for _ in range(a.rounds):
                rtf.setdefault(("irsim", ""), []).append(
                    a.seconds / irsim_cpu(a.irsim, n, a.seconds)
                )
                for tree, (path, kernel) in trees.items():
                    for dynamics in ("kinematic", "physics"):
                        out = Path(tmp) / f"{tree}-{dynamics}".replace(" ", "-")
                        cpu = fctl_cpu(path, mission, dynamics, out, kernel, caches[tree])
                        rtf.setdefault((tree, dynamics), []).append(a.seconds / cpu)
            ir = rtf[("irsim", "")]
            for tree in trees:
                kin, phys = rtf[(tree, "kinematic")], rtf[(tree, "physics")]
                kin_ratio = [k / i for k, i in zip(kin, ir, strict=True)]
                phys_ratio = [p / i for p, i in zip(phys, ir, strict=True)]
                print(
                    f"| {n} | {tree} | {statistics.median(ir):.1f}x | "
                    f"{statistics.median(kin):.1f}x | {statistics.median(phys):.1f}x | "
                    f"{statistics.median(kin_ratio):.2f} | "
                    f"**{statistics.median(phys_ratio):.2f}** "
                    f"({' '.join(f'{r:.2f}' for r in phys_ratio)}) | {max(phys) / max(ir):.2f} |"
                )
            sys.stdout.flush()
    print(f"load average after: {' '.join(open('/proc/loadavg').read().split()[:3])}")


if __name__ == "__main__":
    main()

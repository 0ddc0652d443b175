"""What starting the compiled twins costs a process, jitted and built ahead of time.

    python bench/twins_startup.py [--rounds 5] [--seconds 1]

A short run alone pays the twins' start-up before its first tick. Each round, in fresh
processes (fctl imported, numpy loaded, before the clock starts), in turn:

- ``fctl.fast.use("numba")`` with ``FCTL_TWINS=jit``: importing numba and the twins' modules and
  the libm agreement check (each kernel's cached machine code then loads at its first call,
  inside the run below);
- the same with ``FCTL_TWINS=ahead``: this checkout's build (``fctl twins build``, made first
  into a temporary FCTL_CACHE_DIR, outside any timing);
- a run of fig5 (``--seconds`` long, no run directory) on the numpy path and on both forms,
  from ``Simulation(...)`` to its end, so the first calls are in it.

CPU seconds of each process (``time.process_time``), medians over rounds, and whether numba was
imported. The checkout's ``fctl`` is byte-compiled first (``python -m compileall``), as
bench/irsim_cpu.py does and for its reason (PYTHONDONTWRITEBYTECODE=1 here).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MISSION = ROOT / "missions" / "paper" / "fig5_serial.mission"

START = """
import json, sys, time
import numpy
import fctl.engine  # what fctl run has imported before it builds a simulation
from fctl import fast
t0 = time.process_time()
fast.use("numba")
took = time.process_time() - t0
print(json.dumps({"ms": 1e3 * took, "form": fast.FORM, "numba": "numba" in sys.modules}))
"""

RUN = """
import json, sys, time
from pathlib import Path
from fctl import fast
from fctl.dsl import compile_mission
from fctl.engine.simulation import Simulation
kernel, seconds = sys.argv[1], sys.argv[2]
scenario = compile_mission(Path(sys.argv[3]), {"duration": seconds + "s"}).scenario
t0 = time.process_time()
fast.use(kernel)
Simulation(scenario, out_dir=None, keep_arrays=False).run()
took = time.process_time() - t0
print(json.dumps({"ms": 1e3 * took, "form": fast.FORM, "numba": "numba" in sys.modules}))
"""


def measured(script: str, env: dict[str, str], *args: str) -> dict[str, object]:
    done = subprocess.run([sys.executable, "-c", script, *args], env=env, cwd=ROOT, capture_output=True, text=True, check=True)
    return json.loads(done.stdout)  # type: ignore[no-any-return]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=1.0)
    a = ap.parse_args()
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "fctl")], check=True)
    with tempfile.TemporaryDirectory() as cache:
        base = {**os.environ, "PYTHONPATH": str(ROOT), "FCTL_CACHE_DIR": cache}
        built = subprocess.run([sys.executable, "-m", "fctl", "twins", "build"], env=base, cwd=ROOT, capture_output=True, text=True, check=True)
        print(f"built: {built.stdout.strip()}")
        cases = {
            "start, jit": (START, {"FCTL_TWINS": "jit"}, ()),
            "start, ahead": (START, {"FCTL_TWINS": "ahead"}, ()),
            f"fig5 {a.seconds:g} s, numpy": (RUN, {}, ("numpy",)),
            f"fig5 {a.seconds:g} s, jit": (RUN, {"FCTL_TWINS": "jit"}, ("numba",)),
            f"fig5 {a.seconds:g} s, ahead": (RUN, {"FCTL_TWINS": "ahead"}, ("numba",)),
        }
        got: dict[str, list[dict[str, object]]] = {name: [] for name in cases}
        for _ in range(a.rounds):
            for name, (script, extra, args) in cases.items():
                run_args = (*args, f"{a.seconds:g}", str(MISSION)) if args else ()
                got[name].append(measured(script, {**base, **extra}, *run_args))
    print("| what | CPU ms (median) | rounds | form | numba imported |\n|---|---|---|---|---|")
    for name, rows in got.items():
        ms = [float(r["ms"]) for r in rows]  # type: ignore[arg-type]
        print(f"| {name} | {statistics.median(ms):.1f} | {' '.join(f'{m:.0f}' for m in ms)} | {rows[0]['form'] or '-'} | {rows[0]['numba']} |")


if __name__ == "__main__":
    main()

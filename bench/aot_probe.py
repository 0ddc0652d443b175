"""Whether the twins could start without numba: a few kernels built ahead of time, measured.

    python bench/aot_probe.py [--calls 20000]

A short run alone keeps the numpy path because importing numba (~0.3 s) costs more than the
run (fctl.fast). numba's ahead-of-time compiler (``numba.pycc``, deprecated in numba but still
shipped) builds a kernel into a plain extension module that imports without numba. This probe
builds three of ``fctl.fast.numba_twins``' kernels that way, from their own source
(``py_func``), into a temporary folder, then in a fresh process that never imports numba:

- the import time of the extension (numpy already loaded, as in fctl), and of the jitted
  twins' module;
- each kernel's first call (where a jitted kernel loads its cached machine code) and its call
  time, next to the jitted kernel's (another fresh process, numba loaded);
- whether both give the same outputs, bit for bit, on seeded inputs with signed zeros and
  values on the wrap.

It changes nothing in fctl: it measures the way issue 20's physics target at N = 4 could go
(bench/README.md, "Seventeenth session"). Needs numba and a C compiler.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# kernel: its signature (C-contiguous arrays, as the wrappers pass them)
KERNELS = {
    "_relative_first": "void(f8[:,::1], i8[::1], f8[::1], f8[::1], f8[::1], f8[::1])",
    "_wrap_array": "void(f8[::1], f8[::1])",
    "_neighbour_clean": "void(b1[::1], b1[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], "
    "f8[::1], b1[::1], f8[::1], f8[::1], f8[::1], b1[::1], b1[::1])",
}

BUILD = """
import sys
from numba.pycc import CC
from fctl.fast import numba_twins as tw
cc = CC("twins_aot")
cc.output_dir = sys.argv[1]
for name, signature in KERNELS.items():
    cc.export(name, signature)(getattr(tw, name).py_func)
cc.compile()
"""

# Seeded inputs for each kernel, and the outputs to compare (the arrays a kernel writes).
CASES = """
import math
import numpy as np
def cases(n=8, seed=5):
    rng = np.random.default_rng(seed)
    def awkward(size, scale):
        x = rng.uniform(-scale, scale, size)
        x[rng.random(size) < 0.15] = 0.0
        x[rng.random(size) < 0.1] = -0.0
        x[rng.random(size) < 0.1] = math.pi
        return x
    poses = np.ascontiguousarray(np.column_stack([awkward(n, 2.0), awkward(n, 2.0), awkward(n, 4.0)]))
    targets = np.array([-1] + [int(rng.integers(-1, i)) for i in range(1, n)], dtype=np.int64)
    f = lambda: np.empty(n)
    b = lambda: np.empty(n, dtype=np.bool_)
    flags = lambda: rng.random(n) < 0.6
    return {
        "_relative_first": ((poses, targets), (f(), f(), f(), f())),
        "_wrap_array": ((awkward(n, 10.0),), (f(),)),
        "_neighbour_clean": ((flags(), flags(), awkward(n, 3.0), awkward(n, 4.0), awkward(n, 4.0), awkward(n, 0.1),
                              awkward(n, 0.1), awkward(n, 3.0), awkward(n, 4.0), awkward(n, 4.0), flags()),
                             (f(), f(), f(), b(), b())),
    }
"""

RUN = """
import sys, time, timeit, pickle
import numpy  # fctl has it loaded before either could be
t0 = time.perf_counter()
{load}
took = time.perf_counter() - t0
exec(open(sys.argv[1]).read())
out = {{"import_ms": 1e3 * took, "numba_imported": "numba" in sys.modules, "calls_us": {{}}, "first_ms": {{}}, "outputs": {{}}}}
for name, (args, outs) in cases().items():
    fn = getattr(module, name)
    t0 = time.perf_counter()
    fn(*args, *outs)  # the jitted kernel loads its cached machine code here
    out["first_ms"][name] = 1e3 * (time.perf_counter() - t0)
    out["outputs"][name] = [o.tobytes() for o in outs]
    calls = int(sys.argv[2])
    out["calls_us"][name] = 1e6 * timeit.timeit(lambda: fn(*args, *outs), number=calls) / calls
sys.stdout.buffer.write(pickle.dumps(out))
"""
LOAD_AOT = "sys.path.insert(0, sys.argv[3]); import twins_aot as module"
LOAD_JIT = "from fctl.fast import numba_twins as module"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=20000)
    a = ap.parse_args()
    import pickle

    with tempfile.TemporaryDirectory() as tmp:
        cases = Path(tmp) / "cases.py"
        cases.write_text(CASES)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", f"KERNELS = {KERNELS!r}\n{BUILD}", tmp], check=True, cwd=ROOT, capture_output=True)
        built = time.perf_counter() - t0
        runs = {}
        for name, load in (("ahead of time", LOAD_AOT), ("jitted", LOAD_JIT)):
            done = subprocess.run(
                [sys.executable, "-c", RUN.format(load=load), str(cases), str(a.calls), tmp],
                check=True, cwd=ROOT, capture_output=True,
            )
            runs[name] = pickle.loads(done.stdout)
    aot, jit = runs["ahead of time"], runs["jitted"]
    print(f"built {len(KERNELS)} kernels ahead of time in {built:.1f} s")
    print(f"import: the extension {aot['import_ms']:.2f} ms (numba imported: {aot['numba_imported']}); "
          f"the jitted twins module {jit['import_ms']:.0f} ms (numba imported: {jit['numba_imported']})")
    print("| kernel | first call, ms: ahead of time / jitted | a call, us: ahead of time / jitted | same outputs |")
    print("|---|---|---|---|")
    for name in KERNELS:
        same = aot["outputs"][name] == jit["outputs"][name]
        print(
            f"| {name} | {aot['first_ms'][name]:.3f} / {jit['first_ms'][name]:.1f} | "
            f"{aot['calls_us'][name]:.2f} / {jit['calls_us'][name]:.2f} | {'yes' if same else 'NO'} |"
        )


if __name__ == "__main__":
    main()

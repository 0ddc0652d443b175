"""Which numpy functions give the C library's result bit for bit on this machine (``fctl.fast``).

    python bench/libm_agreement.py [--samples 200000]

numba compiles math.sin, math.atan2, ... to the C library's functions; numpy may use its own
SIMD implementations (on AVX-512 machines: exp, log, arctan2, arcsin and others). A compiled twin
may only use a function where the two agree everywhere; the others stay in numpy
(docs/architecture.md, "Compiled twins"). Prints, per function, the share of seeded random
inputs on which numpy's result and numba's differ in any bit, and the CPU's AVX-512 flag.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from numba import njit


@njit(cache=False)
def _libm(x, y):  # type: ignore[no-untyped-def]
    out = np.empty((9, x.size))
    for i in range(x.size):
        out[0, i] = math.sin(x[i])
        out[1, i] = math.cos(x[i])
        out[2, i] = math.hypot(x[i], y[i])
        out[3, i] = math.sqrt(abs(x[i]))
        out[4, i] = np.fmod(x[i], y[i])
        out[5, i] = math.atan2(y[i], x[i])
        out[6, i] = math.exp(x[i])
        out[7, i] = math.log(abs(x[i]))
        out[8, i] = math.asin(x[i] / 10.0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=200_000)
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    x = rng.uniform(-10.0, 10.0, a.samples)
    y = rng.uniform(-10.0, 10.0, a.samples)
    compiled = _libm(x, y)
    numpy_values = [
        np.sin(x), np.cos(x), np.hypot(x, y), np.sqrt(np.abs(x)), np.fmod(x, y),
        np.arctan2(y, x), np.exp(x), np.log(np.abs(x)), np.arcsin(x / 10.0),
    ]  # fmt: skip
    names = ["sin", "cos", "hypot", "sqrt", "fmod", "arctan2", "exp", "log", "arcsin"]
    cpu = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    print(f"numpy {np.__version__}; AVX-512F {'yes' if ' avx512f' in cpu else 'no'}; {a.samples} inputs in [-10, 10]")
    print(f"{'function':>8} | differ in any bit")
    for name, want, got in zip(names, numpy_values, compiled, strict=True):
        differ = np.count_nonzero(want.view(np.int64) != got.view(np.int64))
        print(f"{name:>8} | {100.0 * differ / a.samples:6.2f} %")


if __name__ == "__main__":
    main()

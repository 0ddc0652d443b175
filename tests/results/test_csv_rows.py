"""TickRows writes the bytes repr writes, for every kind of double orjson writes otherwise."""

from __future__ import annotations

import numpy as np
import pytest

from fctl.results import csv_rows
from fctl.results.csv_rows import TickRows

BEFORE = ("x", "y", "theta")
AFTER = ("d", "lost", "obstacle")


def by_repr(t: float, heads: list[str], modes: list[str], cols: dict[str, np.ndarray], mode: np.ndarray, runs: int) -> list[bytes]:
    """The reference: each value's repr, joined by commas, row after row."""
    n = len(heads)
    out = []
    for m in range(runs):
        lines = []
        for i in range(m * n, (m + 1) * n):
            values = [repr(cols[c].tolist()[i]) for c in BEFORE] + [modes[mode[i]]] + [repr(cols[c].tolist()[i]) for c in AFTER]
            lines.append(",".join([repr(t), heads[i - m * n], *values]) + "\n")
        out.append("".join(lines).encode())
    return out


def doubles(rng: np.random.Generator, size: int) -> np.ndarray:
    """Random bit patterns (every magnitude, subnormals, nan, inf) and the values orjson writes
    apart from repr: 0 < |x| < 1e-4 and one-digit exponents."""
    bits = rng.integers(0, 2**64, size=size, dtype=np.uint64, endpoint=False).view(np.float64)
    small = rng.uniform(1, 10, size) * 10.0 ** rng.integers(-12, -3, size)
    special = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, 1e-4, 9.999999999999999e-05, 1e16, 1e-5, 0.1, 1.0, 10.00003, -20.000001])
    mixed = np.concatenate([bits, small * rng.choice([-1.0, 1.0], size), special])
    return rng.permutation(mixed)


# 4 x 1 and 4 x 3 robots look at their fields in Python, 30 x 3 by numpy (csv_rows._SCAN_MAX).
@pytest.mark.parametrize(("robots", "runs"), [(4, 1), (4, 3), (30, 3)])
def test_rows_equal_repr_for_every_kind_of_double(robots: int, runs: int) -> None:
    rng = np.random.default_rng(20261224)
    heads = [f"{i},{i - 1}" for i in range(1, robots + 1)]
    modes = ["parallel", "serial 100%", "évite"]
    rows = TickRows(heads, modes, BEFORE, AFTER, runs=runs)
    n = len(heads) * runs
    values = doubles(rng, 20000)
    for tick in range(len(values) // (5 * n)):
        chunk = values[tick * 5 * n : (tick + 1) * 5 * n].reshape(5, n)
        cols = {c: chunk[j] for j, c in enumerate(("x", "y", "theta", "d", "obstacle"))}
        cols["lost"] = rng.integers(0, 2, n)
        mode = rng.integers(0, len(modes), n)
        t = float(values[tick])
        assert rows.format(t, cols, mode) == by_repr(t, heads, modes, cols, mode, runs)


def test_patterns_of_modes_kept_are_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(csv_rows, "_MAX_TEMPLATES", 4)
    heads = ["1,0", "2,1", "3,2"]
    rows = TickRows(heads, ["a", "b"], BEFORE, AFTER)
    cols = {c: np.arange(3.0) + 0.5 for c in BEFORE + AFTER}
    for pattern in range(8):
        mode = np.array([(pattern >> b) & 1 for b in range(3)])
        assert rows.format(0.05, cols, mode) == by_repr(0.05, heads, ["a", "b"], cols, mode, 1)
        assert len(rows.templates) <= 4

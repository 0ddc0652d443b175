"""A small team's trajectory rows through the compiled formatter (``fctl.results.compiled_text``,
used where numba is loaded): the bytes of repr per value, on doubles that stress every branch
of its arithmetic and on the values it leaves to repr, through ``RunWriter``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fctl.results.record import TRAJECTORY_COLUMNS, RunWriter

ct = pytest.importorskip("fctl.results.compiled_text")  # imports numba: RunWriter then uses it

FLOATS = [c for c in TRAJECTORY_COLUMNS if c not in ("t", "robot", "target", "mode", "lost")]


def _doubles(rng: np.random.Generator, n: int) -> np.ndarray:
    """Every magnitude from 1e-12 (the compiled digits stop near 1e-8) to 1e17, random bit
    patterns (subnormals, nan, inf), short decimals, neighbours of powers of ten and two
    (their lopsided rounding left to repr), signed zeros and float32 values."""
    powers = 10.0 ** np.arange(-12, 18)
    twos = 2.0 ** np.arange(-40, 50)
    return np.concatenate(
        [
            [0.0, -0.0, math.inf, -math.inf, math.nan, 0.1 + 0.2, 9.999999999999999e-5, 9.99999999999999e-9, 99999999999999.98],
            10 ** rng.uniform(-12, 17, n) * rng.choice([-1.0, 1.0], n),
            rng.integers(0, 2**64, n // 4, dtype=np.uint64).view(np.float64),
            np.concatenate([np.round(rng.normal(size=n // 16), k) for k in range(16)]),
            rng.normal(size=n // 4).astype(np.float32).astype(np.float64),
            powers,
            np.nextafter(powers, 0),
            np.nextafter(powers, math.inf),
            twos,
            np.nextafter(twos, 0),
        ]
    )


def _oracle(writer: RunWriter, t: float, cols: dict[str, np.ndarray], mode: np.ndarray) -> bytes:
    """repr of every value, joined as trajectory.csv's rows."""
    ts = repr(float(t))
    lines = []
    for i, (robot, target) in enumerate(zip(writer.ids.tolist(), writer.target_ids.tolist(), strict=True)):
        before = [repr(cols[c].tolist()[i]) for c in writer.before]
        after = [repr(cols[c].tolist()[i]) for c in writer.after]
        lines.append(",".join([ts, str(robot), str(target), *before, writer.modes[mode[i]], *after]) + "\n")
    return "".join(lines).encode()


@pytest.mark.parametrize("seed", [0, 1], ids=lambda s: f"seed{s}")
def test_compiled_rows_are_the_bytes_of_repr(tmp_path: Path, seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = _doubles(rng, 20000)
    n = 7
    writer = RunWriter(tmp_path, ["follow", "évite", "m"], [-1, 0, 1, 2, 3, 4, 5])
    assert writer.compiled_rows is not None  # numba is loaded: the compiled formatter writes
    ticks = []
    for k in range(len(values) // (n * len(FLOATS)) + 1):
        cols = {c: rng.choice(values, n) for c in FLOATS}
        cols["lost"] = rng.integers(-(2**62), 2**62, n) if k % 3 == 0 else rng.integers(0, 2, n)
        cols["x"] = cols["x"][::-1]  # a strided view, as the poses' columns are
        ticks.append((0.05 * k, cols, rng.integers(0, 3, n)))
    t, cols, mode = ticks[1]
    assert writer.compiled_rows(t, [cols[c] for c in (*writer.before, *writer.after)], mode) == _oracle(writer, t, cols, mode)
    for t, cols, mode in ticks:
        writer.rows(t, cols, mode)
    writer.close()
    data = (tmp_path / "trajectory.csv").read_bytes()
    want = (",".join(TRAJECTORY_COLUMNS) + "\n").encode() + b"".join(_oracle(writer, t, c, m) for t, c, m in ticks)
    assert data == want


def test_the_compiled_digits_reach_below_the_positional_domain() -> None:
    # 1.5e-07, say, is written by the compiled arithmetic, not left to repr; 1e-300 and nan are.
    rows = ct.TickRows(["1,0", "2,1", "3,2"], ["m"], 1)
    values = np.array([[1.5e-07, -2.75e-05, 1e-300], [0.1, math.nan, 5e-324]])
    fields = np.zeros((values.size, ct.WIDTH), dtype=np.uint8)
    lengths, slow = ct.value_fields(values, values.view(np.uint64), np.zeros(2, dtype=np.bool_), fields)
    assert slow == 3 and lengths.tolist()[:2] == [7, 9] and lengths[3] == 3
    assert [bytes(fields[k, : lengths[k]]) for k in (0, 1, 3)] == [b"1.5e-07", b"-2.75e-05", b"0.1"]
    assert rows(1.0, list(values), np.zeros(3, dtype=np.int64)) == b"1.0,1,0,1.5e-07,m,0.1\n1.0,2,1,-2.75e-05,m,nan\n1.0,3,2,1e-300,m,5e-324\n"

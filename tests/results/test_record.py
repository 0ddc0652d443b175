"""The run-directory writer: atomic files, whole rows, no stale outputs."""

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from fctl.results.record import (
    TRAJECTORY_COLUMNS,
    OutputWriteError,
    RunWriter,
    trajectory_columns,
)


def test_a_new_run_clears_an_old_runs_outputs_and_renames_only_when_closed(tmp_path):
    (tmp_path / "summary.json").write_text(json.dumps({"complete": True}))
    (tmp_path / "trajectory.csv").write_text("old\n")
    writer = RunWriter(tmp_path, ["m"], (-1, 0))
    assert not (tmp_path / "summary.json").exists()
    assert not (tmp_path / "trajectory.csv").exists()
    cols = {c: np.zeros(2) for c in TRAJECTORY_COLUMNS if c not in ("t", "robot", "target", "mode")}
    cols["lost"] = np.zeros(2, dtype=np.int64)
    writer.rows(0.1, cols, np.zeros(2, dtype=np.int64))
    assert (tmp_path / "trajectory.csv.part").exists() and not (
        tmp_path / "trajectory.csv"
    ).exists()
    writer.close()
    lines = (tmp_path / "trajectory.csv").read_text().splitlines()
    assert lines[0] == ",".join(TRAJECTORY_COLUMNS)
    assert lines[1].startswith("0.1,1,0,") and lines[2].startswith("0.1,2,1,")
    assert not list(tmp_path.glob("*.part"))


# ---- trajectory rows: byte-identical to repr per value ----------------------------------------

AFTER = ("d", "beta", "gamma", "d_meas", "beta_meas", "lost", "d0", "beta0", "obstacle")


def reference_rows(writer, t, cols, mode, lateral=False):
    """Each value's ``repr``, joined row by row: the oracle
    (``lateral``: with a holonomic team's vy after omega)."""
    names = [writer.modes[m] for m in mode.tolist()]
    before = [cols[c].tolist() for c in ("x", "y", "theta", "v", "omega", *(("vy",) if lateral else ()))]
    after = [cols[c].tolist() for c in AFTER]
    ts = repr(float(t))
    ids, tg = writer.ids.tolist(), writer.target_ids.tolist()
    lines = []
    for i in range(len(ids)):
        a = ",".join(repr(c[i]) for c in before)
        b = ",".join(repr(c[i]) for c in after)
        lines.append(f"{ts},{ids[i]},{tg[i]},{a},{names[i]},{b}\n")
    return "".join(lines).encode()


def adversarial(rng, n):
    """Doubles that stress every branch: random bit patterns (all exponents, subnormals, nan,
    inf), every magnitude repr writes with and without an exponent, short decimals, integers,
    neighbours of powers of ten and two, signed zeros and classic sums."""
    special = [
        0.0,
        -0.0,
        0.1 + 0.2,
        1e-300,
        -1e-300,
        1e16,
        1e15,
        1e14,
        1e-4,
        1e-5,
        5e-324,
        -5e-324,
        2.2250738585072014e-308,
        1.7976931348623157e308,
        math.inf,
        -math.inf,
        math.nan,
        99999999999999.98,
        0.09999999999999999,
        9.999999999999999e-5,
        1 / 3,
        2 / 3,
        0.5,
        1.0,
        2.0,
    ]
    powers = 10.0 ** np.arange(-8, 18)
    twos = 2.0 ** np.arange(-1074, 1024, 7)
    return np.concatenate(
        [
            np.array(special),
            rng.integers(0, 2**64, n, dtype=np.uint64).view(np.float64),
            10 ** rng.uniform(-8, 17, n) * rng.choice([-1.0, 1.0], n),
            np.concatenate([np.round(rng.normal(size=n // 8) * 100, k) for k in range(12)]),
            rng.integers(-(10**15), 10**15, n).astype(np.float64),
            rng.integers(1, 2**52, n // 4, dtype=np.uint64).view(np.float64),  # subnormals
            powers,
            np.nextafter(powers, 0),
            np.nextafter(powers, math.inf),
            twos,
            np.nextafter(twos, 0),
            np.nextafter(twos, math.inf),
        ]
    )


@pytest.mark.parametrize("seed", [0, 1, 2], ids=lambda s: f"seed{s}")
def test_every_kind_of_double_is_written_as_repr_writes_it(tmp_path, seed):
    x = adversarial(np.random.default_rng(seed), 40000)
    x = np.concatenate([x, np.zeros(-len(x) % 50)]).reshape(-1, 50)  # 50 robots: numpy finds what to mend
    writer = RunWriter(tmp_path, ["m"], [-1] * 50)
    for k, row in enumerate(x):
        cols = {c: row for c in TRAJECTORY_COLUMNS if c not in ("t", "robot", "target", "mode")}
        writer.rows(float(row[k % 50]), cols, np.zeros(50, dtype=np.int64))
    writer.close()
    lines = (tmp_path / "trajectory.csv").read_text().splitlines()[1:]
    for k, (line, row) in enumerate(zip(lines[::50], x[:, 0], strict=True)):
        fields = line.split(",")
        assert fields[0] == repr(float(x[k, k % 50])) and fields[3] == repr(float(row)), (line, row)
    got = [line.split(",")[3] for line in lines]
    bad = [(g, repr(v)) for g, v in zip(got, x.ravel().tolist(), strict=True) if g != repr(v)]
    assert not bad, bad[:10]


def test_float32_and_integer_columns_read_as_repr(tmp_path):
    ints = np.array([0, -1, 7, 10**18, -(2**63), 2**63 - 1], dtype=np.int64)
    f32 = np.random.default_rng(3).normal(size=6).astype(np.float32)
    cols = {c: f32 for c in TRAJECTORY_COLUMNS if c not in ("t", "robot", "target", "mode")}
    cols["lost"], cols["d"] = ints, ints.astype(np.uint8)
    writer, data = write_ticks(tmp_path, ["m"], [-1] * 6, [(0.5, cols, np.zeros(6, dtype=np.int64))])
    assert data.endswith(reference_rows(writer, 0.5, cols, np.zeros(6, dtype=np.int64)))


def write_ticks(tmp_path, modes, targets, ticks, lateral=False):
    writer = RunWriter(tmp_path, modes, targets, lateral=lateral)
    for t, cols, mode in ticks:
        writer.rows(t, cols, mode)
    writer.close()
    return writer, (tmp_path / "trajectory.csv").read_bytes()


@pytest.mark.parametrize("lateral", [False, True], ids=["unicycle", "holonomic"])
@pytest.mark.parametrize("n", [3, 300], ids=["scanned", "found-by-numpy"])
def test_rows_match_the_per_value_formatter_on_adversarial_columns(tmp_path, n, lateral):
    rng = np.random.default_rng(4)
    targets = [-1] + rng.integers(0, n - 1, n - 1).tolist()
    modes = ["follow", "avoid", "switch_1"]
    ticks = []
    for k in range(6):
        values = adversarial(rng, n)
        cols = {
            c: rng.choice(values, n)
            for c in trajectory_columns(lateral)
            if c not in ("t", "robot", "target", "mode")
        }
        cols["lost"] = rng.integers(0, 2, n)
        cols["x"] = cols["x"][::-1]  # a strided view, as the poses' columns are
        ticks.append((0.05 * k if k else 0.0, cols, rng.integers(0, 3, n)))
    writer, data = write_ticks(tmp_path, modes, targets, ticks, lateral)
    header = (",".join(trajectory_columns(lateral)) + "\n").encode()
    assert header.startswith(b"t,robot,target,x,y,theta,v,omega," + (b"vy,mode," if lateral else b"mode,"))
    assert data == header + b"".join(reference_rows(writer, t, c, m, lateral) for t, c, m in ticks)


def test_rows_of_a_real_run_are_the_bytes_of_the_per_value_formatter(tmp_path):
    from fctl.results import load_run
    from fctl.run import RunOptions, run_mission

    mission = Path(__file__).resolve().parents[2] / "missions" / "paper" / "fig7_switching.mission"
    outcome = run_mission(
        mission,
        RunOptions(out_dir=tmp_path / "run", duration=20.0, dynamics="kinematic", plots=False),
    )
    assert outcome.out_dir is not None
    run = load_run(tmp_path / "run")
    # Rewrite the run's rows through the oracle from the values read back (repr is exact, so
    # the file must come out byte for byte), and through RunWriter.
    names = ("x", "y", "theta", "v", "omega", *AFTER)
    ticks = []
    for k, t in enumerate(run.t.tolist()):
        cols = {c: getattr(run, c)[k] for c in names}
        cols["lost"] = cols["lost"].astype(np.int64)
        ticks.append((t, cols, run.mode[k]))
    targets = [int(g) - 1 for g in run.target[0]]
    writer, data = write_ticks(tmp_path / "again", list(run.mode_names), targets, ticks)
    original = (tmp_path / "run" / "trajectory.csv").read_bytes()
    header = (",".join(TRAJECTORY_COLUMNS) + "\n").encode()
    assert header + b"".join(reference_rows(writer, t, c, m) for t, c, m in ticks) == original
    assert data == original


def test_a_failed_write_keeps_whole_ticks(tmp_path, monkeypatch):
    writer = RunWriter(tmp_path, ["m"], (-1, 0))
    cols = {
        c: np.full(2, 0.25) for c in TRAJECTORY_COLUMNS if c not in ("t", "robot", "target", "mode")
    }
    cols["lost"] = np.zeros(2, dtype=np.int64)
    writer.rows(0.0, cols, np.zeros(2, dtype=np.int64))
    whole = writer.trajectory.size
    calls = []

    def short_then_full(fd, data):
        calls.append(len(data))
        if len(calls) == 1:
            return real_write(fd, bytes(data[:10]))
        raise OSError(28, "No space left on device")

    real_write = os.write
    monkeypatch.setattr(os, "write", short_then_full)
    with pytest.raises(OutputWriteError):
        writer.rows(0.05, cols, np.zeros(2, dtype=np.int64))
    monkeypatch.undo()
    writer.close()
    data = (tmp_path / "trajectory.csv").read_bytes()
    assert len(data) == whole and data.endswith(b"0.25\n") and data.count(b"\n") == 3

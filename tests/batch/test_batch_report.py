"""What ``fctl batch`` reports: windowed metrics, --metric, pooled plots, progress, resumes."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import TINY_MISSION

from fctl.batch import parse_seeds, plan_batch, run_batch
from fctl.cli import main
from fctl.errors import ParameterError
from fctl.progress import eta_text

FAILING = TINY_MISSION + "expect lost == 5\n"  # never true: every run is expectation_failed


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _errors_by_hand(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t, error) of every follower row, straight from trajectory.csv with the csv module."""
    ts, errs = [], []
    for r in read_csv(run_dir / "trajectory.csv"):
        if int(r["target"]) == 0:
            continue
        d, b, d0, b0 = (float(r[k]) for k in ("d", "beta", "d0", "beta0"))
        ts.append(float(r["t"]))
        errs.append(math.hypot(d * math.cos(b) - d0 * math.cos(b0), d * math.sin(b) - d0 * math.sin(b0)))
    return np.array(ts), np.array(errs)


def test_windowed_metrics_and_chosen_metric_plots(tiny_mission: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    code = main(
        [
            "batch", str(tiny_mission), "--set", "k=0.5,1", "--set", "noise_d=0,0.02",
            "--seeds", "2", "--out", str(out), "--jobs", "2", "--quiet",
            "--metric", "error_max_window", "--window-after", "1", "--settle-tolerance", "0.3",
        ]
    )  # fmt: skip
    assert code == 0
    rows = read_csv(out / "results.csv")
    assert len(rows) == 8
    for row in rows:
        t, err = _errors_by_hand(out / row["run_id"])
        tail = err[t >= 1.0 - 1e-9]
        assert float(row["error_rms_window"]) == pytest.approx(math.sqrt(np.mean(tail**2)), rel=1e-12)
        assert float(row["error_max_window"]) == pytest.approx(tail.max(), rel=1e-12)
        assert row["window_after"] == "1.0" and row["settle_tolerance"] == "0.3"
        outside = sorted({ti for ti, e in zip(t, err, strict=True) if e > 0.3})
        times = sorted(set(t))
        expected = times[0] if not outside else times[times.index(outside[-1]) + 1]
        assert float(row["settle_time"]) == expected
    plots = sorted(p.name for p in (out / "plots").glob("*.png"))
    assert plots == [
        "tiny__error_max_window__k_x_noise_d.png",
        "tiny__error_max_window__vs__k.png",
        "tiny__error_max_window__vs__noise_d.png",
    ]


def test_an_unknown_metric_is_refused_before_any_run(
    tiny_mission: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    code = main(["batch", str(tiny_mission), "--out", str(out), "--metric", "eror_rms_window"])
    assert code == 2
    err = capsys.readouterr().err
    assert "unknown metric 'eror_rms_window'" in err and "did you mean error_rms_window?" in err
    assert "Traceback" not in err and not out.exists()


def test_seeds_zero_says_what_to_write(tiny_mission: Path, tmp_path: Path, capsys) -> None:
    assert main(["batch", str(tiny_mission), "--seeds", "0", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "a single number N counts seeds 0..N-1" in err and "--seeds 1" in err
    with pytest.raises(ParameterError):
        parse_seeds("0")
    assert parse_seeds("0..0") == (0,)


def test_expectation_failures_are_not_counted_as_failed_and_not_reprinted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mission = tmp_path / "tiny.mission"
    mission.write_text(FAILING)
    specs = plan_batch([mission], {"k": ("0.5", "1")}, (0,), plots=False)
    seen: list[tuple[int, int, int]] = []
    result = run_batch(
        specs, tmp_path / "api", jobs=2, aggregate_plots=False,
        progress=lambda done, failed, total: seen.append((done, failed, total)),
    )  # fmt: skip
    assert {r.status for r in result.records} == {"expectation_failed"}
    assert seen[-1] == (2, 0, 2), "the bar's 'failed' agrees with the summary's"

    out = tmp_path / "out"
    argv = ["batch", str(mission), "--set", "k=0.5,1", "--out", str(out), "--no-plots"]
    assert main(argv) == 1
    first = capsys.readouterr()
    assert first.err.count("expectation_failed: tiny/") == 2
    assert "0 failed" in first.out
    assert main(argv) == 1
    again = capsys.readouterr()
    assert "expectation_failed: tiny/" not in again.err
    assert "2 run(s) reused from an earlier batch did not pass" in again.err
    assert "(2 reused)" in again.out


def test_eta_is_never_infinite() -> None:
    assert "inf" not in eta_text(5.0, 0.0) and "--" in eta_text(5.0, 0.0)
    assert eta_text(5.0, 0.5) == "eta    5.0s"

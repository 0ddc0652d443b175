"""FCTL_KERNEL: which path runs, and what a bad value or a machine the twins cannot serve gives."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from fctl import fast

MISSION = Path(__file__).resolve().parents[2] / "missions" / "paper" / "fig5_serial.mission"


def _run(tmp_path: Path, kernel: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, FCTL_KERNEL=kernel)
    cmd = [sys.executable, "-m", "fctl", "run", str(MISSION), "--duration", "1", "--no-plots", "--quiet", "--out", str(tmp_path / "run")]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)


def test_a_bad_value_is_a_clear_error_and_writes_nothing(tmp_path: Path) -> None:
    done = _run(tmp_path, "fortran")
    assert done.returncode == 2, done.stderr
    assert "FCTL_KERNEL='fortran': expected one of auto, numpy, numba" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "run" / "trajectory.csv").exists()


@pytest.mark.parametrize("kernel", ["numpy", "auto"])
def test_the_reference_and_auto_paths_run(tmp_path: Path, kernel: str) -> None:
    done = _run(tmp_path, kernel)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "run" / "trajectory.csv").stat().st_size > 0


def test_auto_leaves_small_single_runs_on_numpy_and_loads_for_large_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("numba")
    monkeypatch.setenv("FCTL_KERNEL", "auto")
    monkeypatch.setattr(fast, "_forced", None)
    monkeypatch.setattr(fast, "twins", None)
    monkeypatch.setattr(fast, "ON", False)
    fast.activate(fast.AUTO_MIN_ROBOT_TICKS - 1)
    assert fast.ON is False and fast.twins is None  # numba's start-up would cost more than it saves
    fast.activate(fast.AUTO_MIN_ROBOT_TICKS)
    assert fast.ON is True
    fast.activate(10)  # loaded now: later runs of this process use them too
    assert fast.ON is True
    monkeypatch.setattr(fast, "twins", None)
    monkeypatch.setattr(fast, "ON", False)
    fast.activate(None)  # a batch worker
    assert fast.ON is True


def test_the_twins_agree_with_this_machines_numpy() -> None:
    tw = pytest.importorskip("fctl.fast.numba_twins")
    assert tw.agrees_with_numpy()


def test_a_machine_whose_numpy_differs_runs_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    tw = pytest.importorskip("fctl.fast.numba_twins")
    monkeypatch.setattr(tw, "agrees_with_numpy", lambda: False)
    monkeypatch.setattr(fast, "twins", None)
    monkeypatch.setattr(fast, "UNAVAILABLE", "")
    monkeypatch.setattr(fast, "ON", False)
    monkeypatch.setattr(fast, "_forced", None)
    monkeypatch.setenv("FCTL_KERNEL", "auto")
    fast.activate(None)
    assert fast.ON is False
    with pytest.raises(fast.KernelError, match="would not reproduce the numpy path"):
        fast.use("numba")

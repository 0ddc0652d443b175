"""FCTL_KERNEL: which path runs, and what a bad value or a machine the twins cannot serve gives."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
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
    monkeypatch.setenv("FCTL_TWINS", "jit")  # a build ahead of time would serve a small run too
    monkeypatch.setattr(fast, "_forced", None)
    monkeypatch.setattr(fast, "twins", None)
    monkeypatch.setattr(fast, "FORM", "")
    monkeypatch.setattr(fast, "ON", False)
    fast.activate(fast.AUTO_MIN_TICKS - 1)
    assert fast.ON is False and fast.twins is None  # numba's start-up would cost more than it saves
    fast.activate(fast.AUTO_MIN_TICKS)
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


def test_batch_refuses_a_bad_value_before_it_starts(tmp_path: Path) -> None:
    env = dict(os.environ, FCTL_KERNEL="gpu")
    cmd = [sys.executable, "-m", "fctl", "batch", str(MISSION), "--seeds", "2", "--duration", "1", "--no-plots", "--quiet", "--out", str(tmp_path / "b")]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    assert done.returncode == 2 and "FCTL_KERNEL='gpu'" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "b").exists()


def test_the_twins_never_call_back_into_python() -> None:
    """A compiled function that returned arrays would call numba's Python code to build them, on
    every call; a SIGINT landing there came out as a SystemError with a traceback instead of
    ending the run as interrupted (seen once in the suite). Twins write into arrays they are
    given, so a tick on the numba path runs no Python function of numba's at all."""
    pytest.importorskip("numba")
    import cProfile
    import pstats

    from fctl.engine.simulation import Simulation
    from fctl.run import RunOptions, prepare_scenario

    mission = MISSION.parent / "fig6b.mission"  # obstacles, switching, both sensors
    _, sc = prepare_scenario(mission, RunOptions(dynamics="kinematic", duration=20.0))
    with fast.using("numba"):
        Simulation(sc, keep_arrays=False).run()  # every specialisation compiled or loaded
        prof = cProfile.Profile()
        prof.enable()
        Simulation(sc, keep_arrays=False).run()
        prof.disable()
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    numba_python = {f"{file}:{name}" for (file, _, name) in stats if f"{os.sep}numba{os.sep}" in file}
    assert not numba_python, numba_python  # e.g. numba/core/serialize.py:_numba_unpickle


def test_an_interrupt_during_compiled_ticks_ends_the_run_cleanly(tmp_path: Path) -> None:
    """End to end: SIGINT on the numba path ends the run as interrupted, without a traceback."""
    after = 0.5
    pytest.importorskip("numba")
    mission = tmp_path / "long.mission"
    mission.write_text(MISSION.read_text().replace("duration 120s", "duration 100000s"))
    assert "100000s" in mission.read_text()
    out = tmp_path / "run"
    env = dict(os.environ, FCTL_KERNEL="numba")
    cmd = [sys.executable, "-m", "fctl", "run", str(mission), "--no-plots", "--quiet", "--allow-large-output", "--out", str(out)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    part = out / "trajectory.csv.part"
    deadline = time.monotonic() + 60
    while not (part.exists() and part.stat().st_size > 2000):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()[1]
        time.sleep(0.05)
    time.sleep(after)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1 and "Traceback" not in err and "SystemError" not in err, err
    assert json.loads((out / "summary.json").read_text())["complete"] is False

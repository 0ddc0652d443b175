"""Issue 13, defects 5, 6 and 19: one writer per output folder, no worker outlives a killed
batch, and interrupts (twice, or during start-up) end cleanly."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_support import TINY, cli, start_fctl, write_mission

from fctl.errors import FctlError
from fctl.results.outdir import claim

LONG = TINY.replace("duration 1s", "duration 100000s")


def _wait_for(condition, timeout: float = 60.0, what: str = "") -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _streaming(part: Path, size: int = 2000):
    return lambda: part.exists() and part.stat().st_size > size


def _stop(proc: subprocess.Popen[str]) -> tuple[str, str]:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    return proc.communicate(timeout=60)


def test_a_second_run_into_the_same_folder_is_refused(tmp_path, capsys):
    mission = write_mission(tmp_path, "long.mission", LONG)
    out = tmp_path / "out"
    first = start_fctl("run", mission, "--out", out, "--no-plots", "--quiet", cwd=tmp_path)
    try:
        _wait_for(_streaming(out / "trajectory.csv.part"), what="the first run to stream")
        short = write_mission(tmp_path, "short.mission")
        r = cli(capsys, "run", short, "--out", out, "--no-plots", "--quiet")
        assert r.code == 2
        assert str(out) in r.err and "another fctl process is writing into this folder" in r.err
        assert (out / "trajectory.csv.part").exists(), "the first run's files were left alone"
    finally:
        _, err = _stop(first)
    assert first.returncode == 1 and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["name"] != "short"


def test_a_second_batch_into_the_same_folder_is_refused(tmp_path, capsys):
    mission = write_mission(tmp_path, "long.mission", LONG)
    out = tmp_path / "batch"
    first = start_fctl("batch", mission, "--out", out, "--jobs", "1", "--no-plots", "--quiet", cwd=tmp_path)
    try:
        _wait_for(_streaming(out / "long" / "default" / "trajectory.csv.part"), what="the batch's run")
        r = cli(capsys, "batch", write_mission(tmp_path), "--out", out, "--no-plots", "--quiet")
        assert r.code == 2 and "another fctl process is writing into this folder" in r.err
        assert not (out / "tiny").exists()
    finally:
        _stop(first)


def _held(folder: Path) -> bool:
    try:
        with claim(folder):
            return False
    except FctlError:
        return True


def test_sigkill_of_a_batch_takes_its_workers_with_it(tmp_path, capsys):
    # Defect 6: a SIGKILLed batch left its workers writing; a rerun raced them.
    mission = write_mission(tmp_path, "long.mission", LONG)
    out = tmp_path / "batch"
    run_dir = out / "long" / "default"
    batch = start_fctl("batch", mission, "--out", out, "--jobs", "1", "--no-plots", "--quiet", cwd=tmp_path)
    _wait_for(_streaming(run_dir / "trajectory.csv.part"), what="the worker to stream")
    assert _held(run_dir), "the worker holds its run's folder"
    os.kill(batch.pid, signal.SIGKILL)
    batch.communicate(timeout=30)
    # The worker notices its batch is gone and dies; its lock goes with it.
    _wait_for(lambda: not _held(run_dir), timeout=20, what="the orphaned worker to die")
    size = (run_dir / "trajectory.csv.part").stat().st_size
    time.sleep(0.5)
    assert (run_dir / "trajectory.csv.part").stat().st_size == size, "nothing writes any more"
    r = cli(capsys, "batch", mission, "--out", out, "--duration", "1", "--jobs", "1", "--no-plots", "--quiet")
    assert r.code == 0, r.err
    assert json.loads((run_dir / "summary.json").read_text())["complete"] is True


@pytest.mark.parametrize("gap", [0.0, 0.02, 0.2], ids=["together", "20ms", "200ms"])
def test_sigint_twice_still_leaves_a_summary(tmp_path, gap):
    # Defect 19: the second interrupt landed in writer.finish and lost summary.json.
    mission = write_mission(tmp_path, "long.mission", LONG)
    out = tmp_path / "out"
    proc = start_fctl("run", mission, "--out", out, "--no-plots", "--quiet", cwd=tmp_path)
    _wait_for(_streaming(out / "trajectory.csv.part", 20000), what="the run to stream")
    proc.send_signal(signal.SIGINT)
    time.sleep(gap)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    rows = (out / "trajectory.csv").read_text().splitlines()[1:]
    assert rows and len(rows) % 2 == 0
    assert not list(out.glob("*.part"))


_EARLY = """\
import importlib.abc, os, signal, sys

class InterruptOnImport(importlib.abc.MetaPathFinder):
    # A Ctrl-C at a fixed point of start-up: while fctl.cli imports its modules.
    def find_spec(self, name, path, target=None):
        if name == "fctl.run":
            os.kill(os.getpid(), signal.SIGINT)
        return None

sys.meta_path.insert(0, InterruptOnImport())
sys.argv = ["fctl", "check", sys.argv[1]]
from fctl.entry import main
raise SystemExit(main())
"""


def test_sigint_during_start_up_prints_no_traceback(tmp_path):
    mission = write_mission(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-c", _EARLY, str(mission)], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip() == "fctl: interrupted"
    assert f"{mission}: ok" not in proc.stdout  # it stopped instead of checking


"""Issue 22, items 4, 18, 19 (last part) and 25: every writer of a run folder takes its lock,
a batch on a full disk and an interrupted batch end with a message and no ``.part`` files, an
interrupt anywhere in start-up ends without a traceback, and a batch's missions share figures."""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from cli_support import TINY, cli, fctl_process, start_fctl, write_mission

import fctl
import fctl.plot
from fctl.errors import FctlError
from fctl.results.outdir import FolderBusy

LONG = TINY.replace("duration 1s", "duration 100000s")

# A Ctrl-C ``delay`` seconds after the start of what ``python -m fctl`` does once Python has
# started (import the fctl package, run fctl.__main__): a timer in the program itself, so the
# wait for a test process to be scheduled does not move the signal.
_INTERRUPT_AFTER = """\
import os, runpy, signal, sys

signal.signal(signal.SIGALRM, lambda signum, frame: os.kill(os.getpid(), signal.SIGINT))
delay, sys.argv = float(sys.argv[1]), ["fctl", "check", sys.argv[2]]
signal.setitimer(signal.ITIMER_REAL, delay)
runpy.run_module("fctl", run_name="__main__", alter_sys=True)
"""

DELAYS_MS = (2, 3, 4, 5, 7, 10, 15, 20, 30, 50, 100)


@pytest.fixture(scope="module")
def compiled_env(tmp_path_factory) -> dict[str, str]:
    """The environment of an installed fctl: its modules compiled beforehand. Without that
    (PYTHONDONTWRITEBYTECODE), Python's compiler spends the first milliseconds on fctl's source
    under Python's own handler, a window no code of fctl's can reach."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(tmp_path_factory.mktemp("pycache"))
    warm = "import fctl.entry, fctl.cli.check, py_compile, fctl; "
    warm += "py_compile.compile(fctl.__file__.replace('__init__', '__main__'))"
    subprocess.run(
        [sys.executable, "-c", warm],
        env=env,
        cwd=tmp_path_factory.getbasetemp(),
        check=True,
        timeout=120,
    )
    return env


@pytest.mark.parametrize("delay_ms", DELAYS_MS, ids=[f"{d}ms" for d in DELAYS_MS])
def test_an_interrupt_anywhere_in_start_up_prints_no_traceback(tmp_path, compiled_env, delay_ms):
    mission = write_mission(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-c", _INTERRUPT_AFTER, str(delay_ms / 1000), str(mission)],
        env=compiled_env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.strip().endswith("fctl: interrupted")
    assert f"{mission}: ok" not in proc.stdout  # it stopped instead of checking


# -- item 4: every writer of a run folder takes its lock ---------------------------------------


def _wait_for(condition: Callable[[], bool], what: str, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _streaming(part: Path, size: int = 2000) -> Callable[[], bool]:
    return lambda: part.exists() and part.stat().st_size > size


def _busy(call: Callable[[], object], folder: Path) -> str:
    with pytest.raises(FolderBusy) as caught:
        call()
    assert isinstance(caught.value, FctlError)
    assert str(folder) in str(caught.value)
    return str(caught.value)


def test_the_python_api_is_refused_a_folder_a_cli_run_writes(tmp_path):
    out = tmp_path / "out"
    cli_run = start_fctl(
        "run",
        write_mission(tmp_path, "long.mission", LONG),
        "--out",
        out,
        "--no-plots",
        "--quiet",
        cwd=tmp_path,
    )
    try:
        _wait_for(_streaming(out / "trajectory.csv.part"), "the CLI run to stream")
        scenario = fctl.compile(write_mission(tmp_path)).scenario
        message = _busy(lambda: fctl.simulate(scenario, out_dir=out), out)
        assert "another fctl process is writing into this folder" in message
        _busy(lambda: fctl.Simulation(scenario, out_dir=out).reset(), out)
        size = (out / "trajectory.csv.part").stat().st_size
        _wait_for(_streaming(out / "trajectory.csv.part", size), "the CLI run to go on writing")
    finally:
        cli_run.send_signal(signal.SIGINT)
        _, err = cli_run.communicate(timeout=60)
    assert cli_run.returncode == 1 and "Traceback" not in err, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["name"] == "long" and summary["complete"] is False


def test_a_cli_run_is_refused_a_folder_a_simulation_writes(tmp_path):
    out = tmp_path / "out"
    scenario = fctl.compile(write_mission(tmp_path)).scenario
    with fctl.Simulation(scenario, out_dir=out) as sim:
        sim.reset()
        sim.step()
        r = fctl_process(
            "run",
            write_mission(tmp_path, "other.mission"),
            "--out",
            out,
            "--no-plots",
            cwd=tmp_path,
        )
        assert r.code == 2 and "another fctl process is writing into this folder" in r.err, r.err
        assert (out / "trajectory.csv.part").exists(), "the simulation's files were left alone"
        while not sim.done:
            sim.step()
    assert json.loads((out / "summary.json").read_text())["complete"] is True


def test_two_simulations_of_one_process_never_share_a_folder(tmp_path):
    out = tmp_path / "out"
    scenario = fctl.compile(write_mission(tmp_path)).scenario
    first = fctl.Simulation(scenario, out_dir=out)
    first.reset()
    message = _busy(lambda: fctl.simulate(scenario, out_dir=out), out)
    assert "another simulation of this process" in message and "close()" in message
    while not first.done:
        first.step()
    first.close()
    assert fctl.simulate(scenario, out_dir=out).summary["complete"] is True  # released


# -- item 18: a batch on a full disk ------------------------------------------------------------


@pytest.mark.parametrize("kilobytes", [4, 8], ids=["end-files", "run-files"])
def test_a_batch_on_a_full_disk_names_the_file_and_leaves_no_part_files(tmp_path, kilobytes):
    # As test_hostile_cli.py::test_a_full_disk_ends_like_an_interrupt: a file-size limit fails
    # the writes (EFBIG) where a full disk would (ENOSPC). At 4 kB the runs' data and the batch's
    # index.html fail; at 8 kB only the runs' trajectories.
    mission = write_mission(tmp_path, text=TINY.replace("duration 1s", "duration 2s"))
    out = tmp_path / "b"

    def small_files() -> None:
        limit = kilobytes * 1024
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "fctl",
            "batch",
            mission,
            "--seeds",
            "2",
            "--out",
            out,
            "--jobs",
            "1",
            "--no-plots",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        preexec_fn=small_files,
    )
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    assert not list(out.rglob("*.part"))
    if kilobytes == 4:
        assert (
            f"{out / 'index.html'}: error: cannot write the batch's results: File too large"
            in proc.stderr
        )
    else:
        for seed in (0, 1):
            run_dir = out / "tiny" / f"seed={seed}"
            text = f"{run_dir}: error: the run stopped early: cannot write trajectory.csv: File too large"
            assert text in proc.stderr
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 3 and all(",failed," in r and "File too large" in r for r in rows[1:])


def test_a_run_that_cannot_write_its_final_files_names_the_file(tmp_path):
    mission = write_mission(tmp_path)
    out = tmp_path / "o"

    def tiny_files() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (1024, 1024))

    proc = subprocess.run(
        [sys.executable, "-m", "fctl", "run", mission, "--out", out, "--no-plots", "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        preexec_fn=tiny_files,
    )
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert f"{out / 'scene.json'}: error: cannot write the run: File too large" in proc.stderr
    assert not list(out.glob("*.part"))


# -- item 25: an interrupted batch ----------------------------------------------------------------


def test_an_interrupted_batch_says_what_is_finished_and_leaves_no_part_files(tmp_path):
    short = write_mission(tmp_path)
    long = write_mission(tmp_path, "long.mission", LONG)
    out = tmp_path / "b"
    batch = start_fctl(
        "batch", short, long, "--out", out, "--jobs", "1", "--no-plots", "--quiet", cwd=tmp_path
    )
    try:
        _wait_for(
            _streaming(out / "long" / "default" / "trajectory.csv.part"), "the long run to stream"
        )
    finally:
        os.killpg(batch.pid, signal.SIGINT)  # Ctrl-C reaches the batch and its workers
        _, err = batch.communicate(timeout=60)
    assert batch.returncode == 1, err
    assert "Traceback" not in err, err
    assert "interrupted: 1 of 2 runs finished, 1 not (long/default)" in err
    assert "run the same fctl batch command again to resume" in err
    assert not list(out.rglob("*.part"))
    assert json.loads((out / "tiny" / "default" / "summary.json").read_text())["complete"] is True


def test_a_batch_of_two_missions_compares_them_on_one_figure(tmp_path, capsys, monkeypatch):
    import fctl.plot.figure

    drawn: dict[str, tuple[str, list[str]]] = {}
    save = fctl.plot.figure.save_figure

    def recording(fig, out_dir, name, formats):  # noqa: ANN001, ANN202
        ax = fig.axes[0]
        drawn[name] = (
            ax.get_title(),
            [line.get_label() for line in ax.lines if not line.get_label().startswith("_")],
        )
        return save(fig, out_dir, name, formats)

    monkeypatch.setattr(fctl.plot.figure, "save_figure", recording)
    paper = write_mission(tmp_path, "paper_law.mission")
    mine = write_mission(tmp_path, "my_law.mission", TINY.replace("k=0.5", "k=0.9"))
    out = tmp_path / "b"
    r = cli(capsys, "batch", paper, mine, "--seeds", "2", "--out", out, "--jobs", "1", "--quiet")
    assert r.code == 0, r.err
    title, labels = drawn["missions__error_rms_window"]
    assert sorted(labels) == ["my_law", "paper_law"], "one series per mission, by its name"
    assert title.split(": ")[0] in ("paper_law vs my_law", "my_law vs paper_law")
    assert "error_rms_window vs mission" in title
    assert (out / "plots" / "missions__error_rms_window.png").is_file()
    assert (out / "plots" / "missions__settle_time.png").is_file()
    # A run's own figures are titled with its mission's name, not its folder's ("seed=0").
    run = fctl.plot.load_run(out / "my_law" / "seed=0")
    assert fctl.plot.plot_trajectory(run).axes[0].get_title() == "my_law"
    assert fctl.plot.plot_modes(run).axes[0].get_title() == "my_law: modes"
    assert fctl.plot.plot_errors(run).axes[0].get_title() == "my_law: formation errors"

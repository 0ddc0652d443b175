"""Calling the CLI in-process (``fctl.cli.main`` with argv) or as a subprocess, for the defect
regression tests of issue 13: each checks the exit status, the message and the files."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from fctl.cli import main

# Two robots in a column, kinematic, one second: a run takes a fraction of a second.
TINY = """\
world empty
robot ideal
dynamics kinematic
team 2 column spacing=0.8
leader v=0.1 omega=0
duration 1s
serial d0=0.8 k=0.5
"""


@dataclass(frozen=True)
class Result:
    code: int
    out: str
    err: str


def cli(capsys: pytest.CaptureFixture[str], *argv: object) -> Result:
    # An option argparse refuses ends the process with exit 2 (SystemExit), as the shell sees it.
    try:
        code = main([str(a) for a in argv])
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else 1
    captured = capsys.readouterr()
    return Result(code, captured.out, captured.err)


def fctl_process(*argv: object, cwd: Path, timeout: float = 120) -> Result:
    proc = subprocess.run(
        [sys.executable, "-m", "fctl", *map(str, argv)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return Result(proc.returncode, proc.stdout, proc.stderr)


def write_mission(folder: Path, name: str = "tiny.mission", text: str = TINY) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path


def start_fctl(*argv: object, cwd: Path) -> subprocess.Popen[str]:
    """``python -m fctl ARGV`` started in its own session (a signal to its group reaches no
    test process), for tests that signal or race it."""
    return subprocess.Popen(
        [sys.executable, "-m", "fctl", *map(str, argv)],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )

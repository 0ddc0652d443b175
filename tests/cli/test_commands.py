"""The other subcommands end to end: fctl test, the pytest plugin, check, fmt, graph, --gui."""

import os
import subprocess
import sys

PASSING = """\
mission passing
dynamics kinematic
robot ideal
team 2 column spacing=0.8
duration 3s
serial d0=0.8
expect no collision
"""

FAILING = PASSING.replace("mission passing", "mission failing") + "expect collisions > 0\n"


def _fctl(*args, cwd, env=None):
    return subprocess.run(
        [sys.executable, "-m", "fctl", *args], cwd=cwd, capture_output=True, text=True, timeout=300, env=env
    )


def _missions(tmp_path):
    d = tmp_path / "missions"
    d.mkdir()
    (d / "passing.mission").write_text(PASSING)
    (d / "failing.mission").write_text(FAILING)
    return d


def test_fctl_test_reports_like_a_test_runner(tmp_path):
    d = _missions(tmp_path)
    r = _fctl("test", str(d), "--out", str(tmp_path / "runs"), cwd=tmp_path)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "PASS" in r.stdout and "FAIL" in r.stdout
    assert "1 passed, 1 failed" in r.stdout
    (d / "failing.mission").unlink()
    assert _fctl("test", str(d), "--out", str(tmp_path / "runs"), cwd=tmp_path).returncode == 0


def test_pytest_collects_mission_files(tmp_path):
    d = _missions(tmp_path)
    r = subprocess.run(
        [sys.executable, "-m", "pytest", str(d), "-q", "-p", "no:cacheprovider", "--rootdir", str(tmp_path)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert "1 failed, 1 passed" in r.stdout, r.stdout
    assert "expectation failed: collisions > 0" in r.stdout


def test_check_fmt_and_graph(tmp_path):
    d = _missions(tmp_path)
    m = d / "passing.mission"
    r = _fctl("check", str(m), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    messy = d / "messy.mission"
    messy.write_text("serial    d0=0.8\n\n\n\nteam 2 column\n")
    assert _fctl("fmt", "--check", str(messy), cwd=tmp_path).returncode == 1
    assert _fctl("fmt", str(messy), cwd=tmp_path).returncode == 0
    assert _fctl("fmt", "--check", str(messy), cwd=tmp_path).returncode == 0
    out = tmp_path / "graph.dot"
    r = _fctl("graph", str(m), "-o", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert out.read_text().lstrip().startswith("digraph")


def test_gui_without_a_display_exits_with_a_clear_message(tmp_path):
    d = _missions(tmp_path)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = _fctl("run", str(d / "passing.mission"), "--gui", cwd=tmp_path, env=env)
    assert r.returncode == 2
    assert "no display" in r.stderr and "Traceback" not in r.stderr

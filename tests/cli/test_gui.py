"""`fctl run --gui` on a virtual display (Xvfb): the GUI loop runs a mission to its end."""

import shutil
import subprocess
import sys

import pytest

MISSION = "dynamics kinematic\nduration 3s\nteam 2 column\nserial\n"


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="no xvfb-run (Debian's xvfb) for a virtual display")
def test_gui_runs_on_a_virtual_display(tmp_path):
    mission = tmp_path / "gui.mission"
    mission.write_text(MISSION)
    r = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 640x480x24", sys.executable, "-m", "fctl", "run", str(mission), "--gui", "--speed", "20"],
        capture_output=True,
        text=True,
        timeout=180,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Traceback" not in r.stderr

"""`fctl run --gui` on a virtual display (Xvfb): the same run as without the GUI, watched."""

import json
import shutil
import subprocess
import sys

import pytest

MISSION = "dynamics physics\nduration 3s\nteam 2 column\nneighbour noise_d=0.01\nserial\nexpect complete\n"


def _run(tmp_path, *args, gui):
    prefix = ["xvfb-run", "-a", "-s", "-screen 0 640x480x24"] if gui else []
    extra = ["--gui", "--speed", "50"] if gui else []
    return subprocess.run(
        [*prefix, sys.executable, "-m", "fctl", "run", "gui.mission", *args, *extra],
        capture_output=True,
        text=True,
        timeout=180,
        cwd=tmp_path,
    )


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="no xvfb-run (Debian's xvfb) for a virtual display")
def test_gui_run_is_the_same_run_with_every_option(tmp_path):
    (tmp_path / "gui.mission").write_text(MISSION)
    options = ["--seed", "4", "--duration", "2", "--dynamics", "kinematic", "--no-plots"]
    watched = _run(tmp_path, *options, "--out", "watched", gui=True)
    assert watched.returncode == 0, watched.stderr[-2000:]
    assert "Traceback" not in watched.stderr
    plain = _run(tmp_path, *options, "--out", "plain", gui=False)
    assert plain.returncode == 0, plain.stderr[-2000:]
    for name in ("trajectory.csv", "events.jsonl"):
        assert (tmp_path / "watched" / name).read_bytes() == (tmp_path / "plain" / name).read_bytes()
    summary = json.loads((tmp_path / "watched" / "summary.json").read_text())
    assert summary["seed"] == 4 and summary["dynamics"] == "kinematic"
    assert summary["simulated_time"] == pytest.approx(2.0)
    assert summary["expectations_passed"] is True
    assert not list((tmp_path / "watched").glob("*.png"))

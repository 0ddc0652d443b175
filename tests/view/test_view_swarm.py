"""A big team's view.html stays light: at most MAX_ROBOT_FRAMES robot-frames and MAX_FRAMES
frames embedded, says so on the page, and draws every robot (as dots beyond 2,000)."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest
from chromium_support import FLAGS, chromium
from run_dirs import write_swarm_run
from test_view import selftest

from fctl.cli import main
from fctl.view import page
from fctl.view.page import MAX_FRAMES, MAX_ROBOT_FRAMES, page_stride

# What one robot-frame costs in the page: 30 bytes of arrays, base64-encoded.
BYTES_PER_ROBOT_FRAME = 40


def data_block(html: str) -> dict:
    block = re.search(r'<script type="application/json" id="fctl-data">(.*?)</script>', html, re.S)
    assert block
    return json.loads(block.group(1))


@pytest.mark.parametrize(
    ("ticks", "robots"), [(1201, 10_000), (12_001, 1_000), (60_001, 3), (3, 100_000)]
)
def test_the_stride_keeps_a_page_within_both_budgets(ticks: int, robots: int) -> None:
    stride = page_stride(ticks, robots)
    frames = len(range(0, ticks, stride)) + 1
    assert frames * robots <= max(MAX_ROBOT_FRAMES, 2 * robots)  # two frames at the least
    assert frames <= MAX_FRAMES + 1
    assert page_stride(ticks, robots, stride=stride + 5) == stride + 5  # the user's, if larger


def test_a_small_teams_page_keeps_every_tick() -> None:
    assert page_stride(4_000, 6) == 1  # the paper's longest missions, logged at 20 Hz


def test_a_big_page_embeds_every_stride_th_tick_and_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The budget shrunk to fit a small test: 2,100 robots x 41 ticks is 86,100 robot-frames.
    monkeypatch.setattr(page, "MAX_ROBOT_FRAMES", 50_000)
    run = write_swarm_run(tmp_path / "big", robots=2_100, ticks=41)
    assert main(["view", str(run)]) == 0
    html = (run / "view.html").read_text()
    data = data_block(html)
    assert data["stride"] == 2 and data["logged_ticks"] == 41
    assert len(data["t"]) == 21 and data["t"][-1] == 20.0  # the last tick is kept
    assert len(data["t"]) * 2_100 <= 50_000
    assert len(html) < 2_100 * len(data["t"]) * BYTES_PER_ROBOT_FRAME + 200_000
    report = selftest(run / "view.html", "selftest=10", tmp_path)
    assert report["robots"] == 2_100 and len(report["positions"]["10"]) == 2_100
    drawn = {int(r[0]): r[1:3] for r in report["positions"]["10"]}
    # write_swarm_run: R2100 is 9 places back in row 209, its error decayed to ~0 at 10 s.
    assert drawn[2100] == pytest.approx([1.0 - 0.8 * 9, -0.8 * 209], abs=1e-3)
    assert report["ink"] > 0.0  # the dots and trails reached the canvas


def test_the_page_says_how_it_was_decimated(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # 500 robot-frames for 50 robots: 10 frames at most, so every 4th of 30 ticks (and the last).
    monkeypatch.setattr(page, "MAX_ROBOT_FRAMES", 500)
    run = write_swarm_run(tmp_path / "run", robots=50, ticks=30)
    assert main(["view", str(run)]) == 0
    done = selftest_dom(run / "view.html", tmp_path)
    about = re.search(r'<span id="about">(.*?)</span>', done, re.S)
    assert about and "frames: 1 in 4 of 30 logged ticks" in about.group(1)


def selftest_dom(page_path: Path, tmp_path: Path) -> str:
    cmd = [chromium(), *FLAGS, "--dump-dom", f"--user-data-dir={tmp_path / 'dom'}", page_path.as_uri()]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout

"""``fctl view``: a self-contained page whose drawn positions match trajectory.csv, in Chromium."""

from __future__ import annotations

import csv
import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from chromium_support import FLAGS, chromium

from fctl.cli import main
from fctl.view import write_view

HEADER = "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"
CHROMIUM_FLAGS = (*FLAGS, "--dump-dom")


def write_run(directory: Path, robots: int, ticks: int, dt: float = 0.5) -> Path:
    """Robots on circles of different radii and speeds (so every pose is distinct)."""
    directory.mkdir(parents=True)
    lines = [HEADER]
    for k in range(ticks):
        t = k * dt
        for rid in range(1, robots + 1):
            radius = 1.0 + 0.37 * rid
            w = 0.05 + 0.003 * rid
            a = w * t + 0.1 * rid
            x, y = radius * math.cos(a), radius * math.sin(a)
            theta = math.atan2(math.sin(a + math.pi / 2), math.cos(a + math.pi / 2))
            mode = "serial" if (rid + k) % 3 else "parallel"
            target = rid - 1
            rel = "0,0,0,0,0,0,0,0" if rid == 1 else f"{0.8 + 0.01 * k!r},{0.1 * rid!r},{0.02!r},0.8,0.1,0,0.8,0"
            lines.append(f"{t!r},{rid},{target},{x!r},{y!r},{theta!r},0.1,0,{mode},{rel},1.5")
    (directory / "trajectory.csv").write_text("\n".join(lines) + "\n")
    (directory / "events.jsonl").write_text("")
    world = {"name": "w", "cylinders": [{"center": [0.0, 0.0], "radius": 0.3}],
             "bounds": {"xmin": -3.0, "xmax": 3.0, "ymin": -3.0, "ymax": 3.0}}  # fmt: skip
    from fctl.scenario.world import World

    scene = {"name": "v", "robot": {"radius": 0.1}, "modes": ["parallel", "serial"],
             "world": World.from_dict(world).to_dict()}  # fmt: skip
    (directory / "scene.json").write_text(json.dumps(scene))
    return directory


def rows_at(run_dir: Path, t: float) -> dict[int, tuple[float, float, float]]:
    out = {}
    with (run_dir / "trajectory.csv").open(newline="") as fh:
        for r in csv.DictReader(fh):
            if float(r["t"]) == t:
                out[int(r["robot"])] = (float(r["x"]), float(r["y"]), float(r["theta"]))
    return out


def selftest(page: Path, fragment: str, tmp_path: Path) -> dict:
    cmd = [chromium(), *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}", f"{page.as_uri()}#{fragment}"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    m = re.search(r'<pre id="selftest">(.*?)</pre>', done.stdout, re.S)
    assert m, f"no self-test report in the page:\n{done.stdout[-1500:]}\n{done.stderr[-1500:]}"
    return json.loads(m.group(1))


def test_the_page_is_self_contained(tmp_path: Path) -> None:
    page = write_view(write_run(tmp_path / "run", 3, 10))
    html = page.read_text()
    assert page == tmp_path / "run" / "view.html"
    assert "<script src" not in html and "<link" not in html
    assert not re.search(r"(src|href)=[\"']?(https?:)?//", html)
    assert "http://" not in html and "https://" not in html
    data = json.loads(re.search(r'<script type="application/json" id="fctl-data">(.*?)</script>', html, re.S).group(1))
    assert data["robots"] == [1, 2, 3] and len(data["t"]) == 10
    x = np.frombuffer(__import__("base64").b64decode(data["arrays"]["x"]), dtype="<f4").reshape(10, 3)
    assert x[4, 1] == pytest.approx((1.0 + 0.74) * math.cos(0.056 * 2.0 + 0.2), rel=1e-6)


def test_positions_drawn_at_two_cursor_times_match_trajectory_csv(tmp_path: Path) -> None:
    run = write_run(tmp_path / "run", 5, 40)
    assert main(["view", str(run)]) == 0
    report = selftest(run / "view.html", "selftest=3.5,12,12.25", tmp_path)
    assert report["robots"] == 5
    for t in ("3.5", "12"):
        drawn = {int(r[0]): r[1:] for r in report["positions"][t]}
        expected = rows_at(run, float(t))
        assert set(drawn) == set(expected) == {1, 2, 3, 4, 5}
        for rid, pose in expected.items():
            # float32 on the page: 7 significant digits.
            np.testing.assert_allclose(drawn[rid], pose, rtol=2e-6, atol=2e-6)
    # Between two logged ticks the page interpolates linearly (headings the short way round).
    a, b = rows_at(run, 12.0), rows_at(run, 12.5)
    mid = {int(r[0]): r[1:] for r in report["positions"]["12.25"]}
    for rid in a:
        np.testing.assert_allclose(mid[rid][:2], np.add(a[rid][:2], b[rid][:2]) / 2, atol=2e-6)


def test_a_thousand_robots_are_all_drawn(tmp_path: Path) -> None:
    # How fast a frame redraws is measured by bench/view_frame.py, not asserted here: the
    # machines are shared, so a timed test would pass or fail with the load.
    run = write_run(tmp_path / "big", 1000, 60)
    page = write_view(run)
    report = selftest(page, "selftest=10", tmp_path)
    assert report["robots"] == 1000 and len(report["positions"]["10"]) == 1000
    expected = rows_at(run, 10.0)
    drawn = {int(r[0]): r[1:] for r in report["positions"]["10"]}
    for rid in (1, 500, 1000):
        np.testing.assert_allclose(drawn[rid], expected[rid], rtol=2e-6, atol=2e-6)
    assert report["frame"]["median_ms"] > 0.0


def test_bad_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["view", str(tmp_path / "nowhere")]) == 2
    assert "no such run directory" in capsys.readouterr().err
    run = write_run(tmp_path / "run", 2, 3)
    assert main(["view", str(run), "-o", str(tmp_path / "page.txt")]) == 2
    err = capsys.readouterr().err
    assert ".html" in err and "Traceback" not in err


def test_a_mixed_team_page_draws_each_robot_with_its_own_size(tmp_path: Path) -> None:
    # scene.json of a mixed team: robot_profiles, each robot's own radius and sensor mounts.
    run = write_run(tmp_path / "run", 3, 10)
    scene = json.loads((run / "scene.json").read_text())
    scene["robot_profiles"] = [
        {"radius": r, "neighbour_mount": {"x": m, "z": 0.09}, "obstacle_mount": {"x": m, "z": 0.08}}
        for r, m in ((0.1, 0.0), (0.05, 0.02), (0.2, 0.1))
    ]
    (run / "scene.json").write_text(json.dumps(scene))
    assert main(["view", str(run)]) == 0
    html = (run / "view.html").read_text()
    data = json.loads(re.search(r'<script type="application/json" id="fctl-data">(.*?)</script>', html, re.S).group(1))
    assert data["radii"] == [0.1, 0.05, 0.2] and data["radius"] == 0.2
    assert data["sensors"]["neighbour"]["mounts"] == [0.0, 0.02, 0.1]
    report = selftest(run / "view.html", "selftest=2", tmp_path)  # the page draws without an error
    assert report["robots"] == 3 and len(report["positions"]["2"]) == 3

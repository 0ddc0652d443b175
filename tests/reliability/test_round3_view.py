"""``fctl view`` in headless Chromium: no value from a run becomes markup or script, and the
page shows the whole run with axes in metres and robot labels (issue 22, items 1 and 24).

Each hostile payload, if it ever ran, would leave a mark the dumped DOM shows: ``data-xss="42"``
on the root element (a value the payload computes, so its own text never matches) or a changed
``document.title``. The page draws into a canvas; its self-test report (``#selftest=T``) says
what it drew, and the canvas carries ``data-frames`` once a frame is drawn.
"""

from __future__ import annotations

import html
import json
import math
import re
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from chromium_support import FLAGS, chromium
from cli_support import fctl_process, write_mission

from fctl.cli import main
from fctl.results import load_run
from fctl.view import view_data

MARK = "document.documentElement.dataset.xss=6*7"
HOSTILE = (
    "</script><script>" + MARK + "</script>",
    '"><img src=x onerror=' + MARK + ">",
    "{{data}}",
    "<!--<script>",
    "{{script}}{{title}}<svg onload=" + MARK + ">",
    "&amp;\u2028\u2029<!--",
)
# Folder names: no "/" in a name.
HOSTILE_FOLDERS = (
    "{{data}}<img src=x onerror=document.title=31337>",
    "<!--<script>",
)

# Two robots, two modes and a switch (a guard in events.jsonl), two seconds, kinematic.
SWITCHING = """\
mission view_probe
world empty
robot ideal
dynamics kinematic
team 2 column spacing=0.8
leader v=0.1 omega=0
duration 2s
mode a: serial d0=0.8 k=0.5
mode b: serial d0=0.8 k=0.5
a -> b when time >= 1s
"""
FIG7 = Path(__file__).resolve().parents[2] / "missions" / "paper" / "fig7_switching.mission"
CHROMIUM_FLAGS = (
    *FLAGS,
    "--window-size=1280,800",
    "--virtual-time-budget=5000",  # let the page finish its frames before the DOM is dumped
)


def load_page(page: Path, tmp_path: Path, fragment: str = "selftest=0.5,1.5") -> str:
    """The page's DOM after its script ran in headless Chromium."""
    profile = tmp_path / f"chromium-profile-{len(list(tmp_path.glob('chromium-profile-*')))}"
    cmd = [
        chromium(),
        *CHROMIUM_FLAGS,
        f"--user-data-dir={profile}",
        "--dump-dom",
        f"{page.as_uri()}#{fragment}",
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def report_of(dom: str) -> dict[str, Any]:
    m = re.search(r'<pre id="selftest">(.*?)</pre>', dom, re.S)
    assert m, f"the page's script did not finish (no self-test report):\n{dom[-1500:]}"
    return json.loads(html.unescape(m.group(1)))


def element_text(dom: str, pattern: str) -> str:
    m = re.search(pattern, dom, re.S)
    assert m, f"{pattern!r} is not in the page"
    return html.unescape(re.sub(r"<[^>]*>", "", m.group(1)))


def assert_no_script_ran(dom: str, name: str) -> None:
    assert 'data-xss="42"' not in dom, "a payload ran (it marked the root element)"
    assert element_text(dom, r"<title>(.*?)</title>") == f"{name} - fctl view", (
        "a payload set the title"
    )


def assert_drawn(dom: str, robots: int) -> dict[str, Any]:
    """The page drew every robot, visibly, with its axes and labels."""
    report = report_of(dom)
    assert report["robots"] == robots
    for drawn in report["positions"].values():
        assert len(drawn) == robots
    assert report["ink"] > 1e-4, "the plot is blank"
    assert re.search(r'<canvas id="canvas"[^>]*data-frames="[1-9]\d*"', dom)
    return report


def run_cli(tmp_path: Path, out: Path, mission_text: str = SWITCHING) -> Path:
    mission = write_mission(tmp_path / "mission", "probe.mission", mission_text)
    done = fctl_process("run", mission, "--out", out, cwd=tmp_path)
    assert done.code == 0, done.err
    return out


def view(run: Path) -> Path:
    assert main(["view", str(run)]) == 0
    return run / "view.html"


# ---- item 1: no script from run data ------------------------------------------------------


@pytest.mark.parametrize("folder", HOSTILE_FOLDERS, ids=["placeholder-and-img", "comment-script"])
def test_a_hostile_run_folder_name_is_shown_as_text(tmp_path: Path, folder: str) -> None:
    run = run_cli(tmp_path, tmp_path / "runs" / folder)
    dom = load_page(view(run), tmp_path)
    assert_no_script_ran(dom, folder)
    assert element_text(dom, r'<strong id="name">(.*?)</strong>') == folder
    assert_drawn(dom, robots=2)


def hostile(value: Any, counter: list[int]) -> Any:
    """Every string of a JSON value replaced by a hostile one (in turn), structure kept."""
    if isinstance(value, str):
        counter[0] += 1
        return HOSTILE[counter[0] % len(HOSTILE)] + f" #{counter[0]}"
    if isinstance(value, list):
        return [hostile(v, counter) for v in value]
    if isinstance(value, dict):
        return {k: hostile(v, counter) for k, v in value.items()}
    return value


def make_hostile_run(tmp_path: Path) -> tuple[Path, dict[str, str]]:
    """A real run whose scene.json, trajectory.csv mode names and events' strings are hostile.

    Returns the run and the hostile names the page must show as text.
    """
    run = run_cli(tmp_path, tmp_path / "runs" / "<!--<script>")
    modes = {"a": HOSTILE[0], "b": HOSTILE[3] + HOSTILE[1]}
    scene = hostile(json.loads((run / "scene.json").read_text()), [0])
    scene["modes"] = [modes["a"], modes["b"]]
    scene["name"], scene["world"]["name"], scene["robot"]["name"] = (
        HOSTILE[1],
        HOSTILE[2],
        HOSTILE[4],
    )
    (run / "scene.json").write_text(json.dumps(scene))
    lines = (run / "trajectory.csv").read_text().splitlines()
    column = lines[0].split(",").index("mode")
    for j in range(1, len(lines)):
        cells = lines[j].split(",")
        cells[column] = modes[cells[column]]
        lines[j] = ",".join(cells)
    (run / "trajectory.csv").write_text("\n".join(lines) + "\n")
    events = []
    for line in (run / "events.jsonl").read_text().splitlines():
        event = json.loads(line)
        for key in ("from", "to", "guard", "detail", "law"):
            if key in event:
                event[key] = HOSTILE[5] + HOSTILE[0]
        events.append(json.dumps(event))
    (run / "events.jsonl").write_text("\n".join(events) + "\n")
    about = f"mission {HOSTILE[1]} \u00b7 world {HOSTILE[2]} \u00b7 robot {HOSTILE[4]}"
    return run, {"about": about, "guard": HOSTILE[5] + HOSTILE[0], **modes}


def test_hostile_strings_in_every_field_of_a_run_stay_text(tmp_path: Path) -> None:
    run, shown = make_hostile_run(tmp_path)
    dom = load_page(view(run), tmp_path)
    assert_no_script_ran(dom, run.name)
    assert_drawn(dom, robots=2)
    # The names are on the page, as the text they are.
    assert element_text(dom, r'<span id="about">(.*?)</span>') == shown["about"]
    legend = element_text(dom, r'<div id="legend">(.*?)</div>\s*</aside>')
    assert f"mode {shown['a']}" in legend and f"mode {shown['b']}" in legend
    # The self-test leaves the cursor near the end, after the switch at t = 1 s.
    assert element_text(dom, r'<td data-key="guard">(.*?)</td>') == shown["guard"]


def test_the_data_block_holds_no_markup(tmp_path: Path) -> None:
    # Without a browser: the page has exactly its own two script elements, and the data block
    # has no character the HTML tokenizer acts on, yet decodes to the hostile strings.
    run, shown = make_hostile_run(tmp_path)
    page = view(run).read_text(encoding="utf-8")
    assert page.count("<script") == 2 and page.count("</script>") == 2
    assert "<!--" not in page
    m = re.search(r'<script type="application/json" id="fctl-data">(.*?)</script>', page, re.S)
    assert m and not set(m.group(1)) & set("<>&\u2028\u2029")
    data = json.loads(m.group(1))
    assert data["name"] == run.name and data["modes"][:2] == [shown["a"], shown["b"]]
    assert data["about"]["world"] == HOSTILE[2]
    assert {row[4] for row in data["transitions"]} == {shown["guard"]}


def test_a_transition_without_a_robot_id_is_a_located_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The page lists each robot's switches: a record it cannot place is refused, not skipped.
    run = run_cli(tmp_path, tmp_path / "runs" / "damaged")
    events = (run / "events.jsonl").read_text().splitlines()
    events[0] = events[0].replace('"robot": 1,', '"robot": "R1",')
    (run / "events.jsonl").write_text("\n".join(events) + "\n")
    assert main(["view", str(run)]) == 2
    err = capsys.readouterr().err
    assert "events.jsonl: event 1: error: a transition's 'robot' is not a robot id" in err
    assert "Traceback" not in err and not (run / "view.html").exists()


# ---- item 24: axes, robot labels, every pose and fan in view -------------------------------


def fan_points(run_dir: Path) -> np.ndarray:
    """(K, 2) points on every robot's sensor fans at every tick: an oracle sampled densely,
    independent of the page's closed form."""
    run = load_run(run_dir)
    nb, ob = run.neighbour_fov(), run.obstacle_fan()
    ok = np.isfinite(run.x)
    x, y, th = run.x[ok], run.y[ok], run.theta[ok]
    points = [np.stack([x, y], axis=1)]
    for mount, reach, fov in ((run.mount_offset("neighbour"), nb.range, nb.fov),
                              (run.mount_offset("obstacle"), ob.range, ob.fov)):  # fmt: skip
        mx, my = x + mount * np.cos(th), y + mount * np.sin(th)
        for a in np.linspace(-fov / 2, fov / 2, 91):
            points.append(
                np.stack([mx + reach * np.cos(th + a), my + reach * np.sin(th + a)], axis=1)
            )
    return np.concatenate(points)


def assert_inside(points: np.ndarray, limits: list[float], by: float) -> None:
    x0, x1, y0, y1 = limits
    assert points[:, 0].min() >= x0 + by and points[:, 0].max() <= x1 - by, (
        limits,
        points[:, 0].min(),
    )
    assert points[:, 1].min() >= y0 + by and points[:, 1].max() <= y1 - by, (
        limits,
        points[:, 1].min(),
    )


def tick_values(dom: str, axis: str) -> list[float]:
    found = re.findall(
        rf'<text class="tick {axis}"[^>]*data-value="([^"]+)"[^>]*>(-?[\d.]+) m</text>', dom
    )
    assert len(found) >= 3, f"fewer than three {axis} tick labels in metres"
    values = [float(v) for v, _ in found]
    assert [float(label) for _, label in found] == pytest.approx(values, abs=1e-9)
    steps = np.diff(values)
    assert np.all(steps > 0) and np.allclose(steps, steps[0])
    return values


def assert_ticks_span(dom: str, shown: list[float]) -> None:
    """Tick labels along both axes, in metres, over the whole plot (none past its edges)."""
    for axis, lo, hi in (("x", shown[0], shown[1]), ("y", shown[2], shown[3])):
        values = tick_values(dom, axis)
        step = values[1] - values[0]
        assert lo - 1e-9 <= values[0] < lo + step and hi - step < values[-1] <= hi + 1e-9


def test_fig7_shows_the_leaders_whole_fan_with_axes_and_labels(tmp_path: Path) -> None:
    # The issue: at t = 0 the leader's 3 m, 240 degree wedge reached 1.5 m behind it, past
    # the page's edge (its pose plus 0.58 m).
    run = tmp_path / "fig7"
    done = fctl_process("run", FIG7, "--duration", "3", "--out", run, cwd=tmp_path)
    assert done.code == 0, done.err
    limits = view_data(load_run(run))["limits"]
    assert_inside(fan_points(run), limits, by=0.1)

    dom = load_page(view(run), tmp_path, "selftest=0,3")
    report = assert_drawn(dom, robots=4)
    assert_inside(fan_points(run), report["shown"], by=0.1)  # what the plot shows
    assert_ticks_span(dom, report["shown"])
    labels = re.findall(r'<text class="robot-label"[^>]*data-robot="(\d+)"[^>]*>R(\d+)</text>', dom)
    assert sorted(labels) == [(str(i), str(i)) for i in (1, 2, 3, 4)]


def write_ring_run(directory: Path, robots: int, ticks: int) -> Path:
    """``robots`` on concentric circles, the leader R1 on the outermost (the page's edge)."""
    directory.mkdir(parents=True)
    header = (
        "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"
    )
    lines = [header]
    for k in range(ticks):
        for rid in range(1, robots + 1):
            radius = 20.0 - 0.015 * rid
            a = 0.01 * k + 0.00628 * rid
            x, y, th = radius * math.cos(a), radius * math.sin(a), a + math.pi / 2
            lines.append(
                f"{0.5 * k!r},{rid},{rid - 1},{x!r},{y!r},{th!r},0.1,0,m,0.8,0,0,0.8,0,0,0.8,0,1.5"
            )
    (directory / "trajectory.csv").write_text("\n".join(lines) + "\n")
    scene = {"name": "ring", "robot": {"radius": 0.1}, "modes": ["m"]}
    (directory / "scene.json").write_text(json.dumps(scene))
    return directory


def test_a_thousand_robot_leader_is_off_the_page_edge_and_labelled(tmp_path: Path) -> None:
    run = write_ring_run(tmp_path / "ring", 1000, 12)
    limits = view_data(load_run(run))["limits"]
    assert_inside(fan_points(run), limits, by=0.1)
    dom = load_page(view(run), tmp_path, "selftest=0,5.5")
    report = assert_drawn(dom, robots=1000)
    leader = next(r for r in report["positions"]["0"] if r[0] == 1)
    x0, x1, y0, y1 = report["shown"]
    # The leader is at least its neighbour range (3 m, the default) inside the plot.
    assert min(leader[1] - x0, x1 - leader[1], leader[2] - y0, y1 - leader[2]) > 3.0
    labels = re.findall(r'<text class="robot-label"[^>]*data-robot="(\d+)"', dom)
    assert "1" in labels and len(labels) <= 31  # the leader, not a thousand overlapping labels
    assert_ticks_span(dom, report["shown"])

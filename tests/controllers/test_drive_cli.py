"""Issue 10 item 4 through ``fctl run``: the ``drive`` law, and a lost target slowing only the
terms that track it (never avoidance, never ``drive``)."""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

import pytest

from fctl.cli import main

REPO = Path(__file__).resolve().parents[2]

# A follower circling on its own, far from its leader: out of its 0.5 m neighbour range all run.
DRIVE = """\
robot ideal
dynamics kinematic
team 2 at (20, 20, 0), (-1, 0, 0)
leader v=0 omega=0
duration 10s
neighbour range=0.5 {lost}
drive v=0.2 omega=0.1
"""

# Proposition 3's setting (missions/theory/prop3_avoid.mission), shortened: robot 2 avoids a wall.
AVOID = """\
world long_wall
robot ideal
dynamics kinematic
team starts R1, A
leader v=0 omega=0
duration 10s
neighbour {neighbour}
obstacle rays=72 fov=355deg range=3
{body}
"""


def _run(tmp_path: Path, name: str, text: str) -> list[dict[str, str]]:
    mission = tmp_path / f"{name}.mission"
    mission.write_text(text)
    out = tmp_path / name
    assert main(["run", str(mission), "--no-plots", "--out", str(out)]) == 0
    with open(out / "trajectory.csv", newline="") as handle:
        return [row for row in csv.DictReader(handle) if row["robot"] == "2"]


def _events(tmp_path: Path, name: str) -> list[dict[str, object]]:
    lines = (tmp_path / name / "events.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines]


@pytest.mark.parametrize("lost", ["lost=hold", "lost=stop"], ids=["hold", "stop"])
def test_drive_follows_the_unicycle_circle_without_its_target(tmp_path: Path, lost: str) -> None:
    rows = _run(tmp_path, "drive", DRIVE.format(lost=lost))
    assert all(r["lost"] == "1" for r in rows)  # it never saw its target
    last = rows[-1]
    t = float(last["t"])
    assert t == 10.0
    radius, turn = 0.2 / 0.1, 0.1 * t
    # The exact unicycle: a circle of radius v / omega, heading omega t.
    assert float(last["x"]) == pytest.approx(-1 + radius * math.sin(turn), abs=1e-9)
    assert float(last["y"]) == pytest.approx(radius * (1 - math.cos(turn)), abs=1e-9)
    assert float(last["theta"]) == pytest.approx(turn, abs=1e-9)
    assert {float(r["v"]) for r in rows[1:]} == {0.2}


@pytest.mark.parametrize(
    "body",
    ["avoid k1=0.1 k2=0.5", "blend alpha_s=0.7 of avoid k1=0.1 k2=0.5, drive v=0.05"],
    ids=["avoid", "avoid-and-drive"],
)
@pytest.mark.parametrize("lost", ["lost=hold", "lost=stop"], ids=["hold", "stop"])
def test_a_lost_target_does_not_slow_avoidance(tmp_path: Path, body: str, lost: str) -> None:
    (tmp_path / "long_wall.yaml").write_text((REPO / "worlds/long_wall.yaml").read_text())
    seen = _run(tmp_path, "seen", AVOID.format(neighbour="range=30 fov=360deg", body=body))
    blind = _run(tmp_path, "blind", AVOID.format(neighbour=f"range=0.5 {lost}", body=body))
    assert all(r["lost"] == "0" for r in seen)
    assert all(r["lost"] == "1" for r in blind)
    # The robot moves (it backs off the wall and turns), and exactly as when it sees its target.
    assert float(blind[-1]["theta"]) - float(blind[0]["theta"]) > 1.0
    for a, b in zip(seen, blind, strict=True):
        assert (a["x"], a["y"], a["theta"], a["v"], a["omega"]) == (
            b["x"], b["y"], b["theta"], b["v"], b["omega"]
        )
    shutil.rmtree(tmp_path / "seen")


def test_drive_is_checked_like_every_law(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mission = tmp_path / "bad.mission"
    mission.write_text("drive v=0.2s omega=1\n")
    assert main(["check", str(mission)]) == 2
    out = capsys.readouterr()
    assert f"{mission}:1:9: error: drive v is a speed" in out.out + out.err
    good = tmp_path / "good.mission"
    good.write_text("drive   v=0.2m/s omega = 0 -> 5deg/s over 10s\n")
    assert main(["fmt", str(good)]) == 0
    assert good.read_text() == "drive v=0.2m/s omega=0 -> 5deg/s over 10s\n"
    assert main(["fmt", "--check", str(good)]) == 0
    assert main(["check", str(good)]) == 0

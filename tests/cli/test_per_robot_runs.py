"""Issue 10 item 1 through ``fctl run``: the V of five holds each follower at its own link's
set-point, robot 3's sensor outage loses robot 3's target only in its window, and a mixed team
saturates each robot at its own profile's limits, in kinematic and physics dynamics."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from fctl.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "missions" / "examples"


def _run(tmp_path: Path, name: str, dynamics: str, capsys: pytest.CaptureFixture[str]) -> Path:
    out = tmp_path / f"{name}-{dynamics}"
    code = main(["run", str(EXAMPLES / f"{name}.mission"), "--no-plots", "--dynamics", dynamics, "--out", str(out)])
    text = capsys.readouterr()
    assert code == 0, text.out + text.err
    return out


def _rows(run: Path) -> list[dict[str, str]]:
    with (run / "trajectory.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_each_follower_of_the_v_sits_at_its_own_link_set_point(
    tmp_path: Path, dynamics: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = _rows(_run(tmp_path, "v_of_five", dynamics, capsys))
    end = rows[-1]["t"]
    last = {int(r["robot"]): r for r in rows if r["t"] == end}
    # The links of missions/examples/v_of_five.mission: (d0, beta0) of robots 2..5.
    wanted = {2: (0.8, -35.0), 3: (0.8, 35.0), 4: (1.0, -35.0), 5: (1.0, 35.0)}
    for robot, (d0, beta0) in wanted.items():
        r = last[robot]
        assert float(r["d0"]) == pytest.approx(d0) and math.degrees(float(r["beta0"])) == pytest.approx(beta0)
        assert abs(float(r["d"]) - d0) < 1e-3, (robot, r["d"])
        assert abs(math.degrees(float(r["beta"])) - beta0) < 0.1, (robot, r["beta"])
    lines = (tmp_path / f"v_of_five-{dynamics}" / "events.jsonl").read_text().splitlines()
    assert not [e for e in map(json.loads, lines) if e.get("kind") == "collision"]


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_only_robot_3_loses_its_target_and_only_in_its_outage(
    tmp_path: Path, dynamics: str, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _run(tmp_path, "sensor_outage", dynamics, capsys)
    events = [json.loads(line) for line in (run / "events.jsonl").read_text().splitlines()]
    lost = [e for e in events if e.get("kind") == "target_lost"]
    found = [e for e in events if e.get("kind") == "target_found"]
    assert [(e["robot"], e["t"]) for e in lost] == [(3, pytest.approx(15.0))]
    assert [(e["robot"], e["t"]) for e in found] == [(3, pytest.approx(25.0))]
    rows = _rows(run)
    flagged = {(int(r["robot"]), float(r["t"])) for r in rows if r["lost"] in ("1", "True", "true")}
    assert flagged and {robot for robot, _ in flagged} == {3}
    assert all(15.0 <= t < 25.0 for _, t in flagged)


@pytest.mark.parametrize("dynamics", ["kinematic", "physics"])
def test_a_mixed_team_saturates_each_robot_at_its_own_limits(
    tmp_path: Path, dynamics: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = _rows(_run(tmp_path, "mixed_team", dynamics, capsys))
    top = {i: max(abs(float(r["v"])) for r in rows if int(r["robot"]) == i) for i in (1, 2, 3, 4)}
    # v is the commanded (saturated) speed: diffdrive's v_max = 0.5 for R2, none for R3 (ideal),
    # the robot's own limits v_max=0.3 for R4.
    assert 0.49 < top[2] <= 0.5 + 1e-12
    assert top[3] > 0.6
    assert 0.29 < top[4] <= 0.3 + 1e-12

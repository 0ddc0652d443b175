"""``reading F < X`` / ``reading F > X``: guards on any registered sensor's field, in its unit."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from fctl.automaton.model import Event
from fctl.automaton.step import GuardInputs
from fctl.cli import main
from fctl.dsl.files import check_file, format_file
from fctl.registry.events import EventContext, get_event

MISSION = """\
world empty
team 3 column spacing=1
integration kinematic
duration 12s
leader v=0.2 omega=0
obstacle enabled=off
sensor gps = position rate=5Hz
serial d0=1 until reading gps.x > 0.75m then parallel d0=1
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.mission"
    path.write_text(text)
    return path


def test_the_transition_fires_on_the_first_sample_beyond_the_threshold(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["run", str(_write(tmp_path, MISSION)), "--no-plots", "--quiet", "--out", str(out)]) == 0
    with (out / "trajectory.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    switches = {e["robot"]: e for e in events if e["kind"] == "transition"}
    assert sorted(switches) == [1, 2, 3]
    for robot, e in switches.items():
        assert e["guard"] == "reading gps.x > 0.75"
        mine = [(float(r["t"]), float(r["gps.x"])) for r in rows if int(r["robot"]) == robot]
        first = next(t for t, x in mine if x > 0.75)
        assert e["t"] == first and e["values"]["gps.x"] > 0.75
        # The 5 Hz reading held the value below the threshold until that sample.
        assert all(x <= 0.75 for t, x in mine if t < first)


def _ctx(kind: str, values: np.ndarray, value: float, hysteresis: float = 0.0, latch: list[bool] | None = None) -> EventContext:
    n = values.shape[0]
    obs = GuardInputs(t=0.0, obstacle=np.full(n, np.inf), lost=np.zeros(n, bool), position_error=np.zeros(n), sensed={"uwb.d": values})
    ev = Event(kind, value=value, hysteresis=hysteresis, field="uwb.d")
    return EventContext(ev, obs, np.zeros(n), np.array(latch or [False] * n), {})


NAN = np.nan
PAIRS = np.array([[NAN, 0.4, 2.0], [0.4, NAN, NAN], [NAN, NAN, NAN]])


def test_a_field_per_other_robot_is_judged_by_its_extreme_over_the_robots_measured() -> None:
    below = get_event("reading_below").evaluate
    above = get_event("reading_above").evaluate
    # Robot 1 measures 0.4 and 2.0, robot 2 only 0.4, robot 3 nothing: never true.
    assert below(_ctx("reading_below", PAIRS, 0.5)).tolist() == [True, True, False]
    assert above(_ctx("reading_above", PAIRS, 1.0)).tolist() == [True, False, False]
    assert above(_ctx("reading_above", PAIRS, 0.3)).tolist() == [True, True, False]


def test_hysteresis_keeps_the_event_true_until_the_reading_passes_the_widened_threshold() -> None:
    below = get_event("reading_below").evaluate
    values = np.array([0.55, 0.55, 0.65])
    fresh = below(_ctx("reading_below", values, 0.5, hysteresis=0.1))
    held = below(_ctx("reading_below", values, 0.5, hysteresis=0.1, latch=[True, False, True]))
    assert fresh.tolist() == [False, False, False]
    assert held.tolist() == [True, False, False]  # 0.65 >= 0.5 + 0.1 releases it


@pytest.mark.parametrize(
    ("guard", "message"),
    [
        ("reading gps.z > 1m", "8:27: error: no sensor field 'gps.z' in this mission (fields: gps.x, gps.y, gps.theta, gps.fresh) (did you mean gps.y?)"),
        ("reading gps.x > 1deg", "8:35: error: reading is a length"),
        ("reading gps.fresh > 1m", "8:39: error: reading takes a pure number"),
    ],
)
def test_a_field_or_unit_the_mission_does_not_have_is_a_located_error(tmp_path: Path, guard: str, message: str) -> None:
    code, text = check_file(_write(tmp_path, MISSION.replace("reading gps.x > 0.75m", guard)))
    assert code == 2
    assert f"m.mission:{message}" in text


def test_without_sensors_the_error_says_how_to_fit_one(tmp_path: Path) -> None:
    code, text = check_file(_write(tmp_path, MISSION.replace("sensor gps = position rate=5Hz\n", "")))
    assert code == 2 and "(fields: none: fit one with 'sensor NAME = KIND ...')" in text


def test_fmt_writes_the_operator_form(tmp_path: Path) -> None:
    path = _write(tmp_path, MISSION.replace("> 0.75m", "above 0.75m hysteresis 5cm"))
    assert format_file(path)[0] == 0
    assert "until reading gps.x > 0.75m hysteresis 5cm" in path.read_text()
    assert check_file(path)[0] == 0

"""Issue 10 item 1 through ``fctl check`` and ``fctl fmt``: per-link set-points, per-robot
settings, their located errors, the shared-setpoint warning, ``--set`` over them."""

from __future__ import annotations

from pathlib import Path

import pytest

from fctl.cli import main
from fctl.dsl import compile_text, format_mission, parse_mission

EXAMPLES = Path(__file__).resolve().parents[2] / "missions" / "examples"
NEW = ("v_of_five", "sensor_outage", "mixed_team")


def _run(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out + captured.err


def _lines(output: str, kind: str) -> list[str]:
    return [line for line in output.splitlines() if f": {kind}: " in line]


@pytest.mark.parametrize("name", NEW)
def test_the_examples_check_clean(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out = _run(capsys, "check", EXAMPLES / f"{name}.mission")
    assert code == 0, out
    assert _lines(out, "warning") == [] and _lines(out, "error") == []


def test_the_naive_v_warns_and_per_link_set_points_do_not(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    naive = tmp_path / "naive.mission"
    naive.write_text("team 3 column\nfollows 2 -> 1, 3 -> 1\nserial d0=0.8 beta0=35deg\n")
    code, out = _run(capsys, "check", naive)
    assert code == 0
    (warning,) = _lines(out, "warning")
    assert warning.startswith(f"{naive}:2:17: warning: robots 2 and 3 both follow robot 1")
    own = tmp_path / "own.mission"
    own.write_text("team 3 column\nfollows 2 -> 1 beta0=35deg, 3 -> 1 beta0=-35deg\nserial d0=0.8\n")
    code, out = _run(capsys, "check", own)
    assert code == 0
    assert _lines(out, "warning") == []
    # One sibling with its own set-point, the other at the mode's: still two spots.
    half = tmp_path / "half.mission"
    half.write_text("team 3 column\nfollows 2 -> 1 beta0=-35deg, 3 -> 1\nserial d0=0.8 beta0=35deg\n")
    code, out = _run(capsys, "check", half)
    assert _lines(out, "warning") == []
    # Two siblings given the same set-point on their links do meet.
    same = tmp_path / "same.mission"
    same.write_text("team 3 column\nfollows 2 -> 1 d0=1, 3 -> 1 d0=1\nserial beta0=10deg\n")
    code, out = _run(capsys, "check", same)
    assert [w.split(": warning: ")[0] for w in _lines(out, "warning")] == [f"{same}:2:22"]


def test_per_robot_mistakes_are_located(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "m.mission"
    path.write_text(
        "team 5\n"
        "follows 2 -> 1 beta0=-35deg, 3 -> 1 betta0=35deg, 4 -> 2 beta0=95deg\n"
        "robots 2, 4: serial k=1\n"
        "robot 2: serial kk=1\n"
        "robot 4: k=2\n"
        "robot 9: k=2\n"
        "robots 3..2: k=2\n"
        "robot 3: neighbour rate=10Hz\n"
        "robot 3: neighbour rnage=10\n"
        "robot 3: rates control=10Hz\n"
        "robot 3: serial k=0 -> 1 over 2s\n"
        "robot 3: range=2\n"
        "robot 5: profile nosuchrobot\n"
        "serial d0=0.8 k=0.5\n"
    )
    code, out = _run(capsys, "check", path)
    assert code == 2
    assert "Traceback" not in out
    errors = _lines(out, "error")
    # Loading comes before checking (as for 'world' and 'robot'): its error is printed first.
    assert errors[0].startswith(f"{path}:13:1: error: cannot load robot 'nosuchrobot': no robots file")
    assert errors[1:] == [
        f"{path}:2:37: error: a link has no parameter 'betta0' (did you mean beta0?)",
        f"{path}:2:64: error: robot 4's serial beta0 must be within (-90deg, 90deg): eq. (3)"
        " divides by cos(beta0), singular at +-90deg, got 95deg",
        f"{path}:4:17: error: the law 'serial' has no parameter 'kk' (did you mean k?)",
        f"{path}:5:10: error: robot 4 is given serial.k twice (first at line 3)",
        f"{path}:6:7: error: robot 9 does not exist: the team has 5 robots",
        f"{path}:7:8: error: the range 3..2 names no robot (write 2..3)",
        f"{path}:8:20: error: neighbour rate is the team's, not one robot's: every robot"
        " samples on one schedule (write it in the 'neighbour' statement)",
        f"{path}:9:20: error: neighbour has no parameter 'rnage' (did you mean range?)",
        f"{path}:10:1: error: 'rates' settings are the team's, not one robot's (robots have"
        " their own neighbour, obstacle, limits settings)",
        f"{path}:11:19: error: serial k of one robot is one number, not a ramp (a robot's own"
        " value holds in every mode; ramps are written in a mode)",
        f"{path}:12:10: error: the laws of this mission's modes have no parameter 'range'"
        " (sensor settings are written 'robot N: neighbour range=...')",
    ]


def test_fmt_round_trips_every_new_construct(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (
        "team 5\n"
        "follows 2 -> 1 beta0=35deg, 3 -> 1 beta0=-35deg, 4 -> 2 d0=1 beta0=35deg, 5 -> 3 shared=on\n"
        "robots 2,4:serial k=1\n"
        "robot 3: k=0.8\n"
        "robots 2..5: neighbour range=2 dropout=0.1 outage=15s..25s\n"
        "robot 3: profile ideal\n"
        'robots 3, 4..5: profile "robots/ideal.yaml"\n'
        "robot 4: limits v_max=0.3\n"
    )
    path = tmp_path / "m.mission"
    path.write_text(text)
    code, out = _run(capsys, "fmt", path)
    assert code == 0, out
    formatted = path.read_text()
    assert "robots 2, 4: serial k=1\n" in formatted
    assert "5 -> 3 shared=on\n" in formatted
    assert parse_mission(formatted) == parse_mission(text)
    assert format_mission(parse_mission(formatted)) == formatted
    follows = parse_mission(formatted).statements[1]
    assert [p.name for p in follows.params] == ["shared"]  # the statement's, not link 5 -> 3's
    assert follows.links[-1].params == ()


def test_set_replaces_per_robot_and_per_link_values(tmp_path: Path) -> None:
    text = (EXAMPLES / "v_of_five.mission").read_text() + (
        "robots 2, 3: serial k=1\nrobot 3: neighbour range=2\n"
    )

    def own(overrides: dict[str, str]) -> tuple[dict[tuple[int, str], float], list[float]]:
        sc = compile_text(text, "m.mission", overrides).scenario
        return {(i, k): v for i, k, v in sc.team.setpoints}, [s.range for s in sc.neighbours]

    values, ranges = own({})
    assert values[(1, "serial.k")] == values[(2, "serial.k")] == 1.0
    assert -values[(1, "serial.beta0")] == values[(2, "serial.beta0")] > 0.6
    assert ranges == [3.0, 3.0, 2.0, 3.0, 3.0]
    values, _ = own({"k": "2"})
    assert values[(1, "serial.k")] == values[(2, "serial.k")] == 2.0
    values, _ = own({"serial.beta0": "20deg"})
    assert [values[(i, "serial.beta0")] for i in range(1, 5)] == [pytest.approx(0.3490658503988659)] * 4
    _, ranges = own({"neighbour.range": "2.5"})
    assert ranges == [2.5] * 5
    # A mode-qualified name stays in its mode: a robot's own value holds in every mode.
    values, _ = own({"phase1.k": "3"})
    assert values[(1, "serial.k")] == 1.0

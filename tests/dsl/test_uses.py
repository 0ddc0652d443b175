"""``use``: a user's laws and events from a file next to the mission, in every command.

The user code is written to a temporary folder (never inside fctl/); each test forgets what it
registered, since the registries belong to the process.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from user_code import (
    BEARING_EVENT,
    CIRCLE_MISSION,
    circle_residual,
    follower_rows,
    write_user_files,
)

from fctl.cli import main
from fctl.dsl import compile_mission, parse_mission
from fctl.dsl.format import format_source

pytestmark = pytest.mark.usefixtures("forget_user_code")


def test_a_user_law_runs_in_fctl_run_on_its_closed_form_circle(tmp_path: Path) -> None:
    mission = write_user_files(tmp_path)
    out = tmp_path / "run"
    assert main(["run", str(mission), "--no-plots", "--quiet", "--out", str(out)]) == 0
    # v = 0.2, omega = 0.5 from a standing start at (0, -1) heading 0: radius 0.4 about (0, -0.6).
    assert circle_residual(out / "trajectory.csv", 0.2, 0.5, (0.0, -1.0)) < 1e-9
    rows = follower_rows(out / "trajectory.csv")
    assert {r["mode"] for r in rows} == {"phase1"}
    assert float(rows[-1]["t"]) == pytest.approx(6.0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["parameters"]["automaton"]["modes"]["phase1"] == {"circle": {"v": 0.2, "omega": 0.5}}


def test_set_overrides_a_user_law_parameter(tmp_path: Path) -> None:
    mission = write_user_files(tmp_path)
    compiled = compile_mission(mission, {"circle.omega": "1", "v": "0.3"})
    (term,) = compiled.scenario.automaton.modes[0].terms
    assert dict(term.params) == {"v": 0.3, "omega": 1.0}
    with pytest.raises(Exception, match=r"omga: no parameter of that name in this mission \(did you mean omega\?\)"):
        compile_mission(mission, {"omga": "1"})


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("circel v=0.2", "c.mission:3:1: error: unknown law 'circel' (did you mean circle?)"),
        ("circle v=0.2 omga=0.5", "c.mission:3:14: error: circle has no parameter 'omga' (did you mean omega?)"),
        ("circle omega=-1", "c.mission:3:14: error: circle omega must be zero or positive, got -1"),
        ("circle v=2s", "c.mission:3:10: error: circle v"),
        ("blend of circle, serial", "c.mission:3:18: error: a blend has one term of each kind; serial repeats circle"),
    ],
    ids=["law-name", "parameter-name", "range", "unit", "slot"],
)
def test_check_reports_user_law_mistakes_located(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], line: str, expected: str
) -> None:
    mission = write_user_files(tmp_path, f'use "laws/circle.py"\n\n{line}\n')
    assert main(["check", str(mission)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(str(tmp_path / expected)), err


def test_a_user_file_that_fails_to_import_is_a_located_error_with_its_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "broken.py").write_text("import math\n\nRATE = 1 / 0\n")
    mission = tmp_path / "m.mission"
    mission.write_text('team 2\nuse "broken.py"\nserial\n')
    for command in (["check"], ["run", "--no-plots", "--out", str(tmp_path / "out")], ["fmt"]):
        assert main([*command, str(mission)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"{mission}:2:1: error: cannot load broken.py: ZeroDivisionError: division by zero")
        assert f'File "{tmp_path / "broken.py"}", line 3, in <module>' in err
        assert "fctl/dsl" not in err  # the user's frames only
    assert main(["check", str(tmp_path / "nowhere.mission")]) == 2


def test_a_mission_cannot_register_a_law_under_a_builtin_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "mine.py").write_text(
        "from fctl.registry import register_law\n"
        "@register_law('serial')\n"
        "def serial(x, p):\n"
        "    return x.d, x.d\n"
    )
    mission = tmp_path / "m.mission"
    mission.write_text('use "mine.py"\nserial\n')
    assert main(["check", str(mission)]) == 2
    err = capsys.readouterr().err
    assert f"{mission}:1:1: error: cannot load mine.py: the law name 'serial' registered by {tmp_path / 'mine.py'}" in err
    assert "is already taken by the built-in law of fctl.controllers.serial" in err


def test_use_paths_stay_inside_the_missions_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    inner = tmp_path / "inner"
    inner.mkdir()
    (tmp_path / "outside.py").write_text("")
    mission = inner / "m.mission"
    mission.write_text('use "../outside.py"\nserial\n')
    assert main(["check", str(mission)]) == 2
    assert "outside.py is outside the mission's folder" in capsys.readouterr().err
    mission.write_text("use no_such_module_here\nserial\n")
    assert main(["check", str(mission)]) == 2
    assert "no module or fctl.plugins entry point called 'no_such_module_here'" in capsys.readouterr().err


def test_fmt_round_trips_use(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "lab_fmt" / "laws").mkdir(parents=True)
    (tmp_path / "lab_fmt" / "__init__.py").write_text("")
    (tmp_path / "lab_fmt" / "laws" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    mission = write_user_files(tmp_path, 'use   "laws/circle.py"\nuse lab_fmt.laws\nteam 2\ncircle  v=0.2\n')
    assert main(["fmt", str(mission)]) == 0
    text = mission.read_text()
    assert text == 'use "laws/circle.py"\nuse lab_fmt.laws\n\nteam 2\n\ncircle v=0.2\n'
    tree = parse_mission(text, str(mission))
    assert parse_mission(format_source(tree), str(mission)) == tree
    assert main(["fmt", "--check", str(mission)]) == 0


def test_two_missions_using_one_file_in_one_fctl_test(tmp_path: Path) -> None:
    write_user_files(tmp_path, CIRCLE_MISSION + "expect complete\n", name="a")
    write_user_files(tmp_path, CIRCLE_MISSION.replace("v=0.2", "v=0.1") + "expect zeno == 0\n", name="b")
    assert main(["test", str(tmp_path / "a.mission"), str(tmp_path / "b.mission"), "--out", str(tmp_path / "t")]) == 0


def test_graph_draws_a_user_law(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mission = write_user_files(tmp_path, CIRCLE_MISSION.replace("v=0.2", "v=0.3"))
    assert main(["graph", str(mission), "-o", str(tmp_path / "g.dot")]) == 0
    assert "circle v=0.3" in (tmp_path / "g.dot").read_text()


def test_a_user_event_fires_a_transition_when_its_condition_first_holds(tmp_path: Path) -> None:
    (tmp_path / "laws").mkdir()
    (tmp_path / "events.py").write_text(BEARING_EVENT)
    mission = write_user_files(
        tmp_path,
        CIRCLE_MISSION.replace('use "laws/circle.py"', 'use "laws/circle.py"\nuse "events.py"')
        .replace("duration 6s", "duration 10s")
        .replace(
            "circle v=0.2 omega=0.5",
            "circle v=0 omega=0.5 until bearing beyond 135deg then phase stop: circle v=0 omega=0",
        ),
    )
    out = tmp_path / "run"
    assert main(["run", str(mission), "--no-plots", "--quiet", "--out", str(out)]) == 0
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    (switch,) = [e for e in events if e["kind"] == "transition"]
    # Turning in place at 0.5 rad/s from beta = +90deg: |beta| passes 135deg at t = 2.5 pi.
    crossing = 2.5 * math.pi
    assert crossing < switch["t"] <= crossing + 0.05 + 1e-9
    assert switch["robot"] == 2 and (switch["from"], switch["to"]) == ("phase1", "stop")
    assert switch["guard"] == f"bearing beyond {math.radians(135):g}"
    assert abs(switch["values"]["beta"]) > math.radians(135)
    # In mode stop the robot stands still: its heading no longer changes.
    headings = {r["theta"] for r in follower_rows(out / "trajectory.csv") if float(r["t"]) > switch["t"] + 0.1}
    assert len(headings) == 1
    # fmt keeps the user's event in its own syntax.
    text = format_source(parse_mission(mission.read_text(), str(mission)))
    assert "until bearing beyond 135deg" in text


def test_a_law_that_cannot_be_blended_must_be_alone(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "solo.py").write_text(
        "from fctl.registry import register_law\n"
        "@register_law('solo', slot='parallel', blendable=False)\n"
        "def solo(x, p):\n"
        "    return 0 * x.d, 0 * x.d\n"
    )
    mission = tmp_path / "m.mission"
    mission.write_text('use "solo.py"\nblend of solo, avoid\n')
    assert main(["check", str(mission)]) == 2
    assert f"{mission}:2:10: error: solo cannot be blended: it must be alone in its mode" in capsys.readouterr().err
    mission.write_text('use "solo.py"\nsolo\n')
    assert main(["check", str(mission)]) == 0


def test_an_event_written_like_another_is_refused_at_its_use(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "twin.py").write_text(
        "from fctl.registry import register_event\n"
        "@register_event('lost_again', syntax='target lost', describe='target lost')\n"
        "def lost_again(ctx):\n"
        "    return ctx.obs.lost\n"
    )
    mission = tmp_path / "m.mission"
    mission.write_text('use "twin.py"\nserial until target lost then parallel\n')
    assert main(["check", str(mission)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{mission}:1:1: error: the syntax of the events 'lost_again'")
    from fctl.registry import all_events

    assert "lost_again" not in all_events()  # undone: later missions parse as before
    mission.write_text("serial until target lost then parallel\n")
    assert main(["check", str(mission)]) == 0


def test_use_loads_an_entry_point_of_fctl_plugins(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # A minimal installed distribution on sys.path, declaring one entry point.
    (tmp_path / "lab_laws.py").write_text(
        "def register():\n"
        "    from fctl.registry import register_law\n"
        "    @register_law('lab_stop')\n"
        "    def lab_stop(x, p):\n"
        "        return 0 * x.d, 0 * x.d\n"
    )
    info = tmp_path / "lab_laws-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: lab-laws\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[fctl.plugins]\nlab = lab_laws:register\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    mission = tmp_path / "m.mission"
    mission.write_text("use lab\nlab_stop\n")
    assert main(["check", str(mission)]) == 0, capsys.readouterr().err

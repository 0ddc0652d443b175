"""``sensor NAME = KIND ...``: a registered sensor's instance in the mission language.

Syntax, located checks (through ``fctl check`` and ``fctl run``), SI values in
``Scenario.sensors``, per-robot settings, ``--set`` and sweeps, ``fmt``, the summary record, and
a user's sensor registered in a file the mission loads with ``use``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from fctl.cli import main
from fctl.dsl import ast, compile_text, format_mission, parse_mission
from fctl.registry.sensors import SensorSpec

pytestmark = pytest.mark.usefixtures("forget_user_code")

LAW = "serial d0=0.8\n"


def _sensors(text: str, overrides: dict[str, str] | None = None) -> tuple[SensorSpec, ...]:
    return compile_text(text + LAW, "t.mission", overrides).scenario.sensors


def _check(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str) -> tuple[int, list[str]]:
    path = tmp_path / "t.mission"
    path.write_text(text + LAW, encoding="utf-8")
    return _check_file(path, capsys)


def _check_file(path: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str]]:
    """``fctl check``'s exit status and its diagnostics' first lines, the path as its name."""
    code = main(["check", str(path)])
    captured = capsys.readouterr()
    lines = [line.replace(str(path), path.name) for line in (captured.out + captured.err).splitlines()]
    return code, [line for line in lines if ": error: " in line or ": warning: " in line]


# ---- syntax -----------------------------------------------------------------------------------


def test_the_named_and_the_short_form_parse_to_one_node_each() -> None:
    mission = parse_mission("sensor gps = position noise=0.05m rate=5Hz\nsensor position heading=on\n", "t")
    named, short = mission.statements
    assert isinstance(named, ast.SensorStmt) and isinstance(short, ast.SensorStmt)
    assert (named.name.text, named.kind.text) == ("gps", "position")
    assert [p.name for p in named.params] == ["noise", "rate"]
    assert named.params[0].value == ast.Quantity(0.05, "m")
    assert (named.name.span.column, named.kind.span.column) == (8, 14)
    # The short form is the instance named after its kind: one tree for one meaning.
    assert short == parse_mission("sensor position = position heading=on\n", "t").statements[0]
    assert short.name.text == short.kind.text == "position"


@pytest.mark.parametrize(
    ("text", "canonical"),
    [
        ("sensor   gps=position  noise = 5cm rate=5Hz", "sensor gps = position noise=5cm rate=5Hz"),
        ("sensor position = position heading=on", "sensor position heading=on"),
        ("sensor position", "sensor position"),
        ("sensor gps = position\nrobots 2..3 :  gps   fitted=off", "sensor gps = position\n\nrobots 2..3: gps fitted=off"),
    ],
    ids=["named", "named-after-its-kind", "bare", "per-robot"],
)
def test_fmt_writes_the_canonical_form_and_it_parses_back(text: str, canonical: str) -> None:
    tree = parse_mission(text + "\n", "t")
    assert format_mission(tree) == canonical + "\n"
    assert parse_mission(canonical + "\n", "t") == tree


@pytest.mark.parametrize("text", ["sensor", "sensor gps =", "sensor = position", "sensor gps = 5"])
def test_a_broken_sensor_statement_says_how_it_is_written(text: str) -> None:
    with pytest.raises(Exception, match=r"a sensor is written 'sensor NAME = KIND setting=value \.\.\.'"):
        parse_mission(text + "\n", "t")


# ---- checks -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "first"),
    [
        ("sensor gps = positon", "t.mission:1:14: error: unknown sensor 'positon' (did you mean position?)"),
        ("sensor gps = position nose=1", "t.mission:1:23: error: sensor gps has no parameter 'nose' (did you mean noise?)"),
        ("sensor gps = position noise=-1", "t.mission:1:29: error: sensor gps noise must be zero or positive, got -1"),
        ("sensor gps = position noise=2s", "t.mission:1:29: error: sensor gps noise is a length (m, cm, mm), not a time (a bare number is in metres)"),
        ("sensor gps = position heading=maybe", "t.mission:1:31: error: sensor gps heading is on or off (write on, off, true or false)"),
        ("sensor gps = position dropout=1.5", "t.mission:1:31: error: sensor gps dropout must be between 0 and 1, got 1.5"),
        ("sensor gps = position\nsensor gps = position", "t.mission:2:8: error: sensor gps is fitted twice (first at line 1; two instances of one kind need two names: 'sensor front = position ...')"),
        ("sensor serial = position", "t.mission:1:8: error: a sensor instance cannot be named 'serial', the name of a law: 'robot N: serial ...' would mean either (name the instance: 'sensor NAME = KIND ...')"),
        ("sensor obstacle = position", "t.mission:1:8: error: a sensor instance cannot be named 'obstacle': 'robot N: obstacle ...' means the obstacle clause (name the instance: 'sensor NAME = KIND ...')"),
        ("sensor nb = neighbour", "t.mission:1:13: error: the neighbour sensor is the engine's own: it is set in its own statement, not with 'sensor' (write 'neighbour range=...')"),
        ("sensor gps = position\nrobot 2: gps rate=1Hz", "t.mission:2:14: error: sensor gps rate is the team's, not one robot's: every robot samples it on one schedule (write it in the 'sensor gps' statement, line 1)"),
        ("sensor gps = position\nrobot 2: gps noize=1", "t.mission:2:14: error: sensor gps has no parameter 'noize' (did you mean noise?)"),
        ("sensor gps = position\nrobot 2: gps noise=-2cm", "t.mission:2:20: error: sensor gps noise must be zero or positive, got -2cm"),
        ("sensor gps = position\nrobot 2: gsp noise=1", "t.mission:2:1: error: unknown law, sensor or setting 'gsp' (did you mean gps?)"),
        ("sensor gps = position\nrobot 2: gps noise=0.1\nrobots 1..2: gps noise=0.2", "t.mission:3:18: error: robot 2 is given gps noise twice (first at line 2)"),
    ],
    ids=[
        "unknown-kind", "unknown-setting", "range", "unit", "switch", "fraction", "name-twice", "law-name",
        "reserved-name", "engine-sensor", "per-robot-rate", "per-robot-setting", "per-robot-range",
        "per-robot-instance", "per-robot-twice",
    ],
)
def test_fctl_check_locates_every_mistake(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, first: str
) -> None:
    code, lines = _check(tmp_path, capsys, text + "\n")
    assert code == 2
    assert lines[0] == first


def test_fctl_run_refuses_a_bad_sensor_with_status_2(tmp_path: Path) -> None:
    path = tmp_path / "t.mission"
    path.write_text("sensor gps = position noise=-1\n" + LAW, encoding="utf-8")
    assert main(["run", str(path), "--no-plots", "--quiet", "--out", str(tmp_path / "run")]) == 2
    assert not (tmp_path / "run" / "summary.json").exists()


def test_an_instance_of_an_unknown_kind_gets_one_error_not_one_per_robot_statement(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, lines = _check(tmp_path, capsys, "sensor gps = positon\nrobot 2: gps noise=1\n")
    assert code == 2 and len(lines) == 1 and "unknown sensor 'positon'" in lines[0]


def test_a_rate_the_control_rate_does_not_divide_is_a_warning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, lines = _check(tmp_path, capsys, "sensor gps = position rate=7Hz\n")
    assert code == 0
    assert [line for line in lines if "sensor gps" in line] == [
        "t.mission:1:23: warning: sensor gps rate=7 Hz is not the control rate (20 Hz) divided by a whole "
        "number; it runs every 3 control ticks, at 6.66667 Hz (write rate=... in 'sensor gps' with a divisor of 20 Hz)"
    ]


# ---- compile ----------------------------------------------------------------------------------


def test_settings_compile_to_si_and_only_written_ones_are_kept() -> None:
    (gps,) = _sensors("sensor gps = position noise=5cm noise_theta=2deg rate=5Hz heading=on\n")
    assert (gps.name, gps.kind) == ("gps", "position")
    assert gps.settings == {"noise": 0.05, "noise_theta": math.radians(2.0), "rate": 5.0, "heading": True}
    assert gps.per_robot == ()  # no robot has its own
    values = gps.values(4)
    assert values["dropout"].tolist() == [0.0] * 4 and values["fitted"].tolist() == [True] * 4


def test_instances_of_one_kind_keep_their_names_and_file_order() -> None:
    specs = _sensors("sensor b = position noise=1cm\nsensor a = position noise=2cm\nsensor position\n")
    assert [(s.name, s.kind, s.settings) for s in specs] == [
        ("b", "position", {"noise": 0.01}),
        ("a", "position", {"noise": 0.02}),
        ("position", "position", {}),
    ]


def test_per_robot_settings_fill_one_entry_per_robot() -> None:
    (gps,) = _sensors("sensor gps = position noise=5cm\nrobot 2: gps noise=10cm\nrobots 3..4: gps fitted=off\n")
    assert gps.per_robot == ({}, {"noise": 0.1}, {"fitted": False}, {"fitted": False})
    values = gps.values(4)
    assert values["noise"].tolist() == [0.05, 0.1, 0.05, 0.05]
    assert values["fitted"].tolist() == [True, True, False, False]


def test_set_reaches_the_instance_and_every_robots_own_value() -> None:
    text = "sensor gps = position noise=5cm\nrobot 2: gps noise=10cm\n"
    (gps,) = _sensors(text, {"gps.noise": "2cm"})
    assert gps.settings == {"noise": 0.02} and gps.per_robot[1] == {"noise": 0.02}
    (gps,) = _sensors(text, {"gps.heading": "on"})  # not written: added to the statement
    assert gps.settings == {"noise": 0.05, "heading": True}
    with pytest.raises(Exception, match=r"gps\.nois: no parameter of that name in this mission \(did you mean gps\.noise\?\)"):
        _sensors(text, {"gps.nois": "1"})
    with pytest.raises(Exception, match=r"t\.mission:1:29: error: sensor gps noise must be zero or positive, got -1 \(from --set gps\.noise=-1\)"):
        _sensors(text, {"gps.noise": "-1"})


def test_a_sweep_over_a_sensor_setting_checks_every_value() -> None:
    compiled = compile_text("sensor gps = position\nsweep gps.noise in 0..0.1 step 0.05\n" + LAW, "t.mission")
    assert compiled.sweep is not None and dict(compiled.sweep.parameters) == {"gps.noise": ("0", "0.05", "0.1")}
    with pytest.raises(Exception, match=r"t\.mission:2:20: error: sensor gps noise must be zero or positive, got -0\.1 \(from sweep gps\.noise=-0\.1\)"):
        compile_text("sensor gps = position\nsweep gps.noise in -0.1..0.1 step 0.1\n" + LAW, "t.mission")


def test_parameters_record_sensors_only_when_the_mission_fits_some() -> None:
    assert "sensors" not in compile_text(LAW, "t.mission").parameters
    recorded = compile_text("sensor gps = position noise=5cm\n" + LAW, "t.mission").parameters["sensors"]
    assert recorded == {
        "gps": {"kind": "position", "noise": 0.05, "heading": False, "noise_theta": 0.0, "dropout": 0.0, "rate": 0.0, "fitted": True}
    }


# ---- a user's sensor, loaded with use -----------------------------------------------------------

COMPASS = '''
import numpy as np

from fctl.registry.sensors import Field, SensorSetting, register_sensor


def read(setup, s, sample):
    return {"heading": sample.poses[:, 2] + s["noise"] * sample.rng.normal(size=setup.n)}


register_sensor(
    "compass",
    read=read,
    settings={
        "noise": SensorSetting(0.0, "angle", "nonnegative", doc="heading noise"),
        "north": SensorSetting("grid", choices=("grid", "magnetic"), doc="which north"),
        "samples": SensorSetting(1, rule="positive", integer=True, doc="samples averaged"),
    },
    fields={"heading": Field("angle", doc="measured heading")},
    doc="the heading (compass-like)",
)
'''


def _user_mission(tmp_path: Path, body: str) -> Path:
    (tmp_path / "compass.py").write_text(COMPASS, encoding="utf-8")
    path = tmp_path / "c.mission"
    path.write_text('use "compass.py"\n' + body + "integration kinematic\nduration 1s\n" + LAW, encoding="utf-8")
    return path


def test_a_users_sensor_gets_syntax_checks_and_a_run(tmp_path: Path) -> None:
    path = _user_mission(tmp_path, "sensor c = compass noise=2deg north=magnetic samples=3\nrobot 2: c noise=1deg\n")
    out = tmp_path / "run"
    assert main(["run", str(path), "--no-plots", "--quiet", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["parameters"]["sensors"] == {
        "c": {"kind": "compass", "noise": math.radians(2.0), "north": "magnetic", "samples": 3, "rate": 0.0, "fitted": True}
    }
    assert summary["per_robot"]["2"] == {"sensors": {"c": {"noise": math.radians(1.0)}}}


@pytest.mark.parametrize(
    ("body", "first"),
    [
        ("sensor c = compas", "c.mission:2:12: error: unknown sensor 'compas' (did you mean compass?)"),
        ("sensor c = compass north=south", "c.mission:2:26: error: sensor c north must be grid or magnetic, got south (one of grid, magnetic)"),
        ("sensor c = compass samples=1.5", "c.mission:2:28: error: sensor c samples must be a whole number, got 1.5"),
        ("sensor c = compass\nrobot 2: c nois=1", "c.mission:3:12: error: sensor c has no parameter 'nois' (did you mean noise?)"),
    ],
    ids=["kind", "choice", "integer", "per-robot"],
)
def test_a_users_sensor_is_checked_like_a_built_in(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], body: str, first: str
) -> None:
    code, lines = _check_file(_user_mission(tmp_path, body + "\n"), capsys)
    assert code == 2
    assert lines[0] == first


def test_every_rule_a_sensor_may_declare_is_one_the_checks_know() -> None:
    from fctl.dsl.schema import RULES, sensor_specs
    from fctl.registry.sensors import RULES as SENSOR_RULES

    assert set(SENSOR_RULES) <= set(RULES)
    specs = sensor_specs("position")
    assert (specs["noise"].kind, specs["noise"].dim, specs["noise"].rule) == ("number", "length", "nonnegative")
    assert (specs["rate"].dim, specs["fitted"].kind, specs["heading"].kind) == ("rate", "bool", "bool")
    assert sensor_specs("no_such_sensor") == {}

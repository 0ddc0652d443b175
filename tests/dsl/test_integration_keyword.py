"""``integration physics|kinematic``: the integration mode under the name of what it chooses,
with ``dynamics`` kept as an alias in missions, ``--set`` and the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fctl.cli import main
from fctl.dsl import parse_mission
from fctl.dsl.compile import compile_text
from fctl.dsl.format import format_source

MISSION = """\
robot ideal
team 2 column spacing=1
{setting}
duration 1s
obstacle enabled=off

serial
"""


@pytest.mark.parametrize("word", ["integration", "dynamics"])
@pytest.mark.parametrize("mode", ["kinematic", "physics"])
def test_both_words_set_the_integration_mode(word: str, mode: str) -> None:
    assert compile_text(MISSION.format(setting=f"{word} {mode}"), "m.mission").scenario.dynamics == mode


def test_fmt_keeps_the_word_written() -> None:
    text = MISSION.format(setting="integration   kinematic")
    assert "\nintegration kinematic\n" in format_source(parse_mission(text, "m.mission"))


def test_writing_both_words_is_a_duplicate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mission = tmp_path / "m.mission"
    mission.write_text(MISSION.format(setting="integration kinematic\ndynamics physics"))
    assert main(["check", str(mission)]) != 0
    assert "'dynamics' is given twice (first at line 3)" in capsys.readouterr().err


@pytest.mark.parametrize("override", ["dynamics=physics", "integration=physics"])
def test_set_replaces_the_setting_under_either_name(override: str) -> None:
    text = MISSION.format(setting="integration kinematic")
    assert compile_text(text, "m.mission", dict([override.split("=")])).scenario.dynamics == "physics"


@pytest.mark.parametrize("option", ["--integration", "--dynamics"])
def test_the_command_line_takes_either_option(option: str, tmp_path: Path) -> None:
    mission = tmp_path / "m.mission"
    mission.write_text(MISSION.format(setting="integration physics"))
    out = tmp_path / "run"
    assert main(["run", str(mission), "--no-plots", "--quiet", option, "kinematic", "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["dynamics"] == "kinematic"

"""The compiler: scenario fields, --set overrides, sweeps, start placement, expectations."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from dsl_support import MISSIONS

from fctl.automaton.model import Ramp
from fctl.dsl import check_file, compile_mission, compile_text
from fctl.dsl.expectations import Bound, Complete, ModeAt
from fctl.errors import ErrorGroup, FctlError, ParameterError
from fctl.scenario.spec import ConstantReference, ScheduleReference, WaypointReference


def scenario(text: str, overrides: dict[str, str] | None = None):  # noqa: ANN201
    return compile_text(text, "t.mission", overrides).scenario


def mode_param(sc, mode: str, behaviour: str, name: str):  # noqa: ANN001, ANN201
    return sc.automaton.mode(mode).term(behaviour).param(name)


def test_the_shipped_examples_compile() -> None:
    for path in sorted(MISSIONS.glob("*.mission.txt")):
        compiled = compile_mission(path)
        assert compiled.path == path and len(compiled.sha256) == 64
        json.dumps(compiled.parameters)  # summary.json must be able to hold it


def test_fig7_scenario() -> None:
    compiled = compile_mission(MISSIONS / "fig7.mission.txt")
    sc = compiled.scenario
    assert compiled.name == "fig7" and sc.duration == 180.0
    assert getattr(sc.world, "name", None) == "passage"
    assert sc.neighbour.fov == pytest.approx(
        math.radians(240)
    ) and sc.neighbour.noise_beta == pytest.approx(math.radians(0.5))
    assert [m.name for m in sc.automaton.modes] == [
        "abreast",
        "fall_in",
        "squeeze",
        "settle",
        "spread",
    ]
    assert mode_param(sc, "fall_in", "serial", "beta0") == Ramp(math.radians(80), 0.0, 20.0)
    squeeze = sc.automaton.mode("squeeze")
    assert (squeeze.alpha_s, squeeze.beta_a) == (0.6, 1.0)
    assert squeeze.term("avoid").param("k1") == 0.2  # type: ignore[union-attr]
    # Unwritten parameters take the model's defaults.
    assert mode_param(sc, "abreast", "parallel", "beta0") == pytest.approx(math.pi / 2)
    assert mode_param(sc, "squeeze", "serial", "k") == 0.5
    assert [e.guard.kind for e in sc.automaton.edges] == ["in_mode", "obstacle", "clear", "in_mode"]  # type: ignore[union-attr]
    assert compiled.expectations == (
        Bound(
            "no collision", "collisions", "==", 0.0, where=f"{MISSIONS / 'fig7.mission.txt'}:20:1"
        ),
        Bound(
            "min distance > 0.3",
            "min_distance",
            ">",
            0.3,
            where=f"{MISSIONS / 'fig7.mission.txt'}:21:1",
        ),
        ModeAt(
            "mode spread at 175s", ("spread",), 175.0, where=f"{MISSIONS / 'fig7.mission.txt'}:22:1"
        ),
    )


def test_survey_scenario() -> None:
    compiled = compile_mission(MISSIONS / "survey.mission.txt")
    sc = compiled.scenario
    assert sc.team.targets == (-1, 0, 1, 0, 3, 4)
    assert sc.team.poses[3] == (-1.0, 0.0, 0.0)  # the grid's second row, 1 m behind
    assert isinstance(sc.reference, WaypointReference) and sc.reference.points[1] == (5.0, 5.0)
    assert sc.neighbour.lost_policy == "stop" and sc.neighbour.faults.stuck == (30.0, 31.0)
    assert sc.neighbour.comm_delay == pytest.approx(0.1)
    assert not sc.obstacle.enabled
    assert sc.robot.v_max == 0.3 and sc.robot.omega_max == pytest.approx(math.pi / 2)  # type: ignore[attr-defined]
    assert sc.timing.log_rate == 10.0 and sc.dynamics == "kinematic" and sc.seed == 7
    assert sc.automaton.edges[1].guard.value == -1.0  # type: ignore[union-attr] # "last"
    assert sc.automaton.edges[0].guard.value == 1.0  # type: ignore[union-attr] # waypoint 2, 0-based
    assert compiled.expectations[0] == Complete("complete", where=compiled.expectations[0].where)
    assert compiled.sweep is not None
    assert dict(compiled.sweep.parameters) == {"k": ("0.5", "0.8", "1.2")}
    assert compiled.sweep.seeds == (0, 1, 2, 3) and compiled.sweep.size == 12


def test_leader_schedule() -> None:
    sc = scenario("leader v=0.1 omega=0\nleader at 25s omega=0.02\nleader at 1min v=0.2\nserial")
    assert sc.reference == ScheduleReference(
        ((0.0, 0.1, 0.0), (25.0, 0.1, 0.02), (60.0, 0.2, 0.02))
    )
    assert scenario("leader omega=1deg/s\nserial").reference == ConstantReference(
        0.1, math.radians(1)
    )


def test_team_layouts_and_lists() -> None:
    column = scenario("team 3 column spacing=1 heading=90deg origin=(2, 3)\nserial").team.poses
    assert [tuple(round(c, 9) for c in p[:2]) for p in column] == [(2, 3), (2, 2), (2, 1)]
    listed = scenario("team at (0, 0), (-1, 0, 10deg)\nserial").team.poses
    assert listed == ((0.0, 0.0, 0.0), (-1.0, 0.0, math.radians(10)))
    named = scenario("world passage\nteam starts R1, R3\nserial").team.poses
    assert named == ((0.0, 0.0, 0.0), (0.0, -1.6, 0.0))


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (
            "world passage\nteam at (0, 0), (9, -1.95)\nserial",
            "robot 2 starts inside an obstacle at (9, -1.95)",
        ),
        (
            "world passage\nteam at (0, 0), (9, -0.6)\nserial",
            "robot 2 starts 0.05 m from an obstacle",
        ),
        ("world empty\nteam 3 line spacing=0.1\nserial", "robots 1 and 2 overlap at their start"),
        (
            "world passage\nteam starts R1, R9\nserial",
            "the world has no start called 'R9' (did you mean R1?)",
        ),
    ],
    ids=["inside", "too-close", "each-other", "unknown-start"],
)
def test_refuses_bad_start_poses_with_a_location(text: str, words: str) -> None:
    with pytest.raises(FctlError) as info:
        compile_text(text, "t.mission")
    assert words in str(info.value)
    assert str(info.value).startswith("t.mission:2:")


# ---- --set -------------------------------------------------------------------------------------

MODES = """\
leader v=0.1 omega=0.05
neighbour range=2
phase cruise: parallel d0=0.8 until obstacle within 0.6
    then phase squeeze: blend alpha_s=0.6 of avoid k1=0.2, serial d0=0.6 until clear for 2s
    then serial d0=0.8 k=1
"""


def test_set_by_name_reaches_every_parameter_of_that_name() -> None:
    sc = scenario(
        MODES, {"d0": "1.2", "k1": "0.3", "range": "2.5m", "duration": "2min", "seed": "4"}
    )
    assert mode_param(sc, "cruise", "parallel", "d0") == 1.2
    assert mode_param(sc, "squeeze", "serial", "d0") == 1.2
    assert mode_param(sc, "phase3", "serial", "d0") == 1.2
    # Unwritten parameters are reached too: both k1s.
    assert mode_param(sc, "cruise", "parallel", "k1") == 0.3
    assert mode_param(sc, "squeeze", "avoid", "k1") == 0.3
    assert sc.neighbour.range == 2.5 and sc.obstacle.range == 2.5
    assert sc.duration == 120.0 and sc.seed == 4


def test_set_by_section_reaches_only_that_section() -> None:
    sc = scenario(
        MODES,
        {
            "serial.k": "2",
            "squeeze.d0": "0.5",
            "leader.omega": "0.1",
            "neighbour.noise_beta": "2deg",
            "obstacle.range": "1m",
            "avoid.k1": "0.4",
            "blend.alpha_s": "0.2",
            "cruise.parallel.k2": "3",
            "switching.dwell": "0.5s",
            "squeeze.dwell": "1s",
        },
    )
    assert (
        mode_param(sc, "squeeze", "serial", "k") == 2.0
        and mode_param(sc, "phase3", "serial", "k") == 2.0
    )
    assert (
        mode_param(sc, "squeeze", "serial", "d0") == 0.5
        and mode_param(sc, "phase3", "serial", "d0") == 0.8
    )
    assert mode_param(sc, "cruise", "parallel", "d0") == 0.8
    assert sc.reference == ConstantReference(0.1, 0.1)
    assert sc.neighbour.noise_beta == pytest.approx(math.radians(2)) and sc.neighbour.range == 2.0
    assert sc.obstacle.range == 1.0
    assert (
        mode_param(sc, "squeeze", "avoid", "k1") == 0.4
        and mode_param(sc, "cruise", "parallel", "k1") == 1.0
    )
    assert sc.automaton.mode("squeeze").alpha_s == 0.2
    assert mode_param(sc, "cruise", "parallel", "k2") == 3.0
    assert sc.automaton.default_dwell == 0.5 and sc.automaton.mode("squeeze").min_dwell == 1.0


def test_set_takes_words_ramps_and_references() -> None:
    sc = scenario(
        MODES,
        {
            "neighbour.lost": "stop",
            "cruise.d0": "1 -> 0.8 over 5s",
            "world": "passage",
            "dynamics": "kinematic",
        },
    )
    assert sc.neighbour.lost_policy == "stop"
    assert mode_param(sc, "cruise", "parallel", "d0") == Ramp(1.0, 0.8, 5.0)
    assert getattr(sc.world, "name", None) == "passage" and sc.dynamics == "kinematic"


def test_set_team_size_and_spacing_without_a_team_statement() -> None:
    sc = scenario("serial", {"team.count": "6", "spacing": "1"})
    assert sc.team.size == 6 and sc.team.poses[5][1] == pytest.approx(-5.0)


@pytest.mark.parametrize(
    ("overrides", "words"),
    [
        ({"kk": "1"}, "kk: no parameter of that name in this mission (did you mean k?)"),
        ({"serial.k2": "1"}, "serial.k2: no parameter of that name in this mission"),
        ({"neighbor.range": "1"}, "did you mean neighbour.range?"),
        ({"parallel10.c1": "1"}, "parallel10.c1: no parameter of that name"),
        ({"k": "0.5 0.6"}, "k: cannot read the value '0.5 0.6'"),
        ({"serial k": "1"}, "serial k: is not a parameter name"),
    ],
    ids=[
        "unknown",
        "unknown-in-section",
        "misspelt-section",
        "absent-behaviour",
        "bad-value",
        "bad-name",
    ],
)
def test_set_unknown_names_are_errors_with_did_you_mean(
    overrides: dict[str, str], words: str
) -> None:
    with pytest.raises(ParameterError) as info:
        scenario(MODES, overrides)
    assert words in str(info.value)


def test_set_values_are_checked_like_the_file() -> None:
    with pytest.raises(ErrorGroup) as info:
        scenario(MODES, {"serial.k": "-1"})
    # Both serial terms: the one that left k at its default, and the one that wrote k=1.
    first, second = (str(e).splitlines()[0] for e in info.value.errors)
    assert (
        first == "t.mission:4:60: error: serial k must be positive, got -1 (from --set serial.k=-1)"
    )
    assert (
        second
        == "t.mission:5:26: error: serial k must be positive, got -1 (from --set serial.k=-1)"
    )


# ---- sweeps -------------------------------------------------------------------------------------


def test_sweep_ranges_are_exact_decimals() -> None:
    compiled = compile_text(
        "blend of avoid, serial\nsweep alpha_s in 0.2..0.8 step 0.2, seeds 0..9\nsweep beta0 in 0deg..30deg step 15deg",
        "t.mission",
    )
    sweep = compiled.sweep
    assert sweep is not None
    assert dict(sweep.parameters) == {
        "alpha_s": ("0.2", "0.4", "0.6", "0.8"),
        "beta0": ("0deg", "15deg", "30deg"),
    }
    assert sweep.seeds == tuple(range(10))
    runs = list(sweep.runs())
    assert len(runs) == sweep.size == 120 and runs[0] == ({"alpha_s": "0.2", "beta0": "0deg"}, 0)


def test_sweep_without_seeds_uses_the_mission_seed() -> None:
    sweep = compile_text("seed 3\nserial\nsweep k in 0.5, 1, 2", "t.mission").sweep
    assert (
        sweep is not None
        and sweep.seeds == (3,)
        and dict(sweep.parameters) == {"k": ("0.5", "1", "2")}
    )


def test_every_sweep_value_is_checked_where_the_sweep_says_it() -> None:
    with pytest.raises(FctlError) as info:
        compile_text("serial\nsweep k in 1, -1", "t.mission")
    assert str(info.value).startswith(
        "t.mission:2:15: error: serial k must be positive, got -1 (from sweep k=-1)"
    )


# ---- the CLI's check ----------------------------------------------------------------------------


def test_check_file_reports_warnings_and_errors(tmp_path: Path) -> None:
    good = tmp_path / "good.mission"
    good.write_text("parallel d0=0.8 until obstacle then serial d0=0.8\n", encoding="utf-8")
    code, text = check_file(good)
    assert (
        code == 0
        and "warning: parallel tracking" in text
        and text.endswith(f"{good}: ok (1 warning)")
    )
    bad = tmp_path / "bad.mission"
    bad.write_text("serial k=0 d0=0\n", encoding="utf-8")
    code, text = check_file(bad)
    assert code == 2 and text.count(": error:") == 2
    assert check_file(tmp_path / "missing.mission")[0] == 2


def test_error_group_lists_the_errors_in_file_order() -> None:
    with pytest.raises(ErrorGroup) as info:
        compile_text("serial d0=0\nneighbour fov=0\nmode x: avoid k2=0 final", "t.mission")
    assert [e.span.line for e in info.value.errors] == [1, 2, 3]  # type: ignore[attr-defined]


def test_parameters_record_the_effective_values_and_the_overrides() -> None:
    compiled = compile_text(MODES, "t.mission", {"serial.k": "2"})
    params = compiled.parameters
    json.dumps(params)
    assert params["overrides"] == {"serial.k": "2"}
    assert params["world"] == "empty" and params["duration"] == 60.0
    assert params["automaton"]["modes"]["squeeze"]["serial"]["k"] == 2.0
    assert params["automaton"]["modes"]["squeeze"]["alpha_s"] == 0.6
    assert params["neighbour"]["range"] == 2.0

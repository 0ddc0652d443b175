"""Parsing: the one-liner of issue 3, every construct, spans, and golden dumps of ASTs and automata.

Golden files live in tests/golden/; run with FCTL_UPDATE_GOLDEN=1 to rewrite them after an
intended change, then read the diff.
"""

from __future__ import annotations

import os

import pytest
from dsl_support import GOLDEN, MISSIONS

from fctl.dsl import ast, compile_automaton, compile_text, parse_mission
from fctl.dsl.dump import dump_automaton

GOLDEN_MISSIONS = ["one_liner", "fig7", "patrol", "survey"]


def _golden(name: str, text: str) -> None:
    path = GOLDEN / name
    if os.environ.get("FCTL_UPDATE_GOLDEN"):
        path.write_text(text, encoding="utf-8")
    assert path.exists(), f"missing golden file {path}; run with FCTL_UPDATE_GOLDEN=1"
    assert text == path.read_text(encoding="utf-8")


def test_the_one_liner_parses_into_two_phases() -> None:
    m = parse_mission("parallel d0=0.8 until obstacle then serial d0=0.8", "one.mission")
    (chain,) = m.statements
    assert isinstance(chain, ast.Chain)
    first, second = chain.phases
    assert first.body == ast.Term("parallel", (ast.Param("d0", ast.Quantity(0.8)),))
    assert first.exit == ast.Until(ast.Event("obstacle"))
    assert second.body == ast.Term("serial", (ast.Param("d0", ast.Quantity(0.8)),))
    assert second.exit is None


def test_the_one_liner_compiles_with_every_default() -> None:
    compiled = compile_text("parallel d0=0.8 until obstacle then serial d0=0.8", "one.mission")
    sc = compiled.scenario
    assert sc.team.size == 4 and sc.team.targets == (-1, 0, 1, 2)
    assert [p[1] for p in sc.team.poses] == pytest.approx([0.0, -0.8, -1.6, -2.4])
    assert (sc.reference.v, sc.reference.omega) == (0.1, 0.0)  # type: ignore[union-attr]
    assert sc.seed == 0 and sc.duration == 60.0 and sc.dynamics == "physics"
    assert getattr(sc.world, "name", None) == "empty"
    assert getattr(sc.robot, "name", None) == "diffdrive"
    automaton = sc.automaton
    assert [m.name for m in automaton.modes] == ["phase1", "phase2"]
    assert automaton.initial == "phase1"
    (edge,) = automaton.edges
    assert (edge.source, edge.target, edge.guard.kind) == ("phase1", "phase2", "obstacle")  # type: ignore[union-attr]
    # "obstacle" without a distance fires on any hit: the threshold is the sensor's range.
    assert edge.guard.value == sc.obstacle.range  # type: ignore[union-attr]
    assert automaton.modes[1].final
    assert compiled.expectations == () and compiled.sweep is None
    assert compiled.name == "mission"


def test_then_may_start_a_continuation_line_after_comments() -> None:
    text = "serial for 5s  # first\n\n  # between\n  then parallel\n"
    (chain,) = parse_mission(text, "t").statements
    assert len(chain.phases) == 2  # type: ignore[attr-defined]


def test_spans_point_at_each_construct() -> None:
    text = "duration 30s\nmode a: serial d0=0.8\na -> a when obstacle within 0.5\n"
    m = parse_mission(text, "t.mission")
    duration, mode, edge = m.statements
    assert (duration.span.line, duration.span.column) == (1, 1)
    assert str(mode.body.params[0].value.span) == "t.mission:2:19"  # type: ignore[attr-defined]
    assert (edge.guard.span.line, edge.guard.span.column) == (3, 13)  # type: ignore[attr-defined]
    assert (edge.target.span.line, edge.target.span.column) == (3, 6)  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("at 30s", ast.Event("time", value=ast.Quantity(30, "s"))),
        ("time > 30s", ast.Event("time", value=ast.Quantity(30, "s"))),
        ("leader obstacle within 0.6", ast.Event("obstacle", "leader", ast.Quantity(0.6))),
        ("any target lost", ast.Event("lost", "any")),
        ("waypoint last reached", ast.Event("waypoint")),
        ("waypoint 2 reached", ast.Event("waypoint", value=ast.Quantity(2))),
        ("in mode for 5s", ast.Event("in_mode", value=ast.Quantity(5, "s"))),
        (
            "clear of 1 for 2s hysteresis 0.1",
            ast.Event(
                "clear",
                value=ast.Quantity(1),
                duration=ast.Quantity(2, "s"),
                hysteresis=ast.Quantity(0.1),
            ),
        ),
        (
            "not obstacle and (target found or converged within 0.1)",
            ast.AllOf(
                (
                    ast.NotG(ast.Event("obstacle")),
                    ast.AnyOf(
                        (ast.Event("found"), ast.Event("converged", value=ast.Quantity(0.1)))
                    ),
                )
            ),
        ),
    ],
    ids=[
        "at",
        "time-greater",
        "leader-scope",
        "any-scope",
        "last-waypoint",
        "waypoint",
        "in-mode",
        "clear",
        "nesting",
    ],
)
def test_guards(text: str, expected: ast.Guard) -> None:
    (edge,) = parse_mission(f"a -> b when {text}", "t").statements
    assert edge.guard == expected  # type: ignore[attr-defined]


def test_converged_by_is_sugar_for_an_error_bound() -> None:
    (e,) = parse_mission("expect converged within 0.1 by 30s", "t").statements
    assert e == ast.ExpectCompare("error", "<", ast.Quantity(0.1), after=ast.Quantity(30, "s"))


def test_sweep_lists_join_their_values() -> None:
    (s,) = parse_mission("sweep k in 0.5, 1, 2, serial.k in 1, seeds 0..9", "t").statements
    k, serial_k, seeds = s.items  # type: ignore[attr-defined]
    assert k == ast.SweepParam(
        "k", ast.SweepList((ast.Quantity(0.5), ast.Quantity(1), ast.Quantity(2)))
    )
    assert serial_k.name == "serial.k"
    assert seeds == ast.SweepSeeds(ast.SweepRange(ast.Quantity(0), ast.Quantity(9)))


def test_a_mode_may_be_named_like_a_keyword_of_another_place() -> None:
    # "line" is a team layout, not reserved after "mode".
    (mode,) = parse_mission("mode line: serial", "t").statements
    assert mode.name == "line"  # type: ignore[attr-defined]


@pytest.mark.parametrize("name", GOLDEN_MISSIONS, ids=GOLDEN_MISSIONS)
def test_golden_ast(name: str) -> None:
    text = (MISSIONS / f"{name}.mission.txt").read_text(encoding="utf-8")
    _golden(f"{name}.ast.txt", ast.dump(parse_mission(text, f"{name}.mission")))


@pytest.mark.parametrize("name", GOLDEN_MISSIONS, ids=GOLDEN_MISSIONS)
def test_golden_automaton(name: str) -> None:
    text = (MISSIONS / f"{name}.mission.txt").read_text(encoding="utf-8")
    _golden(f"{name}.automaton.txt", dump_automaton(compile_automaton(parse_mission(text, name))))


def test_a_comment_that_mentions_then_is_not_a_phase():
    from fctl.dsl import compile_text

    plain = compile_text("parallel d0=0.8 for 5s\nthen serial d0=0.8\n")
    commented = compile_text(
        "parallel d0=0.8 for 5s\n# then parallel d0=1\nthen serial d0=0.8\n   # ..., then avoid\n"
    )
    assert [m.name for m in commented.scenario.automaton.modes] == [m.name for m in plain.scenario.automaton.modes]
    assert commented.scenario.automaton == plain.scenario.automaton


_REUSE_TEXT = "mission reuse\nteam 4 column spacing=0.8\nserial d0=0.8 k=0.5\nduration 10s\n"


def test_reuse_parses_parses_a_text_once_and_only_inside() -> None:
    from fctl.dsl.parse import reuse_parses

    assert parse_mission(_REUSE_TEXT, "a.mission") is not parse_mission(_REUSE_TEXT, "a.mission")
    with reuse_parses():
        first = parse_mission(_REUSE_TEXT, "a.mission")
        assert parse_mission(_REUSE_TEXT, "a.mission") is first
        # Another path or text is another tree (positions and source name differ).
        assert parse_mission(_REUSE_TEXT, "b.mission") is not first
        assert parse_mission(_REUSE_TEXT + "\n", "a.mission") is not first
    assert parse_mission(_REUSE_TEXT, "a.mission") is not first
    assert parse_mission(_REUSE_TEXT, "a.mission") == first


def test_reuse_parses_keeps_each_compiles_overrides_apart() -> None:
    from fctl.dsl.parse import reuse_parses

    alone = [compile_text(_REUSE_TEXT, "a.mission", {"serial.k": k}) for k in ("0.4", "0.7")]
    with reuse_parses():
        reused = [compile_text(_REUSE_TEXT, "a.mission", {"serial.k": k}) for k in ("0.4", "0.7")]
    assert [c.parameters for c in reused] == [c.parameters for c in alone]
    assert [repr(c.scenario) for c in reused] == [repr(c.scenario) for c in alone]
    assert reused[0].parameters != reused[1].parameters

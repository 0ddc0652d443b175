"""Every static check fires on a mission made to trigger it and stays quiet on a good mission."""

from __future__ import annotations

import pytest
from dsl_strategies import missions
from dsl_support import codes, diagnostics
from hypothesis import HealthCheck, example, given, settings

from fctl.dsl import ast, check_mission, compile_text, format_mission, parse_mission
from fctl.errors import FctlError

GOOD = """\
mission good
world empty
team 4 line spacing=0.8
leader v=0.1 omega=0.05
duration 120s
neighbour range=3 fov=240deg
obstacle range=1.5

phase abreast: parallel d0=0.8 for 25s
    then serial d0=0.8 beta0 = 80deg -> 0deg over 20s until obstacle within 0.6
    then blend alpha_s=0.6 beta_a=1 of avoid k1=0.2 k2=1, serial d0=0.8 until clear of 0.8 for 3s
    then phase spread: parallel d0=0.8
mode hold: serial final
spread -> hold when time >= 100s or any target lost

expect no collision
expect error < 0.1 after 60s
expect mode spread at 90s
expect mode serial at 40s
sweep k1 in 0.5, 1, seeds 0..2
"""


def test_a_good_mission_has_no_diagnostics() -> None:
    assert diagnostics(GOOD) == []
    assert compile_text(GOOD, "good.mission").warnings == ()


# (id, mission, code, severity, words the message contains)
TRIGGERS = [
    ("unknown-parameter", "serial k2=1", "unknown-name", "error", "serial has no parameter 'k2'"),
    (
        "unknown-setting",
        "obstacle rays=8 rnage=1\nserial",
        "unknown-name",
        "error",
        "did you mean range?",
    ),
    (
        "unknown-edge-mode",
        "mode a: serial final\nmode b: serial\nb -> c when obstacle\na -> b when obstacle",
        "unknown-name",
        "error",
        "no mode called 'c'",
    ),
    (
        "unknown-expect-mode",
        "serial\nexpect mode seral at 5s",
        "unknown-name",
        "error",
        "did you mean serial?",
    ),
    ("unit-dimension", "serial d0=3deg", "unit", "error", "is a length"),
    ("unit-on-a-gain", "serial k=2s", "unit", "error", "takes a pure number"),
    ("k-zero", "serial k=0", "range", "error", "serial k must be positive"),
    ("k1-negative", "avoid k1=-1", "range", "error", "avoid k1 must be positive"),
    ("d0-zero", "serial d0=0", "range", "error", "serial d0 must be positive"),
    ("serial-beta0", "serial beta0=-95deg", "range", "error", "within (-90deg, 90deg)"),
    (
        "serial-beta0-ramp",
        "serial beta0 = 0deg -> 100deg over 5s",
        "range",
        "error",
        "within (-90deg, 90deg)",
    ),
    ("parallel-beta0", "parallel beta0=45deg", "range", "error", "+90deg or -90deg"),
    ("blend-weight", "blend alpha_s=1.5 of avoid, serial", "range", "error", "between 0 and 1"),
    ("c2-negative", "parallel10 c2=-1", "range", "error", "zero or positive"),
    ("probability", "neighbour dropout=2\nserial", "range", "error", "between 0 and 1"),
    (
        "ramp-on-a-sensor",
        "neighbour range = 1 -> 2 over 3s\nserial",
        "range",
        "error",
        "cannot be a ramp",
    ),
    ("lost-policy", "neighbour lost=stpo\nserial", "range", "error", "did you mean stop?"),
    ("duplicate-param", "serial d0=1 d0=2", "duplicate", "error", "set twice"),
    (
        "duplicate-mode",
        "mode a: serial final\nmode a: parallel final",
        "duplicate",
        "error",
        "two modes are called 'a'",
    ),
    ("team-follower-missing", "follows 7 -> 1\nserial", "team", "error", "robot 7 does not exist"),
    ("leader-follows", "follows 1 -> 2\nserial", "team", "error", "robot 1 is the leader"),
    (
        "columns-on-a-line",
        "team 4 line columns=2\nserial",
        "team",
        "error",
        "columns applies to a grid",
    ),
    (
        "waypoints-and-schedule",
        "leader waypoints (1, 0)\nleader at 5s omega=0.1\nserial",
        "leader",
        "error",
        "no v/omega settings",
    ),
    (
        "schedule-twice",
        "leader at 5s omega=0.1\nleader at 5s omega=0.2\nserial",
        "duplicate",
        "error",
        "two segments at 5 s",
    ),
    (
        "waypoint-beyond-list",
        "leader waypoints (1, 0), (2, 0)\nserial until waypoint 3 reached then avoid",
        "leader",
        "error",
        "waypoint 3 does not exist",
    ),
    ("never-ending-phase", "serial then parallel", "structure", "error", "never ends"),
    ("exit-on-last-phase", "serial until obstacle", "structure", "error", "no phase follows it"),
    (
        "final-with-exit",
        "serial final for 5s then parallel",
        "structure",
        "error",
        "a final phase has no exit",
    ),
    (
        "edge-out-of-final",
        "mode a: serial final\nmode b: serial final\na -> b when obstacle",
        "structure",
        "error",
        "is final",
    ),
    (
        "blend-two-parallel",
        "blend of parallel, parallel10",
        "structure",
        "error",
        "parallel10 repeats parallel",
    ),
    ("reserved-mode-name", "mode team: serial", "syntax", "error", "starts a statement"),
    (
        "scope-on-time",
        "serial until leader at 5s then avoid",
        "syntax",
        "error",
        "'leader' has no meaning for a time event",
    ),
    (
        "unreachable",
        "mode a: serial final\nmode b: serial final",
        "unreachable",
        "warning",
        "mode 'b' is never entered",
    ),
    ("no-exit", "mode a: serial", "no-exit", "warning", "no way out and is not final"),
    (
        "sensor-off",
        "obstacle enabled=off\nserial until obstacle then avoid",
        "never-fires",
        "warning",
        "the obstacle sensor, which is off",
    ),
    (
        "avoid-with-sensor-off",
        "obstacle enabled=off\navoid",
        "never-fires",
        "warning",
        "avoid never acts",
    ),
    (
        "time-after-end",
        "duration 30s\nserial until at 40s then avoid",
        "never-fires",
        "warning",
        "never comes",
    ),
    (
        "in-mode-too-long",
        "duration 30s\nserial for 1min then avoid",
        "never-fires",
        "warning",
        "never passes",
    ),
    (
        "threshold-beyond-range",
        "obstacle range=1\nserial until obstacle within 2 then avoid",
        "guard-range",
        "warning",
        "beyond the obstacle sensor's range",
    ),
    (
        "clear-beyond-range",
        "mode a: serial\nmode b: avoid\na -> b when obstacle within 0.5\nb -> a when clear of 3 for 1s",
        "guard-range",
        "warning",
        "no sensor reading can tell",
    ),
    ("parallel-straight", "parallel", "theorem", "warning", "bounded error (Theorem 3)"),
    (
        "parallel-wrong-turn",
        "leader omega=-0.05\nparallel",
        "theorem",
        "warning",
        "outside Theorems 1-2",
    ),
    (
        "parallel-mirror-wrong-turn",
        "leader omega=0.05\nparallel beta0=-90deg",
        "theorem",
        "warning",
        "need omega < 0",
    ),
    (
        "parallel-later-turn",
        "leader omega=0.05\nleader at 30s omega=-0.02\nparallel",
        "theorem",
        "warning",
        "from t=30 s",
    ),
    (
        "parallel-standing-leader",
        "leader v=0 omega=0\nparallel",
        "theorem",
        "warning",
        "needs a moving leader",
    ),
    (
        "parallel-waypoints",
        "leader waypoints (5, 0)\nparallel",
        "theorem",
        "warning",
        "waypoint leader",
    ),
    (
        "parallel10-turning",
        "leader omega=0.05\nparallel10",
        "theorem",
        "warning",
        "turning to die out",
    ),
    ("parallel10-c2", "parallel10 c2=0", "theorem", "warning", "c2=0"),
    (
        "chatter-obstacle-clear",
        "mode a: parallel beta0=-90deg\nmode b: serial\na -> b when obstacle within 0.6\nb -> a when clear of 0.6",
        "chatter",
        "warning",
        "switch back and forth",
    ),
    (
        "chatter-not",
        "mode a: serial\nmode b: avoid\na -> b when obstacle within 0.6\nb -> a when not obstacle within 0.6",
        "chatter",
        "warning",
        "switch back and forth",
    ),
    (
        "chatter-lost-found",
        "mode a: serial\nmode b: avoid\na -> b when target lost\nb -> a when target found",
        "chatter",
        "warning",
        "switch back and forth",
    ),
    (
        "chatter-in-chain",
        "serial until obstacle within 0.5 then avoid until clear of 0.4 then serial",
        None,
        None,
        None,
    ),
    (
        "expect-leader-error",
        "serial\nexpect error of robot 1 < 0.1",
        "expect",
        "error",
        "robot 1 is the leader",
    ),
    (
        "expect-robot-missing",
        "team 3\nserial\nexpect mode serial at 5s of robot 4",
        "expect",
        "error",
        "robot 4 does not exist",
    ),
    (
        "expect-after-end",
        "duration 10s\nserial\nexpect error < 0.1 after 20s",
        "expect",
        "warning",
        "nothing is left to check",
    ),
    (
        "expect-no-such-behaviour",
        "serial\nexpect mode avoid at 5s",
        "expect",
        "error",
        "no mode of this mission has a avoid term",
    ),
    (
        "expect-qualified-once",
        "serial\nexpect min obstacle distance > 0.1 after 5s",
        "expect",
        "error",
        "one number for the whole run",
    ),
    ("sweep-unknown", "serial\nsweep kk in 1, 2", "unknown-name", "error", "did you mean k?"),
    ("sweep-backwards", "serial\nsweep k in 2..1", "sweep", "error", "ends before it starts"),
    ("sweep-too-wide", "serial\nsweep k in 0..1 step 0.00001", "sweep", "error", "more than 1000"),
    ("sweep-bad-seed", "serial\nsweep seeds 0.5, 1", "sweep", "error", "whole number"),
    (
        "sweep-twice",
        "serial\nsweep k in 1, 2\nsweep k in 3",
        "duplicate",
        "error",
        "sweep k is given twice",
    ),
    ("mission-name-path", 'mission "../up"\nserial', "syntax", "error", "cannot name a folder"),
]


@pytest.mark.parametrize(
    ("text", "code", "severity", "words"), [t[1:] for t in TRIGGERS], ids=[t[0] for t in TRIGGERS]
)
def test_each_check_fires(
    text: str, code: str | None, severity: str | None, words: str | None
) -> None:
    found = diagnostics(text)
    if code is None:  # the chain's clear radius is inside the obstacle radius, but no way back
        assert not any(d.code == "chatter" for d in found)
        return
    hits = [d for d in found if d.code == code and d.severity == severity]
    assert hits, f"no {severity} {code}: {[str(d) for d in found]}"
    assert any(words in d.message or words in (d.hint or "") for d in hits), [str(d) for d in hits]


@pytest.mark.parametrize(
    "fix",
    [
        "a -> b when obstacle within 0.6\nb -> a when clear of 0.8",
        "a -> b when obstacle within 0.6\nb -> a when clear of 0.6 for 1s",
        "a -> b when obstacle within 0.6 hysteresis 0.2\nb -> a when not obstacle within 0.6 hysteresis 0.2",
        "a -> b when obstacle within 0.6\nb -> a when clear of 0.5 hysteresis 0.2",
        "switching dwell=1s\na -> b when obstacle within 0.6\nb -> a when clear of 0.6",
    ],
    ids=["wider-clear", "clear-duration", "same-event-hysteresis", "clear-hysteresis", "dwell"],
)
def test_chatter_stays_quiet_with_a_band_a_dwell_or_a_duration(fix: str) -> None:
    text = "mode a: serial\nmode b: avoid\n" + fix
    assert "chatter" not in codes(text)


def test_a_mode_dwell_also_stops_the_chatter_warning() -> None:
    text = "mode a: serial dwell 0.5s\nmode b: avoid\na -> b when target lost\nb -> a when target found"
    assert "chatter" not in codes(text)


def test_parallel_turning_towards_its_side_is_inside_the_theorems() -> None:
    assert "theorem" not in codes("leader omega=0.05\nparallel")
    assert "theorem" not in codes("leader omega=-0.05\nparallel beta0=-90deg")
    assert "theorem" not in codes("leader omega=0\nparallel10")


def test_expect_mode_by_behaviour_resolves_to_the_modes_with_that_term() -> None:
    compiled = compile_text(
        "parallel for 5s then serial for 5s then blend of serial, avoid\nexpect mode serial at 8s",
        "t.mission",
    )
    (e,) = compiled.expectations
    assert e.modes == ("phase2", "phase3")  # type: ignore[union-attr]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(missions)
# Found by random searches (issue 13): each once ended in a traceback.
@example(parse_mission('world "/"\nserial\n', "t.mission"))
@example(parse_mission('robot "./"\nserial\n', "t.mission"))
@example(parse_mission("rates log=5e-324\nserial\n", "t.mission"))
@example(parse_mission("rates control=0.001 physics=100000\nserial\n", "t.mission"))
def test_checking_any_tree_gives_diagnostics_never_an_exception(tree: ast.Mission) -> None:
    check_mission(tree)
    try:
        compile_text(format_mission(tree), "t.mission")
    except FctlError:
        pass

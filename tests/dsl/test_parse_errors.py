"""Bad missions: every one gets ``path:line:col: error: message``, never a traceback or a hang."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from fctl.dsl import compile_mission, compile_text, parse_mission
from fctl.dsl.parse import MAX_DEPTH, MAX_LINE
from fctl.dsl.syntax_examples import SYNTAX_EXAMPLES
from fctl.errors import ErrorGroup, FctlError, SourceError

EXAMPLES = [(message, example) for message, examples in SYNTAX_EXAMPLES for example in examples]


@pytest.mark.parametrize(("message", "example"), EXAMPLES, ids=[repr(e) for _, e in EXAMPLES])
def test_every_example_of_the_table_gets_its_message(message: str, example: str) -> None:
    with pytest.raises(SourceError) as info:
        parse_mission(example, "t.mission")
    assert info.value.message == message


# (id, mission text, the first line of the error it must give)
BAD_MISSIONS = [
    (
        "misspelt-statement",
        "paralel d0=0.8",
        "t.mission:1:1: error: unknown law 'paralel' (did you mean parallel?)",
    ),
    (
        "misspelt-event",
        "serial until obstcle",
        "t.mission:1:14: error: unexpected word 'obstcle' (did you mean obstacle?)",
    ),
    (
        "misspelt-parameter",
        "serial d1=0.8",
        "t.mission:1:8: error: serial has no parameter 'd1' (did you mean d0?)",
    ),
    (
        "misspelt-setting",
        "neighbour rnage=2\nserial",
        "t.mission:1:11: error: neighbour has no parameter 'rnage' (did you mean range?)",
    ),
    (
        "blend-weight-on-a-term",
        "serial alpha_s=0.5",
        "t.mission:1:8: error: serial has no parameter 'alpha_s' (alpha_s is a parameter of blend)",
    ),
    (
        "unknown-unit",
        "serial beta0=10dg",
        "t.mission:1:14: error: unknown unit 'dg' (did you mean deg?)",
    ),
    (
        "unit-of-another-kind",
        "serial d0=2s",
        "t.mission:1:11: error: serial d0 is a length (m, cm, mm), not a time (a bare number is in metres)",
    ),
    (
        "unit-apart",
        "serial d0=0.8 m",
        "t.mission:1:15: error: a unit is written right after its number, without a space: 'm' (write e.g. 0.5m)",
    ),
    ("nan", "serial d0=nan", "t.mission:1:11: error: serial d0 'nan' is not a finite number"),
    (
        "inf-in-a-number-place",
        "duration inf",
        "t.mission:1:10: error: 'inf' is not a number a mission can use (write a finite number)",
    ),
    (
        "absurd-number",
        "serial d0=1e999",
        "t.mission:1:11: error: number 1e999 is out of range (numbers in a mission stay within ±1e+09; seeds from 0 to 4294967295)",
    ),
    ("missing-value", "serial d0=", "t.mission:1:11: error: a parameter needs a value after '='"),
    (
        "unbalanced-parenthesis",
        "serial until (obstacle or clear",
        "t.mission:1:32: error: unbalanced parentheses in a guard",
    ),
    (
        "semicolon",
        "serial d0=0.8;",
        "t.mission:1:14: error: statements end at the end of the line; ';' is not needed",
    ),
    (
        "control-character",
        "serial\x07",
        "t.mission:1:7: error: control character '\\x07' in the mission (remove it)",
    ),
    (
        "then-without-phase",
        "duration 5s\nthen serial",
        "t.mission:2:1: error: 'then' continues a phase chain, but the line before it is not a phase",
    ),
    (
        "time-less-than",
        "serial until time < 5s then parallel",
        "t.mission:1:14: error: 'time < T' is not an event: a guard fires when something becomes true (write 'time >= T', or 'not time >= T' for before T)",
    ),
    ("k-not-positive", "serial k=0", "t.mission:1:10: error: serial k must be positive, got 0"),
    (
        "d0-not-positive",
        "parallel d0=-1",
        "t.mission:1:13: error: parallel d0 must be positive, got -1",
    ),
    (
        "serial-beta0-singular",
        "serial beta0=90deg",
        "t.mission:1:14: error: serial beta0 must be within (-90deg, 90deg): eq. (3) divides by cos(beta0), singular at +-90deg, got 90deg",
    ),
    (
        "fov-in-radians",
        "neighbour fov=240\nserial",
        "t.mission:1:15: error: neighbour fov must be an angle in (0, 360deg], got 240 (a bare angle is in radians; did you mean 240deg?)",
    ),
    (
        "unknown-mode",
        "mode cruise: serial\nmode squeeze: serial\ncruise -> squize when obstacle",
        "t.mission:3:11: error: no mode called 'squize' (did you mean squeeze?)",
    ),
    (
        "duplicate-setting",
        "duration 5s\nduration 6s\nserial",
        "t.mission:2:1: error: 'duration' is given twice (first at line 1)",
    ),
    (
        "follows-itself",
        "follows 2 -> 2\nserial",
        "t.mission:1:9: error: robot 2 cannot follow itself",
    ),
    (
        "follows-cycle",
        "follows 2 -> 3, 3 -> 2\nserial",
        "t.mission:1:9: error: robot 2 is on a cycle of the formation graph (every chain of 'follows' must end at robot 1)",
    ),
    (
        "team-count-mismatch",
        "team 3 at (0, 0), (0, -1)\nserial",
        "t.mission:1:1: error: team 3 lists 2 start poses (give one pose per robot)",
    ),
    (
        "waypoint-without-waypoints",
        "serial until waypoint 1 reached then parallel",
        "t.mission:1:14: error: a waypoint event needs a leader with waypoints (add 'leader waypoints (x, y), ...')",
    ),
    (
        "never-ending-phase",
        "serial then parallel",
        "t.mission:1:1: error: this phase never ends, so the 'then' after it is never taken (end it with 'until EVENT' or 'for T')",
    ),
    ("unknown-world", "world emtpy\nserial", "t.mission:1:1: error: cannot load world 'emtpy'"),
    ("no-behaviour", "duration 5s", "t.mission:1:1: error: the mission has no behaviour"),
    (
        "keyword-as-mode-name",
        "mode leader: serial",
        "t.mission:1:1: error: 'leader' starts a statement and cannot name a mode"
        " (a transition out of it would read as that statement)",
    ),
    (
        "blend-two-serial-terms",
        "blend of serial, serial",
        "t.mission:1:18: error: a blend has one term of each kind; serial repeats serial",
    ),
]


@pytest.mark.parametrize(
    ("text", "expected"), [(t, e) for _, t, e in BAD_MISSIONS], ids=[i for i, _, _ in BAD_MISSIONS]
)
def test_bad_missions_get_a_located_error(text: str, expected: str) -> None:
    with pytest.raises(FctlError) as info:
        compile_text(text, "t.mission")
    assert str(info.value).startswith(expected)


def test_an_error_shows_the_line_and_a_caret() -> None:
    with pytest.raises(SourceError) as info:
        parse_mission("duration 5s\nserial until obstcle\n", "t.mission")
    assert str(info.value).splitlines()[1:] == ["    serial until obstcle", "                 ^"]


def test_all_errors_of_a_file_are_reported_at_once() -> None:
    text = "serial d0\nduration 5s\nmode a serial\nparallel until\n"
    with pytest.raises(ErrorGroup) as info:
        parse_mission(text, "t.mission")
    lines = [e.span.line for e in info.value.errors]  # type: ignore[attr-defined]
    assert lines == [1, 3, 4]


def test_check_errors_are_reported_at_once() -> None:
    text = "serial k=0 d0=-1\nneighbour rate=0\n"
    with pytest.raises(ErrorGroup) as info:
        compile_text(text, "t.mission")
    assert [str(e).split(": error: ")[1].split(",")[0] for e in info.value.errors] == [
        "serial k must be positive",
        "serial d0 must be positive",
        "neighbour rate must be a rate from 0.001 to 100000 Hz",
    ]


def test_non_utf8_bytes_get_a_located_error(tmp_path: Path) -> None:
    path = tmp_path / "latin1.mission"
    path.write_bytes("duration 5s\nmission caf\xe9\n".encode("latin-1"))
    with pytest.raises(SourceError) as info:
        compile_mission(path)
    assert str(info.value).startswith(
        f"{path}:2:12: error: not UTF-8 text: byte 0xe9 cannot be decoded"
    )


def test_a_byte_order_mark_and_crlf_are_accepted() -> None:
    m = parse_mission("\ufeffduration 5s\r\nserial\r\n", "t")
    assert len(m.statements) == 2


def test_deep_nesting_is_refused_quickly() -> None:
    nested = "(at 1 and " * 70 + "at 2" + ")" * 70
    nots = "not " * 200 + "obstacle"
    for guard in (nested, nots):
        with pytest.raises(SourceError) as info:
            parse_mission(f"serial until {guard} then parallel", "t.mission")
        assert f"nested deeper than {MAX_DEPTH} levels" in str(info.value)


def test_redundant_parentheses_do_not_nest() -> None:
    parens = "(" * 400 + "obstacle" + ")" * 400
    (chain,) = parse_mission(f"serial until {parens} then parallel", "t").statements
    assert (
        chain.phases[0].exit.guard
        == parse_mission("serial until obstacle then parallel", "t")
        .statements[0]
        .phases[0]
        .exit.guard
    )  # type: ignore[attr-defined]


def test_long_lines_and_huge_files_are_refused() -> None:
    with pytest.raises(SourceError) as info:
        parse_mission("serial " + "x" * 5000, "t.mission")
    assert str(info.value).startswith(
        f"t.mission:1:{MAX_LINE + 1}: error: line is longer than {MAX_LINE} characters"
    )
    with pytest.raises(SourceError, match="longer than"):
        parse_mission("serial\n" * 200_000, "t.mission")


@pytest.mark.parametrize(
    "text",
    [
        "",
        "\n\n",
        "#",
        "then",
        "->",
        "((((",
        "\x00" * 10,
        "a -> b when " + "obstacle and " * 200 + "clear",
        "é" * 50,
        "1" * 900,
        "9" * 500 + "e9",
        "serial d0=" + "1" * 400,
    ],
    ids=[
        "empty",
        "blank",
        "comment",
        "then",
        "arrow",
        "parens",
        "nul",
        "long-guard",
        "accents",
        "digits",
        "huge-exponent",
        "huge-number",
    ],
)
def test_garbage_gives_errors_not_tracebacks(text: str) -> None:
    start = time.perf_counter()
    with pytest.raises(FctlError):
        compile_text(text, "t.mission")
    assert time.perf_counter() - start < 2.0

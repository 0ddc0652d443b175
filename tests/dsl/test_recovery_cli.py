"""Issue 10 item 9 through ``fctl check`` and ``fctl fmt``: every error of a file in one pass,
"did you mean" for misspelt keywords, keywords as mode names where nothing else can stand."""

from __future__ import annotations

from pathlib import Path

import pytest

from fctl.cli import main


def _run(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out + captured.err


def _error_lines(output: str) -> list[str]:
    return [line for line in output.splitlines() if ": error: " in line]


def test_syntax_and_check_errors_are_reported_together(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.mission"
    path.write_text(
        "parallel d0=0.8 untill obstacle then serial\n"
        "serial k=1 k=2 kp=3\n"
        "durationn 5s\n"
        "duration 10s\n"
        "duration 20s\n"
        "mode a: parallel d0=3s\n"
        "team 4 lines\n"
    )
    code, out = _run(capsys, "check", path)
    assert code == 2
    assert "Traceback" not in out
    assert _error_lines(out) == [
        f"{path}:1:17: error: unexpected word 'untill' (did you mean until?)",
        f"{path}:2:12: error: serial k is set twice (first at line 2)",
        f"{path}:2:16: error: serial has no parameter 'kp' (did you mean k?)",
        f"{path}:3:1: error: unknown statement 'durationn' (did you mean duration?)",
        f"{path}:5:1: error: 'duration' is given twice (first at line 4)",
        f"{path}:6:21: error: parallel d0 is a length (m, cm, mm), not a time"
        " (a bare number is in metres)",
        f"{path}:7:8: error: unexpected word 'lines' (did you mean line?)",
    ]


def test_references_to_a_broken_statement_are_not_reported(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The declaration of `b` is broken; the edge to it is not wrong, only unconfirmed.
    path = tmp_path / "m.mission"
    path.write_text("mode a: serial until\nmode b: serial d0=\na -> b when obstacle\n")
    code, out = _run(capsys, "check", path)
    assert code == 2
    errors = _error_lines(out)
    assert [e.split(": error: ")[0] for e in errors] == [f"{path}:1:16", f"{path}:2:19"]
    assert "no mode called" not in out


@pytest.mark.parametrize(
    ("text", "word", "column", "keyword"),
    [
        ("serial d0=0.8 untill obstacle", "untill", 15, "until"),
        ("serial d0=0.8 dwel 1s", "dwel", 15, "dwell"),
        ("mode a: serial fnal", "fnal", 16, "final"),
        ("serial d0=0.8 fnal # a comment", "fnal", 15, "final"),
        ("a -> b when obstacle priorty 1", "priorty", 22, "priority"),
    ],
    ids=["until", "dwell", "final-at-the-end", "final-before-a-comment", "priority"],
)
def test_a_misspelt_keyword_gets_did_you_mean(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, word: str, column: int, keyword: str
) -> None:
    path = tmp_path / "m.mission"
    path.write_text(text + "\n")
    code, out = _run(capsys, "check", path)
    assert code == 2
    assert _error_lines(out)[0] == (
        f"{path}:1:{column}: error: unexpected word {word!r} (did you mean {keyword}?)"
    )


KEYWORD_NAMES = """\
phase column: serial d0=0.8 until obstacle
    then phase final: parallel d0=0.8 beta0=-90deg for 5s
    then serial
mode until: serial d0=0.8
mode line: serial final
final -> until when obstacle
until -> line when clear of 0.5

expect mode column at 0s
"""


def test_keywords_name_modes_where_only_a_name_can_stand(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.mission"
    path.write_text(KEYWORD_NAMES)
    code, out = _run(capsys, "check", path)
    assert code == 0, out
    assert f"{path}: ok" in out
    code, out = _run(capsys, "fmt", "--check", path)
    assert code == 0, out


@pytest.mark.parametrize("name", ["team", "leader", "obstacle", "mode", "then"])
def test_a_word_that_starts_a_statement_cannot_name_a_mode(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str
) -> None:
    path = tmp_path / "m.mission"
    path.write_text(f"mode {name}: serial final\n")
    code, out = _run(capsys, "check", path)
    assert code == 2
    assert f"{path}:1:1: error: {name!r} " in out
    assert "cannot name a mode" in out

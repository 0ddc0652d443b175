"""The formatter: canonical text that parses back to the same tree (a property over random trees)."""

from __future__ import annotations

from pathlib import Path

import pytest
from dsl_strategies import missions
from dsl_support import MISSIONS
from hypothesis import HealthCheck, given, settings

from fctl.dsl import ast, format_file, format_mission, parse_mission
from fctl.dsl.format import format_source


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(missions)
def test_parse_of_format_is_the_tree(tree: ast.Mission) -> None:
    text = format_mission(tree)
    assert parse_mission(text, "round.mission") == tree


@settings(max_examples=100, deadline=None)
@given(missions)
def test_format_is_a_fixed_point(tree: ast.Mission) -> None:
    text = format_mission(tree)
    assert format_mission(parse_mission(text, "t")) == text


# ---- the shipped examples and fctl fmt --------------------------------------------------------

FILES = sorted(p.name for p in MISSIONS.glob("*.mission.txt"))


@pytest.mark.parametrize("name", FILES, ids=FILES)
def test_formatting_keeps_every_comment_and_the_tree(name: str) -> None:
    text = (MISSIONS / name).read_text(encoding="utf-8")
    tree = parse_mission(text, name)
    out = format_source(tree)
    assert parse_mission(out, name) == tree
    comments = [line.split("#", 1)[1].strip() for line in text.splitlines() if "#" in line]
    kept = [line.split("#", 1)[1].strip() for line in out.splitlines() if "#" in line]
    assert kept == comments
    assert format_source(parse_mission(out, name)) == out


def test_trailing_comments_stay_at_the_end_of_their_line() -> None:
    text = "duration   5s # short\nserial   d0=0.8\n"
    assert format_source(parse_mission(text, "t")) == "duration 5s  # short\n\nserial d0=0.8\n"
    chain = "parallel d0=0.8 until obstacle # in\n    then serial d0=0.8   # out\n"
    assert format_source(parse_mission(chain, "t")) == (
        "parallel d0=0.8 until obstacle  # in\n    then serial d0=0.8  # out\n"
    )


def test_a_trailing_comment_moves_above_a_statement_that_changes_its_line_count() -> None:
    text = "parallel d0=0.8 until obstacle then serial d0=0.8  # one line\n"
    assert format_source(parse_mission(text, "t")) == (
        "# one line\nparallel d0=0.8 until obstacle\n    then serial d0=0.8\n"
    )


def test_the_canonical_form_of_a_chain() -> None:
    text = "parallel   d0 = 0.80 until obstacle   then serial d0=8e-1"
    assert (
        format_mission(parse_mission(text, "t"))
        == "parallel d0=0.8 until obstacle\n    then serial d0=0.8\n"
    )


def test_fmt_rewrites_checks_and_reports(tmp_path: Path) -> None:
    path = tmp_path / "m.mission"
    path.write_text("serial   d0=0.8  # keep\n", encoding="utf-8")
    assert format_file(path, check=True) == (
        1,
        f"--- {path}\n+++ {path} (formatted)\n@@ -1 +1 @@\n"
        f"-serial   d0=0.8  # keep\n+serial d0=0.8  # keep\n{path}: would be reformatted",
    )
    assert format_file(path) == (0, f"{path}: reformatted")
    assert path.read_text(encoding="utf-8") == "serial d0=0.8  # keep\n"
    assert format_file(path, check=True) == (0, "")
    path.write_text("serial d0=\n", encoding="utf-8")
    code, text = format_file(path)
    assert code == 2 and text.startswith(f"{path}:1:11: error:")

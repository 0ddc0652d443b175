"""The shipped missions (missions/): each parses, compiles, checks clean and is formatted.

Fast: nothing is simulated here. Running the missions and their expectations is ``fctl test
missions/`` (about a minute); docs/reproduction.md lists what each one measured.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fctl.dsl import check_file, compile_mission, format_file, read_mission
from fctl.dsl.compile import analyse

MISSIONS = Path(__file__).resolve().parents[1] / "missions"
FILES = sorted(MISSIONS.rglob("*.mission"))
IDS = [str(p.relative_to(MISSIONS)) for p in FILES]

# The paper's experiments, at the paths docs/reproduction.md and fctl.reproduce use.
PAPER = ("fig5_serial", "fig6a", "fig6b", "fig6c", "fig7_switching")

# Warnings that are the point of a mission, by code: parallel tracking behind a leader that
# drives straight is Theorem 3's setting (bounded error, no convergence), and the paper's Fig. 6
# and Fig. 7 put parallel tracking there. Any other warning is a mistake in the mission.
EXPECTED_WARNINGS = {
    "paper/fig6a.mission": {"theorem"},
    "paper/fig6b.mission": {"theorem"},
    "paper/fig6c.mission": {"theorem"},
    "paper/fig7_switching.mission": {"theorem"},
    "theory/thm3_parallel_straight.mission": {"theorem"},
}


def test_the_missions_are_there() -> None:
    assert {p.stem for p in (MISSIONS / "paper").glob("*.mission")} >= set(PAPER)
    assert len(list((MISSIONS / "theory").glob("*.mission"))) >= 8
    assert len(list((MISSIONS / "examples").glob("*.mission"))) >= 3


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_mission_checks_without_errors(path: Path) -> None:
    status, text = check_file(path)
    assert status == 0, text


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_mission_warns_only_where_that_is_its_point(path: Path) -> None:
    analysis = analyse(read_mission(path), str(path), base_dir=path.parent)
    codes = {d.code for d in analysis.diagnostics if d.severity == "warning"}
    assert codes == EXPECTED_WARNINGS.get(str(path.relative_to(MISSIONS)), set())


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_mission_is_formatted(path: Path) -> None:
    status, text = format_file(path, check=True)
    assert status == 0, text or f"{path} would be reformatted (run fctl fmt)"


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_mission_compiles_to_a_test_of_its_result(path: Path) -> None:
    compiled = compile_mission(path)
    # Named after its file, so that run directories and the report find it.
    assert compiled.name == path.stem
    # Every mission states its result as expectations, collisions among them.
    metrics = {getattr(e, "metric", None) for e in compiled.expectations}
    assert "collisions" in metrics, "expect no collision"
    # ... and says in its header what it shows.
    assert read_mission(path).startswith("#")

"""The swarm family (missions/examples/swarm): the 100-robot twins run to their end and meet
their expectations, and each is its 10,000-robot mission but for the team's size, so what CI
runs is what bench/README.md measured at scale (a lattice's columns are 10 deep, not 100)."""

from __future__ import annotations

from pathlib import Path

import pytest

from fctl.cli import main

SWARM = Path(__file__).resolve().parents[1] / "missions" / "examples" / "swarm"
TWINS = ("swarm_platoons", "swarm_lattice")


def _body(path: Path) -> list[str]:
    # The statements less the name, the team (its size, a lattice's column length) and the
    # expectations (a count of contacts grows with the team).
    lines = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
    return [line for line in lines if not line.startswith(("mission ", "team ", "expect "))]


@pytest.mark.parametrize("name", TWINS)
def test_the_ci_twin_is_the_swarm_mission_at_100_robots(name: str) -> None:
    big, small = SWARM / f"{name}.mission", SWARM / f"{name}_100.mission"
    assert "team 10000 platoons" in big.read_text() and "team 100 platoons" in small.read_text()
    assert _body(big) == _body(small)


@pytest.mark.parametrize("name", TWINS)
def test_the_ci_twin_runs_and_meets_its_expectations(name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(SWARM / f"{name}_100.mission"), "--no-plots", "--out", str(tmp_path / "run")])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "FAIL" not in out and out.count("PASS") >= 2
    assert (tmp_path / "run" / "trajectory.parquet").is_file()

"""docs/envs.md's observation table names every column the environments build, in their order."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from fctl.envs import EnvConfig, FormationParallelEnv  # noqa: E402

DOC = Path(__file__).resolve().parents[2] / "docs" / "envs.md"


def test_observation_table_lists_every_column_in_order(serial_mission: Path) -> None:
    text = DOC.read_text()
    table = text.split("## Observation", 1)[1].split("\n\n")[2]
    documented: list[str] = []
    for line in table.splitlines()[2:]:
        first = line.split("|")[1]
        names = re.findall(r"`([^`]+)`", first)
        # "`neighbour[s].d`, `.beta`" abbreviates the slot's prefix.
        base = names[0].rsplit(".", 1)[0]
        documented += [base + n if n.startswith(".") else n for n in names]
    env = FormationParallelEnv(serial_mission, config=EnvConfig(own_motion=True, proposed=True, neighbours=1))
    built = [re.sub(r"\[\d+\]", "[r]" if c.startswith("obstacle") else "[s]", c) for c in env.columns]
    deduplicated = [c for i, c in enumerate(built) if c not in built[:i]]
    assert documented == deduplicated

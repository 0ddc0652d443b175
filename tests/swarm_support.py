"""The swarm family's 10,000-robot missions (missions/examples/swarm): every shipped-mission test
checks, compiles and formats them, but the ones that run every shipped mission (to its end, on
both backends, on both kernels, as fuzz seeds) leave them out: a run is a minute or more here.
Their 100-robot twins run in their place (tests/test_swarm_missions.py), and bench/README.md's
"Swarm scaling" has their measured runs."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

SWARM_SCALE = frozenset({"swarm_platoons.mission", "swarm_lattice.mission"})


def runnable(paths: Iterable[Path]) -> list[Path]:
    """``paths`` less the swarm family's 10,000-robot missions."""
    return [p for p in paths if p.name not in SWARM_SCALE]

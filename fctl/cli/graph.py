"""``fctl graph``: a mission's automaton drawn, with a run's traversal counts."""

from __future__ import annotations

import argparse
from pathlib import Path

from fctl.automaton.model import HybridAutomaton
from fctl.cli.status import write_paths
from fctl.graph.describe import Written


def cmd_graph(a: argparse.Namespace) -> int:
    from fctl.dsl import compile_mission
    from fctl.graph.describe import written_values

    compiled = compile_mission(a.mission, {})
    written = written_values(compiled.mission) if compiled.mission is not None else None
    return cli_graph(compiled.scenario.automaton, a.output, a.run, written)


def cli_graph(
    automaton: HybridAutomaton,
    output_path: str | Path,
    run_dir: str | Path | None = None,
    written: Written | None = None,
) -> int:
    """Draw the automaton, with the run's statistics when ``run_dir`` is given; print the
    paths written. 0, or 2 with the error on stderr."""
    from fctl.graph.describe import stats_from_run
    from fctl.graph.draw import draw

    def make() -> list[Path]:
        stats = stats_from_run(run_dir) if run_dir is not None else None
        return draw(automaton, output_path, stats, written)

    return write_paths(make)

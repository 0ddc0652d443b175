"""Fixtures for the figure tests: hand-written run directories, and figure cleanup."""

from __future__ import annotations

from pathlib import Path

import pytest
from plot_rundir import WORLD, write_run


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    """The tiny run without a world (no obstacles)."""
    return write_run(tmp_path / "tiny")


@pytest.fixture
def world_run_dir(tmp_path: Path) -> Path:
    """The tiny run in a world with a wall, a box and a cylinder, recorded as World.to_dict()."""
    from fctl.scenario.world import World

    return write_run(tmp_path / "walled", world=World.from_dict(WORLD).to_dict())


@pytest.fixture(autouse=True)
def _close_figures():
    # fctl.plot draws on Agg canvases without pyplot, so nothing should be left open; close
    # anything a test opened through pyplot anyway so figures never accumulate.
    yield
    import matplotlib.pyplot as plt

    plt.close("all")

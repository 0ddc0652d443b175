"""Figure tests leave no figure open (the run-directory fixtures are in tests/conftest.py)."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _close_figures():
    # fctl.plot draws on Agg canvases without pyplot, so nothing should be left open; close
    # anything a test opened through pyplot anyway so figures never accumulate.
    yield
    import matplotlib.pyplot as plt

    plt.close("all")

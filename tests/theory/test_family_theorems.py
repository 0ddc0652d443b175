"""What the formation families' theory missions cannot state in a clause, checked on their runs
tick by tick in both integration modes: the held bearing law's scale grows by exactly
dt^2 mean|u|^2 a tick; every Laplacian mode of consensus contracts by exactly 1 - k lambda dt
a tick and the mean of p - c stays put; the distance law needs no common heading (the same
positions whatever the robots' headings) and keeps the centroid. About 15 s on 2 cores.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from fctl.dsl import compile_mission
from fctl.graph.theory import desired_positions, laplacian_modes
from fctl.results.families import centroid_drift, mode_norms, scale, stacked
from fctl.results.rundir import RunData, load_run
from fctl.run import RunOptions, run_mission

THEORY = Path(__file__).resolve().parents[2] / "missions" / "theory"
DYNAMICS = ("kinematic", "physics")
# Physics leaves the chassis settling on the ground for the first tick (a 2e-9 m offset,
# tests/drives/test_omni.py) and steps equal to the command to 1e-15 m after it: the
# per-tick identities hold to these bounds there (kinematic: to rounding).
STEP_TOLERANCE = {"kinematic": 1e-13, "physics": 1e-12}
OFFSET_TOLERANCE = {"kinematic": 1e-12, "physics": 1e-8}


def _run(mission: Path, dynamics: str, out: Path) -> RunData:
    outcome = run_mission(mission, RunOptions(out_dir=out, dynamics=dynamics, plots=False))  # type: ignore[arg-type]
    assert outcome.kind == "ok", outcome.message
    return load_run(out)


def _positions(run: RunData) -> np.ndarray:
    return stacked(run.x, run.y)


def _commands(run: RunData) -> np.ndarray:
    """(T, N, 2) the applied velocity of each tick in the world frame."""
    c, s = np.cos(run.theta), np.sin(run.theta)
    return np.stack([run.v * c - run.vy * s, run.v * s + run.vy * c], axis=-1)


@pytest.mark.parametrize("dynamics", DYNAMICS)
def test_each_held_tick_of_the_bearing_law_adds_dt2_mean_u2_to_the_squared_scale(dynamics: str, tmp_path: Path) -> None:
    run = _run(THEORY / "bearing_square.mission", dynamics, tmp_path / "run")
    p = _positions(run)
    dt = float(run.t[1] - run.t[0])
    u = np.diff(p, axis=0) / dt  # what each tick did
    growth = np.diff(scale(p) ** 2)
    # s^2_{n+1} - s^2_n = 2 dt mean (p - pbar).u + dt^2 mean|u|^2: the law makes the first
    # term vanish (u_i is orthogonal to every p_i - p_j it sees), leaving the second.
    expected = dt**2 * np.mean(np.sum(u * u, axis=-1), axis=-1)
    assert np.max(np.abs(growth - expected)) < STEP_TOLERANCE[dynamics]
    assert np.sum(expected) > 1e-3  # the scale grows by millimetres, not by rounding
    # and each tick did what was commanded: the growth is the commands' dt^2 mean|u|^2
    assert np.max(np.abs(u - _commands(run)[:-1])) * dt < OFFSET_TOLERANCE[dynamics]


@pytest.mark.parametrize("dynamics", DYNAMICS)
def test_every_laplacian_mode_of_consensus_contracts_by_one_minus_k_lambda_dt_each_tick(dynamics: str, tmp_path: Path) -> None:
    mission = THEORY / "consensus_ring6.mission"
    links = compile_mission(mission, {}).scenario.links
    assert links is not None
    run = _run(mission, dynamics, tmp_path / "run")
    p = _positions(run)
    n, dt, k = p.shape[1], float(run.t[1] - run.t[0]), 0.5
    e = p - desired_positions(links, n)
    drift = e.mean(axis=1) - e[0].mean(axis=0)
    assert np.max(np.abs(drift)) < OFFSET_TOLERANCE[dynamics]  # mean(p - c) stays put
    e = e - e.mean(axis=1, keepdims=True)
    for mode in laplacian_modes(links, n)[1:]:
        norms = mode_norms(e, [mode])[:, 0]
        alive = norms[:-1] > 1e-6  # well above the physics offset
        factors = norms[1:][alive] / norms[:-1][alive]
        assert alive.sum() > 50
        assert np.max(np.abs(factors - (1.0 - k * mode.eigenvalue * dt))) < 1e-6, mode.index


def test_the_distance_law_needs_no_common_heading_and_keeps_the_centroid(tmp_path: Path) -> None:
    mission = THEORY / "distance_triangle.mission"
    text = mission.read_text()
    turned = re.sub(r"^team at .*$", "team at (0.1, -0.2, -120deg), (1.35, 0.15, 95deg), (0.45, 1.2, 0deg)", text, count=1, flags=re.M)
    assert turned != text
    (tmp_path / "turned.mission").write_text(turned)
    own = _positions(_run(mission, "kinematic", tmp_path / "own"))
    other = _positions(_run(tmp_path / "turned.mission", "kinematic", tmp_path / "other"))
    # Each robot measures and commands in its own frame; the world-frame motion is the same.
    np.testing.assert_allclose(other, own, rtol=0, atol=1e-12)
    assert np.max(centroid_drift(own)) < 1e-12

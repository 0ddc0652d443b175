"""The families' predictions (fctl.graph.theory) against direct simulations of their recursions:
consensus under zero-order hold, the distance law near a rigid target, the bearing law's
centroid and scale; and ``python -m fctl.graph.theory`` on a mission."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fctl.graph.theory import (
    TheoryError,
    bearing_command,
    bearing_scale_growth,
    consensus_rates,
    desired_positions,
    distance_rates,
    held_bearing_run,
    held_rate,
    held_scale_change,
    laplacian_modes,
    report,
)
from fctl.results.families import (
    centroid_drift,
    distance_error,
    link_rms,
    mode_norms,
    scale,
    stacked,
)
from fctl.scenario.links import Link, Links

RING6 = Links(
    tuple(Link(i, (i + 1) % 6) for i in range(6)),
    tuple((math.cos(i * math.pi / 3), math.sin(i * math.pi / 3)) for i in range(6)),
)
TRIANGLE = Links((Link(0, 1), Link(1, 2), Link(2, 0)), ((0.0, 0.0), (1.0, 0.0), (0.5, math.sqrt(3) / 2)))
# A square with both diagonals: one link more than rigidity needs (R R^T has a zero eigenvalue).
BRACED_SQUARE = Links(
    (Link(0, 1), Link(1, 2), Link(2, 3), Link(3, 0), Link(0, 2), Link(1, 3)),
    ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)),
)


def _fitted_rate(t: np.ndarray, values: np.ndarray) -> float:
    return -float(np.polyfit(t, np.log(values), 1)[0])


def test_the_ring_of_six_has_laplacian_modes_0_1_3_4() -> None:
    modes = laplacian_modes(RING6, 6)
    assert [round(m.eigenvalue, 12) for m in modes] == [0.0, 1.0, 3.0, 4.0]
    assert [m.multiplicity for m in modes] == [1, 2, 2, 1]


def test_consensus_rates_are_k_lambda_and_the_held_rate() -> None:
    rates = consensus_rates(RING6, 6, k=0.5, dt=0.05)
    assert [m.continuous for m in rates] == pytest.approx([0.0, 0.5, 1.5, 2.0])
    assert rates[2].sampled == pytest.approx(-math.log(1 - 0.5 * 3 * 0.05) / 0.05)
    assert rates[2].sampled == pytest.approx(1.55923, abs=1e-5)


@pytest.mark.parametrize("mode", [2, 3, 4], ids=lambda m: f"mode{m}")
def test_a_held_consensus_run_along_one_mode_decays_at_its_sampled_rate_and_nowhere_else(mode: int) -> None:
    k, dt = 0.5, 0.05
    modes = laplacian_modes(RING6, 6)
    c = desired_positions(RING6, 6)
    step = np.eye(6) - k * dt * RING6.laplacian(6)
    e = np.stack([modes[mode - 1].basis[:, 0], 0.5 * modes[mode - 1].basis[:, -1]], axis=1)
    p = [c + e]
    for _ in range(100):
        p.append(c + step @ (p[-1] - c))
    t = dt * np.arange(101)
    e_t = np.array(p) - c - (np.array(p) - c).mean(axis=1, keepdims=True)
    norms = mode_norms(e_t, modes)
    assert _fitted_rate(t, norms[:, mode - 1]) == pytest.approx(consensus_rates(RING6, 6, k, dt)[mode - 1].sampled, rel=1e-9)
    others = np.delete(norms, mode - 1, axis=1)
    assert np.max(others) < 1e-12


def test_a_held_mode_that_cannot_decay_has_no_sampled_rate() -> None:
    assert held_rate(2.0, 0.5) is None
    assert held_rate(1.0, 0.0) == 1.0


def test_the_distance_law_near_a_triangle_decays_at_the_slowest_predicted_rate() -> None:
    k, dt = 0.5, 0.05
    c = np.array(TRIANGLE.shape)
    p = c + 1e-3 * np.array([[0.3, -0.2], [-0.1, 0.4], [0.2, 0.1]])
    history = [p]
    for _ in range(400):
        z = p[:, None, :] - p[None, :, :]
        sigma = np.sum(z * z, axis=-1) - np.where(np.eye(3, dtype=bool), 0.0, 1.0)
        p = p + dt * (-k * np.einsum("ij,ijc->ic", sigma, z))
        history.append(p)
    t = dt * np.arange(401)
    err = link_rms(distance_error(np.array(history), TRIANGLE))
    late = (t > 4.0) & (t < 10.0)
    slowest = distance_rates(TRIANGLE, 3, k, dt)[0].sampled
    assert slowest is not None
    assert _fitted_rate(t[late], err[late]) == pytest.approx(slowest, rel=1e-3)


def test_a_redundant_link_adds_no_distance_mode() -> None:
    # Six links on four robots: 5 = 2N - 3 independent ones, so one zero eigenvalue dropped.
    rates = distance_rates(BRACED_SQUARE, 4, k=1.0, dt=0.0)
    assert sum(m.multiplicity for m in rates) == 5
    assert all(m.continuous > 0 for m in rates)


def test_the_held_bearing_law_keeps_the_centroid_and_grows_the_scale_by_dt2_mean_u2() -> None:
    k, dt = 1.0, 0.05
    rng = np.random.default_rng(7)
    p = np.array(RING6.shape) * 1.5 + rng.normal(scale=0.3, size=(6, 2))
    history, commands = [p], []
    for _ in range(200):
        u = bearing_command(p, RING6, k)
        commands.append(u)
        p = p + dt * u
        history.append(p)
    traj = np.array(history)
    assert np.max(centroid_drift(traj)) < 1e-12
    s2 = scale(traj) ** 2
    assert np.diff(s2) == pytest.approx(bearing_scale_growth(np.array(commands), dt), rel=1e-9, abs=1e-13)
    assert s2[-1] > s2[0]


def test_the_held_scale_change_is_the_sum_of_the_ticks_dt2_mean_u2() -> None:
    k, dt, ticks = 1.0, 0.05, 300
    start = np.array(BRACED_SQUARE.shape) * 1.2 + np.array([[0.2, -0.1], [0.0, 0.3], [0.3, 0.2], [-0.2, 0.1]])
    run = held_bearing_run(start, BRACED_SQUARE, k, dt, ticks)
    commands = np.array([bearing_command(p, BRACED_SQUARE, k) for p in run[:-1]])
    s0 = float(scale(run[:1])[0])
    expected = math.sqrt(s0**2 + float(np.sum(bearing_scale_growth(commands, dt)))) - s0
    change = held_scale_change(start, BRACED_SQUARE, k, dt, ticks)
    assert change > 1e-4
    assert change == pytest.approx(expected, rel=1e-9)


def test_the_held_scale_change_vanishes_with_the_period_like_dt() -> None:
    # The continuous-time invariant is the limit: the growth is O(dt) over a whole convergence.
    start = np.array(BRACED_SQUARE.shape) + np.array([[0.2, -0.1], [0.0, 0.3], [0.3, 0.2], [-0.2, 0.1]])
    coarse = held_scale_change(start, BRACED_SQUARE, 1.0, 0.05, 400)
    fine = held_scale_change(start, BRACED_SQUARE, 1.0, 0.025, 800)
    assert fine == pytest.approx(coarse / 2, rel=0.05)


def test_the_command_prints_the_held_scale_change_of_the_bearing_mission() -> None:
    mission = Path(__file__).resolve().parents[2] / "missions" / "theory" / "bearing_square.mission"
    done = subprocess.run(
        [sys.executable, "-m", "fctl.graph.theory", str(mission)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    # The number of the mission's `expect scale change == 0.00244135 +- 0.1% after 20s`.
    assert "scale change over 600 held ticks from the start, noise-free: 0.00244135 m" in done.stdout


def test_desired_positions_from_displacements_alone_are_the_shape_less_its_mean() -> None:
    bare = Links(tuple(Link(k.a, k.b, dx=k.dx, dy=k.dy) for k in RING6.resolved()))
    shape = np.array(RING6.shape)
    assert desired_positions(bare, 6) == pytest.approx(shape - shape.mean(axis=0), abs=1e-12)


def test_desired_positions_of_a_graph_that_misses_a_robot_need_a_shape() -> None:
    with pytest.raises(TheoryError, match="do not reach every robot"):
        desired_positions(Links((Link(0, 1, dx=1.0, dy=0.0),)), 3)


def test_the_report_lists_every_mode_of_each_law() -> None:
    text = report(RING6, 6, {"consensus": 0.5, "bearing": 1.0}, 0.05)
    assert "Laplacian mode 3: eigenvalue 3 (x2), continuous 1.5/s, sampled 1.55923/s" in text
    assert "bearing (k = 1): centroid invariant" in text


def test_the_command_refuses_a_mission_without_links(tmp_path: Path) -> None:
    mission = tmp_path / "plain.mission"
    mission.write_text("mission plain\nserial d0=0.8\n")
    done = subprocess.run(
        [sys.executable, "-m", "fctl.graph.theory", str(mission)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 2
    assert "the mission has no links" in done.stderr and "Traceback" not in done.stderr


def test_stacked_positions_keep_robot_order() -> None:
    p = stacked(np.array([[1.0, 2.0]]), np.array([[3.0, 4.0]]))
    assert p.tolist() == [[[1.0, 3.0], [2.0, 4.0]]]

"""The formation families' laws (``consensus``, ``distance``, ``bearing``): each vectorised law,
through its registration, against a direct per-robot loop of its formula on random inputs with
unmeasured pairs (NaN), which must contribute nothing."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from fctl.registry import LawInputs, get_law
from fctl.scenario.links import Link, Links

N = 7
SEEDS = (0, 1, 2)
Loop = Callable[[int, int, np.ndarray, np.ndarray, dict[str, np.ndarray], float], np.ndarray]


def _case(seed: int) -> tuple[np.ndarray, Links, np.ndarray, np.ndarray]:
    """Random desired positions, a random graph with some links given their own values, true
    positions, and a mask of the pairs measured this sample (about one in four lost)."""
    rng = np.random.default_rng(seed)
    shape = rng.uniform(-2, 2, (N, 2))
    pairs = [(i, j) for i in range(N) for j in range(i + 1, N) if rng.random() < 0.5]
    own = [Link(a, b, d=float(rng.uniform(0.5, 2))) if rng.random() < 0.3 else Link(a, b) for a, b in pairs]
    p = shape + rng.normal(0, 0.4, (N, 2))
    measured = (rng.random((N, N)) > 0.25) & ~np.eye(N, dtype=bool)
    return shape, Links(tuple(own), tuple(map(tuple, shape))), p, measured


def _inputs(sensed: dict[str, np.ndarray], kind: str, links: Links) -> LawInputs:
    z = np.zeros(N)
    return LawInputs(
        t=0.0, dt=0.05, d=z, beta=z, gamma=z, lost=z.astype(bool), v_target=z, omega_target=z, alpha=z,
        contour_seen=z.astype(bool), obstacle_ranges=np.zeros((N, 0)), obstacle_hit=np.zeros((N, 0), dtype=bool),
        ray_angles=np.zeros(0), sensed=sensed, links=links.table(N), sensor_kinds={kind: "s"},
    )  # fmt: skip


def _desired(links: Links) -> dict[tuple[int, int], tuple[float, float, float]]:
    """Each ordered pair's (c_j - c_i, d_ij), straight from the links' resolved values."""
    out = {}
    for k in links.resolved():
        out[(k.a, k.b)] = (k.dx, k.dy, k.d)
        out[(k.b, k.a)] = (-k.dx, -k.dy, k.d)
    return out


def _consensus_term(i: int, j: int, p: np.ndarray, theta: np.ndarray, want: dict, _: float) -> np.ndarray:
    dx, dy, _d = want[(i, j)]
    return (p[j] - p[i]) - np.array([dx, dy])


def _distance_term(i: int, j: int, p: np.ndarray, theta: np.ndarray, want: dict, _: float) -> np.ndarray:
    c, s = math.cos(theta[i]), math.sin(theta[i])
    z = np.array([[c, s], [-s, c]]) @ (p[i] - p[j])  # p_i - p_j in robot i's frame
    return -(z @ z - want[(i, j)][2] ** 2) * z


def _bearing_term(i: int, j: int, p: np.ndarray, theta: np.ndarray, want: dict, noise: float) -> np.ndarray:
    b = math.atan2(p[j, 1] - p[i, 1], p[j, 0] - p[i, 0]) + noise
    g = np.array([math.cos(b), math.sin(b)])
    dx, dy, _d = want[(i, j)]
    g_star = np.array([dx, dy]) / math.hypot(dx, dy)
    return -(np.eye(2) - np.outer(g, g)) @ g_star


def _readings(law: str, p: np.ndarray, theta: np.ndarray, noise: np.ndarray, measured: np.ndarray) -> tuple[str, dict[str, np.ndarray]]:
    wx, wy = p[None, :, 0] - p[:, None, 0], p[None, :, 1] - p[:, None, 1]
    if law == "bearing":
        return "bearing", {"s.bearing": np.where(measured, np.arctan2(wy, wx) + noise, np.nan)}
    if law == "distance":
        c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
        wx, wy = c * wx + s * wy, c * wy - s * wx
    return "relpos", {"s.dx": np.where(measured, wx, np.nan), "s.dy": np.where(measured, wy, np.nan)}


@pytest.mark.parametrize("seed", SEEDS, ids=lambda s: f"seed={s}")
@pytest.mark.parametrize(
    "law,term", [("consensus", _consensus_term), ("distance", _distance_term), ("bearing", _bearing_term)],
    ids=["consensus", "distance", "bearing"],
)  # fmt: skip
def test_the_vectorised_law_is_its_formula_summed_robot_by_robot_over_measured_links(law: str, term: Loop, seed: int) -> None:
    shape, links, p, measured = _case(seed)
    rng = np.random.default_rng(100 + seed)
    theta, noise, k = rng.uniform(-math.pi, math.pi, N), rng.normal(0, 0.1, (N, N)), rng.uniform(0.2, 2, N)
    kind, sensed = _readings(law, p, theta, noise, measured)
    vx, vy, _ = get_law(law).evaluate(_inputs(sensed, kind, links), {"k": k})
    want = _desired(links)
    expected = np.zeros((N, 2))
    for i in range(N):
        for j in range(N):
            if (i, j) in want and measured[i, j]:
                expected[i] += k[i] * term(i, j, p, theta, want, noise[i, j])
    assert np.abs(np.column_stack([vx, vy]) - expected).max() < 1e-12
    # The NaN gaps mattered: with every pair measured, the commands differ.
    kind, full = _readings(law, p, theta, noise, ~np.eye(N, dtype=bool))
    vx_all, _, _ = get_law(law).evaluate(_inputs(full, kind, links), {"k": k})
    assert np.abs(vx_all - vx).max() > 1e-3


@pytest.mark.parametrize("law", ["consensus", "distance", "bearing"])
def test_a_robot_that_measures_none_of_its_links_stands_still(law: str) -> None:
    _, links, p, _ = _case(0)
    kind, sensed = _readings(law, p, np.zeros(N), np.zeros((N, N)), np.zeros((N, N), dtype=bool))
    vx, vy, _ = get_law(law).evaluate(_inputs(sensed, kind, links), {"k": np.ones(N)})
    assert not vx.any() and not vy.any()


def test_the_laws_are_registered_as_the_families_velocity_laws() -> None:
    got = {name: get_law(name) for name in ("consensus", "distance", "bearing")}
    assert {n: (law.output, law.frame, law.links, law.reads[0] if law.reads else None, dict(law.reads[1]) if law.reads else None) for n, law in got.items()} == {
        "consensus": ("velocity", "world", ("dx", "dy"), "relpos", {"frame": "world"}),
        "distance": ("velocity", "body", ("d",), "relpos", {"frame": "body"}),
        "bearing": ("velocity", "world", ("bearing",), "bearing", {"frame": "world"}),
    }  # fmt: skip
    assert all(law.builtin and law.error is None and law.slot == "serial" and law.defaults == {"k": 1.0} for law in got.values())

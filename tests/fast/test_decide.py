"""The compiled laws (fctl.fast.decide, ``LawTable.compiled_command``) against the Python path,
bit for bit: the paper's three laws on robots in different modes, with awkward readings, NaN and
infinite terms, zero weights and the singular set; and which laws may say ``compilable``."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("numba")

from fctl import fast  # noqa: E402
from fctl.controllers.compiled import OPCODES, PARAMS  # noqa: E402
from fctl.engine.laws import LawTable  # noqa: E402
from fctl.registry import RegistryError  # noqa: E402
from fctl.registry.laws import LawInputs, get_law, register_law  # noqa: E402

# Modes over the three laws: each alone, the fig7 'squeeze' blend, parallel with avoidance, all three.
MODES = {
    "serial": [True, False, False, True, False, True],
    "parallel": [False, True, False, False, True, True],
    "avoid": [False, False, True, True, True, True],
}


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype == np.float64 and b.dtype == np.float64:
        return a.shape == b.shape and bool(np.array_equal(a.view(np.int64), b.view(np.int64)))
    return a.shape == b.shape and bool(np.array_equal(a, b))


def _inputs(rng: np.random.Generator, n: int) -> LawInputs:
    d = np.abs(rng.normal(1.0, 0.8, n))
    beta = rng.uniform(-4.0, 4.0, n)
    d[:3] = [0.0, 1e-4, 2.0]  # on and near serial's singular set d -> 0
    beta[3:6] = [math.pi / 2, -math.pi / 2 + 1e-5, 1e6]  # |beta| -> pi/2, and far outside (-pi, pi]
    gamma = rng.uniform(-4.0, 4.0, n)
    v_target = rng.normal(0.1, 0.2, n)
    omega_target = rng.normal(0.0, 0.3, n)
    v_target[6], omega_target[7] = np.nan, np.inf  # a term no weight must let through
    alpha = rng.uniform(-1.0, 8.0, n)
    alpha[8:10] = [math.pi, 2 * math.pi]
    rays = 5
    return LawInputs(
        t=1.0, dt=0.05, d=d, beta=beta, gamma=gamma, lost=np.zeros(n, dtype=bool), v_target=v_target,
        omega_target=omega_target, alpha=alpha, contour_seen=rng.random(n) < 0.6,
        obstacle_ranges=np.full((n, rays), 1.5), obstacle_hit=np.zeros((n, rays), dtype=bool),
        ray_angles=np.linspace(-1.0, 1.0, rays),
    )  # fmt: skip


def _params(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    params = {f"{name}.{p}": rng.uniform(0.05, 1.5, n) for name in OPCODES for p in PARAMS[name]}
    params["avoid.band"] = np.zeros(n)  # read by the engine, not by the law
    params["parallel.beta0"] = np.where(rng.random(n) < 0.5, -1.0, 1.0) * rng.uniform(1.0, 2.0, n)
    params["serial.beta0"][:4] = [0.0, -0.0, 1.4, np.nan]
    params["alpha_s"] = rng.uniform(-0.2, 1.2, n)
    params["beta_a"] = rng.uniform(-0.2, 1.2, n)
    params["beta_a"][:2] = [0.0, 1.0]
    return params


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("laws", [("serial", "parallel", "avoid"), ("serial",), ("parallel",), ("serial", "avoid")])
def test_compiled_command_is_the_python_command(seed: int, laws: tuple[str, ...]) -> None:
    rng = np.random.default_rng(seed)
    n = 60
    x, params = _inputs(rng, n), _params(rng, n)
    table = LawTable({name: np.array(MODES[name]) for name in laws})
    assert table.compiled
    modes = len(MODES["serial"])
    flagged = False
    # Every robot in one mode (the law's mask is everyone), and robots spread over the modes.
    for mode in (np.full(n, seed % modes), rng.integers(0, modes, n)):
        has_now, slots = table.active(mode)
        aimed = rng.random(n) < 0.8
        with fast.using("numpy"):
            v, omega, vy, singular = table.command(x, params, has_now, slots)
        with fast.using("numba"):
            got = table.compiled_command(x, params, has_now, slots, aimed)
        assert vy is None
        assert _same(got[0], v) and _same(got[1], omega)
        assert _same(got[2], singular & aimed)
        flagged |= bool(singular.any())
    assert flagged or "serial" not in laws  # the singular set is met where serial tracking counts


def test_compiled_command_follows_a_ramp_and_a_switch() -> None:
    """The stacked parameters are kept while the automaton hands back the same arrays, and made
    again when one is new (a ramp) or the modes change (a switch)."""
    rng = np.random.default_rng(7)
    n = 12
    x, params = _inputs(rng, n), _params(rng, n)
    table = LawTable({name: np.array(MODES[name]) for name in OPCODES})
    aimed = np.ones(n, dtype=bool)
    mode = np.zeros(n, dtype=np.int64)
    for step in range(4):
        if step == 2:
            params = dict(params, **{"serial.d0": params["serial.d0"] * 1.5})  # a ramped value
        if step == 3:
            mode = np.full(n, 5)
        has_now, slots = table.active(mode)
        with fast.using("numpy"):
            v, omega, _, singular = table.command(x, params, has_now, slots)
        with fast.using("numba"):
            got = table.compiled_command(x, params, has_now, slots, aimed)
        assert _same(got[0], v) and _same(got[1], omega) and _same(got[2], singular)


def test_a_table_with_a_law_not_compilable_is_not_compiled() -> None:
    assert {name for name in OPCODES if get_law(name).compilable} == set(OPCODES)
    assert not get_law("parallel10").compilable
    assert not LawTable({"serial": np.array([True, False]), "parallel10": np.array([False, True])}).compiled


def test_only_a_builtin_law_with_a_twin_may_be_registered_compilable() -> None:
    with pytest.raises(RegistryError, match="compilable=True needs a compiled twin"):
        register_law("my_compiled_law", compilable=True)(lambda x, p: (x.d, x.d))
    with pytest.raises(RegistryError, match="compilable must be True or False"):
        register_law("my_compiled_law", compilable=1)(lambda x, p: (x.d, x.d))  # type: ignore[arg-type]

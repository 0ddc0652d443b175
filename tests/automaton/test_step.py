"""Switching semantics of the automaton, on constructed observations (no simulator)."""

import numpy as np
import pytest

from fctl.automaton.model import Edge, Event, HybridAutomaton, Mode, Not, Ramp, Term
from fctl.automaton.step import AutomatonRunner, GuardInputs, hop_matrix

DT = 0.05


def _modes(*names, dwell=0.0):
    return tuple(Mode(name=n, terms=(Term("serial", ()),), min_dwell=dwell) for n in names)


def _obs(t, n, obstacle=None, lost=None, err=None):
    return GuardInputs(
        t=t,
        obstacle=np.full(n, np.inf) if obstacle is None else np.asarray(obstacle, float),
        lost=np.zeros(n, bool) if lost is None else np.asarray(lost, bool),
        position_error=np.zeros(n) if err is None else np.asarray(err, float),
    )


def test_transition_fires_on_the_tick_its_condition_becomes_true():
    a = HybridAutomaton(_modes("cruise", "squeeze"), (Edge("cruise", "squeeze", Event("obstacle", 0.6)),), "cruise")
    r = AutomatonRunner(a, (-1, 0, 1), DT)
    dist = np.array([2.0, 2.0, 2.0])
    for k in range(10):
        if k == 6:
            dist = np.array([2.0, 0.5, 2.0])
        switches, _ = r.step(_obs(k * DT, 3, obstacle=dist))
        if k < 6:
            assert not switches
    assert r.mode_names() == ["cruise", "squeeze", "cruise"]


def test_team_event_reaches_each_robot_after_hops_times_delay():
    hop_delay = 0.2
    targets = (-1, 0, 1, 2, 3)  # a chain of 5: robot i is i hops from the leader
    a = HybridAutomaton(
        _modes("a", "b"),
        (Edge("a", "b", Event("obstacle", 0.6, scope="leader")),),
        "a",
        hop_delay=hop_delay,
    )
    r = AutomatonRunner(a, targets, DT)
    switched_at = {}
    for k in range(60):
        t = k * DT
        dist = np.full(5, np.inf)
        if t >= 1.0:
            dist[0] = 0.3
        switches, _ = r.step(_obs(t, 5, obstacle=dist))
        for s in switches:
            switched_at[s.robot] = t
    for i in range(5):
        assert switched_at[i] == pytest.approx(1.0 + i * hop_delay, abs=1e-9)


def test_any_scope_uses_graph_distance():
    hops = hop_matrix((-1, 0, 0, 1))
    assert hops[3, 2] == 3 and hops[1, 2] == 2 and hops[0, 3] == 2


def _chatter_run(automaton, steps=200):
    r = AutomatonRunner(automaton, (-1, 0), DT)
    count = 0
    rng = np.random.default_rng(0)
    for k in range(steps):
        # An obstacle distance hovering around the 0.6 m threshold with sensor noise.
        dist = 0.6 + 0.02 * rng.standard_normal(2)
        switches, zeno = r.step(_obs(k * DT, 2, obstacle=dist))
        count += len(switches)
    return count


def test_hysteresis_and_dwell_stop_a_constructed_chattering_case():
    naive = HybridAutomaton(
        _modes("cruise", "avoid"),
        (
            Edge("cruise", "avoid", Event("obstacle", 0.6)),
            Edge("avoid", "cruise", Not(Event("obstacle", 0.6))),
        ),
        "cruise",
    )
    guarded = HybridAutomaton(
        _modes("cruise", "avoid", dwell=1.0),
        (
            Edge("cruise", "avoid", Event("obstacle", 0.6)),
            Edge("avoid", "cruise", Event("clear", 0.6, duration=1.0, hysteresis=0.1)),
        ),
        "cruise",
    )
    chatter = _chatter_run(naive)
    calm = _chatter_run(guarded)
    assert chatter > 50
    assert calm <= 2


def test_zeno_watchdog_fires_on_fast_switching():
    a = HybridAutomaton(
        _modes("a", "b"),
        (Edge("a", "b", Event("time", 0.0)), Edge("b", "a", Event("time", 0.0))),
        "a",
        zeno_window=1.0,
        zeno_max_switches=5,
    )
    r = AutomatonRunner(a, (-1,), DT)
    flagged = []
    for k in range(40):
        _, zeno = r.step(_obs(k * DT, 1))
        if zeno:
            flagged.append(k * DT)
    assert flagged and flagged[0] < 0.5
    # Reported at most once per window.
    assert all(b - a >= 1.0 - 1e-9 for a, b in zip(flagged, flagged[1:], strict=False))


def test_zeno_watchdog_is_quiet_for_slow_switching():
    a = HybridAutomaton(
        _modes("a", "b"),
        (Edge("a", "b", Event("in_mode", 1.0)), Edge("b", "a", Event("in_mode", 1.0))),
        "a",
        zeno_window=2.0,
        zeno_max_switches=6,
    )
    r = AutomatonRunner(a, (-1,), DT)
    assert not any(r.step(_obs(k * DT, 1))[1] for k in range(400))


def test_ramp_moves_parameter_after_entering_mode():
    ramp_mode = Mode("ramp", (Term("serial", (("beta0", Ramp(1.2, 0.0, 2.0)),)),))
    a = HybridAutomaton((Mode("start", (Term("serial", ()),)), ramp_mode), (Edge("start", "ramp", Event("time", 1.0)),), "ramp")
    a = HybridAutomaton(a.modes, a.edges, "start")
    r = AutomatonRunner(a, (-1, 0), DT)
    for k in range(81):
        r.step(_obs(k * DT, 2))
        if k * DT == pytest.approx(2.0):
            assert r.parameter_values(k * DT)["serial.beta0"][1] == pytest.approx(0.6)
    assert r.parameter_values(80 * DT)["serial.beta0"][1] == pytest.approx(0.0)


def test_priority_orders_competing_edges():
    a = HybridAutomaton(
        _modes("a", "b", "c"),
        (Edge("a", "b", Event("time", 0.0), priority=2), Edge("a", "c", Event("time", 0.0), priority=1)),
        "a",
    )
    r = AutomatonRunner(a, (-1,), DT)
    r.step(_obs(0.0, 1))
    assert r.mode_names() == ["c"]


def test_any_scope_event_travels_hop_by_hop_from_where_it_happened():
    hop_delay = 0.1
    a = HybridAutomaton(
        _modes("a", "b"),
        (Edge("a", "b", Event("lost", scope="any")),),
        "a",
        hop_delay=hop_delay,
    )
    r = AutomatonRunner(a, (-1, 0, 1, 2), DT)  # a chain: robot 3 is 3 hops from robot 0
    switched_at = {}
    for k in range(40):
        t = k * DT
        lost = np.array([False, False, False, t >= 0.5])
        for s in r.step(_obs(t, 4, lost=lost))[0]:
            switched_at[s.robot] = t
    for i in range(4):
        assert switched_at[i] == pytest.approx(0.5 + (3 - i) * hop_delay, abs=1e-9)


@pytest.mark.parametrize("stateless", [True, False])
def test_a_stateless_event_is_evaluated_only_while_a_robot_is_in_a_mode_it_guards(stateless):
    from fctl.registry.events import register_event, unregister_event

    calls = []

    def counted(ctx):
        calls.append(ctx.t)
        return np.zeros(ctx.n, dtype=bool)

    name = f"counted_{stateless}".lower()
    register_event(name, syntax=name, describe=name, stateless=stateless)(counted)
    try:
        a = HybridAutomaton(
            _modes("a", "b", "c"),
            (Edge("a", "b", Event("time", 1.0)), Edge("b", "c", Event(name))),
            "a",
        )
        r = AutomatonRunner(a, (-1, 0), DT)
        for k in range(40):  # 2 s: in a until t = 1 s, then in b
            r.step(_obs(k * DT, 2))
    finally:
        unregister_event(name)
    assert r.mode_names() == ["b", "b"]
    ticks = [round(t / DT) for t in calls]
    # Stateless: never looked at while nobody can take the edge it guards; otherwise every tick.
    assert ticks == (list(range(21, 40)) if stateless else list(range(40)))


def test_stateless_must_be_a_bool():
    from fctl.registry.events import register_event
    from fctl.registry.table import RegistryError

    with pytest.raises(RegistryError, match="stateless must be True or False"):
        register_event("not_a_flag", syntax="not a flag", describe="x", stateless="yes")(lambda ctx: None)

"""The compiled step of the guards (fctl.automaton.compiled, fctl.fast.guards) against the
Python step, on constructed observations: the same switches, records and event states."""

import numpy as np
import pytest

from fctl import fast
from fctl.automaton.compiled import OPCODES
from fctl.automaton.model import And, Edge, Event, HybridAutomaton, Mode, Not, Or, Term
from fctl.automaton.step import AutomatonRunner, GuardInputs

DT = 0.05
TARGETS = (-1, 0, 1, 2, 0, 4)  # a leader without a target, and a tree


def _numba_or_skip():
    try:
        with fast.using("numba"):
            pass
    except fast.KernelError as err:
        pytest.skip(str(err))


def _mode(name, dwell=0.0):
    return Mode(name=name, terms=(Term("serial", ()),), min_dwell=dwell)


def _every_event():
    """Every compilable kind, with hysteresis, durations, dwell, priorities and all three
    connectives, in a loop of modes that robots run round many times."""
    near = Event("obstacle", 0.8, hysteresis=0.1)
    clear = Event("clear", 0.8, duration=0.3, hysteresis=0.05)
    close = Event("converged", 0.2, hysteresis=0.05)
    modes = (_mode("a"), _mode("b", dwell=0.2), _mode("c"), _mode("d", dwell=0.1))
    edges = (
        Edge("a", "b", Or((near, And((Event("time", 1.0), Not(Event("lost"))))))),
        Edge("a", "c", Event("found"), priority=1),
        Edge("b", "c", And((clear, Not(close)))),
        Edge("b", "d", Event("in_mode", 0.5), priority=-1),
        Edge("c", "d", Or((Event("lost"), And((close, Not(near)))))),
        Edge("c", "a", Event("in_mode", 0.4)),
        Edge("d", "a", Not(Or((near, Event("found"), Not(clear))))),
        Edge("d", "b", Event("time", 3.0)),
    )
    return HybridAutomaton(modes, edges, "a", zeno_window=1.0, zeno_max_switches=3)


def _inputs(ticks, n, seed):
    """Obstacle distances and errors wandering across the thresholds, targets lost and found."""
    rng = np.random.default_rng(seed)
    obstacle = 0.8 + np.cumsum(rng.normal(0.0, 0.06, (ticks, n)), axis=0)
    obstacle[rng.random((ticks, n)) < 0.1] = np.inf  # nothing in sight
    error = np.abs(0.2 + np.cumsum(rng.normal(0.0, 0.03, (ticks, n)), axis=0))
    lost = rng.random((ticks, n)) < 0.3
    return [
        GuardInputs(t=k * DT, obstacle=obstacle[k], lost=lost[k], position_error=error[k]) for k in range(ticks)
    ]


def _run(automaton, observations, kinds):
    """Every tick's switches and zeno flags, and the runner, stepping on kinds[k % len]."""
    runner = AutomatonRunner(automaton, TARGETS, DT)
    out = []
    for k, obs in enumerate(observations):
        with fast.using(kinds[k % len(kinds)]):
            switches, zeno = runner.step(obs)
        out.append((switches, zeno, runner.mode.tolist()))
    return out, runner


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_compiled_step_switches_as_the_python_step(seed):
    _numba_or_skip()
    automaton = _every_event()
    observations = _inputs(300, len(TARGETS), seed)
    reference, python = _run(automaton, observations, ["numpy"])
    compiled, runner = _run(automaton, observations, ["numba"])
    assert runner.program is not None
    assert sum(len(s) for s, _, _ in reference) > 100  # the case switches often
    assert any(z for _, z, _ in reference)  # and trips the Zeno watchdog
    assert compiled == reference  # every switch with its guard and logged values, every tick
    np.testing.assert_array_equal(runner.entered, python.entered)
    for ev, st in python.events.items():  # a stateless event's latch is nobody's to read
        if not st.kind.stateless:
            np.testing.assert_array_equal(runner.events[ev].latch, st.latch)
    np.testing.assert_array_equal(
        runner.events[Event("clear", 0.8, duration=0.3, hysteresis=0.05)].memory["last_near"],
        python.events[Event("clear", 0.8, duration=0.3, hysteresis=0.05)].memory["last_near"],
    )


def test_switching_paths_mid_run_keeps_the_events_state():
    """The latches and memories are shared by both paths (the compiled one views them), so a
    run that changes path between ticks switches as one that never does."""
    _numba_or_skip()
    automaton = _every_event()
    observations = _inputs(300, len(TARGETS), 3)
    reference, _ = _run(automaton, observations, ["numpy"])
    mixed, _ = _run(automaton, observations, ["numba", "numba", "numpy", "numba", "numpy", "numpy"])
    assert mixed == reference


@pytest.mark.parametrize(
    "guard",
    [
        Event("obstacle", 0.5, scope="leader"),  # relayed through the formation
        Event("obstacle", 0.5, scope="any"),
        Event("waypoint", -1.0),  # only the leader observes it
    ],
)
def test_an_automaton_with_an_event_the_compiled_step_lacks_steps_in_python(guard):
    automaton = HybridAutomaton((_mode("a"), _mode("b")), (Edge("a", "b", Or((Event("time", 1.0), guard))),), "a")
    assert AutomatonRunner(automaton, TARGETS, DT).program is None


def test_only_a_builtin_event_with_a_twin_may_be_registered_compilable():
    from fctl.registry.events import get_event, register_event
    from fctl.registry.table import RegistryError

    assert {k for k in OPCODES if get_event(k).compilable} == set(OPCODES)
    with pytest.raises(RegistryError, match="built-in events only"):
        register_event("my_compiled", syntax="my compiled", describe="x", compilable=True)(lambda ctx: None)
    with pytest.raises(RegistryError, match="compilable must be True or False"):
        register_event("my_flag", syntax="my flag", describe="x", compilable=1)(lambda ctx: None)

"""A Scenario built in Python that names what does not exist is refused by field, before any
PyBullet client starts."""

from __future__ import annotations

import dataclasses

import pytest

from fctl.automaton.model import Edge, Event, HybridAutomaton, Mode, Term
from fctl.engine import Simulation
from fctl.errors import ParameterError


class NoBackend:
    """A backend that must never be reached."""

    def build(self, scenario):  # pragma: no cover - reaching it fails the test
        raise AssertionError("a PyBullet scene was built for an invalid scenario")


def _with(make_scenario, automaton=None, **team):
    sc = make_scenario([(0.0, 0.0, 0.0), (-0.8, 0.0, 0.0)], {"serial": {}}, duration=1.0)
    if automaton is not None:
        sc = dataclasses.replace(sc, automaton=automaton)
    if team:
        sc = dataclasses.replace(sc, team=dataclasses.replace(sc.team, **team))
    return sc


def _refused(sc, field: str, words: str) -> None:
    with pytest.raises(ParameterError) as err:
        Simulation(sc, backend=NoBackend())  # type: ignore[arg-type]
    assert str(err.value).startswith(f"error: {field}:"), str(err.value)
    assert words in str(err.value)


def test_an_edge_to_an_unknown_mode_names_the_edge(make_scenario) -> None:
    modes = (Mode("a", (Term("serial", ()),)), Mode("b", (Term("serial", ()),)))
    edges = (Edge("a", "c", Event("time", 1.0)),)
    automaton = HybridAutomaton(modes=modes, edges=edges, initial="a")
    _refused(_with(make_scenario, automaton), "automaton.edges[0].target", "'c', which does not exist")


def test_an_unknown_law_names_the_term_and_suggests(make_scenario) -> None:
    automaton = HybridAutomaton(modes=(Mode("a", (Term("serail", ()),)),), edges=(), initial="a")
    _refused(_with(make_scenario, automaton), "automaton.modes['a'].terms[0]", "did you mean serial")


def test_an_unknown_parameter_names_it(make_scenario) -> None:
    automaton = HybridAutomaton(modes=(Mode("a", (Term("serial", (("kk", 1.0),)),)),), edges=(), initial="a")
    _refused(_with(make_scenario, automaton), "automaton.modes['a'].terms[0].kk", "did you mean k")


def test_two_laws_in_one_term_of_eq12_are_refused(make_scenario) -> None:
    terms = (Term("parallel", ()), Term("parallel10", ()))
    automaton = HybridAutomaton(modes=(Mode("a", terms),), edges=(), initial="a")
    _refused(_with(make_scenario, automaton), "automaton.modes['a'].terms[1]", "two laws in the parallel term")


def test_an_unknown_initial_mode_and_bad_setpoints(make_scenario) -> None:
    automaton = HybridAutomaton(modes=(Mode("a", (Term("serial", ()),)),), edges=(), initial="x")
    _refused(_with(make_scenario, automaton), "automaton.initial", "'x'")
    _refused(_with(make_scenario, setpoints=((1, "serial.d00", 0.5),)), "team.setpoints", "serial.d00")

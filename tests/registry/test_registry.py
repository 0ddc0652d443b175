"""The law and event registries: refusals that name both origins, reloading a file, templates."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

import numpy as np
import pytest

import fctl.controllers
import fctl.events
from fctl.dsl.uses import load_file
from fctl.registry import (
    Arg,
    Param,
    RegistryError,
    all_events,
    all_laws,
    get_law,
    register_event,
    register_law,
)
from fctl.registry.syntax import parse_template


def _law(x, p):  # type: ignore[no-untyped-def]
    return x.d * 0.0, x.d * 0.0


def test_a_user_law_under_a_builtin_name_is_refused() -> None:
    with pytest.raises(RegistryError) as info:
        register_law("serial", params={"k": Param(1.0)})(_law)
    message = info.value.message
    assert "'serial'" in message and "already taken" in message
    assert "the built-in law of fctl.controllers.serial" in message
    assert get_law("serial").builtin  # the built-in is untouched


def test_a_user_event_under_a_builtin_name_is_refused() -> None:
    with pytest.raises(RegistryError, match="already taken by the built-in event of fctl.events.obstacle"):
        register_event("obstacle", syntax="near thing", describe="near")(lambda ctx: ctx.latch)


def _write(path: Path, name: str, value: float) -> Path:
    path.write_text(
        "from fctl.registry import Param, register_law\n"
        f"@register_law({name!r}, params={{'g': Param({value})}})\n"
        "def law(x, p):\n"
        "    return p['g'] * x.d, 0 * x.d\n"
    )
    return path


def test_the_same_file_loads_once_and_a_changed_file_replaces_its_own_law(
    tmp_path: Path, forget_user_code: None
) -> None:
    path = _write(tmp_path / "mine.py", "mine", 1.0)
    load_file(path)
    first = get_law("mine")
    load_file(path)  # a second mission using it: no duplicate-name refusal
    assert get_law("mine") is first
    _write(path, "mine", 2.0)  # edited in a notebook: its own law is replaced
    load_file(path)
    assert get_law("mine").defaults == {"g": 2.0}
    assert get_law("mine").origin == str(path.resolve())


def test_another_file_under_a_taken_user_name_is_refused_naming_both(
    tmp_path: Path, forget_user_code: None
) -> None:
    one = _write(tmp_path / "one.py", "twin", 1.0)
    other = _write(tmp_path / "other.py", "twin", 1.0)
    load_file(one)
    with pytest.raises(Exception) as info:
        load_file(other)
    text = str(info.value)
    assert str(other.resolve()) in text and str(one.resolve()) in text
    assert get_law("twin").origin == str(one.resolve())


def _modules(package: object) -> set[str]:
    return {m.name for m in pkgutil.iter_modules(package.__path__)}  # type: ignore[attr-defined]


def test_every_builtin_event_is_one_module_of_fctl_events() -> None:
    events = {name: ev for name, ev in all_events().items() if ev.builtin}
    assert set(events) == {"obstacle", "clear", "time", "in_mode", "converged", "lost", "found", "waypoint", "reading_below", "reading_above"}
    origins = [ev.origin for ev in events.values()]
    assert len(set(origins)) == len(origins)  # one event per file
    assert {o.rsplit(".", 1)[1] for o in origins} == _modules(fctl.events)


def test_every_builtin_law_lives_in_fctl_controllers() -> None:
    laws = {name: law for name, law in all_laws().items() if law.builtin}
    assert set(laws) == {"serial", "parallel", "parallel10", "avoid", "drive", "consensus", "distance", "bearing"}
    for law in laws.values():
        assert law.origin.rsplit(".", 1)[1] in _modules(fctl.controllers)
        importlib.import_module(law.origin)


@pytest.mark.parametrize(
    ("syntax", "kwargs", "message"),
    [
        ("near {value}", {}, "without declaring them"),
        ("near {depth}", {"value": Arg("length")}, "unknown slot {depth}"),
        ("{value} near", {"value": Arg("length")}, "must start with a word"),
        ("near [within {value}", {"value": Arg("length")}, "'[' without ']'"),
        ("near", {"scopes": ("team",)}, "unknown scopes"),
        ("near", {"own_rows": True, "source": "leader"}, "own_rows must be"),
        ("near", {"own_rows": "yes"}, "own_rows must be"),
    ],
    ids=["undeclared-slot", "unknown-slot", "no-leading-word", "unbalanced", "bad-scope", "own-rows-leader", "own-rows-type"],
)
def test_malformed_event_declarations_are_refused(syntax: str, kwargs: dict, message: str) -> None:
    with pytest.raises(RegistryError, match=message.replace("[", r"\[").replace("{", r"\{")):
        register_event("near_thing", syntax=syntax, describe="near", **kwargs)(lambda ctx: ctx.latch)
    assert "near_thing" not in all_events()


@pytest.mark.parametrize("kwargs", [{"own_rows": 1}, {"own_rows": True, "links": ("d",), "command": "velocity", "needs": ()}])
def test_a_law_promising_own_rows_wrongly_is_refused(kwargs: dict) -> None:
    with pytest.raises(RegistryError, match="own_rows must be"):
        register_law("rows_thing", **kwargs)(_law)
    assert "rows_thing" not in all_laws()


def test_a_template_renders_what_it_parses() -> None:
    t = parse_template("clear [of {value}] [for {duration}] [hysteresis {hysteresis}]")
    assert t.to_lark() == (
        '"clear" ("of" evslot_value)? ("for" evslot_duration)? ("hysteresis" evslot_hysteresis)?'
    )
    assert t.render({"value": "0.8", "duration": None, "hysteresis": "0.1"}) == "clear of 0.8 hysteresis 0.1"
    w = parse_template("waypoint ({value} | last) reached")
    assert w.render({"value": None}) == "waypoint last reached"
    assert w.render({"value": "2"}) == "waypoint 2 reached"
    assert parse_template("in mode for {value}").render({}) is None  # a required number


def test_law_evaluation_shapes_are_checked() -> None:
    from fctl.registry.laws import Law

    law = Law("bad", lambda x, p: (1.0,), {})  # type: ignore[arg-type,return-value]
    with pytest.raises(TypeError, match="'bad' must return"):
        law.evaluate(type("X", (), {"d": np.zeros(2)})(), {})  # type: ignore[arg-type]

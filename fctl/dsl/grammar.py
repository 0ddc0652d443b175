"""The mission grammar: ``mission.lark`` plus one rule per syntax of every registered event.

``mission.lark`` holds every construct but the events; each event registered in
``fctl.registry.events`` (the built-ins of ``fctl/events/`` and a user's) brings templates that
become rules ``evt_<i>`` here, alternatives of ``?event_body``. The grammar therefore changes
when a mission's ``use`` registers an event; ``event_grammar`` is keyed by the registry's
contents, so each distinct set of events is built once per process.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources

from fctl.errors import FctlError
from fctl.registry.events import EventType, all_events


@dataclass(frozen=True)
class EventGrammar:
    """The grammar text and which event each generated rule belongs to."""

    text: str
    rules: Mapping[str, str]  # evt_<i> -> event name
    key: tuple[tuple[str, tuple[str, ...]], ...]


def registry_key() -> tuple[tuple[str, tuple[str, ...]], ...]:
    """What the grammar depends on: every event's name and syntax texts."""
    return tuple((name, tuple(t.text for t in ev.syntax)) for name, ev in all_events().items())


def event_grammar() -> EventGrammar:
    """The mission grammar for the events registered now."""
    events = all_events()
    base = resources.files("fctl.dsl").joinpath("mission.lark").read_text(encoding="utf-8")
    rules: dict[str, str] = {}
    lines = ["", "// ---- generated from the event registry (fctl/dsl/grammar.py) ----"]
    for name, ev in events.items():
        for template in ev.syntax:
            rule = f"evt_{len(rules)}"
            rules[rule] = name
            lines.append(f"{rule}: {template.to_lark()}    // {name}: {template.text}")
    lines.append("?event_body: " + " | ".join(rules))
    return EventGrammar(base + "\n".join(lines) + "\n", rules, registry_key())


def user_events(events: Mapping[str, EventType] | None = None) -> list[EventType]:
    return [ev for ev in (events or all_events()).values() if not ev.builtin]


def grammar_conflict(detail: str) -> FctlError:
    """The error for user events whose syntax the mission grammar cannot take."""
    users = user_events()
    who = ", ".join(f"{ev.name!r} ({ev.origin})" for ev in users) or "the built-in events"
    return FctlError(
        f"the syntax of the events {who} does not fit the mission grammar: {detail}",
        hint="start each event's syntax with a word of its own",
    )

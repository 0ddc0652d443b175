"""Syntax templates of events: how a mission writes one, as a Lark fragment and back as text.

A template is a line of words, slots, optional groups and choices::

    obstacle [within {value}] [hysteresis {hysteresis}]
    time {cmp} {value}
    waypoint ({value} | last) reached

A word is a keyword (reserved only where it can appear), an operator (``>=``, ``<`` ...) is
written as itself; ``{value}``, ``{duration}`` and
``{hysteresis}`` are numbers with units; ``{cmp}`` is a comparison operator; ``{field}`` a
registered sensor's field (``gps.x``); ``[...]`` may be
left out and ``(a | b | ...)`` takes one of its alternatives. ``to_lark`` gives the grammar
fragment (slots become the rules ``evslot_<name>`` of the mission grammar) and ``render`` the
canonical text for ``fctl fmt``.

Typical use::

    template = parse_template("clear [of {value}] [for {duration}]")
    template.to_lark()                                  # '"clear" ("of" evslot_value)? ...'
    template.render({"value": "0.8", "duration": None})  # 'clear of 0.8'
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

_TOKEN = re.compile(r"\s*(\{[a-z_]+\}|[A-Za-z_][A-Za-z0-9_]*|[<>=]=?|[\[\]()|])")
SLOTS = frozenset({"value", "duration", "hysteresis", "cmp", "field"})


@dataclass(frozen=True)
class Word:
    text: str


@dataclass(frozen=True)
class Slot:
    name: str


@dataclass(frozen=True)
class Optional:
    body: Seq


@dataclass(frozen=True)
class Choice:
    options: tuple[Seq, ...]


Item = Word | Slot | Optional | Choice


@dataclass(frozen=True)
class Seq:
    items: tuple[Item, ...]


@dataclass(frozen=True)
class SyntaxTemplate:
    """A parsed template; ``text`` is what the event's author wrote."""

    text: str
    body: Seq

    @property
    def slots(self) -> frozenset[str]:
        return frozenset(_slots(self.body))

    @property
    def words(self) -> frozenset[str]:
        return frozenset(_words(self.body))

    @property
    def first_word(self) -> str | None:
        first = self.body.items[0] if self.body.items else None
        return first.text if isinstance(first, Word) else None

    def to_lark(self) -> str:
        """The template as a Lark expression over the mission grammar's rules."""
        return _lark(self.body)

    def render(self, values: Mapping[str, str | None]) -> str | None:
        """The text with each slot's written value, or None when a required slot is missing.

        An optional group is written when every slot in it has a value; a choice takes its first
        alternative that can be written. A ``{cmp}`` slot is never written: use a template that
        spells the operator for the canonical form.
        """
        parts = _render(self.body, values)
        return None if parts is None else " ".join(parts)


def parse_template(text: str) -> SyntaxTemplate:
    """Parse a template; ValueError says what is wrong with it."""
    if not isinstance(text, str) or not text.strip():
        raise ValueError("an event syntax is a non-empty text")
    tokens: list[str] = []
    pos = 0
    stripped = text.rstrip()
    while pos < len(stripped):
        m = _TOKEN.match(stripped, pos)
        if m is None:
            raise ValueError(f"cannot read the syntax {text!r} at {stripped[pos:]!r}")
        tokens.append(m.group(1))
        pos = m.end()
    seq, rest = _seq(tokens, 0, text)
    if rest != len(tokens):
        raise ValueError(f"unbalanced brackets in the syntax {text!r}")
    if not seq.items or not isinstance(seq.items[0], Word):
        raise ValueError(f"the syntax {text!r} must start with a word")
    return SyntaxTemplate(text, seq)


def _seq(tokens: list[str], i: int, text: str) -> tuple[Seq, int]:
    items: list[Item] = []
    while i < len(tokens):
        tok = tokens[i]
        if tok in ("]", ")", "|"):
            break
        if tok == "[":
            body, i = _seq(tokens, i + 1, text)
            if i >= len(tokens) or tokens[i] != "]":
                raise ValueError(f"'[' without ']' in the syntax {text!r}")
            if not body.items:
                raise ValueError(f"empty [] in the syntax {text!r}")
            items.append(Optional(body))
            i += 1
        elif tok == "(":
            options = []
            while True:
                body, i = _seq(tokens, i + 1, text)
                if not body.items:
                    raise ValueError(f"empty alternative in the syntax {text!r}")
                options.append(body)
                if i >= len(tokens) or tokens[i] not in ("|", ")"):
                    raise ValueError(f"'(' without ')' in the syntax {text!r}")
                if tokens[i] == ")":
                    break
            items.append(Choice(tuple(options)))
            i += 1
        elif tok.startswith("{"):
            name = tok[1:-1]
            if name not in SLOTS:
                raise ValueError(
                    f"unknown slot {tok} in the syntax {text!r}; slots: "
                    + ", ".join("{" + s + "}" for s in sorted(SLOTS))
                )
            items.append(Slot(name))
            i += 1
        else:
            items.append(Word(tok))
            i += 1
    return Seq(tuple(items)), i


def _lark(seq: Seq) -> str:
    out = []
    for item in seq.items:
        if isinstance(item, Word):
            out.append(f'"{item.text}"')
        elif isinstance(item, Slot):
            out.append(f"evslot_{item.name}")
        elif isinstance(item, Optional):
            out.append(f"({_lark(item.body)})?")
        else:
            out.append("(" + " | ".join(_lark(o) for o in item.options) + ")")
    return " ".join(out)


def _slots(seq: Seq) -> list[str]:
    out: list[str] = []
    for item in seq.items:
        if isinstance(item, Slot):
            out.append(item.name)
        elif isinstance(item, Optional):
            out.extend(_slots(item.body))
        elif isinstance(item, Choice):
            for option in item.options:
                out.extend(_slots(option))
    return out


def _words(seq: Seq) -> list[str]:
    out: list[str] = []
    for item in seq.items:
        if isinstance(item, Word):
            out.append(item.text)
        elif isinstance(item, Optional):
            out.extend(_words(item.body))
        elif isinstance(item, Choice):
            for option in item.options:
                out.extend(_words(option))
    return out


def _render(seq: Seq, values: Mapping[str, str | None]) -> list[str] | None:
    out: list[str] = []
    for item in seq.items:
        if isinstance(item, Word):
            out.append(item.text)
        elif isinstance(item, Slot):
            value = values.get(item.name)
            if value is None or item.name == "cmp":
                return None
            out.append(value)
        elif isinstance(item, Optional):
            if all(values.get(s) is not None for s in _slots(item.body)):
                inner = _render(item.body, values)
                if inner is not None:
                    out.extend(inner)
        else:
            for option in item.options:
                inner = _render(option, values)
                if inner is not None:
                    out.extend(inner)
                    break
            else:
                return None
    return out

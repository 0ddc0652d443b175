"""One validator for fctl's YAML files, worlds and robot profiles alike: a table per mapping.

A ``Schema`` maps each key of a mapping to a ``Key``: how to read its value (a ``Reader``),
whether it must be there, and its default. ``read`` checks the value is a mapping, refuses an
unknown key with a did-you-mean, reports a missing required key, then reads every key in the
table's order. Every error is a ``ConfigError`` naming the file and the key path of the value
(``walls[2].thickness``, ``neighbour_mount.z``, ``starts.R1[2]``), so a user goes straight to
the line at fault.

Typical use::

    WALL: Schema = {"start": Key(point, required=True), "height": Key(positive, default=0.5)}
    values = read(Node(data, "worlds/passage.yaml").child("walls").child(2), WALL)
    values["height"]            # 0.5 when the wall gives none
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from fctl.errors import ConfigError, did_you_mean
from fctl.yaml_load import MAX_MAGNITUDE

# An angle written as text: a number and its unit ("90 deg", "-0.5 rad").
_ANGLE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(deg|rad)\s*$")


class _Missing:
    """The value of a key a mapping does not have."""

    def __repr__(self) -> str:
        return "nothing"


MISSING: Any = _Missing()


@dataclass(frozen=True)
class Node:
    """A value of a YAML document and where it is: the file (``where``) and its key path."""

    value: Any
    where: str
    key: str = ""

    def fail(self, message: str, hint: str | None = None) -> ConfigError:
        """The error to raise about this value."""
        return ConfigError(message, path=self.where, key=self.key, hint=hint)

    def child(self, name: str | int) -> Node:
        """The value under a mapping's key or at a list's index (``MISSING`` when absent)."""
        if isinstance(name, int):
            key = f"{self.key}[{name}]"
            value = self.value[name] if isinstance(self.value, list) and name < len(self.value) else MISSING
        else:
            key = f"{self.key}.{name}" if self.key else name
            value = self.value.get(name, MISSING) if isinstance(self.value, Mapping) else MISSING
        return Node(value, self.where, key)


Reader = Callable[[Node], Any]


@dataclass(frozen=True)
class Key:
    """One key of a schema: its reader, whether it is required, its default (read like a
    written value; None: the key reads as None when absent), and whether a written null
    means "not given" (``bounds: null``, ``walls:`` with nothing after it)."""

    read: Reader
    required: bool = False
    default: Any = None
    nullable: bool = False


Schema = Mapping[str, Key]


def check_keys(data: Mapping[Any, Any], known: Iterable[str], *, path: str, key: str = "") -> None:
    """Raise ``ConfigError`` for the first key of ``data`` not in ``known``, with a did-you-mean.

    ``key`` is the key path of ``data`` itself (``walls[2]``), so the error names
    ``walls[2].thicknes``.
    """
    names = list(known)
    for name in data:
        if not isinstance(name, str):
            raise ConfigError(f"keys must be text, got {name!r}", path=path, key=key)
        if name not in names:
            full = f"{key}.{name}" if key else name
            hint = did_you_mean(name, names) or "known keys: " + ", ".join(sorted(names))
            raise ConfigError(f"unknown key {name!r}", path=path, key=full, hint=hint)


def mapping(node: Node, known: Iterable[str], noun: str = "") -> Mapping[str, Any]:
    """``node``'s value as a mapping whose keys are all ``known``. ``noun`` names a whole
    document ("a world") for the error about a document that is not a mapping."""
    names = list(known)
    if not isinstance(node.value, Mapping):
        if noun and not node.key:
            raise node.fail(f"{noun} must be a mapping of keys to values")
        raise node.fail(f"must be a mapping with keys {', '.join(names)}, got {node.value!r}")
    check_keys(node.value, names, path=node.where, key=node.key)
    return node.value


def read(node: Node, schema: Schema, noun: str = "") -> dict[str, Any]:
    """Every key of ``schema`` read from the mapping at ``node``, in the schema's order."""
    mapping(node, schema, noun)
    for name, spec in schema.items():
        if spec.required and node.child(name).value is MISSING:
            raise node.child(name).fail("missing key")
    values: dict[str, Any] = {}
    for name, spec in schema.items():
        child = node.child(name)
        if child.value is MISSING or (child.value is None and spec.nullable):
            child = Node(spec.default, child.where, child.key)
            if spec.default is None:
                values[name] = None
                continue
        values[name] = spec.read(child)
    return values


def schema_reader(schema: Schema) -> Reader:
    """A reader of a nested mapping with its own schema."""
    return lambda node: read(node, schema)


# ---- readers of one value -------------------------------------------------------------------


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def config_number(value: Any, where: str, key: str) -> float:
    """``value`` as a float within ±``MAX_MAGNITUDE``; ``ConfigError`` naming the key otherwise."""
    return number(Node(value, where, key))


def number(node: Node) -> float:
    """A finite number within ±``MAX_MAGNITUDE``."""
    value = node.value
    if value is MISSING:
        raise node.fail("missing key")
    # bool is an int to Python; `true` is not a length.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise node.fail(f"must be a number, got {_short(value)}")
    try:
        result = float(value)
    except OverflowError:
        result = math.inf
    if not math.isfinite(result):
        raise node.fail(f"must be finite, got {_short(value)}")
    if abs(result) > MAX_MAGNITUDE:
        raise node.fail(
            f"is out of range, got {_short(value)}", hint=f"numbers stay within ±{MAX_MAGNITUDE:g}"
        )
    return result


def positive(node: Node) -> float:
    """A number above zero."""
    result = number(node)
    if result <= 0.0:
        raise node.fail(f"must be positive, got {result}")
    return result


def angle(node: Node) -> float:
    """Radians: a number, or text with its unit (``90 deg``, ``1.2 rad``)."""
    if isinstance(node.value, str):
        match = _ANGLE.match(node.value)
        if match is None:
            raise node.fail(
                f"must be an angle: a number in radians or text like '90 deg', got {node.value!r}"
            )
        result = number(Node(float(match.group(1)), node.where, node.key))
        return math.radians(result) if match.group(2) == "deg" else result
    return number(node)


def text(node: Node) -> str:
    """Non-empty text."""
    if node.value is MISSING:
        raise node.fail("missing key")
    if not isinstance(node.value, str) or not node.value.strip():
        raise node.fail(f"must be non-empty text, got {node.value!r}")
    return node.value


def boolean(node: Node) -> bool:
    """``true`` or ``false`` (not 0/1: YAML's 1 is a number)."""
    if not isinstance(node.value, bool):
        raise node.fail(f"must be true or false, got {node.value!r}")
    return node.value


def path_or_null(node: Node) -> str | None:
    """A path as text, or null."""
    if node.value is None:
        return None
    if not isinstance(node.value, str):
        raise node.fail("must be a path or null")
    return node.value


def vector(n: int, item: Reader = number) -> Reader:
    """A reader of a list of ``n`` values, each read by ``item`` (key paths ``key[i]``)."""

    def read_vector(node: Node) -> tuple[Any, ...]:
        if not isinstance(node.value, list) or len(node.value) != n:
            raise node.fail(f"must be a list of {n} numbers, got {node.value!r}")
        return tuple(item(node.child(i)) for i in range(n))

    return read_vector


point = vector(2)


def entries(node: Node) -> list[Node]:
    """The items of a list (``walls:`` with nothing after it is an empty list)."""
    if node.value is None or node.value is MISSING:
        return []
    if not isinstance(node.value, list):
        raise node.fail(f"must be a list, got {type(node.value).__name__}")
    return [node.child(i) for i in range(len(node.value))]

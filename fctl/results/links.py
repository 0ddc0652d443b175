"""The interaction graph a run recorded: scene.json's ``links`` record, written and read here.

Only a run whose scenario has links (``Scenario.links``) writes the record, so the scene of
every other run is what it always was. The record holds the resolved values the laws used::

    "links": {"pairs": [[1, 2], [2, 3]],       robot ids (1-based), every link once
              "dx": [...], "dy": [...],         desired displacement c_b - c_a (m), per pair
              "d": [...], "bearing": [...],     desired distance (m) and bearing of b from a (rad)
              "shape": [[x, y], ...] | null,    the mission's desired positions, one per robot
              "leaderless": false}              robot 1 runs the mode's law too (``leader none``)

null in a value list: unknown (no shape and nothing written for that link). Read back, the
record is a ``fctl.scenario.links.Links`` whose ``resolved()`` gives the same values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from fctl.errors import ConfigError
from fctl.results.files import MAX_MAGNITUDE
from fctl.scenario.links import LINK_VALUES as VALUES
from fctl.scenario.links import MAX_LINKS, Link, Links


@dataclass(frozen=True)
class RunLinks:
    """A run's interaction graph (robots 0-based, as in ``Links``) and whether it was leaderless."""

    links: Links
    leaderless: bool


def links_record(links: Links, leaderless: bool) -> dict[str, Any]:
    """scene.json's ``links`` record of a scenario's graph (NaN written as null)."""
    resolved = links.resolved()
    record: dict[str, Any] = {"pairs": [[k.a + 1, k.b + 1] for k in resolved]}
    for name in VALUES:
        record[name] = [_finite_or_none(getattr(k, name)) for k in resolved]
    record["shape"] = [[float(x), float(y)] for x, y in links.shape] if links.shape is not None else None
    record["leaderless"] = bool(leaderless)
    return record


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def read_links(scene: Mapping[str, Any], n_robots: int, where: str) -> RunLinks | None:
    """The ``links`` record of a scene.json, checked as untrusted input (None: the run has no
    links). Raises ConfigError with the key at fault."""
    record = scene.get("links")
    if record is None:
        return None
    if not isinstance(record, Mapping):
        raise ConfigError("must be an object", path=where, key="links")
    pairs = _list(record, "pairs", where, MAX_LINKS)
    values = {name: _list(record, name, where, MAX_LINKS) for name in VALUES}
    for name in VALUES:
        if len(values[name]) != len(pairs):
            raise ConfigError(f"has {len(values[name])} values for {len(pairs)} pairs", path=where, key=f"links.{name}")
    seen: set[frozenset[int]] = set()
    out: list[Link] = []
    for m, pair in enumerate(pairs):
        key = f"links.pairs[{m}]"
        if not isinstance(pair, list) or len(pair) != 2:
            raise ConfigError("must be a pair of robot ids [a, b]", path=where, key=key)
        a, b = (_robot(end, n_robots, where, key) for end in pair)
        if a == b or frozenset((a, b)) in seen:
            raise ConfigError("links a robot with itself or names a link twice", path=where, key=key)
        seen.add(frozenset((a, b)))
        given = {name: _value(values[name][m], where, f"links.{name}[{m}]") for name in VALUES}
        if given["d"] is not None and not given["d"] > 0:
            raise ConfigError("must be null or a positive distance", path=where, key=f"links.d[{m}]")
        out.append(Link(a, b, **given))
    leaderless = record.get("leaderless", False)
    if not isinstance(leaderless, bool):
        raise ConfigError("must be true or false", path=where, key="links.leaderless")
    return RunLinks(Links(tuple(out), _shape(record.get("shape"), n_robots, where)), leaderless)


def _list(record: Mapping[str, Any], name: str, where: str, limit: int) -> list[Any]:
    value = record.get(name)
    if not isinstance(value, list):
        raise ConfigError("must be a list", path=where, key=f"links.{name}")
    if len(value) > limit:
        raise ConfigError(f"has {len(value)} entries, more than {limit}", path=where, key=f"links.{name}")
    return value


def _robot(end: Any, n_robots: int, where: str, key: str) -> int:
    if isinstance(end, bool) or not isinstance(end, int) or not 1 <= end <= n_robots:
        raise ConfigError(f"robot ids must be whole numbers from 1 to {n_robots}", path=where, key=key)
    return end - 1


def _value(value: Any, where: str, key: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(value) <= MAX_MAGNITUDE:
        raise ConfigError(f"must be null or a number within ±{MAX_MAGNITUDE:g}", path=where, key=key)
    return float(value)


def _shape(value: Any, n_robots: int, where: str) -> tuple[tuple[float, float], ...] | None:
    if value is None:
        return None
    if not isinstance(value, list) or len(value) != n_robots:
        raise ConfigError(f"must be null or one [x, y] per robot ({n_robots})", path=where, key="links.shape")
    points = []
    for i, point in enumerate(value):
        if not isinstance(point, list) or len(point) != 2:
            raise ConfigError("must be a point [x, y]", path=where, key=f"links.shape[{i}]")
        x, y = (_value(v, where, f"links.shape[{i}]") for v in point)
        if x is None or y is None:
            raise ConfigError("must be a point [x, y] of numbers", path=where, key=f"links.shape[{i}]")
        points.append((x, y))
    return tuple(points)

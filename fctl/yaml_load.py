"""Reading fctl's YAML files (worlds, robot profiles) and other data files under limits.

YAML files are read through ``load_yaml`` only: ``yaml.safe_load`` behind limits on the document
size and on the number of nodes after aliases are expanded, because a few hundred bytes of
nested anchors can stand for billions of nodes that any walk over the result would visit; a key
given twice in one mapping is refused. ``read_regular`` reads any data file (a mission, a URDF)
without blocking on a FIFO or a device.
"""

from __future__ import annotations

import copy
import errno
import os
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from fctl.errors import ConfigError

# A world with the 10 000-obstacle cap is well under 2 MB of YAML; 8 MiB leaves room for comments
# and long polygons while bounding parse time to a few seconds.
MAX_YAML_BYTES = 8 * 1024 * 1024
# Every mapping, sequence and scalar counts once per place it appears, aliases expanded. A world
# at the obstacle cap has about 200 000; a billion-laughs document reaches the limit in a fraction
# of a second and is refused there instead of being walked for hours.
MAX_YAML_NODES = 1_000_000
# Deeper nesting than any world or profile needs; also keeps recursive walks off the C stack.
MAX_YAML_DEPTH = 32

# Worlds and profiles are bounded like missions (fctl.dsl.units.MAX_MAGNITUDE): beyond 1e9 m a
# distance squared overflows to inf (a 1e300 m box made every clearance NaN), and a 400-digit
# YAML integer does not even convert to a float.
MAX_MAGNITUDE = 1e9


class _UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses a key given twice in one mapping.

    PyYAML keeps the last of two equal keys, so a world with two ``obstacles:`` lists silently
    lost the first one's obstacles.
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, yaml.Node] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)  # type: ignore[no-untyped-call]
            try:
                first = seen.get(key)
            except TypeError:
                continue  # an unhashable key; construct_mapping below reports it
            if first is not None:
                raise yaml.constructor.ConstructorError(
                    f"while reading the mapping from line {node.start_mark.line + 1}",
                    node.start_mark,
                    f"key {key!r} is given twice (first at line {first.start_mark.line + 1})",
                    key_node.start_mark,
                )
            seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


def read_regular(path: Path, limit: int) -> bytes:
    """At most ``limit + 1`` bytes of the regular file at ``path``.

    Opened without blocking and checked before reading: a FIFO or a device named as a mission
    or a world would otherwise block the read forever (or never end). Raises ``OSError``.
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise OSError(errno.EINVAL, "not a regular file (a folder, FIFO or device)")
        with os.fdopen(fd, "rb") as handle:
            fd = -1
            return handle.read(limit + 1)
    finally:
        if fd >= 0:
            os.close(fd)


def read_data_file(path: Path, limit: int, what: str) -> bytes:
    """The bytes of the regular file ``path``, of at most ``limit`` bytes; raises ``ConfigError``
    naming it (``what``: "file", "URDF") when it cannot be read or is larger."""
    try:
        raw = read_regular(path, limit)
    except OSError as error:
        raise ConfigError(f"cannot read the {what}: {error.strerror or error}", path=str(path)) from None
    if len(raw) > limit:
        raise ConfigError(f"{what} is larger than {limit} bytes", path=str(path))
    return raw


# Parsed documents by (path, bytes), at most _PARSED_MAX: a batch worker compiles its mission once
# per run, and the world and robot files are the same bytes each time (parsing is ~10 ms a file
# in pure-Python YAML). Keyed on the bytes, an edited file is parsed again; callers get a copy.
_PARSED: dict[tuple[str, bytes], Any] = {}
_PARSED_MAX = 32


def load_yaml(path: Path) -> Any:
    """The document in the YAML file at ``path``, read with ``yaml.safe_load`` under limits.

    Raises ``ConfigError`` naming the file: when it cannot be read, is larger than
    ``MAX_YAML_BYTES``, is not valid YAML (with the line and column of the problem), or expands
    to more than ``MAX_YAML_NODES`` nodes or deeper than ``MAX_YAML_DEPTH`` levels.
    """
    where = str(path)
    raw = read_data_file(path, MAX_YAML_BYTES, "file")
    key = (where, raw)
    if key in _PARSED:
        return copy.deepcopy(_PARSED[key])
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(f"not UTF-8 text (byte {error.start})", path=where) from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = error.problem or error.context or "syntax error"
        raise ConfigError(f"invalid YAML{at}: {problem}", path=where) from None
    except yaml.YAMLError as error:
        raise ConfigError(f"invalid YAML: {error}", path=where) from None
    except RecursionError:
        raise ConfigError(f"YAML nested deeper than {MAX_YAML_DEPTH} levels", path=where) from None
    _check_size(data, where)
    if len(_PARSED) >= _PARSED_MAX:
        _PARSED.pop(next(iter(_PARSED)))
    _PARSED[key] = copy.deepcopy(data)
    return data


def _check_size(data: Any, where: str) -> None:
    # Iterative, with a budget: the walk stops at the first node over a limit, so an alias bomb
    # (or a recursive alias, which safe_load builds as a cyclic list) costs at most the budget.
    stack: list[tuple[Any, int]] = [(data, 0)]
    count = 0
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > MAX_YAML_NODES:
            raise ConfigError(
                f"document expands to more than {MAX_YAML_NODES} nodes (anchors and aliases "
                "are expanded when counting)",
                path=where,
            )
        if depth > MAX_YAML_DEPTH:
            raise ConfigError(f"YAML nested deeper than {MAX_YAML_DEPTH} levels", path=where)
        if isinstance(node, Mapping):
            stack.extend((value, depth + 1) for value in node.values())
            count += len(node)
        elif isinstance(node, list):
            stack.extend((item, depth + 1) for item in node)

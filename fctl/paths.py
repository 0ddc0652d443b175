"""Where fctl's data files live, and turning a name in a mission or profile into a file.

Worlds, robot profiles, URDFs and meshes are referred to by short names (``wall``) or by paths
relative to the file that mentions them (``../robots/diffdrive.yaml``). Every reference is
resolved here, so one rule keeps a mission from reading files it has no business reading: the
result must lie inside the data root or the referring file's folder, after symlinks and ``..``
are resolved.

YAML files are read through ``load_yaml`` only: ``yaml.safe_load`` behind limits on the document
size and on the number of nodes after aliases are expanded, because a few hundred bytes of
nested anchors can stand for billions of nodes that any walk over the result would visit.

Typical use::

    world_path = resolve_reference("wall", "worlds", mission_path.parent)
    data = load_yaml(world_path)
"""

from __future__ import annotations

import copy
import errno
import hashlib
import os
import re
import stat
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

import fctl
from fctl.errors import ConfigError, FctlError, PathError, did_you_mean

# The environment variable that points fctl at a data root other than the repository's.
DATA_ENV = "FCTL_DATA"


# A world with the 10 000-obstacle cap is well under 2 MB of YAML; 8 MiB leaves room for comments
# and long polygons while bounding parse time to a few seconds.
MAX_YAML_BYTES = 8 * 1024 * 1024
# Every mapping, sequence and scalar counts once per place it appears, aliases expanded. A world
# at the obstacle cap has about 200 000; a billion-laughs document reaches the limit in a fraction
# of a second and is refused there instead of being walked for hours.
MAX_YAML_NODES = 1_000_000
# Deeper nesting than any world or profile needs; also keeps recursive walks off the C stack.
MAX_YAML_DEPTH = 32


@dataclass(frozen=True)
class _Kind:
    folder: str
    suffixes: tuple[str, ...]


# What each kind of reference names: the folder under the data root and the file suffixes; the
# first suffix is the one a bare name gets when it has none.
_KINDS: dict[str, _Kind] = {
    "worlds": _Kind("worlds", (".yaml", ".yml")),
    "robots": _Kind("robots", (".yaml", ".yml")),
    "urdf": _Kind("robots", (".urdf",)),
    "meshes": _Kind("meshes", (".obj", ".stl")),
}


def data_root() -> Path:
    """The folder holding ``worlds/``, ``robots/`` and ``missions/``.

    ``$FCTL_DATA`` when set (it must be an existing folder), otherwise the project root of the
    editable install (the parent of the ``fctl`` package).
    """
    env = os.environ.get(DATA_ENV)
    if env:
        root = Path(env).expanduser()
        if not root.is_dir():
            raise FctlError(f"{DATA_ENV}={env} is not a folder")
        return root.resolve()
    return Path(fctl.__file__).resolve().parents[1]


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def _available(folders: list[Path], kind: _Kind) -> list[str]:
    names: set[str] = set()
    for folder in folders:
        if folder.is_dir():
            for entry in folder.iterdir():
                if entry.suffix in kind.suffixes and entry.is_file():
                    names.add(entry.stem)
    return sorted(names)


def resolve_reference(ref: str, kind: str, base_dir: Path | None) -> Path:
    """The absolute, resolved file that ``ref`` names.

    ``kind`` is ``"worlds"``, ``"robots"`` (``.yaml``), ``"urdf"`` or ``"meshes"`` (``.obj``,
    ``.stl``); a reference without a suffix gets the kind's first. A bare name (no folder
    part) is looked up in ``base_dir``, then in
    ``data_root() / <folder of kind>``. A path with a folder part is relative to ``base_dir``,
    or to the data root when ``base_dir`` is None. The result must lie inside the data root or
    ``base_dir``, otherwise ``FctlError("path escapes the allowed folders")``; a missing file
    raises ``FctlError`` with the closest available name as a hint.
    """
    if kind not in _KINDS:
        raise FctlError(f"unknown reference kind {kind!r}", hint=did_you_mean(kind, _KINDS))
    spec = _KINDS[kind]
    if not isinstance(ref, str) or not ref.strip():
        raise FctlError(f"empty {kind} reference")
    if "\0" in ref:
        raise FctlError(f"{kind} reference {ref!r} contains a NUL character")
    root = data_root()
    base = base_dir.resolve() if base_dir is not None else None
    allowed = [root] if base is None else [root, base]
    try:
        raw = Path(ref).expanduser()
    except RuntimeError:  # "~nosuchuser/x": no such home directory
        raise FctlError(f"{kind} reference {ref!r}: no such user's home folder") from None
    if raw.name in ("", ".", "..") or ref.endswith(("/", "\\")):
        raise FctlError(f"{kind} reference {ref!r} names a folder, not a file")
    # Judged on the text: Path("./wall.yaml") drops the "./" that makes a reference explicit.
    bare = "/" not in ref and "\\" not in ref and ref not in (".", "..") and not raw.is_absolute()
    if not raw.suffix:
        raw = raw.with_name(raw.name + spec.suffixes[0])
    if bare:
        folders = ([base] if base is not None else []) + [root / spec.folder]
        candidates = [folder / raw.name for folder in folders]
    else:
        start = base if base is not None else root
        candidates = [raw if raw.is_absolute() else start / raw]
        folders = [candidates[0].parent]
    for candidate in candidates:
        # resolve() follows symlinks and folds "..", so the containment test sees the real file.
        resolved = candidate.resolve()
        if not any(_inside(resolved, folder) for folder in allowed):
            raise FctlError(
                f"{kind} reference {ref!r}: path escapes the allowed folders",
                hint="references must stay inside " + " or ".join(str(a) for a in allowed),
            )
        if resolved.is_file():
            if resolved.suffix not in spec.suffixes:
                raise FctlError(
                    f"{kind} reference {ref!r} is not a {' or '.join(spec.suffixes)} file"
                )
            return resolved
    hint = did_you_mean(Path(ref).stem, _available(folders, spec))
    looked = ", ".join(str(c) for c in candidates)
    raise FctlError(f"no {kind} file {ref!r} (looked for {looked})", hint=hint)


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
    try:
        raw = read_regular(path, MAX_YAML_BYTES)
    except OSError as error:
        raise ConfigError(f"cannot read the file: {error.strerror or error}", path=where) from None
    if len(raw) > MAX_YAML_BYTES:
        raise ConfigError(f"file is larger than {MAX_YAML_BYTES} bytes", path=where)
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


# Characters a derived folder name keeps as they are; anything else would need quoting in a shell
# or an URL, or is not portable across file systems.
_UNSAFE_CHARS = re.compile(r"[^A-Za-z0-9._+=,~-]")
# Many file systems cap a path component at 255 bytes; the hash suffix keeps shortened names apart.
MAX_NAME = 120


def safe_name(text: str) -> str:
    """``text`` as one folder name that cannot leave its parent: never ``.``, ``..``, empty,
    absolute or containing a separator.

    Every folder name fctl derives from user input (a mission's name or file stem, a test path,
    a batch run id's parts) goes through here, so a mission file called ``...mission`` gets the
    folder ``__`` and not the parent of ``--out``. Names that had to be changed or shortened get
    a hash of the original, so two different inputs do not share a folder.
    """
    name = _UNSAFE_CHARS.sub("_", text)
    # A leading dot makes "." and ".." (and hidden folders): turn every leading dot into "_".
    stripped = name.lstrip(".")
    name = "_" * (len(name) - len(stripped)) + stripped
    if not name:
        name = "_"
    if name != text or len(name) > MAX_NAME:
        digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:8]
        name = f"{name[:MAX_NAME]}~{digest}"
    return name


def inside(path: Path, folder: Path) -> bool:
    """Whether ``path`` lies in ``folder`` (or is it) once both are resolved."""
    return _inside(path.resolve(), folder.resolve())


def child_folder(root: Path, *names: str) -> Path:
    """``root / name / ...`` with each name made safe; raises if the result would leave ``root``."""
    path = root.joinpath(*(safe_name(n) for n in names))
    if not inside(path, root):  # symlinks inside root could still point away
        raise PathError(path, f"the folder would lie outside {root}")
    return path


# A URDF is a few kB; a limit keeps the XML parse of a hostile file bounded.
MAX_URDF_BYTES = 4 * 1024 * 1024


def check_urdf(path: Path) -> list[Path]:
    """The mesh files the URDF at ``path`` names, each checked like any other reference.

    PyBullet opens every ``<mesh filename=...>`` itself, relative to the URDF's folder; a URDF
    with an absolute or ``../`` mesh path would make it read a file outside the data folders.
    Each mesh must resolve inside the data root or the URDF's own folder (``resolve_reference``
    with kind ``meshes``); URL-like names (``package://``, ``file://``) are refused. Raises
    ``ConfigError`` naming the URDF.
    """
    from xml.etree import ElementTree

    where = str(path)
    try:
        raw = read_regular(path, MAX_URDF_BYTES)
    except OSError as error:
        raise ConfigError(f"cannot read the URDF: {error.strerror or error}", path=where) from None
    if len(raw) > MAX_URDF_BYTES:
        raise ConfigError(f"URDF is larger than {MAX_URDF_BYTES} bytes", path=where)
    if b"<!DOCTYPE" in raw or b"<!ENTITY" in raw:
        # Entities are the XML bombs and external-file reads of URDFs; no robot needs them.
        raise ConfigError("URDF declares a DOCTYPE or entities, which fctl refuses", path=where)
    try:
        root = ElementTree.fromstring(raw)
    except ElementTree.ParseError as error:
        raise ConfigError(f"could not load the URDF: invalid XML ({error})", path=where) from None
    meshes: list[Path] = []
    for index, mesh in enumerate(root.iter("mesh")):
        name = mesh.get("filename", "")
        key = f"mesh[{index}].filename"
        if "://" in name:
            raise ConfigError(f"mesh {name!r}: URLs are not supported", path=where, key=key)
        try:
            meshes.append(resolve_reference(name, "meshes", Path(path).resolve().parent))
        except FctlError as error:
            raise ConfigError(error.message, path=where, key=key, hint=error.hint) from None
    return meshes


# Worlds and profiles are bounded like missions (fctl.dsl.units.MAX_MAGNITUDE): beyond 1e9 m a
# distance squared overflows to inf (a 1e300 m box made every clearance NaN), and a 400-digit
# YAML integer does not even convert to a float.
MAX_MAGNITUDE = 1e9

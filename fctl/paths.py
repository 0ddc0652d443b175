"""Where fctl's data files live, and turning a name in a mission or profile into a file.

Worlds, robot profiles, URDFs and meshes are referred to by short names (``wall``) or by paths
relative to the file that mentions them (``../robots/diffdrive.yaml``). Every reference is
resolved here, so one rule keeps a mission from reading files it has no business reading: the
result must lie inside the data root or the referring file's folder, after symlinks and ``..``
are resolved. A URDF's meshes are references too (``check_urdf``).

Reading the files is ``fctl.yaml_load``'s job; folder names made from user input,
``fctl.safe_names``'.

Typical use::

    world_path = resolve_reference("wall", "worlds", mission_path.parent)
    data = load_yaml(world_path)   # fctl.yaml_load
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import fctl
from fctl.errors import ConfigError, FctlError, did_you_mean
from fctl.yaml_load import read_data_file

# The environment variable that points fctl at a data root other than the repository's.
DATA_ENV = "FCTL_DATA"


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


def inside(path: Path, folder: Path) -> bool:
    """Whether ``path`` lies in ``folder`` (or is it) once both are resolved."""
    return _inside(path.resolve(), folder.resolve())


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
    raw = read_data_file(path, MAX_URDF_BYTES, "URDF")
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


